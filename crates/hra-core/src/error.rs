//! The one error type of `hra-core`: a bad parameter, reported by a constructor.
//!
//! Length mismatches between buffers are programming errors and panic (documented per function);
//! parameters that come from a user's config are checked here and returned as [`CoreError`].

use std::fmt;

/// A parameter of the advantage math that cannot be used.
#[derive(Debug, Clone, PartialEq)]
pub enum CoreError {
    /// No discount was given.
    EmptyGammas,
    /// A discount is NaN, negative or ≥ 1.
    GammaOutOfRange {
        /// Position in the list.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// The discounts are not strictly ascending.
    GammasNotAscending {
        /// Position of the first value that is not larger than its predecessor.
        index: usize,
    },
    /// λ is NaN or outside [0, 1].
    LambdaOutOfRange(f64),
    /// The hyperbolic exponent k is NaN or not > 0.
    ExponentOutOfRange(f64),
    /// A `single` combiner names a head that does not exist.
    HeadIndexOutOfRange {
        /// The requested head.
        index: usize,
        /// Number of heads.
        heads: usize,
    },
    /// Fedus spacing asked for zero heads.
    ZeroHeads,
    /// The return scaler's clip or epsilon is not a positive finite number.
    ScalerParameter {
        /// Parameter name.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
}

impl fmt::Display for CoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::EmptyGammas => write!(f, "gammas: at least one discount is required"),
            Self::GammaOutOfRange { index, value } => {
                write!(
                    f,
                    "gammas[{index}] = {value}: each discount must lie in [0, 1)"
                )
            }
            Self::GammasNotAscending { index } => write!(
                f,
                "gammas[{index}]: discounts must be strictly ascending (sort the list, drop duplicates)"
            ),
            Self::LambdaOutOfRange(v) => write!(f, "lambda = {v}: must lie in [0, 1]"),
            Self::ExponentOutOfRange(v) => {
                write!(f, "k = {v}: the hyperbolic exponent must be > 0")
            }
            Self::HeadIndexOutOfRange { index, heads } => write!(
                f,
                "combine.single = {index}: there are only {heads} heads (valid: 0..={})",
                heads.saturating_sub(1)
            ),
            Self::ZeroHeads => write!(f, "n: Fedus spacing needs at least one head"),
            Self::ScalerParameter { name, value } => {
                write!(f, "{name} = {value}: must be a positive finite number")
            }
        }
    }
}

impl std::error::Error for CoreError {}
