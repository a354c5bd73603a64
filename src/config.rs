//! Run configuration: one serde tree, `--set` overrides on the JSON value, one `resolve()` step
//! (docs/ARCHITECTURE.md, "Config and CLI").
//!
//! Flow: read the JSON file → apply each `--set path.to.field=value` to the `serde_json::Value`
//! (the value is parsed as JSON, else taken as a string) → deserialise with
//! `deny_unknown_fields` everywhere; every choice (backend, observation mode, advantage mode,
//! γ reading, Riemann rule, net arch) is a serde enum, so a wrong name fails here with the
//! field's path → [`RunConfig::resolve`] checks, once, what serde cannot (backend compiled in,
//! env id registered, level range, every trainer field via hra-ppo's
//! [`hra_ppo::TrainerConfig::resolve`]) and returns the [`ResolvedRun`] that `hra train` consumes.
//! Every failure is an [`InputError`] (exit code 2) raised before training starts; typed library
//! errors get their JSON path here, in [`json_path`].

use std::path::Path;

use anyhow::Result;
use hra_envs::{Art, EnvSpec, LevelSampler, ObsMode, VecEnvConfig};
use hra_nets::{NetConfig, NetField};
use hra_ppo::{
    AdvantageConfig, ConfigError, PpoConfig, ResolvedTrainer, TrainerConfig, TrainerField,
};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::InputError;
use crate::backend::Backend;

/// A complete run: what `configs/*.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Run name (prefix of the default run directory).
    pub name: String,
    /// What the run is for: which levels it trains on and why.
    pub description: String,
    /// Run seed (network init, sampling, shuffles, level draws).
    pub seed: u64,
    /// `"ppo"` (default) or `"apdac"` (APDAC's network, `net.arch = "apdac"`, with PPO's
    /// update; docs/algorithms.md §2).
    #[serde(default)]
    pub algo: Algo,
    /// Environment steps (rounded down to whole updates of `num_envs × num_steps`).
    pub total_steps: u64,
    /// `"flex"` (default CPU backend), `"ndarray"`, `"wgpu"` (built with `--features wgpu`) or
    /// `"cuda"` (built with `--features cuda`).
    pub backend: Backend,
    /// Compute threads for the CPU backends (rayon pool); 0 = one per core. On 2 cores one thread
    /// is often faster for the small MiniGrid nets (burn.md §5.3).
    pub threads: usize,
    /// Environment.
    pub env: EnvConfig,
    /// Network.
    pub net: NetConfig,
    /// Advantage mode and discounts.
    pub advantage: AdvantageConfig,
    /// PPO hyper-parameters.
    pub ppo: PpoConfig,
    /// Logging.
    pub log: LogConfig,
    /// Periodic evaluation on train and held-out test levels (`eval.csv`).
    pub eval: EvalConfig,
    /// Periodic checkpoints (`checkpoints/`), for `--resume` and `hra eval`.
    pub checkpoint: CheckpointConfig,
}

/// The agent a run trains.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algo {
    /// PPO (hra-ppo) on the IMPALA or MiniGrid network.
    #[default]
    Ppo,
    /// APDAC (hra-apdac): decoupled attention branches, PPO's joint update.
    Apdac,
}

/// The `eval` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalConfig {
    /// Evaluate every this many updates and after the last one (0 = never).
    pub interval: usize,
    /// Episodes per split (train levels, test levels) and evaluation.
    pub episodes: usize,
    /// Act greedily (most likely action) instead of sampling as in training (the author samples).
    pub greedy: bool,
}

/// The `checkpoint` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointConfig {
    /// Write a checkpoint every this many updates (0 = only the final one).
    pub interval: usize,
    /// Keep the newest this many checkpoints (0 = keep all).
    pub keep: usize,
}

/// The `env` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    /// Registered id, e.g. `MiniGrid-MultiRoom-N2-S4-v0`.
    pub id: String,
    /// `"symbolic"` or `"rgb"`.
    pub obs: ObsMode,
    /// First training level seed.
    pub level_start: u64,
    /// Number of training levels `level_start ..` (0 = unbounded), see hra-envs `LevelSampler`.
    pub num_levels: u64,
    /// Procgen only: `"easy"` or `"hard"`. `hard` turns `procgen-<game>-v0` into the registered
    /// id `procgen-<game>-hard-v0` when the config is resolved (docs/envs/procgen.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distribution_mode: Option<String>,
    /// How Procgen envs draw: `"procgen"` (procgen's own pictures, imported with `hra env assets
    /// procgen`; the paper presets' choice) or `"hra"` (hra's own art, no assets needed). A run
    /// record without the field is `"hra"`: every run made before the choice existed (so
    /// `"hra"` is left out when written, and those records stay as they were).
    #[serde(default, skip_serializing_if = "Art::is_hra")]
    pub art: Art,
}

impl EnvConfig {
    /// The registered id this section names: `id`, with `distribution_mode` folded in for
    /// procgen.
    ///
    /// # Errors
    /// An [`InputError`] when `distribution_mode` is set for another environment, names no mode,
    /// or contradicts the id.
    pub fn registered_id(&self) -> Result<String> {
        use hra_envs::procgen::{ModeError, id_in_mode};
        let Some(mode) = &self.distribution_mode else {
            return Ok(self.id.clone());
        };
        id_in_mode(&self.id, mode, self.obs)
            .map(str::to_string)
            .map_err(|e| match e {
                ModeError::UnknownId(e) => InputError::new(format!("env.id: {e}")),
                ModeError::NotProcgen(id) => InputError::new(format!(
                    "env.distribution_mode: only procgen environments have one, not {id}; remove the field"
                )),
                ModeError::BadMode(e) => InputError::new(format!("env.distribution_mode: {e}")),
                ModeError::Contradicts { mode, id, easy_id } => InputError::new(format!(
                    "env.distribution_mode: \"{}\" contradicts env.id {id}; set env.id = \"{easy_id}\"",
                    mode.name()
                )),
            })
    }
}

/// The `log` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogConfig {
    /// Episodes averaged for the logged return/length.
    pub episode_window: usize,
    /// Also write every metrics.csv and eval.csv number as a TensorBoard scalar
    /// (`RUN_DIR/tb/events.out.tfevents.*`). Optional in config files (default false).
    #[serde(default)]
    pub tensorboard: bool,
}

/// Reads `path` and applies the `--set` overrides, without deserialising. A run directory's
/// `config.json` (a [`RunRecord`]) is accepted too: its `run` section is the config, so
/// `hra train RUN_DIR/config.json` trains that run again. This is the one reader of config
/// files (`hra train`, `hra bench train-step --config`, a sweep's `base`).
///
/// # Errors
/// An [`InputError`] naming the path: a file that cannot be read (missing, a directory, no
/// permission), text that is not JSON, or a bad `--set`.
pub fn load_value(path: &Path, sets: &[String]) -> Result<Value> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        InputError::new(format!(
            "{}: cannot read the run config ({e}); give the path of a config file, such as configs/minigrid-multiroom.json",
            path.display()
        ))
    })?;
    let mut value: Value = serde_json::from_str(&text)
        .map_err(|e| InputError::new(format!("{}: not valid JSON: {e}", path.display())))?;
    if let Some(run) = value
        .as_object_mut()
        .filter(|o| o.len() == 2 && o.contains_key("resolved"))
        .and_then(|o| o.remove("run"))
    {
        value = run;
    }
    for set in sets {
        apply_set(&mut value, set)?;
    }
    Ok(value)
}

/// Fields a config may leave out (their defaults apply), which `--set` may still set.
const OPTIONAL_FIELDS: &[&str] = &["env.art", "env.distribution_mode"];

/// Applies one `path.to.field=value` override. The path must name an existing field, or one of
/// the fields a config may leave out (`env.art`, `env.distribution_mode`).
pub fn apply_set(root: &mut Value, set: &str) -> Result<()> {
    let (path, raw) = set
        .split_once('=')
        .ok_or_else(|| InputError::new(format!("--set {set}: expected path.to.field=value")))?;
    let path = path.trim();
    if path.is_empty() {
        return Err(InputError::new(format!("--set {set}: empty field path")));
    }
    let new: Value = serde_json::from_str(raw).unwrap_or_else(|_| Value::String(raw.to_string()));
    let mut node = root;
    let parts: Vec<&str> = path.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let here = parts[..i].join(".");
        let obj = node.as_object_mut().ok_or_else(|| {
            InputError::new(format!(
                "--set {path}: `{here}` is not a section, so it has no field `{part}`"
            ))
        })?;
        if i + 1 == parts.len() && !obj.contains_key(*part) && OPTIONAL_FIELDS.contains(&path) {
            obj.insert((*part).to_string(), new);
            return Ok(());
        }
        let mut known: Vec<String> = obj.keys().cloned().collect();
        for f in OPTIONAL_FIELDS {
            if let Some((section, leaf)) = f.rsplit_once('.')
                && section == here
                && !obj.contains_key(leaf)
            {
                known.push(leaf.to_string());
            }
        }
        let child = obj.get_mut(*part).ok_or_else(|| {
            let at = if here.is_empty() {
                "the config".to_string()
            } else {
                format!("`{here}`")
            };
            InputError::new(format!(
                "--set {path}: {at} has no field `{part}` (fields: {})",
                known.join(", ")
            ))
        })?;
        if i + 1 == parts.len() {
            *child = new;
            return Ok(());
        }
        node = child;
    }
    Ok(())
}

/// The dotted paths at which two config values differ (leaves only), e.g. `ppo.learning_rate`;
/// a field only one of them has is a difference too (an optional field, such as `env.art`, is
/// left out when it holds its default).
pub fn differing_paths(a: &Value, b: &Value) -> Vec<String> {
    fn walk(a: &Value, b: &Value, at: &str, out: &mut Vec<String>) {
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                for (k, va) in x {
                    let here = if at.is_empty() {
                        k.clone()
                    } else {
                        format!("{at}.{k}")
                    };
                    match y.get(k) {
                        Some(vb) => walk(va, vb, &here, out),
                        None => out.push(here),
                    }
                }
                for k in y.keys().filter(|k| !x.contains_key(*k)) {
                    out.push(if at.is_empty() {
                        k.clone()
                    } else {
                        format!("{at}.{k}")
                    });
                }
            }
            _ if a != b => out.push(if at.is_empty() {
                "(root)".into()
            } else {
                at.into()
            }),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(a, b, "", &mut out);
    out
}

/// Deserialises a config value; unknown fields and wrong types name their path.
pub fn from_value(value: Value, origin: &str) -> Result<RunConfig> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        InputError::new(format!("{origin}: field `{path}`: {}", e.inner()))
    })
}

/// A run that passed every check, with what the checks computed; what `hra train` consumes.
pub struct ResolvedRun {
    /// The config as given.
    pub config: RunConfig,
    /// The training environments: `ppo.num_envs` envs on the training levels, stepped on the
    /// calling thread (the other cores belong to the network, burn.md §5.3).
    pub vec_env: VecEnvConfig,
    /// The trainer, resolved against the environment's spec.
    pub trainer: ResolvedTrainer,
}

/// What a run directory's `config.json` holds: the config and what it resolved to (read and
/// written by [`crate::run_dir`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    /// The run's config (a valid config file on its own).
    pub run: RunConfig,
    /// What resolution computed from it.
    pub resolved: ResolvedFacts,
}

/// The computed part of a [`RunRecord`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResolvedFacts {
    /// The hra version that resolved it.
    pub hra_version: String,
    /// The environment: id, actions, observation shape, step limit.
    pub env: EnvSpec,
    /// The training levels.
    pub train_levels: LevelRange,
    /// Discounts the value heads learn (differ from `advantage.gammas` under reading A).
    pub head_gammas: Vec<f64>,
    /// Riemann abscissae (HRA-Hyp only).
    pub abscissae: Option<Vec<f64>>,
    /// Combiner weights, one per head.
    pub weights: Vec<f64>,
    /// Updates the run makes (`total_steps` rounded down to whole batches).
    pub updates: usize,
    /// Transitions per update (`ppo.num_envs × ppo.num_steps`).
    pub batch_size: usize,
    /// Transitions per minibatch.
    pub minibatch_size: usize,
    /// SHA-256 of the imported Procgen assets' `manifest.json` when `env.art = "procgen"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub procgen_assets: Option<String>,
}

/// A level range `start .. start + count`; `count = 0` means unbounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LevelRange {
    /// First level seed.
    pub start: u64,
    /// Number of levels (0 = unbounded).
    pub count: u64,
}

impl RunConfig {
    /// Checks everything serde cannot, once, and computes what training needs.
    ///
    /// # Errors
    /// An [`InputError`] naming the field by its JSON path and the fix.
    pub fn resolve(mut self) -> Result<ResolvedRun> {
        crate::backend::check(self.backend).map_err(InputError::new)?;
        self.env.id = self.env.registered_id()?;
        if self.eval.interval > 0 && self.eval.episodes == 0 {
            return Err(InputError::new(
                "eval.episodes: must be at least 1 when eval.interval > 0 (e.g. 64), or set eval.interval = 0",
            ));
        }
        let spec = hra_envs::spec(&self.env.id, self.env.obs)
            .map_err(|e| InputError::new(format!("env.id: {e}")))?;
        if self.env.art == Art::Procgen && hra_envs::procgen::parse_env_id(&self.env.id).is_none() {
            return Err(InputError::new(format!(
                "env.art: \"procgen\" is only for procgen-* envs, not {}; set \"hra\" or remove the field",
                self.env.id
            )));
        }
        let mut vec_env =
            VecEnvConfig::new(&self.env.id, self.env.obs, self.ppo.num_envs, self.seed);
        vec_env.art = self.env.art;
        vec_env.levels = LevelSampler::train(self.env.level_start, self.env.num_levels)
            .map_err(|e| InputError::new(format!("env.level_start/env.num_levels: {e}")))?;
        let trainer = TrainerConfig {
            seed: self.seed,
            total_steps: self.total_steps,
            ppo: self.ppo.clone(),
            advantage: self.advantage.clone(),
            net: self.net.clone(),
            episode_window: self.log.episode_window,
        };
        // hra-apdac owns the rule between `algo` and `net.arch`; the trainer resolves the rest.
        let trainer = hra_apdac::check_algo_arch(self.algo == Algo::Apdac, self.net.arch)
            .and_then(|()| trainer.resolve(&spec))
            .map_err(|e| InputError::new(message(&e)))?;
        Ok(ResolvedRun {
            config: self,
            vec_env,
            trainer,
        })
    }
}

impl ResolvedRun {
    /// The imported Procgen assets' manifest hash when the run draws procgen's pictures
    /// (`env.art = "procgen"`), `None` for hra's art. Commands that draw call this before any
    /// work, so a missing or damaged import stops them with one line naming the fix.
    ///
    /// # Errors
    /// An [`InputError`] naming `hra env assets procgen`.
    pub fn procgen_assets(&self) -> Result<Option<String>> {
        art_assets(self.config.env.art)
    }

    /// The record written as the run directory's `config.json`; `procgen_assets` is
    /// [`ResolvedRun::procgen_assets`]'s hash.
    pub fn record_with(&self, procgen_assets: Option<String>) -> RunRecord {
        let mut record = self.record();
        record.resolved.procgen_assets = procgen_assets;
        record
    }

    /// The record written as the run directory's `config.json`, without the assets' hash.
    pub fn record(&self) -> RunRecord {
        let heads = self.trainer.heads();
        let ppo = &self.config.ppo;
        RunRecord {
            run: self.config.clone(),
            resolved: ResolvedFacts {
                hra_version: env!("CARGO_PKG_VERSION").to_string(),
                env: self.trainer.env().clone(),
                train_levels: LevelRange {
                    start: self.vec_env.levels.start_level(),
                    count: self.vec_env.levels.num_levels(),
                },
                head_gammas: heads.head_gammas.as_slice().to_vec(),
                abscissae: heads.abscissae.clone(),
                weights: heads.weights.clone(),
                updates: self.trainer.total_updates(),
                batch_size: ppo.batch_size(),
                minibatch_size: ppo.minibatch_size(),
                procgen_assets: None,
            },
        }
    }
}

/// The JSON path in a run config of a trainer field: the one place where the library's typed
/// fields meet this binary's config layout.
pub fn json_path(field: TrainerField) -> String {
    match field {
        TrainerField::TotalSteps => "total_steps".into(),
        TrainerField::EpisodeWindow => "log.episode_window".into(),
        TrainerField::Ppo(f) => format!("ppo.{}", f.name()),
        TrainerField::Advantage(f) => format!("advantage.{}", f.name()),
        // The head count comes from the discounts, the shapes from the environment.
        TrainerField::Net(NetField::NumHeads) => "advantage.gammas".into(),
        TrainerField::Net(NetField::NumActions | NetField::ObsShape) => "env.id".into(),
        TrainerField::Net(f) => format!("net.{}", f.name()),
    }
}

/// A trainer config error as the user reads it: `json.path: problem and fix`.
fn message(e: &ConfigError) -> String {
    format!("{}: {}", json_path(e.field), e.problem)
}

/// The manifest hash of the imported Procgen assets when `art` is `Art::Procgen` (loading and
/// checking them once per process), `None` for `Art::Hra`.
///
/// # Errors
/// An [`InputError`] naming `hra env assets procgen` when they are missing or damaged.
pub fn art_assets(art: Art) -> Result<Option<String>> {
    match art {
        Art::Hra => Ok(None),
        Art::Procgen => hra_envs::procgen::assets::ProcgenAssets::shared()
            .map(|a| Some(a.manifest_hash().to_string()))
            .map_err(|e| InputError::new(format!("env.art = \"procgen\": {e}"))),
    }
}

#[cfg(test)]
mod tests;
