//! `hra bench rollout CONFIG [--set PATH=VALUE]… [--updates K] [--json]`: the run of a config
//! end to end, as `hra train` builds it (environments, network, backend, threads): K timed
//! updates after one warm-up, reported as the rollout's steps per second (environment stepping
//! and inference, the trainer's own [`hra_ppo::PhaseTimes`]) and the whole update's, with the
//! device's name. Nothing is written.
//!
//! `hra bench devices [--json]`: what each backend this binary was built with sees here (the
//! device's name, or the one line `hra train` would refuse it with), exit 0 either way.
//!
//! `hra bench train-step|infer --net impala|apdac|minigrid-cnn --size S --batch B --heads H
//! --threads T [--backend B] [--kernels nhwc|burn] [--json]`: how fast this machine runs a network as PPO uses it
//! ([`hra_ppo::throughput`]): samples per second (the median of timed blocks), the device it ran
//! on and, for the training step, where its time goes (forward + loss, backward, clipping,
//! Adam).
//!
//! The training step is the trainer's own ([`hra_ppo::PpoStep`]), with the `ppo` coefficients
//! (clip, value loss, entropy, gradient norm, learning rate, Adam epsilon) of `--config FILE`, a
//! run config read and resolved as `hra train` does, or of the default run otherwise.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use burn::prelude::Device;
use hra_nets::{Arch, NetConfig, TrunkModule};
use hra_ppo::PpoConfig;
use hra_ppo::throughput::{Inference, StepPhases, TrainStep, Workload, time_blocks};
use hra_stats::sample_stats;
use serde_json::json;

use crate::InputError;
use crate::backend::{self, Backend};
use crate::config;

/// Arguments of `hra bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand, Debug)]
enum What {
    /// One PPO minibatch step: forward, loss, backward, global clipping, Adam.
    TrainStep(TrainStepSettings),
    /// Rollout inference: the forward pass without autodiff, outputs read back.
    Infer(Settings),
    /// A run config end to end (environments + inference, and the whole update), as `hra
    /// train` runs it; writes nothing.
    Rollout(RolloutSettings),
    /// Every backend (flex, ndarray, wgpu, cuda) and what it sees here: the device's name, or
    /// why not (not compiled in, no driver, no device); exits 0 either way.
    Devices(DevicesSettings),
}

/// `hra bench rollout`'s settings.
#[derive(clap::Args, Debug)]
struct RolloutSettings {
    /// Run config (JSON), e.g. configs/procgen-coinrun.json, read and resolved as `hra train`
    /// reads it.
    config: PathBuf,
    /// Override a field, as `hra train --set` (repeatable), e.g. --set env.art=hra.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    sets: Vec<String>,
    /// Timed updates (after one warm-up update, which autotunes and fills the caches).
    #[arg(long, default_value_t = 3)]
    updates: usize,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// `hra bench devices`' settings.
#[derive(clap::Args, Debug)]
struct DevicesSettings {
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// The training step's settings: the workload, and whose coefficients it trains with.
#[derive(clap::Args, Debug)]
struct TrainStepSettings {
    /// Run config whose `ppo` coefficients the step uses (clip_coef, clip_value_loss, vf_coef,
    /// ent_coef, max_grad_norm, learning_rate, adam_eps), read as `hra train` reads it; default:
    /// the default run's. The workload (network, size, batch, ...) comes from the flags.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    #[command(flatten)]
    settings: Settings,
}

/// The workload and how to time it.
#[derive(clap::Args, Debug)]
struct Settings {
    /// Network: impala, apdac or minigrid-cnn.
    #[arg(long, default_value = "impala")]
    net: String,
    /// Observation side: S×S×3 (64 Procgen/Crafter, 56 MiniGrid RGB, 7 MiniGrid symbolic).
    #[arg(long, default_value_t = 64)]
    size: usize,
    /// Samples per step (default: 256 for train-step, 64 for infer).
    #[arg(long)]
    batch: Option<usize>,
    /// Value heads.
    #[arg(long, default_value_t = 5)]
    heads: usize,
    /// Actions (logits): 15 Procgen, 17 Crafter, 7 MiniGrid.
    #[arg(long, default_value_t = 15)]
    actions: usize,
    /// Compute threads (the rayon pool the CPU backends split ops on).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Backend: flex, ndarray, wgpu or cuda.
    #[arg(long, default_value = "flex")]
    backend: String,
    /// CPU kernels of the IMPALA/APDAC convolutions: nhwc (channels-last, the default) or burn
    /// (Burn's Conv2d/MaxPool2d); overrides HRA_CPU_KERNELS.
    #[arg(long)]
    kernels: Option<String>,
    /// Timed blocks; the reported speed is their median.
    #[arg(long, default_value_t = 5)]
    blocks: usize,
    /// Each block repeats the step for at least this many seconds.
    #[arg(long, default_value_t = 2.0)]
    block_secs: f64,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Runs `hra bench`.
pub fn run(args: Args) -> Result<ExitCode> {
    let (name, settings, config) = match &args.what {
        What::TrainStep(s) => ("train-step", &s.settings, s.config.as_deref()),
        What::Infer(s) => ("infer", s, None),
        What::Devices(s) => return devices(s),
        What::Rollout(s) => return rollout(s),
    };
    let ppo = match config {
        Some(path) => ppo_of_config(path)?,
        None => PpoConfig::default(),
    };
    let arch: Arch = serde_json::from_value(serde_json::Value::String(settings.net.clone()))
        .map_err(|_| {
            InputError::new(format!(
                "--net {}: unknown network; use impala, apdac or minigrid-cnn",
                settings.net
            ))
        })?;
    let backend = Backend::from_flag(&settings.backend)?;
    let device = backend::device(backend).map_err(InputError::new)?;
    let device_name = backend::device_name(backend, &device);
    for (flag, v) in [
        ("--size", settings.size),
        ("--heads", settings.heads),
        ("--actions", settings.actions),
        ("--blocks", settings.blocks),
        ("--threads", settings.threads),
    ] {
        if v == 0 {
            return Err(InputError::new(format!("{flag} 0: must be at least 1")));
        }
    }
    if let Some(name) = &settings.kernels {
        hra_nets::nhwc_ops::set_cpu_kernels(backend::parse_cpu_kernels(
            &format!("--kernels {name}"),
            name,
        )?);
    }
    // What the trunk really runs: Burn's modules on a backend without the NHWC kernels (wgpu).
    let kernels = if hra_nets::nhwc_ops::enabled_on(&device) {
        "nhwc"
    } else {
        "burn"
    };
    let batch = settings
        .batch
        .unwrap_or(if name == "infer" { 64 } else { 256 });
    if batch == 0 {
        return Err(InputError::new("--batch 0: must be at least 1"));
    }
    let workload = Workload {
        net: NetConfig {
            arch,
            obs_scale: 1.0 / 255.0,
            ..NetConfig::default()
        },
        obs_hwc: [settings.size, settings.size, 3],
        actions: settings.actions,
        heads: settings.heads,
        batch,
    };
    let pool = backend::compute_pool(settings.threads)?;
    let (seconds, phases, parameters) = pool.install(|| match arch {
        Arch::Apdac => {
            measure::<hra_apdac::Trunk>(name, &workload, &ppo, &device, settings, config)
        }
        Arch::Impala | Arch::MinigridCnn => {
            measure::<hra_nets::Trunk>(name, &workload, &ppo, &device, settings, config)
        }
    })?;
    let mut per_block: Vec<f64> = seconds.iter().map(|s| batch as f64 / s).collect();
    let blocks_in_order = per_block.clone();
    per_block.sort_by(f64::total_cmp);
    let samples_per_s = sample_stats::percentile(&per_block, 50.0);
    let split = phases.map(|p| {
        let total = p.total_s().max(f64::MIN_POSITIVE);
        json!({
            "forward_loss": 100.0 * p.forward_loss_s / total,
            "backward": 100.0 * p.backward_s / total,
            "clip": 100.0 * p.clip_s / total,
            "adam": 100.0 * p.adam_s / total,
        })
    });
    let report = json!({
        "bench": name,
        "net": settings.net,
        "size": settings.size,
        "batch": batch,
        "heads": settings.heads,
        "actions": settings.actions,
        "threads": settings.threads,
        "backend": backend,
        "device": device_name,
        "kernels": kernels,
        "config": config.map(|p| p.display().to_string()),
        "parameters": parameters,
        "blocks": settings.blocks,
        "samples_per_s": samples_per_s,
        "samples_per_s_blocks": blocks_in_order,
        "ms_per_step": 1e3 * batch as f64 / samples_per_s,
        "phases_percent": split,
    });
    let text = if settings.json {
        serde_json::to_string_pretty(&report).context("serialising the report")? + "\n"
    } else {
        let split = phases.map_or_else(String::new, |p| {
            let total = p.total_s().max(f64::MIN_POSITIVE);
            format!(
                "; forward+loss {:.0} %, backward {:.0} %, clip {:.0} %, adam {:.0} %",
                100.0 * p.forward_loss_s / total,
                100.0 * p.backward_s / total,
                100.0 * p.clip_s / total,
                100.0 * p.adam_s / total
            )
        });
        format!(
            "{name} {} {}x{}x3 batch {batch} heads {} on {backend} ({device_name}, {kernels} kernels, {} threads): {samples_per_s:.1} samples/s (median of {} blocks, {:.1}–{:.1}){split}\n",
            settings.net,
            settings.size,
            settings.size,
            settings.heads,
            settings.threads,
            settings.blocks,
            per_block.first().copied().unwrap_or(f64::NAN),
            per_block.last().copied().unwrap_or(f64::NAN),
        )
    };
    crate::print_stdout(&text)?;
    Ok(ExitCode::SUCCESS)
}

/// `hra bench rollout`: the config's run built as `hra train` builds it, one warm-up update,
/// then `updates` timed ones; steps per second of the rollout (env + inference) and of the whole
/// update, each the median over the timed updates.
fn rollout(settings: &RolloutSettings) -> Result<ExitCode> {
    if settings.updates == 0 {
        return Err(InputError::new("--updates 0: time at least one update"));
    }
    let origin = settings.config.display().to_string();
    let value = config::load_value(&settings.config, &settings.sets)?;
    let resolved = config::from_value(value, &origin)?.resolve()?;
    let cfg = resolved.config.clone();
    let device = backend::device(cfg.backend).map_err(InputError::new)?;
    let device_name = backend::device_name(cfg.backend, &device);
    let wanted = 1 + settings.updates;
    let total = resolved.trainer.total_updates();
    if total < wanted {
        return Err(InputError::new(format!(
            "{origin}: total_steps gives {total} updates, fewer than the {wanted} this bench makes (1 warm-up + --updates {}); raise total_steps with --set total_steps=N or lower --updates",
            settings.updates
        )));
    }
    let times = backend::compute_pool(cfg.threads)?.install(|| match cfg.algo {
        config::Algo::Ppo => time_updates::<hra_nets::Trunk>(resolved, device, wanted),
        config::Algo::Apdac => time_updates::<hra_apdac::Trunk>(resolved, device, wanted),
    })?;
    let steps = cfg.ppo.batch_size() as f64;
    let median = |per_update: &dyn Fn(&hra_ppo::PhaseTimes) -> f64| {
        let mut sps: Vec<f64> = times[1..]
            .iter()
            .map(|t| steps / per_update(t).max(f64::MIN_POSITIVE))
            .collect();
        sps.sort_by(f64::total_cmp);
        sample_stats::percentile(&sps, 50.0)
    };
    let rollout_sps = median(&|t| t.env_s + t.inference_s);
    let update_sps = median(&|t| t.env_s + t.inference_s + t.advantage_s + t.update_s);
    // Each phase's share of the timed updates' time: env, inference, advantage, update.
    let mut timed = hra_ppo::PhaseTimes::default();
    for t in &times[1..] {
        timed += *t;
    }
    let phases = [
        timed.env_s,
        timed.inference_s,
        timed.advantage_s,
        timed.update_s,
    ];
    let all = phases.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    // The warm-up update's seconds: on a GPU the first use of each kernel shape compiles it (and,
    // with autotune, times its candidates), so this is what a run pays once per process.
    let w = &times[0];
    let warmup_s = w.env_s + w.inference_s + w.advantage_s + w.update_s;
    let [env, inference, advantage, update] = phases.map(|s| 100.0 * s / all);
    let report = json!({
        "bench": "rollout",
        "config": origin,
        "env": cfg.env.id,
        "num_envs": cfg.ppo.num_envs,
        "num_steps": cfg.ppo.num_steps,
        "backend": cfg.backend,
        "device": device_name,
        "threads": cfg.threads,
        "updates": settings.updates,
        "rollout_steps_per_s": rollout_sps,
        "update_steps_per_s": update_sps,
        "warmup_update_s": warmup_s,
        "phases_percent": {
            "env": env,
            "inference": inference,
            "advantage": advantage,
            "update": update,
        },
    });
    let text = if settings.json {
        serde_json::to_string_pretty(&report).context("serialising the report")? + "\n"
    } else {
        format!(
            "rollout {} ({} envs × {} steps) on {} ({device_name}, {}): {rollout_sps:.0} steps/s env + inference, {update_sps:.0} steps/s with the update (median of {} updates after 1 warm-up of {warmup_s:.1} s; env {env:.0} %, inference {inference:.0} %, advantage {advantage:.0} %, update {update:.0} %)\n",
            cfg.env.id,
            cfg.ppo.num_envs,
            cfg.ppo.num_steps,
            cfg.backend,
            match cfg.threads {
                0 => "all cores".to_string(),
                n => format!("{n} threads"),
            },
            settings.updates,
        )
    };
    crate::print_stdout(&text)?;
    Ok(ExitCode::SUCCESS)
}

/// `updates` updates of the resolved run on trunk `T` (the first being the warm-up), each one's
/// phase times.
fn time_updates<T: TrunkModule>(
    run: config::ResolvedRun,
    device: Device,
    updates: usize,
) -> Result<Vec<hra_ppo::PhaseTimes>> {
    let venv = hra_envs::VecEnv::new(&run.vec_env).context("building the environments")?;
    let mut trainer = hra_ppo::TrainerOn::<T>::new(run.trainer, venv, device)
        .map_err(|e| InputError::new(format!("{e}")))?;
    (0..updates)
        .map(|_| trainer.update().map(|m| m.times).context("training update"))
        .collect()
}

/// `hra bench devices`: one line per backend (`NAME: DEVICE` or `NAME: unusable: WHY`), or with
/// `--json` `{"backends": [{backend, compiled, usable, device | reason}]}`.
fn devices(settings: &DevicesSettings) -> Result<ExitCode> {
    let reports = backend::device_reports();
    let text = if settings.json {
        serde_json::to_string_pretty(&json!({ "backends": reports }))
            .context("serialising the report")?
            + "\n"
    } else {
        reports
            .iter()
            .map(|r| match (&r.device, &r.reason) {
                (Some(device), _) => format!("{}: {device}\n", r.backend),
                (None, reason) => format!(
                    "{}: unusable: {}\n",
                    r.backend,
                    reason.as_deref().unwrap_or("no device")
                ),
            })
            .collect()
    };
    crate::print_stdout(&text)?;
    Ok(ExitCode::SUCCESS)
}

/// Times `name` (`train-step` or `infer`) on `workload`'s network, built on trunk `T`: the
/// seconds of each block, the train step's phases, and the parameter count.
fn measure<T: TrunkModule>(
    name: &str,
    workload: &Workload,
    ppo: &PpoConfig,
    device: &Device,
    settings: &Settings,
    config: Option<&Path>,
) -> Result<(Vec<f64>, Option<StepPhases>, usize)> {
    let bad_net = |e: hra_nets::NetError| InputError::new(format!("--net {}: {e}", settings.net));
    Ok(match name {
        "train-step" => {
            let mut step = TrainStep::<T>::new(workload, ppo, device).map_err(bad_net)?;
            let parameters = step.num_params();
            let mut phases = StepPhases::default();
            let mut warm = StepPhases::default();
            let mut diverged = step.run(&mut warm).err();
            let seconds = time_blocks(0, settings.blocks, settings.block_secs, || {
                if let Err(e) = step.run(&mut phases) {
                    diverged.get_or_insert(e);
                }
            });
            if let Some(e) = diverged {
                let coefficients = config.map_or_else(
                    || "the default coefficients".to_string(),
                    |p| format!("--config {}", p.display()),
                );
                return Err(InputError::new(format!(
                    "{coefficients}: the step's {} became {}; lower ppo.learning_rate",
                    e.term, e.value
                )));
            }
            (seconds, Some(phases), parameters)
        }
        _ => {
            let mut infer = Inference::<T>::new(workload, device).map_err(bad_net)?;
            let parameters = infer.num_params();
            let seconds = time_blocks(1, settings.blocks, settings.block_secs, || infer.run());
            (seconds, None, parameters)
        }
    })
}

/// The `ppo` section of the run config at `path`, read, deserialised and resolved as `hra train`
/// does ([`config::load_value`], [`config::from_value`], [`config::RunConfig::resolve`]).
///
/// # Errors
/// An [`InputError`] naming `--config`, the file and the field: an unreadable file, or what
/// `hra train FILE` reports for it.
fn ppo_of_config(path: &Path) -> Result<PpoConfig> {
    let shown = path.display().to_string();
    // Its errors start with the file's path: prefixed with the flag that gave it.
    let value =
        config::load_value(path, &[]).map_err(|e| InputError::new(format!("--config {e:#}")))?;
    let resolved = config::from_value(value, &format!("--config {shown}"))?
        .resolve()
        .map_err(|e| match e.downcast::<InputError>() {
            Ok(bad) => InputError::new(format!("--config {shown}: {bad}")),
            Err(e) => e,
        })?;
    Ok(resolved.config.ppo)
}
