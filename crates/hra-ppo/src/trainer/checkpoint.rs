//! A trainer's saved state: [`Checkpoint`] ([`TrainerState`] plus the network and Adam as
//! burnpack bytes), written by [`TrainerOn::checkpoint`] between updates and continued from by
//! [`TrainerOn::resume`] as if the run had never stopped; [`load_policy`] reads a checkpoint's
//! network alone (`hra eval`).

use std::time::Instant;

use burn::prelude::*;
use hra_envs::{AchievementTally, EpisodeStats, VecEnv, VecEnvState};
use hra_nets::{ActorCritic, TrunkModule};
use serde::{Deserialize, Serialize};

use super::{ResolvedTrainer, TrainerOn};
use crate::{ConfigError, PpoError};

/// The network of a checkpoint on a plain `device`, built from `resolved` (e.g. for `hra eval`).
///
/// # Errors
/// [`PpoError::Checkpoint`] if the bytes are not a network record or the record does not fit
/// the resolved network (another architecture, other shapes).
pub fn load_policy<T: TrunkModule>(
    resolved: &ResolvedTrainer,
    model: &[u8],
    device: &Device,
) -> Result<ActorCritic<T>, PpoError> {
    let net = ActorCritic::init(resolved.net(), resolved.config().seed, device)
        .map_err(ConfigError::from)?;
    with_record(net, model)
}

/// `model` with the parameters of a network record's bytes (`Module::into_record`).
fn with_record<T: TrunkModule>(
    model: ActorCritic<T>,
    record: &[u8],
) -> Result<ActorCritic<T>, PpoError> {
    let record =
        burn::store::ModuleRecord::from_bytes(burn::tensor::Bytes::from_bytes_vec(record.to_vec()))
            .map_err(|e| PpoError::Checkpoint(format!("the network record is unreadable: {e}")))?;
    model
        .try_load_record(record)
        .map_err(|e| PpoError::Checkpoint(format!("the network does not fit this config: {e}")))
}

/// Everything besides the network and the optimizer that a run needs to continue exactly
/// (serde form, for checkpoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainerState {
    /// Updates done.
    pub update: usize,
    /// Environment steps done.
    pub global_step: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Position (in 32-bit words) of the trainer's ChaCha12 stream, whose seed derives from
    /// the run seed.
    pub rng_word_pos: u64,
    /// Reward scaler statistics and per-env running returns (`None` when scaling is off).
    pub scaler: Option<ScalerState>,
    /// The episode window behind the logged return and length, oldest first.
    pub recent: Vec<EpisodeStats>,
    /// Achievement unlocks over every training episode so far (environments with achievements;
    /// absent in checkpoints written before hra counted them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub achievement_tally: Option<AchievementTally>,
    /// The training environments.
    pub envs: VecEnvState,
}

/// A [`hra_core::RewardScaler`]'s state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScalerState {
    /// Running mean of the discounted return.
    pub mean: f64,
    /// Its running variance.
    pub var: f64,
    /// Its running count.
    pub count: f64,
    /// Per-env running discounted returns.
    pub returns: Vec<f64>,
}

/// A trainer's full state: [`TrainerState`] plus the network and the Adam moments as burnpack
/// bytes (`Module::into_record`, `ModuleOptimizer::into_bytes`).
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// Counters, RNG position, scaler, episode window, environments.
    pub state: TrainerState,
    /// The network.
    pub model: Vec<u8>,
    /// The optimizer.
    pub optim: Vec<u8>,
}

impl<T: TrunkModule> TrainerOn<T> {
    /// Everything needed to continue this run exactly (between updates).
    ///
    /// # Errors
    /// [`PpoError::Checkpoint`] if Burn cannot serialise the network or the optimizer.
    pub fn checkpoint(&self) -> Result<Checkpoint, PpoError> {
        let model = self
            .model()
            .clone()
            .into_record()
            .into_bytes()
            .map_err(|e| PpoError::Checkpoint(format!("serialising the network: {e}")))?;
        let optim = self
            .learner
            .optimizer()
            .into_bytes()
            .map_err(|e| PpoError::Checkpoint(format!("serialising the optimizer: {e}")))?;
        let rng_word_pos = u64::try_from(self.rng.get_word_pos())
            .map_err(|_| PpoError::Checkpoint("the RNG position exceeds 2^64 words".into()))?;
        Ok(Checkpoint {
            state: TrainerState {
                update: self.update,
                global_step: self.global_step,
                episodes: self.episodes,
                rng_word_pos,
                scaler: self.scaler.as_ref().map(|s| ScalerState {
                    mean: s.stats().mean,
                    var: s.stats().var,
                    count: s.stats().count,
                    returns: s.running_returns().to_vec(),
                }),
                recent: self.recent.iter().copied().collect(),
                achievement_tally: self.all_episodes.clone(),
                envs: self.venv.state(),
            },
            model: model.to_vec(),
            optim: optim.to_vec(),
        })
    }

    /// A trainer that continues from `checkpoint` as if it had never stopped: [`TrainerOn::new`],
    /// then the network, optimizer, RNG position, counters, scaler, episode window and
    /// environments of the checkpoint.
    ///
    /// # Errors
    /// [`PpoError::Checkpoint`] naming what does not fit (another network, another number of
    /// envs, a replay that differs); see [`TrainerOn::new`] for the rest.
    pub fn resume(
        resolved: ResolvedTrainer,
        venv: VecEnv,
        device: Device,
        checkpoint: &Checkpoint,
    ) -> Result<Self, PpoError> {
        let mut t = Self::new(resolved, venv, device)?;
        let bad =
            |what: &str, e: &dyn std::fmt::Display| PpoError::Checkpoint(format!("{what}: {e}"));
        let model = with_record(t.model().clone(), &checkpoint.model)?;
        t.learner.set_model(model);
        t.learner
            .load_optimizer(checkpoint.optim.clone())
            .map_err(|e| bad("the optimizer record is unreadable", &e))?;
        let s = &checkpoint.state;
        if s.update > t.total_updates {
            return Err(PpoError::Checkpoint(format!(
                "the checkpoint is at update {} of a run of {} updates",
                s.update, t.total_updates
            )));
        }
        t.update = s.update;
        t.global_step = s.global_step;
        t.started = Instant::now();
        t.started_at_step = s.global_step;
        t.episodes = s.episodes;
        t.rng.set_word_pos(u128::from(s.rng_word_pos));
        match (t.scaler.as_mut(), &s.scaler) {
            (Some(scaler), Some(saved))
                if saved.returns.len() == scaler.running_returns().len() =>
            {
                scaler.restore(
                    hra_core::normalize::RunningMeanStd {
                        mean: saved.mean,
                        var: saved.var,
                        count: saved.count,
                    },
                    &saved.returns,
                );
            }
            (None, None) => {}
            _ => {
                return Err(PpoError::Checkpoint(
                    "the reward scaler's state does not match ppo.reward_scaling / ppo.num_envs"
                        .into(),
                ));
            }
        }
        t.recent = s.recent.iter().copied().collect();
        t.all_episodes = match (&s.achievement_tally, t.all_episodes.take()) {
            (Some(saved), Some(fresh))
                if saved.unlocked.len() == fresh.unlocked.len() && saved.episodes == s.episodes =>
            {
                Some(saved.clone())
            }
            (None, fresh) if s.episodes == 0 => fresh,
            // Written before hra counted every training episode: the count is unknown.
            (None, _) => None,
            (Some(_), _) => {
                return Err(PpoError::Checkpoint(
                    "the checkpoint's achievement tally does not match this environment's achievements or its episode count"
                        .into(),
                ));
            }
        };
        t.venv
            .restore(&s.envs)
            .map_err(|e| bad("the environments do not replay", &e))?;
        t.venv.observe(&mut t.step.obs);
        Ok(t)
    }
}
