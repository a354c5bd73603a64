//! [`ProcgenEnv`]: a ported procgen game as an hra [`Env`] with 64 × 64 RGB observations.

use std::sync::OnceLock;

use std::sync::Arc;

use super::assets::ProcgenAssets;
use super::render::{self, ObsRenderer, ProcgenRenderer, RENDER_SIZE};
use super::{DistributionMode, GameId, NUM_ACTIONS, ProcgenError, ProcgenGame, ProcgenOptions};
use crate::{Env, EnvError, EnvSpec, ObsMode, RgbImage, SplitMix64, Step};

/// Seeds below this are procgen level seeds as they are (`i32::MAX`; procgen draws `0..2^31-1`).
const DIRECT_SEEDS: u64 = i32::MAX as u64;
/// Hashed seeds land in `HASHED_BASE .. 2^31 - 1`.
const HASHED_BASE: u64 = 1 << 30;

/// The procgen level seed hra's reset seed `seed` plays: `seed` itself below `2^31 − 1`,
/// otherwise a hash of it in `2^30 .. 2^31 − 1`.
///
/// ```
/// use hra_envs::procgen::level_seed_of;
/// assert_eq!(level_seed_of(0), 0);
/// assert_eq!(level_seed_of(199), 199);
/// assert!(level_seed_of(1 << 63) >= 1 << 30);
/// ```
pub fn level_seed_of(seed: u64) -> i32 {
    if seed < DIRECT_SEEDS {
        seed as i32
    } else {
        let h = SplitMix64::new(seed).next_u64();
        (HASHED_BASE + h % (DIRECT_SEEDS - HASHED_BASE)) as i32
    }
}

/// The registered id of `game` in `mode` (`procgen-maze-v0`, `procgen-maze-hard-v0`, …).
pub fn env_id(game: GameId, mode: DistributionMode) -> &'static str {
    let i = GameId::ALL
        .iter()
        .position(|&g| g == game)
        .expect("every GameId is in GameId::ALL");
    env_ids()[2 * i + usize::from(mode == DistributionMode::Hard)]
}

/// All registered procgen ids: for each game of [`GameId::ALL`], easy then hard.
pub fn env_ids() -> &'static [&'static str] {
    static IDS: OnceLock<Vec<&'static str>> = OnceLock::new();
    IDS.get_or_init(|| {
        GameId::ALL
            .iter()
            .flat_map(|g| {
                [
                    format!("procgen-{}-v0", g.name()),
                    format!("procgen-{}-hard-v0", g.name()),
                ]
            })
            .map(|s| &*Box::leak(s.into_boxed_str()))
            .collect()
    })
}

/// The game and distribution mode of a registered procgen id.
pub fn parse_env_id(id: &str) -> Option<(GameId, DistributionMode)> {
    let i = env_ids().iter().position(|&known| known == id)?;
    let mode = if i % 2 == 0 {
        DistributionMode::Easy
    } else {
        DistributionMode::Hard
    };
    Some((GameId::ALL[i / 2], mode))
}

/// Why an env id and a distribution mode given beside it name no registered env (see
/// [`id_in_mode`]). The messages state the facts; each caller names its own field and fix.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum ModeError {
    /// The id itself is unknown (the error to report first).
    #[error("{0}")]
    UnknownId(EnvError),
    /// A distribution mode was given for an env that is not procgen.
    #[error("only procgen environments have a distribution mode, not {0}")]
    NotProcgen(String),
    /// The mode is no procgen mode, or not one this game has.
    #[error("{0}")]
    BadMode(ProcgenError),
    /// The id already names the other mode (`procgen-<game>-hard-v0` with `easy`).
    #[error("\"{}\" contradicts {id}; its easy id is {easy_id}", mode.name())]
    Contradicts {
        /// The mode given.
        mode: DistributionMode,
        /// The id given.
        id: String,
        /// The game's easy id, which takes either mode.
        easy_id: &'static str,
    },
}

/// The registered id that `id` with the distribution mode `mode` beside it names: procgen's
/// `hard` turns `procgen-<game>-v0` into `procgen-<game>-hard-v0`, `easy` keeps it; an id that
/// already names `hard` takes `hard` only. The one rule behind `env.distribution_mode` in hra's
/// configs and `distribution_mode=` in the Python package (`obs` only picks which spec checks
/// that a non-procgen id exists).
///
/// ```
/// use hra_envs::ObsMode;
/// use hra_envs::procgen::{ModeError, id_in_mode};
/// assert_eq!(id_in_mode("procgen-maze-v0", "hard", ObsMode::Rgb), Ok("procgen-maze-hard-v0"));
/// assert_eq!(id_in_mode("procgen-maze-hard-v0", "hard", ObsMode::Rgb), Ok("procgen-maze-hard-v0"));
/// assert!(matches!(id_in_mode("procgen-maze-hard-v0", "easy", ObsMode::Rgb), Err(ModeError::Contradicts { .. })));
/// assert!(matches!(id_in_mode("MiniGrid-FourRooms-v0", "easy", ObsMode::Rgb), Err(ModeError::NotProcgen(_))));
/// ```
///
/// # Errors
/// [`ModeError`]: an unknown id, a mode for a non-procgen env, an unknown mode, a contradiction.
pub fn id_in_mode(id: &str, mode: &str, obs: ObsMode) -> Result<&'static str, ModeError> {
    let Some((game, id_mode)) = parse_env_id(id) else {
        crate::spec(id, obs).map_err(ModeError::UnknownId)?;
        return Err(ModeError::NotProcgen(id.to_string()));
    };
    let mode = DistributionMode::parse_for(game, mode).map_err(ModeError::BadMode)?;
    if id_mode != DistributionMode::Easy && id_mode != mode {
        return Err(ModeError::Contradicts {
            mode,
            id: id.to_string(),
            easy_id: env_id(game, DistributionMode::Easy),
        });
    }
    Ok(env_id(game, mode))
}

/// Why `id`, which starts like a procgen id (`procgen-…`) but is not registered, names no
/// environment: an unknown or unported game, a distribution mode this port does not have
/// (`extreme`, `memory`, `exploration`), or a malformed id. `None` for ids without the prefix.
///
/// ```
/// use hra_envs::procgen::unregistered_id_error;
/// let e = unregistered_id_error("procgen-coinrun-memory-v0").unwrap().to_string();
/// assert!(e.contains("`memory` is not supported") && e.contains("procgen-coinrun-hard-v0"));
/// assert!(unregistered_id_error("procgen-pong-v0").unwrap().to_string().contains("unknown procgen game `pong`"));
/// assert!(unregistered_id_error("MiniGrid-Nope-v0").is_none());
/// ```
pub fn unregistered_id_error(id: &str) -> Option<EnvError> {
    let rest = id.strip_prefix("procgen-")?;
    let body = rest.strip_suffix("-v0").unwrap_or(rest);
    let (game, mode) = match body.split_once('-') {
        Some((g, m)) => (g, Some(m)),
        None => (body, None),
    };
    let reason = match GameId::parse(game) {
        Err(e) => e.to_string(),
        Ok(g) => {
            let fix = format!(
                "use {} (easy) or {} (hard)",
                env_id(g, DistributionMode::Easy),
                env_id(g, DistributionMode::Hard)
            );
            match mode.map(|m| (m, DistributionMode::parse_for(g, m))) {
                Some((m, Err(ProcgenError::UnsupportedDistributionMode { .. }))) => {
                    format!("distribution_mode `{m}` is not supported for {g}: {fix}")
                }
                Some((m, Err(_))) => format!("unknown distribution_mode `{m}`: {fix}"),
                _ => format!("procgen ids are procgen-<game>-v0 and procgen-<game>-hard-v0: {fix}"),
            }
        }
    };
    Some(EnvError::UnknownProcgenEnv {
        id: id.to_string(),
        reason,
    })
}

fn symbolic_error(id: &str) -> EnvError {
    EnvError::UnsupportedObsMode {
        id: id.to_string(),
        mode: ObsMode::Symbolic,
    }
}

fn new_game(game: GameId, mode: DistributionMode) -> ProcgenGame {
    ProcgenGame::new(ProcgenOptions {
        distribution_mode: mode,
        ..ProcgenOptions::new(game)
    })
    .expect("the default level range is valid")
}

fn spec_of(id: &'static str, game: &ProcgenGame) -> EnvSpec {
    EnvSpec {
        id: id.to_string(),
        num_actions: NUM_ACTIONS,
        obs_shape: [render::OBS_SIZE, render::OBS_SIZE, 3],
        max_episode_steps: game.timeout().max(0) as u32,
    }
}

/// The spec of the registered procgen id `id` observing in `obs` (`None`: not a procgen id;
/// `Some(Err)`: a procgen id asked for a symbolic observation).
pub fn env_spec(id: &str, obs: ObsMode) -> Option<Result<EnvSpec, EnvError>> {
    let (game, mode) = parse_env_id(id)?;
    if obs == ObsMode::Symbolic {
        return Some(Err(symbolic_error(id)));
    }
    Some(Ok(spec_of(env_id(game, mode), &new_game(game, mode))))
}

/// A procgen game as an hra [`Env`].
///
/// ## Ids
/// Every game of [`GameId::ALL`] is registered twice: `procgen-<game>-v0` in procgen's `easy`
/// distribution mode and `procgen-<game>-hard-v0` in `hard` (e.g. `procgen-maze-v0`,
/// `procgen-maze-hard-v0`, `procgen-heist-v0`, `procgen-bigfish-hard-v0`); see [`env_ids`].
/// The other procgen options are fixed to the gym3 defaults (see the [procgen module docs](super)).
///
/// ## Levels
/// `reset(seed)` plays procgen level [`level_seed_of`]`(seed)`: seeds below `2^31 − 1` are
/// procgen's level seeds themselves, so hra's `num_levels = 200, level_start = 0` trains on
/// exactly procgen's `num_levels=200, start_level=0` levels; larger seeds (unbounded train sets,
/// test sets) are hashed into `2^30 .. 2^31 − 1`, where they can never hit a train level of a
/// set that lies below `2^30`. Procgen's own level-seed generator (`rand_seed`, `num_levels`)
/// is not used: hra's [`LevelSampler`](crate::LevelSampler) picks the seeds.
///
/// ## Actions, observation
/// `Discrete(15)` in procgen's order ([`ACTION_NAMES`](super::ACTION_NAMES)); the observation
/// is `[64, 64, 3]` u8 RGB drawn by [`render`](super::render) (procgen's geometry, our own art).
/// [`ObsMode::Symbolic`] is refused with [`EnvError::UnsupportedObsMode`].
///
/// ## Episodes
/// `terminated` when the game ends the episode (level complete, death); `truncated` when the
/// step count reaches the game's timeout ([`ProcgenGame::timeout`]: maze 500, bigfish 6000,
/// procgen's 1000 otherwise) without that. Unlike `ProcgenGym3Env`, `step` never resets: the
/// observation after the last step is the episode's true last frame, and the next `reset`
/// starts the next level.
///
/// ```
/// use hra_envs::{Env, ObsMode, make};
///
/// let mut env = make("procgen-maze-v0", ObsMode::Rgb)?;
/// env.reset(7); // procgen level 7, easy
/// let mut obs = vec![0u8; env.spec().obs_len()]; // 64 × 64 × 3
/// env.observe(&mut obs);
/// let step = env.step(7); // RIGHT
/// assert!(!step.truncated);
/// assert!(make("procgen-maze-v0", ObsMode::Symbolic).is_err());
/// # Ok::<(), hra_envs::EnvError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ProcgenEnv {
    spec: EnvSpec,
    game: ProcgenGame,
    renderer: ObsRenderer,
    /// Procgen's own pictures when the env draws them (`Art::Procgen`).
    procgen_art: Option<Arc<ProcgenRenderer>>,
    done: bool,
    seed: u64,
}

impl ProcgenEnv {
    /// The env of `game` in `mode`, reset to seed 0.
    pub fn new(game: GameId, mode: DistributionMode) -> Self {
        let g = new_game(game, mode);
        let mut env = Self {
            spec: spec_of(env_id(game, mode), &g),
            game: g,
            renderer: ObsRenderer::new(),
            procgen_art: None,
            done: true,
            seed: 0,
        };
        env.reset(0);
        env
    }

    /// The env registered under `id` (see [`env_ids`]); only [`ObsMode::Rgb`].
    pub fn from_id(id: &str, obs: ObsMode) -> Result<Self, EnvError> {
        let Some((game, mode)) = parse_env_id(id) else {
            return Err(EnvError::UnknownEnv {
                id: id.to_string(),
                known: env_ids().join(", "),
            });
        };
        if obs == ObsMode::Symbolic {
            return Err(symbolic_error(id));
        }
        Ok(Self::new(game, mode))
    }

    /// The env drawing procgen's own pictures from `assets` (`Art::Procgen`) instead of hra's.
    pub fn with_procgen_art(mut self, assets: Arc<ProcgenAssets>) -> Self {
        self.procgen_art = Some(Arc::new(ProcgenRenderer::new(assets)));
        self
    }

    /// The game state (grid, entities, level seed, step count).
    pub fn game(&self) -> &ProcgenGame {
        &self.game
    }

    /// The reset seed of the current episode (its procgen level is [`level_seed_of`] of it).
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Whether the episode has ended (`step` panics until the next reset).
    pub fn is_done(&self) -> bool {
        self.done
    }
}

impl Env for ProcgenEnv {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// Builds procgen level [`level_seed_of`]`(seed)`: the state `Game::reset` makes for that
    /// level seed, with what procgen carries over between episodes (last move, reward timer,
    /// miner's diamond count) set to a fresh game's, so the episode depends on `seed` only.
    fn reset(&mut self, seed: u64) {
        self.game.reset_to_level(level_seed_of(seed));
        self.seed = seed;
        self.done = false;
        if self.procgen_art.is_none() {
            self.renderer.refresh(&self.game);
        }
    }

    /// `Game::step` without the automatic reset (`Engine::advance`). Panics if the episode has ended or
    /// `action >= 15`.
    fn step(&mut self, action: usize) -> Step {
        assert!(
            !self.done,
            "ProcgenEnv::step called after the episode ended; call reset first"
        );
        assert!(
            action < NUM_ACTIONS,
            "procgen action {action} out of range (0..{NUM_ACTIONS})"
        );
        let (eng, logic) = self.game.parts();
        let terminated = eng.advance(logic, action as i32);
        let truncated = !terminated && eng.step_data.done;
        let reward = eng.step_data.reward;
        eng.episode_done = eng.step_data.done;
        self.done = eng.step_data.done;
        if self.procgen_art.is_none() {
            self.renderer.refresh(&self.game);
        }
        Step {
            reward: f64::from(reward),
            terminated,
            truncated,
        }
    }

    fn observe(&self, out: &mut [u8]) {
        match &self.procgen_art {
            Some(art) => art.draw_into(&self.game, render::OBS_SIZE, out),
            None => self.renderer.draw(&self.game, out),
        }
    }

    fn render_text(&self) -> Option<String> {
        Some(render::render_text(&self.game))
    }

    /// The observation's picture drawn at 256 × 256 (the same geometry at 4× resolution).
    fn render_rgb(&self) -> Option<RgbImage> {
        Some(RgbImage {
            width: RENDER_SIZE,
            height: RENDER_SIZE,
            pixels: match &self.procgen_art {
                Some(art) => art.draw(&self.game, RENDER_SIZE),
                None => render::render(&self.game, RENDER_SIZE),
            },
        })
    }
}
