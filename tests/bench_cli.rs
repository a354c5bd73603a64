//! `hra bench`: the training step and inference of each network print a JSON report with the
//! speed (the median of the timed blocks), every block, the phase split and the settings; bad
//! arguments exit 2 with one line naming the flag; `rollout CONFIG` times a run config end to
//! end.

use std::process::{Command, Output};

use serde_json::Value;

mod support;

fn hra(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hra"))
        .arg("bench")
        .args(args)
        .output()
        .expect("hra bench runs")
}

/// `hra bench ARGS` with `HRA_CPU_KERNELS` set to `kernels`.
fn hra_with_kernels_var(args: &[&str], kernels: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hra"))
        .arg("bench")
        .args(args)
        .env("HRA_CPU_KERNELS", kernels)
        .output()
        .expect("hra bench runs")
}

fn report(args: &[&str]) -> Value {
    let o = hra(args);
    assert!(o.status.success(), "{}", support::output_text(&o));
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

#[test]
fn train_step_reports_speed_blocks_and_phases() {
    let r = report(&[
        "train-step",
        "--net",
        "minigrid-cnn",
        "--size",
        "7",
        "--batch",
        "8",
        "--heads",
        "2",
        "--actions",
        "7",
        "--blocks",
        "3",
        "--block-secs",
        "0",
        "--json",
    ]);
    assert_eq!(
        (r["bench"].as_str(), r["batch"].as_u64()),
        (Some("train-step"), Some(8))
    );
    assert_eq!(r["device"], "cpu", "the device the step ran on");
    let blocks: Vec<f64> = r["samples_per_s_blocks"]
        .as_array()
        .expect("blocks")
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    assert_eq!(blocks.len(), 3);
    let mut sorted = blocks.clone();
    sorted.sort_by(f64::total_cmp);
    assert_eq!(
        r["samples_per_s"].as_f64(),
        Some(sorted[1]),
        "the median block"
    );
    let p = &r["phases_percent"];
    let sum: f64 = ["forward_loss", "backward", "clip", "adam"]
        .iter()
        .map(|k| p[k].as_f64().expect("phase"))
        .sum();
    assert!((sum - 100.0).abs() < 1e-6, "{p}");
    assert!(r["parameters"].as_u64().is_some_and(|n| n > 0));
}

#[test]
fn inference_of_each_pixel_network() {
    for net in ["impala", "apdac"] {
        let r = report(&[
            "infer",
            "--net",
            net,
            "--size",
            "16",
            "--batch",
            "2",
            "--blocks",
            "1",
            "--block-secs",
            "0",
            "--json",
        ]);
        assert_eq!(r["net"], net);
        assert!(r["samples_per_s"].as_f64().is_some_and(|s| s > 0.0));
        assert!(r["phases_percent"].is_null());
        assert_eq!(
            r["kernels"], "nhwc",
            "flex runs the NHWC kernels by default"
        );
    }
}

/// `--kernels` and HRA_CPU_KERNELS choose the CPU implementation, and the report says which ran.
#[test]
fn kernels_are_chosen_by_flag_or_environment() {
    let base: Vec<&str> =
        "train-step --net impala --size 12 --batch 2 --blocks 1 --block-secs 0 --json"
            .split(' ')
            .collect();
    let with_flag: Vec<&str> = base.iter().copied().chain(["--kernels", "burn"]).collect();
    assert_eq!(report(&with_flag)["kernels"], "burn");
    let o = hra_with_kernels_var(&base, "burn");
    assert!(o.status.success(), "{}", support::output_text(&o));
    let r: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(r["kernels"], "burn");
    // The flag overrides the environment.
    let flag_nhwc: Vec<&str> = base.iter().copied().chain(["--kernels", "nhwc"]).collect();
    let o = hra_with_kernels_var(&flag_nhwc, "burn");
    let r: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(r["kernels"], "nhwc");
    // A bad value in the environment stops the command with one line naming the variable.
    let o = hra_with_kernels_var(&base, "mkl");
    assert_eq!(o.status.code(), Some(2), "{}", support::output_text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("HRA_CPU_KERNELS=mkl"), "{err}");
    assert!(err.contains("nhwc") && err.contains("burn"), "{err}");
}

#[test]
fn bad_arguments_name_the_flag() {
    for (args, needle) in [
        (vec!["train-step", "--net", "resnet"], "--net resnet"),
        (vec!["train-step", "--batch", "0"], "--batch 0"),
        (vec!["infer", "--backend", "tpu"], "--backend tpu"),
        (vec!["infer", "--heads", "0"], "--heads 0"),
        (vec!["infer", "--kernels", "mkl"], "--kernels mkl"),
    ] {
        assert_input_error(&hra(&args), &format!("{args:?}"), needle);
    }
}

/// `o` exited 2 with one line on stderr that contains `needle`; `case` names it in failures.
fn assert_input_error(o: &Output, case: &str, needle: &str) {
    assert_eq!(
        o.status.code(),
        Some(2),
        "{case}: {}",
        support::output_text(o)
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{case}: {err}");
    assert!(err.contains(needle), "{case}: {err}");
}

/// `train-step --config FILE` trains with that run config's `ppo` coefficients, read as
/// `hra train` reads it: a good config runs and is named in the report, coefficients that make
/// the network diverge stop the bench, and a bad field exits 2 with one line naming it.
#[test]
fn train_step_takes_the_coefficients_of_a_config() {
    let good = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/minigrid-multiroom.json"
    );
    let step = |config: &str| {
        let args = "train-step --net minigrid-cnn --size 7 --batch 8 --heads 2 --actions 7 --blocks 1 --block-secs 0 --json --config";
        let args: Vec<&str> = args.split(' ').chain([config]).collect();
        hra(&args)
    };
    let o = step(good);
    assert!(o.status.success(), "{}", support::output_text(&o));
    let r: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(r["config"], good);
    assert!(r["samples_per_s"].as_f64().is_some_and(|s| s > 0.0));
    let defaults: Vec<&str> =
        "train-step --net minigrid-cnn --size 7 --batch 2 --blocks 1 --block-secs 0 --json"
            .split(' ')
            .collect();
    assert!(
        report(&defaults)["config"].is_null(),
        "no --config, no file"
    );

    let dir = support::scratch_dir("bench", "config");
    let with = |name: &str, edit: &dyn Fn(&mut Value)| {
        let mut v: Value =
            serde_json::from_str(&std::fs::read_to_string(good).expect("config")).expect("JSON");
        edit(&mut v);
        let path = dir.join(name);
        std::fs::write(&path, v.to_string()).expect("write config");
        path.display().to_string()
    };
    for (path, needle) in [
        (
            with("negative-clip.json", &|v| {
                v["ppo"]["clip_coef"] = (-1.0).into()
            }),
            "ppo.clip_coef",
        ),
        (
            with("unknown-field.json", &|v| v["ppo"]["clip"] = 0.2.into()),
            "ppo.clip",
        ),
        (
            with("diverging.json", &|v| {
                v["ppo"]["learning_rate"] = 1e30.into()
            }),
            "ppo.learning_rate",
        ),
    ] {
        assert_input_error(&step(&path), &path, needle);
    }
    let missing = dir.join("missing.json").display().to_string();
    assert_input_error(
        &step(&missing),
        &missing,
        &format!("--config {missing}: cannot read the run config ("),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `rollout CONFIG` runs the config as `hra train` builds it: one warm-up and `--updates` timed
/// updates, reported as the rollout's and the whole update's steps per second with the phase
/// split and the device; it writes nothing; too few updates in the config, `--updates 0` and a
/// bad `--set` exit 2 with one line.
#[test]
fn rollout_times_a_config_end_to_end() {
    let tiny = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/tiny/multiroom-ppo.json"
    );
    let dir = support::scratch_dir("bench", "rollout");
    let o = Command::new(env!("CARGO_BIN_EXE_hra"))
        .current_dir(&dir)
        .args([
            "bench",
            "rollout",
            tiny,
            "--set",
            "total_steps=320",
            "--updates",
            "2",
        ])
        .arg("--json")
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", support::output_text(&o));
    let r: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(r["bench"], "rollout");
    assert_eq!(r["env"], "MiniGrid-MultiRoom-N2-S4-v0");
    assert_eq!(
        (r["num_envs"].as_u64(), r["num_steps"].as_u64()),
        (Some(4), Some(16))
    );
    assert_eq!(
        (r["backend"].as_str(), r["device"].as_str()),
        (Some("flex"), Some("cpu"))
    );
    let (rollout, update) = (
        r["rollout_steps_per_s"].as_f64().expect("rollout"),
        r["update_steps_per_s"].as_f64().expect("update"),
    );
    assert!(rollout > update && update > 0.0, "{r}");
    assert!(r["warmup_update_s"].as_f64().expect("warm-up") > 0.0, "{r}");
    let percent: f64 = ["env", "inference", "advantage", "update"]
        .iter()
        .map(|k| r["phases_percent"][k].as_f64().expect("share"))
        .sum();
    assert!((percent - 100.0).abs() < 1e-6, "{r}");
    assert_eq!(
        std::fs::read_dir(&dir).expect("dir").count(),
        0,
        "nothing written"
    );
    for (args, needle) in [
        (vec!["rollout", tiny], "fewer than the 4 this bench makes"),
        (
            vec![
                "rollout",
                tiny,
                "--set",
                "total_steps=6400",
                "--updates",
                "0",
            ],
            "--updates 0",
        ),
        (
            vec!["rollout", tiny, "--set", "ppo.num_envs=0"],
            "ppo.num_envs",
        ),
    ] {
        assert_input_error(&hra(&args), &format!("{args:?}"), needle);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// On wgpu the report names the adapter the step ran on (lavapipe's `llvmpipe …` on CI).
#[cfg(feature = "wgpu")]
#[test]
fn inference_on_wgpu_names_its_device() {
    let runtime = support::scratch_dir("bench", "xdg");
    let o = Command::new(env!("CARGO_BIN_EXE_hra"))
        .env("XDG_RUNTIME_DIR", &runtime)
        .args([
            "bench",
            "infer",
            "--backend",
            "wgpu",
            "--net",
            "minigrid-cnn",
            "--size",
            "7",
        ])
        .args([
            "--actions",
            "7",
            "--batch",
            "2",
            "--blocks",
            "1",
            "--block-secs",
            "0",
            "--json",
        ])
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", support::output_text(&o));
    let r: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    let device = r["device"].as_str().unwrap_or_default();
    assert!(!device.is_empty() && device != "cpu", "{r}");
    assert_eq!(r["kernels"], "burn", "wgpu runs Burn's modules");
    let _ = std::fs::remove_dir_all(&runtime);
}
