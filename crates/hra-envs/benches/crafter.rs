//! Crafter throughput (issue target: ≥ 175k env steps/s per core with the RGB observation, i.e.
//! ≥ 200× Python crafter's 874 steps per CPU-second, and world generation under 2 ms against
//! Python's 0.86 CPU-s; crafter.md §17).
//!
//! `cargo bench -p hra-envs --bench crafter [-- STEPS]` prints, for one env on one thread with
//! uniformly random actions:
//! * step + observe only (resets excluded from the timing, as crafter.md §17's "step() only"),
//!   RGB and symbolic, and the RGB render alone at day, dusk and night;
//! * step + observe with resets included (random-agent episodes);
//! * the mean world-generation (reset) time.
//!
//! Rates are per wall second and per CPU second of the benchmarking thread (nanosecond run time
//! from `/proc/thread-self/schedstat`), so a machine shared with other jobs still gives a fair
//! per-core number in the CPU column.

use std::hint::black_box;
use std::time::{Duration, Instant};

use hra_envs::crafter::rules::daylight;
use hra_envs::crafter::{Crafter, CrafterConfig, Rng};
use hra_envs::{Env, ObsMode};

/// Python crafter 1.8.3, step() only, per CPU-second (crafter.md §17).
const PY_STEPS_PER_CPU_S: f64 = 874.0;
/// Python crafter 1.8.3, one reset (world generation), CPU-seconds (crafter.md §17).
const PY_RESET_CPU_S: f64 = 0.856;

/// CPU seconds this thread has run so far (Linux schedstat, ns resolution; 0 elsewhere).
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| {
            s.split_whitespace()
                .next()
                .and_then(|ns| ns.parse::<f64>().ok())
        })
        .map_or(0.0, |ns| ns * 1e-9)
}

/// Steps with random actions; returns (timed steps, timed wall, timed CPU). When an episode
/// ends the env is reset, inside the timing only if `time_resets`.
fn run(obs: ObsMode, steps: u64, time_resets: bool) -> (u64, Duration, f64) {
    let mut env = Crafter::new(CrafterConfig {
        obs,
        ..CrafterConfig::default()
    });
    let mut rng = Rng::new(7);
    let mut buf = vec![0u8; env.spec().obs_len()];
    let mut seed = 0;
    env.reset(seed);
    let (mut wall, mut cpu) = (Duration::ZERO, 0.0);
    let mut done_steps = 0;
    while done_steps < steps {
        let (t0, c0) = (Instant::now(), cpu_seconds());
        let chunk = 2000.min(steps - done_steps);
        let mut ended = false;
        let mut k = 0;
        while k < chunk {
            let s = env.step(rng.below(17) as usize);
            env.observe(&mut buf);
            black_box(&buf);
            k += 1;
            if s.done() {
                if time_resets {
                    seed += 1;
                    env.reset(seed);
                } else {
                    ended = true;
                    break;
                }
            }
        }
        wall += t0.elapsed();
        cpu += cpu_seconds() - c0;
        done_steps += k;
        if ended {
            seed += 1;
            env.reset(seed);
        }
    }
    (done_steps, wall, cpu)
}

/// Prints a row; returns steps per CPU-second (per wall second where CPU time is unavailable).
fn report(label: &str, (steps, wall, cpu): (u64, Duration, f64)) -> f64 {
    let per_wall = steps as f64 / wall.as_secs_f64();
    let per_cpu = if cpu > 0.0 {
        steps as f64 / cpu
    } else {
        f64::NAN
    };
    println!("{label:<44} {steps:>9} steps {per_wall:>10.0} steps/s {per_cpu:>10.0} steps/CPU-s");
    if per_cpu.is_finite() {
        per_cpu
    } else {
        per_wall
    }
}

fn main() {
    let steps: u64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    println!("crafter bench: one env, one thread, uniformly random actions, observe every step");
    let rgb = report(
        "step + RGB observe (resets excluded)",
        run(ObsMode::Rgb, steps, false),
    );
    report(
        "step + symbolic observe (resets excluded)",
        run(ObsMode::Symbolic, steps, false),
    );
    report(
        "step + RGB observe (resets included)",
        run(ObsMode::Rgb, steps / 4, true),
    );

    // The RGB render alone, by daylight.
    let mut env = Crafter::new(CrafterConfig::default());
    env.reset(3);
    let mut buf = vec![0u8; env.spec().obs_len()];
    for (name, step) in [
        ("day (t = 60)", 60u32),
        ("dusk (t = 150)", 150),
        ("night (t = 210)", 210),
    ] {
        env.world_mut().step = step;
        env.world_mut().daylight = daylight(step);
        let n = 200_000;
        let (t0, c0) = (Instant::now(), cpu_seconds());
        for _ in 0..n {
            env.observe(&mut buf);
            black_box(&buf);
        }
        let wall_us = t0.elapsed().as_secs_f64() * 1e6 / n as f64;
        let cpu_us = (cpu_seconds() - c0) * 1e6 / n as f64;
        println!("RGB observe alone, {name:<16} {wall_us:>8.3} µs wall {cpu_us:>8.3} µs CPU");
    }

    // World generation.
    let resets = 500;
    let (t0, c0) = (Instant::now(), cpu_seconds());
    for s in 0..resets {
        env.reset(10_000 + s);
        black_box(env.world());
    }
    let wall_ms = t0.elapsed().as_secs_f64() * 1e3 / resets as f64;
    let cpu_ms = (cpu_seconds() - c0) * 1e3 / resets as f64;
    println!("world generation (reset): {wall_ms:.3} ms wall, {cpu_ms:.3} ms CPU per world");
    let gen_ms = if cpu_ms > 0.0 { cpu_ms } else { wall_ms };
    println!(
        "vs Python crafter 1.8.3, per CPU-second: step+RGB {:.0}x (874 steps/CPU-s), world generation {:.0}x (856 ms)",
        rgb / PY_STEPS_PER_CPU_S,
        PY_RESET_CPU_S * 1e3 / gen_ms
    );
}
