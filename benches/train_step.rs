//! Training-step throughput (samples/s) per CPU backend: the trainer's own minibatch step
//! ([`hra_ppo::PpoStep`] with the default run's coefficients: forward, PPO loss, statistics read,
//! backward, global clipping, Adam; the "train" row of burn.md §5.2), with the time split into
//! those phases (flex and ndarray are synchronous, so host timers measure the work).
//!
//! Cases: the IMPALA trunk at batch 256 on 7×7×3 and 64×64×3 (15 actions, 5 heads; the issue's
//! comparison with burn.md's anchors), the APDAC net beside IMPALA at 64×64 (Procgen, Crafter)
//! and 56×56 (MiniGrid RGB, 7 actions) with the APDAC / IMPALA time ratio, and the rl-starter
//! MiniGrid CNN at batch 512 on 7×7×3 (7 actions, 1 head: one minibatch of the `train_sps` run).
//!
//! `cargo bench --bench train_step`; env vars: `HRA_BENCH_SECS` (default 3) for each timed block,
//! `HRA_BENCH_ONLY` (substring filter on `backend/arch/size`, e.g. `flex/minigrid`),
//! `HRA_BENCH_THREADS` (compute threads, default 1).

/// The binary's allocator and its settings, so that the benchmark measures what `hra train` runs.
#[path = "../src/allocator.rs"]
mod allocator;

use burn::prelude::*;
use hra_nets::{Arch, NetConfig, TrunkModule};
use hra_ppo::PpoConfig;
use hra_ppo::throughput::{StepPhases, TrainStep, Workload, time_blocks};

/// Times the training step of `workload` for `secs` (after one untimed step), prints samples/s
/// and the phase split, and returns samples/s. The same code as `hra bench train-step`, on the
/// network type of the workload's architecture (APDAC: hra-apdac's trunk).
fn bench(label: &str, workload: &Workload, device: Device, secs: f64) -> f64 {
    match workload.net.arch {
        Arch::Apdac => bench_on::<hra_apdac::Trunk>(label, workload, device, secs),
        Arch::Impala | Arch::MinigridCnn => {
            bench_on::<hra_nets::Trunk>(label, workload, device, secs)
        }
    }
}

/// [`bench`] on the trunk type `T`.
fn bench_on<T: TrunkModule>(label: &str, workload: &Workload, device: Device, secs: f64) -> f64 {
    let mut step = TrainStep::<T>::new(workload, &PpoConfig::default(), &device).expect("net");
    let mut phases = StepPhases::default();
    step.run(&mut StepPhases::default()).expect("finite");
    let per_step = time_blocks(0, 1, secs, || step.run(&mut phases).expect("finite"))[0];
    let total = phases.total_s();
    let pct = |t: f64| 100.0 * t / total;
    let samples_per_s = workload.batch as f64 / per_step;
    println!(
        "train_step {label:24} B={:<3}: {samples_per_s:>9.1} samples/s ({:.2} ms/step: forward+loss {:.0}% backward {:.0}% clip {:.0}% adam {:.0}%)",
        workload.batch,
        1e3 * per_step,
        pct(phases.forward_loss_s),
        pct(phases.backward_s),
        pct(phases.clip_s),
        pct(phases.adam_s),
    );
    samples_per_s
}

fn main() {
    allocator::keep_freed_memory();
    let secs: f64 = std::env::var("HRA_BENCH_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3.0);
    let threads: usize = std::env::var("HRA_BENCH_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    // The run executes on a worker of its own pool, as `hra train` does (`backend::compute_pool`).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("rayon pool");
    pool.install(|| run(secs));
}

#[allow(deprecated)] // Device::ndarray is deprecated upstream; benchmarked on purpose.
fn run(secs: f64) {
    let only = std::env::var("HRA_BENCH_ONLY").unwrap_or_default();
    let cases = [
        ("impala", Arch::Impala, 7, 256, 15, 5),
        ("impala", Arch::Impala, 64, 256, 15, 5),
        ("apdac", Arch::Apdac, 64, 256, 15, 5),
        ("impala", Arch::Impala, 56, 256, 7, 5),
        ("apdac", Arch::Apdac, 56, 256, 7, 5),
        ("minigrid-cnn", Arch::MinigridCnn, 7, 512, 7, 1),
    ];
    let mut measured = Vec::new();
    for (name, arch, hw, batch, actions, heads) in cases {
        let workload = Workload {
            net: NetConfig {
                arch,
                ..NetConfig::default()
            },
            obs_hwc: [hw, hw, 3],
            actions,
            heads,
            batch,
        };
        for backend in ["flex", "ndarray"] {
            let label = format!("{backend}/{name}/{hw}x{hw}");
            if !label.contains(&only) {
                continue;
            }
            let device = match backend {
                "flex" => Device::flex(),
                _ => Device::ndarray(),
            };
            measured.push((backend, name, hw, bench(&label, &workload, device, secs)));
        }
    }
    // APDAC's overhead over PPO's IMPALA net: time per training step, same input and batch.
    for &(backend, name, hw, apdac) in &measured {
        if name != "apdac" {
            continue;
        }
        if let Some(&(.., impala)) = measured
            .iter()
            .find(|m| (m.0, m.1, m.2) == (backend, "impala", hw))
        {
            println!(
                "train_step {backend}/{hw}x{hw}: APDAC / IMPALA time per step = {:.2}",
                impala / apdac
            );
        }
    }
}
