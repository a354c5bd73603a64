//! numpy-compatible RNG: `Generator(PCG64(SeedSequence(seed))).integers(lo, hi)` (minigrid.md §9).
//!
//! gymnasium's `reset(seed=s)` sets `np_random = Generator(PCG64(SeedSequence(s)))`, and the
//! MiniGrid level generators only ever call `integers(lo, hi)` with `hi - lo <= 2^32`, so these
//! three pieces are all it takes for `reset(seed)` to build Python's level, draw for draw.

/// numpy's `SeedSequence` (pool size 4, u32 arithmetic) reduced to what PCG64 needs
/// (minigrid.md §9.1).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SeedSequence {
    pool: [u32; 4],
}

const INIT_A: u32 = 0x43B0_D7E5;
const MULT_A: u32 = 0x931E_8875;
const INIT_B: u32 = 0x8B51_F9DD;
const MULT_B: u32 = 0x58F3_8DED;
const MIX_MULT_L: u32 = 0xCA01_F9DD;
const MIX_MULT_R: u32 = 0x4973_F715;
const XSHIFT: u32 = 16;

impl SeedSequence {
    /// `SeedSequence(seed)`: the entropy words are the little-endian u32 limbs of `seed`
    /// (`0` gives `[0]`).
    pub fn new(seed: u64) -> Self {
        let lo = seed as u32;
        let hi = (seed >> 32) as u32;
        let entropy: &[u32] = if hi == 0 { &[lo] } else { &[lo, hi] };
        let mut hash_const = INIT_A;
        let mut hashmix = |mut value: u32| {
            value ^= hash_const;
            hash_const = hash_const.wrapping_mul(MULT_A);
            value = value.wrapping_mul(hash_const);
            value ^ (value >> XSHIFT)
        };
        let mix = |x: u32, y: u32| {
            let r = MIX_MULT_L
                .wrapping_mul(x)
                .wrapping_sub(MIX_MULT_R.wrapping_mul(y));
            r ^ (r >> XSHIFT)
        };
        let mut pool = [0u32; 4];
        for (i, p) in pool.iter_mut().enumerate() {
            *p = hashmix(entropy.get(i).copied().unwrap_or(0));
        }
        for src in 0..4 {
            for dst in 0..4 {
                if src != dst {
                    let h = hashmix(pool[src]);
                    pool[dst] = mix(pool[dst], h);
                }
            }
        }
        // Entropy beyond the pool size (never more than 2 words for a u64 seed, so never here;
        // kept for fidelity with numpy's mix_entropy).
        for &word in entropy.iter().skip(4) {
            for p in &mut pool {
                let h = hashmix(word);
                *p = mix(*p, h);
            }
        }
        Self { pool }
    }

    /// The mixed entropy pool.
    pub fn pool(&self) -> [u32; 4] {
        self.pool
    }

    /// `generate_state(4, np.uint64)`.
    pub fn generate_state_u64x4(&self) -> [u64; 4] {
        let mut hash_const = INIT_B;
        let mut words = [0u32; 8];
        for (i, w) in words.iter_mut().enumerate() {
            let mut v = self.pool[i % 4] ^ hash_const;
            hash_const = hash_const.wrapping_mul(MULT_B);
            v = v.wrapping_mul(hash_const);
            *w = v ^ (v >> XSHIFT);
        }
        let mut out = [0u64; 4];
        for (k, o) in out.iter_mut().enumerate() {
            *o = u64::from(words[2 * k]) | (u64::from(words[2 * k + 1]) << 32);
        }
        out
    }
}

const PCG_MULT: u128 = 0x2360_ED05_1FC6_5DA4_4385_DF64_9FCC_F645;

/// numpy's `PCG64` (XSL-RR 128/64) with its buffered `next_uint32` and the `integers` Lemire
/// sampler of `Generator` (minigrid.md §9.2–3).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NumpyRng {
    state: u128,
    inc: u128,
    /// High half of the last u64, handed out by the next `next_u32`.
    buffered: Option<u32>,
}

impl NumpyRng {
    /// `Generator(PCG64(SeedSequence(seed)))`, i.e. gymnasium's `np_random` after `reset(seed)`.
    pub fn from_seed(seed: u64) -> Self {
        let v = SeedSequence::new(seed).generate_state_u64x4();
        let initstate = (u128::from(v[0]) << 64) | u128::from(v[1]);
        let initseq = (u128::from(v[2]) << 64) | u128::from(v[3]);
        let mut rng = Self {
            state: 0,
            inc: (initseq << 1) | 1,
            buffered: None,
        };
        rng.step();
        rng.state = rng.state.wrapping_add(initstate);
        rng.step();
        rng
    }

    #[inline]
    fn step(&mut self) {
        self.state = self.state.wrapping_mul(PCG_MULT).wrapping_add(self.inc);
    }

    /// Raw 128-bit state (for tests against numpy's `bit_generator.state`).
    pub fn state(&self) -> u128 {
        self.state
    }

    /// `PCG64.random_raw()`: step, then the XSL-RR output.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.step();
        let hi = (self.state >> 64) as u64;
        let lo = self.state as u64;
        (hi ^ lo).rotate_right((self.state >> 122) as u32)
    }

    /// numpy's `next_uint32`: the low half of a fresh u64, the high half buffered for the next
    /// call (the buffer persists across `integers` calls).
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        if let Some(v) = self.buffered.take() {
            return v;
        }
        let v = self.next_u64();
        self.buffered = Some((v >> 32) as u32);
        v as u32
    }

    /// `Generator.integers(lo, hi)` (hi exclusive) for `0 < hi - lo <= 2^32`. A range of one value
    /// returns `lo` without drawing, as numpy does.
    ///
    /// # Panics
    /// If `hi <= lo` or `hi - lo > 2^32` (numpy raises; MiniGrid never asks for either).
    pub fn integers(&mut self, lo: i64, hi: i64) -> i64 {
        assert!(hi > lo, "integers({lo}, {hi}): empty range");
        let rng = (hi - lo - 1) as u64;
        assert!(
            rng <= u64::from(u32::MAX),
            "integers({lo}, {hi}): range over 2^32"
        );
        if rng == 0 {
            return lo;
        }
        let rng = rng as u32;
        if rng == u32::MAX {
            return lo + i64::from(self.next_u32());
        }
        let excl = rng + 1;
        let mut m = u64::from(self.next_u32()) * u64::from(excl);
        let mut leftover = m as u32;
        if leftover < excl {
            let threshold = (u32::MAX - rng) % excl;
            while leftover < threshold {
                m = u64::from(self.next_u32()) * u64::from(excl);
                leftover = m as u32;
            }
        }
        lo + (m >> 32) as i64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_zero_check_values_of_the_spec() {
        // minigrid.md §9 "Check values".
        assert_eq!(
            SeedSequence::new(0).pool(),
            [0xfe40eb07, 0x4f363a36, 0x4eb2009d, 0xc89a7aa7]
        );
        let mut r = NumpyRng::from_seed(0);
        let mut r2 = r.clone();
        assert_eq!(r.next_u64(), 0xa30febcfd9c2825f);
        let v: Vec<i64> = (0..6).map(|_| r2.integers(0, 19)).collect();
        assert_eq!(v, [16, 12, 9, 5, 5, 0]);
    }

    #[test]
    fn single_value_range_consumes_nothing() {
        let mut a = NumpyRng::from_seed(3);
        let mut b = a.clone();
        assert_eq!(a.integers(4, 5), 4);
        assert_eq!(a, b);
        assert_eq!(a.integers(0, 10), b.integers(0, 10));
    }
}
