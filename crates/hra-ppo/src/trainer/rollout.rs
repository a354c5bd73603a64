//! The rollout storage of one update, on the host as plain `Vec`s (burn.md §8: rollouts never
//! on the autodiff device, no per-element tensor reads), and the gathering of a minibatch from it.

use crate::step::Minibatch;

/// Host-side, time-major rollout storage (§1.4, §5.8): `[T, N]` at `t·N + n`, `[T, N, H]` at
/// `(t·N + n)·H + h`; `values` holds `T + 1` rows (row T = bootstrap).
#[derive(Debug, Clone)]
pub struct Rollout {
    /// Observations the policy acted on, `[T, N, obs_len]` u8.
    pub obs: Vec<u8>,
    /// Sampled actions `[T, N]`.
    pub actions: Vec<i64>,
    /// Their log-probabilities under the rollout policy `[T, N]`.
    pub logp: Vec<f32>,
    /// Per-head values `[T + 1, N, H]`.
    pub values: Vec<f32>,
    /// Rewards as the heads see them (scaled if enabled) `[T, N]`.
    pub rewards: Vec<f32>,
    /// `[T, N]`.
    pub terminated: Vec<bool>,
    /// `[T, N]`.
    pub truncated: Vec<bool>,
    /// Per-head values of the true final observation where truncated `[T, N, H]` (else 0).
    pub final_values: Vec<f32>,
    /// Per-head GAE advantages `[T, N, H]`.
    pub head_advantages: Vec<f32>,
    /// Per-head λ-returns (value targets) `[T, N, H]`.
    pub returns: Vec<f32>,
    /// Combined advantage before standardisation `[T, N]`.
    pub combined: Vec<f32>,
    /// Advantage the policy loss uses (standardised if `norm_adv`) `[T, N]`.
    pub policy_advantages: Vec<f32>,
}

impl Rollout {
    /// Zeroed storage for `t` steps of `n` envs, `h` heads and `obs_len`-byte observations.
    pub(super) fn new(t: usize, n: usize, h: usize, obs_len: usize) -> Self {
        Self {
            obs: vec![0; t * n * obs_len],
            actions: vec![0; t * n],
            logp: vec![0.0; t * n],
            values: vec![0.0; (t + 1) * n * h],
            rewards: vec![0.0; t * n],
            terminated: vec![false; t * n],
            truncated: vec![false; t * n],
            final_values: vec![0.0; t * n * h],
            head_advantages: vec![0.0; t * n * h],
            returns: vec![0.0; t * n * h],
            combined: vec![0.0; t * n],
            policy_advantages: vec![0.0; t * n],
        }
    }

    /// Copies the transitions `indices` (flat `t·N + n`) into `mb`, row `k` from `indices[k]`:
    /// observations, actions, log-probabilities, policy advantages, per-head values and returns.
    pub(super) fn gather(&self, indices: &[usize], mb: &mut Minibatch) {
        let (h, obs_len) = (mb.heads, mb.obs_len());
        for (k, &i) in indices.iter().enumerate() {
            mb.obs[k * obs_len..(k + 1) * obs_len]
                .copy_from_slice(&self.obs[i * obs_len..(i + 1) * obs_len]);
            mb.actions[k] = self.actions[i];
            mb.old_logp[k] = self.logp[i];
            mb.advantages[k] = self.policy_advantages[i];
            mb.old_values[k * h..(k + 1) * h].copy_from_slice(&self.values[i * h..(i + 1) * h]);
            mb.returns[k * h..(k + 1) * h].copy_from_slice(&self.returns[i * h..(i + 1) * h]);
        }
    }
}
