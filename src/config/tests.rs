//! Unit tests of the run config: field paths of trainer errors, the run record read back, `--set`.

use super::*;
use serde_json::json;

#[test]
fn every_trainer_field_maps_to_a_field_of_the_run_config() {
    use hra_ppo::{AdvantageField, PpoField};
    let config = serde_json::to_value(RunConfig {
        name: "x".into(),
        seed: 1,
        algo: Algo::Ppo,
        total_steps: 1,
        backend: Backend::Flex,
        threads: 1,
        env: EnvConfig {
            id: "MiniGrid-MultiRoom-N2-S4-v0".into(),
            obs: ObsMode::Symbolic,
            level_start: 0,
            num_levels: 0,
            distribution_mode: None,
            art: Art::Hra,
        },
        net: NetConfig::default(),
        advantage: AdvantageConfig::default(),
        ppo: PpoConfig::default(),
        log: LogConfig {
            episode_window: 1,
            tensorboard: false,
        },
        description: String::new(),
        eval: EvalConfig {
            interval: 0,
            episodes: 1,
            greedy: false,
        },
        checkpoint: CheckpointConfig {
            interval: 0,
            keep: 0,
        },
    })
    .expect("serialises");
    let mut fields = vec![TrainerField::TotalSteps, TrainerField::EpisodeWindow];
    fields.extend(
        [
            PpoField::NumEnvs,
            PpoField::NumSteps,
            PpoField::Epochs,
            PpoField::Minibatches,
            PpoField::LearningRate,
            PpoField::AdamEps,
            PpoField::ClipCoef,
            PpoField::MaxGradNorm,
            PpoField::GaeLambda,
            PpoField::VfCoef,
            PpoField::EntCoef,
            PpoField::RewardScaling,
        ]
        .map(TrainerField::Ppo),
    );
    fields.extend([AdvantageField::Gammas, AdvantageField::HypK].map(TrainerField::Advantage));
    fields.extend(
        [
            NetField::Arch,
            NetField::Channels,
            NetField::Hidden,
            NetField::ObsScale,
            NetField::NumActions,
            NetField::NumHeads,
            NetField::ObsShape,
        ]
        .map(TrainerField::Net),
    );
    for field in fields {
        let path = json_path(field);
        let mut node = &config;
        for part in path.split('.') {
            node = node
                .get(part)
                .unwrap_or_else(|| panic!("{field:?} maps to `{path}`, not in the config"));
        }
    }
}

#[test]
fn a_run_record_reads_back_as_its_config() {
    let dir = std::env::temp_dir().join(format!("hra-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = root.join("configs/minigrid-multiroom.json");
    let value = load_value(&file, &[]).expect("config");
    let run = from_value(value.clone(), "config")
        .expect("valid")
        .resolve()
        .expect("resolves");
    let record = run.record();
    assert_eq!(
        record.resolved.head_gammas,
        vec![0.9, 0.95, 0.97, 0.98, 0.99]
    );
    assert_eq!(record.resolved.weights, vec![0.2; 5]);
    assert_eq!(record.resolved.updates, 1_000_000 / 2048);
    let saved = dir.join("config.json");
    std::fs::write(&saved, serde_json::to_string_pretty(&record).expect("json")).expect("write");
    let text = std::fs::read_to_string(&saved).expect("read");
    let back: RunRecord = serde_json::from_str(&text).expect("a record reads back");
    assert_eq!(back, record);
    assert_eq!(load_value(&saved, &[]).expect("as a config"), value);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every run recorded before `env.art` existed reads back as hra's art, so it resumes and
/// extends exactly; the field names its values when misspelt.
#[test]
fn a_record_without_env_art_means_hra_art() {
    let old: EnvConfig = serde_json::from_value(json!({
        "id": "procgen-coinrun-v0", "obs": "rgb", "level_start": 0, "num_levels": 200
    }))
    .unwrap();
    assert_eq!(old.art, Art::Hra);
    let new: EnvConfig = serde_json::from_value(json!({
        "id": "procgen-coinrun-v0", "obs": "rgb", "level_start": 0, "num_levels": 200,
        "art": "procgen"
    }))
    .unwrap();
    assert_eq!(new.art, Art::Procgen);
    assert_eq!(serde_json::to_value(&new).unwrap()["art"], "procgen");
    assert!(serde_json::to_value(&old).unwrap().get("art").is_none());
    let bad = serde_json::from_value::<EnvConfig>(json!({
        "id": "procgen-coinrun-v0", "obs": "rgb", "level_start": 0, "num_levels": 0,
        "art": "fancy"
    }))
    .unwrap_err()
    .to_string();
    assert!(bad.contains("hra") && bad.contains("procgen"), "{bad}");
}

#[test]
fn set_replaces_existing_fields_and_parses_json() {
    let mut v = json!({"a": {"b": 1, "c": "x"}, "d": [1]});
    apply_set(&mut v, "a.b=2.5").expect("ok");
    apply_set(&mut v, "a.c=hello").expect("ok");
    apply_set(&mut v, "d=[0.9,0.99]").expect("ok");
    assert_eq!(v, json!({"a": {"b": 2.5, "c": "hello"}, "d": [0.9, 0.99]}));
}

#[test]
fn set_rejects_unknown_paths_and_missing_equals() {
    let mut v = json!({"a": {"b": 1}});
    let e = apply_set(&mut v, "a.q=1").expect_err("unknown");
    assert!(e.to_string().contains("no field `q`"), "{e}");
    assert!(apply_set(&mut v, "a.b").is_err());
    assert!(
        apply_set(&mut v, "a.b.c=1")
            .expect_err("leaf")
            .to_string()
            .contains("not a section")
    );
}
