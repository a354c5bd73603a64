//! What an update reports: [`UpdateMetrics`] (one row of `metrics.csv`, its serde form the
//! CSV's columns) and [`PhaseTimes`] (where the update's wall-clock time went).

use std::ops::AddAssign;

use hra_envs::AchievementRates;

/// Wall-clock seconds spent in each phase of an update (or, added up, of a run).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct PhaseTimes {
    /// Stepping environments (incl. reward scaling).
    pub env_s: f64,
    /// Rollout inference (policy forward, sampling, bootstrap values).
    pub inference_s: f64,
    /// GAE, combination and standardisation.
    pub advantage_s: f64,
    /// The PPO epochs (forward, backward, clipping, Adam).
    pub update_s: f64,
}

impl AddAssign for PhaseTimes {
    fn add_assign(&mut self, other: Self) {
        self.env_s += other.env_s;
        self.inference_s += other.inference_s;
        self.advantage_s += other.advantage_s;
        self.update_s += other.update_s;
    }
}

/// One row of `metrics.csv`: what one update measured. The serde form is the CSV's columns, in
/// field order: per-head vectors become `value_loss_h0, value_loss_h1, …`, the phase times
/// their own columns (`env_s`, …), a `None` an empty cell.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct UpdateMetrics {
    /// 1-based update index.
    pub update: usize,
    /// Environment steps so far (all envs).
    pub global_step: u64,
    /// Steps per second of this process's training (wall clock): the steps taken since it
    /// started, or since it resumed from a checkpoint, over the time since then.
    pub sps: f64,
    /// Episodes finished so far.
    pub episodes: u64,
    /// Mean raw return of the last `episode_window` episodes (`None` before the first one).
    pub episode_return: Option<f64>,
    /// Mean length of the last `episode_window` episodes (`None` before the first one).
    pub episode_length: Option<f64>,
    /// Mean clipped-surrogate loss over the update's minibatches.
    pub policy_loss: f64,
    /// Mean over heads of the per-head value loss.
    pub value_loss: f64,
    /// Mean entropy.
    pub entropy: f64,
    /// Per-head value loss `[H]` (same order as the head discounts).
    #[serde(rename = "value_loss_h")]
    pub value_loss_per_head: Vec<f64>,
    /// Per-head explained variance of the rollout's values against their λ-returns `[H]`.
    #[serde(rename = "explained_variance_h")]
    pub explained_variance: Vec<f64>,
    /// CleanRL's `approx_kl` estimator, averaged over minibatches.
    pub approx_kl: f64,
    /// Fraction of ratios outside `1 ± ε`, averaged over minibatches.
    pub clip_fraction: f64,
    /// Global gradient norm before clipping, averaged over minibatches.
    pub grad_norm: f64,
    /// Learning rate used in this update.
    pub learning_rate: f64,
    /// For environments with achievements (Crafter), the Crafter score and per-achievement
    /// success rates of the episode window, as the columns `crafter_score` and
    /// `success_<achievement>` (percent); no columns for other environments.
    #[serde(serialize_with = "AchievementRates::serialize_columns")]
    pub achievements: Option<AchievementRates>,
    /// Where this update's wall-clock time went.
    pub times: PhaseTimes,
}

impl UpdateMetrics {
    /// Every field except the wall-clock ones (`sps`, `times`), as text: what the same seed on
    /// the same CPU backend reproduces, and a resumed run equals (text, so NaN equals NaN).
    pub fn deterministic_fields(&self) -> String {
        format!(
            "{:?}",
            Self {
                sps: 0.0,
                times: PhaseTimes::default(),
                ..self.clone()
            }
        )
    }
}
