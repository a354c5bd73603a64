//! PPO with Horizon Regularized Advantage (docs/ARCHITECTURE.md, "The training loop"; docs/algorithms.md §1, §4.4, §5).
//!
//! * [`losses`]: the PPO losses as pure tensor functions (TV6).
//! * [`clip`]: global gradient-norm clipping over all parameters (Burn's is per tensor).
//! * [`mod@evaluate`]: play whole episodes on a level set with a policy, apart from training.
//! * [`step`]: one PPO minibatch step (forward, loss, backward, clipping, Adam) — the one the
//!   trainer runs and the benchmark times.
//! * `policy`: the plain-device policy acting, inference and action sampling (for the trainer's
//!   rollouts and for evaluation).
//! * [`trainer`]: the training loop in numbered phases, with its rollout storage, metrics and
//!   checkpoints in a file each.
//! * [`throughput`]: the training step and rollout inference of a network, timed (`hra bench`).
//! * `error`: [`PpoError`], the errors of trainer construction and training.
//! * [`config`]: the `ppo` and `advantage` config sections and the typed [`ConfigError`];
//!   [`TrainerConfig::resolve`] checks a config once into a [`ResolvedTrainer`].
//!
//! The trainer, the step, evaluation and the throughput probes are generic over the network's
//! trunk ([`hra_nets::TrunkModule`], statically dispatched): [`Trainer`] is [`TrainerOn`] on
//! hra-nets' [`hra_nets::Trunk`] (IMPALA, the MiniGrid CNN), and hra-apdac instantiates the same
//! code on the APDAC network.

#![deny(missing_docs)]

pub mod clip;
pub mod config;
mod error;
pub mod evaluate;
pub mod losses;
pub mod policy;
pub mod step;
pub mod throughput;
pub mod trainer;

pub use config::{
    AdvantageConfig, AdvantageField, ConfigError, HypConfig, PpoConfig, PpoField, RewardScaling,
    TrainerField,
};
pub use error::PpoError;
pub use evaluate::{EvalMoment, EvalSpec, evaluate, evaluate_observed};
/// The advantage vocabulary of [`AdvantageConfig`], from hra-core: the mode, HRA-Hyp's
/// parameters ([`HypConfig`] is [`Hyperbolic`]) and the types of their fields.
pub use hra_core::{AdvantageMode, GammaReading, Hyperbolic, RiemannRule};
pub use policy::host_reads;
pub use step::{Minibatch, MinibatchStats, NonFinite, PpoStep, StepInputs, StepPhases};
pub use trainer::{
    Checkpoint, PhaseTimes, ResolvedTrainer, Rollout, ScalerState, Trainer, TrainerConfig,
    TrainerOn, TrainerState, UpdateMetrics, load_policy,
};
