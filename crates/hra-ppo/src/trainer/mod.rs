//! The PPO training loop with HRA advantages (algorithms.md §1.4, §4.4, §5).
//!
//! [`TrainerOn::update`] runs one iteration and reads top to bottom in numbered phases:
//! `1. collect` (plain-device policy copy, host-side sampling), `2. advantages (hra-core)`,
//! `3. update epochs` (autodiff device, one [`PpoStep`] per minibatch), `4. log`.
//! Rollout storage, GAE and minibatch assembly live on the host as plain `Vec`s (burn.md §8:
//! no per-element tensor reads, no `select` on large device tensors, rollouts never on autodiff).
//!
//! This file owns the trainer's state and phases 1, 2 and 4; the rest has a file each:
//! * `resolve.rs`: [`TrainerConfig`] and its one validation into a [`ResolvedTrainer`];
//! * `rollout.rs`: [`Rollout`], the time-major rollout storage, and minibatch gathering;
//! * `update.rs`: phase 3, the epochs and minibatches around [`PpoStep::run`], and their sums;
//! * `metrics.rs`: [`UpdateMetrics`] (a `metrics.csv` row) and [`PhaseTimes`];
//! * `checkpoint.rs`: [`Checkpoint`] / [`TrainerState`], [`TrainerOn::checkpoint`],
//!   [`TrainerOn::resume`] and [`load_policy`].
//!
//! The minibatch step itself is [`crate::step`]; acting and sampling are the crate's `policy`
//! module, shared with evaluation. [`TrainerOn`] is generic over the network's trunk;
//! [`Trainer`] is the one on hra-nets' [`Trunk`].

mod checkpoint;
mod metrics;
mod resolve;
mod rollout;
mod update;

use std::collections::VecDeque;
use std::time::Instant;

use burn::prelude::*;
use hra_core::{GaeInputs, ResolvedHeads, RewardScaler};
use hra_envs::{AchievementRates, AchievementTally, EpisodeStats, StepBuffers, VecEnv};
use hra_nets::{ActorCritic, Trunk, TrunkModule};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

pub use checkpoint::{Checkpoint, ScalerState, TrainerState, load_policy};
pub use metrics::{PhaseTimes, UpdateMetrics};
pub use resolve::{ResolvedTrainer, TrainerConfig};
pub use rollout::Rollout;

use crate::policy::{act, host, host_reads, infer, values_in_batches_of};
use crate::step::PpoStep;
use crate::{ConfigError, PpoError};

/// PPO + HRA trainer over a pool of environments on one Burn device, training an
/// [`ActorCritic`] on the trunk `T` (statically dispatched: one trainer's code for every network).
/// [`Trainer`] is the one on hra-nets' [`Trunk`] (IMPALA, the MiniGrid CNN);
/// `hra_apdac::ApdacTrainer` the one on the APDAC network.
///
/// ```
/// use burn::prelude::*;
/// use hra_envs::{ObsMode, VecEnv, VecEnvConfig};
/// use hra_ppo::{PpoConfig, Trainer, TrainerConfig};
///
/// // The default run (HRA-Avg over 5 heads on MultiRoom-N2-S4), shrunk to 4 envs × 16 steps.
/// let cfg = TrainerConfig {
///     ppo: PpoConfig { num_envs: 4, num_steps: 16, minibatches: 2, ..PpoConfig::default() },
///     ..TrainerConfig::default()
/// };
/// let envs = VecEnvConfig::new("MiniGrid-MultiRoom-N2-S4-v0", ObsMode::Symbolic, 4, cfg.seed);
/// let venv = VecEnv::new(&envs)?;
/// let resolved = cfg.resolve(venv.spec())?; // the one validation: heads, net shapes, scaler
/// let mut trainer = Trainer::new(resolved, venv, Device::flex())?;
/// let m = trainer.update()?; // collect 64 steps, per-head GAE, combine, PPO epochs
/// assert_eq!(m.global_step, 64);
/// assert_eq!(m.value_loss_per_head.len(), 5);
/// assert!(m.policy_loss.is_finite());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct TrainerOn<T: TrunkModule> {
    cfg: TrainerConfig,
    heads: ResolvedHeads,
    obs_len: usize,
    /// The plain device the policy acts on.
    device: Device,
    /// The network on the autodiff device, its Adam state and the minibatch step.
    learner: PpoStep<T>,
    venv: VecEnv,
    /// The vector env's step outputs; `step.obs` is what the policy acts on next.
    step: StepBuffers,
    /// This step's actions as env indices `[N]` (reused, no allocation per step).
    step_actions: Vec<usize>,
    scaler: Option<RewardScaler>,
    /// Action sampling and minibatch shuffles: `rand`'s `StdRng` algorithm (ChaCha12), named so
    /// that its position can be saved.
    rng: ChaCha12Rng,
    buf: Rollout,
    total_updates: usize,
    update: usize,
    global_step: u64,
    episodes: u64,
    recent: VecDeque<EpisodeStats>,
    /// Every training episode's achievements (Crafter's protocol); `None` for environments
    /// without achievements, or a run resumed from a checkpoint that predates the count.
    all_episodes: Option<AchievementTally>,
    /// When this process started (or resumed) training, and the step count it started from.
    started: Instant,
    started_at_step: u64,
    /// Device→host reads of the last update's rollout ([`TrainerOn::rollout_host_reads`]).
    rollout_host_reads: u64,
}

/// The trainer's random stream of a run seed.
/// The PPO trainer on hra-nets' trunks ([`Trunk`]: IMPALA and the MiniGrid CNN), the network of
/// every `algo = "ppo"` run.
pub type Trainer = TrainerOn<Trunk>;

fn trainer_rng(seed: u64) -> ChaCha12Rng {
    ChaCha12Rng::seed_from_u64(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(1))
}

impl<T: TrunkModule> TrainerOn<T> {
    /// Builds the network on `device.autodiff()` from a resolved config; `venv` (already reset,
    /// with its level sampler and seed) supplies the environments.
    ///
    /// # Errors
    /// [`PpoError::EnvMismatch`] if `venv` is not the environment the config was resolved
    /// against or has another number of envs than `ppo.num_envs`.
    pub fn new(resolved: ResolvedTrainer, venv: VecEnv, device: Device) -> Result<Self, PpoError> {
        let ResolvedTrainer {
            config: cfg,
            env,
            heads,
            net,
            scaler,
            total_updates,
        } = resolved;
        if venv.num_envs() != cfg.ppo.num_envs || venv.spec() != &env {
            return Err(PpoError::EnvMismatch {
                expected: format!("{} × {}", cfg.ppo.num_envs, env.id),
                got: format!("{} × {}", venv.num_envs(), venv.spec().id),
            });
        }
        let h = heads.head_gammas.len();
        let obs_len = env.obs_len();
        let model = ActorCritic::init(&net, cfg.seed, &device.clone().autodiff())
            .map_err(ConfigError::from)?;
        let learner = PpoStep::new(model, &cfg.ppo, &device);
        let (t, n) = (cfg.ppo.num_steps, cfg.ppo.num_envs);
        let step = StepBuffers::new(&venv);
        let all_episodes = venv
            .achievement_names()
            .map(|names| AchievementTally::new(names.len()));
        Ok(Self {
            heads,
            obs_len,
            device,
            learner,
            venv,
            step,
            step_actions: vec![0; n],
            scaler,
            rng: trainer_rng(cfg.seed),
            buf: Rollout::new(t, n, h, obs_len),
            total_updates,
            update: 0,
            global_step: 0,
            episodes: 0,
            recent: VecDeque::new(),
            all_episodes,
            started: Instant::now(),
            started_at_step: 0,
            rollout_host_reads: 0,
            cfg,
        })
    }

    /// [`TrainerConfig::resolve`] against `venv`'s spec, then [`TrainerOn::new`].
    ///
    /// # Errors
    /// [`PpoError::Config`] naming the bad field; see [`TrainerOn::new`] for the rest.
    pub fn from_config(cfg: TrainerConfig, venv: VecEnv, device: Device) -> Result<Self, PpoError> {
        let resolved = cfg.resolve(venv.spec())?;
        Self::new(resolved, venv, device)
    }

    /// Crafter's own score protocol: each achievement's success rate over **every training
    /// episode of the run so far** and the Crafter score of those rates (crafter.md §14), as
    /// Crafter's `Recorder` reports it. `None` for environments without achievements, and for a
    /// run resumed from a checkpoint written before hra counted them.
    pub fn training_achievements(&self) -> Option<AchievementRates> {
        let names = self.venv.achievement_names()?;
        Some(self.all_episodes.as_ref()?.rates(names))
    }

    /// Number of updates the run will make (`total_steps / (N·T)`).
    pub fn total_updates(&self) -> usize {
        self.total_updates
    }

    /// Updates done so far.
    pub fn updates_done(&self) -> usize {
        self.update
    }

    /// The resolved heads: learned discounts and combiner weights.
    pub fn heads(&self) -> &ResolvedHeads {
        &self.heads
    }

    /// The last rollout (after an update: its advantages and returns).
    pub fn rollout(&self) -> &Rollout {
        &self.buf
    }

    /// The current network (on the autodiff device).
    pub fn model(&self) -> &ActorCritic<T> {
        self.learner.model()
    }

    /// Replaces the network (e.g. a constant-value critic in analytic tests). The optimizer state
    /// is kept; the new module must have the same structure.
    pub fn set_model(&mut self, model: ActorCritic<T>) {
        self.learner.set_model(model);
    }

    /// A plain-device copy of the current network (no autodiff graph), e.g. for evaluation.
    pub fn policy(&self) -> ActorCritic<T> {
        self.model().valid()
    }

    /// The plain device the policy acts on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Device→host reads the last update's rollout made (0 before the first update): one per
    /// environment step (on a CPU the logits the actions are sampled from, on a GPU the actions
    /// drawn there) and one for every step's values with the bootstrap row (on a GPU with every
    /// step's log-probabilities), plus one for the true final observations' values when
    /// `ppo.bootstrap_truncation` met a truncation. On a GPU each read is a synchronisation.
    pub fn rollout_host_reads(&self) -> u64 {
        self.rollout_host_reads
    }

    /// The plain-device per-head values of a batch of observations, `[B·H]`.
    pub fn values_of(&self, obs: &[u8], batch: usize) -> Vec<f32> {
        let policy = self.model().valid();
        infer(&policy, obs, batch, &self.device).1
    }

    /// One PPO iteration: collect N×T steps, compute HRA advantages, run the epochs, log.
    ///
    /// # Errors
    /// An environment's level generator gave up ([`PpoError::Env`]), or a minibatch step's loss
    /// or gradient norm was not finite ([`PpoError::NonFinite`]; that step changed nothing).
    pub fn update(&mut self) -> Result<UpdateMetrics, PpoError> {
        let (t_len, n) = (self.cfg.ppo.num_steps, self.cfg.ppo.num_envs);
        let h = self.heads.head_gammas.len();
        let obs_len = self.obs_len;
        let (mut env_s, mut inference_s) = (0.0, 0.0);

        // 1. collect (§1.4 steps 1–2): act with a plain-device copy (burn.md G12), no autodiff graph.
        // One device→host read per step (on a CPU the logits, on a GPU the actions drawn there:
        // `act`); the values — and on a GPU the log-probabilities — stay on the device and are
        // read once, with the bootstrap row, after the last step.
        let reads_before = host_reads();
        let policy = self.model().valid();
        let mut step_values: Vec<Tensor<2>> = Vec::with_capacity(t_len + 1);
        let mut step_logp: Vec<Tensor<1>> = Vec::new(); // GPU only: `act` left them there
        let mut dones = vec![false; n];
        let mut pending_final: Vec<(usize, usize)> = Vec::new(); // (t, env) truncations to bootstrap
        let mut final_obs: Vec<u8> = Vec::new();
        for t in 0..t_len {
            let clock = Instant::now();
            let row = t * n;
            self.buf.obs[row * obs_len..(row + n) * obs_len].copy_from_slice(&self.step.obs);
            let (logits, values) =
                policy.forward(policy.obs_tensor(&self.step.obs, n, &self.device));
            step_values.push(values);
            step_logp.extend(act(
                logits,
                &mut self.rng,
                &mut self.buf.actions[row..row + n],
                &mut self.buf.logp[row..row + n],
            ));
            inference_s += clock.elapsed().as_secs_f64();

            let clock = Instant::now();
            for (a, &sampled) in self
                .step_actions
                .iter_mut()
                .zip(&self.buf.actions[row..row + n])
            {
                *a = sampled as usize;
            }
            self.venv.step(&self.step_actions, self.step.out())?;
            self.buf.terminated[row..row + n].copy_from_slice(&self.step.terminated);
            self.buf.truncated[row..row + n].copy_from_slice(&self.step.truncated);
            for (i, done) in dones.iter_mut().enumerate() {
                let (term, trunc) = (self.step.terminated[i], self.step.truncated[i]);
                *done = term || trunc;
                if self.cfg.ppo.bootstrap_truncation && trunc && !term {
                    pending_final.push((t, i));
                    final_obs
                        .extend_from_slice(&self.step.final_obs[i * obs_len..(i + 1) * obs_len]);
                }
            }
            let rewards = &mut self.buf.rewards[row..row + n];
            match self.scaler.as_mut() {
                Some(s) => s.scale(&self.step.rewards, &dones, rewards),
                None => rewards.copy_from_slice(&self.step.rewards),
            }
            env_s += clock.elapsed().as_secs_f64();
        }
        let clock = Instant::now();
        // Bootstrap V(obs[T]) with the same (pre-update) parameters (§5.2), then every step's
        // values in one read: `[T + 1, N, H]` row-major, the rollout's layout — on a GPU followed
        // by every step's log-probabilities, `[T, N]`, in the same read.
        let (_, last) = policy.forward(policy.obs_tensor(&self.step.obs, n, &self.device));
        step_values.push(last);
        let values = Tensor::cat(step_values, 0);
        if step_logp.is_empty() {
            self.buf.values.copy_from_slice(&host(values));
        } else {
            let values_len = self.buf.values.len();
            let read = host(Tensor::cat(
                vec![values.reshape([values_len]), Tensor::cat(step_logp, 0)],
                0,
            ));
            self.buf.values.copy_from_slice(&read[..values_len]);
            self.buf.logp.copy_from_slice(&read[values_len..]);
        }
        // V_i(true final obs) for every head, for time-limit bootstrapping (§5.3).
        self.buf.final_values.fill(0.0);
        if !pending_final.is_empty() {
            let fv =
                values_in_batches_of(&policy, &final_obs, pending_final.len(), n, &self.device);
            for (k, &(t, i)) in pending_final.iter().enumerate() {
                let at = (t * n + i) * h;
                self.buf.final_values[at..at + h].copy_from_slice(&fv[k * h..(k + 1) * h]);
            }
        }
        drop(policy);
        inference_s += clock.elapsed().as_secs_f64();
        self.rollout_host_reads = host_reads() - reads_before;
        for ep in self.venv.drain_episodes() {
            self.episodes += 1;
            self.recent.push_back(ep);
            if let Some(tally) = self.all_episodes.as_mut() {
                tally.add(&ep);
            }
            if self.recent.len() > self.cfg.episode_window.max(1) {
                self.recent.pop_front();
            }
        }
        self.global_step += (t_len * n) as u64;

        // 2. advantages (hra-core): per-head GAE(γ_i, λ), combine, standardise once (§5.5).
        let clock = Instant::now();
        let inputs = GaeInputs {
            num_envs: n,
            gammas: self.heads.head_gammas.as_slice(),
            lambda: f64::from(self.cfg.ppo.gae_lambda),
            rewards: &self.buf.rewards,
            terminated: &self.buf.terminated,
            truncated: &self.buf.truncated,
            values: &self.buf.values,
            final_values: self
                .cfg
                .ppo
                .bootstrap_truncation
                .then_some(&self.buf.final_values[..]),
        };
        hra_core::multi_head_gae(
            &inputs,
            &mut self.buf.head_advantages,
            &mut self.buf.returns,
        );
        hra_core::combine::combine(
            &self.buf.head_advantages,
            &self.heads.weights_f32(),
            &mut self.buf.combined,
        );
        self.buf
            .policy_advantages
            .copy_from_slice(&self.buf.combined);
        if self.cfg.ppo.norm_adv {
            hra_core::standardize(&mut self.buf.policy_advantages);
        }
        let advantage_s = clock.elapsed().as_secs_f64();

        // 3. update epochs (§1.4 step 5): fresh permutation per epoch, minibatches built on the host.
        let clock = Instant::now();
        let (lr, sums) = self.update_epochs()?;
        let update_s = clock.elapsed().as_secs_f64();
        self.update += 1;

        // 4. log
        let values_t = &self.buf.values[..t_len * n * h];
        let explained_variance = (0..h)
            .map(|k| hra_core::stats::explained_variance_of_head(values_t, &self.buf.returns, h, k))
            .collect();
        let (ret_mean, len_mean) = if self.recent.is_empty() {
            (None, None)
        } else {
            let k = self.recent.len() as f64;
            (
                Some(self.recent.iter().map(|e| e.episode_return).sum::<f64>() / k),
                Some(self.recent.iter().map(|e| e.length as f64).sum::<f64>() / k),
            )
        };
        Ok(UpdateMetrics {
            update: self.update,
            global_step: self.global_step,
            sps: (self.global_step - self.started_at_step) as f64
                / self.started.elapsed().as_secs_f64().max(1e-9),
            episodes: self.episodes,
            episode_return: ret_mean,
            episode_length: len_mean,
            policy_loss: sums.mean(sums.policy_loss),
            value_loss: sums.mean(sums.value_loss),
            entropy: sums.mean(sums.entropy),
            value_loss_per_head: sums
                .value_loss_per_head
                .iter()
                .map(|&s| sums.mean(s))
                .collect(),
            explained_variance,
            approx_kl: sums.mean(sums.approx_kl),
            clip_fraction: sums.mean(sums.clip_fraction),
            grad_norm: sums.mean(sums.grad_norm),
            learning_rate: lr,
            achievements: self
                .venv
                .achievement_names()
                .map(|names| AchievementRates::of(names, &self.recent)),
            times: PhaseTimes {
                env_s,
                inference_s,
                advantage_s,
                update_s,
            },
        })
    }
}
