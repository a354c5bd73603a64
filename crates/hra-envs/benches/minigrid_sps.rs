//! Steps/s of every MiniGrid id, both observation modes, single env and VecEnv (1 and 2
//! threads), random actions with resets included (the same loops as `hra env bench`).
//!
//! `cargo bench -p hra-envs --bench minigrid_sps [-- STEPS]`

use hra_envs::{LevelSampler, ObsMode, VecEnvConfig, bench, minigrid};

/// CPU seconds of this process so far (all threads), from `/proc/self/stat` (Linux; 0 elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    let Some(end) = stat.rfind(')') else {
        return 0.0;
    };
    let f: Vec<f64> = stat[end + 2..]
        .split_whitespace()
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    (f[11] + f[12]) / 100.0
}

/// Runs `f`, returning its steps/s per wall second and per CPU second.
fn rates(f: impl FnOnce() -> bench::BenchRun) -> (f64, f64) {
    let c0 = cpu_seconds();
    let run = f();
    let cpu = cpu_seconds() - c0;
    (run.steps_per_sec(), run.steps as f64 / cpu.max(1e-9))
}

fn main() {
    let steps: u64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(2_000_000);
    println!("steps/s per wall second (per CPU second in brackets); load: see `uptime`");
    println!(
        "{:<28} {:>8} {:>22} {:>22} {:>22} {:>9}",
        "env", "obs", "single", "vec x64 t=1", "vec x64 t=2", "reset µs"
    );
    for &id in minigrid::IDS {
        for (mode, name, n) in [
            (ObsMode::Symbolic, "symbolic", steps),
            (ObsMode::Rgb, "rgb", steps / 4),
        ] {
            let mut env = hra_envs::make(id, mode).expect("registered id");
            let single = rates(|| bench::single_env(env.as_mut(), n, 0).expect("bench runs"));
            let vec = |threads| {
                let cfg = VecEnvConfig {
                    threads,
                    min_envs_per_thread: 1,
                    levels: LevelSampler::train(0, 0).expect("valid range"),
                    ..VecEnvConfig::new(id, mode, 64, 0)
                };
                rates(|| bench::vec_env(&cfg, n).expect("bench runs"))
            };
            let (v1, v2) = (vec(1), vec(2));
            let reset = bench::reset_time(env.as_mut(), 2000, 0).expect("resets run");
            let cell = |(w, c): (f64, f64)| format!("{:.2}M ({:.2}M)", w / 1e6, c / 1e6);
            println!(
                "{:<28} {:>8} {:>22} {:>22} {:>22} {:>9.2}",
                id.trim_start_matches("MiniGrid-"),
                name,
                cell(single),
                cell(v1),
                cell(v2),
                reset.as_secs_f64() * 1e6
            );
        }
    }
}
