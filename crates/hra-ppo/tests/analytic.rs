//! Analytic tests of the trainer (docs/ARCHITECTURE.md, "Tests"):
//! a constant-value critic gives hand-computable advantages (with terminations, and with
//! truncations both as terminations and bootstrapped); reward 1 per step forever drives every
//! head's value to 1/(1−γ_i); the same seed twice gives identical metrics.

use burn::prelude::*;
use hra_envs::{Env, EnvSpec, LevelSampler, Step, VecEnv, VecEnvConfig};
use hra_ppo::{AdvantageConfig, PpoConfig, RewardScaling, Trainer, TrainerConfig, UpdateMetrics};

/// Reward 1 every step; the observation is constant; the episode ends after `period` steps
/// (terminated or truncated) if `period > 0`, else never.
struct Ones {
    spec: EnvSpec,
    period: u32,
    truncate: bool,
    t: u32,
}

impl Ones {
    fn boxed(period: u32, truncate: bool) -> Box<dyn Env> {
        Box::new(Self {
            spec: EnvSpec {
                id: "Test-Ones-v0".into(),
                num_actions: 3,
                obs_shape: [7, 7, 3],
                max_episode_steps: period,
            },
            period,
            truncate,
            t: 0,
        })
    }
}

impl Env for Ones {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, _seed: u64) {
        self.t = 0;
    }
    fn step(&mut self, _action: usize) -> Step {
        self.t += 1;
        let end = self.period > 0 && self.t == self.period;
        Step {
            reward: 1.0,
            terminated: end && !self.truncate,
            truncated: end && self.truncate,
        }
    }
    fn observe(&self, out: &mut [u8]) {
        out.fill(1);
    }
}

fn ppo(num_envs: usize, num_steps: usize) -> PpoConfig {
    PpoConfig {
        num_envs,
        num_steps,
        epochs: 2,
        minibatches: 2,
        norm_adv: false,
        reward_scaling: RewardScaling {
            enabled: false,
            clip: 10.0,
            ..PpoConfig::default().reward_scaling
        },
        ..PpoConfig::default()
    }
}

fn config(gammas: Vec<f64>, ppo: PpoConfig) -> TrainerConfig {
    TrainerConfig {
        seed: 7,
        ppo,
        advantage: AdvantageConfig {
            gammas,
            ..AdvantageConfig::default()
        },
        episode_window: 10,
        ..TrainerConfig::default()
    }
}

fn venv(n: usize, period: u32, truncate: bool, seed: u64) -> VecEnv {
    let envs = (0..n).map(|_| Ones::boxed(period, truncate)).collect();
    let mut c = VecEnvConfig::new("Test-Ones-v0", hra_envs::ObsMode::Symbolic, n, seed);
    c.levels = LevelSampler::train(0, 0).expect("unbounded levels");
    VecEnv::from_envs(envs, &c).expect("vec env")
}

/// Naive per-env GAE for a constant critic `c`: episodes of length `period` (0 = never ends).
fn expected_advantage(
    t_len: usize,
    period: usize,
    gamma: f64,
    lambda: f64,
    c: f64,
    bootstrap: bool,
) -> Vec<f64> {
    let mut a = vec![0.0; t_len];
    let mut next = 0.0;
    for t in (0..t_len).rev() {
        let done = period > 0 && (t + 1) % period == 0;
        let delta = if done && !bootstrap {
            1.0 - c
        } else {
            1.0 + gamma * c - c
        };
        let carry = if done { 0.0 } else { gamma * lambda * next };
        a[t] = delta + carry;
        next = a[t];
    }
    a
}

fn check_constant_critic(period: u32, truncate: bool, bootstrap: bool) {
    let (n, t_len, c) = (2usize, 8usize, 2.0f32);
    let gammas = vec![0.5, 0.9];
    let mut p = ppo(n, t_len);
    p.bootstrap_truncation = bootstrap;
    let mut trainer = Trainer::from_config(
        config(gammas.clone(), p),
        venv(n, period, truncate, 1),
        Device::flex(),
    )
    .expect("trainer");
    let constant = trainer.model().clone().with_constant_values(c);
    trainer.set_model(constant);
    trainer.update().expect("update");
    let r = trainer.rollout();
    let h = gammas.len();
    for (k, &g) in gammas.iter().enumerate() {
        let want = expected_advantage(
            t_len,
            period as usize,
            g,
            0.95,
            c as f64,
            bootstrap && truncate,
        );
        for (t, &want_t) in want.iter().enumerate().take(t_len) {
            for e in 0..n {
                let got = r.head_advantages[(t * n + e) * h + k] as f64;
                assert!(
                    (got - want_t).abs() < 1e-4,
                    "γ={g} t={t} env={e}: {got} vs {want_t}"
                );
                let ret = r.returns[(t * n + e) * h + k] as f64;
                assert!((ret - (want_t + c as f64)).abs() < 1e-4, "return = A + V");
            }
        }
    }
    // HRA-Avg combines by the plain mean (norm_adv off, so the policy sees it unchanged).
    for i in 0..t_len * n {
        let mean = (r.head_advantages[i * h] + r.head_advantages[i * h + 1]) / 2.0;
        assert!((r.combined[i] - mean).abs() < 1e-6);
        assert_eq!(r.policy_advantages[i], r.combined[i]);
    }
}

#[test]
fn constant_critic_without_dones() {
    check_constant_critic(0, false, false);
}

#[test]
fn constant_critic_with_terminations() {
    check_constant_critic(3, false, false);
    // Bootstrapping only affects truncations: terminations stay terminal.
    check_constant_critic(3, false, true);
}

#[test]
fn truncation_is_termination_by_default_and_bootstraps_when_asked() {
    // Truncated every 3 steps: default = the author's behaviour (terminal) ...
    check_constant_critic(3, true, false);
    // ... switch on = δ = r + γ·V(true final obs) with the trace still cut (algorithms.md §5.3).
    let boot = expected_advantage(8, 3, 0.9, 0.95, 2.0, true);
    let term = expected_advantage(8, 3, 0.9, 0.95, 2.0, false);
    assert!(
        (boot[2] - term[2]).abs() > 1.0,
        "the two modes differ at the truncation step"
    );
    check_constant_critic(3, true, true);
}

#[test]
fn standardisation_happens_once_over_the_whole_rollout() {
    let mut p = ppo(2, 8);
    p.norm_adv = true;
    let mut trainer = Trainer::from_config(
        config(vec![0.5, 0.9], p),
        venv(2, 3, false, 1),
        Device::flex(),
    )
    .expect("trainer");
    trainer.update().expect("update");
    let a = &trainer.rollout().policy_advantages;
    let mean = a.iter().map(|&x| x as f64).sum::<f64>() / a.len() as f64;
    let var = a.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / (a.len() - 1) as f64;
    assert!(
        mean.abs() < 1e-5 && (var.sqrt() - 1.0).abs() < 1e-3,
        "mean {mean} std {}",
        var.sqrt()
    );
}

#[test]
fn reward_one_forever_drives_each_head_to_its_horizon() {
    // V_i → 1/(1−γ_i): 2 for γ = 0.5, 5 for γ = 0.8. Value clipping (0.2 per update) is kept on,
    // so the heads need about 25 updates to travel to 5.
    let mut p = ppo(4, 32);
    p.learning_rate = 0.01;
    p.epochs = 4;
    p.minibatches = 4;
    let mut trainer = Trainer::from_config(
        config(vec![0.5, 0.8], p),
        venv(4, 0, false, 1),
        Device::flex(),
    )
    .expect("trainer");
    for _ in 0..70 {
        trainer.update().expect("update");
    }
    let v = trainer.values_of(&[1u8; 147], 1);
    assert!((v[0] - 2.0).abs() < 0.1, "γ=0.5 head: {} (want 2)", v[0]);
    assert!((v[1] - 5.0).abs() < 0.25, "γ=0.8 head: {} (want 5)", v[1]);
}

fn run_metrics(seed: u64, device: Device) -> Vec<UpdateMetrics> {
    let mut cfg = config(vec![0.9, 0.99], ppo(3, 10));
    cfg.seed = seed;
    cfg.ppo.norm_adv = true;
    cfg.ppo.reward_scaling.enabled = true;
    let mut trainer = Trainer::from_config(cfg, venv(3, 4, false, seed), device).expect("trainer");
    (0..3).map(|_| trainer.update().expect("update")).collect()
}

#[test]
fn same_seed_same_metrics_different_seed_different_metrics() {
    let a: Vec<String> = run_metrics(3, Device::flex())
        .iter()
        .map(|m| m.deterministic_fields())
        .collect();
    let b: Vec<String> = run_metrics(3, Device::flex())
        .iter()
        .map(|m| m.deterministic_fields())
        .collect();
    assert_eq!(a, b);
    let c: Vec<String> = run_metrics(4, Device::flex())
        .iter()
        .map(|m| m.deterministic_fields())
        .collect();
    assert_ne!(a, c);
}

#[test]
#[allow(deprecated)] // ndarray is deprecated upstream; supported on purpose.
fn trains_on_ndarray_and_agrees_with_flex_on_the_first_rollout() {
    // Same seed → same weights (host init) → the first rollout's losses agree closely.
    let f = run_metrics(5, Device::flex());
    let n = run_metrics(5, Device::ndarray());
    assert_eq!(f[0].episodes, n[0].episodes);
    assert!((f[0].value_loss - n[0].value_loss).abs() < 1e-3 * (1.0 + f[0].value_loss.abs()));
    assert!(
        n.iter()
            .all(|m| m.policy_loss.is_finite() && m.value_loss.is_finite())
    );
}
