//! The JSON case schema of `hra advantages` (feature `serde`): hra-core's advantage math as a
//! JSON filter, for non-Rust users (the binary's command; a Python binding can call the same
//! parser) and the oracle tests.
//!
//! Input: one case, or `{"cases": [case, …]}`, in the schema stated at the top of
//! `crates/hra-core/tests/data/advantage-cases.json` (in the repository): `gammas`, `lambda`,
//! `combine` (`"mean" | "hyperbolic" | "largest" | {"single": i}`), HRA-Hyp's `k`, `gammas_are`,
//! `riemann` and `normalize_weights`, `bootstrap_truncated`, and the buffers `rewards [T][N]`,
//! `terminated`/`truncated [T][N]` (0/1), `values [T+1][N][H]`, `final_values [T][N][H]`.
//! Output: `{advantages, returns, combined, weights, head_gammas}` per case (or
//! `{"results": [...]}` for a batch).
//!
//! Every bad input is a [`CaseError`] whose message is one line naming the field
//! (`cases[2].values[3][0]: has 1 entries, expected 2 (shape [T+1][N][H])`) and the fix. Python's
//! `json` writes `NaN`/`Infinity`, which JSON forbids; they are read as strings so the error
//! names the field that holds one. The buffers are f32 (ARCHITECTURE.md invariant 4): a number
//! beyond f32's range, or returns and advantages that overflow it, are errors too, so the output
//! never holds an infinity (which serde_json would print as `null`).
//!
//! ```
//! let out = hra_core::cases::compute_json(
//!     r#"{"gammas": [0.9], "lambda": 0.95, "combine": "mean", "rewards": [[1.0]],
//!         "terminated": [[1]], "truncated": [[0]], "values": [[[0.5]], [[9.0]]]}"#,
//! )
//! .unwrap();
//! assert_eq!(
//!     out,
//!     r#"{"advantages":[[[0.5]]],"returns":[[[1.0]]],"combined":[[0.5]],"weights":[1.0],"head_gammas":[0.9]}"#
//! );
//! let bad = hra_core::cases::compute_json(r#"{"gammas": [0.9], "lambda": 2}"#).unwrap_err();
//! assert!(bad.to_string().starts_with("input: missing field"), "{bad}");
//! ```

use std::fmt;

use serde::de::{self, Deserializer};
use serde::{Deserialize, Serialize};

use crate::CoreError;
use crate::combine::{Combiner, GammaReading, Hyperbolic, RiemannRule, combine, resolve};
use crate::gae::{GaeInputs, multi_head_gae};

/// Input of the case schema that cannot be computed; its message is one line naming the field
/// and the fix.
#[derive(Debug, Clone, PartialEq)]
pub enum CaseError {
    /// The text is not JSON (serde_json's message, with line and column).
    NotJson(String),
    /// A field is missing, unknown, of the wrong type or shape, or out of range.
    Field {
        /// The field's path, e.g. `cases[1].lambda` or `rewards[0][0]` (`input` for the whole
        /// text).
        field: String,
        /// What is wrong and how to fix it.
        problem: String,
    },
    /// The advantage math refused a case's parameters (its message names the field).
    Parameter {
        /// The case's index in a batch (`None` for a single case).
        case: Option<usize>,
        /// What hra-core refused.
        error: CoreError,
    },
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotJson(e) => write!(f, "input is not valid JSON: {e}"),
            Self::Field { field, problem } => write!(f, "{field}: {problem}"),
            Self::Parameter {
                case: Some(i),
                error,
            } => write!(f, "cases[{i}].{error}"),
            Self::Parameter { case: None, error } => write!(f, "{error}"),
        }
    }
}

impl std::error::Error for CaseError {}

/// Parses `text` (one case or `{"cases": [...]}`), computes every case and returns the output
/// JSON (one line).
///
/// # Errors
/// The first [`CaseError`]: invalid JSON, a field off the schema, a shape or parameter that
/// does not fit.
pub fn compute_json(text: &str) -> Result<String, CaseError> {
    let output = parse(text)?.compute()?;
    Ok(serde_json::to_string(&output).expect("numbers, strings and lists always serialise"))
}

/// Parses `text`: one case, or a batch `{"cases": [...]}` (a `schema` entry beside `cases`, as
/// the fixture file has, is ignored).
///
/// # Errors
/// [`CaseError::NotJson`], or [`CaseError::Field`] for a field off the schema.
pub fn parse(text: &str) -> Result<Input, CaseError> {
    let text = quote_non_finite_literals(text);
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| CaseError::NotJson(e.to_string()))?;
    if value.get("cases").is_some() {
        let batch: Batch = from_value(value)?;
        Ok(Input::Batch(batch.cases))
    } else {
        Ok(Input::One(Box::new(from_value(value)?)))
    }
}

/// What [`parse`] read: one case or a batch.
pub enum Input {
    /// A single case (errors name its fields without a prefix).
    One(Box<Case>),
    /// `{"cases": [...]}` (errors name `cases[i].field`).
    Batch(Vec<Case>),
}

impl Input {
    /// Computes every case.
    ///
    /// # Errors
    /// The first case's [`CaseError`], naming the case in a batch.
    pub fn compute(&self) -> Result<Output, CaseError> {
        match self {
            Self::One(case) => compute_case(case, None).map(Output::One),
            Self::Batch(cases) => cases
                .iter()
                .enumerate()
                .map(|(i, case)| compute_case(case, Some(i)))
                .collect::<Result<Vec<_>, _>>()
                .map(|results| Output::Batch { results }),
        }
    }
}

/// The answer to an [`Input`]; serialises as one case's output or `{"results": [...]}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Output {
    /// A single case's output.
    One(CaseOutput),
    /// A batch's outputs, in the cases' order.
    Batch {
        /// One output per case.
        results: Vec<CaseOutput>,
    },
}

/// One case's output: the heads' GAE advantages and λ-returns, the combined advantage, and the
/// resolved weights and head discounts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseOutput {
    /// The case's `name`, when it has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Per-head advantages `[T][N][H]`.
    pub advantages: Vec<Vec<Vec<f32>>>,
    /// Per-head λ-returns `[T][N][H]`.
    pub returns: Vec<Vec<Vec<f32>>>,
    /// The combined advantage the policy sees, `[T][N]`.
    pub combined: Vec<Vec<f32>>,
    /// Combiner weights `[H]`.
    pub weights: Vec<f64>,
    /// The discounts the heads learn `[H]`.
    pub head_gammas: Vec<f64>,
}

fn from_value<T: for<'de> Deserialize<'de>>(value: serde_json::Value) -> Result<T, CaseError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        CaseError::Field {
            field: if path == "." { "input".into() } else { path },
            problem: e.inner().to_string(),
        }
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Batch {
    /// The fixture file's description of the schema (ignored).
    #[allow(dead_code)]
    #[serde(default)]
    schema: Option<serde_json::Value>,
    cases: Vec<Case>,
}

/// One case of the schema, as parsed (read-only; [`Input::compute`] computes it).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    #[serde(default)]
    name: Option<String>,
    #[allow(dead_code)] // the oracle answer, ignored by the computation
    #[serde(default)]
    expected: Option<serde_json::Value>,
    gammas: Vec<Finite>,
    lambda: Finite,
    combine: CombineSpec,
    #[serde(default)]
    k: Option<Finite>,
    #[serde(default)]
    gammas_are: GammaReading,
    #[serde(default)]
    riemann: RiemannRule,
    /// Divide the hyperbolic weights by their sum (hra's extension; default false).
    #[serde(default)]
    normalize_weights: bool,
    #[serde(default)]
    bootstrap_truncated: bool,
    rewards: Vec<Vec<Finite>>,
    terminated: Vec<Vec<Flag>>,
    truncated: Vec<Vec<Flag>>,
    values: Vec<Vec<Vec<Finite>>>,
    #[serde(default)]
    final_values: Option<Vec<Vec<Vec<Finite>>>>,
}

impl Case {
    /// The case's `name`, when it has one.
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }
}

/// The schema's `combine`: a [`Combiner`] by its lowercase name, the hyperbolic parameters
/// beside it in the case.
#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum CombineSpec {
    Mean,
    Hyperbolic,
    Largest,
    Single(usize),
}

/// A finite number. JSON has no NaN, but Python's `json` writes `NaN`/`Infinity`; those are
/// rewritten to strings before parsing so the error can name the field.
#[derive(Clone, Copy)]
struct Finite(f64);

impl<'de> Deserialize<'de> for Finite {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl de::Visitor<'_> for Visitor {
            type Value = Finite;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a finite number")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Finite, E> {
                Ok(Finite(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Finite, E> {
                Ok(Finite(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Finite, E> {
                Ok(Finite(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Finite, E> {
                Err(E::custom(format!(
                    "{v} is not allowed: every number must be finite"
                )))
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// A 0/1 (or false/true) flag.
#[derive(Clone, Copy)]
struct Flag(bool);

impl<'de> Deserialize<'de> for Flag {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl de::Visitor<'_> for Visitor {
            type Value = Flag;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("0, 1, false or true")
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<Flag, E> {
                Ok(Flag(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Flag, E> {
                match v {
                    0 => Ok(Flag(false)),
                    1 => Ok(Flag(true)),
                    _ => Err(E::custom(format!("{v} is not a flag: use 0 or 1"))),
                }
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Flag, E> {
                Err(E::custom(format!("{v} is not a flag: use 0 or 1")))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Flag, E> {
                Err(E::custom(format!("{v} is not a flag: use 0 or 1")))
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// Where in the input a case's fields are: the prefix of their paths (`cases[2].` in a batch).
struct At {
    case: Option<usize>,
}

impl At {
    fn bad(&self, field: &str, problem: impl fmt::Display) -> CaseError {
        let field = match self.case {
            Some(i) => format!("cases[{i}].{field}"),
            None => field.to_string(),
        };
        CaseError::Field {
            field,
            problem: problem.to_string(),
        }
    }

    fn check_len(
        &self,
        len: usize,
        expected: usize,
        field: &str,
        shape: &str,
    ) -> Result<(), CaseError> {
        if len != expected {
            return Err(self.bad(
                field,
                format_args!("has {len} entries, expected {expected} (shape {shape})"),
            ));
        }
        Ok(())
    }

    fn flatten_2d<T, U>(
        &self,
        x: &[Vec<T>],
        steps: usize,
        envs: usize,
        field: &str,
        read: impl Fn(&T) -> Result<U, String>,
    ) -> Result<Vec<U>, CaseError> {
        self.check_len(x.len(), steps, field, "[T][N]")?;
        let mut out = Vec::with_capacity(steps * envs);
        for (t, row) in x.iter().enumerate() {
            self.check_len(row.len(), envs, &format!("{field}[{t}]"), "[T][N]")?;
            for (n, v) in row.iter().enumerate() {
                out.push(
                    read(v).map_err(|problem| self.bad(&format!("{field}[{t}][{n}]"), problem))?,
                );
            }
        }
        Ok(out)
    }

    fn flatten_3d(
        &self,
        x: &[Vec<Vec<Finite>>],
        rows: usize,
        envs: usize,
        heads: usize,
        field: &str,
    ) -> Result<Vec<f32>, CaseError> {
        let shape = if field == "values" {
            "[T+1][N][H]"
        } else {
            "[T][N][H]"
        };
        self.check_len(x.len(), rows, field, shape)?;
        let mut out = Vec::with_capacity(rows * envs * heads);
        for (t, row) in x.iter().enumerate() {
            self.check_len(row.len(), envs, &format!("{field}[{t}]"), shape)?;
            for (n, cell) in row.iter().enumerate() {
                self.check_len(cell.len(), heads, &format!("{field}[{t}][{n}]"), shape)?;
                for (h, v) in cell.iter().enumerate() {
                    out.push(buffer_f32(v.0).map_err(|problem| {
                        self.bad(&format!("{field}[{t}][{n}][{h}]"), problem)
                    })?);
                }
            }
        }
        Ok(out)
    }
}

fn compute_case(case: &Case, index: Option<usize>) -> Result<CaseOutput, CaseError> {
    let at = At { case: index };
    // 1. parameters
    let configured: Vec<f64> = case.gammas.iter().map(|g| g.0).collect();
    let lambda = case.lambda.0;
    if !(0.0..=1.0).contains(&lambda) {
        return Err(at.bad("lambda", format_args!("{lambda} must lie in [0, 1]")));
    }
    let combiner = match case.combine {
        CombineSpec::Mean => Combiner::Mean,
        CombineSpec::Largest => Combiner::Largest,
        CombineSpec::Single(i) => Combiner::Single(i),
        CombineSpec::Hyperbolic => Combiner::Hyperbolic(Hyperbolic {
            k: case
                .k
                .ok_or_else(|| at.bad("k", "required when combine is \"hyperbolic\" (e.g. 0.1)"))?
                .0,
            gammas_are: case.gammas_are,
            riemann: case.riemann,
            normalize: case.normalize_weights,
        }),
    };
    let resolved = resolve(&configured, &combiner)
        .map_err(|error| CaseError::Parameter { case: index, error })?;
    let heads = resolved.head_gammas.len();

    // 2. shapes: rewards [T][N], flags [T][N], values [T+1][N][H], final_values [T][N][H]
    let steps = case.rewards.len();
    if steps == 0 {
        return Err(at.bad(
            "rewards",
            "needs at least one time step ([T][N] with T ≥ 1)",
        ));
    }
    let envs = case.rewards[0].len();
    if envs == 0 {
        return Err(at.bad("rewards[0]", "needs at least one env ([T][N] with N ≥ 1)"));
    }
    let rewards = at.flatten_2d(&case.rewards, steps, envs, "rewards", |v| buffer_f32(v.0))?;
    let terminated = at.flatten_2d(&case.terminated, steps, envs, "terminated", |f| Ok(f.0))?;
    let truncated = at.flatten_2d(&case.truncated, steps, envs, "truncated", |f| Ok(f.0))?;
    let values = at.flatten_3d(&case.values, steps + 1, envs, heads, "values")?;
    let final_values = match (&case.final_values, case.bootstrap_truncated) {
        (Some(f), true) => Some(at.flatten_3d(f, steps, envs, heads, "final_values")?),
        (None, true) => {
            return Err(at.bad(
                "final_values",
                "required when bootstrap_truncated is true ([T][N][H] values of the true final observations)",
            ));
        }
        (Some(f), false) => {
            at.flatten_3d(f, steps, envs, heads, "final_values")?; // validated, not read
            None
        }
        (None, false) => None,
    };

    // 3. compute
    let inputs = GaeInputs {
        num_envs: envs,
        gammas: resolved.head_gammas.as_slice(),
        lambda,
        rewards: &rewards,
        terminated: &terminated,
        truncated: &truncated,
        values: &values,
        final_values: final_values.as_deref(),
    };
    let mut advantages = vec![0.0; steps * envs * heads];
    let mut returns = vec![0.0; steps * envs * heads];
    multi_head_gae(&inputs, &mut advantages, &mut returns);
    let mut combined = vec![0.0; steps * envs];
    combine(&advantages, &resolved.weights_f32(), &mut combined);
    // Inputs within f32's range can still overflow it: a long sum of huge rewards, or a TD
    // error r + γ·V' − V between values of opposite sign near the limit.
    for (output, x, per_row) in [
        ("returns", &returns, heads),
        ("advantages", &advantages, heads),
        ("combined", &combined, 1),
    ] {
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            let (t, n) = (i / per_row / envs, i / per_row % envs);
            return Err(at.bad(
                "rewards",
                format_args!(
                    "with these rewards and values {output}[{t}][{n}] overflows f32 (beyond ±{:e}); rescale the rewards and values (e.g. divide them by their largest magnitude)",
                    f32::MAX
                ),
            ));
        }
    }

    Ok(CaseOutput {
        name: case.name.clone(),
        advantages: unflatten_3d(&advantages, envs, heads),
        returns: unflatten_3d(&returns, envs, heads),
        combined: combined.chunks(envs).map(<[f32]>::to_vec).collect(),
        weights: resolved.weights,
        head_gammas: resolved.head_gammas.as_slice().to_vec(),
    })
}

/// A buffer entry as the f32 the advantage math runs on (ARCHITECTURE.md invariant 4), or why
/// not: a number beyond f32's range would become infinite.
fn buffer_f32(v: f64) -> Result<f32, String> {
    let x = v as f32;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!(
            "{v:e} is beyond f32's range (±{:e}), the precision of the buffers; rescale the rewards and values",
            f32::MAX
        ))
    }
}

fn unflatten_3d(x: &[f32], envs: usize, heads: usize) -> Vec<Vec<Vec<f32>>> {
    x.chunks(envs * heads)
        .map(|row| row.chunks(heads).map(<[f32]>::to_vec).collect())
        .collect()
}

/// Rewrites the bare tokens `NaN`, `Infinity` and `-Infinity` (which Python's `json` emits but
/// JSON forbids) into strings outside of string literals, so [`Finite`] can reject them by field.
fn quote_non_finite_literals(text: &str) -> std::borrow::Cow<'_, str> {
    if !text.contains("NaN") && !text.contains("Infinity") {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 16);
    let mut in_string = false;
    let mut escaped = false;
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if in_string {
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
        } else if c == '"' {
            in_string = true;
        } else if let Some(token) = ["-Infinity", "Infinity", "NaN"]
            .iter()
            .find(|t| rest.starts_with(**t))
        {
            out.push('"');
            out.push_str(token);
            out.push('"');
            rest = &rest[token.len()..];
            continue;
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    std::borrow::Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        compute_json(text)
            .expect_err("input should be rejected")
            .to_string()
    }

    const OK: &str = r#"{"gammas":[0.9,0.99],"lambda":0.95,"combine":"mean","rewards":[[1.0]],
        "terminated":[[0]],"truncated":[[0]],"values":[[[0.5,1.0]],[[0.2,0.4]]]}"#;

    #[test]
    fn one_case_round_trip() {
        let out: serde_json::Value = serde_json::from_str(&compute_json(OK).unwrap()).unwrap();
        let a = out["advantages"][0][0][0].as_f64().unwrap();
        assert!((a - (1.0 + 0.9 * 0.2 - 0.5)).abs() < 1e-6);
        assert_eq!(out["weights"].as_array().unwrap().len(), 2);
    }

    #[test]
    fn errors_name_the_field() {
        assert!(err(&OK.replace("0.99", "1.0")).contains("gammas[1]"));
        assert!(err(&OK.replace("[0.9,0.99]", "[0.99,0.9]")).contains("ascending"));
        assert!(err(&OK.replace("\"mean\"", "\"median\"")).contains("combine"));
        assert!(err(&OK.replace("[[0.2,0.4]]]", "[[0.2]]]")).contains("values[1][0]"));
        assert!(err(&OK.replace("[[1.0]]", "[[NaN]]")).contains("rewards[0][0]"));
        assert!(err(&OK.replace("\"lambda\":0.95", "\"lambda\":1.5")).contains("lambda"));
        assert!(err(&OK.replace("\"mean\"", "\"hyperbolic\"")).contains("k:"));
        assert!(err(&OK.replace("\"lambda\"", "\"lamda\"")).contains("lamda"));
        assert!(
            err(&OK.replace("\"terminated\":[[0]]", "\"terminated\":[[2]]"))
                .contains("terminated[0][0]")
        );
        assert!(
            err(&OK.replace("[[1.0]]", "[[1e308]]")).contains("rewards[0][0]: 1e308 is beyond f32")
        );
        assert!(
            err(&OK.replace("[[0.5,1.0]]", "[[0.5,1e300]]")).contains("values[0][0][1]: 1e300")
        );
    }

    #[test]
    fn outputs_that_overflow_f32_name_the_rewards() {
        // Each reward fits f32; their discounted sum does not.
        let long = OK
            .replace("[[1.0]]", "[[3e38],[3e38]]")
            .replace("\"terminated\":[[0]]", "\"terminated\":[[0],[0]]")
            .replace("\"truncated\":[[0]]", "\"truncated\":[[0],[0]]")
            .replace("[[[0.5,1.0]],[[0.2,0.4]]]", "[[[0,0]],[[0,0]],[[0,0]]]");
        let e = err(&long);
        assert!(
            e.starts_with("rewards: with these rewards and values returns[0][0] overflows f32"),
            "{e}"
        );
    }

    #[test]
    fn nan_inside_strings_is_left_alone() {
        assert_eq!(
            quote_non_finite_literals(r#"{"name":"NaN x","v":NaN}"#),
            r#"{"name":"NaN x","v":"NaN"}"#
        );
    }
}
