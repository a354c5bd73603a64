//! `config.json`, the run record: written once before step 0 (and again when `--resume --force`
//! changes the config), read typed by the commands that run the config again (resume, sweep,
//! eval) and leniently by those that only label a run (plot, report).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use hra_core::{AdvantageMode, GammaReading};
use serde_json::Value;

use super::{config_json, write_atomic};
use crate::InputError;
use crate::config::RunRecord;

/// Reads `RUN_DIR/config.json` as a [`RunRecord`]; `flag` names the argument that pointed here
/// (`--resume`, `hra eval`, `sweep`).
///
/// # Errors
/// An [`InputError`] naming the directory or file: no run there, or not a run record.
pub fn read_record(run_dir: &Path, flag: &str) -> Result<RunRecord> {
    let path = config_json(run_dir);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        InputError::new(format!(
            "{flag} {}: no run here ({}: {e})",
            run_dir.display(),
            path.display()
        ))
    })?;
    serde_json::from_str(&text)
        .map_err(|e| InputError::new(format!("{}: not a run record: {e}", path.display())))
}

/// Writes `record` as `RUN_DIR/config.json` (pretty JSON, atomically).
pub fn write_record(run_dir: &Path, record: &RunRecord) -> Result<()> {
    let json = serde_json::to_string_pretty(record).context("serialising the resolved config")?;
    write_atomic(&config_json(run_dir), json.as_bytes())
}

/// What identifies a run for the commands that label and group runs (`hra plot`, `hra report`):
/// fields of `config.json`'s `run` section, read one at a time, so a record from another hra
/// version (or one cut down by hand to the fields these commands need) still reads.
#[derive(Debug, Clone)]
pub struct RunIdentity {
    path: PathBuf,
    record: Value,
}

/// Why a run's identity (or one of its fields) could not be read. `Display` gives `hra plot`'s
/// wording; `hra report` words them for its own arguments.
#[derive(Debug, thiserror::Error)]
pub enum IdentityError {
    /// `config.json` cannot be read.
    #[error(
        "{}: {error}; hra train writes it before the first step, so pass a directory written by hra train",
        path.display()
    )]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// `config.json` is not JSON.
    #[error("{}: not JSON ({error}); restore the config.json hra train wrote", path.display())]
    NotJson {
        /// The file.
        path: PathBuf,
        /// Why.
        error: serde_json::Error,
    },
    /// The field is absent.
    #[error("{}: no {field} field; this is not a run record written by hra train", path.display())]
    Missing {
        /// The file.
        path: PathBuf,
        /// Its dotted path, e.g. `run.seed`.
        field: String,
    },
    /// The field is no string.
    #[error(
        "{}: {field} = {value} is not a string; restore the config.json hra train wrote",
        path.display()
    )]
    NotText {
        /// The file.
        path: PathBuf,
        /// Its dotted path.
        field: String,
        /// What it holds.
        value: Value,
    },
    /// `run.advantage.hyp.gammas_are` of an HRA-Hyp run is no reading hra knows.
    #[error(
        "{}: run.advantage.hyp.gammas_are = {value:?}; expected \"abscissae\" or \"head-discounts\"",
        path.display()
    )]
    UnknownReading {
        /// The file.
        path: PathBuf,
        /// What it holds.
        value: String,
    },
    /// The field is no whole number.
    #[error(
        "{}: {field} = {value} is not a whole number; restore the config.json hra train wrote",
        path.display()
    )]
    NotWholeNumber {
        /// The file.
        path: PathBuf,
        /// Its dotted path.
        field: String,
        /// What it holds.
        value: Value,
    },
}

impl IdentityError {
    /// The error as an [`InputError`] (exit code 2) in `hra plot`'s wording.
    pub fn into_input_error(self) -> anyhow::Error {
        InputError::new(self.to_string())
    }
}

impl RunIdentity {
    /// Reads `RUN_DIR/config.json` as JSON; its fields are read by the accessors.
    ///
    /// # Errors
    /// [`IdentityError::Unreadable`] or [`IdentityError::NotJson`].
    pub fn read(run_dir: &Path) -> Result<Self, IdentityError> {
        let path = config_json(run_dir);
        let text = std::fs::read_to_string(&path).map_err(|error| IdentityError::Unreadable {
            path: path.clone(),
            error,
        })?;
        let record = serde_json::from_str(&text).map_err(|error| IdentityError::NotJson {
            path: path.clone(),
            error,
        })?;
        Ok(Self { path, record })
    }

    /// The field at `dotted` under `run` (`seed`, `advantage.gammas`); it may hold `null`.
    ///
    /// # Errors
    /// [`IdentityError::Missing`] when there is no such field.
    pub fn field(&self, dotted: &str) -> Result<&Value, IdentityError> {
        let pointer = format!("/run/{}", dotted.replace('.', "/"));
        self.record
            .pointer(&pointer)
            .ok_or_else(|| IdentityError::Missing {
                path: self.path.clone(),
                field: format!("run.{dotted}"),
            })
    }

    /// The string field at `dotted` under `run`.
    ///
    /// # Errors
    /// [`IdentityError::Missing`] or [`IdentityError::NotText`].
    pub fn text(&self, dotted: &str) -> Result<&str, IdentityError> {
        let value = self.field(dotted)?;
        value.as_str().ok_or_else(|| IdentityError::NotText {
            path: self.path.clone(),
            field: format!("run.{dotted}"),
            value: value.clone(),
        })
    }

    /// `run.name` (may be empty).
    pub fn name(&self) -> Result<&str, IdentityError> {
        self.text("name")
    }

    /// `run.algo` (`ppo`, `apdac`).
    pub fn algo(&self) -> Result<&str, IdentityError> {
        self.text("algo")
    }

    /// `run.env.id`: the task.
    pub fn env_id(&self) -> Result<&str, IdentityError> {
        self.text("env.id")
    }

    /// `run.advantage.mode` (`ppo`, `hra-avg`, `hra-hyp`, …).
    pub fn mode(&self) -> Result<&str, IdentityError> {
        self.text("advantage.mode")
    }

    /// `run.advantage.hyp.gammas_are`: HRA-Hyp's reading of the γ list (`hra_core::GammaReading`).
    pub fn gammas_are(&self) -> Result<&str, IdentityError> {
        self.text("advantage.hyp.gammas_are")
    }

    /// `run.advantage.mode` as plot and report label runs: HRA-Hyp with the letter of its γ
    /// reading (`hra-hyp-A`, `hra-hyp-B`; docs/algorithms.md §4.3), since which reading ran is part
    /// of what was run; other modes as they are.
    ///
    /// # Errors
    /// The mode's or (HRA-Hyp) the reading's [`IdentityError`], [`IdentityError::UnknownReading`].
    pub fn mode_label(&self) -> Result<String, IdentityError> {
        let mode = self.mode()?;
        if mode != AdvantageMode::HraHyp.name() {
            return Ok(mode.to_string());
        }
        let gammas_are = self.gammas_are()?;
        let reading =
            GammaReading::from_name(gammas_are).ok_or_else(|| IdentityError::UnknownReading {
                path: self.path.clone(),
                value: gammas_are.to_string(),
            })?;
        Ok(format!("{mode}-{}", reading.letter()))
    }

    /// `run.seed`.
    ///
    /// # Errors
    /// [`IdentityError::Missing`] or [`IdentityError::NotWholeNumber`].
    pub fn seed(&self) -> Result<u64, IdentityError> {
        let value = self.field("seed")?;
        value.as_u64().ok_or_else(|| IdentityError::NotWholeNumber {
            path: self.path.clone(),
            field: "run.seed".into(),
            value: value.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn identity(advantage: Value) -> RunIdentity {
        RunIdentity {
            path: PathBuf::from("run/config.json"),
            record: serde_json::json!({ "run": { "advantage": advantage } }),
        }
    }

    #[test]
    fn hra_hyp_is_labelled_with_its_reading_and_other_modes_as_they_are() {
        let label = |advantage| identity(advantage).mode_label();
        let hyp =
            |reading: &str| serde_json::json!({"mode": "hra-hyp", "hyp": {"gammas_are": reading}});
        assert_eq!(label(hyp("abscissae")).unwrap(), "hra-hyp-A");
        assert_eq!(label(hyp("head-discounts")).unwrap(), "hra-hyp-B");
        assert_eq!(
            label(serde_json::json!({"mode": "hra-avg"})).unwrap(),
            "hra-avg"
        );
        let unknown = label(hyp("discounts")).unwrap_err();
        assert!(matches!(unknown, IdentityError::UnknownReading { .. }));
        assert_eq!(
            unknown.to_string(),
            "run/config.json: run.advantage.hyp.gammas_are = \"discounts\"; expected \"abscissae\" or \"head-discounts\""
        );
        assert!(matches!(
            label(serde_json::json!({"mode": "hra-hyp"})).unwrap_err(),
            IdentityError::Missing { field, .. } if field == "run.advantage.hyp.gammas_are"
        ));
    }
}
