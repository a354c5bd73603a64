//! One env (`hra_envs.make`, wrapped as a `gymnasium.Env` in `python/hra_envs/_single.py`) and
//! procgen's own game with its own level sequence (`hra_envs.ProcgenGame`, what the traces
//! recorded from the real package replay against), both exposing procgen's `state()`.

use std::sync::Mutex;

use hra_envs::procgen::{DistributionMode, GameId, ProcgenEnv, ProcgenGame, ProcgenOptions};
use hra_envs::{Art, Env, EnvSpec, LevelStream, ObsMode};
use numpy::PyReadwriteArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use hra_envs::minigrid;

use crate::{
    Spec, build_error, contiguous_mut, field_error, level_sampler, python_layout, registered_id,
};

/// A built env: procgen's kept as its concrete type so that `state()` can read its game.
enum AnyEnv {
    Procgen(Box<ProcgenEnv>),
    Other(Box<dyn Env>),
}

impl AnyEnv {
    fn env(&self) -> &dyn Env {
        match self {
            AnyEnv::Procgen(env) => env.as_ref(),
            AnyEnv::Other(env) => env.as_ref(),
        }
    }

    fn env_mut(&mut self) -> &mut dyn Env {
        match self {
            AnyEnv::Procgen(env) => env.as_mut(),
            AnyEnv::Other(env) => env.as_mut(),
        }
    }
}

/// What a `step` may do next.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// No reset yet.
    Unstarted,
    Playing,
    /// The episode ended (terminated or truncated).
    Ended,
}

/// The env of `hra_envs.make`: `reset(seed)` plays the level `Env::reset(seed)` plays in Rust;
/// a reset without a seed plays the next level of the level stream of the last seed given.
#[pyclass(module = "hra_envs._native")]
struct NativeEnv {
    /// The env (a Python object must be shareable between threads; an env is only `Send`).
    env: Mutex<AnyEnv>,
    spec: EnvSpec,
    /// Levels for resets without a seed: `LevelSampler(...).stream(last seed, 0)` (its sampler
    /// is the level set of `num_levels`, `level_start`, `split`).
    stream: LevelStream,
    /// The level the current episode plays.
    level: u64,
    phase: Phase,
    /// Observations go to Python in MiniGrid's `image` layout (`crate::python_layout`).
    image_layout: bool,
}

#[pymethods]
impl NativeEnv {
    #[new]
    #[pyo3(signature = (env_id, obs, art, distribution_mode, num_levels, level_start, split))]
    #[allow(clippy::too_many_arguments)] // one per keyword of hra_envs.make
    fn new(
        py: Python<'_>,
        env_id: &str,
        obs: &str,
        art: &str,
        distribution_mode: Option<&str>,
        num_levels: u64,
        level_start: u64,
        split: &str,
    ) -> PyResult<Self> {
        let obs_mode = ObsMode::parse(obs).map_err(|e| field_error("obs", e))?;
        let art = Art::parse(art).map_err(|e| field_error("art", e))?;
        let levels = level_sampler(level_start, num_levels, split)?;
        let env_id = registered_id(env_id, distribution_mode, obs_mode)?;
        let env = py
            .detach(|| {
                if hra_envs::procgen::parse_env_id(&env_id).is_some() {
                    hra_envs::make_procgen(&env_id, obs_mode, art)
                        .map(|env| AnyEnv::Procgen(Box::new(env)))
                } else {
                    hra_envs::make_with(&env_id, obs_mode, art).map(AnyEnv::Other)
                }
            })
            .map_err(build_error)?;
        let spec = env.env().spec().clone();
        Ok(Self {
            env: Mutex::new(env),
            image_layout: python_layout(&spec, obs_mode),
            spec,
            stream: levels.stream(0, 0),
            level: 0,
            phase: Phase::Unstarted,
        })
    }

    /// The env's spec.
    #[getter]
    fn spec(&self) -> Spec {
        Spec(self.spec.clone())
    }

    /// The level (reset seed) the current episode plays.
    #[getter]
    fn level(&self) -> u64 {
        self.level
    }

    /// Starts an episode on level `seed` (None: the next level of the stream) and writes its
    /// first observation into `obs`.
    #[pyo3(signature = (seed, obs))]
    fn reset(
        &mut self,
        py: Python<'_>,
        seed: Option<u64>,
        mut obs: PyReadwriteArrayDyn<'_, u8>,
    ) -> PyResult<()> {
        let obs = contiguous_mut("obs", &mut obs, self.spec.obs_len())?;
        self.level = match seed {
            Some(seed) => {
                self.stream = self.stream.sampler().stream(seed, 0);
                seed
            }
            None => self.stream.next(),
        };
        let (level, image_layout) = (self.level, self.image_layout);
        let env = self.env.get_mut().unwrap_or_else(|p| p.into_inner());
        py.detach(|| {
            env.env_mut().try_reset(level)?;
            env.env().observe(obs);
            if image_layout {
                minigrid::symbolic_to_image_layout(obs);
            }
            Ok::<_, hra_envs::EnvError>(())
        })
        .map_err(|e| field_error("seed", e))?;
        self.phase = Phase::Playing;
        Ok(())
    }

    /// One step with `action`; writes the observation into `obs` and returns
    /// `(reward, terminated, truncated)`.
    fn step(
        &mut self,
        py: Python<'_>,
        action: i64,
        mut obs: PyReadwriteArrayDyn<'_, u8>,
    ) -> PyResult<(f64, bool, bool)> {
        match self.phase {
            Phase::Unstarted => return Err(field_error("step", "call reset() first")),
            Phase::Ended => {
                return Err(field_error(
                    "step",
                    "the episode has ended; call reset() first",
                ));
            }
            Phase::Playing => {}
        }
        let num_actions = self.spec.num_actions;
        let action = usize::try_from(action)
            .ok()
            .filter(|&a| a < num_actions)
            .ok_or_else(|| {
                field_error(
                    "action",
                    format!("{action} is not an action of this env (0..{num_actions})"),
                )
            })?;
        let obs = contiguous_mut("obs", &mut obs, self.spec.obs_len())?;
        let image_layout = self.image_layout;
        let env = self.env.get_mut().unwrap_or_else(|p| p.into_inner());
        let step = py.detach(|| {
            let step = env.env_mut().step(action);
            env.env().observe(obs);
            if image_layout {
                minigrid::symbolic_to_image_layout(obs);
            }
            step
        });
        if step.done() {
            self.phase = Phase::Ended;
        }
        Ok((step.reward, step.terminated, step.truncated))
    }

    /// The env's full picture as `(height, width, rgb bytes)`, or None where it has none.
    fn render(&self) -> Option<(usize, usize, Vec<u8>)> {
        let image = self.lock().env().render_rgb()?;
        Some((image.height, image.width, image.pixels))
    }

    /// Procgen's game state as the traces hold it (see [`procgen_state`]).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match &*self.lock() {
            AnyEnv::Procgen(env) => procgen_state(py, env.game()),
            AnyEnv::Other(_) => Err(field_error(
                "state",
                format!(
                    "only procgen envs have one, not {}; read the observation instead",
                    self.spec.id
                ),
            )),
        }
    }
}

impl NativeEnv {
    fn lock(&self) -> std::sync::MutexGuard<'_, AnyEnv> {
        self.env.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// Procgen's game built from procgen's own options, with procgen's own level sequence and
/// automatic resets (`ProcgenGym3Env(num=1, ...)`): what `hra env replay` and the Python tests
/// replay the recorded traces against.
#[pyclass(module = "hra_envs._native")]
struct NativeProcgenGame {
    game: Mutex<ProcgenGame>,
}

/// `value` as a procgen option (a C++ `int`), else a `ValueError` naming `field`.
fn procgen_int(field: &str, value: i64) -> PyResult<u32> {
    u32::try_from(value)
        .ok()
        .filter(|&v| v <= i32::MAX as u32)
        .ok_or_else(|| field_error(field, format!("must be in 0..=2147483647, got {value}")))
}

#[pymethods]
impl NativeProcgenGame {
    #[new]
    #[pyo3(signature = (game, distribution_mode, start_level, num_levels, rand_seed))]
    fn new(
        game: &str,
        distribution_mode: &str,
        start_level: i64,
        num_levels: i64,
        rand_seed: i64,
    ) -> PyResult<Self> {
        let game_id = GameId::parse(game).map_err(|e| field_error("game", e))?;
        let options = ProcgenOptions {
            distribution_mode: DistributionMode::parse_for(game_id, distribution_mode)
                .map_err(|e| field_error("distribution_mode", e))?,
            start_level: procgen_int("start_level", start_level)?,
            num_levels: procgen_int("num_levels", num_levels)?,
            rand_seed: procgen_int("rand_seed", rand_seed)?,
            ..ProcgenOptions::new(game_id)
        };
        let game = ProcgenGame::new(options).map_err(|e| field_error("num_levels", e))?;
        Ok(Self {
            game: Mutex::new(game),
        })
    }

    /// One step with `action` (`0..15`); returns `(reward, first)`, where `first` says the
    /// episode ended and the game already plays the next one (procgen's automatic reset).
    fn act(&mut self, action: i64) -> PyResult<(f32, bool)> {
        let action = usize::try_from(action)
            .map_err(|_| field_error("action", format!("{action} is no procgen action (0..15)")))?;
        let game = self.game.get_mut().unwrap_or_else(|p| p.into_inner());
        game.try_act(action).map_err(|e| field_error("action", e))
    }

    /// The game state as the traces hold it (see [`procgen_state`]).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        procgen_state(py, &self.game.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

/// Procgen's state as `tools/procgen_traces.py` records it from the real package: `level_seed`,
/// `cur_time`, `step_rand_int`, `timeout`, `background_index`, `bg_pct_x`, the grid
/// (`grid_w`, `grid_h`, row-major `grid` of object ids) and `entities`, one
/// `[type, x, y, vx, vy, rx, ry]` list per entity (floats widened from f32).
fn procgen_state<'py>(py: Python<'py>, game: &ProcgenGame) -> PyResult<Bound<'py, PyDict>> {
    let state = PyDict::new(py);
    let grid = game.grid();
    state.set_item("level_seed", game.level_seed())?;
    state.set_item("cur_time", game.cur_time())?;
    state.set_item("step_rand_int", game.step_rand_int())?;
    state.set_item("timeout", game.timeout())?;
    state.set_item("background_index", game.background_index())?;
    state.set_item("bg_pct_x", f64::from(game.bg_pct_x()))?;
    state.set_item("grid_w", grid.width())?;
    state.set_item("grid_h", grid.height())?;
    state.set_item("grid", grid.cells().to_vec())?;
    let entities: Vec<[f64; 7]> = game
        .entities()
        .iter()
        .map(|e| {
            [
                f64::from(e.kind),
                f64::from(e.x),
                f64::from(e.y),
                f64::from(e.vx),
                f64::from(e.vy),
                f64::from(e.rx),
                f64::from(e.ry),
            ]
        })
        .collect();
    state.set_item("entities", entities)?;
    Ok(state)
}

/// Adds this module's classes to `hra_envs._native`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeEnv>()?;
    m.add_class::<NativeProcgenGame>()?;
    Ok(())
}
