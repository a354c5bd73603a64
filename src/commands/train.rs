//! `hra train CONFIG [--set path=value]… [--out DIR]` and `hra train --resume DIR`: resolve the
//! config, write it into the run directory, train with a progress display, and write
//! `metrics.csv` (one row per update), `eval.csv`, checkpoints, TensorBoard events (with
//! `log.tensorboard`), `summary.json` and `curves.png` (docs/runs.md).

use std::fs::{self, File};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result};
use hra_core::sample_stats;
use hra_envs::AchievementRates;
use hra_ppo::{Checkpoint, PhaseTimes, PpoError, Trainer, UpdateMetrics};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use crate::config::{self, ResolvedFacts, ResolvedRun, RunConfig};
use crate::flat_record::FlatRecord;
use crate::run_dir::{self, CsvFile, EvalRow, Refusal, Split, Status, checkpoint, keep_rows};
use crate::tensorboard::EventWriter;
use crate::{InputError, TrainingStopped};

/// Arguments of `hra train`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Run config (JSON), e.g. configs/minigrid-multiroom.json (not with --resume).
    #[arg(required_unless_present = "resume")]
    pub config: Option<PathBuf>,
    /// Override a field: --set ppo.learning_rate=3e-4 --set advantage.mode=hra-hyp (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Run directory (default: runs/NAME-sSEED-UNIXTIME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Resolve and check the config, print it, and exit without training.
    #[arg(long)]
    pub check: bool,
    /// Continue the run in RUN_DIR from its latest good checkpoint.
    #[arg(long, value_name = "RUN_DIR", conflicts_with_all = ["config", "out", "check"])]
    pub resume: Option<PathBuf>,
    /// With --resume: accept --set changes to the saved config.
    #[arg(long, requires = "resume")]
    pub force: bool,
}

/// Logs the numeric cells of a CSV row as TensorBoard scalars `PREFIX<column>` at `step` (empty
/// cells, text cells and the step counters are left out).
fn log_scalars(tb: &mut EventWriter, step: u64, prefix: &str, row: &FlatRecord) -> Result<()> {
    let tags: Vec<(String, f64)> = row
        .names
        .iter()
        .zip(&row.cells)
        .filter(|(name, _)| *name != "update" && *name != "global_step")
        .filter_map(|(name, cell)| Some((format!("{prefix}{name}"), cell.parse().ok()?)))
        .collect();
    let values: Vec<(&str, f64)> = tags.iter().map(|(t, v)| (t.as_str(), *v)).collect();
    Ok(tb.scalars(step as i64, &values)?)
}

/// The mean return for people to read: three decimals, or `-` before the first episode.
fn shown_return(r: Option<f64>) -> String {
    r.map_or_else(|| "-".into(), |r| format!("{r:.3}"))
}

/// Runs `hra train`.
pub fn run(args: Args) -> Result<ExitCode> {
    if let Some(run_dir) = &args.resume {
        return resume(run_dir, &args.sets, args.force);
    }
    let path = args
        .config
        .as_deref()
        .context("a config file is required")?;
    let origin = path.display().to_string();
    let value = config::load_value(path, &args.sets)?;
    let cfg: RunConfig = config::from_value(value, &origin)?;
    let resolved = cfg.resolve()?;
    if args.check {
        let resolved_json = serde_json::to_string_pretty(&resolved.record())
            .context("serialising the resolved config")?;
        println!("{resolved_json}");
        return Ok(ExitCode::SUCCESS);
    }
    let record = resolved.record_with(resolved.procgen_assets()?);
    let cfg = &resolved.config;

    let run_dir = match &args.out {
        Some(dir) => dir.clone(),
        None => {
            let secs = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0);
            PathBuf::from("runs").join(format!("{}-s{}-{secs}", cfg.name, cfg.seed))
        }
    };
    if run_dir::metrics_csv(&run_dir).exists() {
        return Err(InputError::new(format!(
            "--out {}: this directory already holds a run (metrics.csv); choose another directory",
            run_dir.display()
        )));
    }
    fs::create_dir_all(&run_dir)
        .with_context(|| format!("creating run directory {}", run_dir.display()))?;
    // The resolved run is saved before step 0 (docs/ARCHITECTURE.md, "Config and CLI").
    run_dir::write_record(&run_dir, &record)?;

    // The whole run executes on a worker of its own compute pool (`threads`; 0 = one per core).
    // Burn's CPU backends split ops with rayon; from a thread outside the pool every split op is
    // a cross-thread hand-off, and with the pool installed the caller is worker 0 and works too.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.threads)
        .build()
        .context("configuring the compute thread pool")?;
    pool.install(|| train_in_pool(resolved, &run_dir, None))
}

/// `hra train --resume RUN_DIR`: the saved run (with `--set` changes only under `--force`) from
/// its newest checkpoint that reads back.
fn resume(run_dir: &Path, sets: &[String], force: bool) -> Result<ExitCode> {
    let record = run_dir::read_record(run_dir, "--resume")?;
    let saved = serde_json::to_value(&record.run).context("serialising the saved config")?;
    let mut value = saved;
    for set in sets {
        config::apply_set(&mut value, set)?;
    }
    let cfg = config::from_value(value, &run_dir::config_json(run_dir).display().to_string())?;
    let status = run_dir::status(run_dir, "--resume", &cfg, &[])?;
    let changed = status.changed();
    // A resume goes on into exactly the run trained to the new total from the start, shorter or
    // longer, when only total_steps changed and the learning rate does not anneal.
    let extends = matches!(
        status,
        Status::Extend(_) | Status::Refuse(Refusal::Shorter { exact: true, .. })
    );
    let why = match &status {
        Status::Refuse(Refusal::Anneals { wanted } | Refusal::Shorter { wanted, .. })
            if !extends =>
        {
            Some(format!(
                "--set total_steps changes the learning-rate schedule (ppo.anneal_lr is true), so \
                 the run would not be the one trained to {wanted} steps from the start"
            ))
        }
        Status::Refuse(Refusal::Changed(changed)) => Some(format!(
            "--set changes {} of the saved run",
            changed.join(", ")
        )),
        _ => None,
    };
    if let Some(why) = why
        && !force
    {
        return Err(InputError::new(format!(
            "--resume {}: {why}; add --force to resume with the change",
            run_dir.display(),
        )));
    }
    let resolved = cfg.resolve()?;
    let now = resolved.record_with(resolved.procgen_assets()?);
    // The saved facts as this hra resolves them, but for the version and (when --set changed the
    // config, e.g. extended the run) the number of updates, which total_steps sets.
    let same_resolution = ResolvedFacts {
        hra_version: record.resolved.hra_version.clone(),
        updates: if changed.is_empty() {
            now.resolved.updates
        } else {
            record.resolved.updates
        },
        ..now.resolved.clone()
    } == record.resolved;
    if !same_resolution && !force {
        return Err(InputError::new(format!(
            "--resume {}: this hra resolves the saved config differently from the hra that wrote it; add --force to resume anyway",
            run_dir.display()
        )));
    }
    let Some((checkpoint, path)) = checkpoint::latest_good(run_dir)? else {
        return Err(InputError::new(format!(
            "--resume {}: no readable checkpoint in {}",
            run_dir.display(),
            checkpoint::dir_of(run_dir).display()
        )));
    };
    let total = resolved.trainer.total_updates();
    if checkpoint.state.update >= total {
        println!(
            "the run in {} is finished ({total} of {total} updates)",
            run_dir.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    if !changed.is_empty() {
        run_dir::write_record(run_dir, &now)?;
    }
    if extends {
        println!(
            "total_steps {} -> {}: the run goes on to {total} updates (the learning rate does not anneal, so this is the run trained to {} from the start)",
            record.run.total_steps, resolved.config.total_steps, resolved.config.total_steps
        );
    }
    println!(
        "resuming {} from {} (update {} of {total})",
        run_dir.display(),
        path.display(),
        checkpoint.state.update
    );
    // Rows written after the checkpoint are dropped: the resumed run writes them again.
    keep_rows(&run_dir::metrics_csv(run_dir), |update| {
        update <= checkpoint.state.update
    })?;
    // An evaluation at the checkpoint's update off the `eval.interval` schedule is the one forced
    // after the saved run's last update: an extended run drops it, as the run trained to the new
    // total never made it. Earlier rows are kept whatever the schedule says now.
    let (at, interval) = (checkpoint.state.update, resolved.config.eval.interval);
    keep_rows(&run_dir::eval_csv(run_dir), |update| {
        update < at || (update == at && interval > 0 && update % interval == 0)
    })?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(resolved.config.threads)
        .build()
        .context("configuring the compute thread pool")?;
    pool.install(|| train_in_pool(resolved, run_dir, Some(checkpoint)))
}

/// summary.json's `training_episodes`: Crafter's own score protocol, each achievement's success
/// rate over every training episode of the run and their Crafter score (crafter.md §14), with the
/// columns named as in eval.csv (`crafter_score`, `success_<achievement>`, percent) so that
/// `hra report --over training` scores the same `--metric` names.
fn training_episodes(rates: &AchievementRates, episodes: u64) -> Result<serde_json::Value> {
    let mut value =
        AchievementRates::serialize_columns(&Some(rates.clone()), serde_json::value::Serializer)
            .context("serialising the training episodes' achievements")?;
    value["episodes"] = json!(episodes);
    Ok(value)
}

/// Steps 1-3 of `hra train` once the run directory exists: build, train with progress and
/// `metrics.csv`, write `summary.json`.
fn train_in_pool(run: ResolvedRun, run_dir: &Path, from: Option<Checkpoint>) -> Result<ExitCode> {
    let ResolvedRun {
        config: cfg,
        vec_env,
        trainer,
    } = run;
    let heads = trainer.heads().clone();
    let device = crate::backend::device(cfg.backend).map_err(InputError::new)?;
    let venv = hra_envs::VecEnv::new(&vec_env).context("building the environments")?;
    let mut trainer = match &from {
        None => Trainer::new(trainer, venv, device),
        Some(c) => Trainer::resume(trainer, venv, device, c),
    }
    .map_err(|e| InputError::new(format!("{e}")))?;
    let total = trainer.total_updates();
    let steps_total = (total * cfg.ppo.batch_size()) as u64;

    let mut csv = CsvFile::open(&run_dir::metrics_csv(run_dir))?;
    let mut eval_csv = CsvFile::open(&run_dir::eval_csv(run_dir))?;
    let mut tensorboard = if cfg.log.tensorboard {
        let mut writer = EventWriter::create(&run_dir::tensorboard_dir(run_dir))?;
        if let Some(c) = &from {
            // TensorBoard drops what the interrupted process logged after the checkpoint.
            writer.restart(c.state.global_step as i64 + 1)?;
        }
        Some(writer)
    } else {
        None
    };
    let train_levels = vec_env.levels;
    let achievement_names = hra_envs::achievement_names(&cfg.env.id);
    let score_range = hra_envs::score_range(&cfg.env.id);

    let tty = std::io::stdout().is_terminal();
    let bar = if tty {
        let bar = ProgressBar::new(steps_total);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} steps  {msg}",
            )
            .context("progress template")?,
        );
        Some(bar)
    } else {
        println!(
            "hra train: {} on {} ({}), {} updates of {} steps, heads γ = {:?}, weights = {:?}, run dir {}",
            cfg.env.id,
            cfg.backend,
            serde_json::to_value(cfg.advantage.mode)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default(),
            total,
            cfg.ppo.batch_size(),
            heads.head_gammas.as_slice(),
            heads.weights,
            run_dir.display()
        );
        None
    };

    let started = Instant::now();
    let mut last: Option<UpdateMetrics> = None;
    let mut times = PhaseTimes::default();
    while trainer.updates_done() < total {
        let m = match trainer.update() {
            Ok(m) => m,
            Err(e @ PpoError::NonFinite { .. }) => {
                let kept = match checkpoint::list(run_dir)?.first() {
                    Some((_, path)) => format!("its last checkpoint is kept: {}", path.display()),
                    None => "no checkpoint was written yet".into(),
                };
                return Err(anyhow::Error::new(TrainingStopped(format!(
                    "{e}; the run stopped, {kept}"
                ))));
            }
            Err(e) => return Err(e).context("training update"),
        };
        let cells = csv.write(&m)?;
        if let Some(tb) = &mut tensorboard {
            log_scalars(tb, m.global_step, "train/", &cells)?;
        }
        let is_last = m.update == total;
        if cfg.eval.interval > 0 && (m.update % cfg.eval.interval == 0 || is_last) {
            let policy = trainer.policy();
            for (split, levels) in [
                (Split::Train, train_levels),
                (Split::Test, train_levels.complement()),
            ] {
                let spec = hra_ppo::EvalSpec {
                    env_id: cfg.env.id.clone(),
                    obs: cfg.env.obs,
                    art: cfg.env.art,
                    levels,
                    episodes: cfg.eval.episodes,
                    num_envs: cfg.ppo.num_envs,
                    greedy: cfg.eval.greedy,
                    seed: hra_envs::profile::derive_seed(cfg.seed, m.update as u64, split as u64),
                };
                let episodes =
                    hra_ppo::evaluate(&policy, trainer.device(), &spec).context("evaluating")?;
                let row = EvalRow::new(m.update, m.global_step, split, &episodes, achievement_names, score_range);
                let cells = eval_csv.write(&row)?;
                if let Some(tb) = &mut tensorboard {
                    let prefix = match split {
                        Split::Train => "eval_train/",
                        Split::Test => "eval_test/",
                    };
                    log_scalars(tb, m.global_step, prefix, &cells)?;
                }
            }
        }
        if (cfg.checkpoint.interval > 0 && m.update % cfg.checkpoint.interval == 0) || is_last {
            let c = trainer.checkpoint().context("taking a checkpoint")?;
            checkpoint::write(run_dir, &c)?;
            checkpoint::prune(run_dir, cfg.checkpoint.keep)?;
        }
        if let Some(tb) = &mut tensorboard {
            tb.flush()?;
        }
        times += m.times;
        let msg = format!(
            "SPS {:.0}  return {}  episodes {}",
            m.sps,
            shown_return(m.episode_return),
            m.episodes
        );
        match &bar {
            Some(bar) => {
                bar.set_position(m.global_step);
                bar.set_message(msg);
            }
            None => println!("update {}/{total}  step {}  {msg}", m.update, m.global_step),
        }
        last = Some(m);
    }
    if let Some(bar) = &bar {
        bar.finish();
    }
    let wall = started.elapsed().as_secs_f64();
    let Some(last) = last else {
        // Resumed at the end: nothing left to run.
        return Ok(ExitCode::SUCCESS);
    };
    let mut summary = json!({
        "name": cfg.name,
        "algo": cfg.algo,
        "parameters": trainer.model().num_params(),
        "seed": cfg.seed,
        "backend": cfg.backend,
        "threads": cfg.threads,
        "env": cfg.env.id,
        "art": cfg.env.art,
        "mode": cfg.advantage.mode,
        "head_gammas": heads.head_gammas.as_slice(),
        "weights": heads.weights,
        "updates": last.update,
        "global_step": last.global_step,
        "episodes": last.episodes,
        "final_episode_return": last.episode_return,
        "final_episode_length": last.episode_length,
        "wall_s": wall,
        // This process's: a resumed run's rate counts the steps since it resumed.
        "sps": last.sps,
        "time_s": {
            "env": times.env_s,
            "inference": times.inference_s,
            "advantage": times.advantage_s,
            "update": times.update_s,
        },
    });
    if let Some(rates) = trainer.training_achievements() {
        summary["training_episodes"] = training_episodes(&rates, last.episodes)?;
    }
    if let Some(hash) = config::art_assets(cfg.env.art)? {
        summary["procgen_assets"] = json!(hash);
    }
    let text = serde_json::to_string_pretty(&summary).context("serialising summary.json")?;
    run_dir::write_atomic(&run_dir::summary_json(run_dir), text.as_bytes())?;
    // The curves are for people; a run whose training succeeded does not fail over a picture.
    if let Err(e) = run_dir::write_run_curves(run_dir) {
        eprintln!("warning: curves.png was not drawn: {e:#}");
    }
    println!(
        "done: {} steps in {wall:.1} s ({:.0} SPS), final return {}; run dir {}",
        last.global_step,
        last.global_step as f64 / wall.max(1e-9),
        shown_return(last.episode_return),
        run_dir.display()
    );
    Ok(ExitCode::SUCCESS)
}
