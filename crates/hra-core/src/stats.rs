//! Diagnostics of the value heads.

/// Explained variance `1 − Var[y − ŷ] / Var[y]` (population variances, f64), as logged by
/// Stable-Baselines3 and CleanRL: 1 is a perfect critic, 0 predicts no better than the mean,
/// negative is worse. Returns NaN where `Var[y] = 0`.
///
/// # Panics
/// If `predicted.len() != target.len()`.
pub fn explained_variance(predicted: &[f32], target: &[f32]) -> f64 {
    assert_eq!(
        predicted.len(),
        target.len(),
        "explained_variance: lengths differ"
    );
    let var_target = population_variance(target.iter().map(|&v| v as f64));
    if var_target == 0.0 || target.is_empty() {
        return f64::NAN;
    }
    let residual = population_variance(
        predicted
            .iter()
            .zip(target)
            .map(|(&p, &y)| y as f64 - p as f64),
    );
    1.0 - residual / var_target
}

/// Explained variance of one head of `[B, H]` buffers (predicted values and λ-returns).
///
/// # Panics
/// If the lengths differ or are not a multiple of `heads`, or `head >= heads`.
pub fn explained_variance_of_head(
    predicted: &[f32],
    target: &[f32],
    heads: usize,
    head: usize,
) -> f64 {
    assert!(
        head < heads,
        "explained_variance_of_head: head {head} of {heads}"
    );
    assert_eq!(
        predicted.len(),
        target.len(),
        "explained_variance_of_head: lengths differ"
    );
    assert_eq!(
        predicted.len() % heads,
        0,
        "explained_variance_of_head: buffers must be [B, H]"
    );
    let pick = |x: &[f32]| {
        x.iter()
            .skip(head)
            .step_by(heads)
            .copied()
            .collect::<Vec<f32>>()
    };
    explained_variance(&pick(predicted), &pick(target))
}

fn population_variance(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let (sum, n) = values
        .clone()
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 {
        return 0.0;
    }
    let mean = sum / n as f64;
    values.map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_and_mean_predictors() {
        let y = [1.0, 2.0, 3.0];
        assert_eq!(explained_variance(&y, &y), 1.0);
        assert!(explained_variance(&[2.0, 2.0, 2.0], &y).abs() < 1e-12);
        assert!(explained_variance(&y, &[1.0, 1.0, 1.0]).is_nan());
        assert_eq!(
            explained_variance_of_head(&[1.0, 9.0, 2.0, 8.0], &[1.0, 0.0, 2.0, 0.0], 2, 0),
            1.0
        );
    }
}
