//! # hra-core: multi-horizon advantage math
//!
//! The advantage estimators of *Horizon Regularized Advantage* (Nafi et al., AAMAS 2024): PPO's
//! GAE uses one discount γ, one fixed horizon; HRA trains `H` value heads on one trunk, one per
//! γ_h, computes GAE(γ_h, λ) per head and feeds the policy a combination of the heads' advantages:
//!
//! * **HRA-Avg** — the mean, `A = (1/H) Σ_h A_h`;
//! * **HRA-Hyp** — a Riemann sum approximating hyperbolic discounting `1/(1 + k t)`
//!   (Fedus et al. 2019): `A = Σ_h w_h A_h`, `w_h = x_{h+1} − x_h`, `x_h = γ_h^(1/k)`, `x_{H+1} = 1`;
//! * the **multi-horizon auxiliary** ablation — all heads train, only the largest γ's advantage is
//!   used — and a **single** head (plain PPO).
//!
//! Each head regresses on its own λ-return `R_h = A_h + V_h`.
//!
//! The crate is `std` only, allocation-free on its hot paths (caller-owned output buffers) and
//! knows nothing of tensors or environments. Math is a function, not an object: slices in,
//! `&mut [f32]` out. Buffers are time-major: `[T, N]` at `t·N + n`, `[T, N, H]` at
//! `(t·N + n)·H + h` (t time, n env, h head). Terminated and truncated stay separate; truncations
//! may bootstrap from the value of the true final observation (every head).
//!
//! | module | what |
//! |---|---|
//! | [`mod@gae`] | single-γ GAE over one trajectory; multi-head GAE over a rollout |
//! | [`heads`] | validated head discounts, Fedus spacing |
//! | [`combine`] | HRA-Avg / HRA-Hyp (readings A and B, lower/upper Riemann) / largest / single |
//! | [`normalize`] | advantage standardisation, the VecNormalize-style return scaler |
//! | [`stats`] | explained variance |
//! | `cases` (feature `serde`) | the JSON case schema of `hra advantages`: parse, check by field, compute |
//!
//! Equations, edge cases and test vectors: `docs/algorithms.md` §4–§6 (in the repository); symbols:
//! `docs/notation.md`.
//!
//! # Example: HRA-Hyp advantages from plain `Vec<f32>`s
//!
//! ```
//! use hra_core::combine::{combine, resolve, Combiner, Hyperbolic};
//! use hra_core::gae::{multi_head_gae, GaeInputs};
//! use hra_core::normalize::standardize;
//!
//! // 3 heads (reading B: the list holds the heads' discounts), k = 0.1, lower Riemann sum.
//! let heads = resolve(&[0.9, 0.95, 0.99], &Combiner::Hyperbolic(Hyperbolic::new(0.1))).unwrap();
//! let gammas = heads.head_gammas.as_slice();
//!
//! // One env, T = 2 steps; values are [T + 1, N, H] (the last row bootstraps).
//! let rewards = vec![1.0f32, 0.0];
//! let terminated = vec![false, true];
//! let truncated = vec![false, false];
//! let values = vec![2.0f32, 3.0, 8.0, 1.5, 2.5, 7.5, 9.9, 9.9, 9.9];
//!
//! let (mut advantages, mut returns) = (vec![0.0f32; 6], vec![0.0f32; 6]);
//! let inputs = GaeInputs {
//!     num_envs: 1,
//!     gammas,
//!     lambda: 0.95,
//!     rewards: &rewards,
//!     terminated: &terminated,
//!     truncated: &truncated,
//!     values: &values,
//!     final_values: None,
//! };
//! multi_head_gae(&inputs, &mut advantages, &mut returns);
//! // The episode ended after t = 1, so the bootstrap row is never read: A_h[1] = 0 − V_h[1].
//! assert_eq!(&advantages[3..], &[-1.5, -2.5, -7.5]);
//!
//! let mut policy_advantage = vec![0.0f32; 2];
//! combine(&advantages, &heads.weights_f32(), &mut policy_advantage);
//! standardize(&mut policy_advantage); // once per update, over the whole rollout
//! assert!(policy_advantage[0] > policy_advantage[1]);
//! ```

#![deny(missing_docs)]

#[cfg(feature = "serde")]
pub mod cases;
pub mod combine;
mod error;
pub mod gae;
pub mod heads;
pub mod normalize;
pub mod stats;

pub use combine::{AdvantageMode, Combiner, GammaReading, Hyperbolic, ResolvedHeads, RiemannRule};
pub use error::CoreError;
pub use gae::{GaeInputs, gae, multi_head_gae};
pub use heads::HeadGammas;
pub use normalize::{RewardScaler, standardize};
