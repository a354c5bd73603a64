//! The policy acting on a plain device (no autodiff graph, burn.md G12): a batch of u8
//! observations in, logits and per-head values out, and one action drawn per row from one
//! uniform of the caller's stream. Rollouts ([`crate::Trainer`]) and evaluation
//! ([`mod@crate::evaluate`]) act through [`act`], so both draw the same way; [`crate::step`]
//! reads its statistics back with `host` too. Every device→host read goes through `host`,
//! which counts them per thread ([`host_reads`]): on a GPU each is a synchronisation, so the
//! rollout's budget (one read per environment step: the actions) is held by a test.
//!
//! Where the actions are drawn: on a CPU backend the logits are read back and [`sample`] draws
//! in f64 (bit-identical to every earlier hra run); on a GPU [`sample_on_device`] draws from the
//! same uniforms there and only the actions come back, the log-probabilities staying on the
//! device until the rollout reads them once with its values.

use std::cell::Cell;

use burn::prelude::*;
use burn::tensor::activation::{log_softmax, softmax};
use hra_nets::{ActorCritic, TrunkModule};
use rand::Rng;

/// Runs the plain-device policy on a batch of u8 observations; returns `(logits [B·A], values [B·H])`.
pub(crate) fn infer<T: TrunkModule>(
    model: &ActorCritic<T>,
    obs: &[u8],
    batch: usize,
    device: &Device,
) -> (Vec<f32>, Vec<f32>) {
    let (logits, values) = model.forward(model.obs_tensor(obs, batch, device));
    (host(logits), host(values))
}

/// Per-head values `[B·H]` of `batch` observations (concatenated u8), read in one read. On a GPU
/// they run in batches of exactly `rows` rows, the last padded with zero observations whose
/// values are dropped, so a count that changes from rollout to rollout (truncations met) meets
/// only kernel shapes already compiled and tuned; on a CPU in one batch, as
/// `infer` runs it.
pub fn values_in_batches_of<T: TrunkModule>(
    model: &ActorCritic<T>,
    obs: &[u8],
    batch: usize,
    rows: usize,
    device: &Device,
) -> Vec<f32> {
    if hra_nets::is_cpu(device) {
        return infer(model, obs, batch, device).1;
    }
    let obs_len = obs.len() / batch;
    let heads = model.num_heads();
    let mut padded = vec![0u8; rows * obs_len];
    let values: Vec<Tensor<2>> = obs
        .chunks(rows * obs_len)
        .map(|chunk| {
            padded[..chunk.len()].copy_from_slice(chunk);
            padded[chunk.len()..].fill(0);
            model.forward(model.obs_tensor(&padded, rows, device)).1
        })
        .collect();
    let mut read = host(Tensor::cat(values, 0));
    read.truncate(batch * heads);
    read
}

thread_local! {
    /// Device→host reads made by `host` on this thread.
    static HOST_READS: Cell<u64> = const { Cell::new(0) };
}

/// How many device→host reads hra-ppo has made on this thread so far (every read of a tensor
/// back to the host goes through one counted function; the trainer runs its update on one
/// thread, so the difference around a phase counts that phase's reads).
pub fn host_reads() -> u64 {
    HOST_READS.with(Cell::get)
}

/// A tensor's elements read back to the host in one read, row-major (counted, [`host_reads`]).
pub(crate) fn host<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    HOST_READS.with(|reads| reads.set(reads.get() + 1));
    t.into_data().iter::<f32>().collect()
}

/// Samples one action per row of `logits` (`[B, A]`, host memory) by inverse CDF in f64, one
/// uniform `u` from `rng` per row in row order: the first action `a` with
/// `u · Σ_j exp(x_j − max) < Σ_{j≤a} exp(x_j − max)`. Writes each row's action and its
/// log-probability `x_a − log Σ_j exp(x_j)`.
pub fn sample(
    logits: &[f32],
    num_actions: usize,
    rng: &mut impl Rng,
    actions: &mut [i64],
    logp: &mut [f32],
) {
    for (b, row) in logits.chunks_exact(num_actions).enumerate() {
        let max = row.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x as f64));
        let z: f64 = row.iter().map(|&x| (x as f64 - max).exp()).sum();
        let log_z = max + z.ln();
        let u: f64 = rng.random::<f64>() * z;
        let mut acc = 0.0;
        let mut pick = num_actions - 1;
        for (a, &x) in row.iter().enumerate() {
            acc += (x as f64 - max).exp();
            if u < acc {
                pick = a;
                break;
            }
        }
        actions[b] = pick as i64;
        logp[b] = (row[pick] as f64 - log_z) as f32;
    }
}

/// One step's actions drawn from `logits` (`[B, A]`, on the device the policy ran on), one
/// uniform from `rng` per row in row order — the same stream, whatever the backend. On a CPU
/// backend ([`hra_nets::is_cpu`]) the logits are read back (one read) and [`sample`] writes
/// `actions` and `logp`; returns `None`. On a GPU [`sample_on_device`] draws there and reads
/// only the actions (one read); `logp` is left alone and the log-probabilities are returned,
/// `[B]` on the device, for the caller to read with other tensors.
pub fn act(
    logits: Tensor<2>,
    rng: &mut impl Rng,
    actions: &mut [i64],
    logp: &mut [f32],
) -> Option<Tensor<1>> {
    let [_, num_actions] = logits.dims();
    if hra_nets::is_cpu(&logits.device()) {
        sample(&host(logits), num_actions, rng, actions, logp);
        return None;
    }
    let uniforms: Vec<f64> = actions.iter().map(|_| rng.random::<f64>()).collect();
    let (picked, logp) = sample_on_device(logits, &uniforms);
    actions.copy_from_slice(&picked);
    Some(logp)
}

/// Inverse-CDF sampling on the device, row `b` with uniform `uniforms[b]`: the action is the
/// number of cumulative softmax probabilities `≤ u_b` (at most `A − 1`), i.e. the first action
/// whose cumulative probability exceeds `u_b` — [`sample`]'s pick, computed in f32 rather than
/// f64, so a draw within rounding of a boundary may take the neighbour. Returns the actions
/// (one device→host read) and their log-probabilities `[B]`, still on the device.
///
/// # Panics
/// If `uniforms.len()` is not the number of rows.
pub fn sample_on_device(logits: Tensor<2>, uniforms: &[f64]) -> (Vec<i64>, Tensor<1>) {
    let [rows, num_actions] = logits.dims();
    assert_eq!(uniforms.len(), rows, "one uniform per row of logits");
    let device = logits.device();
    let u: Vec<f32> = uniforms.iter().map(|&u| u as f32).collect();
    let u = Tensor::<2>::from_data(TensorData::new(u, [rows, 1]), &device);
    let cdf = softmax(logits.clone(), 1).cumsum(1);
    let picked = cdf
        .lower_equal(u.expand([rows, num_actions]))
        .float()
        .sum_dim(1)
        .clamp_max((num_actions - 1) as f32); // [B, 1]
    let logp = log_softmax(logits, 1)
        .gather(1, picked.clone().int())
        .reshape([rows]);
    let actions = host(picked).into_iter().map(|a| a as i64).collect();
    (actions, logp)
}
