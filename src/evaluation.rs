//! The evaluation a run config asks for: the one [`hra_ppo::EvalSpec`] builder behind `hra
//! train`'s periodic evaluations (`eval.csv`) and `hra eval`.

use hra_envs::LevelSampler;
use hra_ppo::EvalSpec;

use crate::config::RunConfig;

/// Playing `episodes` episodes of the run `cfg` on `levels` (its env, observations and art, at
/// most `ppo.num_envs` envs at once), greedy or sampled, seeded by `seed`.
pub fn spec(
    cfg: &RunConfig,
    levels: LevelSampler,
    episodes: usize,
    greedy: bool,
    seed: u64,
) -> EvalSpec {
    EvalSpec {
        env_id: cfg.env.id.clone(),
        obs: cfg.env.obs,
        art: cfg.env.art,
        levels,
        episodes,
        num_envs: cfg.ppo.num_envs,
        greedy,
        seed,
    }
}
