//! Training through the library API, without the `hra` binary or a config file: a vector of
//! MiniGrid envs, the rl-starter CNN with one value head per discount, and the PPO + HRA trainer.
//!
//! `cargo run --release --example train_minigrid [UPDATES]` (default 20 updates of 2,048 steps).
//! `cargo test` builds it, so it keeps compiling against the libraries.

use burn::prelude::*;
use hra_envs::{LevelSampler, ObsMode, VecEnv, VecEnvConfig};
use hra_ppo::{AdvantageConfig, AdvantageMode, Trainer, TrainerConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let updates: usize = match std::env::args().nth(1) {
        Some(n) => n.parse().map_err(|e| format!("UPDATES = {n:?}: {e}"))?,
        None => 20,
    };

    // 1. Environments: 16 MultiRoom-N2-S4 envs on a fixed set of 500 training levels.
    let mut envs = VecEnvConfig::new("MiniGrid-MultiRoom-N2-S4-v0", ObsMode::Symbolic, 16, 1);
    envs.levels = LevelSampler::train(0, 500)?;
    let venv = VecEnv::new(&envs)?;

    // 2. The trainer: the default run's PPO settings and network, HRA-Hyp over five heads.
    let cfg = TrainerConfig {
        advantage: AdvantageConfig {
            mode: AdvantageMode::HraHyp,
            ..AdvantageConfig::default()
        },
        ..TrainerConfig::default()
    };
    // Resolution checks every field once and computes the heads' discounts and weights.
    let resolved = cfg.resolve(venv.spec())?;
    let mut trainer = Trainer::new(resolved, venv, Device::flex())?;
    println!(
        "heads γ = {:?}, combiner weights = {:?}",
        trainer.heads().head_gammas.as_slice(),
        trainer.heads().weights
    );

    // 3. Train.
    for _ in 0..updates {
        let m = trainer.update()?;
        let ret = m
            .episode_return
            .map_or("-".to_string(), |r| format!("{r:.3}"));
        println!(
            "update {:3}  steps {:7}  return {ret}  value loss {:.4}  explained variance {:.2}",
            m.update,
            m.global_step,
            m.value_loss,
            m.explained_variance.last().copied().unwrap_or(f64::NAN)
        );
    }
    Ok(())
}
