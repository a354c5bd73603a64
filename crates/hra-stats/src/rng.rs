//! The resampling stream of every bootstrap in this crate: SplitMix64, with Lemire's unbiased
//! bounded draw. One stream for [`crate::sample_stats::bootstrap_mean_ci95`] and the stratified
//! bootstraps of [`crate::aggregate_metrics`], so a seed means the same draws in both.

/// SplitMix64 (Steele, Lea & Flood 2014): `state += 0x9E3779B97F4A7C15`, then the `mix13`
/// finaliser. The field is the state; a seed is the initial state.
pub(crate) struct SplitMix64(pub(crate) u64);

impl SplitMix64 {
    /// The next 64 uniform bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`), Lemire's multiply-shift with rejection (no modulo bias).
    pub(crate) fn below(&mut self, n: usize) -> usize {
        let n = n as u64;
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = u128::from(self.next_u64()) * u128::from(n);
            if (m as u64) >= threshold {
                return (m >> 64) as usize;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn below_is_in_range_and_covers_it() {
        let mut s = SplitMix64(3);
        let mut seen = [false; 7];
        for _ in 0..1000 {
            let v = s.below(7);
            seen[v] = true;
        }
        assert!(seen.iter().all(|&b| b));
    }
}
