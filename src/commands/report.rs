//! `hra report --scores FILE.json [--reps N] [--seed S] [--json]`: rliable's aggregate
//! statistics of several algorithms' scores over runs and tasks — mean, median, IQM and
//! optimality gap with stratified-bootstrap 95 % intervals, the probability of improvement of
//! every ordered pair, and performance profiles ([`hra_stats::aggregate_metrics`]).
//!
//! Input: `{"tasks": [K names], "scores": {ALGO: [[K scores] per run], …}, "reps": N}` (`reps`
//! optional; `--reps` overrides it). Output (`--json`): `{aggregates: {ALGO: {mean, median, iqm,
//! optimality_gap: {point, ci95}}}, probability_of_improvement: {"A>B": {point, ci95}},
//! performance_profiles: {ALGO: {taus, fraction, ci95_low, ci95_high}}, reps, seed}`, algorithms
//! in the file's order. Bad input is an [`InputError`] naming the field, exit code 2.
//!
//! The other entry point, `hra report RUN_DIR...`, reads run directories of `hra train`
//! instead ([`super::report_runs`]); exactly one of `--scores` and run directories is given.
//! docs/report.md states every definition.

use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use hra_stats::aggregate_metrics::{
    self, Aggregates, Estimate, Profile, ScoreMatrix, ScoreMatrixError,
};
use serde::de::{Deserializer, MapAccess, Visitor};
use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::InputError;

/// Bootstrap resamples when neither `--reps` nor the file's `reps` says (rliable's default).
const DEFAULT_REPS: usize = 50_000;

/// Arguments of `hra report`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// JSON file: {"tasks": [...], "scores": {ALGO: [[score per task] per run]}, "reps": N}.
    #[arg(long, value_name = "FILE.json")]
    scores: Option<PathBuf>,
    /// Run directories of `hra train` (instead of --scores): each scores its last held-out test
    /// return under the label ALGO/ADVANTAGE-MODE, on the task env.id.
    #[arg(value_name = "RUN_DIR")]
    runs: Vec<PathBuf>,
    /// With run directories: min-max normalise each task's returns,
    /// `minmax:TASK=LOW..HIGH[,TASK=LOW..HIGH…]` (every task listed), or `procgen`: every task a
    /// procgen env id, by the Procgen paper's R_min / R_max of its game and mode.
    #[arg(long, value_name = "SPEC", conflicts_with = "baseline")]
    normalize: Option<String>,
    /// With run directories: divide each task's returns by this label's mean return on it.
    #[arg(long, value_name = "LABEL")]
    baseline: Option<String>,
    /// With run directories: add this run-config field to each label, e.g. `--label-with
    /// advantage.gammas` for a single-γ sweep (repeatable; labels become `ALGO/MODE FIELD=VALUE`).
    #[arg(long, value_name = "FIELD")]
    label_with: Vec<String>,
    /// With run directories: the eval.csv column each run scores (its last test row), e.g.
    /// `crafter_score` for Crafter or `success_rate`.
    #[arg(long, value_name = "COLUMN", default_value = "return_mean")]
    metric: String,
    /// With run directories: which episodes a run is scored on. `test`: the last held-out
    /// evaluation (eval.csv's last test row); `training`: every training episode of the run
    /// (summary.json's `training_episodes`, Crafter's own protocol: `crafter_score`,
    /// `success_<achievement>`, `episodes`).
    #[arg(long, value_enum, default_value = "test")]
    over: super::report_runs::Over,
    /// With run directories: also write DIR/report.json, DIR/report.md and the plots (aggregates,
    /// performance profiles, probability of improvement, learning curves).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Bootstrap resamples (default: the file's reps, else 50000).
    #[arg(long)]
    reps: Option<usize>,
    /// Seed of the bootstrap resampling.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object instead of the tables.
    #[arg(long)]
    json: bool,
}

/// Runs `hra report`.
pub fn run(args: Args) -> Result<ExitCode> {
    let scores = match (&args.scores, args.runs.is_empty()) {
        (Some(path), true) => path.clone(),
        (None, false) => {
            return super::report_runs::run(super::report_runs::Options {
                runs: args.runs,
                normalize: args.normalize,
                baseline: args.baseline,
                label_with: args.label_with,
                metric: args.metric,
                over: args.over,
                out: args.out,
                reps: check_reps(args.reps)?.unwrap_or(DEFAULT_REPS),
                seed: args.seed,
                json: args.json,
            });
        }
        (Some(_), false) => {
            return Err(InputError::new(
                "both --scores and run directories given; pass either --scores FILE.json or RUN_DIR..., not both",
            ));
        }
        (None, true) => {
            return Err(InputError::new(
                "nothing to report; pass either --scores FILE.json or one or more RUN_DIR (docs/report.md)",
            ));
        }
    };
    if let Some(flag) = [
        ("--normalize", args.normalize.is_some()),
        ("--baseline", args.baseline.is_some()),
        ("--out", args.out.is_some()),
        ("--metric", args.metric != "return_mean"),
        ("--over", args.over != super::report_runs::Over::Test),
    ]
    .iter()
    .find_map(|(f, set)| set.then_some(*f))
    {
        return Err(InputError::new(format!(
            "{flag} applies to run directories only; with --scores, normalise the file's scores yourself"
        )));
    }
    let input = read_input(&scores)?;
    let reps = check_reps(args.reps)?.unwrap_or(input.reps.unwrap_or(DEFAULT_REPS));
    let report = compute(&input, reps, args.seed);
    let text = if args.json {
        let mut s = serde_json::to_string_pretty(&report)?;
        s.push('\n');
        s
    } else {
        table(&input, &report)
    };
    crate::print_stdout(&text)?;
    Ok(ExitCode::SUCCESS)
}

/// `--reps`, refusing 0.
fn check_reps(reps: Option<usize>) -> Result<Option<usize>> {
    match reps {
        Some(0) => Err(InputError::new("--reps 0: must be at least 1")),
        r => Ok(r),
    }
}

/// The validated input file.
pub(super) struct Input {
    pub(super) tasks: Vec<String>,
    /// Algorithms in the file's order.
    pub(super) algos: Vec<(String, ScoreMatrix)>,
    pub(super) reps: Option<usize>,
}

/// A JSON object's entries in the file's order (`serde_json::Value` sorts keys).
pub(super) struct Ordered<T>(pub(super) Vec<(String, T)>);

/// The input file's top level: `scores` keeps its algorithms' order.
struct TopLevel(Vec<(String, Field)>);

enum Field {
    Scores(Ordered<Value>),
    Other(Value),
}

impl<'de> Deserialize<'de> for Ordered<Value> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Ordered<Value>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("scores to be an object of algorithm name → [[score per task] per run]")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = map.next_entry::<String, Value>()? {
                    out.push((k, v));
                }
                Ok(Ordered(out))
            }
        }
        d.deserialize_map(V)
    }
}

impl<'de> Deserialize<'de> for TopLevel {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = TopLevel;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some(k) = map.next_key::<String>()? {
                    let v = if k == "scores" {
                        Field::Scores(map.next_value()?)
                    } else {
                        Field::Other(map.next_value()?)
                    };
                    out.push((k, v));
                }
                Ok(TopLevel(out))
            }
        }
        d.deserialize_map(V)
    }
}

impl<T: Serialize> Serialize for Ordered<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

/// The fix every schema message ends with.
const SHAPE: &str = r#"the file holds {"tasks": [K names], "scores": {"ALGO": [[K scores] per run]}, "reps": N} (docs/report.md)"#;

fn read_input(path: &Path) -> Result<Input> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        InputError::new(format!(
            "--scores {}: cannot read: {e}; pass a JSON file with tasks and scores",
            path.display()
        ))
    })?;
    parse_input(&text, &path.display().to_string())
}

/// Parses and validates the input file's text; `name` prefixes the messages.
fn parse_input(text: &str, name: &str) -> Result<Input> {
    let top: TopLevel = serde_json::from_str(text).map_err(|e| {
        if let Some(token) = non_finite_token_at(text, e.line(), e.column()) {
            InputError::new(format!(
                "{name}: line {} column {}: {token} is not a finite score; every score must be a finite number (drop or fix that run)",
                e.line(),
                e.column()
            ))
        } else if e.to_string().contains("number out of range") {
            InputError::new(format!(
                "{name}: line {} column {}: a number beyond f64's range is not a finite score; every score must be a finite number",
                e.line(),
                e.column()
            ))
        } else {
            InputError::new(format!("{name}: not valid input ({e}); {SHAPE}"))
        }
    })?;
    // serde_json would keep the last of two equal keys; the ordered readers keep both, so a
    // repeated field or algorithm is refused here instead of one copy silently winning.
    if let Some(key) = first_repeated(top.0.iter().map(|(k, _)| k)) {
        return Err(InputError::new(format!(
            "{name}: the field {key:?} appears twice; give each field once"
        )));
    }
    let (mut tasks, mut scores, mut reps) = (None, None, None);
    for (key, value) in top.0 {
        match (key.as_str(), value) {
            ("scores", Field::Scores(v)) => scores = Some(v),
            ("tasks", Field::Other(v)) => tasks = Some(v),
            ("reps", Field::Other(v)) => reps = Some(v),
            _ => {
                return Err(InputError::new(format!(
                    "{name}: unknown field {key:?}; {SHAPE}"
                )));
            }
        }
    }
    let tasks = parse_tasks(tasks, name)?;
    let Some(scores) = scores else {
        return Err(InputError::new(format!("{name}: no scores field; {SHAPE}")));
    };
    if scores.0.is_empty() {
        return Err(InputError::new(format!(
            "{name}: scores is empty; give at least one algorithm's [[score per task] per run]"
        )));
    }
    if let Some(algo) = first_repeated(scores.0.iter().map(|(k, _)| k)) {
        return Err(InputError::new(format!(
            "{name}: scores has the algorithm {algo:?} twice; give each algorithm one entry (all its runs in one [[score per task] per run])"
        )));
    }
    let algos = scores
        .0
        .into_iter()
        .map(|(algo, rows)| {
            let matrix = parse_matrix(&rows, &algo, tasks.len(), name)?;
            Ok((algo, matrix))
        })
        .collect::<Result<Vec<_>>>()?;
    let reps = reps
        .map(|v| match v.as_u64() {
            Some(r) if r >= 1 => Ok(r as usize),
            _ => Err(InputError::new(format!(
                "{name}: reps = {}: must be a whole number ≥ 1 (bootstrap resamples), or leave it out",
                short(&v)
            ))),
        })
        .transpose()?;
    Ok(Input { tasks, algos, reps })
}

/// The first key that occurs a second time, in the file's order.
fn first_repeated<'a>(keys: impl Iterator<Item = &'a String>) -> Option<&'a String> {
    let mut seen = std::collections::HashSet::new();
    keys.into_iter().find(|k| !seen.insert(*k))
}

fn parse_tasks(tasks: Option<Value>, name: &str) -> Result<Vec<String>> {
    let Some(tasks) = tasks else {
        return Err(InputError::new(format!(
            "{name}: no tasks field; add \"tasks\": [the K task names, in the scores' column order]"
        )));
    };
    let names: Option<Vec<String>> = tasks.as_array().and_then(|a| {
        a.iter()
            .map(|t| t.as_str().map(String::from))
            .collect::<Option<Vec<_>>>()
    });
    match names {
        Some(n) if !n.is_empty() => Ok(n),
        _ => Err(InputError::new(format!(
            "{name}: tasks = {}: must be a non-empty list of task names (strings)",
            short(&tasks)
        ))),
    }
}

fn parse_matrix(rows: &Value, algo: &str, tasks: usize, name: &str) -> Result<ScoreMatrix> {
    let field = format!("scores.{algo}");
    let Some(rows) = rows.as_array() else {
        return Err(InputError::new(format!(
            "{name}: {field} = {}: must be a list of runs, each a list of {tasks} scores",
            short(rows)
        )));
    };
    let mut matrix = Vec::with_capacity(rows.len());
    for (r, row) in rows.iter().enumerate() {
        let Some(row) = row.as_array() else {
            return Err(InputError::new(format!(
                "{name}: {field}[{r}] = {}: must be a list of {tasks} scores, one per task",
                short(row)
            )));
        };
        if row.len() != tasks {
            return Err(InputError::new(format!(
                "{name}: {field}[{r}]: {} scores but tasks lists {tasks}; every run needs one score per task, in the order of tasks",
                row.len()
            )));
        }
        let values = row
            .iter()
            .enumerate()
            .map(|(t, v)| {
                v.as_f64().ok_or_else(|| {
                    InputError::new(format!(
                        "{name}: {field}[{r}][{t}] = {}: must be a finite number",
                        short(v)
                    ))
                })
            })
            .collect::<Result<Vec<f64>>>()?;
        matrix.push(values);
    }
    ScoreMatrix::from_rows(&matrix).map_err(|e| match e {
        ScoreMatrixError::NoRuns => InputError::new(format!(
            "{name}: {field} has no runs; give at least one run's [{tasks} scores]"
        )),
        other => InputError::new(format!("{name}: {field}{other}")),
    })
}

/// `NaN`, `Infinity` or `-Infinity` (Python's `json.dump` writes them) where serde_json stopped.
fn non_finite_token_at(text: &str, line: usize, column: usize) -> Option<&'static str> {
    let l = text.lines().nth(line.checked_sub(1)?)?;
    let start = l.char_indices().nth(column.saturating_sub(1))?.0;
    let rest = &l[start..];
    let back = &l[..start];
    ["-Infinity", "Infinity", "NaN"].into_iter().find(|tok| {
        rest.starts_with(tok)
            || (1..=tok.len()).any(|n| back.ends_with(&tok[..n]) && rest.starts_with(&tok[n..]))
    })
}

/// A JSON value, cut to 60 characters for a message.
fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 60 {
        format!("{}…", s.chars().take(60).collect::<String>())
    } else {
        s
    }
}

#[derive(Serialize)]
pub(super) struct EstimateOut {
    pub(super) point: f64,
    pub(super) ci95: [f64; 2],
}

impl From<Estimate> for EstimateOut {
    fn from(e: Estimate) -> Self {
        Self {
            point: e.point,
            ci95: e.ci95,
        }
    }
}

#[derive(Serialize)]
pub(super) struct AggregatesOut {
    pub(super) mean: EstimateOut,
    pub(super) median: EstimateOut,
    pub(super) iqm: EstimateOut,
    pub(super) optimality_gap: EstimateOut,
}

impl From<Aggregates> for AggregatesOut {
    fn from(a: Aggregates) -> Self {
        Self {
            mean: a.mean.into(),
            median: a.median.into(),
            iqm: a.iqm.into(),
            optimality_gap: a.optimality_gap.into(),
        }
    }
}

#[derive(Serialize)]
pub(super) struct ProfileOut {
    pub(super) taus: Vec<f64>,
    pub(super) fraction: Vec<f64>,
    pub(super) ci95_low: Vec<f64>,
    pub(super) ci95_high: Vec<f64>,
}

impl From<Profile> for ProfileOut {
    fn from(p: Profile) -> Self {
        Self {
            taus: p.taus,
            fraction: p.fraction,
            ci95_low: p.ci95_low,
            ci95_high: p.ci95_high,
        }
    }
}

/// The `--json` output.
#[derive(Serialize)]
pub(super) struct Report {
    pub(super) aggregates: Ordered<AggregatesOut>,
    pub(super) probability_of_improvement: Ordered<EstimateOut>,
    pub(super) performance_profiles: Ordered<ProfileOut>,
    pub(super) reps: usize,
    pub(super) seed: u64,
}

/// Every statistic; each interval's resampling stream is seeded by `seed`.
pub(super) fn compute(input: &Input, reps: usize, seed: u64) -> Report {
    let taus = aggregate_metrics::default_taus();
    let aggregates = input
        .algos
        .iter()
        .map(|(a, m)| {
            (
                a.clone(),
                aggregate_metrics::aggregates_ci95(m, reps, seed).into(),
            )
        })
        .collect();
    let mut poi = Vec::new();
    for (a, x) in &input.algos {
        for (b, y) in &input.algos {
            if a != b {
                let e = aggregate_metrics::probability_of_improvement_ci95(x, y, reps, seed);
                poi.push((format!("{a}>{b}"), e.into()));
            }
        }
    }
    let profiles = input
        .algos
        .iter()
        .map(|(a, m)| {
            let p = aggregate_metrics::performance_profile_ci95(m, &taus, reps, seed);
            (a.clone(), p.into())
        })
        .collect();
    Report {
        aggregates: Ordered(aggregates),
        probability_of_improvement: Ordered(poi),
        performance_profiles: Ordered(profiles),
        reps,
        seed,
    }
}

/// The human-readable tables.
pub(super) fn table(input: &Input, report: &Report) -> String {
    let est = |e: &EstimateOut| format!("{:.3} [{:.3}, {:.3}]", e.point, e.ci95[0], e.ci95[1]);
    let width = input
        .algos
        .iter()
        .map(|(a, _)| a.chars().count())
        .max()
        .unwrap_or(0)
        .max(9);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} algorithms × {} tasks; 95 % stratified-bootstrap percentile intervals, {} resamples, seed {}",
        input.algos.len(),
        input.tasks.len(),
        report.reps,
        report.seed
    );
    let _ = writeln!(
        s,
        "\n{:width$}  {:>4}  {:<22}  {:<22}  {:<22}  {:<22}",
        "algorithm", "runs", "IQM", "mean", "median", "optimality gap"
    );
    for ((algo, m), (_, a)) in input.algos.iter().zip(&report.aggregates.0) {
        let _ = writeln!(
            s,
            "{algo:width$}  {:>4}  {:<22}  {:<22}  {:<22}  {:<22}",
            m.runs(),
            est(&a.iqm),
            est(&a.mean),
            est(&a.median),
            est(&a.optimality_gap)
        );
    }
    if !report.probability_of_improvement.0.is_empty() {
        let _ = writeln!(s, "\nprobability of improvement P(X > Y)");
        for (pair, e) in &report.probability_of_improvement.0 {
            let _ = writeln!(
                s,
                "{:pw$}  {}",
                pair.replace('>', " > "),
                est(e),
                pw = 2 * width + 3
            );
        }
    }
    let _ = writeln!(s, "\nperformance profile: fraction of run scores > τ");
    let _ = write!(s, "{:>5}", "τ");
    for (algo, _) in &input.algos {
        let _ = write!(s, "  {algo:<20}");
    }
    s.push('\n');
    let taus = report
        .performance_profiles
        .0
        .first()
        .map(|(_, p)| p.taus.clone())
        .unwrap_or_default();
    for (i, tau) in taus.iter().enumerate() {
        let _ = write!(s, "{tau:>5.2}");
        for (_, p) in &report.performance_profiles.0 {
            let cell = format!(
                "{:.3} [{:.3}, {:.3}]",
                p.fraction[i], p.ci95_low[i], p.ci95_high[i]
            );
            let _ = write!(s, "  {cell:<20}");
        }
        s.push('\n');
    }
    let mut out: String = s.lines().map(|l| format!("{}\n", l.trim_end())).collect();
    out.truncate(out.trim_end().len() + 1);
    out
}

#[cfg(test)]
mod tests;
