//! Generalized Advantage Estimation for one discount and for H discounts at once
//! (Schulman et al. 2016; algorithms.md §5).
//!
//! # Conventions
//! `r[t]`, `terminated[t]`, `truncated[t]` come from the env after the action at step `t`;
//! `V[t]` is the value of `obs[t]` for `t = 0..T`, `V[T]` the bootstrap value of the observation
//! after the last step. For one head with discount γ and trace decay λ, in reverse `t = T−1..0`:
//!
//! ```text
//! d_t      = terminated[t] ∨ truncated[t]                      (episode ended after step t)
//! V'_t     = V_final[t]   if truncated[t] ∧ ¬terminated[t] ∧ bootstrap   (true final observation)
//!          = 0            else if d_t
//!          = V[t+1]       otherwise
//! δ_t      = r[t] + γ·V'_t − V[t]
//! A_t      = δ_t + γλ(1 − d_t)·A_{t+1},        A_T = 0
//! R_t      = A_t + V[t]                         (the λ-return: the value target)
//! ```
//!
//! Termination wins where both flags are set. A done always cuts the trace, because after an
//! auto-reset `V[t+1]` belongs to the next episode. Without bootstrapping (the author's behaviour,
//! §5.3) a truncation is treated exactly like a termination.

/// Single-discount GAE over one trajectory (one env column), accumulated in f64.
///
/// Implements the recursion of the [module docs](self): `A_t = δ_t + γλ(1 − d_t)A_{t+1}`,
/// `R_t = A_t + V_t`. `final_values[t]` (the value of the true final observation) is read only
/// where `truncated[t] ∧ ¬terminated[t]`; pass `None` to treat truncation as termination.
///
/// # Panics
/// If `values.len() != T + 1` or any other slice is not of length `T = rewards.len()`.
#[allow(clippy::too_many_arguments)]
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    terminated: &[bool],
    truncated: &[bool],
    final_values: Option<&[f32]>,
    gamma: f64,
    lambda: f64,
    advantages: &mut [f32],
    returns: &mut [f32],
) {
    let steps = rewards.len();
    assert_eq!(
        values.len(),
        steps + 1,
        "gae: values must hold T + 1 entries"
    );
    assert_eq!(
        terminated.len(),
        steps,
        "gae: terminated must hold T entries"
    );
    assert_eq!(truncated.len(), steps, "gae: truncated must hold T entries");
    assert_eq!(
        advantages.len(),
        steps,
        "gae: advantages must hold T entries"
    );
    assert_eq!(returns.len(), steps, "gae: returns must hold T entries");
    if let Some(f) = final_values {
        assert_eq!(f.len(), steps, "gae: final_values must hold T entries");
    }
    let mut next_advantage = 0.0f64;
    for t in (0..steps).rev() {
        let done = terminated[t] || truncated[t];
        let next_value = match final_values {
            Some(f) if truncated[t] && !terminated[t] => f[t] as f64,
            _ if done => 0.0,
            _ => values[t + 1] as f64,
        };
        let not_done = if done { 0.0 } else { 1.0 };
        let delta = rewards[t] as f64 + gamma * next_value - values[t] as f64;
        next_advantage = delta + gamma * lambda * not_done * next_advantage;
        advantages[t] = next_advantage as f32;
        returns[t] = (next_advantage + values[t] as f64) as f32;
    }
}

/// Inputs of [`multi_head_gae`]: a time-major rollout of `T` steps over `N` envs with `H` heads.
///
/// Index convention: `[T, N]` buffers at `t·N + n`; `[T, N, H]` buffers at `(t·N + n)·H + h`;
/// `values` is `[T + 1, N, H]` (row `T` = bootstrap values).
#[derive(Debug, Clone, Copy)]
pub struct GaeInputs<'a> {
    /// Number of envs N (columns).
    pub num_envs: usize,
    /// Head discounts γ_h, `[H]` (see [`crate::HeadGammas::as_slice`]).
    pub gammas: &'a [f64],
    /// Shared trace decay λ ∈ [0, 1].
    pub lambda: f64,
    /// Rewards `[T, N]` (already scaled, if a return scaler is used).
    pub rewards: &'a [f32],
    /// Episode ended inside the MDP after step t, `[T, N]`.
    pub terminated: &'a [bool],
    /// Episode cut by a time limit after step t, `[T, N]`.
    pub truncated: &'a [bool],
    /// Per-head values `[T + 1, N, H]`.
    pub values: &'a [f32],
    /// Per-head values of the true final observation `[T, N, H]`, read only where truncated and not
    /// terminated. `Some` = bootstrap truncations; `None` = treat them as terminations.
    pub final_values: Option<&'a [f32]>,
}

impl GaeInputs<'_> {
    /// Number of time steps T.
    pub fn steps(&self) -> usize {
        self.rewards.len() / self.num_envs.max(1)
    }

    fn check(&self, advantages: &[f32], returns: &[f32]) {
        let (n, h) = (self.num_envs, self.gammas.len());
        assert!(
            n > 0 && h > 0,
            "multi_head_gae: need at least one env and one head"
        );
        assert_eq!(
            self.rewards.len() % n,
            0,
            "multi_head_gae: rewards must be [T, N]"
        );
        let steps = self.steps();
        assert_eq!(
            self.terminated.len(),
            steps * n,
            "multi_head_gae: terminated must be [T, N]"
        );
        assert_eq!(
            self.truncated.len(),
            steps * n,
            "multi_head_gae: truncated must be [T, N]"
        );
        assert_eq!(
            self.values.len(),
            (steps + 1) * n * h,
            "multi_head_gae: values must be [T+1, N, H]"
        );
        assert_eq!(
            advantages.len(),
            steps * n * h,
            "multi_head_gae: advantages must be [T, N, H]"
        );
        assert_eq!(
            returns.len(),
            steps * n * h,
            "multi_head_gae: returns must be [T, N, H]"
        );
        if let Some(f) = self.final_values {
            assert_eq!(
                f.len(),
                steps * n * h,
                "multi_head_gae: final_values must be [T, N, H]"
            );
        }
    }
}

/// Elements of one `[N, H]` row processed together: their f64 carries, discounts and env indices
/// live on the stack (3 × 512 B), and their 64 independent recursions overlap in the CPU.
const BLOCK: usize = 64;

/// GAE for every head at once over a time-major rollout, into caller-owned buffers.
///
/// For each head h (γ_h, shared λ) and env n, the recursion of the [module docs](self):
/// `δ = r[t,n] + γ_h·V'_h[t,n] − V_h[t,n]`, `A_h[t,n] = δ + γ_h·λ·(1 − d[t,n])·A_h[t+1,n]`,
/// `R_h[t,n] = A_h[t,n] + V_h[t,n]`.
///
/// Buffers are f32; the recursion runs in f64, so long λ ≈ 1 traces with γ ≈ 1 keep f32-level
/// accuracy against an f64 reference (an f32 recursion drifts past 1e-5 on 30-step traces). The
/// `[N, H]` row is cut into blocks of 64 contiguous `(n, h)` elements; each block walks backwards
/// through time with its carried `A_{t+1}` in a stack array, so nothing is allocated and the 64
/// recursions of a block are independent of each other.
///
/// # Panics
/// If a buffer's length does not match the shapes documented on [`GaeInputs`].
pub fn multi_head_gae(inputs: &GaeInputs<'_>, advantages: &mut [f32], returns: &mut [f32]) {
    inputs.check(advantages, returns);
    let GaeInputs {
        num_envs,
        gammas,
        lambda,
        rewards,
        terminated,
        truncated,
        values,
        final_values,
    } = *inputs;
    let heads = gammas.len();
    let row = num_envs * heads;
    let steps = inputs.steps();
    for block_start in (0..row).step_by(BLOCK) {
        let len = BLOCK.min(row - block_start);
        let mut env_of = [0usize; BLOCK];
        let mut gamma = [0.0f64; BLOCK];
        let mut gamma_lambda = [0.0f64; BLOCK];
        for j in 0..len {
            env_of[j] = (block_start + j) / heads;
            gamma[j] = gammas[(block_start + j) % heads];
            gamma_lambda[j] = gamma[j] * lambda;
        }
        let mut carry = [0.0f64; BLOCK];
        // Per-element episode-end masks of the current row, gathered from the per-env flags so the
        // arithmetic loop below runs over contiguous arrays without branches.
        let mut keep_bootstrap = [0.0f64; BLOCK];
        let mut keep_trace = [0.0f64; BLOCK];
        let mut from_final = [false; BLOCK];
        let mut reward = [0.0f64; BLOCK];
        for t in (0..steps).rev() {
            let at = t * row + block_start;
            for j in 0..len {
                let i = t * num_envs + env_of[j];
                let (term, trunc) = (terminated[i], truncated[i]);
                let bootstrap_final = final_values.is_some() && trunc && !term;
                from_final[j] = bootstrap_final;
                keep_bootstrap[j] = if (term || trunc) && !bootstrap_final {
                    0.0
                } else {
                    1.0
                };
                keep_trace[j] = if term || trunc { 0.0 } else { 1.0 };
                reward[j] = rewards[i] as f64;
            }
            let v_t = &values[at..at + len];
            let v_next = &values[at + row..at + row + len];
            // Where the bootstrap value comes from: V[t+1], or the true final observation's value.
            let v_final = final_values.map_or(v_next, |f| &f[at..at + len]);
            let adv = &mut advantages[at..at + len];
            let ret = &mut returns[at..at + len];
            for j in 0..len {
                let next_value = if from_final[j] { v_final[j] } else { v_next[j] } as f64;
                let v = v_t[j] as f64;
                let delta = reward[j] + gamma[j] * keep_bootstrap[j] * next_value - v;
                carry[j] = delta + gamma_lambda[j] * keep_trace[j] * carry[j];
                adv[j] = carry[j] as f32;
                ret[j] = (carry[j] + v) as f32;
            }
        }
    }
}
