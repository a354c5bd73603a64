//! Steps/s of every MiniGrid id, both observation modes, single env and VecEnv (1 and 2
//! threads), random actions with resets included (the same loops as `hra env bench`).
//!
//! `cargo bench -p hra-envs --bench minigrid_sps [-- STEPS]`

use hra_envs::{LevelSampler, ObsMode, VecEnvConfig, bench, minigrid};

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
            let single =
                bench::rates(|| bench::single_env(env.as_mut(), n, 0).expect("bench runs"));
            let vec = |threads| {
                let cfg = VecEnvConfig {
                    threads,
                    min_envs_per_thread: 1,
                    levels: LevelSampler::train(0, 0).expect("valid range"),
                    ..VecEnvConfig::new(id, mode, 64, 0)
                };
                bench::rates(|| bench::vec_env(&cfg, n).expect("bench runs"))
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
