//! Summaries of a sample of episodes (returns, lengths) for evaluation reports: percentiles,
//! the interquartile mean, a bootstrap interval of the mean, and a fixed-bin histogram.
//!
//! The definitions are the ones the RL-evaluation literature reports (Agarwal et al. 2021,
//! "Deep RL at the edge of the statistical precipice", the `rliable` package): IQM is
//! `scipy.stats.trim_mean(x, 0.25)`, percentiles are numpy's default (linear) interpolation.

use crate::rng::SplitMix64;

/// The `q`-th percentile (`0 ≤ q ≤ 100`) of **sorted** values, numpy's default linear
/// interpolation: with `p = q/100 · (n − 1)`, `x[⌊p⌋] + (x[⌈p⌉] − x[⌊p⌋]) · (p − ⌊p⌋)`.
/// NaN for an empty slice.
///
/// ```
/// use hra_stats::sample_stats::percentile;
/// assert_eq!(percentile(&[1.0, 2.0, 3.0, 4.0], 50.0), 2.5);
/// ```
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q / 100.0 * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// Mean of `values` (NaN for an empty slice).
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// Population standard deviation `sqrt(mean((x − x̄)²))` (numpy's `std`, ddof = 0).
pub fn std_dev(values: &[f64]) -> f64 {
    let m = mean(values);
    (values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / values.len() as f64).sqrt()
}

/// Interquartile mean: the mean of the sorted values after dropping `⌊n/4⌋` from each end
/// (`scipy.stats.trim_mean(x, 0.25)`, rliable's IQM). NaN for an empty slice.
///
/// ```
/// use hra_stats::sample_stats::interquartile_mean;
/// // n = 8: drop 2 from each end, mean of 3, 4, 5, 6.
/// assert_eq!(interquartile_mean(&[8.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 100.0]), 4.5);
/// ```
pub fn interquartile_mean(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let cut = sorted.len() / 4;
    mean(&sorted[cut..sorted.len() - cut])
}

/// A 95 % percentile-bootstrap interval of the mean: draw `reps` resamples of `values` with
/// replacement (`n` uniform indices each, from a SplitMix64 stream seeded by `seed`), take each
/// resample's mean `m_b`, and return the 2.5th and 97.5th [`percentile`]s of the `m_b`.
/// `[NaN, NaN]` for an empty slice or `reps = 0`. Deterministic in `(values, reps, seed)`.
pub fn bootstrap_mean_ci95(values: &[f64], reps: usize, seed: u64) -> [f64; 2] {
    let n = values.len();
    if n == 0 || reps == 0 {
        return [f64::NAN; 2];
    }
    let mut rng = SplitMix64(seed);
    let mut means: Vec<f64> = (0..reps)
        .map(|_| {
            let sum: f64 = (0..n).map(|_| values[rng.below(n)]).sum();
            sum / n as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    [percentile(&means, 2.5), percentile(&means, 97.5)]
}

/// A histogram with `bins` equal bins over `[low, high]`: `edges` has `bins + 1` entries,
/// `counts[i]` counts `edges[i] ≤ x < edges[i+1]`, the last bin also takes `x = high` (numpy's
/// `histogram(x, bins, range=(low, high))`); values outside `[low, high]` are not counted.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    /// Bin edges, ascending.
    pub edges: Vec<f64>,
    /// Values per bin.
    pub counts: Vec<u64>,
}

impl Histogram {
    /// Bins `values` (see the type's docs). `bins = 0` or `high ≤ low` gives no bins.
    pub fn new(values: &[f64], bins: usize, low: f64, high: f64) -> Self {
        if bins == 0 || high <= low || !low.is_finite() || !high.is_finite() {
            return Self {
                edges: Vec::new(),
                counts: Vec::new(),
            };
        }
        let width = (high - low) / bins as f64;
        let edges = (0..=bins).map(|i| low + width * i as f64).collect();
        let mut counts = vec![0; bins];
        for &v in values {
            if (low..=high).contains(&v) {
                let bin = (((v - low) / width) as usize).min(bins - 1);
                counts[bin] += 1;
            }
        }
        Self { edges, counts }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_matches_numpy_linear() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 100.0), 4.0);
        // numpy.percentile([1, 2, 3, 4], 20) = 1.6
        assert!((percentile(&v, 20.0) - 1.6).abs() < 1e-12);
        assert!(percentile(&[], 50.0).is_nan());
    }

    #[test]
    fn iqm_is_scipy_trim_mean_quarter() {
        // scipy.stats.trim_mean(range(10), 0.25) = 4.5 (drops 2 from each end).
        let v: Vec<f64> = (0..10).map(f64::from).collect();
        assert_eq!(interquartile_mean(&v), 4.5);
        // n < 4 drops nothing.
        assert_eq!(interquartile_mean(&[1.0, 2.0, 6.0]), 3.0);
        // An outlier outside the middle half does not move it.
        let mut w = v.clone();
        w[9] = 1e9;
        assert_eq!(interquartile_mean(&w), 4.5);
    }

    #[test]
    fn std_is_population() {
        assert_eq!(std_dev(&[1.0, 3.0]), 1.0);
    }

    #[test]
    fn bootstrap_interval_brackets_the_mean_and_narrows_with_n() {
        let small: Vec<f64> = (0..20).map(|i| f64::from(i % 5)).collect();
        let large: Vec<f64> = (0..2000).map(|i| f64::from(i % 5)).collect();
        let [lo, hi] = bootstrap_mean_ci95(&small, 2000, 7);
        assert!(lo < 2.0 && 2.0 < hi, "[{lo}, {hi}]");
        let [lo2, hi2] = bootstrap_mean_ci95(&large, 2000, 7);
        assert!(lo2 < 2.0 && 2.0 < hi2);
        assert!(hi2 - lo2 < (hi - lo) / 5.0, "√100 = 10× narrower, roughly");
        // Normal theory: half-width ≈ 1.96 σ/√n = 1.96 · √2/√2000 ≈ 0.062.
        assert!((hi2 - lo2) / 2.0 > 0.05 && (hi2 - lo2) / 2.0 < 0.075);
        assert_eq!(
            bootstrap_mean_ci95(&small, 2000, 7),
            [lo, hi],
            "deterministic"
        );
        assert_eq!(bootstrap_mean_ci95(&[3.0; 5], 100, 1), [3.0, 3.0]);
        assert!(bootstrap_mean_ci95(&[], 100, 1)[0].is_nan());
    }

    #[test]
    fn histogram_bins_like_numpy() {
        // numpy.histogram([0, 1, 2, 2.5, 10, 11], bins=4, range=(0, 10))
        //   -> counts [3, 1, 0, 1], edges [0, 2.5, 5, 7.5, 10]
        let h = Histogram::new(&[0.0, 1.0, 2.0, 2.5, 10.0, 11.0], 4, 0.0, 10.0);
        assert_eq!(h.edges, [0.0, 2.5, 5.0, 7.5, 10.0]);
        assert_eq!(h.counts, [3, 1, 0, 1]);
        assert!(Histogram::new(&[1.0], 0, 0.0, 1.0).counts.is_empty());
    }
}
