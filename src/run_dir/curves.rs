//! The learning curves of run directories: [`read_curves`] reads a run's identity
//! ([`RunIdentity`]), `metrics.csv` and `eval.csv` into [`crate::plot`]'s [`RunCurves`],
//! [`group_runs`] groups runs into experiments, and [`write_run_curves`] draws
//! `RUN_DIR/curves.png` when a run ends (`hra plot` draws the same for any runs).
//!
//! Runs are grouped as seeds of one experiment when they share the config name, the env id and
//! the advantage mode; a group is labelled with the name (or `ENV_ID MODE` when the name is
//! empty), and groups that would get the same label have the env id and/or mode that tell them
//! apart appended.

use std::path::{Path, PathBuf};

use anyhow::Result;

use super::csv_file::Table;
use super::{RunIdentity, curves_png, eval_csv, metrics_csv};
use crate::InputError;
use crate::plot::{self, CurveGroup, RunCurves};

/// Writes the learning curves of the run in `run_dir` to `RUN_DIR/curves.png` and returns that
/// path. Called by the trainer at the end of a run; errors are [`InputError`]s for unreadable run
/// files and plain errors for a failed write.
pub fn write_run_curves(run_dir: &Path) -> Result<PathBuf> {
    let out = curves_png(run_dir);
    let groups = group_runs(vec![read_curves(run_dir)?]);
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
    /// `run.advantage.mode` (e.g. `ppo`, `hra-avg`; HRA-Hyp with its γ reading, `hra-hyp-A` or
    /// `hra-hyp-B`).
    pub mode: String,
    /// The curves of `metrics.csv` and `eval.csv`, with `run.seed`.
    pub curves: RunCurves,
}

/// Reads the run in `run_dir`: `config.json`, `metrics.csv` and, if present, `eval.csv`. Bad
/// input (a missing directory or file, a missing column, a cell that is not a number) is an
/// [`InputError`] naming the file and the fix.
pub fn read_curves(run_dir: &Path) -> Result<RunData> {
    if !run_dir.is_dir() {
        return Err(InputError::new(format!(
            "{}: no such run directory; pass directories written by hra train (they hold config.json and metrics.csv)",
            run_dir.display()
        )));
    }
    let metrics_path = metrics_csv(run_dir);
    if !metrics_path.is_file() {
        return Err(InputError::new(format!(
            "{}: no metrics.csv here, so this is not a run directory; pass a directory written by hra train",
            run_dir.display()
        )));
    }
    let (name, env_id, mode, seed) =
        read_identity(run_dir).map_err(super::IdentityError::into_input_error)?;
    let metrics = read_table(&metrics_path)?;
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
    let eval_path = eval_csv(run_dir);
    if eval_path.is_file() {
        let [test, train] = super::eval_csv::test_and_train_returns(&read_table(&eval_path)?)?;
        curves.test_return = test;
        curves.eval_train_return = train;
    }
    Ok(RunData {
        name,
        env_id,
        mode,
        curves,
    })
}

/// A CSV file of the run, or an [`InputError`] naming it.
fn read_table(path: &Path) -> Result<Table> {
    Table::read(path, |e| {
        InputError::new(format!(
            "{}: {e}; pass a run directory written by hra train",
            path.display()
        ))
    })
}

/// `run.name`, `run.env.id`, the mode's label ([`RunIdentity::mode_label`]) and `run.seed` of a
/// run record. A record whose HRA-Hyp reading is missing is labelled by its mode alone.
fn read_identity(run_dir: &Path) -> Result<(String, String, String, u64), super::IdentityError> {
    let identity = RunIdentity::read(run_dir)?;
    let seed = identity.seed()?;
    let mode = match identity.mode_label() {
        Err(super::IdentityError::Missing { field, .. })
            if field == "run.advantage.hyp.gammas_are" =>
        {
            identity.mode()?.to_string()
        }
        label => label?,
    };
    Ok((
        identity.name()?.to_string(),
        identity.env_id()?.to_string(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("hra-run-curves-unit-{}-{name}", std::process::id()));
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
        let run = read_curves(&dir).expect("read");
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
            labels.push(read_curves(&dir).expect("read"));
            let _ = fs::remove_dir_all(&dir);
        }
        let groups: Vec<String> = group_runs(labels).into_iter().map(|g| g.label).collect();
        assert_eq!(groups, ["tiny [hra-hyp-A]", "tiny [hra-hyp-B]"]);
    }

    #[test]
    fn empty_files_of_a_starting_run_are_no_data() {
        let dir = temp_dir("empty");
        write_run(&dir, "tiny", "ppo", 1, "", Some(""));
        let run = read_curves(&dir).expect("read");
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
            message(read_curves(&missing).expect_err("missing")).contains("no such run directory")
        );
        fs::create_dir_all(dir.join("no-metrics")).expect("dir");
        assert!(
            message(read_curves(&dir.join("no-metrics")).expect_err("no metrics"))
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
        let msg = message(read_curves(&no_column).expect_err("no column"));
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
        let msg = message(read_curves(&bad_number).expect_err("bad number"));
        assert!(
            msg.contains("metrics.csv line 2") && msg.contains("\"abc\""),
            "{msg}"
        );

        let bad_split = dir.join("bad-split");
        let eval = "global_step,split,return_mean\n64,valid,0.5\n";
        write_run(&bad_split, "t", "ppo", 1, METRICS, Some(eval));
        let msg = message(read_curves(&bad_split).expect_err("bad split"));
        assert!(
            msg.contains("eval.csv line 2") && msg.contains("\"valid\""),
            "{msg}"
        );

        let no_config = dir.join("no-config");
        write_run(&no_config, "t", "ppo", 1, METRICS, None);
        fs::remove_file(no_config.join("config.json")).expect("rm");
        assert!(message(read_curves(&no_config).expect_err("no config")).contains("config.json"));

        let short_row = dir.join("short-row");
        write_run(
            &short_row,
            "t",
            "ppo",
            1,
            "global_step,episode_return\n64\n128,1\n",
            None,
        );
        assert!(message(read_curves(&short_row).expect_err("short row")).contains("metrics.csv"));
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
