//! Multi-head GAE + combine at the paper's rollout size (T = 256, N = 64) with H = 5 and H = 10,
//! against a memory-bound floor: one plain pass that reads the same input buffers once.
//!
//! Criterion prints time per call and throughput (elements = T·N·H, bytes = bytes the kernel
//! reads and writes). ns per (t, n, h) element = time / (T·N·H).
//!
//! Run: `cargo bench -p hra-core --bench gae`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hra_core::combine::{Combiner, combine, resolve};
use hra_core::gae::{GaeInputs, multi_head_gae};

const STEPS: usize = 256;
const ENVS: usize = 64;

struct Rollout {
    gammas: Vec<f64>,
    weights: Vec<f32>,
    rewards: Vec<f32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    values: Vec<f32>,
}

fn rollout(heads: usize) -> Rollout {
    // A fixed LCG keeps the bench dependency-free and repeatable.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let list: Vec<f64> = (0..heads)
        .map(|h| 0.9 + 0.099 * h as f64 / heads as f64)
        .collect();
    let resolved = resolve(&list, &Combiner::Mean).expect("valid bench gammas");
    let tn = STEPS * ENVS;
    Rollout {
        gammas: resolved.head_gammas.as_slice().to_vec(),
        weights: resolved.weights_f32(),
        rewards: (0..tn).map(|_| next()).collect(),
        terminated: (0..tn).map(|_| next() < 0.01).collect(),
        truncated: (0..tn).map(|_| next() < 0.005).collect(),
        values: (0..(STEPS + 1) * ENVS * heads)
            .map(|_| next() * 10.0)
            .collect(),
    }
}

/// The floor: read every input buffer once (a reduction the compiler cannot skip).
fn read_once(r: &Rollout) -> f32 {
    let v: f32 = r.values.iter().sum();
    let rw: f32 = r.rewards.iter().sum();
    let flags = r
        .terminated
        .iter()
        .zip(&r.truncated)
        .filter(|(a, b)| **a | **b)
        .count();
    v + rw + flags as f32
}

fn bench(c: &mut Criterion) {
    for heads in [5usize, 10] {
        let r = rollout(heads);
        let tnh = STEPS * ENVS * heads;
        let input_bytes = (r.values.len() + r.rewards.len()) * 4 + 2 * STEPS * ENVS;
        let kernel_bytes = input_bytes + 2 * tnh * 4 + STEPS * ENVS * 4;
        let mut advantages = vec![0.0f32; tnh];
        let mut returns = vec![0.0f32; tnh];
        let mut combined = vec![0.0f32; STEPS * ENVS];
        let inputs = GaeInputs {
            num_envs: ENVS,
            gammas: &r.gammas,
            lambda: 0.95,
            rewards: &r.rewards,
            terminated: &r.terminated,
            truncated: &r.truncated,
            values: &r.values,
            final_values: None,
        };
        let mut group = c.benchmark_group(format!("H{heads}"));
        group.throughput(Throughput::Elements(tnh as u64));
        group.bench_function("gae+combine", |b| {
            b.iter(|| {
                multi_head_gae(black_box(&inputs), &mut advantages, &mut returns);
                combine(&advantages, &r.weights, &mut combined);
                black_box(&combined);
            })
        });
        group.bench_function("read-once floor", |b| {
            b.iter(|| black_box(read_once(black_box(&r))))
        });
        group.finish();
        let mut group = c.benchmark_group(format!("H{heads}-bytes"));
        group.throughput(Throughput::Bytes(kernel_bytes as u64));
        group.bench_function("gae+combine", |b| {
            b.iter(|| {
                multi_head_gae(black_box(&inputs), &mut advantages, &mut returns);
                combine(&advantages, &r.weights, &mut combined);
                black_box(&combined);
            })
        });
        group.throughput(Throughput::Bytes(input_bytes as u64));
        group.bench_function("read-once floor", |b| {
            b.iter(|| black_box(read_once(black_box(&r))))
        });
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
