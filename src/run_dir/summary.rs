//! `summary.json`, written when a run finishes: [`write_summary`], the one part other commands
//! read back, `training_episodes` ([`training_episodes`] writes it, [`training_score`] reads
//! it for `hra report --over training`).

use std::fs;
use std::path::Path;

use anyhow::{Context, Result};
use hra_envs::AchievementRates;
use serde_json::{Value, json};

use super::{summary_json, write_atomic};
use crate::InputError;

/// Writes `summary` as `RUN_DIR/summary.json` (pretty JSON, atomically).
pub fn write_summary(run_dir: &Path, summary: &Value) -> Result<()> {
    let text = serde_json::to_string_pretty(summary).context("serialising summary.json")?;
    write_atomic(&summary_json(run_dir), text.as_bytes())
}

/// summary.json's `training_episodes`: Crafter's own score protocol, each achievement's success
/// rate over every training episode of the run and their Crafter score (crafter.md §14), with the
/// columns named as in eval.csv (`crafter_score`, `success_<achievement>`, percent) so that
/// `hra report --over training` scores the same `--metric` names.
pub fn training_episodes(rates: &AchievementRates, episodes: u64) -> Result<serde_json::Value> {
    let mut value =
        AchievementRates::serialize_columns(&Some(rates.clone()), serde_json::value::Serializer)
            .context("serialising the training episodes' achievements")?;
    value["episodes"] = json!(episodes);
    Ok(value)
}

/// A run directory's JSON file; `fix` says what to do when it cannot be read.
fn read_json(path: &Path, fix: &str) -> Result<Value> {
    let p = path.display();
    let text = fs::read_to_string(path)
        .map_err(|e| InputError::new(format!("{p}: cannot read ({e}); {fix}")))?;
    serde_json::from_str(&text).map_err(|e| InputError::new(format!("{p}: not valid JSON ({e})")))
}

/// The `metric` field of `RUN_DIR/summary.json`'s `training_episodes` (every training episode):
/// the score `hra report --over training` gives a run.
///
/// # Errors
/// An [`InputError`] naming the file and the fix: no summary (an unfinished run), no
/// `training_episodes` (an environment without achievements), no such number.
pub fn training_score(dir: &Path, metric: &str) -> Result<f64> {
    let path = summary_json(dir);
    let p = path.display();
    let summary = read_json(
        &path,
        "--over training scores finished runs (hra train writes summary.json at the end)",
    )?;
    let Some(training) = summary.get("training_episodes").and_then(Value::as_object) else {
        return Err(InputError::new(format!(
            "{p}: no training_episodes (only environments with achievements, e.g. Crafter, count every training episode); use --over test"
        )));
    };
    training
        .get(metric)
        .and_then(Value::as_f64)
        .filter(|v| v.is_finite())
        .ok_or_else(|| {
            let names: Vec<&str> = training.keys().map(String::as_str).collect();
            InputError::new(format!(
                "--metric {metric}: {p}'s training_episodes has no such number; pick one of {}",
                names.join(", ")
            ))
        })
}
