//! `hra train CONFIG [--set path=value]… [--out DIR]`: resolve the config, write it into the run
//! directory, train with a progress display, write `metrics.csv` (one row per update) and
//! `summary.json`.

use std::fs::{self, File};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result};
use hra_ppo::{PhaseTimes, Trainer, UpdateMetrics};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use crate::config::{self, ResolvedRun, RunConfig};
use crate::{InputError, flat_record};

/// Arguments of `hra train`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Run config (JSON), e.g. configs/minigrid-multiroom.json.
    pub config: PathBuf,
    /// Override a field: --set ppo.learning_rate=3e-4 --set advantage.mode=hra-hyp (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Run directory (default: runs/NAME-sSEED-UNIXTIME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Resolve and check the config, print it, and exit without training.
    #[arg(long)]
    pub check: bool,
}

/// Writes `bytes` to `path` crash-safely: a temp file in the same directory, then rename.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp");
    fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    fs::rename(&tmp, path)
        .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
}

/// `metrics.csv`: one row per update, the columns of [`UpdateMetrics`]'s serde form
/// ([`flat_record`]), flushed after every row.
struct MetricsCsv {
    writer: csv::Writer<File>,
    columns: Option<Vec<String>>,
}

impl MetricsCsv {
    fn create(path: &Path) -> Result<Self> {
        let file = File::create(path).with_context(|| format!("creating {}", path.display()))?;
        Ok(Self {
            writer: csv::Writer::from_writer(file),
            columns: None,
        })
    }

    fn write(&mut self, m: &UpdateMetrics) -> Result<()> {
        let row = flat_record::flatten(m).context("metrics.csv")?;
        match &self.columns {
            None => {
                self.writer.write_record(&row.names)?;
                self.columns = Some(row.names);
            }
            Some(columns) => anyhow::ensure!(
                *columns == row.names,
                "metrics.csv: the columns changed between updates"
            ),
        }
        self.writer.write_record(&row.cells)?;
        self.writer.flush().context("flushing metrics.csv")
    }
}

/// The mean return for people to read: three decimals, or `-` before the first episode.
fn shown_return(r: Option<f64>) -> String {
    r.map_or_else(|| "-".into(), |r| format!("{r:.3}"))
}

/// Runs `hra train`.
pub fn run(args: Args) -> Result<ExitCode> {
    let origin = args.config.display().to_string();
    let value = config::load_value(&args.config, &args.sets)?;
    let cfg: RunConfig = config::from_value(value, &origin)?;
    let resolved = cfg.resolve()?;
    let resolved_json = serde_json::to_string_pretty(&resolved.record())
        .context("serialising the resolved config")?;
    let cfg = &resolved.config;
    if args.check {
        println!("{resolved_json}");
        return Ok(ExitCode::SUCCESS);
    }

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
    if run_dir.join("metrics.csv").exists() {
        return Err(InputError::new(format!(
            "--out {}: this directory already holds a run (metrics.csv); choose another directory",
            run_dir.display()
        )));
    }
    fs::create_dir_all(&run_dir)
        .with_context(|| format!("creating run directory {}", run_dir.display()))?;
    // The resolved run is saved before step 0 (docs/ARCHITECTURE.md, "Config and CLI").
    write_atomic(&run_dir.join("config.json"), resolved_json.as_bytes())?;

    // The whole run executes on a worker of its own compute pool (`threads`; 0 = one per core).
    // Burn's CPU backends split ops with rayon; from a thread outside the pool every split op is
    // a cross-thread hand-off, and with the pool installed the caller is worker 0 and works too.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.threads)
        .build()
        .context("configuring the compute thread pool")?;
    pool.install(|| train_in_pool(resolved, &run_dir))
}

/// Steps 1-3 of `hra train` once the run directory exists: build, train with progress and
/// `metrics.csv`, write `summary.json`.
fn train_in_pool(run: ResolvedRun, run_dir: &Path) -> Result<ExitCode> {
    let ResolvedRun {
        config: cfg,
        vec_env,
        trainer,
    } = run;
    let heads = trainer.heads().clone();
    let device = crate::backend::device(cfg.backend).map_err(InputError::new)?;
    let venv = hra_envs::VecEnv::new(&vec_env).context("building the environments")?;
    let mut trainer = Trainer::new(trainer, venv, device).context("building the trainer")?;
    let total = trainer.total_updates();
    let steps_total = (total * cfg.ppo.batch_size()) as u64;

    let mut csv = MetricsCsv::create(&run_dir.join("metrics.csv"))?;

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
    for _ in 0..total {
        let m = trainer.update().context("training update")?;
        csv.write(&m)?;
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
    let last = last.context("no update ran")?;
    let summary = json!({
        "name": cfg.name,
        "seed": cfg.seed,
        "backend": cfg.backend,
        "threads": cfg.threads,
        "env": cfg.env.id,
        "mode": cfg.advantage.mode,
        "head_gammas": heads.head_gammas.as_slice(),
        "weights": heads.weights,
        "updates": last.update,
        "global_step": last.global_step,
        "episodes": last.episodes,
        "final_episode_return": last.episode_return,
        "final_episode_length": last.episode_length,
        "wall_s": wall,
        "sps": last.global_step as f64 / wall.max(1e-9),
        "time_s": {
            "env": times.env_s,
            "inference": times.inference_s,
            "advantage": times.advantage_s,
            "update": times.update_s,
        },
    });
    let text = serde_json::to_string_pretty(&summary).context("serialising summary.json")?;
    write_atomic(&run_dir.join("summary.json"), text.as_bytes())?;
    println!(
        "done: {} steps in {wall:.1} s ({:.0} SPS), final return {}; run dir {}",
        last.global_step,
        last.global_step as f64 / wall.max(1e-9),
        shown_return(last.episode_return),
        run_dir.display()
    );
    Ok(ExitCode::SUCCESS)
}
