//! Helpers shared by the root integration tests (each test binary uses some of them).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Output;

/// A fresh, empty directory `hra-TEST-test-PID-NAME` under the system's temp dir.
pub fn scratch_dir(test: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hra-{test}-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// A child's stdout and stderr, for assertion messages.
pub fn output_text(o: &Output) -> String {
    format!(
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A CSV's rows without the wall-clock columns (`sps` and the `*_s` timings): what the same seed
/// on the same CPU backend must reproduce.
pub fn deterministic_columns(csv: &str) -> Vec<String> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let keep: Vec<bool> = header
        .iter()
        .map(|c| *c != "sps" && !c.ends_with("_s"))
        .collect();
    lines
        .map(|l| {
            l.split(',')
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(v, _)| v)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

/// Whether procgen's assets are imported (`hra env assets procgen`); CI imports them first, so
/// there their absence fails the test instead of skipping it.
pub fn procgen_assets_or_skip(test: &str) -> bool {
    match hra_envs::procgen::assets::ProcgenAssets::shared() {
        Ok(_) => true,
        Err(e) => {
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "{test}: CI must import procgen's assets first (`just procgen-assets`): {e}"
            );
            eprintln!("{test} skipped: {e}");
            false
        }
    }
}

/// The trainer a run config file trains, as `hra train` assembles it from the file's sections
/// (`seed`, `total_steps`, `ppo`, `advantage`, `net`, `log.episode_window`): what a library
/// default (`TrainerConfig::default`, `hra_apdac::apdac_defaults`) is held equal to.
pub fn trainer_config_of(path: &Path) -> hra_ppo::TrainerConfig {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let cfg: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let section = |name: &str| cfg[name].clone();
    hra_ppo::TrainerConfig {
        seed: cfg["seed"].as_u64().expect("seed"),
        total_steps: cfg["total_steps"].as_u64().expect("total_steps"),
        ppo: serde_json::from_value(section("ppo")).expect("ppo section"),
        advantage: serde_json::from_value(section("advantage")).expect("advantage section"),
        net: serde_json::from_value(section("net")).expect("net section"),
        episode_window: cfg["log"]["episode_window"].as_u64().expect("window") as usize,
    }
}

/// `path` (an `HRACKPT2` checkpoint) rewritten as hra wrote checkpoints before they carried the
/// run's fingerprint: magic `HRACKPT1`, no fingerprint part, the CRC over the rest.
pub fn strip_fingerprint(path: &Path) {
    let bytes = std::fs::read(path).expect("checkpoint");
    assert_eq!(&bytes[..8], b"HRACKPT2");
    let len = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes")) as usize;
    let mut v1 = b"HRACKPT1".to_vec();
    v1.extend_from_slice(&bytes[16 + len..bytes.len() - 4]);
    let crc = crc32fast::hash(&v1);
    v1.extend_from_slice(&crc.to_le_bytes());
    std::fs::write(path, v1).expect("write");
}

/// A small IMPALA net (channels 4-4-4, hidden 16, observations scaled by 1/255): the net whose
/// observations have one row per transition, so a GPU takes its device paths, at a size the
/// tests train in seconds.
pub fn tiny_impala_net() -> hra_nets::NetConfig {
    hra_nets::NetConfig {
        arch: hra_nets::Arch::Impala,
        channels: vec![4, 4, 4],
        hidden: 16,
        obs_scale: 1.0 / 255.0,
        ..hra_nets::NetConfig::default()
    }
}
