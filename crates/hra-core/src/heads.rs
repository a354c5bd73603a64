//! Head discount sets: the γ_i learned by the n value heads (algorithms.md §4.2, §4.4).

use crate::CoreError;

/// The discounts γ_1 < … < γ_n of the value heads, validated: non-empty, each in [0, 1), strictly
/// ascending. Head `i` of every `[…, H]` buffer uses `as_slice()[i]`; the largest discount is last.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadGammas(Vec<f64>);

impl HeadGammas {
    /// Validates an explicit list of head discounts.
    ///
    /// # Errors
    /// [`CoreError::EmptyGammas`], [`CoreError::GammaOutOfRange`] (NaN, < 0 or ≥ 1),
    /// [`CoreError::GammasNotAscending`].
    pub fn new(gammas: Vec<f64>) -> Result<Self, CoreError> {
        check_unit_interval_ascending(&gammas)?;
        Ok(Self(gammas))
    }

    /// Fedus et al. (2019) spacing from `(γ_max, n, k)` (algorithms.md §4.2, google-research
    /// `hyperbolic_discount`):
    ///
    /// `b = exp(ln(1 − γ_max^(1/k)) / n)`, abscissae `x_i = 1 − b^i` for `i = 0..n−1` (so `x_0 = 0`),
    /// head discounts `γ_i = x_i^k` (so head 0 learns γ = 0). With `n = 1` the single head learns
    /// `γ_max` and its abscissa is `γ_max^(1/k)`.
    ///
    /// # Errors
    /// [`CoreError::ZeroHeads`], [`CoreError::ExponentOutOfRange`], [`CoreError::GammaOutOfRange`]
    /// for `γ_max ∉ (0, 1)`.
    pub fn fedus(gamma_max: f64, n: usize, k: f64) -> Result<FedusSpacing, CoreError> {
        if n == 0 {
            return Err(CoreError::ZeroHeads);
        }
        if !(k > 0.0 && k.is_finite()) {
            return Err(CoreError::ExponentOutOfRange(k));
        }
        if !(gamma_max > 0.0 && gamma_max < 1.0) {
            return Err(CoreError::GammaOutOfRange {
                index: 0,
                value: gamma_max,
            });
        }
        let top = gamma_max.powf(1.0 / k);
        if n == 1 {
            return Ok(FedusSpacing {
                abscissae: vec![top],
                head_gammas: Self(vec![gamma_max]),
            });
        }
        let base = ((1.0 - top).ln() / n as f64).exp();
        let abscissae: Vec<f64> = (0..n).map(|i| 1.0 - base.powi(i as i32)).collect();
        let gammas = abscissae.iter().map(|x| x.powf(k)).collect();
        Ok(FedusSpacing {
            abscissae,
            head_gammas: Self::new(gammas)?,
        })
    }

    /// The discounts, ascending.
    pub fn as_slice(&self) -> &[f64] {
        &self.0
    }

    /// Number of heads H.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Always `false`: a validated set has at least one head.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Index of the largest discount (the last head, since the set is sorted).
    pub fn largest_index(&self) -> usize {
        self.0.len() - 1
    }
}

/// The outcome of [`HeadGammas::fedus`]: Riemann abscissae and the discounts the heads learn.
#[derive(Debug, Clone, PartialEq)]
pub struct FedusSpacing {
    /// `x_i = 1 − b^i`, ascending, `x_0 = 0` (for n > 1).
    pub abscissae: Vec<f64>,
    /// `γ_i = x_i^k`.
    pub head_gammas: HeadGammas,
}

/// Checks that `xs` is non-empty, each value in [0, 1) and strictly ascending.
pub(crate) fn check_unit_interval_ascending(xs: &[f64]) -> Result<(), CoreError> {
    if xs.is_empty() {
        return Err(CoreError::EmptyGammas);
    }
    for (index, &value) in xs.iter().enumerate() {
        if !(0.0..1.0).contains(&value) {
            return Err(CoreError::GammaOutOfRange { index, value });
        }
        if index > 0 && value <= xs[index - 1] {
            return Err(CoreError::GammasNotAscending { index });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_lists() {
        assert_eq!(HeadGammas::new(vec![]), Err(CoreError::EmptyGammas));
        assert_eq!(
            HeadGammas::new(vec![0.9, 1.0]),
            Err(CoreError::GammaOutOfRange {
                index: 1,
                value: 1.0
            })
        );
        assert!(matches!(
            HeadGammas::new(vec![f64::NAN]),
            Err(CoreError::GammaOutOfRange { index: 0, .. })
        ));
        assert_eq!(
            HeadGammas::new(vec![0.9, 0.99, 0.95]),
            Err(CoreError::GammasNotAscending { index: 2 })
        );
        assert_eq!(
            HeadGammas::new(vec![0.9, 0.9]),
            Err(CoreError::GammasNotAscending { index: 1 })
        );
    }

    #[test]
    fn fedus_single_head_falls_back_to_gamma_max() {
        let s = HeadGammas::fedus(0.99, 1, 0.1).unwrap();
        assert_eq!(s.head_gammas.as_slice(), &[0.99]);
        assert!(HeadGammas::fedus(0.99, 0, 0.1).is_err());
        assert!(HeadGammas::fedus(1.0, 5, 0.1).is_err());
        assert!(HeadGammas::fedus(0.99, 5, 0.0).is_err());
    }
}
