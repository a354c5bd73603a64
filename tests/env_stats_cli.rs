//! `hra env stats` end to end: the JSON keys of the issue, determinism by seed, the Crafter score
//! recomputed from the printed rates, non-Crafter ids, and bad input rejected with exit code 2.

use std::process::Command;

use serde_json::Value;

fn hra(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hra"))
        .args(args)
        .output()
        .expect("the hra binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn stats_json(args: &[&str]) -> Value {
    let mut all = vec!["env", "stats"];
    all.extend_from_slice(args);
    all.push("--json");
    let (code, stdout, stderr) = hra(&all);
    assert_eq!(code, 0, "stderr: {stderr}");
    serde_json::from_str(&stdout).expect("--json prints JSON")
}

#[test]
fn crafter_json_has_the_issue_keys_and_a_consistent_score() {
    let v = stats_json(&[
        "Crafter-v1",
        "--episodes",
        "40",
        "--policy",
        "random",
        "--seed",
        "3",
    ]);
    assert_eq!(v["episodes"], 40);
    let rates = v["success_rates_percent"]
        .as_object()
        .expect("rates by name");
    assert_eq!(rates.len(), 22);
    for name in [
        "collect_wood",
        "place_table",
        "wake_up",
        "collect_diamond",
        "eat_plant",
    ] {
        let r = rates[name].as_f64().expect("a number");
        assert!((0.0..=100.0).contains(&r), "{name}: {r}");
        // 40 episodes: every rate is a multiple of 2.5 %.
        assert!((r / 2.5 - (r / 2.5).round()).abs() < 1e-9, "{name}: {r}");
    }
    let mean_ln = rates
        .values()
        .map(|r| (1.0 + r.as_f64().expect("number")).ln())
        .sum::<f64>()
        / 22.0;
    let score = v["crafter_score_percent"].as_f64().expect("score");
    assert!(
        (score - (mean_ln.exp() - 1.0)).abs() < 1e-9,
        "score {score}"
    );
    assert!(v["mean_return"].as_f64().is_some());
    let len = &v["episode_length"];
    for key in ["mean", "median", "p20", "p50", "p90", "frac_below_100"] {
        assert!(len[key].as_f64().is_some(), "episode_length.{key}");
    }
    let (p20, p50, p90) = (
        len["p20"].as_f64(),
        len["p50"].as_f64(),
        len["p90"].as_f64(),
    );
    assert!(p20 <= p50 && p50 <= p90);
    assert_eq!(len["median"], len["p50"]);
    let frac = len["frac_below_100"].as_f64().expect("fraction");
    assert!((0.0..=1.0).contains(&frac));
}

#[test]
fn same_seed_same_report_different_seed_different_report() {
    let a = stats_json(&["CrafterNoReward-v1", "--episodes", "12", "--seed", "5"]);
    let b = stats_json(&["CrafterNoReward-v1", "--episodes", "12", "--seed", "5"]);
    let c = stats_json(&["CrafterNoReward-v1", "--episodes", "12", "--seed", "6"]);
    assert_eq!(a, b);
    assert_ne!(a["episode_length"], c["episode_length"]);
    // No reward under CrafterNoReward-v1.
    assert_eq!(a["mean_return"].as_f64(), Some(0.0));
}

#[test]
fn text_report_names_the_score_and_lengths() {
    let (code, stdout, stderr) = hra(&["env", "stats", "Crafter-v1", "--episodes", "5"]);
    assert_eq!(code, 0, "stderr: {stderr}");
    for needle in [
        "crafter score:",
        "collect_wood",
        "episode length: mean",
        "p90=",
        "shorter than 100 steps",
    ] {
        assert!(stdout.contains(needle), "missing {needle:?} in:\n{stdout}");
    }
}

#[test]
fn any_registered_id_works_without_achievements() {
    let (code, stdout, _) = hra(&["env", "stats", "NoSuchEnv-v0", "--episodes", "1"]);
    assert_eq!(code, 2);
    assert!(stdout.is_empty());
    // Take a registered non-Crafter id from the error message's list.
    let (_, _, stderr) = hra(&["env", "stats", "NoSuchEnv-v0", "--episodes", "1"]);
    assert!(stderr.contains("registered ids"), "{stderr}");
    let ids: Vec<String> = stderr
        .rsplit("registered ids: ")
        .next()
        .expect("an id list")
        .trim()
        .split(", ")
        .map(str::to_string)
        .collect();
    let Some(other) = ids.iter().find(|id| !id.starts_with("Crafter")) else {
        return; // only Crafter registered in this build
    };
    let v = stats_json(&[other, "--episodes", "3"]);
    assert!(
        v["success_rates_percent"]
            .as_object()
            .expect("object")
            .is_empty()
    );
    assert!(v["crafter_score_percent"].is_null());
    assert_eq!(v["episodes"], 3);
}

#[test]
fn bad_input_exits_2_with_a_message_naming_the_field() {
    for (args, needle) in [
        (
            vec!["env", "stats", "Crafter-v1", "--episodes", "0"],
            "--episodes",
        ),
        (
            vec!["env", "stats", "Crafter-v1", "--policy", "ppo"],
            "--policy",
        ),
        (
            vec!["env", "stats", "Crafter-v2", "--episodes", "1"],
            "ENV_ID",
        ),
    ] {
        let (code, _, stderr) = hra(&args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "one-line error: {stderr}");
    }
}
