//! `hra plot RUN_DIR... [--out FILE.png|FILE.svg]`: learning curves of one or more runs.
//!
//! Reads each run directory's `config.json` (for the legend label and the grouping),
//! `metrics.csv` and `eval.csv` (docs/runs.md) and draws them with [`crate::plot`]. Runs are
//! grouped as seeds of one experiment when they share the config name, the env id and the
//! advantage mode; a group is labelled with the name (or `ENV_ID MODE` when the name is empty),
//! and groups that would get the same label have the env id and/or mode that tell them apart
//! appended. [`write_run_curves`] is the same plot for one run, written to `RUN_DIR/curves.png`.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use hra_core::{AdvantageMode, GammaReading};
use serde_json::Value;

use crate::InputError;
use crate::plot::{self, CurveGroup, ImageFormat, RunCurves};

/// Arguments of `hra plot`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Run directories written by `hra train`; seeds of one config are drawn as mean ± std.
    #[arg(required = true, value_name = "RUN_DIR")]
    pub runs: Vec<PathBuf>,
    /// Output image, .png or .svg (default: RUN_DIR/curves.png for one run, ./curves.png for
    /// several).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Runs `hra plot`.
pub fn run(args: Args) -> Result<ExitCode> {
    let out = match (&args.out, args.runs.as_slice()) {
        (Some(out), _) => out.clone(),
        (None, [one]) => one.join("curves.png"),
        (None, _) => PathBuf::from("curves.png"),
    };
    // A wrong extension is reported before any file is read.
    ImageFormat::from_path(&out)?;
    let runs = args
        .runs
        .iter()
        .map(|dir| read_run(dir))
        .collect::<Result<Vec<_>>>()?;
    let groups = group_runs(runs);
    plot::learning_curves(&groups, &out)?;
    println!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}

/// Writes the learning curves of the run in `run_dir` to `RUN_DIR/curves.png` and returns that
/// path. Called by the trainer at the end of a run; errors are [`InputError`]s for unreadable run
/// files and plain errors for a failed write.
pub fn write_run_curves(run_dir: &Path) -> Result<PathBuf> {
    let out = run_dir.join("curves.png");
    let groups = group_runs(vec![read_run(run_dir)?]);
    plot::learning_curves(&groups, &out)?;
    Ok(out)
}

/// One run directory, read: what identifies its experiment, and its curves.
#[derive(Debug, Clone, PartialEq)]
pub struct RunData {
    /// `run.name` of `config.json` (may be empty).
    pub name: String,
    /// `run.env.id`.
    pub env_id: String,
    /// `run.advantage.mode` (e.g. `ppo`, `hra-avg`).
    pub mode: String,
    /// The curves of `metrics.csv` and `eval.csv`, with `run.seed`.
    pub curves: RunCurves,
}

/// Reads the run in `run_dir`: `config.json`, `metrics.csv` and, if present, `eval.csv`. Bad
/// input (a missing directory or file, a missing column, a cell that is not a number) is an
/// [`InputError`] naming the file and the fix.
pub fn read_run(run_dir: &Path) -> Result<RunData> {
    if !run_dir.is_dir() {
        return Err(InputError::new(format!(
            "{}: no such run directory; pass directories written by hra train (they hold config.json and metrics.csv)",
            run_dir.display()
        )));
    }
    let metrics_path = run_dir.join("metrics.csv");
    if !metrics_path.is_file() {
        return Err(InputError::new(format!(
            "{}: no metrics.csv here, so this is not a run directory; pass a directory written by hra train",
            run_dir.display()
        )));
    }
    let (name, env_id, mode, seed) = read_identity(&run_dir.join("config.json"))?;
    let metrics = Table::read(&metrics_path)?;
    let mut curves = RunCurves {
        seed,
        ..RunCurves::default()
    };
    if !metrics.is_empty() {
        let step = metrics.column("global_step")?;
        let ret = metrics.column("episode_return")?;
        for row in &metrics.rows {
            let x = metrics.required_number(row, step, "global_step")?;
            if let Some(y) = metrics.number(row, ret, "episode_return")? {
                curves.train_return.push((x, y));
            }
        }
    }
    let eval_path = run_dir.join("eval.csv");
    if eval_path.is_file() {
        let eval = Table::read(&eval_path)?;
        if !eval.is_empty() {
            let step = eval.column("global_step")?;
            let split = eval.column("split")?;
            let ret = eval.column("return_mean")?;
            for row in &eval.rows {
                let x = eval.required_number(row, step, "global_step")?;
                let y = eval.required_number(row, ret, "return_mean")?;
                match row.cells[split].as_str() {
                    "test" => curves.test_return.push((x, y)),
                    "train" => curves.eval_train_return.push((x, y)),
                    other => {
                        return Err(InputError::new(format!(
                            "{} line {}: split = {other:?}, expected train or test; this file is not hra train's eval.csv (delete it or train the run again)",
                            eval.path.display(),
                            row.line
                        )));
                    }
                }
            }
        }
    }
    Ok(RunData {
        name,
        env_id,
        mode,
        curves,
    })
}

/// `run.name`, `run.env.id`, `run.advantage.mode` (HRA-Hyp with its γ reading, `hra-hyp-A` or
/// `hra-hyp-B`) and `run.seed` of a run record.
fn read_identity(path: &Path) -> Result<(String, String, String, u64)> {
    let text = fs::read_to_string(path).map_err(|e| {
        InputError::new(format!(
            "{}: {e}; hra train writes it before the first step, so pass a directory written by hra train",
            path.display()
        ))
    })?;
    let record: Value = serde_json::from_str(&text).map_err(|e| {
        InputError::new(format!(
            "{}: not JSON ({e}); restore the config.json hra train wrote",
            path.display()
        ))
    })?;
    let field = |pointer: &str| {
        record.pointer(pointer).ok_or_else(|| {
            InputError::new(format!(
                "{}: no {} field; this is not a run record written by hra train",
                path.display(),
                pointer.trim_start_matches('/').replace('/', ".")
            ))
        })
    };
    let text_field = |pointer: &str| -> Result<String> {
        let value = field(pointer)?;
        value.as_str().map(String::from).ok_or_else(|| {
            InputError::new(format!(
                "{}: {} = {value} is not a string; restore the config.json hra train wrote",
                path.display(),
                pointer.trim_start_matches('/').replace('/', ".")
            ))
        })
    };
    let seed_value = field("/run/seed")?;
    let seed = seed_value.as_u64().ok_or_else(|| {
        InputError::new(format!(
            "{}: run.seed = {seed_value} is not a whole number; restore the config.json hra train wrote",
            path.display()
        ))
    })?;
    let mut mode = text_field("/run/advantage/mode")?;
    // HRA-Hyp curves say which reading of the γ list ran, as hra report's labels do.
    if let Some(letter) = record
        .pointer("/run/advantage/hyp/gammas_are")
        .and_then(Value::as_str)
        .and_then(GammaReading::from_name)
        .map(GammaReading::letter)
        .filter(|_| mode == AdvantageMode::HraHyp.name())
    {
        mode = format!("hra-hyp-{letter}");
    }
    Ok((
        text_field("/run/name")?,
        text_field("/run/env/id")?,
        mode,
        seed,
    ))
}

/// Groups runs into one [`CurveGroup`] per experiment (same name, env id and advantage mode),
/// in the order the experiments first appear, with the labels described in the module docs.
pub fn group_runs(runs: Vec<RunData>) -> Vec<CurveGroup> {
    struct Experiment {
        name: String,
        env_id: String,
        mode: String,
        runs: Vec<RunCurves>,
    }
    let mut experiments: Vec<Experiment> = Vec::new();
    for run in runs {
        match experiments
            .iter_mut()
            .find(|e| e.name == run.name && e.env_id == run.env_id && e.mode == run.mode)
        {
            Some(e) => e.runs.push(run.curves),
            None => experiments.push(Experiment {
                name: run.name,
                env_id: run.env_id,
                mode: run.mode,
                runs: vec![run.curves],
            }),
        }
    }
    let base = |e: &Experiment| {
        if e.name.is_empty() {
            format!("{} {}", e.env_id, e.mode)
        } else {
            e.name.clone()
        }
    };
    experiments
        .iter()
        .map(|e| {
            let same_label: Vec<&Experiment> =
                experiments.iter().filter(|o| base(o) == base(e)).collect();
            let mut label = base(e);
            let mut differences = Vec::new();
            if same_label.iter().any(|o| o.env_id != e.env_id) {
                differences.push(e.env_id.as_str());
            }
            if same_label.iter().any(|o| o.mode != e.mode) {
                differences.push(e.mode.as_str());
            }
            if !differences.is_empty() {
                label = format!("{label} [{}]", differences.join(", "));
            }
            CurveGroup {
                label,
                runs: e.runs.clone(),
            }
        })
        .collect()
}

/// A CSV file's header and complete rows, for reading columns by name.
struct Table {
    path: PathBuf,
    header: Vec<String>,
    rows: Vec<Row>,
}

/// One data row and its line number in the file (for messages).
struct Row {
    line: u64,
    cells: Vec<String>,
}

impl Table {
    /// Reads `path`. An incomplete last line (a run killed while writing it) is left out, as
    /// `hra train --resume` does; an empty file (a run before its first row) has no header and
    /// no rows.
    fn read(path: &Path) -> Result<Self> {
        let mut text = fs::read_to_string(path).map_err(|e| {
            InputError::new(format!(
                "{}: {e}; pass a run directory written by hra train",
                path.display()
            ))
        })?;
        text.truncate(text.rfind('\n').map_or(0, |i| i + 1));
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(text.as_bytes());
        let mut records = reader.records();
        let header = match records.next() {
            None => Vec::new(),
            Some(record) => record
                .map_err(|e| csv_error(path, e))?
                .iter()
                .map(String::from)
                .collect(),
        };
        let mut rows = Vec::new();
        for record in records {
            let record = record.map_err(|e| csv_error(path, e))?;
            rows.push(Row {
                line: record.position().map_or(0, |p| p.line()),
                cells: record.iter().map(String::from).collect(),
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            header,
            rows,
        })
    }

    /// Whether the file holds no header (nothing written yet).
    fn is_empty(&self) -> bool {
        self.header.is_empty()
    }

    /// The position of column `name`; its absence is an [`InputError`].
    fn column(&self, name: &str) -> Result<usize> {
        self.header.iter().position(|c| c == name).ok_or_else(|| {
            InputError::new(format!(
                "{}: no {name} column; this file was not written by this hra train (docs/runs.md lists the columns; train the run again)",
                self.path.display()
            ))
        })
    }

    /// The number in `row`'s column `col` (named `name`): `None` for an empty cell, an
    /// [`InputError`] for anything but a finite number.
    fn number(&self, row: &Row, col: usize, name: &str) -> Result<Option<f64>> {
        let cell = row.cells[col].trim();
        if cell.is_empty() {
            return Ok(None);
        }
        match cell.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(InputError::new(format!(
                "{} line {}: {name} = {cell:?} is not a finite number; the file is damaged (restore it or train the run again)",
                self.path.display(),
                row.line
            ))),
        }
    }

    /// Like [`Table::number`], but an empty cell is an error too.
    fn required_number(&self, row: &Row, col: usize, name: &str) -> Result<f64> {
        self.number(row, col, name)?.ok_or_else(|| {
            InputError::new(format!(
                "{} line {}: {name} is empty; the file is damaged (restore it or train the run again)",
                self.path.display(),
                row.line
            ))
        })
    }
}

/// A malformed CSV (e.g. a row with the wrong number of cells) as an [`InputError`].
fn csv_error(path: &Path, e: csv::Error) -> anyhow::Error {
    InputError::new(format!(
        "{}: {e}; the file is damaged (restore it or train the run again)",
        path.display()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("hra-plot-cmd-unit-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    fn write_run(dir: &Path, name: &str, mode: &str, seed: u64, metrics: &str, eval: Option<&str>) {
        fs::create_dir_all(dir).expect("run dir");
        let record = serde_json::json!({
            "run": { "name": name, "seed": seed, "env": { "id": "MiniGrid-X-v0" }, "advantage": { "mode": mode } },
            "resolved": {}
        });
        fs::write(dir.join("config.json"), record.to_string()).expect("config");
        fs::write(dir.join("metrics.csv"), metrics).expect("metrics");
        if let Some(eval) = eval {
            fs::write(dir.join("eval.csv"), eval).expect("eval");
        }
    }

    fn message(err: anyhow::Error) -> String {
        assert!(
            err.downcast_ref::<InputError>().is_some(),
            "{err:#}: exit code 2"
        );
        let msg = format!("{err:#}");
        assert!(!msg.contains('\n'), "one line: {msg}");
        msg
    }

    const METRICS: &str = "update,sps,global_step,episodes,episode_return,episode_length\n\
        1,10,64,0,,\n2,10,128,3,0.5,20\n3,10,192,5,0.75,18\n4,10,25";

    #[test]
    fn reads_columns_by_name_skipping_empty_returns_and_a_partial_last_line() {
        let dir = temp_dir("read");
        let eval = "update,global_step,split,episodes,return_mean,return_std,success_rate,length_mean\n\
            2,128,train,4,0.6,0.1,1,10\n2,128,test,4,0.4,0.1,1,12\n";
        write_run(&dir, "tiny", "ppo", 7, METRICS, Some(eval));
        let run = read_run(&dir).expect("read");
        assert_eq!(run.curves.seed, 7);
        assert_eq!(run.curves.train_return, [(128.0, 0.5), (192.0, 0.75)]);
        assert_eq!(run.curves.test_return, [(128.0, 0.4)]);
        assert_eq!(run.curves.eval_train_return, [(128.0, 0.6)]);
        assert_eq!((run.name.as_str(), run.mode.as_str()), ("tiny", "ppo"));
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn hra_hyp_runs_are_told_apart_by_their_gamma_reading() {
        let mut labels = Vec::new();
        for (gammas_are, seed) in [("abscissae", 1), ("head-discounts", 2)] {
            let dir = temp_dir(&format!("hyp-{gammas_are}"));
            write_run(&dir, "tiny", "hra-hyp", seed, METRICS, None);
            let record = serde_json::json!({
                "run": { "name": "tiny", "seed": seed, "env": { "id": "MiniGrid-X-v0" },
                         "advantage": { "mode": "hra-hyp", "hyp": { "gammas_are": gammas_are } } },
                "resolved": {}
            });
            fs::write(dir.join("config.json"), record.to_string()).expect("config");
            labels.push(read_run(&dir).expect("read"));
            let _ = fs::remove_dir_all(&dir);
        }
        let groups: Vec<String> = group_runs(labels).into_iter().map(|g| g.label).collect();
        assert_eq!(groups, ["tiny [hra-hyp-A]", "tiny [hra-hyp-B]"]);
    }

    #[test]
    fn empty_files_of_a_starting_run_are_no_data() {
        let dir = temp_dir("empty");
        write_run(&dir, "tiny", "ppo", 1, "", Some(""));
        let run = read_run(&dir).expect("read");
        assert_eq!(
            run.curves,
            RunCurves {
                seed: 1,
                ..RunCurves::default()
            }
        );
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn bad_input_is_an_input_error_naming_the_file() {
        let dir = temp_dir("bad");
        let missing = dir.join("nope");
        assert!(
            message(read_run(&missing).expect_err("missing")).contains("no such run directory")
        );
        fs::create_dir_all(dir.join("no-metrics")).expect("dir");
        assert!(
            message(read_run(&dir.join("no-metrics")).expect_err("no metrics"))
                .contains("no metrics.csv")
        );

        let no_column = dir.join("no-column");
        write_run(
            &no_column,
            "t",
            "ppo",
            1,
            "update,global_step\n1,64\n",
            None,
        );
        let msg = message(read_run(&no_column).expect_err("no column"));
        assert!(
            msg.contains("metrics.csv") && msg.contains("no episode_return column"),
            "{msg}"
        );

        let bad_number = dir.join("bad-number");
        write_run(
            &bad_number,
            "t",
            "ppo",
            1,
            "global_step,episode_return\n64,abc\n",
            None,
        );
        let msg = message(read_run(&bad_number).expect_err("bad number"));
        assert!(
            msg.contains("metrics.csv line 2") && msg.contains("\"abc\""),
            "{msg}"
        );

        let bad_split = dir.join("bad-split");
        let eval = "global_step,split,return_mean\n64,valid,0.5\n";
        write_run(&bad_split, "t", "ppo", 1, METRICS, Some(eval));
        let msg = message(read_run(&bad_split).expect_err("bad split"));
        assert!(
            msg.contains("eval.csv line 2") && msg.contains("\"valid\""),
            "{msg}"
        );

        let no_config = dir.join("no-config");
        write_run(&no_config, "t", "ppo", 1, METRICS, None);
        fs::remove_file(no_config.join("config.json")).expect("rm");
        assert!(message(read_run(&no_config).expect_err("no config")).contains("config.json"));

        let short_row = dir.join("short-row");
        write_run(
            &short_row,
            "t",
            "ppo",
            1,
            "global_step,episode_return\n64\n128,1\n",
            None,
        );
        assert!(message(read_run(&short_row).expect_err("short row")).contains("metrics.csv"));
        let _ = fs::remove_dir_all(&dir);
    }

    fn data(name: &str, mode: &str, seed: u64) -> RunData {
        RunData {
            name: name.into(),
            env_id: "MiniGrid-X-v0".into(),
            mode: mode.into(),
            curves: RunCurves {
                seed,
                ..RunCurves::default()
            },
        }
    }

    #[test]
    fn seeds_of_one_experiment_group_and_clashing_labels_say_what_differs() {
        let groups = group_runs(vec![
            data("multiroom", "hra-avg", 1),
            data("multiroom", "ppo", 1),
            data("multiroom", "hra-avg", 2),
            data("", "ppo", 3),
            data("other", "ppo", 1),
        ]);
        let labels: Vec<&str> = groups.iter().map(|g| g.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "multiroom [hra-avg]",
                "multiroom [ppo]",
                "MiniGrid-X-v0 ppo",
                "other"
            ]
        );
        let seeds: Vec<u64> = groups[0].runs.iter().map(|r| r.seed).collect();
        assert_eq!(seeds, [1, 2]);
    }

    #[test]
    fn write_run_curves_writes_curves_png_into_the_run() {
        let dir = temp_dir("curves");
        write_run(&dir, "tiny", "ppo", 1, METRICS, None);
        let out = write_run_curves(&dir).expect("curves");
        assert_eq!(out, dir.join("curves.png"));
        let bytes = fs::read(&out).expect("png");
        assert_eq!(&bytes[1..4], b"PNG");
        let _ = fs::remove_dir_all(&dir);
    }
}
