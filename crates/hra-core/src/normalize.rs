//! Advantage standardisation and the VecNormalize-style return scaler (algorithms.md §1.1, §1.2).

use crate::CoreError;

/// Added to the standard deviation in [`standardize`] (the author's `1e-5`).
pub const STANDARDIZE_EPS: f64 = 1e-5;

/// Standardises in place over the whole slice: `x ← (x − mean) / (std + 1e-5)` with the
/// **unbiased** standard deviation (N − 1), as `torch.std()`; accumulated in f64.
///
/// Called once per update over all `T × N` combined advantages (§5.5), never per minibatch.
/// A slice of length < 2 has std 0 and is only centred.
pub fn standardize(x: &mut [f32]) {
    if x.is_empty() {
        return;
    }
    let (mean, std) = mean_and_unbiased_std(x);
    let scale = 1.0 / (std + STANDARDIZE_EPS);
    for v in x.iter_mut() {
        *v = ((*v as f64 - mean) * scale) as f32;
    }
}

/// Mean and unbiased standard deviation (0 for fewer than two values), in f64.
pub fn mean_and_unbiased_std(x: &[f32]) -> (f64, f64) {
    let n = x.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    let mean = x.iter().map(|&v| v as f64).sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, 0.0);
    }
    let ss: f64 = x.iter().map(|&v| (v as f64 - mean).powi(2)).sum();
    (mean, (ss / (n - 1) as f64).sqrt())
}

/// Running mean and variance of a stream of vectors (baselines `RunningMeanStd`: initial mean 0,
/// var 1, count 1e-4; Chan et al.'s parallel update with the population variance of each batch).
#[derive(Debug, Clone, PartialEq)]
pub struct RunningMeanStd {
    /// Running mean.
    pub mean: f64,
    /// Running (population) variance.
    pub var: f64,
    /// Number of values seen, starting at 1e-4.
    pub count: f64,
}

impl Default for RunningMeanStd {
    fn default() -> Self {
        Self {
            mean: 0.0,
            var: 1.0,
            count: 1e-4,
        }
    }
}

impl RunningMeanStd {
    /// Folds in one batch:
    /// `δ = μ_b − μ`, `c' = c + c_b`, `μ' = μ + δ·c_b/c'`,
    /// `σ'² = (σ²·c + σ_b²·c_b + δ²·c·c_b/c') / c'`.
    pub fn update(&mut self, batch: &[f64]) {
        if batch.is_empty() {
            return;
        }
        let batch_count = batch.len() as f64;
        let batch_mean = batch.iter().sum::<f64>() / batch_count;
        let batch_var = batch.iter().map(|v| (v - batch_mean).powi(2)).sum::<f64>() / batch_count;
        let delta = batch_mean - self.mean;
        let total = self.count + batch_count;
        let m2 = self.var * self.count
            + batch_var * batch_count
            + delta * delta * self.count * batch_count / total;
        self.mean += delta * batch_count / total;
        self.var = m2 / total;
        self.count = total;
    }
}

/// Reward scaling by the running discounted return (baselines `VecNormalize(ob=False)`, §1.2, TV7).
///
/// Per vector step, for every env n:
/// 1. `ret_n ← γ·ret_n + r_n` (γ is the scaler's own, 0.99, independent of the heads' γ_i);
/// 2. update the running variance σ² with the vector `ret`;
/// 3. `r̃_n = clip(r_n / √(σ² + ε), −clip, clip)` (the mean is not subtracted);
/// 4. `ret_n ← 0` where the episode ended (terminated or truncated).
#[derive(Debug, Clone, PartialEq)]
pub struct RewardScaler {
    gamma: f64,
    clip: f64,
    epsilon: f64,
    returns: Vec<f64>,
    stats: RunningMeanStd,
}

impl RewardScaler {
    /// A scaler for `num_envs` envs. Procgen uses `clip = 10`, the author's MiniGrid/Crafter
    /// pipeline `clip = 1`; `epsilon = 1e-8` in both.
    ///
    /// # Errors
    /// [`CoreError::GammaOutOfRange`] for γ ∉ [0, 1); [`CoreError::ScalerParameter`] for a
    /// non-positive or non-finite `clip` or `epsilon`.
    pub fn new(num_envs: usize, gamma: f64, clip: f64, epsilon: f64) -> Result<Self, CoreError> {
        if !(0.0..1.0).contains(&gamma) {
            return Err(CoreError::GammaOutOfRange {
                index: 0,
                value: gamma,
            });
        }
        for (name, value) in [("clip", clip), ("epsilon", epsilon)] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(CoreError::ScalerParameter { name, value });
            }
        }
        Ok(Self {
            gamma,
            clip,
            epsilon,
            returns: vec![0.0; num_envs],
            stats: RunningMeanStd::default(),
        })
    }

    /// Scales one vector step of raw rewards into `out` (steps 1–4 above).
    ///
    /// # Panics
    /// If `raw`, `dones` or `out` do not hold exactly `num_envs` entries.
    pub fn scale(&mut self, raw: &[f32], dones: &[bool], out: &mut [f32]) {
        let n = self.returns.len();
        assert!(
            raw.len() == n && dones.len() == n && out.len() == n,
            "RewardScaler::scale: raw, dones and out must hold num_envs = {n} entries"
        );
        for (ret, &r) in self.returns.iter_mut().zip(raw) {
            *ret = *ret * self.gamma + r as f64;
        }
        self.stats.update(&self.returns);
        let denom = (self.stats.var + self.epsilon).sqrt();
        for ((o, &r), (ret, &done)) in out
            .iter_mut()
            .zip(raw)
            .zip(self.returns.iter_mut().zip(dones))
        {
            *o = (r as f64 / denom).clamp(-self.clip, self.clip) as f32;
            if done {
                *ret = 0.0;
            }
        }
    }

    /// The running statistics of the discounted return (for logging and checkpoints).
    pub fn stats(&self) -> &RunningMeanStd {
        &self.stats
    }

    /// The per-env running discounted returns.
    pub fn running_returns(&self) -> &[f64] {
        &self.returns
    }

    /// Restores a saved state (checkpoint resume).
    ///
    /// # Panics
    /// If `returns.len()` differs from the scaler's number of envs.
    pub fn restore(&mut self, stats: RunningMeanStd, returns: &[f64]) {
        assert_eq!(
            returns.len(),
            self.returns.len(),
            "RewardScaler::restore: env count differs"
        );
        self.stats = stats;
        self.returns.copy_from_slice(returns);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standardize_gives_zero_mean_unit_unbiased_std() {
        let mut x = [1.0f32, 2.0, 3.0, 4.0];
        standardize(&mut x);
        let (m, s) = mean_and_unbiased_std(&x);
        assert!(m.abs() < 1e-7);
        assert!((s - 1.0).abs() < 1e-4, "std {s}");
    }

    #[test]
    fn scaler_rejects_bad_parameters() {
        assert!(RewardScaler::new(2, 1.0, 10.0, 1e-8).is_err());
        assert!(RewardScaler::new(2, 0.99, 0.0, 1e-8).is_err());
        assert!(RewardScaler::new(2, 0.99, 10.0, f64::NAN).is_err());
    }
}
