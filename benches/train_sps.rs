//! End-to-end training SPS on MiniGrid-MultiRoom-N2-S4 with the PyTorch peer's settings
//! (rl-starter-files CNN on the 7×7×3 symbolic image, 16 envs × 128 steps, 4 epochs × 4
//! minibatches), for `ppo` (1 head) and `hra-avg` (5 heads), with the time split into env
//! stepping, rollout inference, advantages and the PPO update.
//!
//! `cargo bench --bench train_sps`; env vars: `HRA_BENCH_UPDATES` (default 10),
//! `HRA_BENCH_BACKENDS` (default `flex`; e.g. `flex,ndarray`), `HRA_BENCH_THREADS` (default 1),
//! `HRA_BENCH_REPEATS` (default 3: ppo and hra-avg runs interleaved, medians reported).

/// The binary's allocator and its settings, so that the benchmark measures what `hra train` runs.
#[path = "../src/allocator.rs"]
mod allocator;

use std::time::Instant;

use burn::prelude::*;
use hra_envs::{ObsMode, VecEnv, VecEnvConfig};
use hra_ppo::{AdvantageConfig, AdvantageMode, HypConfig, Trainer, TrainerConfig};

fn config(mode: AdvantageMode, gammas: Vec<f64>) -> TrainerConfig {
    // The default run: the peer's settings (16 × 128, 4 epochs × 4 minibatches, rl-starter CNN).
    TrainerConfig {
        advantage: AdvantageConfig {
            mode,
            gammas,
            hyp: HypConfig::default(),
        },
        ..TrainerConfig::default()
    }
}

#[allow(deprecated)] // Device::ndarray is deprecated upstream; benchmarked on purpose.
fn device(name: &str) -> Device {
    match name {
        "ndarray" => Device::ndarray(),
        _ => Device::flex(),
    }
}

fn main() {
    allocator::keep_freed_memory();
    let updates: usize = std::env::var("HRA_BENCH_UPDATES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let threads: usize = std::env::var("HRA_BENCH_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let backends = std::env::var("HRA_BENCH_BACKENDS").unwrap_or_else(|_| "flex".into());
    // Each run executes on a worker of its own pool, as `hra train` does (`backend::compute_pool`).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("rayon pool");
    let repeats: usize = std::env::var("HRA_BENCH_REPEATS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3)
        .max(1);
    let runs = [
        ("ppo 1 head", AdvantageMode::Ppo, vec![0.99]),
        (
            "hra-avg 5 heads",
            AdvantageMode::HraAvg,
            vec![0.90, 0.95, 0.97, 0.98, 0.99],
        ),
    ];
    for backend in backends.split(',') {
        // walls[run][repeat]; ppo and hra-avg interleaved so that machine drift hits both.
        let mut walls = vec![Vec::new(); runs.len()];
        for _ in 0..repeats {
            for (k, (label, mode, gammas)) in runs.iter().enumerate() {
                let wall =
                    pool.install(|| timed_run(backend, label, *mode, gammas.clone(), updates));
                walls[k].push(wall);
            }
        }
        let median = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let steps = (updates * 16 * 128) as f64;
        for (k, (label, ..)) in runs.iter().enumerate() {
            println!(
                "train_sps {backend:8} {label:16}: median {:>7.0} SPS over {repeats} runs",
                steps / median(&walls[k])
            );
        }
        println!(
            "train_sps {backend:8} HRA 5-head / 1-head wall ratio (medians of {repeats}): {:.3}",
            median(&walls[1]) / median(&walls[0])
        );
    }
}

/// One trainer, one warm-up update, then `updates` timed updates; prints the split and returns the
/// wall time of the timed updates.
fn timed_run(
    backend: &str,
    label: &str,
    mode: AdvantageMode,
    gammas: Vec<f64>,
    updates: usize,
) -> f64 {
    let cfg = config(mode, gammas);
    let venv = VecEnv::new(&VecEnvConfig::new(
        "MiniGrid-MultiRoom-N2-S4-v0",
        ObsMode::Symbolic,
        16,
        1,
    ))
    .expect("env");
    let mut trainer = Trainer::from_config(cfg, venv, device(backend)).expect("trainer");
    trainer.update().expect("warm-up update");
    let start = Instant::now();
    let mut t = hra_ppo::PhaseTimes::default();
    for _ in 0..updates {
        t += trainer.update().expect("update").times;
    }
    let wall = start.elapsed().as_secs_f64();
    let steps = (updates * 16 * 128) as f64;
    println!(
        "train_sps {backend:8} {label:16}: {:>7.0} SPS over {updates} updates ({wall:.1} s); env {:.1}% inference {:.1}% advantages {:.1}% update {:.1}%",
        steps / wall,
        100.0 * t.env_s / wall,
        100.0 * t.inference_s / wall,
        100.0 * t.advantage_s / wall,
        100.0 * t.update_s / wall
    );
    wall
}
