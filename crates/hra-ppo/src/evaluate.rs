//! Evaluation: a policy plays whole episodes on a level set, in environments of its own, with a
//! random stream of its own, so the training envs and the run's RNG streams are untouched.
//!
//! `episodes` are spread over `min(episodes, num_envs)` envs with fixed quotas (env `i` plays
//! `episodes / E`, plus one for the first `episodes % E`), and only the first episodes of each
//! quota count. Keeping "the first `episodes` to finish" instead would favour short episodes.

use burn::prelude::*;
use hra_envs::{EnvError, EpisodeStats, LevelSampler, ObsMode, StepBuffers, VecEnv, VecEnvConfig};
use hra_nets::{ActorCritic, TrunkModule};
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

use crate::policy::{act, host};

/// What to evaluate on and how to act.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalSpec {
    /// Registered env id.
    pub env_id: String,
    /// Observation mode.
    pub obs: ObsMode,
    /// How Procgen envs draw (the run's `env.art`).
    pub art: hra_envs::Art,
    /// The levels to play.
    pub levels: LevelSampler,
    /// Episodes to play.
    pub episodes: usize,
    /// At most this many envs at once.
    pub num_envs: usize,
    /// `true`: the most likely action; `false`: sampled, as in training (the author's way).
    pub greedy: bool,
    /// Seed of the evaluation's level streams and action sampling.
    pub seed: u64,
}

/// Plays `spec.episodes` episodes with `model` (a plain-device network) and returns them, in
/// order of env then episode.
///
/// # Errors
/// The environments cannot be built (unknown id, bad level range) or a level generator gave up.
pub fn evaluate<T: TrunkModule>(
    model: &ActorCritic<T>,
    device: &Device,
    spec: &EvalSpec,
) -> Result<Vec<EpisodeStats>, EnvError> {
    evaluate_observed(model, device, spec, |_| {})
}

/// What an observer of [`evaluate_observed`] sees before each step.
pub struct EvalMoment<'a> {
    /// The evaluation's environments, about to act.
    pub venv: &'a VecEnv,
    /// Per env, how many of its counted episodes have finished (the episode it is playing is
    /// counted iff this is below its quota).
    pub finished: &'a [usize],
    /// Per env, how many episodes count (fixed quotas, see the [module docs](self)).
    pub quota: &'a [usize],
}

/// [`evaluate`], calling `observe` before every step (recording GIFs: `venv.render_rgb(i)`).
/// The observer cannot change the evaluation.
///
/// # Errors
/// As [`evaluate`].
pub fn evaluate_observed<T: TrunkModule>(
    model: &ActorCritic<T>,
    device: &Device,
    spec: &EvalSpec,
    mut observe: impl FnMut(EvalMoment<'_>),
) -> Result<Vec<EpisodeStats>, EnvError> {
    let envs = spec.num_envs.clamp(1, spec.episodes.max(1));
    let mut config = VecEnvConfig::new(&spec.env_id, spec.obs, envs, spec.seed);
    config.levels = spec.levels;
    config.art = spec.art;
    let mut venv = VecEnv::new(&config)?;
    let quota: Vec<usize> = (0..envs)
        .map(|i| spec.episodes / envs + usize::from(i < spec.episodes % envs))
        .collect();
    let mut played: Vec<Vec<EpisodeStats>> = quota.iter().map(|&q| Vec::with_capacity(q)).collect();
    let mut buffers = StepBuffers::new(&venv);
    let num_actions = venv.spec().num_actions;
    let mut rng = ChaCha12Rng::seed_from_u64(spec.seed ^ 0x6576_616c_0000_0000); // "eval"
    let (mut actions, mut logp) = (vec![0i64; envs], vec![0f32; envs]);
    let mut step_actions = vec![0usize; envs];
    let mut remaining = spec.episodes;
    let mut finished = vec![0usize; envs];
    while remaining > 0 {
        observe(EvalMoment {
            venv: &venv,
            finished: &finished,
            quota: &quota,
        });
        let (logits, _) = model.forward(model.obs_tensor(&buffers.obs, envs, device));
        if spec.greedy {
            let logits = host(logits);
            for (a, row) in actions.iter_mut().zip(logits.chunks_exact(num_actions)) {
                // First maximum, as torch.argmax.
                let best = row
                    .iter()
                    .enumerate()
                    .fold(0, |best, (i, &x)| if x > row[best] { i } else { best });
                *a = best as i64;
            }
        } else {
            // The log-probabilities (on a GPU left on the device) are not needed here.
            let _ = act(logits, &mut rng, &mut actions, &mut logp);
        }
        for (s, &a) in step_actions.iter_mut().zip(&actions) {
            *s = a as usize;
        }
        venv.step(&step_actions, buffers.out())?;
        for ep in venv.drain_episodes() {
            let i = ep.env_index;
            if played[i].len() < quota[i] {
                played[i].push(ep);
                finished[i] = played[i].len();
                remaining -= 1;
            }
        }
    }
    Ok(played.into_iter().flatten().collect())
}
