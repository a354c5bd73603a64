//! Aggregate statistics of scores over runs and tasks, with stratified-bootstrap intervals: the
//! definitions of `rliable` (Agarwal et al. 2021, "Deep RL at the edge of the statistical
//! precipice"), checked against numbers recorded from rliable 1.2.0.
//!
//! A [`ScoreMatrix`] holds `x[m][k]`, the (normalised) score of run `m = 1..M` on task
//! `k = 1..K`. Every point estimate is a pure function of one matrix (two for
//! [`probability_of_improvement`]); every interval is a 95 % percentile interval of that function
//! over `reps` bootstrap resamples:
//!
//! * **stratified bootstrap** ([`stratified_bootstrap_ci95`]): for each task `k` independently,
//!   draw `M` run indices uniformly with replacement, `x*[m][k] = x[i_{m,k}][k]` (rliable's
//!   `StratifiedBootstrap`: the run indices differ between tasks);
//! * **stratified independent bootstrap** ([`stratified_independent_bootstrap_ci95`]): the same,
//!   for two matrices resampled independently of each other (rliable's
//!   `StratifiedIndependentBootstrap`, used for the probability of improvement);
//! * **percentile interval**: the 2.5th and 97.5th percentiles of the `reps` resampled values,
//!   numpy's linear interpolation ([`crate::sample_stats::percentile`]).
//!
//! Resampling draws from a SplitMix64 stream seeded by `seed`: the same `(scores, reps, seed)`
//! give the same interval, bit for bit; rliable's intervals are matched within Monte-Carlo noise.

use std::fmt;

use crate::rng::SplitMix64;
use crate::sample_stats::{interquartile_mean, mean, percentile};

/// Why scores cannot form a [`ScoreMatrix`].
#[derive(Debug, Clone, PartialEq)]
pub enum ScoreMatrixError {
    /// There is no run.
    NoRuns,
    /// Run 0 has no task.
    NoTasks,
    /// A run has a different number of scores than run 0.
    Ragged {
        /// The run (row).
        run: usize,
        /// Its number of scores.
        len: usize,
        /// Run 0's number of scores.
        expected: usize,
    },
    /// A score is NaN or infinite.
    NotFinite {
        /// The run (row).
        run: usize,
        /// The task (column).
        task: usize,
        /// The offending value.
        value: f64,
    },
    /// A score is so large that the aggregates' sums would overflow f64 (see
    /// [`ScoreMatrix::max_magnitude`]): the mean, median and IQM would come out infinite.
    TooLarge {
        /// The run (row).
        run: usize,
        /// The task (column).
        task: usize,
        /// The offending value.
        value: f64,
        /// The largest magnitude a score of this matrix may have.
        limit: f64,
    },
}

impl fmt::Display for ScoreMatrixError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoRuns => write!(f, "no runs: give at least one run's scores"),
            Self::NoTasks => write!(f, "[0]: no tasks: each run needs at least one score"),
            Self::Ragged { run, len, expected } => write!(
                f,
                "[{run}]: {len} scores but run 0 has {expected}; every run needs one score per task"
            ),
            Self::NotFinite { run, task, value } => write!(
                f,
                "[{run}][{task}] = {value}: scores must be finite numbers"
            ),
            Self::TooLarge {
                run,
                task,
                value,
                limit,
            } => write!(
                f,
                "[{run}][{task}] = {value:e}: beyond ±{limit:e}, the aggregates' sums overflow f64 to infinity; rescale the scores (e.g. normalise them to [0, 1])"
            ),
        }
    }
}

impl std::error::Error for ScoreMatrixError {}

/// Scores `x[m][k]` of `M ≥ 1` runs on `K ≥ 1` tasks, all finite and at most
/// [`ScoreMatrix::max_magnitude`] in size (so every aggregate is finite); stored run-major
/// (`x[m][k]` at `m·K + k`).
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreMatrix {
    runs: usize,
    tasks: usize,
    data: Vec<f64>,
}

impl ScoreMatrix {
    /// A matrix from rows `[run][task]`: at least one run, at least one task, every row as long
    /// as the first, every score finite and within [`ScoreMatrix::max_magnitude`].
    ///
    /// ```
    /// use hra_stats::aggregate_metrics::{ScoreMatrix, ScoreMatrixError};
    /// let m = ScoreMatrix::from_rows(&[vec![0.1, 0.2], vec![0.3, 0.4]]).unwrap();
    /// assert_eq!((m.runs(), m.tasks()), (2, 2));
    /// assert!(matches!(
    ///     ScoreMatrix::from_rows(&[vec![0.1, 0.2], vec![0.3]]),
    ///     Err(ScoreMatrixError::Ragged { run: 1, len: 1, expected: 2 })
    /// ));
    /// ```
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R]) -> Result<Self, ScoreMatrixError> {
        let first = rows.first().ok_or(ScoreMatrixError::NoRuns)?.as_ref();
        let tasks = first.len();
        if tasks == 0 {
            return Err(ScoreMatrixError::NoTasks);
        }
        let mut data = Vec::with_capacity(rows.len() * tasks);
        for (run, row) in rows.iter().enumerate() {
            let row = row.as_ref();
            if row.len() != tasks {
                return Err(ScoreMatrixError::Ragged {
                    run,
                    len: row.len(),
                    expected: tasks,
                });
            }
            data.extend_from_slice(row);
        }
        Self::from_run_major(rows.len(), tasks, data)
    }

    /// A matrix from run-major data (`x[m][k]` at `m·K + k`); `data.len()` must be
    /// `runs · tasks` (else [`ScoreMatrixError::Ragged`]).
    pub fn from_run_major(
        runs: usize,
        tasks: usize,
        data: Vec<f64>,
    ) -> Result<Self, ScoreMatrixError> {
        if runs == 0 {
            return Err(ScoreMatrixError::NoRuns);
        }
        if tasks == 0 {
            return Err(ScoreMatrixError::NoTasks);
        }
        if data.len() != runs * tasks {
            return Err(ScoreMatrixError::Ragged {
                run: data.len() / tasks,
                len: data.len() % tasks,
                expected: tasks,
            });
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(ScoreMatrixError::NotFinite {
                run: i / tasks,
                task: i % tasks,
                value: data[i],
            });
        }
        let limit = Self::max_magnitude(runs, tasks);
        if let Some(i) = data.iter().position(|v| v.abs() > limit) {
            return Err(ScoreMatrixError::TooLarge {
                run: i / tasks,
                task: i % tasks,
                value: data[i],
                limit,
            });
        }
        Ok(Self { runs, tasks, data })
    }

    /// The largest score magnitude of an `runs × tasks` matrix: `f64::MAX / (2·M·K)`. Every
    /// aggregate sums at most `M·K` scores, or a bootstrap resample's `M·K` copies of them, and
    /// differences of two scores (interpolated percentiles, `γ − x` of the optimality gap) are at
    /// most twice one, so within this bound no sum or difference overflows to infinity.
    pub fn max_magnitude(runs: usize, tasks: usize) -> f64 {
        f64::MAX / (2.0 * runs as f64 * tasks as f64)
    }

    /// Number of runs `M`.
    pub fn runs(&self) -> usize {
        self.runs
    }

    /// Number of tasks `K`.
    pub fn tasks(&self) -> usize {
        self.tasks
    }

    /// `x[run][task]`. Panics out of range.
    pub fn get(&self, run: usize, task: usize) -> f64 {
        assert!(run < self.runs && task < self.tasks, "index out of range");
        self.data[run * self.tasks + task]
    }

    /// All scores, run-major.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// The scores of one task over the runs, `x[·][task]`.
    pub fn task_scores(&self, task: usize) -> impl Iterator<Item = f64> + '_ {
        self.data.iter().skip(task).step_by(self.tasks).copied()
    }

    /// Per-task means over runs, `x̄_k = (1/M) Σ_m x[m][k]`.
    pub fn task_means(&self) -> Vec<f64> {
        (0..self.tasks)
            .map(|k| self.task_scores(k).sum::<f64>() / self.runs as f64)
            .collect()
    }
}

/// Mean over tasks of the per-task mean over runs: `(1/K) Σ_k (1/M) Σ_m x[m][k]`
/// (rliable's `aggregate_mean`).
///
/// ```
/// use hra_stats::aggregate_metrics::{ScoreMatrix, mean_of_task_means};
/// let m = ScoreMatrix::from_rows(&[vec![0.0, 1.0], vec![1.0, 1.0]]).unwrap();
/// assert_eq!(mean_of_task_means(&m), 0.75);
/// ```
pub fn mean_of_task_means(scores: &ScoreMatrix) -> f64 {
    mean(&scores.task_means())
}

/// Median of the per-task means `x̄_k` (numpy's `median`: the mean of the two middle values for
/// even `K`; rliable's `aggregate_median`).
pub fn median_of_task_means(scores: &ScoreMatrix) -> f64 {
    let mut means = scores.task_means();
    means.sort_by(f64::total_cmp);
    percentile(&means, 50.0)
}

/// Interquartile mean of all `M·K` scores flattened: with `x_(1) ≤ … ≤ x_(n)` sorted and
/// `c = ⌊n/4⌋`, `IQM = (1/(n − 2c)) Σ_{i=c+1}^{n−c} x_(i)` (`scipy.stats.trim_mean(x, 0.25)`,
/// rliable's `aggregate_iqm`).
///
/// ```
/// use hra_stats::aggregate_metrics::{ScoreMatrix, iqm};
/// let m = ScoreMatrix::from_rows(&[[9.0], [1.0], [2.0], [3.0]]).unwrap();
/// assert_eq!(iqm(&m), 2.5); // drops 1 and 9
/// ```
pub fn iqm(scores: &ScoreMatrix) -> f64 {
    interquartile_mean(scores.as_slice())
}

/// Optimality gap with threshold γ = 1: `1 − (1/(M·K)) Σ_{m,k} min(x[m][k], 1)`: how far the
/// scores fall short of 1, scores above 1 counting as 1 (rliable's `aggregate_optimality_gap`).
pub fn optimality_gap(scores: &ScoreMatrix) -> f64 {
    let data = scores.as_slice();
    1.0 - data.iter().map(|v| v.min(1.0)).sum::<f64>() / data.len() as f64
}

/// The Mann–Whitney probability that a draw from `x` beats a draw from `y`, ties counting ½:
/// `U / (n_x n_y)` with `U = Σ_i Σ_j ([x_i > y_j] + ½ [x_i = y_j])`. NaN if either is empty.
///
/// ```
/// use hra_stats::aggregate_metrics::mann_whitney_probability;
/// assert_eq!(mann_whitney_probability(&[1.0, 2.0], &[1.0, 0.0]), 0.875);
/// ```
pub fn mann_whitney_probability(x: &[f64], y: &[f64]) -> f64 {
    let mut u = 0.0;
    for &a in x {
        for &b in y {
            if a > b {
                u += 1.0;
            } else if a == b {
                u += 0.5;
            }
        }
    }
    u / (x.len() * y.len()) as f64
}

/// Probability of improvement of `x` over `y`: the mean over tasks of the per-task Mann–Whitney
/// probability, `P(X > Y) = (1/K) Σ_k U_k / (M_x M_y)` with
/// `U_k = Σ_i Σ_j ([x[i][k] > y[j][k]] + ½ [x[i][k] = y[j][k]])` (rliable's
/// `probability_of_improvement`). The run counts may differ.
///
/// # Panics
/// If `x` and `y` have different numbers of tasks.
pub fn probability_of_improvement(x: &ScoreMatrix, y: &ScoreMatrix) -> f64 {
    assert_eq!(x.tasks, y.tasks, "x and y must score the same tasks");
    let mut xs = Vec::with_capacity(x.runs);
    let mut ys = Vec::with_capacity(y.runs);
    let total: f64 = (0..x.tasks)
        .map(|k| {
            xs.clear();
            xs.extend(x.task_scores(k));
            ys.clear();
            ys.extend(y.task_scores(k));
            mann_whitney_probability(&xs, &ys)
        })
        .sum();
    total / x.tasks as f64
}

/// `num` evenly spaced values from `start` to `stop` inclusive, `start + i·(stop − start)/(num − 1)`
/// with the last exactly `stop` (numpy's `linspace`: `linspace(0, 1, 11)[3]` is
/// `0.30000000000000004`).
pub fn linspace(start: f64, stop: f64, num: usize) -> Vec<f64> {
    match num {
        0 => Vec::new(),
        1 => vec![start],
        _ => {
            let step = (stop - start) / (num - 1) as f64;
            let mut v: Vec<f64> = (0..num).map(|i| i as f64 * step + start).collect();
            v[num - 1] = stop;
            v
        }
    }
}

/// The thresholds rliable's notebooks draw performance profiles at, `linspace(0, 1, 11)`:
/// 0, 0.1, …, 1, whatever the scores.
pub fn default_taus() -> Vec<f64> {
    linspace(0.0, 1.0, 11)
}

/// Performance profile (run-score distribution): for each threshold τ, the fraction of all
/// `M·K` run scores above it, `F(τ) = (1/(M·K)) Σ_{m,k} [x[m][k] > τ]` (rliable's
/// `create_performance_profile` with run scores).
///
/// ```
/// use hra_stats::aggregate_metrics::{ScoreMatrix, performance_profile};
/// let m = ScoreMatrix::from_rows(&[[0.2, 0.6], [0.5, 1.0]]).unwrap();
/// assert_eq!(performance_profile(&m, &[0.0, 0.5, 1.0]), [1.0, 0.5, 0.0]);
/// ```
pub fn performance_profile(scores: &ScoreMatrix, taus: &[f64]) -> Vec<f64> {
    let data = scores.as_slice();
    taus.iter()
        .map(|&tau| data.iter().filter(|&&v| v > tau).count() as f64 / data.len() as f64)
        .collect()
}

/// A point estimate with its 95 % percentile-bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The statistic on the scores themselves.
    pub point: f64,
    /// `[2.5th, 97.5th]` percentile of the statistic over the bootstrap resamples.
    pub ci95: [f64; 2],
}

/// The four aggregates of one algorithm, each with its interval (the same resamples for all four).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aggregates {
    /// [`mean_of_task_means`].
    pub mean: Estimate,
    /// [`median_of_task_means`].
    pub median: Estimate,
    /// [`iqm`].
    pub iqm: Estimate,
    /// [`optimality_gap`].
    pub optimality_gap: Estimate,
}

/// A performance profile with its pointwise 95 % intervals.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// The thresholds τ.
    pub taus: Vec<f64>,
    /// [`performance_profile`] at each τ.
    pub fraction: Vec<f64>,
    /// 2.5th percentile of the resampled fraction at each τ.
    pub ci95_low: Vec<f64>,
    /// 97.5th percentile of the resampled fraction at each τ.
    pub ci95_high: Vec<f64>,
}

impl SplitMix64 {
    /// Overwrites `out` (same shape as `src`) with a stratified resample of `src`: for each task
    /// independently, `M` run indices drawn with replacement.
    fn resample_into(&mut self, src: &ScoreMatrix, out: &mut ScoreMatrix) {
        let (runs, tasks) = (src.runs, src.tasks);
        for k in 0..tasks {
            for m in 0..runs {
                let i = self.below(runs);
                out.data[m * tasks + k] = src.data[i * tasks + k];
            }
        }
    }
}

/// `[2.5th, 97.5th]` percentiles of each column of `values` (`reps` rows of `width`), numpy's
/// linear interpolation.
fn percentile_intervals(values: Vec<f64>, reps: usize, width: usize) -> Vec<[f64; 2]> {
    let mut column = Vec::with_capacity(reps);
    (0..width)
        .map(|j| {
            column.clear();
            column.extend(values.iter().skip(j).step_by(width));
            column.sort_by(f64::total_cmp);
            [percentile(&column, 2.5), percentile(&column, 97.5)]
        })
        .collect()
}

/// Stratified-bootstrap 95 % percentile intervals of a vector-valued statistic: `reps`
/// resamples `x*` of `scores` (per task, `M` runs drawn with replacement, independently across
/// tasks), `s_b = statistic(x*_b)` (each of the same length `d`), and for each component `j` the
/// 2.5th and 97.5th percentiles of `s_{b,j}` over `b`. `[NaN, NaN]` per component for
/// `reps = 0`. Deterministic in `(scores, reps, seed)`.
///
/// The closure is instantiated in the calling crate; call the non-generic
/// [`aggregates_ci95`] / [`performance_profile_ci95`] for the optimised statistics.
pub fn stratified_bootstrap_ci95<F>(
    scores: &ScoreMatrix,
    reps: usize,
    seed: u64,
    mut statistic: F,
) -> Vec<[f64; 2]>
where
    F: FnMut(&ScoreMatrix) -> Vec<f64>,
{
    let width = statistic(scores).len();
    if reps == 0 {
        return vec![[f64::NAN; 2]; width];
    }
    let mut rng = SplitMix64(seed);
    let mut sample = scores.clone();
    let mut values = Vec::with_capacity(reps * width);
    for _ in 0..reps {
        rng.resample_into(scores, &mut sample);
        let s = statistic(&sample);
        assert_eq!(s.len(), width, "the statistic's length must not change");
        values.extend(s);
    }
    percentile_intervals(values, reps, width)
}

/// Stratified independent bootstrap of a statistic of two matrices (same tasks, any run
/// counts): each resample draws `x*` then `y*`, each stratified per task as in
/// [`stratified_bootstrap_ci95`], from one stream; returns the per-component percentile
/// intervals of `statistic(x*, y*)`. `[NaN, NaN]` per component for `reps = 0`.
pub fn stratified_independent_bootstrap_ci95<F>(
    x: &ScoreMatrix,
    y: &ScoreMatrix,
    reps: usize,
    seed: u64,
    mut statistic: F,
) -> Vec<[f64; 2]>
where
    F: FnMut(&ScoreMatrix, &ScoreMatrix) -> Vec<f64>,
{
    let width = statistic(x, y).len();
    if reps == 0 {
        return vec![[f64::NAN; 2]; width];
    }
    let mut rng = SplitMix64(seed);
    let (mut xs, mut ys) = (x.clone(), y.clone());
    let mut values = Vec::with_capacity(reps * width);
    for _ in 0..reps {
        rng.resample_into(x, &mut xs);
        rng.resample_into(y, &mut ys);
        let s = statistic(&xs, &ys);
        assert_eq!(s.len(), width, "the statistic's length must not change");
        values.extend(s);
    }
    percentile_intervals(values, reps, width)
}

/// Mean, median, IQM and optimality gap of `scores`, each with its stratified-bootstrap 95 %
/// percentile interval (one set of `reps` resamples for all four, seeded by `seed`).
pub fn aggregates_ci95(scores: &ScoreMatrix, reps: usize, seed: u64) -> Aggregates {
    let stats = |m: &ScoreMatrix| {
        vec![
            mean_of_task_means(m),
            median_of_task_means(m),
            iqm(m),
            optimality_gap(m),
        ]
    };
    let points = stats(scores);
    let cis = stratified_bootstrap_ci95(scores, reps, seed, stats);
    let est = |j: usize| Estimate {
        point: points[j],
        ci95: cis[j],
    };
    Aggregates {
        mean: est(0),
        median: est(1),
        iqm: est(2),
        optimality_gap: est(3),
    }
}

/// [`probability_of_improvement`] of `x` over `y` with its stratified independent bootstrap
/// 95 % percentile interval.
///
/// # Panics
/// If `x` and `y` have different numbers of tasks.
pub fn probability_of_improvement_ci95(
    x: &ScoreMatrix,
    y: &ScoreMatrix,
    reps: usize,
    seed: u64,
) -> Estimate {
    let point = probability_of_improvement(x, y);
    let ci = stratified_independent_bootstrap_ci95(x, y, reps, seed, |a, b| {
        vec![probability_of_improvement(a, b)]
    });
    Estimate { point, ci95: ci[0] }
}

/// [`performance_profile`] at `taus` with pointwise stratified-bootstrap 95 % percentile
/// intervals.
pub fn performance_profile_ci95(
    scores: &ScoreMatrix,
    taus: &[f64],
    reps: usize,
    seed: u64,
) -> Profile {
    let fraction = performance_profile(scores, taus);
    let cis = stratified_bootstrap_ci95(scores, reps, seed, |m| performance_profile(m, taus));
    Profile {
        taus: taus.to_vec(),
        fraction,
        ci95_low: cis.iter().map(|c| c[0]).collect(),
        ci95_high: cis.iter().map(|c| c[1]).collect(),
    }
}

#[cfg(test)]
mod tests;
