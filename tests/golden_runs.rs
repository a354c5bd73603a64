//! Golden tiny runs: the same commands give the same run directories as the commit they were
//! recorded at (issue 25's redesign had to keep every output byte). Six runs — single-γ PPO,
//! HRA-Hyp on an IMPALA trunk, APDAC, Crafter, Procgen (hra's art and, with the user's asset
//! import, procgen's) and a run resumed with a new `total_steps` — then `hra eval --json` and
//! `hra report` over them. Compared: `config.json` byte for byte, `metrics.csv` and `eval.csv`
//! but for the wall-clock columns, `summary.json` but for `sps`, `time_s` and `wall_s`, and the two
//! commands' stdout.
//!
//! Floats of a network depend on the CPU's SIMD width (gemm picks AVX-512 kernels at run time,
//! and a 16-lane sum rounds differently from an 8-lane one), so outputs are compared exactly on
//! the CPU class they were recorded on (`tests/data/golden/RECORDED_ON`) and to 1e-3 relative
//! elsewhere. Re-record (only when an output is meant to change, saying why in the commit):
//! `HRA_RECORD_GOLDEN=1 cargo test --test golden_runs`.

use std::path::{Path, PathBuf};
use std::process::Command;

mod support;
use support::{deterministic_columns, output_text, procgen_assets_or_skip, scratch_dir};

/// One golden run: the config, `--set` overrides, and the `--set` of a resume that extends it.
struct Case {
    name: &'static str,
    config: &'static str,
    set: &'static [&'static str],
    resume_set: Option<&'static str>,
    needs_procgen_assets: bool,
}

const CASES: &[Case] = &[
    Case {
        name: "ppo",
        config: "configs/tiny/multiroom-ppo.json",
        set: &[],
        resume_set: None,
        needs_procgen_assets: false,
    },
    Case {
        name: "hra-hyp",
        config: "configs/tiny/multiroom-hra-hyp-impala.json",
        set: &[],
        resume_set: None,
        needs_procgen_assets: false,
    },
    Case {
        name: "apdac",
        config: "configs/tiny/multiroom-apdac.json",
        set: &[],
        resume_set: None,
        needs_procgen_assets: false,
    },
    Case {
        name: "crafter",
        config: "configs/tiny/crafter.json",
        set: &[],
        resume_set: None,
        needs_procgen_assets: false,
    },
    Case {
        name: "procgen",
        config: "configs/tiny/procgen-maze.json",
        set: &[],
        resume_set: None,
        needs_procgen_assets: false,
    },
    Case {
        name: "procgen-art",
        config: "configs/tiny/procgen-maze.json",
        set: &["env.art=procgen"],
        resume_set: None,
        needs_procgen_assets: true,
    },
    Case {
        name: "resumed",
        config: "configs/tiny/multiroom-hra-avg.json",
        set: &["total_steps=128"],
        resume_set: Some("total_steps=256"),
        needs_procgen_assets: false,
    },
];

const GOLDEN: &str = "tests/data/golden";

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `hra` run in `cwd`, so the paths it prints are the run directories' bare names.
fn hra(cwd: &Path, args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_hra"))
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("run hra");
    assert!(out.status.success(), "hra {args:?}:\n{}", output_text(&out));
    String::from_utf8(out.stdout).expect("utf-8 stdout")
}

/// The SIMD class that decides a network's rounding on this CPU.
fn cpu_class() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return "x86-64-v4";
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return "x86-64-v3";
        }
    }
    "other"
}

/// summary.json without its wall-clock fields, pretty-printed.
fn summary_without_timing(text: &str) -> String {
    let mut v: serde_json::Value = serde_json::from_str(text).expect("summary.json is JSON");
    let map = v.as_object_mut().expect("summary.json is an object");
    for key in ["sps", "time_s", "wall_s"] {
        map.remove(key);
    }
    serde_json::to_string_pretty(&v).expect("serialise") + "\n"
}

/// The outputs of one case, as (file name, text) in a fixed order.
fn outputs(dir: &Path) -> Vec<(&'static str, String)> {
    let read = |f: &str| {
        std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
    };
    let csv = |f: &str| deterministic_columns(&read(f)).join("\n") + "\n";
    vec![
        ("config.json", read("config.json")),
        (
            "summary.json",
            summary_without_timing(&read("summary.json")),
        ),
        ("metrics.csv", csv("metrics.csv")),
        ("eval.csv", csv("eval.csv")),
    ]
}

/// Equal, or on another CPU class equal but for numbers within 1e-3 relative.
fn same(golden: &str, now: &str, exact: bool) -> bool {
    if exact || golden == now {
        return golden == now;
    }
    let tokens = |s: &str| -> Vec<String> {
        s.split(|c: char| c == ',' || c == '\n' || c.is_whitespace() || "[]{}:".contains(c))
            .filter(|t| !t.is_empty())
            .map(str::to_owned)
            .collect()
    };
    let (a, b) = (tokens(golden), tokens(now));
    a.len() == b.len()
        && a.iter().zip(&b).all(|(x, y)| {
            x == y
                || match (
                    x.trim_end_matches(',').parse::<f64>(),
                    y.trim_end_matches(',').parse::<f64>(),
                ) {
                    (Ok(p), Ok(q)) => (p - q).abs() <= 1e-3 * p.abs().max(q.abs()).max(1e-3),
                    _ => false,
                }
        })
}

#[test]
fn tiny_runs_reproduce_their_recorded_outputs() {
    let record = std::env::var_os("HRA_RECORD_GOLDEN").is_some();
    let golden = repo().join(GOLDEN);
    let recorded_on = std::fs::read_to_string(golden.join("RECORDED_ON"))
        .map(|s| s.trim().to_owned())
        .unwrap_or_default();
    let exact = record || recorded_on == cpu_class();
    if !exact {
        eprintln!(
            "golden runs were recorded on {recorded_on}, this CPU is {}: numbers compared to 1e-3",
            cpu_class()
        );
    }
    let assets = procgen_assets_or_skip("golden case procgen-art");

    let work = scratch_dir("golden", "runs");
    let mut produced: Vec<(String, String)> = Vec::new();
    for case in CASES {
        if case.needs_procgen_assets && !assets {
            continue;
        }
        let config = repo().join(case.config);
        let mut args = vec!["train", config.to_str().unwrap(), "--out", case.name];
        for s in case.set {
            args.extend(["--set", s]);
        }
        hra(&work, &args);
        if let Some(s) = case.resume_set {
            hra(&work, &["train", "--resume", case.name, "--set", s]);
        }
        for (file, text) in outputs(&work.join(case.name)) {
            produced.push((format!("{}/{file}", case.name), text));
        }
    }
    let eval = hra(&work, &["eval", "ppo", "--json", "--episodes", "4"]);
    produced.push(("eval-ppo.json".into(), eval));
    // The four runs on MultiRoom (a report needs every label on every task).
    let report = hra(&work, &["report", "ppo", "hra-hyp", "apdac", "resumed"]);
    produced.push(("report.txt".into(), report));

    if record {
        for (path, text) in &produced {
            let file = golden.join(path);
            std::fs::create_dir_all(file.parent().unwrap()).unwrap();
            std::fs::write(&file, text).unwrap();
        }
        std::fs::write(golden.join("RECORDED_ON"), format!("{}\n", cpu_class())).unwrap();
        eprintln!(
            "recorded {} golden files in {}",
            produced.len(),
            golden.display()
        );
    } else {
        let mut differ = Vec::new();
        for (path, text) in &produced {
            let want = std::fs::read_to_string(golden.join(path)).unwrap_or_else(|e| {
                panic!("{GOLDEN}/{path}: {e} (record with HRA_RECORD_GOLDEN=1)")
            });
            if !same(&want, text, exact) {
                differ.push(format!("{path}:\n--- golden\n{want}\n--- now\n{text}"));
            }
        }
        assert!(differ.is_empty(), "outputs changed:\n{}", differ.join("\n"));
    }
    let _ = std::fs::remove_dir_all(&work);
}
