//! `hra report RUN_DIR...`: tiny `hra train` runs (2 seeds × ppo/hra-avg) reported end to end —
//! labels, run counts and points against the eval.csv files, `--out`'s three files, the
//! normalisations and the one-line errors (exit code 2).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod support;
use support::{output_text, scratch_dir};

const TASK: &str = "MiniGrid-MultiRoom-N2-S4-v0";

fn hra() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hra"))
}

fn train(out: &Path, sets: &[&str]) {
    let mut cmd = hra();
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("train")
        .arg("configs/tiny/multiroom-ppo.json")
        .arg("--out")
        .arg(out);
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    let o = cmd.output().expect("run hra train");
    assert!(o.status.success(), "{}", output_text(&o));
}

/// Trains ppo seeds 1, 2 and hra-avg seeds 1, 2 under `dir`: `[ppo1, ppo2, hra1, hra2]`.
fn runs(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for (mode, extra) in [
        ("ppo", None),
        ("hra-avg", Some("advantage.gammas=[0.9,0.99]")),
    ] {
        for seed in [1, 2] {
            let out = dir.join(format!("{mode}-{seed}"));
            let seed = format!("seed={seed}");
            let mode = format!("advantage.mode={mode}");
            let mut sets = vec![seed.as_str(), mode.as_str()];
            sets.extend(extra);
            train(&out, &sets);
            v.push(out);
        }
    }
    v
}

/// The last test return_mean of a run's eval.csv, by hand.
fn last_test_return(run: &Path) -> f64 {
    let text = std::fs::read_to_string(run.join("eval.csv")).expect("eval.csv");
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let split = header.iter().position(|c| *c == "split").unwrap();
    let ret = header.iter().position(|c| *c == "return_mean").unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c[split] == "test")
        .last()
        .expect("a test row")[ret]
        .parse()
        .unwrap()
}

fn report(args: &[&std::ffi::OsStr]) -> Output {
    hra()
        .arg("report")
        .args(args)
        .output()
        .expect("run hra report")
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", output_text(o));
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", output_text(o)))
}

/// A failed run: exit code 2 and a one-line message containing `needle`.
fn assert_error(o: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{}", output_text(o));
    assert_eq!(err.trim_end().lines().count(), 1, "{}", output_text(o));
    assert!(err.contains(needle), "{needle:?} not in {}", output_text(o));
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + b.abs())
}

#[test]
fn reports_run_directories() {
    let dir = scratch_dir("report-runs", "main");
    let runs = runs(&dir);
    let mut args: Vec<&std::ffi::OsStr> = runs.iter().map(|r| r.as_os_str()).collect();
    args.extend(["--json", "--reps", "200"].map(std::ffi::OsStr::new));
    let v = json(&report(&args));
    assert_eq!(v["labels"], serde_json::json!(["ppo/ppo", "ppo/hra-avg"]));
    assert_eq!(v["tasks"], serde_json::json!([TASK]));
    assert_eq!(v["runs"]["ppo/ppo"], 2);
    assert_eq!(v["runs"]["ppo/hra-avg"], 2);
    assert_eq!(v["normalization"], "none");
    assert_eq!(v["reps"], 200);
    let means = [
        (last_test_return(&runs[0]) + last_test_return(&runs[1])) / 2.0,
        (last_test_return(&runs[2]) + last_test_return(&runs[3])) / 2.0,
    ];
    for (label, mean) in ["ppo/ppo", "ppo/hra-avg"].iter().zip(means) {
        let a = &v["aggregates"][label];
        for stat in ["mean", "median", "iqm"] {
            let p = a[stat]["point"].as_f64().unwrap();
            assert!(close(p, mean), "{label} {stat}: {p} vs {mean}");
        }
        let gap = a["optimality_gap"]["point"].as_f64().unwrap();
        assert!(close(gap, 1.0 - mean.min(1.0)), "{label} gap {gap}");
    }
    assert!(v["probability_of_improvement"]["ppo/ppo>ppo/hra-avg"]["point"].is_f64());

    // --out writes the three files; the table mode prints the normalisation.
    let out = dir.join("report");
    let mut with_out: Vec<&std::ffi::OsStr> = runs.iter().map(|r| r.as_os_str()).collect();
    with_out.extend([
        std::ffi::OsStr::new("--reps"),
        "50".as_ref(),
        "--out".as_ref(),
    ]);
    with_out.push(out.as_os_str());
    let o = report(&with_out);
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("normalization: none"));
    for name in [
        "aggregates.png",
        "profiles.png",
        "improvement.png",
        "curves.png",
    ] {
        let png = std::fs::read(out.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{name} is not a PNG");
    }
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    assert!(
        md.contains("| ppo/ppo |") && md.contains("| ppo/hra-avg |"),
        "{md}"
    );
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(saved["labels"], v["labels"]);

    // Normalisation: minmax maps x to (x + 1) / 2; --baseline divides by its mean, or refuses 0.
    let spec = format!("minmax:{TASK}=-1..1");
    let mut norm: Vec<&std::ffi::OsStr> = runs.iter().map(|r| r.as_os_str()).collect();
    norm.extend(["--json", "--reps", "50", "--normalize", spec.as_str()].map(std::ffi::OsStr::new));
    let n = json(&report(&norm));
    assert_eq!(n["normalization"], spec.as_str());
    let p = n["aggregates"]["ppo/ppo"]["mean"]["point"]
        .as_f64()
        .unwrap();
    assert!(close(p, (means[0] + 1.0) / 2.0), "minmax mean {p}");
    let mut base: Vec<&std::ffi::OsStr> = runs.iter().map(|r| r.as_os_str()).collect();
    base.extend(["--json", "--reps", "50", "--baseline", "ppo/ppo"].map(std::ffi::OsStr::new));
    let o = report(&base);
    if means[0] != 0.0 {
        let b = json(&o);
        let p = b["aggregates"]["ppo/ppo"]["mean"]["point"]
            .as_f64()
            .unwrap();
        assert!(close(p, 1.0), "baseline's own mean {p}");
    } else {
        assert_error(&o, "mean test return_mean on task");
    }

    // --label-with splits labels by a run-config field: the two hra-avg seeds share γ lists with
    // each other but not with ppo, and seed splits every run into its own label.
    let mut by_gammas: Vec<&std::ffi::OsStr> = runs.iter().map(|r| r.as_os_str()).collect();
    by_gammas.extend(
        ["--json", "--reps", "50", "--label-with", "advantage.gammas"].map(std::ffi::OsStr::new),
    );
    let g = json(&report(&by_gammas));
    let labels: Vec<&str> = g["labels"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|l| l.as_str())
        .collect();
    assert_eq!(labels.len(), 2, "{labels:?}");
    assert!(
        labels.contains(&"ppo/hra-avg advantage.gammas=[0.9,0.99]"),
        "{labels:?}"
    );
    let mut by_seed: Vec<&std::ffi::OsStr> = runs.iter().map(|r| r.as_os_str()).collect();
    by_seed.extend(["--json", "--reps", "50", "--label-with", "seed"].map(std::ffi::OsStr::new));
    assert_eq!(
        json(&report(&by_seed))["labels"].as_array().unwrap().len(),
        4
    );
    let mut bad_field: Vec<&std::ffi::OsStr> = runs.iter().map(|r| r.as_os_str()).collect();
    bad_field.extend(["--label-with", "advantage.gamma"].map(std::ffi::OsStr::new));
    assert_error(&report(&bad_field), "--label-with advantage.gamma");

    // Errors: unknown baseline, bad specs, a run without eval.csv, a label short of a task.
    let mut unknown: Vec<&std::ffi::OsStr> = runs.iter().map(|r| r.as_os_str()).collect();
    unknown.extend(["--baseline", "sac/ppo"].map(std::ffi::OsStr::new));
    assert_error(&report(&unknown), "--baseline sac/ppo: no such label");
    for (bad, needle) in [
        ("zscore:x", "unknown normalisation"),
        ("minmax:Other-v0=0..1", "no run is on task \"Other-v0\""),
        (
            &format!("minmax:{TASK}=1..1") as &str,
            "needs finite LOW < HIGH",
        ),
        (&format!("minmax:{TASK}=0-1") as &str, "is not LOW..HIGH"),
    ] {
        let mut a: Vec<&std::ffi::OsStr> = runs.iter().map(|r| r.as_os_str()).collect();
        a.extend(["--normalize", bad].map(std::ffi::OsStr::new));
        assert_error(&report(&a), needle);
    }
    let broken = dir.join("broken");
    std::fs::create_dir_all(&broken).unwrap();
    std::fs::copy(runs[0].join("config.json"), broken.join("config.json")).unwrap();
    let o = report(&[runs[1].as_os_str(), broken.as_os_str()]);
    assert_error(&o, "eval.interval > 0");
    assert!(String::from_utf8_lossy(&o.stderr).contains("broken"));
    let other = dir.join("other-task");
    std::fs::create_dir_all(&other).unwrap();
    let config = std::fs::read_to_string(runs[2].join("config.json")).unwrap();
    std::fs::write(other.join("config.json"), config.replace(TASK, "Other-v0")).unwrap();
    std::fs::copy(runs[2].join("eval.csv"), other.join("eval.csv")).unwrap();
    let o = report(&[runs[0].as_os_str(), runs[2].as_os_str(), other.as_os_str()]);
    assert_error(&o, "label ppo/ppo has no run on task Other-v0");
    let short = dir.join("short");
    std::fs::create_dir_all(&short).unwrap();
    let config = std::fs::read_to_string(runs[0].join("config.json")).unwrap();
    std::fs::write(short.join("config.json"), config.replace(TASK, "Other-v0")).unwrap();
    std::fs::copy(runs[0].join("eval.csv"), short.join("eval.csv")).unwrap();
    let o = report(&[runs[0].as_os_str(), runs[1].as_os_str(), short.as_os_str()]);
    assert_error(&o, "label ppo/ppo: 1 run(s) on task Other-v0 but 2 on task");
    // Neither input, or both.
    assert_error(&report(&[]), "pass either --scores");
    assert_error(
        &report(&["--scores".as_ref(), "x.json".as_ref(), runs[0].as_os_str()]),
        "not both",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run directory as `hra train` leaves it, reduced to what `hra report` reads: config.json's
/// algo, mode, env id and seed, and eval.csv with an earlier and a final test row.
fn fake_run(dir: &Path, mode: &str, task: &str, seed: u64, final_test_return: f64) -> PathBuf {
    let run = dir.join(format!("{mode}-{task}-{seed}"));
    std::fs::create_dir_all(&run).expect("run dir");
    let config = serde_json::json!({
        "run": {"algo": "ppo", "seed": seed, "env": {"id": task}, "advantage": {"mode": mode}},
        "resolved": {},
    });
    std::fs::write(run.join("config.json"), config.to_string()).expect("config.json");
    let eval = format!(
        "update,global_step,split,episodes,return_mean,return_std,success_rate,length_mean\n\
         1,64,train,4,0.9,0,1,3\n1,64,test,4,0.05,0,1,3\n\
         2,128,train,4,0.9,0,1,3\n2,128,test,4,{final_test_return},0,1,3\n"
    );
    std::fs::write(run.join("eval.csv"), eval).expect("eval.csv");
    run
}

fn report_json(runs: &[PathBuf], extra: &[&str]) -> serde_json::Value {
    let o = hra()
        .arg("report")
        .args(runs)
        .args(["--json", "--reps", "200"])
        .args(extra)
        .output()
        .expect("run hra report");
    assert!(o.status.success(), "{}", output_text(&o));
    serde_json::from_slice(&o.stdout).expect("JSON")
}

#[test]
fn two_tasks_three_seeds_grouped_and_normalised_by_hand() {
    let dir = scratch_dir("report-runs", "fake");
    // Final test returns [seed][task] for tasks A, B: ppo and hra-avg.
    let ppo = [[0.2, 0.5], [0.4, 0.7], [0.3, 0.6]];
    let hra = [[0.5, 0.8], [0.7, 0.9], [0.6, 1.0]];
    let mut runs = Vec::new();
    for (mode, scores) in [("ppo", ppo), ("hra-avg", hra)] {
        // Seeds given out of order: rows are sorted by seed.
        for seed in [3u64, 1, 2] {
            for (t, task) in ["A", "B"].iter().enumerate() {
                runs.push(fake_run(
                    &dir,
                    mode,
                    task,
                    seed,
                    scores[seed as usize - 1][t],
                ));
            }
        }
    }
    let r = report_json(&runs, &[]);
    assert_eq!(r["tasks"], serde_json::json!(["A", "B"]));
    let point = |r: &serde_json::Value, label: &str, stat: &str| {
        r["aggregates"][label][stat]["point"]
            .as_f64()
            .expect("point")
    };
    // ppo: task means 0.3 and 0.6 → mean 0.45, median 0.45; all six scores' IQM (trim 1 each
    // end of 0.2 0.3 0.4 0.5 0.6 0.7) = 0.45; optimality gap 1 − 0.45.
    for (stat, want) in [
        ("mean", 0.45),
        ("median", 0.45),
        ("iqm", 0.45),
        ("optimality_gap", 0.55),
    ] {
        assert!(
            (point(&r, "ppo/ppo", stat) - want).abs() < 1e-12,
            "ppo {stat}"
        );
    }
    // hra-avg: task means 0.6 and 0.9 → mean 0.75; the 1.0 stays 1.0 under min(·, 1).
    assert!((point(&r, "ppo/hra-avg", "mean") - 0.75).abs() < 1e-12);
    assert!((point(&r, "ppo/hra-avg", "optimality_gap") - 0.25).abs() < 1e-12);
    // P(hra-avg > ppo): on A, (0.5, 0.6, 0.7) against (0.2, 0.3, 0.4) wins 9 of 9 pairs; on B,
    // (0.8, 0.9, 1.0) against (0.5, 0.6, 0.7) also 9 of 9. So 1.
    let poi = r["probability_of_improvement"]["ppo/hra-avg>ppo/ppo"]["point"].as_f64();
    assert_eq!(poi, Some(1.0));

    // --baseline ppo/ppo: each task divided by ppo's mean on it (0.3, 0.6) → ppo's mean is 1.
    let b = report_json(&runs, &["--baseline", "ppo/ppo"]);
    assert!((point(&b, "ppo/ppo", "mean") - 1.0).abs() < 1e-12);
    assert!((point(&b, "ppo/hra-avg", "mean") - (0.6 / 0.3 + 0.9 / 0.6) / 2.0).abs() < 1e-12);
    // --normalize minmax: A over 0..2, B over 0..1.
    let m = report_json(&runs, &["--normalize", "minmax:A=0..2,B=0..1"]);
    assert!((point(&m, "ppo/ppo", "mean") - (0.3 / 2.0 + 0.6) / 2.0).abs() < 1e-12);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn metric_scores_another_eval_column() {
    let dir = scratch_dir("report-runs", "metric");
    // Crafter-style eval.csv: return_mean and crafter_score (percent) differ per run.
    let mut runs = Vec::new();
    for (mode, scores) in [
        ("ppo", [(2.0, 1.5), (3.0, 2.5)]),
        ("hra-avg", [(4.0, 3.5), (5.0, 6.5)]),
    ] {
        for (seed, (ret, score)) in (1u64..).zip(scores) {
            let run = fake_run(&dir, mode, "Crafter-v1", seed, ret);
            let eval = format!(
                "update,global_step,split,episodes,return_mean,return_std,success_rate,length_mean,crafter_score\n\
                 1,64,test,4,0.5,0,,3,0.1\n2,128,train,4,{ret},0,,3,9.0\n2,128,test,4,{ret},0,,3,{score}\n"
            );
            std::fs::write(run.join("eval.csv"), eval).expect("eval.csv");
            runs.push(run);
        }
    }
    let mean = |r: &serde_json::Value, label: &str| {
        r["aggregates"][label]["mean"]["point"]
            .as_f64()
            .expect("point")
    };
    let by_return = report_json(&runs, &[]);
    assert_eq!(by_return["metric"], "return_mean");
    assert!((mean(&by_return, "ppo/ppo") - 2.5).abs() < 1e-12);
    let by_score = report_json(
        &runs,
        &[
            "--metric",
            "crafter_score",
            "--normalize",
            "minmax:Crafter-v1=0..100",
        ],
    );
    assert_eq!(by_score["metric"], "crafter_score");
    assert!((mean(&by_score, "ppo/ppo") - 0.02).abs() < 1e-12);
    assert!((mean(&by_score, "ppo/hra-avg") - 0.05).abs() < 1e-12);
    assert_eq!(
        by_score["sources"]["ppo/hra-avg"][1]["score"].as_f64(),
        Some(6.5)
    );
    // An unknown column names the ones there are; an empty cell (success_rate on Crafter) and
    // --metric with --scores are refused.
    let o = hra()
        .arg("report")
        .args(&runs)
        .args(["--metric", "score"])
        .output()
        .expect("run hra report");
    assert_error(&o, "--metric score: ");
    assert!(String::from_utf8_lossy(&o.stderr).contains("crafter_score"));
    let o = hra()
        .arg("report")
        .args(&runs)
        .args(["--metric", "success_rate"])
        .output()
        .expect("run hra report");
    assert_error(&o, "success_rate = \"\" is not a finite number");
    let o = hra()
        .args(["report", "--scores", "x.json", "--metric", "crafter_score"])
        .output()
        .expect("run hra report");
    assert_error(&o, "--metric applies to run directories only");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `fake_run` with HRA-Hyp's γ reading in config.json.
fn fake_hyp_run(dir: &Path, gammas_are: &str, seed: u64, final_test_return: f64) -> PathBuf {
    let run = fake_run(
        dir,
        &format!("hyp-{gammas_are}"),
        "A",
        seed,
        final_test_return,
    );
    let config = serde_json::json!({
        "run": {"algo": "ppo", "seed": seed, "env": {"id": "A"},
                "advantage": {"mode": "hra-hyp", "hyp": {"gammas_are": gammas_are}}},
        "resolved": {},
    });
    std::fs::write(run.join("config.json"), config.to_string()).expect("config.json");
    run
}

#[test]
fn hra_hyp_labels_say_which_reading_of_the_gamma_list_ran() {
    let dir = scratch_dir("report-runs", "hyp-readings");
    let runs = vec![
        fake_hyp_run(&dir, "abscissae", 1, 0.4),
        fake_hyp_run(&dir, "head-discounts", 1, 0.6),
    ];
    let r = report_json(&runs, &[]);
    assert_eq!(
        r["labels"],
        serde_json::json!(["ppo/hra-hyp-A", "ppo/hra-hyp-B"])
    );
    assert_eq!(
        r["sources"]["ppo/hra-hyp-B"][0]["score"].as_f64(),
        Some(0.6)
    );
    // A config without the reading is not guessed at.
    let bare = fake_run(&dir, "hra-hyp", "A", 2, 0.5);
    let o = report(&[bare.as_os_str()]);
    assert_error(&o, "run.advantage.hyp.gammas_are");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn crafter_runs_are_scored_over_all_training_episodes_with_over_training() {
    let dir = scratch_dir("report-runs", "over-training");
    // Two real Crafter runs (9×9 symbolic view, the small CNN: quick), every episode counted.
    let mut runs = Vec::new();
    for seed in [1, 2] {
        let out = dir.join(format!("crafter-{seed}"));
        let mut cmd = hra();
        cmd.current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["train", "configs/tiny/crafter.json", "--out"])
            .arg(&out);
        for s in [
            format!("seed={seed}"),
            "env.obs=symbolic".into(),
            "net.arch=minigrid-cnn".into(),
            "net.obs_scale=1.0".into(),
            "ppo.num_steps=128".into(),
            "total_steps=2048".into(),
            "eval.interval=0".into(),
            "checkpoint.interval=0".into(),
        ] {
            cmd.arg("--set").arg(s);
        }
        let o = cmd.output().expect("run hra train");
        assert!(o.status.success(), "{}", output_text(&o));
        runs.push(out);
    }
    let mut scores = Vec::new();
    for run in &runs {
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(run.join("summary.json")).expect("summary.json"),
        )
        .expect("JSON");
        let t = &summary["training_episodes"];
        assert_eq!(t["episodes"], summary["episodes"], "every episode counted");
        assert!(summary["episodes"].as_u64().expect("episodes") > 0);
        let rates: Vec<f64> = t
            .as_object()
            .expect("object")
            .iter()
            .filter(|(k, _)| k.starts_with("success_"))
            .map(|(_, v)| v.as_f64().expect("rate"))
            .collect();
        assert_eq!(rates.len(), 22);
        // Crafter's score of those rates: exp(mean ln(1 + s)) − 1, in percent.
        let want = (rates.iter().map(|s| (1.0 + s).ln()).sum::<f64>() / 22.0).exp() - 1.0;
        let score = t["crafter_score"].as_f64().expect("score");
        assert!(close(score, want), "{score} vs {want}");
        scores.push(score);
    }
    let r = report_json(&runs, &["--over", "training", "--metric", "crafter_score"]);
    assert_eq!(r["over"], "training");
    let sources = r["sources"]["ppo/hra-avg"].as_array().expect("sources");
    let got: Vec<f64> = sources
        .iter()
        .map(|s| s["score"].as_f64().expect("score"))
        .collect();
    assert_eq!(got, scores);
    // An unknown field lists the ones there are; a run without achievements has no such count.
    let args: Vec<&std::ffi::OsStr> = vec![
        runs[0].as_os_str(),
        "--over".as_ref(),
        "training".as_ref(),
        "--metric".as_ref(),
        "success_rate".as_ref(),
    ];
    assert_error(&report(&args), "success_collect_wood");
    let minigrid = dir.join("minigrid");
    train(&minigrid, &["seed=1"]);
    let args: Vec<&std::ffi::OsStr> =
        vec![minigrid.as_os_str(), "--over".as_ref(), "training".as_ref()];
    assert_error(&report(&args), "no training_episodes");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Fig. 5's aggregate: one `hra report` call over runs on every ported procgen game, normalised by
/// Procgen's R_min / R_max (`--normalize procgen`) and by the PPO baseline (`--baseline`), checked
/// against the formulas by hand.
#[test]
fn every_procgen_game_in_one_report_under_both_normalisations() {
    use hra_envs::procgen::{DistributionMode, GameId, env_id, score_range};
    let dir = scratch_dir("report-runs", "procgen-all");
    let games = GameId::ALL;
    let score = |mode: &str, g: usize, seed: u64| {
        let r = score_range(games[g], DistributionMode::Easy);
        let frac = if mode == "ppo" { 0.3 } else { 0.5 } + 0.05 * seed as f64 + 0.01 * g as f64;
        r.min + frac * (r.max - r.min)
    };
    let mut runs = Vec::new();
    for mode in ["ppo", "hra-avg"] {
        for seed in [1u64, 2] {
            for (g, &game) in games.iter().enumerate() {
                let task = env_id(game, DistributionMode::Easy);
                runs.push(fake_run(&dir, mode, task, seed, score(mode, g, seed)));
            }
        }
    }
    let point = |r: &serde_json::Value, label: &str| {
        r["aggregates"][label]["mean"]["point"]
            .as_f64()
            .expect("mean")
    };
    let n = games.len() as f64;
    let r = report_json(&runs, &["--normalize", "procgen"]);
    assert_eq!(r["tasks"].as_array().map(Vec::len), Some(games.len()));
    for (label, base) in [("ppo/ppo", 0.3), ("ppo/hra-avg", 0.5)] {
        // mean over games of the mean over seeds 1, 2 of base + 0.05 seed + 0.01 g
        let want = base + 0.075 + 0.01 * (n - 1.0) / 2.0;
        assert!((point(&r, label) - want).abs() < 1e-9, "{label}");
    }
    let b = report_json(&runs, &["--baseline", "ppo/ppo"]);
    let mut want = 0.0;
    for g in 0..games.len() {
        let mean = |mode| (score(mode, g, 1) + score(mode, g, 2)) / 2.0;
        want += mean("hra-avg") / mean("ppo") / n;
    }
    assert!((point(&b, "ppo/hra-avg") - want).abs() < 1e-9);
    assert!((point(&b, "ppo/ppo") - 1.0).abs() < 1e-9);

    // a task that is no procgen id cannot be normalised by procgen's table
    let other = fake_run(&dir, "ppo", "MiniGrid-FourRooms-v0", 1, 0.5);
    let o = report(&[
        other.as_os_str(),
        "--normalize".as_ref(),
        "procgen".as_ref(),
    ]);
    assert_error(
        &o,
        "--normalize procgen: task MiniGrid-FourRooms-v0 is no procgen env id",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_directory_given_twice_is_refused_naming_both_arguments() {
    let dir = scratch_dir("report-runs", "repeated");
    let a = fake_run(&dir, "ppo", "A", 1, 0.5);
    let b = fake_run(&dir, "ppo", "A", 2, 0.7);
    // The same directory spelt another way: one run, not two seeds.
    let again = a.join(".");
    let o = report(&[a.as_os_str(), b.as_os_str(), again.as_os_str()]);
    assert_error(&o, "are the same run directory");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&*a.to_string_lossy()), "{err}");
    assert!(err.contains(&*again.to_string_lossy()), "{err}");
}
