//! Which level seed each episode plays (`vecgame.cpp` and `Game::reset`).
//!
//! A `VecGame` seeds one `RandGen` with `rand_seed` and hands the k-th raw output of it to the
//! k-th game as the seed of that game's own level-seed generator. Every episode start then draws
//! `start_level + x % num_levels` from the game's generator (`num_levels == 0`: any seed in
//! `0..i32::MAX`).

use super::rng::RandGen;

/// The level-seed stream of one game of a `VecGame`.
#[derive(Debug, Clone)]
pub struct LevelSeeder {
    stream: RandGen,
    low: i32,
    high: i32,
}

impl LevelSeeder {
    /// The stream of game number `env_index` of a `VecGame` built with these options.
    ///
    /// `start_level + num_levels` must fit an `i32` (checked by `ProcgenOptions::validate`).
    pub fn new(rand_seed: u32, num_levels: u32, start_level: u32, env_index: u32) -> Self {
        let mut vec_gen = RandGen::seeded(rand_seed as i32);
        let mut game_seed = 0;
        for _ in 0..=env_index {
            game_seed = vec_gen.randint_raw();
        }
        let (low, high) = if num_levels == 0 {
            (0, i32::MAX)
        } else {
            (start_level as i32, (start_level + num_levels) as i32)
        };
        Self {
            stream: RandGen::seeded(game_seed),
            low,
            high,
        }
    }

    /// The seed of the next level (one draw).
    pub fn next_seed(&mut self) -> i32 {
        self.stream.randint(self.low, self.high)
    }

    /// The half-open range `low..high` of the seeds this stream draws.
    pub fn range(&self) -> (i32, i32) {
        (self.low, self.high)
    }
}
