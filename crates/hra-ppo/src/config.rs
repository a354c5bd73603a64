//! The `ppo` and `advantage` config sections, and the typed errors that name their fields.
//!
//! Checking happens once, in [`crate::TrainerConfig::resolve`]; a [`ConfigError`] names the
//! field by type ([`TrainerField`]) and says the fix. Front ends map the field to their own
//! spelling (the `hra` binary: its JSON paths).
//!
//! The `advantage` section speaks hra-core's vocabulary: its mode is [`AdvantageMode`] and its
//! `hyp` is [`Hyperbolic`], by their serde forms (hra-core's `serde` feature), so the names a
//! config uses and the map onto a [`Combiner`] have one owner, [`AdvantageMode`].

use hra_core::{AdvantageMode, Combiner, CoreError, Hyperbolic, ResolvedHeads};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// PPO hyper-parameters (algorithms.md §1.1, §1.4, §1.7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoConfig {
    /// Parallel environments N.
    pub num_envs: usize,
    /// Rollout length T; the batch is N × T transitions.
    pub num_steps: usize,
    /// Passes over each batch (author: 3 for PPO).
    pub epochs: usize,
    /// Minibatches per epoch; must divide N × T (fresh permutation each epoch, drop-last never needed).
    pub minibatches: usize,
    /// Adam learning rate (author: 5e-4, constant).
    pub learning_rate: f64,
    /// Linearly anneal the learning rate to 0 over the run (CleanRL); the author does not.
    pub anneal_lr: bool,
    /// Adam epsilon (author: 1e-5; PyTorch default 1e-8 would differ).
    pub adam_eps: f64,
    /// PPO ratio clip ε (0.2).
    pub clip_coef: f32,
    /// Clip the value loss around the old values with the same ε (author: yes).
    pub clip_value_loss: bool,
    /// Weight of the (already 0.5-scaled) value loss in the total (0.5).
    pub vf_coef: f32,
    /// Entropy bonus weight (0.01).
    pub ent_coef: f32,
    /// Global gradient-norm clip over all parameters (0.5).
    pub max_grad_norm: f32,
    /// GAE λ shared by every head (0.95).
    pub gae_lambda: f32,
    /// Standardise the combined advantage once per update over the whole rollout (author: yes).
    pub norm_adv: bool,
    /// Bootstrap truncated episodes from the true final observation (not the author's behaviour,
    /// §5.3); `false` = every done is terminal.
    pub bootstrap_truncation: bool,
    /// Running-return reward scaling (baselines VecNormalize, §1.2).
    pub reward_scaling: RewardScaling,
}

impl Default for PpoConfig {
    /// The PPO section of `configs/minigrid-multiroom.json`: the author's values (§1.1, §1.7:
    /// 16 envs × 128 steps, Adam eps 1e-5, clip 0.2, value clipping, reward clip ±1) with the
    /// PyTorch peer's 4 epochs × 4 minibatches.
    fn default() -> Self {
        Self {
            num_envs: 16,
            num_steps: 128,
            epochs: 4,
            minibatches: 4,
            learning_rate: 5e-4,
            anneal_lr: false,
            adam_eps: 1e-5,
            clip_coef: 0.2,
            clip_value_loss: true,
            vf_coef: 0.5,
            ent_coef: 0.01,
            max_grad_norm: 0.5,
            gae_lambda: 0.95,
            norm_adv: true,
            bootstrap_truncation: false,
            reward_scaling: RewardScaling {
                enabled: true,
                gamma: 0.99,
                clip: 1.0,
                epsilon: 1e-8,
            },
        }
    }
}

/// Reward scaling by the running discounted return's standard deviation (§1.2, TV7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardScaling {
    /// Off = raw rewards reach the heads.
    pub enabled: bool,
    /// The scaler's own γ (0.99), independent of the heads' γ_i.
    pub gamma: f64,
    /// Clip of the scaled reward: 10 (Procgen) or 1 (the author's MiniGrid/Crafter pipeline).
    pub clip: f64,
    /// ε under the square root (1e-8).
    pub epsilon: f64,
}

impl PpoConfig {
    /// Transitions per update, N × T. It cannot overflow once [`crate::TrainerConfig::resolve`]
    /// accepted the config (which computes it with [`PpoConfig::checked_batch_size`]).
    pub fn batch_size(&self) -> usize {
        self.num_envs * self.num_steps
    }

    /// N × T, or `None` when it overflows `usize`.
    pub fn checked_batch_size(&self) -> Option<usize> {
        self.num_envs.checked_mul(self.num_steps)
    }

    /// Minibatch size (batch / minibatches).
    pub fn minibatch_size(&self) -> usize {
        self.batch_size() / self.minibatches.max(1)
    }

    /// Checks every field but `reward_scaling` (which [`crate::TrainerConfig::resolve`] checks
    /// by building the scaler it keeps).
    pub(crate) fn check(&self) -> Result<(), ConfigError> {
        let bad = |field: PpoField, problem: String| Err(ConfigError::ppo(field, problem));
        for (field, v) in [
            (PpoField::NumEnvs, self.num_envs),
            (PpoField::NumSteps, self.num_steps),
            (PpoField::Epochs, self.epochs),
            (PpoField::Minibatches, self.minibatches),
        ] {
            if v == 0 {
                return bad(field, "must be at least 1".into());
            }
        }
        let Some(batch) = self.checked_batch_size() else {
            return bad(
                PpoField::NumEnvs,
                format!(
                    "{} envs × {} steps (ppo.num_steps) overflow the address space; lower ppo.num_envs or ppo.num_steps",
                    self.num_envs, self.num_steps
                ),
            );
        };
        if !batch.is_multiple_of(self.minibatches) {
            let divisors: Vec<String> = (1..=batch.min(64))
                .filter(|d| batch.is_multiple_of(*d))
                .map(|d| d.to_string())
                .collect();
            return bad(
                PpoField::Minibatches,
                format!(
                    "{} does not divide the batch num_envs × num_steps = {batch}; use a divisor such as {}",
                    self.minibatches,
                    divisors.join(", ")
                ),
            );
        }
        for (field, v) in [
            (PpoField::LearningRate, self.learning_rate),
            (PpoField::AdamEps, self.adam_eps),
            (PpoField::ClipCoef, f64::from(self.clip_coef)),
            (PpoField::MaxGradNorm, f64::from(self.max_grad_norm)),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(field, format!("{v} must be a positive number"));
            }
        }
        if !(0.0..=1.0).contains(&self.gae_lambda) {
            return bad(
                PpoField::GaeLambda,
                format!("{} must lie in [0, 1]", self.gae_lambda),
            );
        }
        for (field, v) in [
            (PpoField::VfCoef, self.vf_coef),
            (PpoField::EntCoef, self.ent_coef),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(field, format!("{v} must be a non-negative number"));
            }
        }
        Ok(())
    }

    /// The reward scaler of this config for `num_envs` envs (`None` when disabled).
    pub(crate) fn reward_scaler(&self) -> Result<Option<hra_core::RewardScaler>, ConfigError> {
        if !self.reward_scaling.enabled {
            return Ok(None);
        }
        let r = &self.reward_scaling;
        hra_core::RewardScaler::new(self.num_envs, r.gamma, r.clip, r.epsilon)
            .map(Some)
            .map_err(|e| {
                let problem = match e {
                    CoreError::GammaOutOfRange { value, .. } => {
                        format!("gamma = {value}: must lie in [0, 1) (author: 0.99)")
                    }
                    other => other.to_string(),
                };
                ConfigError::ppo(PpoField::RewardScaling, problem)
            })
    }
}

/// A field of [`PpoConfig`], as errors name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PpoField {
    /// [`PpoConfig::num_envs`].
    NumEnvs,
    /// [`PpoConfig::num_steps`].
    NumSteps,
    /// [`PpoConfig::epochs`].
    Epochs,
    /// [`PpoConfig::minibatches`].
    Minibatches,
    /// [`PpoConfig::learning_rate`].
    LearningRate,
    /// [`PpoConfig::adam_eps`].
    AdamEps,
    /// [`PpoConfig::clip_coef`].
    ClipCoef,
    /// [`PpoConfig::max_grad_norm`].
    MaxGradNorm,
    /// [`PpoConfig::gae_lambda`].
    GaeLambda,
    /// [`PpoConfig::vf_coef`].
    VfCoef,
    /// [`PpoConfig::ent_coef`].
    EntCoef,
    /// [`PpoConfig::reward_scaling`].
    RewardScaling,
}

impl PpoField {
    /// The field's name (as in [`PpoConfig`]'s serde form).
    pub fn name(self) -> &'static str {
        match self {
            Self::NumEnvs => "num_envs",
            Self::NumSteps => "num_steps",
            Self::Epochs => "epochs",
            Self::Minibatches => "minibatches",
            Self::LearningRate => "learning_rate",
            Self::AdamEps => "adam_eps",
            Self::ClipCoef => "clip_coef",
            Self::MaxGradNorm => "max_grad_norm",
            Self::GaeLambda => "gae_lambda",
            Self::VfCoef => "vf_coef",
            Self::EntCoef => "ent_coef",
            Self::RewardScaling => "reward_scaling",
        }
    }
}

/// A field of [`AdvantageConfig`], as errors name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdvantageField {
    /// [`AdvantageConfig::gammas`].
    Gammas,
    /// [`Hyperbolic::k`] (under [`AdvantageConfig::hyp`]).
    HypK,
}

impl AdvantageField {
    /// The field's path inside [`AdvantageConfig`] (serde form).
    pub fn name(self) -> &'static str {
        match self {
            Self::Gammas => "gammas",
            Self::HypK => "hyp.k",
        }
    }
}

/// A field of [`crate::TrainerConfig`], as errors name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrainerField {
    /// [`crate::TrainerConfig::total_steps`].
    TotalSteps,
    /// [`crate::TrainerConfig::episode_window`].
    EpisodeWindow,
    /// A field of [`crate::TrainerConfig::ppo`].
    Ppo(PpoField),
    /// A field of [`crate::TrainerConfig::advantage`].
    Advantage(AdvantageField),
    /// A field of [`crate::TrainerConfig::net`].
    Net(hra_nets::NetField),
}

impl std::fmt::Display for TrainerField {
    /// The Rust path inside [`crate::TrainerConfig`], e.g. `ppo.minibatches`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TotalSteps => f.write_str("total_steps"),
            Self::EpisodeWindow => f.write_str("episode_window"),
            Self::Ppo(p) => write!(f, "ppo.{}", p.name()),
            Self::Advantage(a) => write!(f, "advantage.{}", a.name()),
            Self::Net(n) => write!(f, "net.{}", n.name()),
        }
    }
}

/// An invalid [`crate::TrainerConfig`]: the field (by type), what is wrong, and the fix.
#[derive(Debug, Clone, Error, PartialEq)]
#[error("{field}: {problem}")]
pub struct ConfigError {
    /// The offending field.
    pub field: TrainerField,
    /// What is wrong and how to fix it (without the field's name).
    pub problem: String,
}

impl ConfigError {
    pub(crate) fn new(field: TrainerField, problem: impl Into<String>) -> Self {
        Self {
            field,
            problem: problem.into(),
        }
    }

    fn ppo(field: PpoField, problem: impl Into<String>) -> Self {
        Self::new(TrainerField::Ppo(field), problem)
    }

    fn advantage(field: AdvantageField, problem: impl Into<String>) -> Self {
        Self::new(TrainerField::Advantage(field), problem)
    }
}

impl From<hra_nets::NetError> for ConfigError {
    fn from(e: hra_nets::NetError) -> Self {
        Self::new(TrainerField::Net(e.field), e.problem)
    }
}

/// The `advantage.hyp` section (HRA-Hyp's options): hra-core's [`Hyperbolic`] itself, read and
/// written by its serde form (`k`, `gammas_are`, `riemann`, `normalize`); its default is the
/// paper's PPO setting under reading B (k = 0.1, lower Riemann sum, raw weights, §4.4).
pub type HypConfig = Hyperbolic;

/// The `advantage` section: hra-core's vocabulary ([`AdvantageMode`], [`Hyperbolic`]) with the
/// configured discounts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdvantageConfig {
    /// `ppo`, `hra-avg`, `hra-hyp` or `multi-horizon-aux`.
    pub mode: AdvantageMode,
    /// Configured discounts, strictly ascending in [0, 1) (one for `ppo`).
    pub gammas: Vec<f64>,
    /// Used by `hra-hyp` only.
    pub hyp: HypConfig,
}

impl Default for AdvantageConfig {
    /// The default run's `advantage` section: HRA-Avg over γ = 0.90, 0.95, 0.97, 0.98, 0.99.
    fn default() -> Self {
        Self {
            mode: AdvantageMode::HraAvg,
            gammas: vec![0.9, 0.95, 0.97, 0.98, 0.99],
            hyp: HypConfig::default(),
        }
    }
}

impl AdvantageConfig {
    /// The hra-core combiner of this mode ([`AdvantageMode::combiner`]).
    pub fn combiner(&self) -> Combiner {
        self.mode.combiner(self.hyp)
    }

    /// Head discounts and weights (hra-core `resolve`).
    ///
    /// # Errors
    /// A [`ConfigError`] naming `advantage.gammas` or `advantage.hyp.k`.
    pub fn resolve(&self) -> Result<ResolvedHeads, ConfigError> {
        if self.mode == AdvantageMode::Ppo && self.gammas.len() != 1 {
            return Err(ConfigError::advantage(
                AdvantageField::Gammas,
                format!(
                    "mode `ppo` trains one head and needs exactly one discount (e.g. [0.99]), got {}",
                    self.gammas.len()
                ),
            ));
        }
        hra_core::combine::resolve(&self.gammas, &self.combiner()).map_err(|e| match e {
            CoreError::ExponentOutOfRange(k) => ConfigError::advantage(
                AdvantageField::HypK,
                format!("{k}: the hyperbolic exponent must be > 0 (paper: 0.1 for PPO)"),
            ),
            CoreError::EmptyGammas => ConfigError::advantage(
                AdvantageField::Gammas,
                "give at least one discount, e.g. [0.99]",
            ),
            CoreError::GammaOutOfRange { index, value } => ConfigError::advantage(
                AdvantageField::Gammas,
                format!("entry {index} is {value}; each discount must lie in [0, 1)"),
            ),
            CoreError::GammasNotAscending { index } => ConfigError::advantage(
                AdvantageField::Gammas,
                format!(
                    "entry {index} is not above the one before; discounts must be strictly ascending (sort the list, drop duplicates)"
                ),
            ),
            other => ConfigError::advantage(AdvantageField::Gammas, other.to_string()),
        })
    }
}
