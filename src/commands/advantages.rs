//! `hra advantages [--input FILE|-]`: hra-core's advantage math as a JSON filter, for non-Rust
//! users and our own oracle tests.
//!
//! Input: one case, or `{"cases": [case, …]}`, in the schema stated at the top of
//! `crates/hra-core/tests/data/advantage-cases.json`. Output: `{advantages, returns, combined,
//! weights, head_gammas}` per case (or `{"results": [...]}`). Bad input is an [`InputError`]
//! naming the field (`cases[2].values[3][0][1]: …`), exit code 2.

use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use hra_core::combine::{Combiner, GammaReading, Hyperbolic, RiemannRule, combine, resolve};
use hra_core::gae::{GaeInputs, multi_head_gae};
use hra_ppo::{GammaReadingDef, RiemannRuleDef};
use serde::de::{self, Deserializer};
use serde::{Deserialize, Serialize};

use crate::InputError;

/// Arguments of `hra advantages`.
#[derive(clap::Args)]
pub struct Args {
    /// JSON file with one case or {"cases": [...]}; `-` (the default) reads standard input.
    #[arg(long, short, default_value = "-")]
    input: PathBuf,
}

/// Runs the command: read, validate, compute, print.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let text = read_input(&args.input)?;
    let output = compute_json(&text)?;
    println!("{output}");
    Ok(ExitCode::SUCCESS)
}

fn read_input(path: &PathBuf) -> anyhow::Result<String> {
    let mut text = String::new();
    if path.as_os_str() == "-" {
        std::io::stdin()
            .read_to_string(&mut text)
            .context("reading the cases from standard input")?;
    } else {
        text = std::fs::read_to_string(path).map_err(|e| {
            InputError::new(format!("--input {}: cannot read: {e}", path.display()))
        })?;
    }
    Ok(text)
}

/// Parses `text` (one case or `{"cases": [...]}`) and returns the output JSON.
pub fn compute_json(text: &str) -> anyhow::Result<String> {
    let text = quote_non_finite_literals(text);
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| InputError::new(format!("input is not valid JSON: {e}")))?;
    let output = if value.get("cases").is_some() {
        let batch: Batch = from_value(value, "")?;
        let results = batch
            .cases
            .iter()
            .enumerate()
            .map(|(i, case)| compute_case(case, &format!("cases[{i}].")))
            .collect::<Result<Vec<_>, _>>()?;
        serde_json::to_string(&BatchOutput { results })
    } else {
        let case: Case = from_value(value, "")?;
        serde_json::to_string(&compute_case(&case, "")?)
    };
    output.context("serialising the results")
}

fn from_value<T: for<'de> Deserialize<'de>>(
    value: serde_json::Value,
    prefix: &str,
) -> anyhow::Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." {
            "input".to_string()
        } else {
            format!("{prefix}{path}")
        };
        InputError::new(format!("{field}: {}", e.inner()))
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

/// One case of the fixture schema.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    #[serde(default)]
    name: Option<String>,
    #[allow(dead_code)] // the oracle answer, ignored by the command
    #[serde(default)]
    expected: Option<serde_json::Value>,
    gammas: Vec<Finite>,
    lambda: Finite,
    combine: CombineSpec,
    #[serde(default)]
    k: Option<Finite>,
    #[serde(default, with = "GammaReadingDef")]
    gammas_are: GammaReading,
    #[serde(default, with = "RiemannRuleDef")]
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
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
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
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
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

#[derive(Serialize)]
struct BatchOutput {
    results: Vec<CaseOutput>,
}

#[derive(Serialize)]
struct CaseOutput {
    #[serde(skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    advantages: Vec<Vec<Vec<f32>>>,
    returns: Vec<Vec<Vec<f32>>>,
    combined: Vec<Vec<f32>>,
    weights: Vec<f64>,
    head_gammas: Vec<f64>,
}

fn bad(prefix: &str, field: &str, message: impl std::fmt::Display) -> anyhow::Error {
    InputError::new(format!("{prefix}{field}: {message}"))
}

fn compute_case(case: &Case, prefix: &str) -> anyhow::Result<CaseOutput> {
    // 1. parameters
    let configured: Vec<f64> = case.gammas.iter().map(|g| g.0).collect();
    let lambda = case.lambda.0;
    if !(0.0..=1.0).contains(&lambda) {
        return Err(bad(
            prefix,
            "lambda",
            format_args!("{lambda} must lie in [0, 1]"),
        ));
    }
    let combiner = match case.combine {
        CombineSpec::Mean => Combiner::Mean,
        CombineSpec::Largest => Combiner::Largest,
        CombineSpec::Single(i) => Combiner::Single(i),
        CombineSpec::Hyperbolic => Combiner::Hyperbolic(Hyperbolic {
            k: case
                .k
                .ok_or_else(|| {
                    bad(
                        prefix,
                        "k",
                        "required when combine is \"hyperbolic\" (e.g. 0.1)",
                    )
                })?
                .0,
            gammas_are: case.gammas_are,
            riemann: case.riemann,
            normalize: case.normalize_weights,
        }),
    };
    let resolved =
        resolve(&configured, &combiner).map_err(|e| InputError::new(format!("{prefix}{e}")))?;
    let heads = resolved.head_gammas.len();

    // 2. shapes: rewards [T][N], flags [T][N], values [T+1][N][H], final_values [T][N][H]
    let steps = case.rewards.len();
    if steps == 0 {
        return Err(bad(
            prefix,
            "rewards",
            "needs at least one time step ([T][N] with T ≥ 1)",
        ));
    }
    let envs = case.rewards[0].len();
    if envs == 0 {
        return Err(bad(
            prefix,
            "rewards[0]",
            "needs at least one env ([T][N] with N ≥ 1)",
        ));
    }
    let rewards = flatten_2d(&case.rewards, steps, envs, prefix, "rewards")?;
    let terminated = flatten_flags(&case.terminated, steps, envs, prefix, "terminated")?;
    let truncated = flatten_flags(&case.truncated, steps, envs, prefix, "truncated")?;
    let values = flatten_3d(&case.values, steps + 1, envs, heads, prefix, "values")?;
    let final_values = match (&case.final_values, case.bootstrap_truncated) {
        (Some(f), true) => Some(flatten_3d(f, steps, envs, heads, prefix, "final_values")?),
        (None, true) => {
            return Err(bad(
                prefix,
                "final_values",
                "required when bootstrap_truncated is true ([T][N][H] values of the true final observations)",
            ));
        }
        (Some(f), false) => {
            flatten_3d(f, steps, envs, heads, prefix, "final_values")?; // validated, not read
            None
        }
        (None, false) => None,
    };

    // 3. compute with hra-core
    let gammas = resolved.head_gammas.as_slice();
    let inputs = GaeInputs {
        num_envs: envs,
        gammas,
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

    Ok(CaseOutput {
        name: case.name.clone(),
        advantages: unflatten_3d(&advantages, envs, heads),
        returns: unflatten_3d(&returns, envs, heads),
        combined: combined.chunks(envs).map(<[f32]>::to_vec).collect(),
        weights: resolved.weights,
        head_gammas: resolved.head_gammas.as_slice().to_vec(),
    })
}

fn check_len(
    len: usize,
    expected: usize,
    prefix: &str,
    field: &str,
    shape: &str,
) -> anyhow::Result<()> {
    if len != expected {
        return Err(bad(
            prefix,
            field,
            format_args!("has {len} entries, expected {expected} (shape {shape})"),
        ));
    }
    Ok(())
}

fn flatten_2d(
    x: &[Vec<Finite>],
    steps: usize,
    envs: usize,
    prefix: &str,
    field: &str,
) -> anyhow::Result<Vec<f32>> {
    check_len(x.len(), steps, prefix, field, "[T][N]")?;
    let mut out = Vec::with_capacity(steps * envs);
    for (t, row) in x.iter().enumerate() {
        check_len(row.len(), envs, prefix, &format!("{field}[{t}]"), "[T][N]")?;
        out.extend(row.iter().map(|v| v.0 as f32));
    }
    Ok(out)
}

fn flatten_flags(
    x: &[Vec<Flag>],
    steps: usize,
    envs: usize,
    prefix: &str,
    field: &str,
) -> anyhow::Result<Vec<bool>> {
    check_len(x.len(), steps, prefix, field, "[T][N]")?;
    let mut out = Vec::with_capacity(steps * envs);
    for (t, row) in x.iter().enumerate() {
        check_len(row.len(), envs, prefix, &format!("{field}[{t}]"), "[T][N]")?;
        out.extend(row.iter().map(|f| f.0));
    }
    Ok(out)
}

fn flatten_3d(
    x: &[Vec<Vec<Finite>>],
    rows: usize,
    envs: usize,
    heads: usize,
    prefix: &str,
    field: &str,
) -> anyhow::Result<Vec<f32>> {
    let shape = if field == "values" {
        "[T+1][N][H]"
    } else {
        "[T][N][H]"
    };
    check_len(x.len(), rows, prefix, field, shape)?;
    let mut out = Vec::with_capacity(rows * envs * heads);
    for (t, row) in x.iter().enumerate() {
        check_len(row.len(), envs, prefix, &format!("{field}[{t}]"), shape)?;
        for (n, cell) in row.iter().enumerate() {
            check_len(
                cell.len(),
                heads,
                prefix,
                &format!("{field}[{t}][{n}]"),
                shape,
            )?;
            out.extend(cell.iter().map(|v| v.0 as f32));
        }
    }
    Ok(out)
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
        let e = compute_json(text).expect_err("input should be rejected");
        assert!(
            e.downcast_ref::<InputError>().is_some(),
            "not an InputError: {e:#}"
        );
        e.to_string()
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
    }

    #[test]
    fn nan_inside_strings_is_left_alone() {
        assert_eq!(
            quote_non_finite_literals(r#"{"name":"NaN x","v":NaN}"#),
            r#"{"name":"NaN x","v":"NaN"}"#
        );
    }
}
