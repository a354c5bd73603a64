//! Combiners: how the n per-head advantages become the one advantage the policy sees
//! (algorithms.md §4.3, §4.4).
//!
//! Every combiner is a weight vector `w` over the heads, computed once in f64 by [`resolve`]:
//! `A[t, n] = Σ_h w_h · A_h[t, n]` ([`combine`]).
//!
//! | combiner | weights | paper name |
//! |---|---|---|
//! | [`Combiner::Mean`] | `w_h = 1/H` | HRA-Avg |
//! | [`Combiner::Hyperbolic`] | Riemann weights over abscissae `x_h` | HRA-Hyp |
//! | [`Combiner::Largest`] | one-hot on the largest γ | multi-horizon auxiliary ablation |
//! | [`Combiner::Single`] | one-hot on head `i` | single-γ PPO / sweeps |
//!
//! [`AdvantageMode`] is the same choice by the names a run config uses (`ppo`, `hra-avg`,
//! `hra-hyp`, `multi-horizon-aux`); [`AdvantageMode::combiner`] is the one map from those names
//! onto a [`Combiner`]. With the `serde` feature, the mode, [`Hyperbolic`], [`GammaReading`] and
//! [`RiemannRule`] read and write their config form (kebab-case names, every field required,
//! unknown fields refused).

use crate::CoreError;
use crate::heads::{FedusSpacing, HeadGammas, check_unit_interval_ascending};

/// What the configured γ list means for HRA-Hyp (algorithms.md §4.3); serde form
/// `"head-discounts"` or `"abscissae"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum GammaReading {
    /// Reading B (default): the list holds the heads' discounts `γ_i`; the Riemann abscissae are
    /// `x_i = γ_i^(1/k)`.
    #[default]
    HeadDiscounts,
    /// Reading A: the list holds the abscissae `x_i`; the heads learn `γ_i = x_i^k`.
    Abscissae,
}

/// Which Riemann sum approximates `∫_0^1 A^(x^k) dx` (algorithms.md §4.2); serde form
/// `"lower"` or `"upper"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum RiemannRule {
    /// Lower sum (Fedus' default): `w_i = x_{i+1} − x_i` with `x_{n+1} := 1`.
    #[default]
    Lower,
    /// Upper sum: `w_i = x_i − x_{i−1}` with `x_0 := 0` (the interval `[x_n, 1]` is dropped).
    Upper,
}

/// Parameters of HRA-Hyp; a run config's `advantage.hyp` section (serde form
/// `{"k", "gammas_are", "riemann", "normalize"}`, every field required).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct Hyperbolic {
    /// Hyperbolic exponent k > 0 of `1 / (1 + k t)` (paper: 0.1 for PPO, 0.025 for APDAC).
    pub k: f64,
    /// How to read the configured list.
    pub gammas_are: GammaReading,
    /// Lower or upper Riemann sum.
    pub riemann: RiemannRule,
    /// Divide the weights by their sum (off by default: neither the paper nor Fedus normalise;
    /// §4.4 explains why it only matters without advantage standardisation).
    pub normalize: bool,
}

impl Hyperbolic {
    /// Reading B, lower sum, raw weights: the project's default HRA-Hyp.
    pub fn new(k: f64) -> Self {
        Self {
            k,
            gammas_are: GammaReading::HeadDiscounts,
            riemann: RiemannRule::Lower,
            normalize: false,
        }
    }
}

impl Default for Hyperbolic {
    /// The paper's PPO setting under reading B: k = 0.1, lower Riemann sum, raw weights
    /// (algorithms.md §4.4).
    fn default() -> Self {
        Self::new(0.1)
    }
}

/// How the per-head advantages are combined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Combiner {
    /// HRA-Avg: the mean over heads.
    Mean,
    /// HRA-Hyp: a Riemann sum approximating hyperbolic discounting.
    Hyperbolic(Hyperbolic),
    /// The largest γ's advantage (multi-horizon auxiliary ablation: all heads train, one is used).
    Largest,
    /// Head `i` only.
    Single(usize),
}

/// Which advantage the policy sees, by the paper's names (algorithms.md §4.4): a run config's
/// `advantage.mode`. [`AdvantageMode::combiner`] maps it onto a [`Combiner`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum AdvantageMode {
    /// Plain PPO: one head, one γ.
    Ppo,
    /// HRA-Avg: mean of the heads' GAE advantages.
    HraAvg,
    /// HRA-Hyp: Riemann-sum hyperbolic combination.
    HraHyp,
    /// Multi-horizon auxiliary ablation: every head trains, the largest γ's advantage is used.
    MultiHorizonAux,
}

impl AdvantageMode {
    /// Every mode, in declaration order.
    pub const ALL: [Self; 4] = [Self::Ppo, Self::HraAvg, Self::HraHyp, Self::MultiHorizonAux];

    /// The mode's name as configs, run records, labels and the serde form spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ppo => "ppo",
            Self::HraAvg => "hra-avg",
            Self::HraHyp => "hra-hyp",
            Self::MultiHorizonAux => "multi-horizon-aux",
        }
    }

    /// The mode named `name` (as [`AdvantageMode::name`] spells it), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The combiner of this mode; `hyp` is read by [`AdvantageMode::HraHyp`] only. Plain PPO
    /// uses head 0 (its one head).
    pub fn combiner(self, hyp: Hyperbolic) -> Combiner {
        match self {
            Self::Ppo => Combiner::Single(0),
            Self::HraAvg => Combiner::Mean,
            Self::HraHyp => Combiner::Hyperbolic(hyp),
            Self::MultiHorizonAux => Combiner::Largest,
        }
    }
}

impl std::fmt::Display for AdvantageMode {
    /// [`AdvantageMode::name`].
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl GammaReading {
    /// The reading's name as configs and the serde form spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::HeadDiscounts => "head-discounts",
            Self::Abscissae => "abscissae",
        }
    }

    /// The reading named `name` (as [`GammaReading::name`] spells it), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::HeadDiscounts, Self::Abscissae]
            .into_iter()
            .find(|r| r.name() == name)
    }

    /// The reading's letter (algorithms.md §4.3, §8.5): `"A"` (abscissae) or `"B"` (head
    /// discounts); `hra report` and `hra plot` label HRA-Hyp runs by it (`hra-hyp-A`).
    pub fn letter(self) -> &'static str {
        match self {
            Self::Abscissae => "A",
            Self::HeadDiscounts => "B",
        }
    }
}

/// Head discounts and combiner weights, resolved once from a configured γ list.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedHeads {
    /// The discounts the value heads learn (differs from the configured list under reading A).
    pub head_gammas: HeadGammas,
    /// The Riemann abscissae `x_i` (HRA-Hyp only).
    pub abscissae: Option<Vec<f64>>,
    /// Combiner weights `w_h`, one per head, in f64.
    pub weights: Vec<f64>,
}

impl ResolvedHeads {
    /// The weights as f32, for [`combine`].
    pub fn weights_f32(&self) -> Vec<f32> {
        self.weights.iter().map(|&w| w as f32).collect()
    }
}

/// Resolves a configured γ list and a combiner into head discounts and weights.
///
/// * `Mean`: `w_h = 1/H`. `Largest`: one-hot on the last (largest) head. `Single(i)`: one-hot on `i`.
/// * `Hyperbolic` reading B: `x_i = γ_i^(1/k)`; reading A: `x_i = list_i`, `γ_i = x_i^k`; then
///   [`riemann_weights`], optionally divided by their sum.
///
/// # Errors
/// Any [`HeadGammas::new`] error for the list, [`CoreError::ExponentOutOfRange`] for `k ≤ 0`,
/// [`CoreError::HeadIndexOutOfRange`] for `Single(i)` with `i ≥ H`.
pub fn resolve(configured: &[f64], combiner: &Combiner) -> Result<ResolvedHeads, CoreError> {
    check_unit_interval_ascending(configured)?;
    let heads = configured.len();
    let one_hot = |i: usize| (0..heads).map(|h| if h == i { 1.0 } else { 0.0 }).collect();
    match *combiner {
        Combiner::Mean => Ok(ResolvedHeads {
            head_gammas: HeadGammas::new(configured.to_vec())?,
            abscissae: None,
            weights: vec![1.0 / heads as f64; heads],
        }),
        Combiner::Largest => Ok(ResolvedHeads {
            head_gammas: HeadGammas::new(configured.to_vec())?,
            abscissae: None,
            weights: one_hot(heads - 1),
        }),
        Combiner::Single(index) if index >= heads => {
            Err(CoreError::HeadIndexOutOfRange { index, heads })
        }
        Combiner::Single(index) => Ok(ResolvedHeads {
            head_gammas: HeadGammas::new(configured.to_vec())?,
            abscissae: None,
            weights: one_hot(index),
        }),
        Combiner::Hyperbolic(hyp) => {
            if !(hyp.k > 0.0 && hyp.k.is_finite()) {
                return Err(CoreError::ExponentOutOfRange(hyp.k));
            }
            let (abscissae, head_gammas) = match hyp.gammas_are {
                GammaReading::HeadDiscounts => (
                    configured
                        .iter()
                        .map(|g| g.powf(1.0 / hyp.k))
                        .collect::<Vec<_>>(),
                    HeadGammas::new(configured.to_vec())?,
                ),
                GammaReading::Abscissae => (
                    configured.to_vec(),
                    HeadGammas::new(configured.iter().map(|x| x.powf(hyp.k)).collect())?,
                ),
            };
            // x ↦ x^(1/k) and x ↦ x^k are monotone, but f64 rounding can merge close values.
            check_unit_interval_ascending(&abscissae)?;
            let mut weights = riemann_weights(&abscissae, hyp.riemann);
            if hyp.normalize {
                normalize_weights(&mut weights);
            }
            Ok(ResolvedHeads {
                head_gammas,
                abscissae: Some(abscissae),
                weights,
            })
        }
    }
}

/// HRA-Hyp over Fedus spacing (reading C of algorithms.md §4.3): heads and abscissae from
/// [`HeadGammas::fedus`], weights from [`riemann_weights`]. With the lower rule the weights sum to
/// exactly `1 − x_0 = 1`.
///
/// # Errors
/// As [`HeadGammas::fedus`].
pub fn resolve_fedus(
    gamma_max: f64,
    n: usize,
    k: f64,
    riemann: RiemannRule,
    normalize: bool,
) -> Result<ResolvedHeads, CoreError> {
    let FedusSpacing {
        abscissae,
        head_gammas,
    } = HeadGammas::fedus(gamma_max, n, k)?;
    let mut weights = riemann_weights(&abscissae, riemann);
    if normalize {
        normalize_weights(&mut weights);
    }
    Ok(ResolvedHeads {
        head_gammas,
        abscissae: Some(abscissae),
        weights,
    })
}

/// Riemann weights over ascending abscissae `x_1 < … < x_n` in [0, 1):
///
/// * lower: `w_i = x_{i+1} − x_i` with `x_{n+1} := 1` (Σw = 1 − x_1);
/// * upper: `w_i = x_i − x_{i−1}` with `x_0 := 0` (Σw = x_n).
pub fn riemann_weights(abscissae: &[f64], rule: RiemannRule) -> Vec<f64> {
    let n = abscissae.len();
    (0..n)
        .map(|i| match rule {
            RiemannRule::Lower => {
                let next = if i + 1 < n { abscissae[i + 1] } else { 1.0 };
                next - abscissae[i]
            }
            RiemannRule::Upper => {
                let prev = if i > 0 { abscissae[i - 1] } else { 0.0 };
                abscissae[i] - prev
            }
        })
        .collect()
}

/// Divides the weights by their sum (no-op if the sum is 0).
pub fn normalize_weights(weights: &mut [f64]) {
    let sum: f64 = weights.iter().sum();
    if sum != 0.0 {
        weights.iter_mut().for_each(|w| *w /= sum);
    }
}

/// Combines per-head advantages: `out[t·N + n] = Σ_h w_h · adv[(t·N + n)·H + h]`.
///
/// `advantages` is time-major `[T, N, H]`, `out` is `[T, N]`, `weights` is `[H]`.
///
/// # Panics
/// If `advantages.len() != out.len() · weights.len()`.
pub fn combine(advantages: &[f32], weights: &[f32], out: &mut [f32]) {
    let heads = weights.len();
    assert_eq!(
        advantages.len(),
        out.len() * heads,
        "combine: advantages must be [T, N, H] with out [T, N] and weights [H]"
    );
    for (row, o) in advantages.chunks_exact(heads).zip(out.iter_mut()) {
        *o = row.iter().zip(weights).map(|(a, w)| a * w).sum();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_out_of_range_is_an_error() {
        assert_eq!(
            resolve(&[0.9, 0.99], &Combiner::Single(2)),
            Err(CoreError::HeadIndexOutOfRange { index: 2, heads: 2 })
        );
    }

    #[test]
    fn hyperbolic_rejects_bad_exponent() {
        let hyp = Combiner::Hyperbolic(Hyperbolic::new(0.0));
        assert_eq!(
            resolve(&[0.9], &hyp),
            Err(CoreError::ExponentOutOfRange(0.0))
        );
    }

    #[test]
    fn modes_map_onto_combiners_and_names_round_trip() {
        let hyp = Hyperbolic::new(0.25);
        let combiners = AdvantageMode::ALL.map(|m| m.combiner(hyp));
        assert_eq!(
            combiners,
            [
                Combiner::Single(0),
                Combiner::Mean,
                Combiner::Hyperbolic(hyp),
                Combiner::Largest
            ]
        );
        for mode in AdvantageMode::ALL {
            assert_eq!(AdvantageMode::from_name(mode.name()), Some(mode));
            assert_eq!(mode.to_string(), mode.name());
        }
        assert_eq!(AdvantageMode::from_name("hra-hy"), None);
        for reading in [GammaReading::HeadDiscounts, GammaReading::Abscissae] {
            assert_eq!(GammaReading::from_name(reading.name()), Some(reading));
        }
        assert_eq!(GammaReading::Abscissae.letter(), "A");
        assert_eq!(Hyperbolic::default(), Hyperbolic::new(0.1));
    }

    /// The serde form is the names of [`AdvantageMode::name`] and [`GammaReading::name`], so
    /// the hand-written names and the derived ones cannot drift apart.
    #[cfg(feature = "serde")]
    #[test]
    fn serde_names_are_the_names() {
        for mode in AdvantageMode::ALL {
            assert_eq!(serde_json::to_value(mode).unwrap(), mode.name());
        }
        for reading in [GammaReading::HeadDiscounts, GammaReading::Abscissae] {
            assert_eq!(serde_json::to_value(reading).unwrap(), reading.name());
        }
        assert_eq!(
            serde_json::to_string(&Hyperbolic::default()).unwrap(),
            r#"{"k":0.1,"gammas_are":"head-discounts","riemann":"lower","normalize":false}"#
        );
        let bad = serde_json::from_str::<AdvantageMode>(r#""hra-hy""#)
            .unwrap_err()
            .to_string();
        assert!(
            bad.contains("`ppo`, `hra-avg`, `hra-hyp`, `multi-horizon-aux`"),
            "{bad}"
        );
        let unknown = serde_json::from_str::<Hyperbolic>(
            r#"{"k":0.1,"gammas_are":"abscissae","riemann":"upper","normalize":true,"x":1}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(unknown.contains("unknown field `x`"), "{unknown}");
    }

    #[test]
    fn combine_weights_rows() {
        let adv = [1.0, 2.0, 3.0, 4.0];
        let mut out = [0.0; 2];
        combine(&adv, &[0.25, 0.75], &mut out);
        assert_eq!(out, [1.75, 3.75]);
    }
}
