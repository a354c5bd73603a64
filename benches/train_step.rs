//! IMPALA training-step throughput (samples/s) per CPU backend, batch 256, 7×7×3 and 64×64×3 inputs,
//! 15 actions, 5 value heads: forward, PPO loss, backward, global clipping, Adam step, loss read
//! (the "train" row of burn.md §5.2). Run with `cargo bench --bench train_step`; set
//! `HRA_BENCH_SECS` (default 3) for the timed block and `RAYON_NUM_THREADS` for the thread count.

use std::time::Instant;

use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use hra_nets::{ActorCritic, NetConfig};
use hra_ppo::{clip, losses};

const B: usize = 256;
const A: usize = 15;
const H: usize = 5;

fn step_fn(hw: usize, device: &Device) -> impl FnMut() {
    let train = device.clone().autodiff();
    let hwc = [hw, hw, 3];
    let mut model =
        Some(ActorCritic::new(&NetConfig::default(), hwc, A, H, 0, &train).expect("net"));
    let mut optim = AdamConfig::new().with_epsilon(1e-5).init();
    let obs: Vec<u8> = (0..B * hw * hw * 3).map(|i| (i * 31 % 251) as u8).collect();
    let actions: Vec<i64> = (0..B).map(|i| (i % A) as i64).collect();
    let adv: Vec<f32> = (0..B).map(|i| ((i % 7) as f32 - 3.0) / 2.0).collect();
    let old_logp = vec![-(A as f32).ln(); B];
    let old_v = vec![0.1f32; B * H];
    let ret: Vec<f32> = (0..B * H).map(|i| (i % 5) as f32 * 0.3).collect();
    move || {
        let m = model.take().expect("model");
        let o = m.obs_tensor(&obs, B, &train);
        let act = Tensor::<2, Int>::from_data(TensorData::new(actions.clone(), [B, 1]), &train);
        let olp = Tensor::<1>::from_data(TensorData::new(old_logp.clone(), [B]), &train);
        let ad = Tensor::<1>::from_data(TensorData::new(adv.clone(), [B]), &train);
        let ov = Tensor::<2>::from_data(TensorData::new(old_v.clone(), [B, H]), &train);
        let rt = Tensor::<2>::from_data(TensorData::new(ret.clone(), [B, H]), &train);
        let (logits, values) = m.forward(o);
        let lp = losses::log_prob(logits.clone(), act);
        let ent = losses::entropy(logits);
        let (pg, _) = losses::policy_loss(lp, olp, ad, 0.2);
        let vl = losses::value_loss_per_head(values, ov, rt, Some(0.2));
        let total = losses::total_loss(pg, vl, ent, 0.5, 0.01);
        let grads = GradientsParams::from_grads(total.clone().backward(), &m);
        let (grads, _) = clip::clip_global_norm(&m, grads, 0.5);
        model = Some(optim.step(5e-4, m, grads));
        let _: f32 = total.into_scalar::<f32>();
    }
}

fn bench(name: &str, hw: usize, device: Device, secs: f64) {
    let mut step = step_fn(hw, &device);
    let warm = Instant::now();
    step();
    if warm.elapsed().as_secs_f64() < 1.0 {
        step();
    }
    let start = Instant::now();
    let mut n = 0usize;
    while n == 0 || start.elapsed().as_secs_f64() < secs {
        step();
        n += 1;
    }
    let dt = start.elapsed().as_secs_f64();
    println!(
        "train_step {name:8} {hw:>2}x{hw:<2} B={B}: {:>9.1} samples/s ({n} steps in {dt:.1} s)",
        (n * B) as f64 / dt
    );
}

#[allow(deprecated)] // Device::ndarray is deprecated upstream; benchmarked on purpose.
fn main() {
    let secs: f64 = std::env::var("HRA_BENCH_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3.0);
    let only = std::env::var("HRA_BENCH_ONLY").unwrap_or_default();
    for hw in [7usize, 64] {
        if only.is_empty() || only.contains("flex") {
            bench("flex", hw, Device::flex(), secs);
        }
        if only.is_empty() || only.contains("ndarray") {
            bench("ndarray", hw, Device::ndarray(), secs);
        }
    }
}
