//! tools/gpu/check.sh, the one-command GPU check (issue 26, item 5), run here without a GPU: its
//! `--quick` sizes against this build's binary on wgpu (lavapipe on CI) write one JSON report with
//! the device, the equality check with flex, the training step's and the rollout's figures, and
//! the steps it skipped and why; bad usage is one line and exit 2; the equality verdict of
//! tools/gpu/check_results.py follows tests/train_cli.rs' tolerances.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

mod support;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn check_sh(args: &[&str]) -> Output {
    Command::new("bash")
        .arg(root().join("tools/gpu/check.sh"))
        .args(args)
        .output()
        .expect("bash runs")
}

/// A positive, finite number at `path` (JSON pointer) of the report, or the assertion says where.
#[cfg(feature = "wgpu")]
fn positive(report: &Value, path: &str) -> f64 {
    let v = report.pointer(path).and_then(Value::as_f64);
    assert!(
        v.is_some_and(|v| v.is_finite() && v > 0.0),
        "{path}: {v:?} in {report:#}"
    );
    v.unwrap_or_default()
}

/// The step named `name` of the report's `steps`.
#[cfg(feature = "wgpu")]
fn step<'a>(report: &'a Value, name: &str) -> &'a Value {
    report["steps"]
        .as_array()
        .and_then(|s| s.iter().find(|s| s["step"] == name))
        .unwrap_or_else(|| panic!("no step {name} in {report:#}"))
}

/// `check.sh --quick --hra THIS_BUILD` on lavapipe: passes, and its report holds the device, the
/// wgpu equality checks (passed, within 5e-4), positive train-step and rollout figures, and the
/// skips this machine calls for (no nvidia-smi driver view needed; PyTorch's peer on CUDA is
/// skipped without torch or without a CUDA device; cuda skipped when not compiled in or unusable).
/// About 25 s on 2 cores.
#[cfg(feature = "wgpu")]
#[test]
fn quick_check_on_lavapipe_writes_every_figure() {
    let dir = support::scratch_dir("gpu-check", "quick");
    let runtime = support::scratch_dir("gpu-check", "xdg");
    let out = dir.join("gpu-check.json");
    let o = Command::new("bash")
        .arg(root().join("tools/gpu/check.sh"))
        .args(["--quick", "--hra", env!("CARGO_BIN_EXE_hra"), "--out"])
        .arg(&out)
        .env("XDG_RUNTIME_DIR", &runtime) // Mesa complains on stderr without one (burn.md §7)
        .output()
        .expect("bash runs");
    assert_eq!(o.status.code(), Some(0), "{}", support::output_text(&o));
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("the report")).expect("JSON");
    assert!(dir.join("gpu-check.log").is_file(), "the log beside it");
    assert_eq!(report["mode"], "quick");
    assert_eq!(report["passed"], true, "{report:#}");
    let wgpu = report["devices"]["backends"]
        .as_array()
        .and_then(|b| b.iter().find(|b| b["backend"] == "wgpu"))
        .unwrap_or_else(|| panic!("no wgpu in the devices: {report:#}"));
    assert_eq!(wgpu["usable"], true, "{report:#}");
    for check in ["tiny", "rollout-config"] {
        let verdict = &report["equality"]["wgpu"][check];
        assert_eq!(verdict["passed"], true, "{check}: {report:#}");
        let worst = verdict["worst_relative_difference"].as_f64();
        assert!(worst.is_some_and(|w| w <= 5e-4), "{check}: {verdict}");
    }
    positive(&report, "/train_step/wgpu/64/samples_per_s");
    positive(&report, "/rollout/wgpu/rollout_steps_per_s");
    positive(&report, "/rollout/wgpu/update_steps_per_s");
    let device = report["rollout"]["wgpu"]["device"].as_str();
    assert!(device.is_some_and(|d| !d.is_empty()), "{report:#}");
    let peer = step(&report, "torch-cuda");
    assert_eq!(peer["status"], "skipped", "{peer}");
    assert!(
        peer["reason"]
            .as_str()
            .unwrap_or_default()
            .contains("torch")
    );
    assert_eq!(step(&report, "backend-cuda")["status"], "skipped");
    for d in [&dir, &runtime] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// An unknown flag, a missing bundle, a flag without its value: one line on stderr naming it,
/// exit 2, nothing on stdout.
#[test]
fn bad_usage_is_one_line_and_exit_2() {
    let missing = std::env::temp_dir().join(format!("hra-no-bundle-{}", std::process::id()));
    let missing = missing.to_str().expect("a UTF-8 temp dir");
    for (args, needle) in [
        (vec!["--frob"], "unknown argument --frob"),
        (vec!["--bundle", missing], "just gpu-bundle"),
        (vec!["--out"], "--out needs a value"),
        (vec!["--hra", "/nonexistent/hra"], "--hra /nonexistent/hra"),
    ] {
        let o = check_sh(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            support::output_text(&o)
        );
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(
            o.stdout.is_empty(),
            "{args:?}: {}",
            support::output_text(&o)
        );
    }
}

/// Writes a run directory's metrics.csv with `rows` (the header first).
fn run_dir(parent: &Path, name: &str, rows: &[&str]) -> PathBuf {
    let dir = parent.join(name);
    std::fs::create_dir_all(&dir).expect("run dir");
    std::fs::write(dir.join("metrics.csv"), rows.join("\n") + "\n").expect("metrics.csv");
    dir
}

/// check_results.py's verdict on flex's and a GPU's metrics.csv: exit status and JSON.
fn verdict(flex: &Path, gpu: &Path, rows: usize) -> (Option<i32>, Value) {
    let o = Command::new("python3")
        .arg(root().join("tools/gpu/check_results.py"))
        .arg("equal")
        .args([flex, gpu])
        .arg(rows.to_string())
        .output()
        .expect("python3 runs");
    let v = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|_| panic!("{}", support::output_text(&o)));
    (o.status.code(), v)
}

/// The equality check: timings and the cells flex left empty are ignored, the losses may differ
/// by 5e-4 × (1 + |flex|), the counters and clip_fraction not at all, and a missing row fails.
#[test]
fn equality_verdict_follows_the_tolerances() {
    let dir = support::scratch_dir("gpu-check", "equal");
    let header =
        "update,global_step,sps,episodes,episode_return,policy_loss,clip_fraction,update_s";
    let flex = run_dir(&dir, "flex", &[header, "1,16,80,0,,0.5,0.25,0.1"]);
    let close = run_dir(&dir, "close", &[header, "1,16,2,0,3.0,0.5007,0.25,9.0"]);
    let (code, v) = verdict(&flex, &close, 1);
    assert_eq!(code, Some(0), "{v}");
    let worst = v["worst_relative_difference"].as_f64().unwrap_or(f64::NAN);
    assert!((worst - 0.0007 / 1.5).abs() < 1e-9, "{v}");
    assert_eq!(v["worst_at"], "update 1: policy_loss");
    for (name, row, what) in [
        ("far", "1,16,80,0,,0.5008,0.25,0.1", "policy_loss"),
        ("clip", "1,16,80,0,,0.5,0.2500001,0.1", "clip_fraction"),
        ("episodes", "1,16,80,1,,0.5,0.25,0.1", "episodes"),
        ("nan", "1,16,80,0,,nan,0.25,0.1", "policy_loss"),
    ] {
        let gpu = run_dir(&dir, name, &[header, row]);
        let (code, v) = verdict(&flex, &gpu, 1);
        assert_eq!(code, Some(1), "{name}: {v}");
        assert_eq!(v["passed"], false, "{name}: {v}");
        assert!(
            v["mismatches"][0]
                .as_str()
                .unwrap_or_default()
                .contains(what),
            "{name}: {v}"
        );
    }
    let (code, v) = verdict(&flex, &close, 2);
    assert_eq!(code, Some(1), "a missing row: {v}");
    let _ = std::fs::remove_dir_all(&dir);
}
