//! `hra report RUN_DIR... [--normalize minmax:TASK=LOW..HIGH,... | procgen | --baseline LABEL] [--reps N]
//! [--seed S] [--out DIR] [--json]`: the aggregate statistics of `--scores` mode
//! ([`super::report`]) over run directories of `hra train`.
//!
//! Each run scores the `--metric` column (`return_mean` by default; `crafter_score` for Crafter)
//! of the last `test` row of its `eval.csv` (the final held-out evaluation; `--over training`:
//! summary.json's count over every training episode) under the label `"{algo}/{advantage.mode}"`
//! of its `config.json` (HRA-Hyp runs add their γ reading: `ppo/hra-hyp-A`, `ppo/hra-hyp-B`), on
//! the task `env.id`. A label's runs on a task are ordered by seed: row `m` of its `[run][task]`
//! matrix holds the `m`-th seed of every task. Every label needs runs on every task, the same
//! number on each. docs/report.md ("Reports from run directories") states the rules.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use hra_stats::aggregate_metrics::ScoreMatrix;
use serde::Serialize;
use serde_json::Value;

use super::report::{self, Input, Ordered, Report};
use crate::InputError;
use crate::run_dir::{self, IdentityError, RunIdentity};

/// What `hra report` passes on for run directories.
pub struct Options {
    pub runs: Vec<PathBuf>,
    pub normalize: Option<String>,
    pub baseline: Option<String>,
    /// Run-config fields (dotted paths under `run`) appended to every label.
    pub label_with: Vec<String>,
    /// The `eval.csv` column each run scores: `return_mean`, `crafter_score`, `success_rate`, ….
    pub metric: String,
    /// Which episodes score a run.
    pub over: Over,
    pub out: Option<PathBuf>,
    pub reps: usize,
    pub seed: u64,
    pub json: bool,
}

/// Which episodes a run's score comes from.
#[derive(clap::ValueEnum, Serialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Over {
    /// The final held-out evaluation: the last `split = test` row of eval.csv.
    Test,
    /// Every training episode of the run: summary.json's `training_episodes` (Crafter's own
    /// protocol, crafter.md §14).
    Training,
}

impl Over {
    /// Where a run's score comes from, as the reports say it.
    fn describe(self) -> &'static str {
        match self {
            Over::Test => "the last held-out evaluation",
            Over::Training => "all training episodes",
        }
    }
}

/// One run directory's score.
#[derive(Serialize, Clone)]
struct RunScore {
    dir: String,
    seed: u64,
    task: String,
    /// The metric's value over the chosen episodes (`--over`: the last held-out test row, or
    /// every training episode), before normalisation.
    score: f64,
    #[serde(skip)]
    label: String,
}

/// The `--json` output (and `report.json`): `--scores` mode's object plus where it came from.
#[derive(Serialize)]
struct RunsReport<'a> {
    tasks: &'a [String],
    labels: Vec<&'a str>,
    /// The `eval.csv` column that was scored.
    metric: &'a str,
    /// The episodes it was scored on: `test` (the last held-out evaluation) or `training`
    /// (every training episode, summary.json).
    over: Over,
    /// Runs per task of every label.
    runs: Ordered<usize>,
    normalization: String,
    /// The normalised `[run][task]` matrix of every label (the `--scores` input format).
    scores: Ordered<Vec<Vec<f64>>>,
    /// Every run directory with its raw score, per label.
    sources: Ordered<Vec<RunScore>>,
    #[serde(flatten)]
    report: &'a Report,
}

/// Runs `hra report RUN_DIR...`.
pub fn run(opts: Options) -> Result<ExitCode> {
    refuse_repeated_runs(&opts.runs)?;
    let scores = opts
        .runs
        .iter()
        .map(|d| read_run(d, &opts.label_with, &opts.metric, opts.over))
        .collect::<Result<Vec<_>>>()?;
    let grouped = group(&scores)?;
    let normalization = normalize(
        &grouped,
        opts.normalize.as_deref(),
        opts.baseline.as_deref(),
        &opts.metric,
    )?;
    let algos = grouped
        .labels
        .iter()
        .map(|(label, rows)| {
            let matrix: Vec<Vec<f64>> = rows
                .iter()
                .map(|row| {
                    row.iter()
                        .enumerate()
                        .map(|(k, r)| normalization.apply(k, r.score))
                        .collect()
                })
                .collect();
            (label.clone(), matrix)
        })
        .collect::<Vec<_>>();
    let input = Input {
        tasks: grouped.tasks.clone(),
        algos: algos
            .iter()
            .map(|(l, m)| {
                let matrix = ScoreMatrix::from_rows(m)
                    .map_err(|e| InputError::new(format!("label {l}: scores{e}")))?;
                Ok((l.clone(), matrix))
            })
            .collect::<Result<Vec<_>>>()?,
        reps: Some(opts.reps),
    };
    let result = report::compute(&input, opts.reps, opts.seed);
    let out = RunsReport {
        tasks: &grouped.tasks,
        labels: grouped.labels.iter().map(|(l, _)| l.as_str()).collect(),
        metric: &opts.metric,
        over: opts.over,
        runs: Ordered(
            grouped
                .labels
                .iter()
                .map(|(l, rows)| (l.clone(), rows.len()))
                .collect(),
        ),
        normalization: normalization.describe(),
        scores: Ordered(algos),
        sources: Ordered(
            grouped
                .labels
                .iter()
                .map(|(l, rows)| (l.clone(), rows.iter().flatten().cloned().collect()))
                .collect(),
        ),
        report: &result,
    };
    let mut json = serde_json::to_string_pretty(&out)?;
    json.push('\n');
    if let Some(dir) = &opts.out {
        write_outputs(dir, &json, &out)?;
    }
    let text = if opts.json {
        json
    } else {
        format!(
            "{} runs; tasks: {}; metric: {} over {}; normalization: {}\n{}",
            scores.len(),
            grouped.tasks.join(", "),
            opts.metric,
            opts.over.describe(),
            out.normalization,
            report::table(&input, &result)
        )
    };
    crate::print_stdout(&text)?;
    Ok(ExitCode::SUCCESS)
}

/// Refuses a run directory given twice (the same canonical path, however spelt): counted twice it
/// would be two seeds of its label, narrowing every interval with a copy. Refusing rather than
/// counting it once says so, where a silent de-duplication would leave the user's seed count
/// different from the command line's. A path that does not resolve is left to [`read_run`].
fn refuse_repeated_runs(runs: &[PathBuf]) -> Result<()> {
    let mut seen: Vec<(PathBuf, &PathBuf)> = Vec::with_capacity(runs.len());
    for run in runs {
        let Ok(canonical) = fs::canonicalize(run) else {
            continue;
        };
        if let Some((_, first)) = seen.iter().find(|(c, _)| *c == canonical) {
            return Err(InputError::new(format!(
                "RUN_DIR {} and {} are the same run directory; give each run once (twice it would count as two seeds)",
                first.display(),
                run.display()
            )));
        }
        seen.push((canonical, run));
    }
    Ok(())
}

/// Reads one run directory's label, task, seed and final test score.
fn read_run(dir: &Path, label_with: &[String], metric: &str, over: Over) -> Result<RunScore> {
    let d = dir.display();
    let identity = RunIdentity::read(dir).map_err(|e| identity_error(dir, e))?;
    let word = |e| identity_error(dir, e);
    let algo = identity.algo().map_err(word)?.to_string();
    let task = identity.env_id().map_err(word)?.to_string();
    let seed = identity.seed().map_err(word)?;
    let score = match over {
        Over::Test => run_dir::last_test_score(dir, metric)?,
        Over::Training => run_dir::training_score(dir, metric)?,
    };
    // HRA-Hyp runs carry their γ reading (docs/algorithms.md §4.3): part of what was run.
    let mut label = format!("{algo}/{}", identity.mode_label().map_err(word)?);
    for path in label_with {
        let value = identity.field(path).ok().filter(|v| !v.is_null()).ok_or_else(|| {
            InputError::new(format!(
                "--label-with {path}: {d}/config.json has no run.{path}; name a field of the run config (e.g. advantage.gammas, seed)"
            ))
        })?;
        let value = match value {
            Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        label.push_str(&format!(" {path}={value}"));
    }
    Ok(RunScore {
        dir: d.to_string(),
        seed,
        task,
        score,
        label,
    })
}

/// A run identity that does not read, in `hra report`'s words (a `null` field is no field).
fn identity_error(dir: &Path, e: IdentityError) -> anyhow::Error {
    let d = dir.display();
    let fix = "pass run directories written by hra train";
    InputError::new(match e {
        IdentityError::Unreadable { path, error } => {
            format!("{}: cannot read ({error}); {fix}", path.display())
        }
        IdentityError::NotJson { path, error } => {
            format!("{}: not valid JSON ({error})", path.display())
        }
        IdentityError::Missing { field, .. }
        | IdentityError::NotText {
            field,
            value: Value::Null,
            ..
        }
        | IdentityError::NotWholeNumber {
            field,
            value: Value::Null,
            ..
        } => format!("{d}/config.json: no {field}; {fix}"),
        IdentityError::NotText { field, .. } => {
            format!("{d}/config.json: {field} is not a string")
        }
        IdentityError::NotWholeNumber { field, .. } => {
            format!("{d}/config.json: {field} is not a whole number")
        }
        e @ IdentityError::UnknownReading { .. } => e.to_string(),
    })
}

/// Runs grouped by label (in order of first appearance) into `[run][task]` matrices.
struct Grouped {
    /// Tasks in order of first appearance.
    tasks: Vec<String>,
    /// Per label: rows (the `m`-th seed of every task), each with one run per task.
    labels: Vec<(String, Vec<Vec<RunScore>>)>,
}

fn group(scores: &[RunScore]) -> Result<Grouped> {
    let mut tasks: Vec<String> = Vec::new();
    let mut labels: Vec<String> = Vec::new();
    for s in scores {
        if !tasks.contains(&s.task) {
            tasks.push(s.task.clone());
        }
        if !labels.contains(&s.label) {
            labels.push(s.label.clone());
        }
    }
    let mut out = Vec::with_capacity(labels.len());
    for label in labels {
        let mut columns: Vec<Vec<RunScore>> = Vec::with_capacity(tasks.len());
        for task in &tasks {
            let mut runs: Vec<RunScore> = scores
                .iter()
                .filter(|s| s.label == label && &s.task == task)
                .cloned()
                .collect();
            if runs.is_empty() {
                return Err(InputError::new(format!(
                    "label {label} has no run on task {task}; every label needs runs on every task (add its run directories or leave that task's runs out)"
                )));
            }
            runs.sort_by(|a, b| a.seed.cmp(&b.seed).then_with(|| a.dir.cmp(&b.dir)));
            columns.push(runs);
        }
        let most = columns.iter().map(Vec::len).max().unwrap_or(0);
        if let Some((k, c)) = columns.iter().enumerate().find(|(_, c)| c.len() < most) {
            let full = columns.iter().position(|c| c.len() == most).unwrap_or(0);
            return Err(InputError::new(format!(
                "label {label}: {} run(s) on task {} but {most} on task {}; every task needs the same number of runs per label (row m pairs the m-th seed of each task)",
                c.len(),
                tasks[k],
                tasks[full]
            )));
        }
        let rows = (0..most)
            .map(|m| columns.iter().map(|c| c[m].clone()).collect())
            .collect();
        out.push((label, rows));
    }
    Ok(Grouped { tasks, labels: out })
}

/// How raw returns become scores: per task, `(x − offset) / scale`.
struct Normalization {
    kind: String,
    offset: Vec<f64>,
    scale: Vec<f64>,
}

impl Normalization {
    fn apply(&self, task: usize, x: f64) -> f64 {
        (x - self.offset[task]) / self.scale[task]
    }

    fn describe(&self) -> String {
        self.kind.clone()
    }
}

fn normalize(
    g: &Grouped,
    minmax: Option<&str>,
    baseline: Option<&str>,
    metric: &str,
) -> Result<Normalization> {
    let k = g.tasks.len();
    match (minmax, baseline) {
        (None, None) => Ok(Normalization {
            kind: "none".into(),
            offset: vec![0.0; k],
            scale: vec![1.0; k],
        }),
        (Some("procgen"), _) => procgen_ranges(&g.tasks),
        (Some(spec), _) => parse_minmax(spec, &g.tasks),
        (None, Some(label)) => {
            let Some((_, rows)) = g.labels.iter().find(|(l, _)| l == label) else {
                let known: Vec<&str> = g.labels.iter().map(|(l, _)| l.as_str()).collect();
                return Err(InputError::new(format!(
                    "--baseline {label}: no such label; the runs' labels are {}",
                    known.join(", ")
                )));
            };
            let mut scale = Vec::with_capacity(k);
            for (t, task) in g.tasks.iter().enumerate() {
                let mean = rows.iter().map(|r| r[t].score).sum::<f64>() / rows.len() as f64;
                if mean == 0.0 {
                    return Err(InputError::new(format!(
                        "--baseline {label}: its mean test {} on task {task} is 0, nothing to divide by; pick another baseline or use --normalize minmax:TASK=LOW..HIGH",
                        metric
                    )));
                }
                scale.push(mean);
            }
            Ok(Normalization {
                kind: format!("baseline:{label}"),
                offset: vec![0.0; k],
                scale,
            })
        }
    }
}

/// `procgen`: every task is a procgen env id, normalised by the Procgen paper's
/// `(R − R_min) / (R_max − R_min)` of its game and mode ([`hra_envs::score_range`]).
fn procgen_ranges(tasks: &[String]) -> Result<Normalization> {
    let mut offset = Vec::with_capacity(tasks.len());
    let mut scale = Vec::with_capacity(tasks.len());
    for task in tasks {
        let Some(r) = hra_envs::score_range(task) else {
            return Err(InputError::new(format!(
                "--normalize procgen: task {task} is no procgen env id (procgen-<game>-v0 or procgen-<game>-hard-v0); give its range with --normalize minmax:TASK=LOW..HIGH,..."
            )));
        };
        offset.push(r.min);
        scale.push(r.max - r.min);
    }
    Ok(Normalization {
        kind: "procgen (R - R_min) / (R_max - R_min), Cobbe et al. 2020".into(),
        offset,
        scale,
    })
}

/// `minmax:TASK=LOW..HIGH[,TASK=LOW..HIGH…]`, every task listed once, `HIGH > LOW`.
fn parse_minmax(spec: &str, tasks: &[String]) -> Result<Normalization> {
    let form = "the form is minmax:TASK=LOW..HIGH[,TASK=LOW..HIGH...]";
    let bad = |why: String| InputError::new(format!("--normalize {spec}: {why}; {form}"));
    let Some(body) = spec.strip_prefix("minmax:") else {
        return Err(bad("unknown normalisation".into()));
    };
    let mut bounds: Vec<Option<(f64, f64)>> = vec![None; tasks.len()];
    for entry in body.split(',') {
        let Some((task, range)) = entry.rsplit_once('=') else {
            return Err(bad(format!("{entry:?} has no '='")));
        };
        let Some((low, high)) = range.split_once("..") else {
            return Err(bad(format!("{range:?} is not LOW..HIGH")));
        };
        let (Ok(low), Ok(high)) = (low.trim().parse::<f64>(), high.trim().parse::<f64>()) else {
            return Err(bad(format!("{range:?}: LOW and HIGH must be numbers")));
        };
        if !(low.is_finite() && high.is_finite() && high > low) {
            return Err(bad(format!(
                "{task}: needs finite LOW < HIGH, got {low}..{high}"
            )));
        }
        let Some(t) = tasks.iter().position(|k| k == task.trim()) else {
            return Err(bad(format!(
                "no run is on task {task:?} (tasks: {})",
                tasks.join(", ")
            )));
        };
        if bounds[t].replace((low, high)).is_some() {
            return Err(bad(format!("task {task} is listed twice")));
        }
    }
    if let Some(t) = bounds.iter().position(Option::is_none) {
        return Err(bad(format!(
            "task {} is not listed (every task must be)",
            tasks[t]
        )));
    }
    let bounds: Vec<(f64, f64)> = bounds.into_iter().flatten().collect();
    Ok(Normalization {
        kind: spec.to_string(),
        offset: bounds.iter().map(|b| b.0).collect(),
        scale: bounds.iter().map(|b| b.1 - b.0).collect(),
    })
}

/// Writes `DIR/report.json`, `DIR/report.md`, `DIR/aggregates.png`, `DIR/profiles.png`
/// (performance profiles), `DIR/improvement.png` (with two or more labels) and `DIR/curves.png`
/// (the runs' learning curves), each atomically.
fn write_outputs(dir: &Path, json: &str, out: &RunsReport) -> Result<()> {
    fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    run_dir::write_atomic(&dir.join("report.json"), json.as_bytes())?;
    run_dir::write_atomic(&dir.join("report.md"), markdown(out).as_bytes())?;
    let labels: Vec<String> = out.labels.iter().map(|l| l.to_string()).collect();
    let aggs = &out.report.aggregates.0;
    let panel = |name: &'static str, pick: fn(&report::AggregatesOut) -> &report::EstimateOut| {
        crate::plot::IntervalPanel {
            name,
            estimates: aggs
                .iter()
                .map(|(_, a)| {
                    let e = pick(a);
                    (e.point, e.ci95[0], e.ci95[1])
                })
                .collect(),
        }
    };
    let panels = [
        panel("IQM", |a| &a.iqm),
        panel("mean", |a| &a.mean),
        panel("median", |a| &a.median),
        panel("optimality gap", |a| &a.optimality_gap),
    ];
    write_png(dir, "aggregates", |tmp| {
        crate::plot::aggregate_intervals(&labels, &panels, tmp)
    })?;
    // Performance profiles: the fraction of runs above each normalized score τ, per label.
    let profiles = &out.report.performance_profiles.0;
    let curves: Vec<crate::plot::ProfileCurve> = profiles
        .iter()
        .zip(&labels)
        .map(|((_, p), label)| crate::plot::ProfileCurve {
            label,
            taus: &p.taus,
            fraction: &p.fraction,
            low: &p.ci95_low,
            high: &p.ci95_high,
        })
        .collect();
    write_png(dir, "profiles", |tmp| {
        crate::plot::performance_profiles(&curves, tmp)
    })?;
    // P(X > Y) of every ordered pair, the same interval plot with one row per pair.
    let poi = &out.report.probability_of_improvement.0;
    if !poi.is_empty() {
        let pairs: Vec<String> = poi.iter().map(|(k, _)| k.replace('>', " > ")).collect();
        let panel = crate::plot::IntervalPanel {
            name: "probability of improvement P(X > Y)",
            estimates: poi
                .iter()
                .map(|(_, e)| (e.point, e.ci95[0], e.ci95[1]))
                .collect(),
        };
        write_png(dir, "improvement", |tmp| {
            crate::plot::aggregate_intervals(&pairs, std::slice::from_ref(&panel), tmp)
        })?;
    }
    // Learning curves of the runs, seeds of one experiment as a mean ± std band (hra plot).
    let runs = out
        .sources
        .0
        .iter()
        .flat_map(|(_, runs)| runs.iter())
        .map(|r| run_dir::read_curves(Path::new(&r.dir)))
        .collect::<Result<Vec<_>>>()?;
    let groups = run_dir::group_runs(runs);
    write_png(dir, "curves", |tmp| {
        crate::plot::learning_curves(&groups, tmp)
    })
}

/// Draws `DIR/NAME.png` through a temporary file and a rename.
fn write_png(dir: &Path, name: &str, draw: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let png = dir.join(format!("{name}.png"));
    let tmp = dir.join(format!("{name}.tmp.png"));
    draw(&tmp)?;
    fs::rename(&tmp, &png)
        .with_context(|| format!("renaming {} to {}", tmp.display(), png.display()))
}

/// `report.md`: the aggregates table and the probability-of-improvement matrix.
fn markdown(out: &RunsReport) -> String {
    let est =
        |e: &report::EstimateOut| format!("{:.3} [{:.3}, {:.3}]", e.point, e.ci95[0], e.ci95[1]);
    let mut s = String::new();
    let _ = writeln!(s, "# Report\n");
    let _ = writeln!(
        s,
        "Tasks: {}. Score: `{}` over {}. Normalization: {}. 95 % stratified-bootstrap percentile intervals, {} resamples, seed {}.\n",
        out.tasks.join(", "),
        out.metric,
        out.over.describe(),
        out.normalization,
        out.report.reps,
        out.report.seed
    );
    let _ = writeln!(s, "| label | runs | IQM | mean | median | optimality gap |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for ((label, a), (_, runs)) in out.report.aggregates.0.iter().zip(&out.runs.0) {
        let _ = writeln!(
            s,
            "| {label} | {runs} | {} | {} | {} | {} |",
            est(&a.iqm),
            est(&a.mean),
            est(&a.median),
            est(&a.optimality_gap)
        );
    }
    if out.labels.len() > 1 {
        let _ = writeln!(s, "\n## Probability of improvement P(row > column)\n");
        let _ = writeln!(s, "| | {} |", out.labels.join(" | "));
        let _ = writeln!(s, "|---|{}", "---|".repeat(out.labels.len()));
        for a in &out.labels {
            let cells: Vec<String> = out
                .labels
                .iter()
                .map(|b| {
                    out.report
                        .probability_of_improvement
                        .0
                        .iter()
                        .find(|(k, _)| *k == format!("{a}>{b}"))
                        .map_or_else(|| "—".to_string(), |(_, e)| est(e))
                })
                .collect();
            let _ = writeln!(s, "| {a} | {} |", cells.join(" | "));
        }
    }
    s
}
