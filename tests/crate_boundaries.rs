//! The crate boundaries of docs/ARCHITECTURE.md, checked with `cargo tree`:
//! hra-core and hra-stats have no dependency at all; hra-core, hra-stats and hra-envs never see a
//! Burn crate; hra-envs does not need the advantage math (hra-core).

use std::process::Command;

fn normal_dependencies(package: &str) -> Vec<String> {
    let out = Command::new(env!("CARGO"))
        .args([
            "tree",
            "--offline",
            "-e",
            "normal",
            "--prefix",
            "none",
            "-p",
            package,
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo tree -p {package}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().next().unwrap_or_default().to_string())
        .collect()
}

/// Asserts that `package` depends on nothing (std only).
fn assert_std_only(package: &str) {
    let deps = normal_dependencies(package);
    assert_eq!(
        deps,
        vec![package.to_string()],
        "{package} must stay std-only"
    );
}

#[test]
fn hra_core_has_no_dependencies() {
    assert_std_only("hra-core");
}

#[test]
fn hra_stats_has_no_dependencies() {
    assert_std_only("hra-stats");
}

#[test]
fn envs_know_nothing_of_burn() {
    for package in ["hra-core", "hra-stats", "hra-envs"] {
        let burn: Vec<String> = normal_dependencies(package)
            .into_iter()
            .filter(|d| d.starts_with("burn"))
            .collect();
        assert!(burn.is_empty(), "{package} depends on {burn:?}");
    }
}

#[test]
fn envs_do_not_need_the_advantage_math() {
    let deps = normal_dependencies("hra-envs");
    assert!(
        !deps.iter().any(|d| d == "hra-core"),
        "hra-envs depends on hra-core: {deps:?}"
    );
}
