//! PPO with Horizon Regularized Advantage (docs/ARCHITECTURE.md, "The training loop"; docs/algorithms.md §1, §4.4, §5).
//!
//! * [`losses`]: the PPO losses as pure tensor functions (TV6).
//! * [`clip`]: global gradient-norm clipping over all parameters (Burn's is per tensor).
//! * [`mod@evaluate`]: play whole episodes on a level set with a policy, apart from training.
//! * [`trainer`]: time-major rollout storage and the training loop in numbered phases.
//! * [`throughput`]: the training step and rollout inference of a network, timed (`hra bench`).
//! * [`config`]: the `ppo` and `advantage` config sections and the typed [`ConfigError`];
//!   [`TrainerConfig::resolve`] checks a config once into a [`ResolvedTrainer`].

#![deny(missing_docs)]

pub mod clip;
pub mod config;
pub mod evaluate;
pub mod losses;
pub mod throughput;
pub mod trainer;

pub use config::{
    AdvantageConfig, AdvantageField, ConfigError, HypConfig, PpoConfig, PpoField, RewardScaling,
    TrainerField,
};
pub use evaluate::{EvalMoment, EvalSpec, evaluate, evaluate_observed};
/// The advantage vocabulary of [`AdvantageConfig`], from hra-core: the mode, HRA-Hyp's
/// parameters ([`HypConfig`] is [`Hyperbolic`]) and the types of their fields.
pub use hra_core::{AdvantageMode, GammaReading, Hyperbolic, RiemannRule};
pub use trainer::{
    Checkpoint, PhaseTimes, ResolvedTrainer, Rollout, ScalerState, Trainer, TrainerConfig,
    TrainerState, UpdateMetrics, load_policy,
};

use thiserror::Error;

/// Errors of trainer construction and training.
#[derive(Debug, Error)]
pub enum PpoError {
    /// A config field is invalid (from [`TrainerConfig::resolve`]).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The vector env is not the one the config was resolved against.
    #[error("the config was resolved for {expected} envs, but the vector env has {got}")]
    EnvMismatch {
        /// `N × env id` of the resolved config.
        expected: String,
        /// `N × env id` of the vector env.
        got: String,
    },
    /// A checkpoint cannot be written or does not fit this trainer.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// A loss, the gradient norm or a parameter became NaN or infinite; the update's changes
    /// are not kept in any checkpoint.
    #[error(
        "update {update}: {term} is not finite ({value}); lower ppo.learning_rate or check the rewards"
    )]
    NonFinite {
        /// The update (1-based) in which it happened.
        update: usize,
        /// Which quantity: `policy_loss`, `value_loss`, `entropy`, `grad_norm` or `parameters`.
        term: &'static str,
        /// Its value.
        value: f64,
    },
    /// An environment failed (level generation gave up).
    #[error("environment: {0}")]
    Env(#[from] hra_envs::EnvError),
}
