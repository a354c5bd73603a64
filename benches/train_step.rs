//! Training-step throughput (samples/s) per CPU backend: forward, PPO loss, backward, global
//! clipping, Adam step, loss read (the "train" row of burn.md §5.2), with the time split into
//! those phases (flex and ndarray are synchronous, so host timers measure the work).
//!
//! Cases: the IMPALA trunk at batch 256 on 7×7×3 and 64×64×3 (15 actions, 5 heads; the issue's
//! comparison with burn.md's anchors), and the rl-starter MiniGrid CNN at batch 512 on 7×7×3
//! (7 actions, 1 head: one minibatch of the `train_sps` run).
//!
//! `cargo bench --bench train_step`; env vars: `HRA_BENCH_SECS` (default 3) for each timed block,
//! `HRA_BENCH_ONLY` (substring filter on `backend/arch/size`, e.g. `flex/minigrid`),
//! `HRA_BENCH_THREADS` (compute threads, default 1).

/// The binary's allocator and its settings, so that the benchmark measures what `hra train` runs.
#[path = "../src/allocator.rs"]
mod allocator;

use std::time::Instant;

use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use hra_nets::{ActorCritic, Arch, NetConfig};
use hra_ppo::{clip, losses};

struct Case {
    arch: Arch,
    hw: usize,
    batch: usize,
    actions: usize,
    heads: usize,
}

/// Seconds per phase: forward + loss, backward, clipping, Adam.
type Phases = [f64; 4];

fn step_fn(case: &Case, device: &Device) -> impl FnMut(&mut Phases) {
    let (b, a, h) = (case.batch, case.actions, case.heads);
    let train = device.clone().autodiff();
    let hwc = [case.hw, case.hw, 3];
    let net = NetConfig {
        arch: case.arch,
        ..NetConfig::default()
    };
    let mut model = Some(ActorCritic::new(&net, hwc, a, h, 0, &train).expect("net"));
    let mut optim = AdamConfig::new().with_epsilon(1e-5).init();
    let obs: Vec<u8> = (0..b * hwc.iter().product::<usize>())
        .map(|i| (i * 31 % 251) as u8)
        .collect();
    let actions: Vec<i64> = (0..b).map(|i| (i % a) as i64).collect();
    let adv: Vec<f32> = (0..b).map(|i| ((i % 7) as f32 - 3.0) / 2.0).collect();
    let old_logp = vec![-(a as f32).ln(); b];
    let old_v = vec![0.1f32; b * h];
    let ret: Vec<f32> = (0..b * h).map(|i| (i % 5) as f32 * 0.3).collect();
    move |phases: &mut Phases| {
        let clock = Instant::now();
        let m = model.take().expect("model");
        let o = m.obs_tensor(&obs, b, &train);
        let act = Tensor::<2, Int>::from_data(TensorData::new(actions.clone(), [b, 1]), &train);
        let olp = Tensor::<1>::from_data(TensorData::new(old_logp.clone(), [b]), &train);
        let ad = Tensor::<1>::from_data(TensorData::new(adv.clone(), [b]), &train);
        let ov = Tensor::<2>::from_data(TensorData::new(old_v.clone(), [b, h]), &train);
        let rt = Tensor::<2>::from_data(TensorData::new(ret.clone(), [b, h]), &train);
        let (logits, values) = m.forward(o);
        let lp = losses::log_prob(logits.clone(), act);
        let ent = losses::entropy(logits);
        let (pg, _) = losses::policy_loss(lp, olp, ad, 0.2);
        let vl = losses::value_loss_per_head(values, ov, rt, Some(0.2));
        let total = losses::total_loss(pg, vl, ent, 0.5, 0.01);
        let _: f32 = total.clone().into_scalar::<f32>();
        phases[0] += clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        let grads = GradientsParams::from_grads(total.backward(), &m);
        phases[1] += clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        let (grads, norm) = clip::clip_global_norm(&m, grads, 0.5);
        let _: f32 = norm.expect("grads").into_scalar::<f32>();
        phases[2] += clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        model = Some(optim.step(5e-4, m, grads));
        phases[3] += clock.elapsed().as_secs_f64();
    }
}

fn bench(label: &str, case: &Case, device: Device, secs: f64) {
    let mut step = step_fn(case, &device);
    let mut phases = [0.0; 4];
    let warm = Instant::now();
    step(&mut phases);
    if warm.elapsed().as_secs_f64() < 1.0 {
        step(&mut phases);
    }
    let mut phases = [0.0; 4];
    let start = Instant::now();
    let mut n = 0usize;
    while n == 0 || start.elapsed().as_secs_f64() < secs {
        step(&mut phases);
        n += 1;
    }
    let dt = start.elapsed().as_secs_f64();
    let pct = |i: usize| 100.0 * phases[i] / dt;
    println!(
        "train_step {label:24} B={:<3}: {:>9.1} samples/s ({n} steps in {dt:.1} s; {:.2} ms/step: forward+loss {:.0}% backward {:.0}% clip {:.0}% adam {:.0}%)",
        case.batch,
        (n * case.batch) as f64 / dt,
        1e3 * dt / n as f64,
        pct(0),
        pct(1),
        pct(2),
        pct(3),
    );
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
    // The run executes on a worker of its own pool, as in `hra train` (src/commands/train.rs).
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
        ("minigrid-cnn", Arch::MinigridCnn, 7, 512, 7, 1),
    ];
    for (name, arch, hw, batch, actions, heads) in cases {
        let case = Case {
            arch,
            hw,
            batch,
            actions,
            heads,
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
            bench(&label, &case, device, secs);
        }
    }
}
