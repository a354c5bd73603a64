//! `hra_envs._native`: the Rust half of the Python package `hra_envs` (issue 27).
//!
//! Two things, each a thin layer over its owner:
//! - [`compute_advantages`]: `hra_core::cases`, the JSON case schema of `hra advantages`, so
//!   Python gets the same math and the same one-line errors;
//! - [`NativeVecEnv`]: hra-envs' [`VecEnv`], stepping into NumPy arrays the Python side owns
//!   (`python/hra_envs/_vector.py` wraps it as a `gymnasium.vector.VectorEnv`).
//!
//! Every bad argument is a `ValueError` whose message starts with the argument's name; nothing
//! here panics on user input (the buffers' shapes are checked before [`VecEnv::step`], which
//! panics on wrong lengths and out-of-range actions).

use std::sync::Mutex;

use hra_envs::procgen::{self, DistributionMode};
use hra_envs::{
    Art, EnvError, EnvSpec, LevelSampler, LevelSplit, ObsMode, StepOut, VecEnv, VecEnvConfig,
};
use numpy::{PyReadonlyArray1, PyReadwriteArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Computes one case (or a `{"cases": [...]}` batch) given as JSON text in the schema of
/// `hra advantages` and returns the output JSON that command prints.
///
/// # Errors
/// `ValueError` with `hra_core::cases::CaseError`'s one-line message, which names the field.
#[pyfunction]
fn compute_advantages(py: Python<'_>, case_json: &str) -> PyResult<String> {
    let case_json = case_json.to_owned();
    py.detach(move || hra_core::cases::compute_json(&case_json))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A `ValueError` saying what is wrong with argument `field`.
fn field_error(field: &str, problem: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{field}: {problem}"))
}

/// The registered id `env_id` names with `distribution_mode` folded in, as hra's config does
/// for `env.distribution_mode`: procgen's `hard` turns `procgen-<game>-v0` into
/// `procgen-<game>-hard-v0`; `None` keeps the id as it is. (The same rule as the binary's
/// `EnvConfig::registered_id`, which lives in the hra crate this one must not depend on.)
fn registered_id(env_id: &str, distribution_mode: Option<&str>) -> PyResult<String> {
    let Some(mode) = distribution_mode else {
        return Ok(env_id.to_owned());
    };
    let Some((game, id_mode)) = procgen::parse_env_id(env_id) else {
        // An unknown id is the error to report first.
        hra_envs::spec(env_id, ObsMode::Rgb)
            .or_else(|_| hra_envs::spec(env_id, ObsMode::Symbolic))
            .map_err(|e| field_error("env_id", e))?;
        return Err(field_error(
            "distribution_mode",
            format!("only procgen environments have one, not {env_id}; leave it out (None)"),
        ));
    };
    let mode =
        DistributionMode::parse_for(game, mode).map_err(|e| field_error("distribution_mode", e))?;
    if id_mode != DistributionMode::Easy && id_mode != mode {
        return Err(field_error(
            "distribution_mode",
            format!(
                "\"{}\" contradicts env_id {env_id}; use env_id \"{}\"",
                mode.name(),
                procgen::env_id(game, DistributionMode::Easy)
            ),
        ));
    }
    Ok(procgen::env_id(game, mode).to_owned())
}

/// The `ValueError` for an [`EnvError`] of building the envs, named by the argument at fault.
fn build_error(error: EnvError) -> PyErr {
    match error {
        EnvError::UnknownEnv { .. } | EnvError::UnknownProcgenEnv { .. } => {
            field_error("env_id", error)
        }
        EnvError::UnknownObsMode(_) | EnvError::UnsupportedObsMode { .. } => {
            field_error("obs", error)
        }
        EnvError::UnknownArt(_) | EnvError::ArtNotForEnv(_) => field_error("art", error),
        EnvError::Assets(message) => field_error(
            "art",
            format!(
                "art=\"procgen\" draws procgen's own pictures, which must be imported once: call \
                 hra_envs.import_assets() (or run `hra env assets procgen`), or use art=\"hra\" \
                 ({message})"
            ),
        ),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// N envs of one id stepped together by hra-envs' [`VecEnv`] (auto-reset in the same step),
/// writing into caller-owned NumPy arrays with the GIL released.
#[pyclass(module = "hra_envs._native")]
struct NativeVecEnv {
    /// The envs. A Python object must be shareable between threads and an env is only `Send`;
    /// `step` and `reset` take `&mut self` and so reach it without locking (`get_mut`).
    venv: Mutex<VecEnv>,
    /// The envs' spec (read without the lock).
    spec: EnvSpec,
    /// Actions of the current step, reused (no allocation per step).
    actions: Vec<usize>,
}

#[pymethods]
impl NativeVecEnv {
    /// Builds `num_envs` envs of `env_id`; env `n` plays the levels of
    /// `LevelSampler(level_start, num_levels, split).stream(seed, n)`.
    #[new]
    #[pyo3(signature = (env_id, num_envs, seed, num_levels, level_start, split, distribution_mode, obs, art, threads))]
    #[allow(clippy::too_many_arguments)] // one per keyword of hra_envs.make_vec
    fn new(
        py: Python<'_>,
        env_id: &str,
        num_envs: usize,
        seed: u64,
        num_levels: u64,
        level_start: u64,
        split: &str,
        distribution_mode: Option<&str>,
        obs: &str,
        art: &str,
        threads: usize,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(field_error("num_envs", "must be at least 1"));
        }
        let obs_mode = ObsMode::parse(obs).map_err(|e| field_error("obs", e))?;
        let art = Art::parse(art).map_err(|e| field_error("art", e))?;
        let split = match split {
            "train" => LevelSplit::Train,
            "test" => LevelSplit::Test,
            other => {
                return Err(field_error(
                    "split",
                    format!("unknown split `{other}`; use \"train\" or \"test\""),
                ));
            }
        };
        let levels = LevelSampler::new(level_start, num_levels, split).map_err(|e| {
            let field = if level_start >= hra_envs::levels::TEST_BASE {
                "level_start"
            } else {
                "num_levels"
            };
            field_error(field, e)
        })?;
        let env_id = registered_id(env_id, distribution_mode)?;
        // The spec first: its errors name the id or the mode without building anything.
        hra_envs::spec(&env_id, obs_mode).map_err(build_error)?;
        let config = VecEnvConfig {
            art,
            levels,
            threads,
            ..VecEnvConfig::new(&env_id, obs_mode, num_envs, seed)
        };
        let venv = py.detach(|| VecEnv::new(&config)).map_err(build_error)?;
        Ok(Self {
            spec: venv.spec().clone(),
            venv: Mutex::new(venv),
            actions: vec![0; num_envs],
        })
    }

    /// The registered id the envs play (with the distribution mode folded in).
    #[getter]
    fn env_id(&self) -> String {
        self.spec.id.clone()
    }

    /// Shape of one observation, `(height, width, channels)`.
    #[getter]
    fn obs_shape(&self) -> (usize, usize, usize) {
        let [h, w, c] = self.spec.obs_shape;
        (h, w, c)
    }

    /// Number of discrete actions.
    #[getter]
    fn num_actions(&self) -> usize {
        self.spec.num_actions
    }

    /// Step limit after which an episode is truncated.
    #[getter]
    fn max_episode_steps(&self) -> u32 {
        self.spec.max_episode_steps
    }

    /// The level (reset seed) each env is playing.
    fn levels(&self) -> Vec<u64> {
        let venv = self.lock();
        (0..venv.num_envs()).map(|n| venv.level(n)).collect()
    }

    /// Writes every env's current observation into `obs` (`[N, H, W, C]` uint8).
    fn observe(&self, mut obs: PyReadwriteArrayDyn<'_, u8>) -> PyResult<()> {
        let obs = contiguous_mut("obs", &mut obs, self.batch_len())?;
        self.lock().observe(obs);
        Ok(())
    }

    /// Starts a new episode in every env (the next level of each stream) and writes the first
    /// observations into `obs`.
    fn reset(&mut self, py: Python<'_>, mut obs: PyReadwriteArrayDyn<'_, u8>) -> PyResult<()> {
        let obs = contiguous_mut("obs", &mut obs, self.batch_len())?;
        let venv = self.venv.get_mut().unwrap_or_else(|p| p.into_inner());
        py.detach(|| venv.reset(obs))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Steps env `n` with `actions[n]`, auto-resetting the envs that finish (their true last
    /// observation goes to `final_obs`, the new episode's first one to `obs`). The GIL is
    /// released while the envs step.
    #[allow(clippy::too_many_arguments)] // the five output buffers of a VecEnv step
    fn step(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray1<'_, i64>,
        mut obs: PyReadwriteArrayDyn<'_, u8>,
        mut rewards: PyReadwriteArrayDyn<'_, f32>,
        mut terminated: PyReadwriteArrayDyn<'_, bool>,
        mut truncated: PyReadwriteArrayDyn<'_, bool>,
        mut final_obs: PyReadwriteArrayDyn<'_, u8>,
    ) -> PyResult<()> {
        let (n, len) = (self.actions.len(), self.spec.obs_len());
        let num_actions = self.spec.num_actions;
        let given = actions.as_array();
        if given.len() != n {
            return Err(field_error(
                "actions",
                format!("has {} entries, expected num_envs = {n}", given.len()),
            ));
        }
        for (i, (&action, slot)) in given.iter().zip(&mut self.actions).enumerate() {
            *slot = usize::try_from(action)
                .ok()
                .filter(|&a| a < num_actions)
                .ok_or_else(|| {
                    field_error(
                        &format!("actions[{i}]"),
                        format!("{action} is not an action of this env (0..{num_actions})"),
                    )
                })?;
        }
        let out = StepOut {
            obs: contiguous_mut("obs", &mut obs, n * len)?,
            rewards: contiguous_mut("rewards", &mut rewards, n)?,
            terminated: contiguous_mut("terminated", &mut terminated, n)?,
            truncated: contiguous_mut("truncated", &mut truncated, n)?,
            final_obs: contiguous_mut("final_obs", &mut final_obs, n * len)?,
        };
        let venv = self.venv.get_mut().unwrap_or_else(|p| p.into_inner());
        let actions = &self.actions;
        py.detach(|| venv.step(actions, out))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }
}

impl NativeVecEnv {
    /// Bytes of the observation batch, `N * obs_len`.
    fn batch_len(&self) -> usize {
        self.actions.len() * self.spec.obs_len()
    }

    /// The envs, for `&self` methods (a panic while stepping leaves them usable as they are).
    fn lock(&self) -> std::sync::MutexGuard<'_, VecEnv> {
        self.venv.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The C-contiguous data of `array` (named `field` in errors), which must hold `len` elements.
fn contiguous_mut<'a, T: numpy::Element>(
    field: &str,
    array: &'a mut PyReadwriteArrayDyn<'_, T>,
    len: usize,
) -> PyResult<&'a mut [T]> {
    if array.len() != len {
        return Err(field_error(
            field,
            format!("has {} elements, expected {len}", array.len()),
        ));
    }
    array
        .as_slice_mut()
        .map_err(|_| field_error(field, "must be a C-contiguous array"))
}

/// Imports procgen 0.10.7's pictures for `art="procgen"`, as `hra env assets procgen` does:
/// checks the pinned wheel's hash (fetching it with pip into the cache's `downloads/` when
/// `wheel` is None), extracts its PNGs into the cache (`$HRA_CACHE_DIR`, else
/// `$XDG_CACHE_HOME/hra`, else `~/.cache/hra`) and loads them back as every env does. Returns
/// `(files imported, assets directory, manifest SHA-256)`.
///
/// # Errors
/// `ValueError` naming `wheel` when the wheel is missing, damaged or another file, else naming
/// `import_assets` (pip could not fetch it, the cache cannot be written).
#[pyfunction]
#[pyo3(signature = (wheel=None))]
fn import_assets(
    py: Python<'_>,
    wheel: Option<std::path::PathBuf>,
) -> PyResult<(usize, std::path::PathBuf, String)> {
    use hra_envs::procgen::assets;
    py.detach(|| {
        let root = assets::cache_root()?;
        let wheel = match wheel {
            Some(wheel) => wheel,
            None => assets::fetch_wheel(&root.join("downloads"))?,
        };
        let manifest = assets::import_wheel(&wheel, &root)?;
        let loaded = assets::ProcgenAssets::load(&root)?;
        Ok((
            manifest.files.len(),
            assets::assets_dir(&root),
            loaded.manifest_hash().to_owned(),
        ))
    })
    .map_err(|e: assets::AssetError| match e {
        assets::AssetError::WrongWheel { .. }
        | assets::AssetError::NoWheel(..)
        | assets::AssetError::BadWheel(..) => field_error("wheel", e),
        other => field_error("import_assets", other),
    })
}

/// The module `hra_envs._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(compute_advantages, m)?)?;
    m.add_function(wrap_pyfunction!(import_assets, m)?)?;
    m.add_class::<NativeVecEnv>()?;
    m.add("registered_ids", hra_envs::registered_ids())?;
    Ok(())
}
