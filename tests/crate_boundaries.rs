//! The crate boundaries of docs/ARCHITECTURE.md, checked with `cargo tree` and `cargo metadata`:
//! hra-core (unless its optional `serde` feature is on) and hra-stats have no dependency at all;
//! hra-core, hra-stats and hra-envs never see a Burn crate; hra-envs does not need the advantage
//! math (hra-core).

use std::process::Command;

/// The standard output of `cargo ARGS` run in the workspace, which must succeed.
fn cargo(args: &[&str]) -> Vec<u8> {
    let out = Command::new(env!("CARGO"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// The normal dependencies of `package` (itself first) with `features` of it turned on.
fn normal_dependencies(package: &str, features: &[&str]) -> Vec<String> {
    let mut args = vec![
        "tree",
        "--offline",
        "-e",
        "normal",
        "--prefix",
        "none",
        "-p",
        package,
    ];
    for feature in features {
        args.extend(["--features", feature]);
    }
    String::from_utf8_lossy(&cargo(&args))
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().next().unwrap_or_default().to_string())
        .collect()
}

/// Asserts that `package` with its default features depends on nothing (std only).
fn assert_std_only(package: &str) {
    let deps = normal_dependencies(package, &[]);
    assert_eq!(
        deps,
        vec![package.to_string()],
        "{package} must stay std-only (a dependency it needs goes behind an optional feature)"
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

/// hra-core's dependencies are all optional and all belong to its `serde` feature, which no
/// default turns on: a user of plain hra-core compiles none of them.
#[test]
fn hra_core_dependencies_are_the_optional_serde_feature() {
    let metadata = cargo(&[
        "metadata",
        "--offline",
        "--no-deps",
        "--format-version",
        "1",
    ]);
    let metadata: serde_json::Value = serde_json::from_slice(&metadata).expect("JSON");
    let core = metadata["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .find(|p| p["name"] == "hra-core")
        .expect("hra-core is a workspace member");
    let normal: Vec<&serde_json::Value> = core["dependencies"]
        .as_array()
        .expect("dependencies")
        .iter()
        .filter(|d| d["kind"].is_null())
        .collect();
    assert!(
        !normal.is_empty(),
        "the `serde` feature's dependencies are listed"
    );
    let serde_feature: Vec<&str> = core["features"]["serde"]
        .as_array()
        .expect("hra-core has a `serde` feature")
        .iter()
        .map(|f| f.as_str().expect("feature entry"))
        .collect();
    for dependency in normal {
        let name = dependency["name"].as_str().expect("name");
        assert_eq!(
            dependency["optional"], true,
            "hra-core's dependency {name} must be optional"
        );
        assert!(
            serde_feature.contains(&format!("dep:{name}").as_str()),
            "{name} belongs to the `serde` feature: {serde_feature:?}"
        );
    }
    let defaults = core["features"]["default"].as_array().map_or(0, Vec::len);
    assert_eq!(defaults, 0, "hra-core turns no feature on by default");
    // And with the feature on, the tree holds serde (and still no Burn, below).
    let with_serde = normal_dependencies("hra-core", &["serde"]);
    assert!(with_serde.iter().any(|d| d == "serde"), "{with_serde:?}");
}

#[test]
fn envs_know_nothing_of_burn() {
    for (package, features) in [
        ("hra-core", &[][..]),
        ("hra-core", &["serde"][..]),
        ("hra-stats", &[][..]),
        ("hra-envs", &[][..]),
    ] {
        let burn: Vec<String> = normal_dependencies(package, features)
            .into_iter()
            .filter(|d| d.starts_with("burn"))
            .collect();
        assert!(
            burn.is_empty(),
            "{package} {features:?} depends on {burn:?}"
        );
    }
}

#[test]
fn envs_do_not_need_the_advantage_math() {
    let deps = normal_dependencies("hra-envs", &[]);
    assert!(
        !deps.iter().any(|d| d == "hra-core"),
        "hra-envs depends on hra-core: {deps:?}"
    );
}
