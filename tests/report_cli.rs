//! `hra report` against rliable 1.2.0 (tests/data/report/rliable-cases.json): for every recorded
//! case, every point estimate to 1e-9, every performance-profile fraction to 1e-12, and every
//! interval end within Monte-Carlo noise of rliable's (our resamples come from another random
//! stream, so the ends can only agree statistically). Bad input exits 2 with one line.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod support;

use serde_json::Value;

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/report/rliable-cases.json"
);

fn hra() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hra"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn scratch(name: &str) -> PathBuf {
    support::scratch_dir("report", name)
}

fn report(file: &Path, extra: &[&str]) -> Output {
    let mut c = hra();
    c.arg("report").arg("--scores").arg(file).args(extra);
    c.output().expect("hra report runs")
}

fn f(v: &Value) -> f64 {
    v.as_f64().expect("a number")
}

fn pair(v: &Value) -> [f64; 2] {
    [f(&v[0]), f(&v[1])]
}

/// Tolerance of a continuous aggregate's interval end (mean, median, IQM, optimality gap).
///
/// The Monte-Carlo standard error of a 2.5 % quantile estimated from `B` resamples is
/// `sqrt(p(1 − p)/B) / f(q)`; for a roughly normal bootstrap distribution with standard deviation
/// `σ ≈ (hi − lo)/3.92` that is `≈ 0.0122 σ` at `B = 50 000`. Ours and rliable's are independent
/// estimates, so their difference has standard error `√2 · 0.0122 σ ≈ 0.0044 (hi − lo)`; four of
/// those is `≈ 0.018 (hi − lo)`, rounded up to `0.02 (hi − lo)`. Measured: at most 6e-4
/// absolute over all cases (about 0.005 (hi − lo)).
fn aggregate_tolerance(expected: [f64; 2]) -> f64 {
    0.02 * (expected[1] - expected[0]) + 1e-9
}

/// Tolerance of an interval end of a lumpy statistic (probability of improvement, performance
/// profile fractions): those take values on a grid — `1/(runs · tasks)` for a profile,
/// `1/(2 · tasks · n_x · n_y)` for a probability of improvement (Mann-Whitney counts ties as 1/2):
/// 1/50 for the 10 × 5 profiles, 1/1000 for the 10 × 5 pairs, 1/54 for the 3 × 3 pair — and where
/// the 2.5 % or 97.5 % point lies near a grid value's cumulative probability, independent
/// resamplings land on neighbouring grid values. So: one grid step, plus 0.01 for Monte-Carlo
/// noise and the small offset from rliable measured on the 10 × 5 pairs (up to 0.008, several
/// grid steps; docs/report.md). Measured maxima: 0.02 (one profile step), 0.0185 (one 3 × 3
/// pair step).
fn lumpy_tolerance(grid_step: f64) -> f64 {
    grid_step + 0.01
}

fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, rliable {want} (|Δ| = {}, tolerance {tol})",
        (got - want).abs()
    );
}

#[test]
fn every_case_matches_rliable() {
    let fixture: Value =
        serde_json::from_str(&std::fs::read_to_string(FIXTURE).expect("fixture")).unwrap();
    let cases = fixture["cases"].as_array().expect("cases");
    assert!(!cases.is_empty());
    let dir = scratch("cases");
    for (i, case) in cases.iter().enumerate() {
        let input = dir.join(format!("case{i}.json"));
        std::fs::write(&input, case["input"].to_string()).unwrap();
        let reps = case["input"]["reps"].as_u64().expect("reps").to_string();
        let o = report(&input, &["--reps", &reps, "--json"]);
        assert!(o.status.success(), "case {i}: {}", support::output_text(&o));
        let got: Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
        let want = &case["expected"];
        let tasks = case["input"]["tasks"].as_array().expect("tasks").len();

        let algos = want["aggregates"].as_object().unwrap();
        for (algo, stats) in algos {
            for (stat, e) in stats.as_object().unwrap() {
                let g = &got["aggregates"][algo][stat];
                let what = format!("case {i} {algo} {stat}");
                close(&what, f(&g["point"]), f(&e["point"]), 1e-9);
                let (gc, ec) = (pair(&g["ci95"]), pair(&e["ci95"]));
                let tol = aggregate_tolerance(ec);
                close(&format!("{what} ci95 low"), gc[0], ec[0], tol);
                close(&format!("{what} ci95 high"), gc[1], ec[1], tol);
            }
        }
        let poi = want["probability_of_improvement"].as_object().unwrap();
        assert_eq!(poi.len(), algos.len() * (algos.len() - 1));
        for (key, e) in poi {
            let g = &got["probability_of_improvement"][key];
            let what = format!("case {i} P({key})");
            close(&what, f(&g["point"]), f(&e["point"]), 1e-9);
            let (gc, ec) = (pair(&g["ci95"]), pair(&e["ci95"]));
            let runs = |algo: &str| {
                case["input"]["scores"][algo]
                    .as_array()
                    .expect("runs")
                    .len()
            };
            let (x, y) = key.split_once('>').expect("a>b");
            let step = 1.0 / (2 * tasks * runs(x) * runs(y)) as f64;
            close(&format!("{what} low"), gc[0], ec[0], lumpy_tolerance(step));
            close(&format!("{what} high"), gc[1], ec[1], lumpy_tolerance(step));
        }
        for (algo, e) in want["performance_profiles"].as_object().unwrap() {
            let g = &got["performance_profiles"][algo];
            let runs = case["input"]["scores"][algo.as_str()]
                .as_array()
                .expect("runs")
                .len();
            let profile_step = 1.0 / (runs * tasks) as f64;
            let taus = e["taus"].as_array().unwrap();
            assert_eq!(g["taus"].as_array().unwrap().len(), taus.len());
            for (j, tau) in taus.iter().enumerate() {
                let what = format!("case {i} {algo} profile at τ = {tau}");
                assert_eq!(f(&g["taus"][j]), f(tau), "{what}: the same τ, bit for bit");
                close(&what, f(&g["fraction"][j]), f(&e["fraction"][j]), 1e-12);
                for end in ["ci95_low", "ci95_high"] {
                    close(
                        &format!("{what} {end}"),
                        f(&g[end][j]),
                        f(&e[end][j]),
                        lumpy_tolerance(profile_step),
                    );
                }
            }
        }
    }
}

#[test]
fn same_seed_same_output_and_a_table_without_json() {
    let dir = scratch("seed");
    let input = dir.join("in.json");
    std::fs::write(
        &input,
        r#"{"tasks": ["a", "b"], "scores": {"x": [[0.1, 0.5], [0.3, 0.9], [0.2, 0.4]], "y": [[0.6, 0.2], [0.8, 1.2], [0.5, 0.3]]}}"#,
    )
    .unwrap();
    let run = |seed: &str| {
        let o = report(&input, &["--reps", "500", "--seed", seed, "--json"]);
        assert!(o.status.success(), "{}", support::output_text(&o));
        o.stdout
    };
    assert_eq!(run("4"), run("4"));
    assert_ne!(run("4"), run("5"));
    let o = report(&input, &["--reps", "200"]);
    assert!(o.status.success(), "{}", support::output_text(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in ["IQM", "optimality gap", "x > y", "performance profile"] {
        assert!(text.contains(needle), "{needle} missing:\n{text}");
    }
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let dir = scratch("bad");
    let cases: &[(&str, Option<&str>, &[&str], &str)] = &[
        ("missing", None, &[], "cannot read"),
        ("notjson", Some("{tasks"), &[], "not valid input"),
        (
            "ragged",
            Some(r#"{"tasks": ["a", "b"], "scores": {"x": [[1, 2], [3]]}}"#),
            &[],
            "scores.x[1]: 1 scores but tasks lists 2",
        ),
        (
            "tasks",
            Some(r#"{"tasks": ["a", "b", "c"], "scores": {"x": [[1, 2]]}}"#),
            &[],
            "scores.x[0]: 2 scores but tasks lists 3",
        ),
        (
            "reps0",
            Some(r#"{"tasks": ["a"], "scores": {"x": [[1]]}, "reps": 0}"#),
            &[],
            "reps = 0",
        ),
        (
            "flagreps0",
            Some(r#"{"tasks": ["a"], "scores": {"x": [[1]]}}"#),
            &["--reps", "0"],
            "--reps 0",
        ),
        (
            "nan",
            Some(r#"{"tasks": ["a"], "scores": {"x": [[NaN]]}}"#),
            &[],
            "NaN is not a finite score",
        ),
        (
            "huge",
            Some(r#"{"tasks": ["a"], "scores": {"x": [[1e999]]}}"#),
            &[],
            "not a finite score",
        ),
        (
            "duplicate-algorithm",
            Some(r#"{"tasks": ["a"], "scores": {"x": [[1]], "y": [[2]], "x": [[3]]}}"#),
            &[],
            "scores has the algorithm \"x\" twice",
        ),
        (
            "duplicate-field",
            Some(r#"{"tasks": ["a"], "scores": {"x": [[1]]}, "tasks": ["b"]}"#),
            &[],
            "the field \"tasks\" appears twice",
        ),
        (
            "overflowing-aggregates",
            Some(r#"{"tasks": ["a", "b"], "scores": {"x": [[1e308, 1e308], [1e308, 1e308]]}}"#),
            &[],
            "scores.x[0][0] = 1e308: beyond ±",
        ),
        (
            "string",
            Some(r#"{"tasks": ["a"], "scores": {"x": [["0.5"]]}}"#),
            &[],
            "scores.x[0][0]",
        ),
    ];
    for (name, content, extra, needle) in cases {
        let path = dir.join(format!("{name}.json"));
        if let Some(c) = content {
            std::fs::write(&path, c).unwrap();
        }
        let mut args = extra.to_vec();
        args.push("--json");
        let o = report(&path, &args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{name}: {}",
            support::output_text(&o)
        );
        assert!(o.stdout.is_empty(), "{name}: nothing on stdout");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: one line: {err}");
        assert!(err.contains(needle), "{name}: {needle:?} not in {err}");
    }
}
