//! `hra_envs._native`: the Rust half of the Python package `hra_envs` (issue 27).
//!
//! Each part a thin layer over its owner:
//! - [`compute_advantages`]: `hra_core::cases`, the JSON case schema of `hra advantages`, so
//!   Python gets the same math and the same one-line errors;
//! - [`NativeVecEnv`]: hra-envs' [`VecEnv`], stepping into NumPy arrays the Python side owns
//!   (`python/hra_envs/_vector.py` wraps it as a `gymnasium.vector.VectorEnv`);
//! - `single`: one env as `hra_envs.make` builds it (`_single.py` wraps it as a
//!   `gymnasium.Env`) and procgen's own game for replaying the recorded traces, both with
//!   procgen's `state()`.
//!
//! Every bad argument is a `ValueError` whose message starts with the argument's name; nothing
//! here panics on user input (the buffers' shapes are checked before [`VecEnv::step`], which
//! panics on wrong lengths and out-of-range actions).

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use hra_envs::minigrid;
use hra_envs::procgen::{self, ModeError};
use hra_envs::{
    Art, EnvError, EnvSpec, LevelSampler, LevelSplit, ObsMode, StepBuffers, StepOut, VecEnv,
    VecEnvConfig,
};
use numpy::{
    IntoPyArray, PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadwriteArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

mod single;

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
pub(crate) fn field_error(field: &str, problem: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{field}: {problem}"))
}

/// The registered id `env_id` names with `distribution_mode` folded in, by hra-envs'
/// [`procgen::id_in_mode`] (the rule behind `env.distribution_mode` in hra's configs); `None`
/// keeps the id as it is.
pub(crate) fn registered_id(
    env_id: &str,
    distribution_mode: Option<&str>,
    obs: ObsMode,
) -> PyResult<String> {
    let Some(mode) = distribution_mode else {
        return Ok(env_id.to_owned());
    };
    procgen::id_in_mode(env_id, mode, obs)
        .map(str::to_owned)
        .map_err(|e| match e {
            ModeError::UnknownId(e) => field_error("env_id", e),
            ModeError::NotProcgen(id) => field_error(
                "distribution_mode",
                format!("only procgen environments have one, not {id}; leave it out (None)"),
            ),
            ModeError::BadMode(e) => field_error("distribution_mode", e),
            ModeError::Contradicts { mode, id, easy_id } => field_error(
                "distribution_mode",
                format!(
                    "\"{}\" contradicts env_id {id}; use env_id \"{easy_id}\"",
                    mode.name()
                ),
            ),
        })
}

/// hra's level set for `split` (`"train"`/`"test"`), errors naming the argument at fault.
pub(crate) fn level_sampler(
    level_start: u64,
    num_levels: u64,
    split: &str,
) -> PyResult<LevelSampler> {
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
    LevelSampler::new(level_start, num_levels, split).map_err(|e| {
        let field = if level_start >= hra_envs::levels::TEST_BASE {
            "level_start"
        } else {
            "num_levels"
        };
        field_error(field, e)
    })
}

/// The `ValueError` for an [`EnvError`] of building the envs, named by the argument at fault.
pub(crate) fn build_error(error: EnvError) -> PyErr {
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
    venv: Arc<Mutex<VecEnv>>,
    /// Steps handed to a worker thread by `send`, oldest first, until `recv` collects them.
    pending: VecDeque<Pending>,
    /// The envs' spec (read without the lock).
    spec: EnvSpec,
    /// Observations go to Python in MiniGrid's `image` layout ([`python_layout`]).
    image_layout: bool,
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
        let levels = level_sampler(level_start, num_levels, split)?;
        let env_id = registered_id(env_id, distribution_mode, obs_mode)?;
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
            image_layout: python_layout(venv.spec(), obs_mode),
            venv: Arc::new(Mutex::new(venv)),
            pending: VecDeque::new(),
            actions: vec![0; num_envs],
        })
    }

    /// The envs' spec.
    #[getter]
    fn spec(&self) -> Spec {
        Spec(self.spec.clone())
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
        if self.image_layout {
            minigrid::symbolic_to_image_layout(obs);
        }
        Ok(())
    }

    /// Starts a new episode in every env (the next level of each stream) and writes the first
    /// observations into `obs`.
    fn reset(&mut self, py: Python<'_>, mut obs: PyReadwriteArrayDyn<'_, u8>) -> PyResult<()> {
        let obs = contiguous_mut("obs", &mut obs, self.batch_len())?;
        self.refuse_while_pending("reset")?;
        let mut guard = self.lock();
        let venv: &mut VecEnv = &mut guard;
        let image_layout = self.image_layout;
        py.detach(|| {
            venv.reset(obs)?;
            if image_layout {
                minigrid::symbolic_to_image_layout(obs);
            }
            Ok(())
        })
        .map_err(|e: EnvError| PyValueError::new_err(e.to_string()))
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
        let mut out = StepOut {
            obs: contiguous_mut("obs", &mut obs, n * len)?,
            rewards: contiguous_mut("rewards", &mut rewards, n)?,
            terminated: contiguous_mut("terminated", &mut terminated, n)?,
            truncated: contiguous_mut("truncated", &mut truncated, n)?,
            final_obs: contiguous_mut("final_obs", &mut final_obs, n * len)?,
        };
        self.refuse_while_pending("step")?;
        let mut guard = self.lock();
        let venv: &mut VecEnv = &mut guard;
        let actions = &self.actions;
        let image_layout = self.image_layout;
        py.detach(|| {
            venv.step(actions, out.reborrow())?;
            if image_layout {
                out.to_image_layout(len);
            }
            Ok(())
        })
        .map_err(|e: EnvError| PyValueError::new_err(e.to_string()))
    }

    /// EnvPool's `send`: hands the step of envs `env_ids` (env `env_ids[k]` takes
    /// `actions[k]`) to a worker thread and returns at once; [`recv`](Self::recv) collects it.
    /// An env can be in one send at a time.
    fn send(&mut self, actions: Vec<i64>, env_ids: Vec<i64>) -> PyResult<()> {
        let n = self.actions.len();
        let num_actions = self.spec.num_actions;
        if actions.len() != env_ids.len() {
            return Err(field_error(
                "actions",
                format!(
                    "has {} entries for {} env_ids",
                    actions.len(),
                    env_ids.len()
                ),
            ));
        }
        let mut ids = Vec::with_capacity(env_ids.len());
        for &id in &env_ids {
            let id = usize::try_from(id)
                .ok()
                .filter(|&i| i < n)
                .ok_or_else(|| field_error("env_ids", format!("{id} is not an env (0..{n})")))?;
            if ids.contains(&id) || self.pending.iter().any(|p| p.env_ids.contains(&id)) {
                return Err(field_error(
                    "env_ids",
                    format!("env {id} is already being stepped; recv() its result first"),
                ));
            }
            ids.push(id);
        }
        let acts = actions
            .iter()
            .enumerate()
            .map(|(k, &a)| {
                usize::try_from(a)
                    .ok()
                    .filter(|&a| a < num_actions)
                    .ok_or_else(|| {
                        field_error(
                            &format!("actions[{k}]"),
                            format!("{a} is not an action of this env (0..{num_actions})"),
                        )
                    })
            })
            .collect::<PyResult<Vec<usize>>>()?;
        let venv = Arc::clone(&self.venv);
        let len = self.spec.obs_len();
        let worker_ids = ids.clone();
        let image_layout = self.image_layout;
        let handle = std::thread::spawn(move || {
            let mut batch = StepBuffers::zeroed(worker_ids.len(), len);
            let mut venv = venv.lock().unwrap_or_else(|p| p.into_inner());
            venv.step_envs(&worker_ids, &acts, batch.out())?;
            if image_layout {
                batch.out().to_image_layout(len);
            }
            Ok(batch)
        });
        self.pending.push_back(Pending {
            env_ids: ids,
            handle,
        });
        Ok(())
    }

    /// EnvPool's `recv`: waits for the oldest [`send`](Self::send) and returns
    /// `(env_ids, obs, rewards, terminated, truncated, final_obs)`, rows in the order sent.
    #[allow(clippy::type_complexity)] // the six arrays of one received batch
    fn recv<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyArray1<i64>>,
        Bound<'py, PyArrayDyn<u8>>,
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArrayDyn<u8>>,
    )> {
        let Some(pending) = self.pending.pop_front() else {
            return Err(field_error("recv", "nothing was sent; call send() first"));
        };
        let batch = py
            .detach(|| pending.handle.join())
            .map_err(|_| PyValueError::new_err("recv: the worker stepping the envs panicked"))?
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let [h, w, c] = self.spec.obs_shape;
        let k = pending.env_ids.len();
        let ids: Vec<i64> = pending.env_ids.iter().map(|&i| i as i64).collect();
        Ok((
            ids.into_pyarray(py),
            batch.obs.into_pyarray(py).reshape(vec![k, h, w, c])?,
            batch.rewards.into_pyarray(py),
            batch.terminated.into_pyarray(py),
            batch.truncated.into_pyarray(py),
            batch.final_obs.into_pyarray(py).reshape(vec![k, h, w, c])?,
        ))
    }

    /// Sends not yet received.
    #[getter]
    fn pending(&self) -> usize {
        self.pending.len()
    }
}

impl NativeVecEnv {
    /// Bytes of the observation batch, `N * obs_len`.
    fn batch_len(&self) -> usize {
        self.actions.len() * self.spec.obs_len()
    }

    /// A `ValueError` naming `what` while sends wait for `recv` (their envs are in flight).
    fn refuse_while_pending(&self, what: &str) -> PyResult<()> {
        match self.pending.len() {
            0 => Ok(()),
            k => Err(field_error(
                what,
                format!("{k} send() calls wait for recv(); receive them first"),
            )),
        }
    }

    /// The envs (a panic while stepping leaves them usable as they are).
    fn lock(&self) -> std::sync::MutexGuard<'_, VecEnv> {
        self.venv.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// Whether observations of `spec` in `obs` mode go to Python in MiniGrid's own `obs["image"]`
/// layout (`[x][y][c]`, what code written for Farama's package indexes) rather than hra's HWC:
/// MiniGrid's symbolic observations. Every path that hands observations to Python applies it.
pub(crate) fn python_layout(spec: &EnvSpec, obs: ObsMode) -> bool {
    obs == ObsMode::Symbolic && minigrid::IDS.contains(&spec.id.as_str())
}

/// A step's buffers in the Python layout.
trait ImageLayout {
    /// The same buffers, borrowed again (to step into and then reorder).
    fn reborrow(&mut self) -> StepOut<'_>;
    /// Every observation row, and the final observation of each env that finished (the other
    /// rows of `final_obs` are left as they are), into MiniGrid's `image` layout.
    fn to_image_layout(&mut self, obs_len: usize);
}

impl ImageLayout for StepOut<'_> {
    fn reborrow(&mut self) -> StepOut<'_> {
        StepOut {
            obs: &mut *self.obs,
            rewards: &mut *self.rewards,
            terminated: &mut *self.terminated,
            truncated: &mut *self.truncated,
            final_obs: &mut *self.final_obs,
        }
    }

    fn to_image_layout(&mut self, obs_len: usize) {
        minigrid::symbolic_to_image_layout(self.obs);
        for (i, row) in self.final_obs.chunks_exact_mut(obs_len).enumerate() {
            if self.terminated[i] || self.truncated[i] {
                minigrid::symbolic_to_image_layout(row);
            }
        }
    }
}

/// An env's spec for Python (`native.spec` of both native env classes): the registered id
/// (with the distribution mode folded in), the observation shape, the number of actions and the
/// step limit.
#[pyclass(module = "hra_envs._native", frozen)]
pub(crate) struct Spec(pub(crate) EnvSpec);

#[pymethods]
impl Spec {
    /// The registered id.
    #[getter]
    fn env_id(&self) -> String {
        self.0.id.clone()
    }

    /// Shape of one observation, `(height, width, channels)`.
    #[getter]
    fn obs_shape(&self) -> (usize, usize, usize) {
        let [h, w, c] = self.0.obs_shape;
        (h, w, c)
    }

    /// Number of discrete actions.
    #[getter]
    fn num_actions(&self) -> usize {
        self.0.num_actions
    }

    /// Step limit after which an episode is truncated.
    #[getter]
    fn max_episode_steps(&self) -> u32 {
        self.0.max_episode_steps
    }
}

/// One `send` in flight: its envs and the worker stepping them.
struct Pending {
    env_ids: Vec<usize>,
    /// Its buffers (`StepBuffers::zeroed`, one row per env sent), handed to NumPy by `recv`.
    handle: JoinHandle<Result<StepBuffers, EnvError>>,
}

/// The C-contiguous data of `array` (named `field` in errors), which must hold `len` elements.
pub(crate) fn contiguous_mut<'a, T: numpy::Element>(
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
    m.add_class::<Spec>()?;
    single::register(m)?;
    m.add("registered_ids", hra_envs::registered_ids())?;
    Ok(())
}
