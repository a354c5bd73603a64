//! Procgen throughput with the 64 × 64 RGB observation (procgen itself: about 20–34k steps per
//! CPU-second with RGB): every registered procgen id, one env and a VecEnv of 64 envs on one
//! thread (the measure), random actions, observation every step, resets included (the
//! same loops as `hra env bench`); plus the observation render alone and the reset time.
//!
//! `cargo bench -p hra-envs --bench procgen [-- STEPS]`

use std::hint::black_box;
use std::time::Instant;

use hra_envs::procgen::env_ids;
use hra_envs::{Env, LevelSampler, ObsMode, SplitMix64, VecEnvConfig, bench};

/// Mean time of one `observe` in µs, over frames of a random-action rollout.
fn observe_us(env: &mut dyn Env) -> f64 {
    let mut buf = vec![0u8; env.spec().obs_len()];
    let mut rng = SplitMix64::new(4);
    env.reset(1);
    let (mut total, mut n) = (0.0, 0u32);
    for _ in 0..2000 {
        if env.step(rng.below(15) as usize).done() {
            env.reset(u64::from(n) + 2);
        }
        let t0 = Instant::now();
        for _ in 0..20 {
            env.observe(&mut buf);
            black_box(&buf);
        }
        total += t0.elapsed().as_secs_f64() / 20.0;
        n += 1;
    }
    total * 1e6 / f64::from(n)
}

fn main() {
    let steps: u64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    println!("procgen, RGB 64x64: steps/s per wall second (per CPU second in brackets)");
    println!(
        "{:<26} {:>22} {:>22} {:>11} {:>9}",
        "env", "single", "vec x64 t=1", "observe µs", "reset µs"
    );
    for &id in env_ids() {
        let mut env = hra_envs::make(id, ObsMode::Rgb).expect("registered id");
        let single =
            bench::rates(|| bench::single_env(env.as_mut(), steps, 0).expect("bench runs"));
        let cfg = VecEnvConfig {
            threads: 1,
            min_envs_per_thread: 1,
            levels: LevelSampler::train(0, 0).expect("valid range"),
            ..VecEnvConfig::new(id, ObsMode::Rgb, 64, 0)
        };
        let vec = bench::rates(|| bench::vec_env(&cfg, steps).expect("bench runs"));
        let obs = observe_us(env.as_mut());
        let reset = bench::reset_time(env.as_mut(), 2000, 0).expect("resets run");
        let cell = |(w, c): (f64, f64)| format!("{:.0}k ({:.0}k)", w / 1e3, c / 1e3);
        println!(
            "{:<26} {:>22} {:>22} {:>11.2} {:>9.2}",
            id,
            cell(single),
            cell(vec),
            obs,
            reset.as_secs_f64() * 1e6
        );
    }
}
