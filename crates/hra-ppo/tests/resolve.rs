//! `TrainerConfig::resolve` is the one check of a trainer config: each bad field gives a
//! `ConfigError` that names the field by type (for front ends to spell their own way) and the
//! fix; a good one carries the heads, the net's shapes and the number of updates into
//! `Trainer::new`, which checks only that the vector env is the one resolved against.

use burn::prelude::*;
use hra_envs::{EnvSpec, ObsMode, VecEnv, VecEnvConfig};
use hra_nets::NetField;
use hra_ppo::{
    AdvantageField, AdvantageMode, ConfigError, PpoError, PpoField, Trainer, TrainerConfig,
    TrainerField,
};

const ID: &str = "MiniGrid-MultiRoom-N2-S4-v0";

fn spec() -> EnvSpec {
    hra_envs::spec(ID, ObsMode::Symbolic).expect("registered")
}

fn error_of(change: impl FnOnce(&mut TrainerConfig)) -> ConfigError {
    let mut cfg = TrainerConfig::default();
    change(&mut cfg);
    cfg.resolve(&spec()).expect_err("invalid")
}

#[test]
fn the_default_resolves_to_five_equal_heads() {
    let r = TrainerConfig::default().resolve(&spec()).expect("valid");
    assert_eq!(
        r.heads().head_gammas.as_slice(),
        [0.9, 0.95, 0.97, 0.98, 0.99]
    );
    assert_eq!(r.heads().weights, vec![0.2; 5]);
    assert_eq!(r.total_updates(), 1_000_000 / (16 * 128));
    assert_eq!(
        (
            r.net().obs_hwc(),
            r.net().num_actions(),
            r.net().num_heads()
        ),
        ([7, 7, 3], 7, 5)
    );
}

#[test]
fn each_bad_field_is_named_by_type_with_the_fix() {
    use TrainerField::{Advantage, Net, Ppo};
    let cases: Vec<(ConfigError, TrainerField, &str)> = vec![
        (
            error_of(|c| c.ppo.minibatches = 3),
            Ppo(PpoField::Minibatches),
            "use a divisor such as",
        ),
        (
            error_of(|c| c.ppo.num_envs = 0),
            Ppo(PpoField::NumEnvs),
            "at least 1",
        ),
        (
            error_of(|c| c.ppo.learning_rate = -1.0),
            Ppo(PpoField::LearningRate),
            "positive",
        ),
        (
            error_of(|c| c.ppo.gae_lambda = 1.5),
            Ppo(PpoField::GaeLambda),
            "[0, 1]",
        ),
        (
            error_of(|c| c.ppo.reward_scaling.clip = -1.0),
            Ppo(PpoField::RewardScaling),
            "clip",
        ),
        (
            error_of(|c| c.advantage.gammas = vec![0.99, 0.9]),
            Advantage(AdvantageField::Gammas),
            "ascending",
        ),
        (
            error_of(|c| c.advantage.gammas = vec![0.9, 1.0]),
            Advantage(AdvantageField::Gammas),
            "[0, 1)",
        ),
        (
            error_of(|c| c.advantage.mode = AdvantageMode::Ppo),
            Advantage(AdvantageField::Gammas),
            "exactly one discount",
        ),
        (
            error_of(|c| {
                c.advantage.mode = AdvantageMode::HraHyp;
                c.advantage.hyp.k = 0.0;
            }),
            Advantage(AdvantageField::HypK),
            "> 0",
        ),
        (
            error_of(|c| {
                c.net.arch = hra_nets::Arch::Impala;
                c.net.channels = vec![];
            }),
            Net(NetField::Channels),
            "[16, 32, 32]",
        ),
        (
            error_of(|c| c.net.obs_scale = 0.0),
            Net(NetField::ObsScale),
            "positive",
        ),
        (
            error_of(|c| c.total_steps = 100),
            TrainerField::TotalSteps,
            "less than one update",
        ),
        (
            error_of(|c| c.episode_window = 0),
            TrainerField::EpisodeWindow,
            "at least 1",
        ),
    ];
    for (err, field, fix) in cases {
        assert_eq!(err.field, field, "{err}");
        assert!(err.problem.contains(fix), "{err} should say `{fix}`");
        // The library's own spelling: the Rust path inside TrainerConfig.
        assert!(err.to_string().starts_with(&format!("{field}: ")), "{err}");
    }
    assert_eq!(
        error_of(|c| c.ppo.minibatches = 3).to_string(),
        "ppo.minibatches: 3 does not divide the batch num_envs × num_steps = 2048; use a divisor such as 1, 2, 4, 8, 16, 32, 64"
    );
}

#[test]
fn the_net_is_checked_against_the_env_it_will_see() {
    let small = EnvSpec {
        obs_shape: [5, 5, 3],
        ..spec()
    };
    let err = TrainerConfig::default()
        .resolve(&small)
        .expect_err("7x7 needed");
    assert_eq!(err.field, TrainerField::Net(NetField::Arch), "{err}");
    assert!(err.problem.contains("5x5"), "{err}");
}

#[test]
fn the_trainer_refuses_a_vector_env_it_was_not_resolved_for() {
    let cfg = TrainerConfig::default();
    let resolved = cfg.resolve(&spec()).expect("valid");
    let other = VecEnv::new(&VecEnvConfig::new(ID, ObsMode::Symbolic, 4, 1)).expect("envs");
    match Trainer::new(resolved.clone(), other, Device::flex()) {
        Err(PpoError::EnvMismatch { expected, got }) => {
            assert_eq!(
                (expected.as_str(), got.as_str()),
                (
                    "16 × MiniGrid-MultiRoom-N2-S4-v0",
                    "4 × MiniGrid-MultiRoom-N2-S4-v0"
                )
            );
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("4 envs accepted for a 16-env config"),
    }
    let rgb = VecEnv::new(&VecEnvConfig::new(ID, ObsMode::Rgb, 16, 1)).expect("envs");
    assert!(matches!(
        Trainer::new(resolved, rgb, Device::flex()),
        Err(PpoError::EnvMismatch { .. })
    ));
}
