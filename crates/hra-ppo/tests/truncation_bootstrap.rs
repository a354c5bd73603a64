//! Time-limit bootstrapping through the real trainer, with a test that can fail.
//!
//! Each env counts its steps since reset and shows the count (and its own index) in every pixel,
//! so the observation at a truncation — the true final observation — differs from the auto-reset
//! observation the vector env hands back in its place, and the observations of different env
//! rows differ from each other. The critic is the freshly initialised network, whose value
//! depends on the observation. The trainer's per-head advantages and λ-returns must equal
//! hra-core's, computed here with the values of observations this test builds itself from the
//! env's rules: `V(obs_t)`, `V(obs_T)` for the bootstrap row and `V(true final obs)` where an
//! episode was truncated (docs/algorithms.md §5.3). A trainer that bootstrapped from the
//! auto-reset observation, or from another env's row, gives different advantages.

use burn::prelude::*;
use hra_core::{GaeInputs, multi_head_gae};
use hra_envs::{Env, EnvSpec, LevelSampler, ObsMode, Step, VecEnv, VecEnvConfig};
use hra_nets::NetConfig;
use hra_ppo::{AdvantageConfig, PpoConfig, RewardScaling, Trainer, TrainerConfig};

const SHAPE: [usize; 3] = [7, 7, 3];
const OBS_LEN: usize = 7 * 7 * 3;
/// Env `i` is truncated every `PERIODS[i]` steps (never terminated).
const PERIODS: [u32; 3] = [3, 4, 5];
const T: usize = 8;

/// The observation of env `index` after `count` steps since its reset.
fn observation(index: usize, count: u32, out: &mut [u8]) {
    for (k, px) in out.chunks_exact_mut(3).enumerate() {
        px[0] = (40 * count) as u8; // count ≤ 5: at most 200
        px[1] = (60 * index + 10) as u8;
        px[2] = ((k * 11) % 97) as u8;
    }
}

/// Counts steps; truncated when the count reaches its period; reward 0.25 · count.
struct Counter {
    spec: EnvSpec,
    index: usize,
    period: u32,
    count: u32,
}

impl Env for Counter {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, _seed: u64) {
        self.count = 0;
    }
    fn step(&mut self, _action: usize) -> Step {
        self.count += 1;
        Step {
            reward: 0.25 * f64::from(self.count),
            terminated: false,
            truncated: self.count == self.period,
        }
    }
    fn observe(&self, out: &mut [u8]) {
        observation(self.index, self.count, out);
    }
}

fn vec_env() -> VecEnv {
    let spec = EnvSpec {
        id: "Test-Counter-v0".into(),
        num_actions: 3,
        obs_shape: SHAPE,
        max_episode_steps: *PERIODS.iter().max().expect("periods"),
    };
    let envs: Vec<Box<dyn Env>> = PERIODS
        .iter()
        .enumerate()
        .map(|(index, &period)| {
            Box::new(Counter {
                spec: spec.clone(),
                index,
                period,
                count: 0,
            }) as Box<dyn Env>
        })
        .collect();
    let mut c = VecEnvConfig::new("Test-Counter-v0", ObsMode::Symbolic, PERIODS.len(), 3);
    c.levels = LevelSampler::train(0, 0).expect("unbounded levels");
    VecEnv::from_envs(envs, &c).expect("vec env")
}

fn trainer(bootstrap_truncation: bool, gammas: Vec<f64>) -> Trainer {
    let ppo = PpoConfig {
        num_envs: PERIODS.len(),
        num_steps: T,
        epochs: 1,
        minibatches: 1,
        norm_adv: false,
        bootstrap_truncation,
        reward_scaling: RewardScaling {
            enabled: false,
            ..PpoConfig::default().reward_scaling
        },
        ..PpoConfig::default()
    };
    let defaults = TrainerConfig::default();
    let cfg = TrainerConfig {
        seed: 11,
        total_steps: 1_000,
        ppo,
        advantage: AdvantageConfig {
            gammas,
            ..AdvantageConfig::default()
        },
        net: NetConfig {
            obs_scale: 1.0 / 255.0, // the observations use the whole byte range
            ..defaults.net
        },
        episode_window: 10,
    };
    Trainer::from_config(cfg, vec_env(), Device::flex()).expect("trainer")
}

/// What the rollout must hold, from the env's rules alone: the observation the policy acted on
/// at every `(t, n)`, the observation after the last step, and the true final observation of
/// every truncation.
struct Expected {
    obs: Vec<u8>,         // [T, N, OBS_LEN]
    last_obs: Vec<u8>,    // [N, OBS_LEN]
    rewards: Vec<f32>,    // [T, N]
    truncated: Vec<bool>, // [T, N]
    final_obs: Vec<u8>,   // [T, N, OBS_LEN], zeros where not truncated
}

fn expected_rollout() -> Expected {
    let n = PERIODS.len();
    let mut e = Expected {
        obs: vec![0; T * n * OBS_LEN],
        last_obs: vec![0; n * OBS_LEN],
        rewards: vec![0.0; T * n],
        truncated: vec![false; T * n],
        final_obs: vec![0; T * n * OBS_LEN],
    };
    for (i, &period) in PERIODS.iter().enumerate() {
        let mut count = 0;
        for t in 0..T {
            let at = (t * n + i) * OBS_LEN;
            observation(i, count, &mut e.obs[at..at + OBS_LEN]);
            count += 1;
            e.rewards[t * n + i] = 0.25 * count as f32;
            if count == period {
                e.truncated[t * n + i] = true;
                observation(i, count, &mut e.final_obs[at..at + OBS_LEN]);
                count = 0; // auto-reset
            }
        }
        observation(i, count, &mut e.last_obs[i * OBS_LEN..(i + 1) * OBS_LEN]);
    }
    e
}

fn assert_close(got: &[f32], want: &[f32], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (k, (&g, &w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-5 * (1.0 + w.abs()),
            "{what}[{k}]: trainer {g} vs expected {w}"
        );
    }
}

fn check(bootstrap_truncation: bool) {
    let gammas = vec![0.8, 0.9, 0.99];
    let h = gammas.len();
    let n = PERIODS.len();
    let mut trainer = trainer(bootstrap_truncation, gammas.clone());
    let critic = trainer.model().clone();
    trainer.update().expect("update");
    // Values as the rollout's (pre-update) network gives them.
    trainer.set_model(critic);
    let r = trainer.rollout();
    let e = expected_rollout();

    assert_eq!(r.obs, e.obs, "the policy acted on the env's observations");
    assert_eq!(r.rewards, e.rewards);
    assert_eq!(r.truncated, e.truncated);
    assert!(r.terminated.iter().all(|&d| !d));
    assert!(e.truncated.iter().filter(|&&d| d).count() >= 5);

    let mut values = trainer.values_of(&e.obs, T * n);
    values.extend(trainer.values_of(&e.last_obs, n));
    assert_close(&r.values, &values, "values [T+1, N, H]");

    let all_final = trainer.values_of(&e.final_obs, T * n);
    let mut final_values = vec![0.0f32; T * n * h];
    let mut reset_values = vec![0.0f32; T * n * h];
    for b in 0..T * n {
        if e.truncated[b] {
            final_values[b * h..(b + 1) * h].copy_from_slice(&all_final[b * h..(b + 1) * h]);
            // What the vector env shows in place of the final observation: the reset one.
            let next = if b + n < T * n {
                &values[(b + n) * h..(b + n + 1) * h]
            } else {
                &values[T * n * h + (b % n) * h..T * n * h + (b % n + 1) * h]
            };
            reset_values[b * h..(b + 1) * h].copy_from_slice(next);
        }
    }
    // The test has teeth only if the final and the reset observations' values differ.
    let gap = final_values
        .iter()
        .zip(&reset_values)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(
        gap > 1e-3,
        "V(final obs) and V(reset obs) must differ for this test to discriminate (max gap {gap})"
    );

    let never_terminated = vec![false; T * n];
    let inputs = GaeInputs {
        num_envs: n,
        gammas: &gammas,
        lambda: 0.95,
        rewards: &e.rewards,
        terminated: &never_terminated,
        truncated: &e.truncated,
        values: &values,
        final_values: bootstrap_truncation.then_some(&final_values[..]),
    };
    let mut advantages = vec![0.0f32; T * n * h];
    let mut returns = vec![0.0f32; T * n * h];
    multi_head_gae(&inputs, &mut advantages, &mut returns);
    assert_close(&r.head_advantages, &advantages, "per-head advantages");
    assert_close(&r.returns, &returns, "per-head λ-returns");

    if bootstrap_truncation {
        // And a trainer that bootstrapped from the auto-reset observation would be caught.
        let wrong = GaeInputs {
            final_values: Some(&reset_values),
            ..inputs
        };
        let mut wrong_adv = vec![0.0f32; T * n * h];
        multi_head_gae(&wrong, &mut wrong_adv, &mut returns);
        let differs = wrong_adv
            .iter()
            .zip(&r.head_advantages)
            .any(|(a, b)| (a - b).abs() > 1e-3 * (1.0 + b.abs()));
        assert!(
            differs,
            "bootstrapping from the reset observation is distinguishable"
        );
    }
}

#[test]
fn truncations_bootstrap_from_the_true_final_observation_of_their_own_env() {
    check(true);
}

#[test]
fn truncations_are_terminal_when_bootstrapping_is_off() {
    check(false);
}
