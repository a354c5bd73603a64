//! [`PpoError`]: what can go wrong building a trainer and training.

use thiserror::Error;

use crate::ConfigError;

/// Errors of trainer construction and training.
#[derive(Debug, Error)]
pub enum PpoError {
    /// A config field is invalid (from [`crate::TrainerConfig::resolve`]).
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
