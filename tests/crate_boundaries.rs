//! The crate boundaries of docs/ARCHITECTURE.md, checked with `cargo tree`:
//! hra-core has no dependency at all; hra-core and hra-envs never see a Burn crate.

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

#[test]
fn hra_core_has_no_dependencies() {
    let deps = normal_dependencies("hra-core");
    assert_eq!(
        deps,
        vec!["hra-core".to_string()],
        "hra-core must stay std-only"
    );
}

#[test]
fn envs_know_nothing_of_burn() {
    for package in ["hra-core", "hra-envs"] {
        let burn: Vec<String> = normal_dependencies(package)
            .into_iter()
            .filter(|d| d.starts_with("burn"))
            .collect();
        assert!(burn.is_empty(), "{package} depends on {burn:?}");
    }
}
