//! APDAC and APDAC-HRA (docs/algorithms.md §1.6, §2).
//!
//! APDAC decouples the policy and the value function in the *network*: IMPALA stages 1–2 are
//! shared, then a value branch and a policy branch, each an IMPALA stage 3 with
//! squeeze-and-excitation attention and its own fc ([`hra_nets::Arch::Apdac`], §2.1; [`net`]:
//! [`ApdacTrunk`] and [`Trunk`], built from hra-nets' blocks). Its *update*
//! is PPO's (§1.6, §2.2): the same joint loss (clipped surrogate + 0.5 · clipped value loss −
//! 0.01 · entropy), one Adam over all parameters, the same global gradient-norm clip and
//! minibatch schedule — no extra value epochs, no advantage head, no order classifier (those are
//! DAAC's and IDAAC's). The value loss reaches the shared stages through the value branch only and
//! the policy loss through the policy branch only, because that is where the network routes them.
//!
//! So this crate does not keep a second copy of the training loop: an APDAC run is
//! [`hra_ppo::TrainerOn`]'s numbered phases (collect, advantages, update epochs, log) on the
//! APDAC network ([`ApdacTrainer`], the trainer on [`Trunk`]), with every advantage mode PPO has (`ppo`, `hra-avg`, `hra-hyp`,
//! `multi-horizon-aux`; §2.3: one value per head, GAE per head, per-head clipped value losses),
//! and the same evaluation and checkpoints. What is APDAC's own lives here:
//!
//! * [`apdac_defaults`]: the hyper-parameters of NasikNafi/apdac as launched (§2.2): 64 envs ×
//!   256 steps, 8 minibatches, **1 epoch**; the advantage is the paper's APDAC-HRA, HRA-Hyp with
//!   k = 0.025 over the list [0.90 … 0.99] read as Riemann abscissae (§8.2);
//! * [`check_algo_arch`]: the one rule between the algorithm and the network, both ways (APDAC
//!   trains the APDAC network and nothing else; the APDAC network is trained by APDAC alone),
//!   which `hra train` applies to every run;
//! * [`resolve`]: that rule for an APDAC run, then the trainer's own resolution, giving the
//!   [`ResolvedTrainer`] that [`ApdacTrainer::new`] trains.
//!
//! `hra train` does not start from [`apdac_defaults`]: a run is its config file. The defaults are
//! the Rust entry point and equal `configs/procgen-apdac.json`, the paper preset (a root test,
//! `tests/paper_presets.rs`, holds them equal).
//!
//! ```no_run
//! use burn::prelude::*;
//! use hra_envs::{ObsMode, VecEnv, VecEnvConfig};
//!
//! let mut cfg = hra_apdac::apdac_defaults();
//! cfg.total_steps = 64 * 256 * 10;
//! let venv = VecEnv::new(&VecEnvConfig::new("Crafter-v1", ObsMode::Rgb, 64, 1))?;
//! let resolved = hra_apdac::resolve(cfg, venv.spec())?;
//! let mut trainer = hra_apdac::ApdacTrainer::new(resolved, venv, Device::flex())?;
//! while trainer.updates_done() < trainer.total_updates() {
//!     let m = trainer.update()?;
//!     println!("{} {:?}", m.global_step, m.episode_return);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]

pub mod net;
#[cfg(test)]
mod net_tests;

use hra_envs::EnvSpec;
use hra_nets::{ActorCritic, Arch, NetConfig, NetField};
use hra_ppo::{
    AdvantageConfig, AdvantageMode, ConfigError, GammaReading, HypConfig, PpoConfig,
    ResolvedTrainer, RewardScaling, TrainerConfig, TrainerField,
};

pub use net::{ApdacTrunk, Trunk};

/// The APDAC network: [`ApdacTrunk`] (as [`Trunk`]) with its critic and actor heads.
pub type ApdacNet = ActorCritic<Trunk>;

/// PPO's trainer on the APDAC network: an APDAC run ([`resolve`] gives its config).
pub type ApdacTrainer = hra_ppo::TrainerOn<Trunk>;

/// APDAC's own discount (NasikNafi/apdac `ppo_idaac_apdac/arguments.py`, §1.6): the γ of the
/// plain-APDAC baseline (`advantage.mode = "ppo"`, `advantage.gammas = [0.999]`).
pub const APDAC_GAMMA: f64 = 0.999;
/// HRA-Hyp's exponent on APDAC (the paper, §2.3).
pub const APDAC_HYP_K: f64 = 0.025;

/// NasikNafi/apdac's hyper-parameters as launched (§2.2) with the paper's APDAC-HRA advantage
/// (§8.2): HRA-Hyp, k = 0.025, over the γ list the paper found better
/// (`[0.90, 0.95, 0.97, 0.98, 0.99]`) read as the Riemann abscissae (reading A, §4.3: the heads
/// learn 0.99737 … 0.99975); the APDAC network on Procgen-sized 64×64 RGB (IMPALA channels
/// 16, 32, 32; 256 hidden; pixels / 255).
///
/// | field | value |
/// |---|---|
/// | envs × steps | 64 × 256 |
/// | epochs × minibatches | 1 × 8 (PPO is launched with 3 epochs) |
/// | Adam | lr 5e-4, eps 1e-5, constant |
/// | clip, value clip, coefficients | 0.2, on, vf 0.5, entropy 0.01 |
/// | global grad norm | 0.5 |
/// | λ | 0.95 |
/// | reward normalisation | on, γ 0.99, clip ±10 (baselines `VecNormalize`'s defaults, as train.py builds it; the MiniGrid and Crafter configs use ±1, §1.7) |
/// | advantage | HRA-Hyp, k = 0.025, `gammas_are = abscissae`, lower Riemann sum |
pub fn apdac_defaults() -> TrainerConfig {
    TrainerConfig {
        seed: 1,
        total_steps: 25_000_000,
        ppo: PpoConfig {
            num_envs: 64,
            num_steps: 256,
            epochs: 1,
            minibatches: 8,
            reward_scaling: RewardScaling {
                enabled: true,
                gamma: 0.99,
                clip: 10.0,
                epsilon: 1e-8,
            },
            ..PpoConfig::default()
        },
        advantage: AdvantageConfig {
            mode: AdvantageMode::HraHyp,
            gammas: vec![0.9, 0.95, 0.97, 0.98, 0.99],
            hyp: HypConfig {
                k: APDAC_HYP_K,
                gammas_are: GammaReading::Abscissae,
                ..HypConfig::default()
            },
        },
        net: NetConfig {
            arch: Arch::Apdac,
            obs_scale: 1.0 / 255.0,
            ..NetConfig::default()
        },
        episode_window: 100,
    }
}

/// The one rule between the algorithm and the network, both ways: APDAC (`trains_apdac`) trains
/// the APDAC network and nothing else, and the APDAC network is trained by APDAC alone (PPO on
/// it would be APDAC under another name). `hra train` applies it to every run before resolving
/// the trainer; [`resolve`] to an APDAC run.
///
/// # Errors
/// A [`ConfigError`] naming `net.arch` and the two ways out: the other network or the other
/// algorithm.
pub fn check_algo_arch(trains_apdac: bool, arch: Arch) -> Result<(), ConfigError> {
    let problem = match (trains_apdac, arch) {
        (true, Arch::Apdac) | (false, Arch::Impala | Arch::MinigridCnn) => return Ok(()),
        (true, other) => format!(
            "APDAC trains its own network, not {other:?}; set net.arch = \"apdac\" (or algo = \"ppo\")"
        ),
        (false, Arch::Apdac) => "\"apdac\" is APDAC's network; set algo = \"apdac\" to train it \
                                 (or pick \"impala\" for PPO)"
            .to_string(),
    };
    Err(ConfigError {
        field: TrainerField::Net(NetField::Arch),
        problem,
    })
}

/// Resolves an APDAC run: the network must be APDAC's ([`check_algo_arch`]), then everything
/// [`TrainerConfig::resolve`] checks.
///
/// # Errors
/// A [`ConfigError`] naming the field: another architecture under APDAC, or any error of
/// [`TrainerConfig::resolve`].
pub fn resolve(cfg: TrainerConfig, env: &EnvSpec) -> Result<ResolvedTrainer, ConfigError> {
    check_algo_arch(true, cfg.net.arch)?;
    cfg.resolve(env)
}
