//! What a trainer is built from: [`TrainerConfig`] (seed, steps, the `ppo`, `advantage` and
//! `net` sections, the episode window) and its one validation, [`TrainerConfig::resolve`],
//! into a [`ResolvedTrainer`] against the environment it will train on.

use hra_core::{ResolvedHeads, RewardScaler};
use hra_envs::EnvSpec;
use hra_nets::{NetConfig, ResolvedNet};

use super::rollout::{MAX_ROLLOUT_BYTES, Rollout};
use crate::config::{ConfigError, PpoField, TrainerField};
use crate::{AdvantageConfig, PpoConfig};

/// Everything the trainer needs besides the environments and the device.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainerConfig {
    /// Run seed: network init, action sampling, minibatch shuffles and level seeds derive from it.
    pub seed: u64,
    /// Environment steps to train for (rounded down to whole updates; at least one update).
    pub total_steps: u64,
    /// PPO hyper-parameters.
    pub ppo: PpoConfig,
    /// Advantage mode and discounts.
    pub advantage: AdvantageConfig,
    /// Network.
    pub net: NetConfig,
    /// Episodes averaged for the logged return and length.
    pub episode_window: usize,
}

impl Default for TrainerConfig {
    /// The trainer of the default run, `configs/minigrid-multiroom.json`: seed 1, 1M steps, the
    /// default PPO and HRA-Avg sections, the rl-starter CNN on the 7×7 symbolic view (codes
    /// unscaled), a 100-episode window. Benches and tests start from it and change what they
    /// test; a root test holds it equal to the config file.
    fn default() -> Self {
        Self {
            seed: 1,
            total_steps: 1_000_000,
            ppo: PpoConfig::default(),
            advantage: AdvantageConfig::default(),
            net: NetConfig {
                arch: hra_nets::Arch::MinigridCnn,
                obs_scale: 1.0,
                ..NetConfig::default()
            },
            episode_window: 100,
        }
    }
}

impl TrainerConfig {
    /// Checks every field against the environment it will train on and computes what training
    /// needs: head discounts and weights, the network's shapes, the reward scaler, the number of
    /// updates. This is the only validation; [`super::TrainerOn::new`] takes the result as it is.
    ///
    /// # Errors
    /// A [`ConfigError`] naming the field ([`TrainerField`]) and the fix.
    pub fn resolve(self, env: &EnvSpec) -> Result<ResolvedTrainer, ConfigError> {
        self.ppo.check()?;
        check_rollout_memory(&self.ppo, self.advantage.gammas.len(), env.obs_len())?;
        let batch = self.ppo.batch_size() as u64;
        if self.total_steps < batch {
            return Err(ConfigError::new(
                TrainerField::TotalSteps,
                format!(
                    "{} is less than one update (ppo.num_envs × ppo.num_steps = {batch})",
                    self.total_steps
                ),
            ));
        }
        if self.episode_window == 0 {
            return Err(ConfigError::new(
                TrainerField::EpisodeWindow,
                "must be at least 1 (e.g. 100 episodes)",
            ));
        }
        let heads = self.advantage.resolve()?;
        let net = self
            .net
            .resolve(env.obs_shape, env.num_actions, heads.head_gammas.len())?;
        let scaler = self.ppo.reward_scaler()?;
        Ok(ResolvedTrainer {
            total_updates: (self.total_steps / batch) as usize,
            config: self,
            env: env.clone(),
            heads,
            net,
            scaler,
        })
    }
}

/// Refuses a rollout whose host buffers ([`Rollout::host_bytes`], `heads` heads of
/// `obs_len`-byte observations) would exceed [`MAX_ROLLOUT_BYTES`], naming the memory and the
/// fields to lower.
fn check_rollout_memory(ppo: &PpoConfig, heads: usize, obs_len: usize) -> Result<(), ConfigError> {
    let (n, t) = (ppo.num_envs, ppo.num_steps);
    let bytes = Rollout::host_bytes(t, n, heads.max(1), obs_len);
    if bytes <= MAX_ROLLOUT_BYTES {
        return Ok(());
    }
    let gib = |b: u128| b as f64 / f64::from(1u32 << 30);
    Err(ConfigError::new(
        TrainerField::Ppo(PpoField::NumEnvs),
        format!(
            "{n} envs × {t} steps (ppo.num_steps) of {obs_len}-byte observations: the rollout would need {:.1} GiB, over the {:.0} GiB limit; lower ppo.num_envs or ppo.num_steps",
            gib(bytes),
            gib(MAX_ROLLOUT_BYTES),
        ),
    ))
}

/// A [`TrainerConfig`] that passed [`TrainerConfig::resolve`], with what resolution computed.
#[derive(Debug, Clone)]
pub struct ResolvedTrainer {
    pub(super) config: TrainerConfig,
    pub(super) env: EnvSpec,
    pub(super) heads: ResolvedHeads,
    pub(super) net: ResolvedNet,
    /// The fresh reward scaler (`None` when reward scaling is off).
    pub(super) scaler: Option<RewardScaler>,
    pub(super) total_updates: usize,
}

impl ResolvedTrainer {
    /// The config as given.
    pub fn config(&self) -> &TrainerConfig {
        &self.config
    }

    /// The environment it was resolved against.
    pub fn env(&self) -> &EnvSpec {
        &self.env
    }

    /// Learned head discounts and combiner weights.
    pub fn heads(&self) -> &ResolvedHeads {
        &self.heads
    }

    /// The network's config and shapes.
    pub fn net(&self) -> &ResolvedNet {
        &self.net
    }

    /// Number of updates the run makes: `total_steps / (N·T)`, rounded down.
    pub fn total_updates(&self) -> usize {
        self.total_updates
    }
}
