//! Unit tests of the aggregates: validation, point estimates by hand, ties, taus, profiles,
//! and the bootstrap's determinism and edge cases.

use super::*;

fn matrix(rows: &[&[f64]]) -> ScoreMatrix {
    ScoreMatrix::from_rows(rows).unwrap()
}

#[test]
fn validation_names_the_problem() {
    let empty: [&[f64]; 0] = [];
    assert_eq!(
        ScoreMatrix::from_rows(&empty),
        Err(ScoreMatrixError::NoRuns)
    );
    assert_eq!(
        ScoreMatrix::from_rows(&[&[] as &[f64]]),
        Err(ScoreMatrixError::NoTasks)
    );
    assert_eq!(
        ScoreMatrix::from_rows(&[&[1.0, 2.0] as &[f64], &[1.0, 2.0, 3.0]]),
        Err(ScoreMatrixError::Ragged {
            run: 1,
            len: 3,
            expected: 2
        })
    );
    let err = ScoreMatrix::from_rows(&[[1.0, 2.0], [f64::NAN, 0.0]]).unwrap_err();
    assert!(matches!(
        err,
        ScoreMatrixError::NotFinite {
            run: 1,
            task: 0,
            ..
        }
    ));
    assert!(err.to_string().contains("[1][0] = NaN"), "{err}");
    assert!(ScoreMatrix::from_run_major(2, 2, vec![0.0; 3]).is_err());
    assert!(ScoreMatrix::from_rows(&[[f64::INFINITY]]).is_err());
}

#[test]
fn point_estimates_by_hand() {
    // Runs × tasks: task means 0.5, 2.0, 3.0.
    let m = matrix(&[&[0.0, 1.0, 3.0], &[1.0, 3.0, 3.0]]);
    assert_eq!(m.task_means(), [0.5, 2.0, 3.0]);
    assert!((mean_of_task_means(&m) - 5.5 / 3.0).abs() < 1e-15);
    assert_eq!(median_of_task_means(&m), 2.0);
    // Even number of tasks: the median averages the two middle means.
    let even = matrix(&[&[0.0, 1.0, 2.0, 10.0]]);
    assert_eq!(median_of_task_means(&even), 1.5);
    // IQM of a 4 × 1 matrix: n = 4, drop 1 from each end: mean(2, 3).
    let col = matrix(&[&[4.0], &[2.0], &[3.0], &[-100.0]]);
    assert_eq!(iqm(&col), 2.5);
    // 3 × 1: ⌊3/4⌋ = 0, nothing dropped.
    assert_eq!(iqm(&matrix(&[&[1.0], &[2.0], &[6.0]])), 3.0);
    // Optimality gap clips scores above 1: 1 − mean(0.5, 1, 1, 0) = 0.375.
    let og = matrix(&[&[0.5, 7.0], &[1.0, 0.0]]);
    assert_eq!(optimality_gap(&og), 0.375);
}

#[test]
fn probability_of_improvement_counts_ties_as_half() {
    // x = {1, 2}, y = {1, 0}: pairs (1>1? tie ½) (1>0 1) (2>1 1) (2>0 1) = 3.5 / 4.
    assert_eq!(mann_whitney_probability(&[1.0, 2.0], &[1.0, 0.0]), 0.875);
    // All ties: ½.
    assert_eq!(mann_whitney_probability(&[3.0, 3.0], &[3.0]), 0.5);
    // Mean over tasks; x has 2 runs, y 1.
    let x = matrix(&[&[1.0, 0.0], &[2.0, 0.0]]);
    let y = matrix(&[&[1.0, 1.0]]);
    // task 0: (½ + 1)/2 = 0.75; task 1: 0.
    assert_eq!(probability_of_improvement(&x, &y), 0.375);
    // P(X > Y) + P(Y > X) = 1.
    assert_eq!(
        probability_of_improvement(&x, &y) + probability_of_improvement(&y, &x),
        1.0
    );
    assert_eq!(probability_of_improvement(&x, &x), 0.5);
}

#[test]
fn taus_are_numpy_linspace() {
    let t = default_taus();
    assert_eq!(t.len(), 11);
    assert_eq!(t[3], 0.30000000000000004);
    assert_eq!(t[6], 0.6000000000000001);
    assert_eq!(t[7], 0.7000000000000001);
    assert_eq!(t[10], 1.0);
    assert_eq!(linspace(2.0, 3.0, 1), [2.0]);
    assert!(linspace(0.0, 1.0, 0).is_empty());
}

#[test]
fn profile_is_strictly_above() {
    let m = matrix(&[&[0.0, 0.5], &[1.0, 0.5]]);
    assert_eq!(
        performance_profile(&m, &[-1.0, 0.0, 0.5, 1.0]),
        [1.0, 0.75, 0.25, 0.0]
    );
}

#[test]
fn bootstrap_is_deterministic_per_seed() {
    let m = matrix(&[
        &[0.1, 0.9, 0.3],
        &[0.4, 0.2, 0.8],
        &[0.7, 0.5, 0.6],
        &[0.3, 0.1, 0.2],
    ]);
    let a = aggregates_ci95(&m, 2000, 11);
    assert_eq!(a, aggregates_ci95(&m, 2000, 11));
    assert_ne!(a, aggregates_ci95(&m, 2000, 12));
    for e in [a.mean, a.median, a.iqm, a.optimality_gap] {
        assert!(e.ci95[0] <= e.point && e.point <= e.ci95[1], "{e:?}");
        assert!(e.ci95[0] < e.ci95[1]);
    }
    let y = matrix(&[&[0.2, 0.3, 0.4]]);
    let p = probability_of_improvement_ci95(&m, &y, 1000, 3);
    assert_eq!(p, probability_of_improvement_ci95(&m, &y, 1000, 3));
    let prof = performance_profile_ci95(&m, &default_taus(), 1000, 5);
    assert_eq!(prof, performance_profile_ci95(&m, &default_taus(), 1000, 5));
    assert!(
        prof.ci95_low
            .iter()
            .zip(&prof.fraction)
            .zip(&prof.ci95_high)
            .all(|((l, f), h)| l <= f && f <= h)
    );
}

#[test]
fn degenerate_scores_give_point_intervals() {
    let m = matrix(&[&[0.4, 0.4], &[0.4, 0.4], &[0.4, 0.4]]);
    let a = aggregates_ci95(&m, 500, 1);
    for e in [a.mean, a.median, a.iqm] {
        assert_eq!(e.ci95, [e.point, e.point]);
        assert!((e.point - 0.4).abs() < 1e-15);
    }
    assert_eq!(a.optimality_gap.ci95, [a.optimality_gap.point; 2]);
    let p = probability_of_improvement_ci95(&m, &m, 500, 1);
    assert_eq!((p.point, p.ci95), (0.5, [0.5, 0.5]));
    let prof = performance_profile_ci95(&m, &[0.0, 0.4, 0.5], 500, 1);
    assert_eq!(prof.ci95_low, prof.fraction);
    assert_eq!(prof.ci95_high, prof.fraction);
    // One run: every resample is the matrix itself.
    let one = matrix(&[&[0.2, 0.7]]);
    let a = aggregates_ci95(&one, 100, 9).mean;
    assert_eq!(a.ci95, [a.point, a.point]);
    assert!((a.point - 0.45).abs() < 1e-15);
}

#[test]
fn zero_reps_give_nan_intervals() {
    let m = matrix(&[&[0.1], &[0.2]]);
    assert!(aggregates_ci95(&m, 0, 0).mean.ci95[0].is_nan());
}

#[test]
fn resampling_is_per_task() {
    // Two identical task columns: a shared index per run would keep the columns equal in
    // every resample; per-task draws make them differ in some.
    let m = matrix(&[&[0.0, 0.0], &[1.0, 1.0], &[2.0, 2.0], &[3.0, 3.0]]);
    let mut rng = SplitMix64(1);
    let mut out = m.clone();
    let differ = (0..50).any(|_| {
        rng.resample_into(&m, &mut out);
        out.task_scores(0).ne(out.task_scores(1))
    });
    assert!(differ);
}

#[test]
fn scores_at_the_magnitude_bound_keep_every_aggregate_finite() {
    let limit = ScoreMatrix::max_magnitude(3, 2);
    let m = matrix(&[&[limit, -limit], &[limit, limit], &[-limit, limit]]);
    let a = aggregates_ci95(&m, 200, 3);
    for e in [a.mean, a.median, a.iqm, a.optimality_gap] {
        assert!(
            e.point.is_finite() && e.ci95.iter().all(|v| v.is_finite()),
            "{e:?}"
        );
    }
    let over = ScoreMatrix::from_rows(&[[1e308, 1e308], [1e308, 1e308]]);
    assert!(
        matches!(
            over,
            Err(ScoreMatrixError::TooLarge {
                run: 0,
                task: 0,
                ..
            })
        ),
        "{over:?}"
    );
}
