//! The paper's experiments as shipped (docs/algorithms.md §8, docs/paper.md): the presets a user
//! reaches by name hold the paper's settings, every APDAC preset resolves APDAC-HRA (HRA-Hyp,
//! k = 0.025, reading A), every config's description says where its settings come from, and
//! every sweep of `sweeps/paper/` dry-runs at the paper's budget with five seeds — or, over a
//! game not yet ported, is refused in one line naming `env.id`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use hra_envs::ObsMode;
use serde_json::Value;

mod support;
use support::{output_text, trainer_config_of};

/// The γ list the paper found better (§8.3).
const PAPER_LIST: [f64; 5] = [0.9, 0.95, 0.97, 0.98, 0.99];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn hra(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hra"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("hra runs")
}

/// `hra train PATH --check`: the resolved run record.
fn resolved(path: &Path) -> Value {
    let o = hra(&["train", path.to_str().expect("utf-8 path"), "--check"]);
    assert!(
        o.status.success(),
        "{}: {}",
        path.display(),
        output_text(&o)
    );
    serde_json::from_slice(&o.stdout).expect("--check prints the record")
}

fn json_files(dir: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// Lower Riemann weights over abscissae `x` (§4.4): `w_i = x_{i+1} − x_i`, `x_{n+1} = 1`.
fn lower_weights(x: &[f64]) -> Vec<f64> {
    (0..x.len())
        .map(|i| x.get(i + 1).copied().unwrap_or(1.0) - x[i])
        .collect()
}

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
}

/// What a paper preset must resolve to (docs/algorithms.md §8); every preset sees 64×64 or
/// 56×56 RGB.
struct Preset {
    name: String,
    envs: u64,
    steps: u64,
    epochs: u64,
    minibatches: u64,
    total_steps: u64,
    arch: &'static str,
    reward_clip: f64,
    levels: u64,
}

#[test]
fn the_presets_by_name_hold_the_papers_settings() {
    let preset =
        |name: &str, (envs, steps, epochs, minibatches), total_steps, arch, reward_clip, levels| {
            Preset {
                name: name.to_string(),
                envs,
                steps,
                epochs,
                minibatches,
                total_steps,
                arch,
                reward_clip,
                levels,
            }
        };
    let mut rows = vec![
        preset("crafter", (4, 2048, 5, 8), 1_000_000, "impala", 1.0, 0),
        preset(
            "procgen-apdac",
            (64, 256, 1, 8),
            25_000_000,
            "apdac",
            10.0,
            200,
        ),
    ];
    for name in ["minigrid-multiroom-rgb", "minigrid-fourrooms-rgb"] {
        rows.push(preset(
            name,
            (16, 256, 3, 32),
            1_000_000,
            "impala",
            1.0,
            500,
        ));
    }
    let procgen: Vec<String> = json_files("configs")
        .iter()
        .filter_map(|p| p.file_stem()?.to_str().map(String::from))
        .filter(|n| n.starts_with("procgen-") && n != "procgen-apdac")
        .collect();
    // one paper preset per procgen game
    let mut games: Vec<String> = hra_envs::procgen::GameId::ALL
        .iter()
        .map(|g| format!("procgen-{}", g.name()))
        .collect();
    games.sort();
    let mut presets = procgen.clone();
    presets.sort();
    assert_eq!(presets, games);
    for name in &procgen {
        rows.push(preset(
            name,
            (64, 256, 3, 8),
            25_000_000,
            "impala",
            10.0,
            200,
        ));
    }
    for want in rows {
        let name = &want.name;
        let record = resolved(&root().join(format!("configs/{name}.json")));
        let run = &record["run"];
        let ppo = &run["ppo"];
        let got = (
            ppo["num_envs"].as_u64(),
            ppo["num_steps"].as_u64(),
            ppo["epochs"].as_u64(),
            ppo["minibatches"].as_u64(),
            run["total_steps"].as_u64(),
            run["env"]["obs"].as_str(),
            run["net"]["arch"].as_str(),
            ppo["reward_scaling"]["clip"].as_f64(),
            run["env"]["num_levels"].as_u64(),
        );
        let want = (
            Some(want.envs),
            Some(want.steps),
            Some(want.epochs),
            Some(want.minibatches),
            Some(want.total_steps),
            Some("rgb"),
            Some(want.arch),
            Some(want.reward_clip),
            Some(want.levels),
        );
        assert_eq!(got, want, "{name}");
        assert_eq!(
            (ppo["learning_rate"].as_f64(), ppo["gae_lambda"].as_f64()),
            (Some(5e-4), Some(0.95)),
            "{name}"
        );
        assert_eq!(
            ppo["reward_scaling"]["gamma"].as_f64(),
            Some(0.99),
            "{name}: the reward normaliser's own γ (baselines / SB3 default)"
        );
        assert_eq!(f64s(&run["advantage"]["gammas"]), PAPER_LIST, "{name}");
        let hyp = &run["advantage"]["hyp"];
        assert_eq!(hyp["gammas_are"], "abscissae", "{name}: reading A");
        let k = if run["algo"] == "apdac" { 0.025 } else { 0.1 };
        assert_eq!(hyp["k"].as_f64(), Some(k), "{name}");
        let description = run["description"].as_str().expect("description");
        assert!(
            description.starts_with("Paper preset") && description.contains("algorithms.md §8"),
            "{name}: the description names the paper and its section: {description}"
        );
    }
}

/// `hra_apdac::apdac_defaults()` (the Rust entry point; `hra train` reads config files) is the
/// paper's APDAC preset.
#[test]
fn apdac_defaults_are_the_procgen_apdac_preset() {
    let from_file = trainer_config_of(&root().join("configs/procgen-apdac.json"));
    assert_eq!(from_file, hra_apdac::apdac_defaults());
}

#[test]
fn every_apdac_preset_resolves_apdac_hra_as_hra_hyp_with_k_0_025() {
    let mut n = 0;
    for path in json_files("configs") {
        let record = resolved(&path);
        let run = &record["run"];
        if run["algo"] != "apdac" {
            continue;
        }
        n += 1;
        let name = path.display();
        assert_eq!(run["advantage"]["mode"], "hra-hyp", "{name}");
        let hyp = &run["advantage"]["hyp"];
        assert_eq!(hyp["k"].as_f64(), Some(0.025), "{name}");
        assert_eq!(hyp["gammas_are"], "abscissae", "{name}");
        // Reading A: the list is the abscissae, the heads learn x^k, lower Riemann weights.
        let list = f64s(&run["advantage"]["gammas"]);
        let heads: Vec<f64> = list.iter().map(|x| x.powf(0.025)).collect();
        assert!(
            close(&f64s(&record["resolved"]["head_gammas"]), &heads),
            "{name}: heads {}",
            record["resolved"]["head_gammas"]
        );
        assert!(
            close(&f64s(&record["resolved"]["weights"]), &lower_weights(&list)),
            "{name}: weights {}",
            record["resolved"]["weights"]
        );
    }
    assert!(
        n >= 4,
        "procgen-apdac, crafter-apdac(-cpu), minigrid-multiroom-apdac: {n}"
    );
}

#[test]
fn every_config_says_where_its_settings_come_from() {
    for path in json_files("configs") {
        let config: Value =
            serde_json::from_str(&std::fs::read_to_string(&path).expect("read")).expect("json");
        let d = config["description"].as_str().expect("description");
        let name = path.file_stem().and_then(|s| s.to_str()).expect("name");
        let says = d.starts_with("Paper preset")
            || d.contains("NOT the paper")
            || d.contains("an extension")
            // The README's first command: the PyTorch peer's settings, said in its description.
            || (name == "minigrid-multiroom" && d.contains("PyTorch peer's PPO settings"));
        assert!(
            says,
            "{name}: say whether it is the paper's, a CPU variant or an extension: {d}"
        );
    }
}

/// Points of a sweep file's grid: the product of its value lists.
fn points(sweep: &Value) -> usize {
    sweep["grid"]
        .as_object()
        .expect("grid")
        .values()
        .map(|v| v.as_array().expect("list").len())
        .product()
}

#[test]
fn every_paper_sweep_dry_runs_at_the_papers_budget() {
    let files = json_files("sweeps/paper");
    let mut figures: Vec<String> = Vec::new();
    let mut ran = 0;
    for path in &files {
        let name = path.display();
        let sweep: Value =
            serde_json::from_str(&std::fs::read_to_string(path).expect("read")).expect("json");
        let stem = path.file_stem().and_then(|s| s.to_str()).expect("stem");
        let figure = stem.split('-').next().expect("figN").to_string();
        if !figures.contains(&figure) {
            figures.push(figure);
        }
        assert_eq!(
            f64s(&sweep["grid"]["seed"]),
            [1.0, 2.0, 3.0, 4.0, 5.0],
            "{name}: five seeds"
        );
        let sets: Vec<&str> = sweep["set"]
            .as_array()
            .map(|a| a.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        assert!(
            !sets.iter().any(|s| s.starts_with("total_steps=")),
            "{name}: the budget is the preset's (the paper's)"
        );
        if sweep["grid"]["advantage.mode"] == serde_json::json!(["hra-hyp"]) {
            assert_eq!(
                sweep["grid"]["advantage.hyp.gammas_are"],
                serde_json::json!(["abscissae", "head-discounts"]),
                "{name}: HRA-Hyp runs under both readings"
            );
        }
        // every game a figure names exists (all 16 procgen games are ported)
        if let Some(ids) = sweep["grid"]["env.id"].as_array() {
            for id in ids.iter().filter_map(Value::as_str) {
                assert!(
                    hra_envs::spec(id, ObsMode::Rgb).is_ok(),
                    "{name}: {id} is no env"
                );
            }
        }
        let o = hra(&["sweep", path.to_str().expect("utf-8"), "--dry-run"]);
        assert!(o.status.success(), "{name}: {}", output_text(&o));
        let stdout = String::from_utf8_lossy(&o.stdout);
        let new = stdout.lines().filter(|l| l.contains(" new ")).count();
        assert_eq!(new, points(&sweep), "{name}: every point is new\n{stdout}");
        ran += 1;
    }
    let want: Vec<String> = (3..=11).map(|n| format!("fig{n}")).collect();
    let mut sorted = figures.clone();
    sorted.sort_by_key(|f| f[3..].parse::<u32>().expect("figure number"));
    assert_eq!(sorted, want, "one sweep (or several files) per figure 3–11");
    assert_eq!(ran, files.len(), "every sweep dry-ran");
}
