//! The random numbers of procgen: `std::mt19937` and procgen's `RandGen` on top of it.
//!
//! Procgen does not use the `std::uniform_*_distribution` classes; `RandGen` derives every value
//! from one raw 32-bit output with a modulo or a division, so the port below reproduces the C++
//! stream bit for bit on every platform.

/// The 32-bit Mersenne Twister, exactly as the C++ standard specifies `std::mt19937`.
#[derive(Clone)]
pub struct Mt19937 {
    state: [u32; Self::N],
    index: usize,
}

impl std::fmt::Debug for Mt19937 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mt19937")
            .field("index", &self.index)
            .finish_non_exhaustive()
    }
}

impl Default for Mt19937 {
    /// Seeded with the standard's default seed, 5489.
    fn default() -> Self {
        Self::new(Self::DEFAULT_SEED)
    }
}

impl Mt19937 {
    const N: usize = 624;
    const M: usize = 397;
    const MATRIX_A: u32 = 0x9908_b0df;
    const UPPER: u32 = 0x8000_0000;
    const LOWER: u32 = 0x7fff_ffff;
    /// `std::mt19937::default_seed`.
    pub const DEFAULT_SEED: u32 = 5489;

    /// A generator seeded like `std::mt19937(seed)`.
    pub fn new(seed: u32) -> Self {
        let mut rng = Self {
            state: [0; Self::N],
            index: Self::N,
        };
        rng.seed(seed);
        rng
    }

    /// Re-seeds like `std::mt19937::seed(seed)`.
    pub fn seed(&mut self, seed: u32) {
        self.state[0] = seed;
        for i in 1..Self::N {
            let prev = self.state[i - 1];
            self.state[i] = 1_812_433_253u32
                .wrapping_mul(prev ^ (prev >> 30))
                .wrapping_add(i as u32);
        }
        self.index = Self::N;
    }

    fn twist(&mut self) {
        for i in 0..Self::N {
            let y = (self.state[i] & Self::UPPER) | (self.state[(i + 1) % Self::N] & Self::LOWER);
            let mut next = self.state[(i + Self::M) % Self::N] ^ (y >> 1);
            if y & 1 != 0 {
                next ^= Self::MATRIX_A;
            }
            self.state[i] = next;
        }
        self.index = 0;
    }

    /// The next raw output (`operator()`).
    pub fn next_u32(&mut self) -> u32 {
        if self.index >= Self::N {
            self.twist();
        }
        let mut y = self.state[self.index];
        self.index += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^= y >> 18;
        y
    }
}

/// Procgen's `RandGen`: an `std::mt19937` with procgen's own ways of deriving numbers.
#[derive(Debug, Clone, Default)]
pub struct RandGen {
    mt: Mt19937,
    is_seeded: bool,
}

impl RandGen {
    /// A generator seeded with `seed` (C++ `RandGen::seed(int)`: the int's bits seed the twister).
    pub fn seeded(seed: i32) -> Self {
        let mut r = Self::default();
        r.seed(seed);
        r
    }

    /// Re-seeds the generator.
    pub fn seed(&mut self, seed: i32) {
        self.mt.seed(seed as u32);
        self.is_seeded = true;
    }

    /// Whether [`RandGen::seed`] was ever called (the C++ asserts this before every draw).
    pub fn is_seeded(&self) -> bool {
        self.is_seeded
    }

    fn raw(&mut self) -> u32 {
        debug_assert!(self.is_seeded, "procgen RandGen used before seeding");
        self.mt.next_u32()
    }

    /// `low + x % (high - low)`, the range taken as unsigned (C++ `randint(low, high)`).
    ///
    /// # Panics
    /// If `high == low` (a division by zero in the C++ too).
    pub fn randint(&mut self, low: i32, high: i32) -> i32 {
        let x = self.raw();
        let range = high.wrapping_sub(low) as u32;
        (low as u32).wrapping_add(x % range) as i32
    }

    /// `x % high` (C++ `randn`).
    ///
    /// # Panics
    /// If `high == 0`.
    pub fn randn(&mut self, high: i32) -> i32 {
        let x = self.raw();
        (x % high as u32) as i32
    }

    /// `x / 2^32` computed in double and rounded to float (C++ `rand01`); can round up to 1.0.
    pub fn rand01(&mut self) -> f32 {
        let x = self.raw();
        (f64::from(x) / (f64::from(u32::MAX) + 1.0)) as f32
    }

    /// `rand01() > 0.5`.
    pub fn randbool(&mut self) -> bool {
        self.rand01() > 0.5
    }

    /// `rand01() * (high - low) + low`, in float.
    pub fn randrange(&mut self, low: f32, high: f32) -> f32 {
        self.rand01() * (high - low) + low
    }

    /// The raw output reinterpreted as `int` (C++ `randint()` without arguments).
    pub fn randint_raw(&mut self) -> i32 {
        self.raw() as i32
    }

    /// `x` units dealt one by one into `n` random bins.
    pub fn partition(&mut self, x: i32, n: i32) -> Vec<i32> {
        let mut bins = vec![0; n.max(0) as usize];
        for _ in 0..x {
            let b = self.randn(n) as usize;
            bins[b] += 1;
        }
        bins
    }

    /// One element chosen uniformly (one draw).
    ///
    /// # Panics
    /// If `elems` is empty.
    pub fn choose_one(&mut self, elems: &[i32]) -> i32 {
        assert!(!elems.is_empty(), "choose_one of an empty list");
        elems[self.randn(elems.len() as i32) as usize]
    }

    /// `n` distinct elements, drawn one by one without replacement; all of them (no draws) if
    /// `n` is at least the length.
    pub fn choose_n(&mut self, elems: &[i32], n: i32) -> Vec<i32> {
        let mut rest = elems.to_vec();
        if n > elems.len() as i32 {
            return rest;
        }
        let mut chosen = Vec::with_capacity(n.max(0) as usize);
        while (chosen.len() as i32) < n {
            let i = self.randn(rest.len() as i32) as usize;
            chosen.push(rest.remove(i));
        }
        chosen
    }

    /// `k` distinct values in `0..n` by rejection.
    ///
    /// # Panics
    /// If `k > n`.
    pub fn simple_choose(&mut self, n: i32, k: i32) -> Vec<i32> {
        assert!(k <= n, "simple_choose needs k <= n");
        let mut chosen = Vec::with_capacity(k.max(0) as usize);
        for _ in 0..k {
            let mut next = self.randn(n);
            while chosen.contains(&next) {
                next = self.randn(n);
            }
            chosen.push(next);
        }
        chosen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mt19937_10000th_output_matches_the_standard() {
        let mut mt = Mt19937::default();
        let mut last = 0;
        for _ in 0..10_000 {
            last = mt.next_u32();
        }
        assert_eq!(last, 4_123_659_995);
    }

    #[test]
    fn rand01_of_seed_zero_matches_procgen() {
        // bg_pct_x of level 0 in every procgen trace
        let mut r = RandGen::seeded(0);
        assert_eq!(r.rand01(), 0.548_813_5_f32);
    }
}
