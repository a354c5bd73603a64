//! The case parser of [`hra_core::cases`] (feature `serde`): a good case's output, byte for
//! byte, and each bad field rejected with its one-line message, word for word (the messages
//! `hra advantages` prints). The oracle cases go through the parser in `oracle_cases.rs`.
#![cfg(feature = "serde")]

use hra_core::cases::{CaseError, compute_json};
use serde_json::Value;

const GOOD: &str = r#"{"gammas": [0.9, 0.99], "lambda": 0.95, "combine": "mean",
    "rewards": [[1.0, 0.0]], "terminated": [[0, 0]], "truncated": [[0, 1]],
    "values": [[[0.5, 2.0], [0.1, 0.2]], [[9.0, 9.0], [1.0, 1.0]]]}"#;

/// The command's output for `GOOD` before the parser moved into hra-core, byte for byte. Env 0
/// does not end: `A_h = r + γ_h V_h(1) − V_h(0)` (8.6 = 1 + 0.9 · 9 − 0.5); env 1 truncates
/// without bootstrapping, like a termination (−0.1 = 0 − 0.1).
#[test]
fn a_good_case_computes() {
    assert_eq!(
        compute_json(GOOD).expect("good"),
        r#"{"advantages":[[[8.6,7.91],[-0.1,-0.2]]],"returns":[[[9.1,9.91],[0.0,0.0]]],"combined":[[8.255,-0.15]],"weights":[0.5,0.5],"head_gammas":[0.9,0.99]}"#
    );
    let named = GOOD.replacen(
        '{',
        r#"{"name": "two envs", "expected": {"ignored": true},"#,
        1,
    );
    let out: Value = serde_json::from_str(&compute_json(&named).expect("good")).unwrap();
    assert_eq!(out["name"], "two envs");
}

/// `GOOD` with `from` replaced by `to` must fail with exactly `message`.
fn rejected(from: &str, to: &str, message: &str) {
    let input = GOOD.replace(from, to);
    assert_ne!(input, GOOD, "`{from}` is not in the good case");
    let e = compute_json(&input).expect_err(message);
    assert_eq!(e.to_string(), message, "{e:?}");
    assert_eq!(e.to_string().lines().count(), 1);
}

#[test]
fn each_bad_field_is_named_with_the_fix() {
    // the schema: unknown and missing fields, unknown names, wrong types
    rejected(
        "\"lambda\"",
        "\"lamda\"",
        "lamda: unknown field `lamda`, expected one of `name`, `expected`, `gammas`, `lambda`, `combine`, `k`, `gammas_are`, `riemann`, `normalize_weights`, `bootstrap_truncated`, `rewards`, `terminated`, `truncated`, `values`, `final_values`",
    );
    rejected(
        "\"combine\": \"mean\",",
        "",
        "input: missing field `combine`",
    );
    rejected(
        "\"mean\"",
        "\"median\"",
        "combine: unknown variant `median`, expected one of `mean`, `hyperbolic`, `largest`, `single`",
    );
    rejected(
        "\"mean\"",
        "\"hyperbolic\", \"k\": 0.1, \"gammas_are\": \"reading-a\"",
        "gammas_are: unknown variant `reading-a`, expected `head-discounts` or `abscissae`",
    );
    rejected(
        "\"mean\"",
        "\"hyperbolic\", \"k\": 0.1, \"riemann\": \"middle\"",
        "riemann: unknown variant `middle`, expected `lower` or `upper`",
    );
    rejected(
        "[[1.0, 0.0]]",
        "[[NaN, 0.0]]",
        "rewards[0][0]: NaN is not allowed: every number must be finite",
    );
    rejected(
        "[[1.0, 0.0]]",
        "[[1.0, -Infinity]]",
        "rewards[0][1]: -Infinity is not allowed: every number must be finite",
    );
    rejected(
        "\"terminated\": [[0, 0]]",
        "\"terminated\": [[0, 2]]",
        "terminated[0][1]: 2 is not a flag: use 0 or 1",
    );
    rejected(
        "\"truncated\": [[0, 1]]",
        "\"truncated\": [[0, 0.5]]",
        "truncated[0][1]: 0.5 is not a flag: use 0 or 1",
    );
    // parameters
    rejected("0.95", "1.5", "lambda: 1.5 must lie in [0, 1]");
    rejected(
        "\"mean\"",
        "\"hyperbolic\"",
        "k: required when combine is \"hyperbolic\" (e.g. 0.1)",
    );
    rejected(
        "\"mean\"",
        "\"hyperbolic\", \"k\": 0",
        "k = 0: the hyperbolic exponent must be > 0",
    );
    rejected(
        "[0.9, 0.99]",
        "[0.9, 1.0]",
        "gammas[1] = 1: each discount must lie in [0, 1)",
    );
    rejected(
        "[0.9, 0.99]",
        "[0.99, 0.9]",
        "gammas[1]: discounts must be strictly ascending (sort the list, drop duplicates)",
    );
    rejected(
        "[0.9, 0.99]",
        "[]",
        "gammas: at least one discount is required",
    );
    rejected(
        "\"mean\"",
        "{\"single\": 2}",
        "combine.single = 2: there are only 2 heads (valid: 0..=1)",
    );
    // shapes
    rejected(
        "\"rewards\": [[1.0, 0.0]]",
        "\"rewards\": []",
        "rewards: needs at least one time step ([T][N] with T ≥ 1)",
    );
    rejected(
        "\"rewards\": [[1.0, 0.0]]",
        "\"rewards\": [[]]",
        "rewards[0]: needs at least one env ([T][N] with N ≥ 1)",
    );
    rejected(
        "\"terminated\": [[0, 0]]",
        "\"terminated\": [[0, 0], [0, 0]]",
        "terminated: has 2 entries, expected 1 (shape [T][N])",
    );
    rejected(
        "\"truncated\": [[0, 1]]",
        "\"truncated\": [[0]]",
        "truncated[0]: has 1 entries, expected 2 (shape [T][N])",
    );
    rejected(
        "[1.0, 1.0]]]",
        "[1.0]]]",
        "values[1][1]: has 1 entries, expected 2 (shape [T+1][N][H])",
    );
    rejected(
        "\"values\": [",
        "\"values\": [[[0.5, 2.0], [0.1, 0.2]], ",
        "values: has 3 entries, expected 2 (shape [T+1][N][H])",
    );
    rejected(
        "\"combine\": \"mean\",",
        "\"combine\": \"mean\", \"bootstrap_truncated\": true,",
        "final_values: required when bootstrap_truncated is true ([T][N][H] values of the true final observations)",
    );
    rejected(
        "\"combine\": \"mean\",",
        "\"combine\": \"mean\", \"final_values\": [[[0.0, 0.0]]],",
        "final_values[0]: has 1 entries, expected 2 (shape [T][N][H])",
    );
}

#[test]
fn a_batch_names_the_case() {
    let batch = |second: &str| format!(r#"{{"cases": [{GOOD}, {second}]}}"#);
    for (from, to, message) in [
        ("0.95", "2", "cases[1].lambda: 2 must lie in [0, 1]"),
        (
            "[0.9, 0.99]",
            "[0.99, 0.9]",
            "cases[1].gammas[1]: discounts must be strictly ascending (sort the list, drop duplicates)",
        ),
        (
            "[[1.0, 0.0]]",
            "[[NaN, 0.0]]",
            "cases[1].rewards[0][0]: NaN is not allowed: every number must be finite",
        ),
        (
            "[1.0, 1.0]]]",
            "[1.0]]]",
            "cases[1].values[1][1]: has 1 entries, expected 2 (shape [T+1][N][H])",
        ),
    ] {
        let e = compute_json(&batch(&GOOD.replace(from, to))).expect_err(message);
        assert_eq!(e.to_string(), message);
    }
    let e = compute_json(&batch(&GOOD.replace("\"mean\"", "{\"single\": 5}"))).unwrap_err();
    assert!(
        matches!(e, CaseError::Parameter { case: Some(1), .. }),
        "{e:?}"
    );
    // A good batch answers `{"results": [...]}`, one per case.
    let out: Value = serde_json::from_str(&compute_json(&batch(GOOD)).unwrap()).unwrap();
    assert_eq!(out["results"].as_array().map(Vec::len), Some(2));
}

#[test]
fn text_that_is_not_json_says_so() {
    let e = compute_json("{").unwrap_err();
    assert!(matches!(e, CaseError::NotJson(_)), "{e:?}");
    assert_eq!(
        e.to_string(),
        "input is not valid JSON: EOF while parsing an object at line 1 column 1"
    );
    assert_eq!(
        compute_json("\"x\"").unwrap_err().to_string(),
        "input: invalid type: string \"x\", expected struct Case"
    );
}
