//! Throughput measurements behind `hra env bench` and `cargo bench -p hra-envs`: random actions
//! (uniform over all actions, from a [`SplitMix64`]), the observation written every step, and a
//! reset to the next level whenever an episode ends, so level generation is included (as in
//! minigrid.md §11's Python anchor).

use std::hint::black_box;
use std::time::{Duration, Instant};

use crate::{Env, EnvError, LevelSampler, SplitMix64, StepBuffers, VecEnv, VecEnvConfig};

/// What one measurement did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchRun {
    /// Env steps taken (all envs together).
    pub steps: u64,
    /// Episodes ended (each followed by a reset).
    pub episodes: u64,
    /// Wall-clock time.
    pub wall: Duration,
}

impl BenchRun {
    /// Env steps per wall-clock second.
    pub fn steps_per_sec(&self) -> f64 {
        self.steps as f64 / self.wall.as_secs_f64().max(1e-12)
    }
}

/// Steps one env `steps` times with random actions, observing every step and resetting to a new
/// train level (drawn from `seed`'s stream) whenever an episode ends.
pub fn single_env(env: &mut dyn Env, steps: u64, seed: u64) -> Result<BenchRun, EnvError> {
    let mut levels = LevelSampler::train(0, 0)?.stream(seed, 0);
    let mut actions = SplitMix64::new(seed ^ 0xA11C_E5ED);
    let num_actions = env.spec().num_actions as u64;
    let mut obs = vec![0u8; env.spec().obs_len()];
    env.try_reset(levels.next())?;
    env.observe(&mut obs);
    let mut episodes = 0;
    let start = Instant::now();
    for _ in 0..steps {
        let s = env.step(actions.below(num_actions) as usize);
        if s.done() {
            episodes += 1;
            env.try_reset(levels.next())?;
        }
        env.observe(&mut obs);
        black_box(&obs);
    }
    Ok(BenchRun {
        steps,
        episodes,
        wall: start.elapsed(),
    })
}

/// Steps a [`VecEnv`] built from `config` until at least `steps` env steps are done.
pub fn vec_env(config: &VecEnvConfig, steps: u64) -> Result<BenchRun, EnvError> {
    let mut venv = VecEnv::new(config)?;
    let n = venv.num_envs();
    let num_actions = venv.spec().num_actions as u64;
    let mut rng = SplitMix64::new(config.seed ^ 0xA11C_E5ED);
    let mut actions = vec![0usize; n];
    let mut buffers = StepBuffers::new(&venv);
    let iters = steps.div_ceil(n as u64);
    let mut episodes = 0;
    let start = Instant::now();
    for _ in 0..iters {
        for a in &mut actions {
            *a = rng.below(num_actions) as usize;
        }
        venv.step(&actions, buffers.out())?;
        episodes += venv.drain_episodes().count() as u64;
        black_box(&buffers.obs);
    }
    Ok(BenchRun {
        steps: iters * n as u64,
        episodes,
        wall: start.elapsed(),
    })
}

/// Mean time of `env.try_reset` (level or world generation) over `count` distinct levels.
pub fn reset_time(env: &mut dyn Env, count: u32, seed: u64) -> Result<Duration, EnvError> {
    let mut levels = LevelSampler::train(0, 0)?.stream(seed, 1);
    let start = Instant::now();
    for _ in 0..count {
        env.try_reset(levels.next())?;
    }
    Ok(start.elapsed() / count.max(1))
}

/// CPU seconds this process has used so far, all threads (Linux's `/proc/self/stat`, utime +
/// stime at `USER_HZ` = 100; `None` where it cannot be read).
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// Runs `f` and returns its steps per wall second and per CPU second of this process (0 when
/// the CPU time cannot be read).
pub fn rates(f: impl FnOnce() -> BenchRun) -> (f64, f64) {
    let before = process_cpu_seconds();
    let run = f();
    let per_cpu = match (before, process_cpu_seconds()) {
        (Some(a), Some(b)) if b > a => run.steps as f64 / (b - a),
        _ => 0.0,
    };
    (run.steps_per_sec(), per_cpu)
}
