//! # hra-stats: rliable's numbers in Rust
//!
//! The statistics the RL-evaluation literature reports (Agarwal et al. 2021, "Deep RL at the
//! edge of the statistical precipice", the `rliable` package), checked against numbers recorded
//! from rliable 1.2.0, for anyone who wants them without Python:
//!
//! | module | what |
//! |---|---|
//! | [`aggregate_metrics`] | aggregates over runs × tasks: mean, median, IQM, optimality gap, probability of improvement, performance profiles, stratified-bootstrap 95 % intervals (`hra report`) |
//! | [`sample_stats`] | one sample of episodes: percentiles, interquartile mean, bootstrap interval of the mean, fixed-bin histogram (`hra eval`) |
//!
//! The crate is `std` only, with no dependencies. The definitions are numpy's and scipy's:
//! percentiles interpolate linearly, the IQM is `scipy.stats.trim_mean(x, 0.25)`, standard
//! deviations are population ones. Every interval is deterministic in `(scores, reps, seed)`:
//! resampling draws from one SplitMix64 stream seeded by `seed`, so the same inputs give the same
//! interval, bit for bit, on every machine; rliable's intervals are matched within Monte-Carlo
//! noise.
//!
//! # Example: IQM of two algorithms on two tasks, with intervals
//!
//! ```
//! use hra_stats::aggregate_metrics::{ScoreMatrix, aggregates_ci95, probability_of_improvement_ci95};
//!
//! // Rows are runs (seeds), columns are tasks; scores normalised to [0, 1].
//! let ppo = ScoreMatrix::from_rows(&[[0.2, 0.4], [0.3, 0.5], [0.25, 0.45]]).unwrap();
//! let hra = ScoreMatrix::from_rows(&[[0.4, 0.6], [0.5, 0.7], [0.45, 0.65]]).unwrap();
//!
//! let a = aggregates_ci95(&hra, 1000, 0);
//! assert!(a.iqm.ci95[0] <= a.iqm.point && a.iqm.point <= a.iqm.ci95[1]);
//!
//! // P(a run of HRA beats a run of PPO on a task), averaged over tasks.
//! let p = probability_of_improvement_ci95(&hra, &ppo, 1000, 0);
//! assert_eq!(p.point, 1.0);
//! ```

#![deny(missing_docs)]

pub mod aggregate_metrics;
mod rng;
pub mod sample_stats;
