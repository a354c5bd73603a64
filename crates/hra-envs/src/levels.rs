//! Level sampling for generalization experiments (Procgen's convention), and the small seed
//! stream every per-env random choice derives from.
//!
//! A *level* is the seed passed to [`Env::reset`](crate::Env::reset): for MiniGrid it is exactly
//! gymnasium's `reset(seed=level)`, so level `s` here is level `s` in Python (minigrid.md §9).
//!
//! - **train** `(start_level, num_levels)`: the fixed set `start_level .. start_level + num_levels`,
//!   sampled uniformly with replacement. `num_levels = 0` means unbounded: any seed in
//!   `start_level .. 2^63`.
//! - **test** `(start_level, num_levels)`: the levels of the matching train set's complement, so a
//!   test level is never a train level. For a bounded train set that is every `u64` outside
//!   `start_level .. start_level + num_levels`; for an unbounded one it is `2^63 .. 2^64`.
//!
//! Each env of a [`VecEnv`](crate::VecEnv) draws its levels from its own [`LevelStream`], a
//! [`SplitMix64`] whose state derives from `(run_seed, split, env_index)` only, so a run with the
//! same seed replays the same levels in every env, whatever the thread count.

use crate::EnvError;

/// First seed that an unbounded train set never uses (`2^63`); unbounded test sets start here.
pub const TEST_BASE: u64 = 1 << 63;

/// Which side of the train/test split a sampler draws from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LevelSplit {
    /// The fixed training levels.
    Train,
    /// Levels disjoint from the training levels.
    Test,
}

impl LevelSplit {
    fn tag(self) -> u64 {
        match self {
            Self::Train => 0x7472_6169_6e00_0000, // "train"
            Self::Test => 0x7465_7374_0000_0000,  // "test"
        }
    }
}

/// A set of levels (reset seeds) and how to draw from it. See the [module docs](self).
///
/// ```
/// use hra_envs::LevelSampler;
///
/// // Train on levels 0..200; test on the levels training can never draw.
/// let mut train = LevelSampler::train(0, 200)?.stream(1, 0); // run seed 1, env 0
/// let mut test = LevelSampler::test(0, 200)?.stream(1, 0);
/// for _ in 0..1000 {
///     assert!(train.next() < 200);
///     assert!(test.next() >= 200);
/// }
/// # Ok::<(), hra_envs::EnvError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct LevelSampler {
    start_level: u64,
    num_levels: u64,
    split: LevelSplit,
}

impl LevelSampler {
    /// Train levels `start_level .. start_level + num_levels` (`num_levels = 0`: unbounded, i.e.
    /// `start_level .. 2^63`). Errors if the range reaches past `2^63`.
    pub fn train(start_level: u64, num_levels: u64) -> Result<Self, EnvError> {
        Self::new(start_level, num_levels, LevelSplit::Train)
    }

    /// The test levels matching `train(start_level, num_levels)`: every seed the train set can
    /// never draw. Errors where `train` would.
    pub fn test(start_level: u64, num_levels: u64) -> Result<Self, EnvError> {
        Self::new(start_level, num_levels, LevelSplit::Test)
    }

    /// `train` or `test` by `split`.
    pub fn new(start_level: u64, num_levels: u64, split: LevelSplit) -> Result<Self, EnvError> {
        let end = start_level.checked_add(num_levels);
        if start_level >= TEST_BASE || end.is_none_or(|e| e > TEST_BASE) {
            return Err(EnvError::InvalidConfig(format!(
                "levels start_level={start_level} num_levels={num_levels} reach past 2^63; \
                 train levels must lie in 0..2^63"
            )));
        }
        Ok(Self {
            start_level,
            num_levels,
            split,
        })
    }

    /// The sampler for the other side of the split, with the same range.
    pub fn complement(&self) -> Self {
        let split = match self.split {
            LevelSplit::Train => LevelSplit::Test,
            LevelSplit::Test => LevelSplit::Train,
        };
        Self { split, ..*self }
    }

    /// First train level.
    pub fn start_level(&self) -> u64 {
        self.start_level
    }

    /// Number of train levels (0 = unbounded).
    pub fn num_levels(&self) -> u64 {
        self.num_levels
    }

    /// Train or test.
    pub fn split(&self) -> LevelSplit {
        self.split
    }

    /// Whether `seed` belongs to this set.
    pub fn contains(&self, seed: u64) -> bool {
        let in_train = if self.num_levels == 0 {
            seed >= self.start_level && seed < TEST_BASE
        } else {
            seed >= self.start_level && seed - self.start_level < self.num_levels
        };
        match self.split {
            LevelSplit::Train => in_train,
            LevelSplit::Test if self.num_levels == 0 => seed >= TEST_BASE,
            LevelSplit::Test => !in_train,
        }
    }

    /// Draws one level uniformly from the set.
    pub fn sample(&self, rng: &mut SplitMix64) -> u64 {
        match (self.split, self.num_levels) {
            (LevelSplit::Train, 0) => self.start_level + rng.below(TEST_BASE - self.start_level),
            (LevelSplit::Train, n) => self.start_level + rng.below(n),
            (LevelSplit::Test, 0) => TEST_BASE + rng.below(TEST_BASE),
            (LevelSplit::Test, n) => {
                // Uniform over the 2^64 - n seeds outside the train range: draw from
                // 0 .. 2^64 - n and skip over the train range.
                let v = rng.below_or_full(n.wrapping_neg());
                if v >= self.start_level { v + n } else { v }
            }
        }
    }

    /// The level stream of env `env_index` in a run seeded with `run_seed`.
    pub fn stream(&self, run_seed: u64, env_index: u64) -> LevelStream {
        let state = mix64(
            mix64(run_seed ^ self.split.tag()) ^ env_index.wrapping_mul(0x9E37_79B9_7F4A_7C15),
        );
        LevelStream {
            sampler: *self,
            rng: SplitMix64::new(state),
        }
    }
}

/// One env's sequence of levels: [`LevelSampler::sample`] driven by its own [`SplitMix64`].
#[derive(Debug, Clone)]
pub struct LevelStream {
    sampler: LevelSampler,
    rng: SplitMix64,
}

impl LevelStream {
    /// The next level to reset to.
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> u64 {
        self.sampler.sample(&mut self.rng)
    }

    /// The sampler this stream draws from.
    pub fn sampler(&self) -> &LevelSampler {
        &self.sampler
    }

    /// The stream's position (its generator state), for checkpoints.
    pub fn position(&self) -> u64 {
        self.rng.state
    }

    /// Moves the stream to a saved [`position`](Self::position).
    pub fn set_position(&mut self, position: u64) {
        self.rng.state = position;
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): `state += 0x9E3779B97F4A7C15`, then the `mix64`
/// finaliser. Tiny, fast, and good enough for seed derivation and random benchmark actions; not
/// used by any level generator (those use the numpy-compatible RNG of minigrid.md §9).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A stream starting from `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix64(self.state)
    }

    /// Uniform in `0..n` (`n > 0`), unbiased (Lemire's multiply-shift with rejection).
    #[inline]
    pub fn below(&mut self, n: u64) -> u64 {
        debug_assert!(n > 0, "SplitMix64::below needs n > 0");
        let mut m = u128::from(self.next_u64()) * u128::from(n);
        if (m as u64) < n {
            let threshold = n.wrapping_neg() % n;
            while (m as u64) < threshold {
                m = u128::from(self.next_u64()) * u128::from(n);
            }
        }
        (m >> 64) as u64
    }

    /// Like [`below`](Self::below), with `n = 0` meaning the full range `0..2^64`.
    fn below_or_full(&mut self, n: u64) -> u64 {
        if n == 0 {
            self.next_u64()
        } else {
            self.below(n)
        }
    }
}

/// The SplitMix64 / Stafford "mix13" finaliser.
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_reference_vector() {
        // Reference values of SplitMix64 seeded with 0 (Vigna's splitmix64.c).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(r.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn below_is_in_range_and_hits_every_value() {
        let mut r = SplitMix64::new(7);
        let mut seen = [0u32; 5];
        for _ in 0..1000 {
            seen[r.below(5) as usize] += 1;
        }
        assert!(seen.iter().all(|&c| c > 150), "{seen:?}");
    }

    #[test]
    fn bounded_train_draws_exactly_its_range() {
        let s = LevelSampler::train(10, 4).unwrap();
        let mut seen = [false; 4];
        let mut r = SplitMix64::new(1);
        for _ in 0..200 {
            let l = s.sample(&mut r);
            assert!((10..14).contains(&l));
            assert!(s.contains(l));
            seen[(l - 10) as usize] = true;
        }
        assert_eq!(seen, [true; 4]);
    }

    #[test]
    fn test_split_is_disjoint_from_train() {
        for (start, n) in [(0, 200), (5, 3), (0, 0), (1000, 0), (0, 1)] {
            let train = LevelSampler::train(start, n).unwrap();
            let test = LevelSampler::test(start, n).unwrap();
            assert_eq!(train.complement(), test);
            let mut r = SplitMix64::new(start ^ n);
            for _ in 0..2000 {
                let t = test.sample(&mut r);
                assert!(
                    !train.contains(t),
                    "test level {t} is a train level of {train:?}"
                );
                assert!(test.contains(t));
                let l = train.sample(&mut r);
                assert!(train.contains(l) && !test.contains(l));
            }
        }
    }

    #[test]
    fn test_split_skips_the_train_range() {
        // Tiny train range at 0: test draws must all be >= n.
        let test = LevelSampler::test(0, 3).unwrap();
        let mut r = SplitMix64::new(3);
        assert!((0..1000).all(|_| test.sample(&mut r) >= 3));
    }

    #[test]
    fn ranges_past_2_pow_63_are_rejected() {
        assert!(LevelSampler::train(TEST_BASE, 0).is_err());
        assert!(LevelSampler::train(TEST_BASE - 2, 3).is_err());
        assert!(LevelSampler::train(u64::MAX, 2).is_err());
        assert!(LevelSampler::train(TEST_BASE - 3, 3).is_ok());
    }

    #[test]
    fn streams_depend_on_run_seed_env_index_and_split() {
        let s = LevelSampler::train(0, 0).unwrap();
        let draw = |mut st: LevelStream| (0..4).map(|_| st.next()).collect::<Vec<_>>();
        let a = draw(s.stream(1, 0));
        assert_eq!(a, draw(s.stream(1, 0)), "same inputs, same stream");
        assert_ne!(a, draw(s.stream(2, 0)));
        assert_ne!(a, draw(s.stream(1, 1)));
        let t = LevelSampler::train(0, 0).unwrap().complement();
        assert_ne!(a, draw(t.stream(1, 0)));
    }
}
