//! APDAC end to end on the trainer: its defaults are §2.2's, APDAC and its network go together both
//! ways, every advantage mode trains with per-head value losses, the same seed gives the same run,
//! and a checkpoint resumes exactly (the SE layers' Adam moments included).

use burn::prelude::*;
use hra_apdac::ApdacTrainer as Trainer;
use hra_apdac::{APDAC_GAMMA, APDAC_HYP_K, apdac_defaults, check_algo_arch, resolve};
use hra_envs::{ObsMode, VecEnv, VecEnvConfig};
use hra_nets::{Arch, NetField};
use hra_ppo::{AdvantageMode, GammaReading, TrainerConfig, TrainerField};

const ENV: &str = "MiniGrid-MultiRoom-N2-S4-v0";
const ENVS: usize = 2;

/// APDAC's defaults shrunk to a smoke test: 2 envs × 8 steps, 2 minibatches, 56×56 RGB.
fn small(mode: AdvantageMode, seed: u64) -> TrainerConfig {
    let mut cfg = apdac_defaults();
    cfg.seed = seed;
    cfg.total_steps = 3 * 16;
    cfg.ppo.num_envs = ENVS;
    cfg.ppo.num_steps = 8;
    cfg.ppo.minibatches = 2;
    cfg.advantage.mode = mode;
    if mode == AdvantageMode::Ppo {
        cfg.advantage.gammas = vec![APDAC_GAMMA];
    }
    cfg
}

fn venv(seed: u64) -> VecEnv {
    VecEnv::new(&VecEnvConfig::new(ENV, ObsMode::Rgb, ENVS, seed)).expect("envs")
}

fn trainer(cfg: TrainerConfig, device: Device) -> Trainer {
    let venv = venv(cfg.seed);
    let resolved = resolve(cfg, venv.spec()).expect("resolves");
    Trainer::new(resolved, venv, device).expect("trainer")
}

#[test]
fn defaults_are_apdac_as_launched() {
    let cfg = apdac_defaults();
    let p = &cfg.ppo;
    assert_eq!(
        (p.num_envs, p.num_steps, p.epochs, p.minibatches),
        (64, 256, 1, 8)
    );
    assert_eq!(
        (p.learning_rate, p.adam_eps, p.anneal_lr),
        (5e-4, 1e-5, false)
    );
    assert_eq!(
        (p.clip_coef, p.clip_value_loss, p.vf_coef, p.ent_coef),
        (0.2, true, 0.5, 0.01)
    );
    assert_eq!((p.max_grad_norm, p.gae_lambda), (0.5, 0.95));
    // baselines' VecNormalize defaults (γ 0.99, clip 10): train.py passes neither.
    assert_eq!(
        (p.reward_scaling.gamma, p.reward_scaling.clip),
        (0.99, 10.0)
    );
    // APDAC-HRA is the paper's HRA-Hyp with k = 0.025, reading A (algorithms.md §8.2).
    assert_eq!(cfg.advantage.mode, AdvantageMode::HraHyp);
    assert_eq!(cfg.advantage.gammas, [0.9, 0.95, 0.97, 0.98, 0.99]);
    assert_eq!(cfg.advantage.hyp.k, APDAC_HYP_K);
    assert_eq!(APDAC_HYP_K, 0.025);
    assert_eq!(cfg.advantage.hyp.gammas_are, GammaReading::Abscissae);
    let heads = cfg.advantage.resolve().expect("resolves");
    let top = heads
        .head_gammas
        .as_slice()
        .last()
        .copied()
        .expect("5 heads");
    assert!((top - 0.99_f64.powf(0.025)).abs() < 1e-15, "{top}");
    assert_eq!(cfg.net.arch, Arch::Apdac);
    assert_eq!(cfg.net.channels, [16, 32, 32]);
    assert_eq!(cfg.net.hidden, 256);
}

#[test]
fn another_network_is_refused_by_field() {
    let mut cfg = small(AdvantageMode::HraAvg, 1);
    cfg.net.arch = Arch::Impala;
    let e = resolve(cfg, venv(1).spec()).expect_err("impala under APDAC");
    assert_eq!(e.field, TrainerField::Net(NetField::Arch));
    assert!(e.problem.contains("net.arch = \"apdac\""), "{}", e.problem);
}

#[test]
fn apdac_and_its_network_go_together_both_ways() {
    for (trains_apdac, arch) in [
        (true, Arch::Apdac),
        (false, Arch::Impala),
        (false, Arch::MinigridCnn),
    ] {
        assert_eq!(check_algo_arch(trains_apdac, arch), Ok(()), "{arch:?}");
    }
    for (trains_apdac, arch, fix) in [
        (true, Arch::Impala, "set net.arch = \"apdac\""),
        (true, Arch::MinigridCnn, "set net.arch = \"apdac\""),
        (false, Arch::Apdac, "set algo = \"apdac\""),
    ] {
        let e = check_algo_arch(trains_apdac, arch).expect_err("refused");
        assert_eq!(e.field, TrainerField::Net(NetField::Arch));
        assert!(e.problem.contains(fix), "{}", e.problem);
    }
}

#[test]
fn every_advantage_mode_trains_with_per_head_value_losses() {
    for mode in [
        AdvantageMode::Ppo,
        AdvantageMode::HraAvg,
        AdvantageMode::HraHyp,
        AdvantageMode::MultiHorizonAux,
    ] {
        let heads = if mode == AdvantageMode::Ppo { 1 } else { 5 };
        let mut t = trainer(small(mode, 1), Device::flex());
        assert_eq!(t.model().num_heads(), heads);
        for _ in 0..2 {
            let m = t.update().expect("update");
            assert_eq!(m.value_loss_per_head.len(), heads, "{mode:?}");
            for v in [m.policy_loss, m.value_loss, m.entropy, m.grad_norm] {
                assert!(v.is_finite(), "{mode:?}: {m:?}");
            }
            let mean = m.value_loss_per_head.iter().sum::<f64>() / heads as f64;
            assert!(
                (mean - m.value_loss).abs() <= 1e-6 * (1.0 + mean.abs()),
                "{mode:?}"
            );
        }
    }
}

#[test]
fn same_seed_same_run_other_seed_other_run() {
    let run = |seed| {
        let mut t = trainer(small(AdvantageMode::HraHyp, seed), Device::flex());
        (0..2)
            .map(|_| t.update().expect("update").deterministic_fields())
            .collect::<Vec<_>>()
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

#[test]
#[allow(deprecated)] // ndarray is deprecated upstream; supported on purpose.
fn trains_on_ndarray_too() {
    let mut t = trainer(small(AdvantageMode::HraAvg, 1), Device::ndarray());
    let m = t.update().expect("update");
    assert!(m.policy_loss.is_finite() && m.value_loss.is_finite());
}

#[test]
fn a_checkpoint_resumes_exactly() {
    let cfg = small(AdvantageMode::HraHyp, 5);
    let mut straight = trainer(cfg.clone(), Device::flex());
    straight.update().expect("update 1");
    let checkpoint = straight.checkpoint().expect("checkpoint");
    let want = straight.update().expect("update 2").deterministic_fields();

    let venv = venv(cfg.seed);
    let resolved = resolve(cfg, venv.spec()).expect("resolves");
    let mut resumed =
        Trainer::resume(resolved, venv, Device::flex(), &checkpoint).expect("resumes");
    assert_eq!(
        resumed.update().expect("update 2").deterministic_fields(),
        want
    );
}
