//! [`VecEnv`]: N environments stepped together into caller-owned buffers.
//!
//! # Buffers (index letter n = env)
//! Every buffer is owned by the caller and reused across steps; `VecEnv` allocates nothing per
//! step (finished-episode records go into a `Vec` whose capacity is reserved up front and only
//! grows if the caller never drains it). On the parallel path the only allocations are rayon's
//! own job-queue blocks, about one per 60 steps (both measured in `tests/vec_env_alloc.rs`).
//! - `obs`: `[N, obs_len]` u8, env `n`'s observation at `n * obs_len ..`.
//! - `rewards`: `[N]` f32; `terminated`, `truncated`: `[N]` bool, kept apart.
//! - `final_obs`: `[N, obs_len]` u8, see below.
//!
//! # Auto-reset (same step)
//! When env `n` ends an episode in `step` (`terminated || truncated`):
//! 1. `rewards[n]`, `terminated[n]`, `truncated[n]` describe the transition that ended it;
//! 2. the true last observation of the episode is written to row `n` of `final_obs` (use it to
//!    bootstrap `V(s_T)` when `truncated[n] && !terminated[n]`);
//! 3. the env is reset at once to the next level of its [`LevelStream`], and row `n` of `obs`
//!    holds the first observation of the new episode, which is what the policy acts on next.
//!
//! Rows of `final_obs` whose env did not finish are left untouched. This differs from gymnasium
//! 1.x's default NEXT_STEP mode (minigrid.md §5), where the reset happens on the following call
//! and costs one dummy transition; here no transition is wasted and none is fake.
//!
//! # Threads
//! With `threads > 1` the envs can be split into `threads` contiguous chunks stepped in parallel
//! on a private rayon pool; otherwise they are stepped in order on the calling thread. Each env
//! only touches its own state and rows, so results are bit-identical for every thread count and
//! either way of stepping. Handing work to the pool costs a few microseconds per call, so it pays
//! only once a thread's share of a step is well above that (a MiniGrid env step is ~0.15 µs
//! symbolic and ~0.4 µs RGB; a Crafter step is tens of µs). When to go parallel:
//! - `min_envs_per_thread = 0` (the default, "when it pays"): the VecEnv times its steps and runs
//!   in parallel while one thread's share of a step is estimated at ≥ [`PARALLEL_MIN_SHARE`];
//! - `min_envs_per_thread = k ≥ 1`: in parallel whenever every thread gets at least `k` envs.
//!
//! # Levels
//! Env `n` draws its reset seeds from `config.levels.stream(config.seed, n)`; see
//! [`crate::levels`].

use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::levels::{LevelSampler, LevelStream};
use crate::{Env, EnvError, EnvSpec, ObsMode};

/// With `min_envs_per_thread = 0`, step in parallel while one thread's share of a step is
/// estimated to take at least this long (about ten times the cost of a hand-off to the pool).
pub const PARALLEL_MIN_SHARE: Duration = Duration::from_micros(50);

/// How to build a [`VecEnv`].
#[derive(Debug, Clone, PartialEq)]
pub struct VecEnvConfig {
    /// Registered env id (see [`crate::registered_ids`]).
    pub env_id: String,
    /// Observation mode of every env.
    pub obs_mode: ObsMode,
    /// How Procgen envs draw (see [`crate::Art`]).
    pub art: crate::Art,
    /// Number of envs N (> 0).
    pub num_envs: usize,
    /// Run seed; every env's level stream derives from it.
    pub seed: u64,
    /// Which levels to play.
    pub levels: LevelSampler,
    /// Worker threads: 1 = step on the calling thread, 0 = rayon's default (one per core).
    pub threads: usize,
    /// 0: step in parallel when timing says it pays (see the [module docs](self)); `k ≥ 1`:
    /// whenever every thread gets at least `k` envs.
    pub min_envs_per_thread: usize,
}

impl VecEnvConfig {
    /// N envs of `env_id` on unbounded train levels, one thread, parallelism decided by timing
    /// (`min_envs_per_thread = 0`) once `threads` is raised.
    pub fn new(env_id: &str, obs_mode: ObsMode, num_envs: usize, seed: u64) -> Self {
        Self {
            env_id: env_id.to_string(),
            obs_mode,
            art: crate::Art::Hra,
            num_envs,
            seed,
            levels: LevelSampler::train(0, 0).expect("0..2^63 is a valid train range"),
            threads: 1,
            min_envs_per_thread: 0,
        }
    }
}

/// Statistics of one finished episode.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeStats {
    /// Which env (0..N) played it.
    pub env_index: usize,
    /// The level (reset seed) it was played on.
    pub level: u64,
    /// Undiscounted sum of rewards (f64, summed in step order).
    pub episode_return: f64,
    /// Number of steps.
    pub length: u32,
    /// It ended by termination (goal, death).
    pub terminated: bool,
    /// It ended by the time limit (both flags can be set: MiniGrid success on the last step).
    pub truncated: bool,
    /// Achievements unlocked in the episode, bit `i` for [`VecEnv::achievement_names`]`[i]`
    /// (0 for environments without achievements).
    pub unlocked: u64,
}

impl EpisodeStats {
    /// The episode reached its goal: it terminated with a positive return (MiniGrid: the goal
    /// tile; an env that terminates by death has a return ≤ 0 there only if it earned nothing).
    pub fn success(&self) -> bool {
        self.terminated && self.episode_return > 0.0
    }
}

/// What a [`VecEnv`] needs to continue exactly where it was, for checkpoints: per env, the level
/// stream's position, the level being played, the actions played on it since its reset, and the
/// episode's running return and length. Environments are deterministic given the level and the
/// actions, so [`VecEnv::restore`] rebuilds each one by replaying.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VecEnvState {
    /// One entry per env.
    pub envs: Vec<EnvState>,
}

/// One env of a [`VecEnvState`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvState {
    /// [`LevelStream::position`] after drawing the current level.
    pub level_stream: u64,
    /// The level (reset seed) being played.
    pub level: u64,
    /// Actions played since the reset, in order.
    pub actions: Vec<u16>,
    /// Return of the episode so far.
    pub episode_return: f64,
}

/// Caller-owned output buffers of [`VecEnv::step`]; see the [module docs](self) for shapes.
#[derive(Debug)]
pub struct StepOut<'a> {
    /// `[N, obs_len]`: observation after the step (first observation of the next episode where
    /// the env auto-reset).
    pub obs: &'a mut [u8],
    /// `[N]`: reward of the transition.
    pub rewards: &'a mut [f32],
    /// `[N]`: the episode terminated (do not bootstrap).
    pub terminated: &'a mut [bool],
    /// `[N]`: the episode was truncated by the time limit (bootstrap from `final_obs`).
    pub truncated: &'a mut [bool],
    /// `[N, obs_len]`: the true last observation of episodes that ended this step.
    pub final_obs: &'a mut [u8],
}

/// Owned output buffers of [`VecEnv::step`] for one vector env: the five buffers of a
/// [`StepOut`], sized once. [`StepBuffers::out`] lends them to a step.
///
/// ```
/// use hra_envs::{ObsMode, StepBuffers, VecEnv, VecEnvConfig};
///
/// let mut venv = VecEnv::new(&VecEnvConfig::new("MiniGrid-MultiRoom-N2-S4-v0", ObsMode::Symbolic, 4, 1))?;
/// let mut buffers = StepBuffers::new(&venv); // obs holds each env's first observation
/// for _ in 0..100 {
///     venv.step(&[2, 0, 1, 2], buffers.out())?; // forward, left, right, forward
/// }
/// assert_eq!(buffers.obs.len(), 4 * 7 * 7 * 3);
/// # Ok::<(), hra_envs::EnvError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct StepBuffers {
    /// `[N, obs_len]`: the observation the policy acts on next.
    pub obs: Vec<u8>,
    /// `[N]`: reward of the last transition.
    pub rewards: Vec<f32>,
    /// `[N]`: the last transition terminated its episode.
    pub terminated: Vec<bool>,
    /// `[N]`: the last transition was cut by the time limit.
    pub truncated: Vec<bool>,
    /// `[N, obs_len]`: the true last observation of episodes that ended (rows of other envs keep
    /// older contents).
    pub final_obs: Vec<u8>,
}

impl StepBuffers {
    /// Buffers sized for `venv`, `obs` holding its current observations, the rest zeroed.
    pub fn new(venv: &VecEnv) -> Self {
        let mut buffers = Self::zeroed(venv.num_envs(), venv.obs_len());
        venv.observe(&mut buffers.obs);
        buffers
    }

    /// Zeroed buffers of `rows` envs with observations of `obs_len` bytes (for
    /// [`VecEnv::step_envs`], whose buffers have one row per env stepped).
    pub fn zeroed(rows: usize, obs_len: usize) -> Self {
        Self {
            obs: vec![0; rows * obs_len],
            rewards: vec![0.0; rows],
            terminated: vec![false; rows],
            truncated: vec![false; rows],
            final_obs: vec![0; rows * obs_len],
        }
    }

    /// The buffers as the [`StepOut`] of one [`VecEnv::step`].
    pub fn out(&mut self) -> StepOut<'_> {
        StepOut {
            obs: &mut self.obs,
            rewards: &mut self.rewards,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            final_obs: &mut self.final_obs,
        }
    }
}

struct Slot {
    index: usize,
    env: Box<dyn Env>,
    levels: LevelStream,
    level: u64,
    episode_return: f64,
    length: u32,
    /// Actions since the reset (capacity reserved for a whole episode), for [`VecEnvState`].
    actions: Vec<u16>,
    finished: Option<EpisodeStats>,
}

impl Slot {
    fn start(&mut self) -> Result<(), EnvError> {
        self.level = self.levels.next();
        self.env.try_reset(self.level)?;
        self.episode_return = 0.0;
        self.length = 0;
        self.actions.clear();
        Ok(())
    }

    /// Bit `i` set where achievement `i` was unlocked this episode.
    fn unlocked(&self) -> u64 {
        self.env.as_achievements().map_or(0, |a| {
            a.achievement_counts()
                .iter()
                .take(64)
                .enumerate()
                .filter(|(_, c)| **c > 0)
                .fold(0, |mask, (i, _)| mask | 1 << i)
        })
    }
}

/// N environments stepped together. See the [module docs](self) for buffers and auto-reset.
pub struct VecEnv {
    spec: EnvSpec,
    slots: Vec<Slot>,
    pool: Option<rayon::ThreadPool>,
    threads: usize,
    min_envs_per_thread: usize,
    /// Moving average of the wall time of one env step (the auto rule's estimate), in ns.
    env_step_ns: f64,
    episodes: Vec<EpisodeStats>,
}

impl std::fmt::Debug for VecEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv")
            .field("spec", &self.spec)
            .field("num_envs", &self.slots.len())
            .field("threads", &self.threads)
            .finish_non_exhaustive()
    }
}

impl VecEnv {
    /// Builds the envs with [`crate::make_with`] and resets each to the first level of its stream.
    pub fn new(config: &VecEnvConfig) -> Result<Self, EnvError> {
        if config.num_envs == 0 {
            return Err(EnvError::InvalidConfig(
                "num_envs must be at least 1".into(),
            ));
        }
        let envs = (0..config.num_envs)
            .map(|_| crate::make_with(&config.env_id, config.obs_mode, config.art))
            .collect::<Result<Vec<_>, _>>()?;
        Self::from_envs(envs, config)
    }

    /// Like [`new`](Self::new) with envs built by the caller (all with the same spec);
    /// `config.env_id`, `obs_mode` and `num_envs` are ignored.
    pub fn from_envs(envs: Vec<Box<dyn Env>>, config: &VecEnvConfig) -> Result<Self, EnvError> {
        let Some(first) = envs.first() else {
            return Err(EnvError::InvalidConfig(
                "a VecEnv needs at least one env".into(),
            ));
        };
        let spec = first.spec().clone();
        if let Some(other) = envs.iter().find(|e| e.spec() != &spec) {
            return Err(EnvError::InvalidConfig(format!(
                "all envs of a VecEnv must share one spec; got {:?} and {:?}",
                spec,
                other.spec()
            )));
        }
        let threads = if config.threads == 0 {
            rayon::current_num_threads()
        } else {
            config.threads
        };
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|i| format!("hra-vecenv-{i}"))
                    .build()
                    .map_err(|e| EnvError::InvalidConfig(format!("rayon pool: {e}")))?,
            )
        } else {
            None
        };
        let mut slots = envs
            .into_iter()
            .enumerate()
            .map(|(n, env)| Slot {
                index: n,
                env,
                levels: config.levels.stream(config.seed, n as u64),
                level: 0,
                episode_return: 0.0,
                length: 0,
                actions: Vec::with_capacity(spec.max_episode_steps as usize + 1),
                finished: None,
            })
            .collect::<Vec<_>>();
        for slot in &mut slots {
            slot.start()?;
        }
        let episodes = Vec::with_capacity(slots.len() * 4);
        Ok(Self {
            spec,
            slots,
            pool,
            threads,
            min_envs_per_thread: config.min_envs_per_thread,
            env_step_ns: 0.0,
            episodes,
        })
    }

    /// Spec shared by all envs.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// N.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Bytes of one env's observation.
    pub fn obs_len(&self) -> usize {
        self.spec.obs_len()
    }

    /// Worker threads used when stepping in parallel.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Level each env is currently playing.
    pub fn level(&self, env_index: usize) -> u64 {
        self.slots[env_index].level
    }

    /// Writes every env's current observation into `obs` (`[N, obs_len]`). Call once after
    /// construction to get the first observations.
    ///
    /// # Panics
    /// If `obs.len() != N * obs_len`.
    pub fn observe(&self, obs: &mut [u8]) {
        let len = self.obs_len();
        assert_eq!(
            obs.len(),
            self.slots.len() * len,
            "obs must be [N, obs_len]"
        );
        for (slot, row) in self.slots.iter().zip(obs.chunks_exact_mut(len)) {
            slot.env.observe(row);
        }
    }

    /// Starts a new episode in every env (next level of each stream, unfinished episodes are
    /// dropped without stats) and writes the observations into `obs`.
    pub fn reset(&mut self, obs: &mut [u8]) -> Result<(), EnvError> {
        for slot in &mut self.slots {
            slot.start()?;
        }
        self.observe(obs);
        Ok(())
    }

    /// Steps env `n` with `actions[n]` for every n, auto-resetting finished envs (module docs).
    ///
    /// # Panics
    /// If a buffer has the wrong length, or an action is out of range for the env.
    pub fn step(&mut self, actions: &[usize], out: StepOut<'_>) -> Result<(), EnvError> {
        let n = self.slots.len();
        let len = self.obs_len();
        assert_eq!(actions.len(), n, "actions must be [N]");
        assert_eq!(out.obs.len(), n * len, "obs must be [N, obs_len]");
        assert_eq!(
            out.final_obs.len(),
            n * len,
            "final_obs must be [N, obs_len]"
        );
        assert_eq!(out.rewards.len(), n, "rewards must be [N]");
        assert_eq!(out.terminated.len(), n, "terminated must be [N]");
        assert_eq!(out.truncated.len(), n, "truncated must be [N]");

        let parallel = self.steps_in_parallel();
        let start = Instant::now();
        if let (true, Some(pool)) = (parallel, &self.pool) {
            let chunk = n.div_ceil(self.threads);
            let slots = &mut self.slots;
            pool.install(|| {
                slots
                    .par_chunks_mut(chunk)
                    .zip(actions.par_chunks(chunk))
                    .zip(out.obs.par_chunks_mut(chunk * len))
                    .zip(out.final_obs.par_chunks_mut(chunk * len))
                    .zip(out.rewards.par_chunks_mut(chunk))
                    .zip(out.terminated.par_chunks_mut(chunk))
                    .zip(out.truncated.par_chunks_mut(chunk))
                    .try_for_each(|((((((s, a), o), f), r), te), tr)| {
                        step_chunk(s, a, o, f, r, te, tr, len)
                    })
            })?;
        } else {
            step_chunk(
                &mut self.slots,
                actions,
                out.obs,
                out.final_obs,
                out.rewards,
                out.terminated,
                out.truncated,
                len,
            )?;
        }
        if self.pool.is_some() && self.min_envs_per_thread == 0 {
            // Per-env cost: sequential wall / n, or parallel wall * threads / n (which includes
            // the hand-off, so a parallel estimate only errs towards staying parallel when the
            // work is large anyway).
            let used = if parallel { self.threads as f64 } else { 1.0 };
            let sample = start.elapsed().as_nanos() as f64 * used / n as f64;
            self.env_step_ns = if self.env_step_ns == 0.0 {
                sample
            } else {
                0.9 * self.env_step_ns + 0.1 * sample
            };
        }
        for slot in &mut self.slots {
            if let Some(stats) = slot.finished.take() {
                self.episodes.push(stats);
            }
        }
        Ok(())
    }

    /// Steps only the envs `env_ids` (distinct, any order), env `env_ids[k]` with `actions[k]`,
    /// into buffers of `env_ids.len()` rows (row `k` for env `env_ids[k]`), auto-resetting as
    /// [`step`](Self::step) does; the other envs wait. For asynchronous callers that step
    /// whichever envs are ready (EnvPool's `send`/`recv`). Runs on the calling thread.
    ///
    /// # Errors
    /// [`EnvError::InvalidConfig`] for an env id out of range or given twice, an action out of
    /// range, or buffers of another length (checked before any env moves); a level generator's
    /// error.
    pub fn step_envs(
        &mut self,
        env_ids: &[usize],
        actions: &[usize],
        out: StepOut<'_>,
    ) -> Result<(), EnvError> {
        let (k, len, n) = (env_ids.len(), self.obs_len(), self.slots.len());
        let bad = |m: String| Err(EnvError::InvalidConfig(m));
        if actions.len() != k {
            return bad(format!("{} actions for {k} env ids", actions.len()));
        }
        for (what, got, want) in [
            ("obs", out.obs.len(), k * len),
            ("final_obs", out.final_obs.len(), k * len),
            ("rewards", out.rewards.len(), k),
            ("terminated", out.terminated.len(), k),
            ("truncated", out.truncated.len(), k),
        ] {
            if got != want {
                return bad(format!("{what} has {got} elements, expected {want}"));
            }
        }
        if let Some(&a) = actions.iter().find(|&&a| a >= self.spec.num_actions) {
            return bad(format!(
                "action {a} is out of range (the env has {})",
                self.spec.num_actions
            ));
        }
        let mut slots: Vec<Option<&mut Slot>> = self.slots.iter_mut().map(Some).collect();
        let mut chosen = Vec::with_capacity(k);
        for &id in env_ids {
            match slots.get_mut(id).map(Option::take) {
                Some(Some(slot)) => chosen.push(slot),
                Some(None) => return bad(format!("env id {id} is given twice")),
                None => return bad(format!("env id {id} is out of range (0..{n})")),
            }
        }
        step_chunk(
            &mut chosen,
            actions,
            out.obs,
            out.final_obs,
            out.rewards,
            out.terminated,
            out.truncated,
            len,
        )?;
        for &id in env_ids {
            if let Some(stats) = self.slots[id].finished.take() {
                self.episodes.push(stats);
            }
        }
        Ok(())
    }

    /// Whether the next [`step`](Self::step) will run on the pool.
    pub fn steps_in_parallel(&self) -> bool {
        self.pool.is_some()
            && match self.min_envs_per_thread {
                0 => {
                    self.env_step_ns * self.slots.len().div_ceil(self.threads) as f64
                        >= PARALLEL_MIN_SHARE.as_nanos() as f64
                }
                k => self.slots.len() >= self.threads * k,
            }
    }

    /// Removes and returns the episodes finished since the last call, in (step, env) order.
    pub fn drain_episodes(&mut self) -> std::vec::Drain<'_, EpisodeStats> {
        self.episodes.drain(..)
    }

    /// The achievement names of the envs (bit order of [`EpisodeStats::unlocked`]), if they
    /// have achievements.
    pub fn achievement_names(&self) -> Option<&'static [&'static str]> {
        self.slots
            .first()
            .and_then(|s| s.env.as_achievements())
            .map(|a| a.achievement_names())
    }

    /// The picture of env `env_index`'s current state ([`Env::render_rgb`]), if it has one.
    ///
    /// # Panics
    /// If `env_index >= num_envs()`.
    pub fn render_rgb(&self, env_index: usize) -> Option<crate::RgbImage> {
        self.slots[env_index].env.render_rgb()
    }

    /// The state to continue from exactly (see [`VecEnvState`]). Finished episodes not yet
    /// drained are not part of it: drain them first.
    pub fn state(&self) -> VecEnvState {
        VecEnvState {
            envs: self
                .slots
                .iter()
                .map(|s| EnvState {
                    level_stream: s.levels.position(),
                    level: s.level,
                    actions: s.actions.clone(),
                    episode_return: s.episode_return,
                })
                .collect(),
        }
    }

    /// Puts every env back into a saved state: each is reset to its level and replays its
    /// actions. Then [`observe`](Self::observe) gives the observations the policy acts on next.
    ///
    /// # Errors
    /// [`EnvError::InvalidConfig`] if the state has another number of envs, an action out of
    /// range, an episode that ends during the replay or a replayed return that differs from the
    /// saved one (the state is not one of these envs); a level generator's error.
    pub fn restore(&mut self, state: &VecEnvState) -> Result<(), EnvError> {
        if state.envs.len() != self.slots.len() {
            return Err(EnvError::InvalidConfig(format!(
                "the saved state has {} envs, this vector env {}",
                state.envs.len(),
                self.slots.len()
            )));
        }
        let num_actions = self.spec.num_actions;
        for (n, (slot, saved)) in self.slots.iter_mut().zip(&state.envs).enumerate() {
            slot.levels.set_position(saved.level_stream);
            slot.level = saved.level;
            slot.env.try_reset(saved.level)?;
            slot.actions.clear();
            let mut ret = 0.0;
            for &a in &saved.actions {
                if usize::from(a) >= num_actions {
                    return Err(EnvError::InvalidConfig(format!(
                        "env {n}: saved action {a} is out of range (the env has {num_actions})"
                    )));
                }
                let step = slot.env.step(usize::from(a));
                ret += step.reward;
                slot.actions.push(a);
                if step.done() {
                    return Err(EnvError::InvalidConfig(format!(
                        "env {n}: the saved episode on level {} ends during the replay",
                        saved.level
                    )));
                }
            }
            if ret.to_bits() != saved.episode_return.to_bits() {
                return Err(EnvError::InvalidConfig(format!(
                    "env {n}: replaying level {} gives return {ret}, the saved state says {}",
                    saved.level, saved.episode_return
                )));
            }
            slot.episode_return = ret;
            slot.length = saved.actions.len() as u32;
            slot.finished = None;
        }
        self.episodes.clear();
        Ok(())
    }
}

#[allow(clippy::too_many_arguments)]
fn step_chunk<S: std::borrow::BorrowMut<Slot>>(
    slots: &mut [S],
    actions: &[usize],
    obs: &mut [u8],
    final_obs: &mut [u8],
    rewards: &mut [f32],
    terminated: &mut [bool],
    truncated: &mut [bool],
    len: usize,
) -> Result<(), EnvError> {
    for (i, slot) in slots.iter_mut().enumerate() {
        let slot = slot.borrow_mut();
        let step = slot.env.step(actions[i]);
        slot.episode_return += step.reward;
        slot.length += 1;
        slot.actions.push(actions[i] as u16);
        rewards[i] = step.reward as f32;
        terminated[i] = step.terminated;
        truncated[i] = step.truncated;
        if step.done() {
            slot.env.observe(&mut final_obs[i * len..(i + 1) * len]);
            slot.finished = Some(EpisodeStats {
                env_index: slot.index,
                level: slot.level,
                episode_return: slot.episode_return,
                length: slot.length,
                terminated: step.terminated,
                truncated: step.truncated,
                unlocked: slot.unlocked(),
            });
            slot.start()?;
        }
        slot.env.observe(&mut obs[i * len..(i + 1) * len]);
    }
    Ok(())
}
