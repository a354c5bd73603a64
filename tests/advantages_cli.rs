//! `hra advantages` end to end: every oracle case through the binary, and malformed input
//! rejected with a one-line error naming the field and exit code 2.

use std::io::Write;
use std::process::{Command, Stdio};

use serde_json::Value;

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/crates/hra-core/tests/data/advantage-cases.json"
);

fn run(stdin: &str, args: &[&str]) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hra"))
        .arg("advantages")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the hra binary runs");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(stdin.as_bytes())
        .expect("write stdin");
    let out = child.wait_with_output().expect("hra finishes");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().expect("number")],
        other => panic!("expected numbers, got {other}"),
    }
}

#[test]
fn every_fixture_case_through_the_cli() {
    let (code, stdout, stderr) = run("", &["--input", FIXTURE]);
    assert_eq!(code, 0, "stderr: {stderr}");
    let out: Value = serde_json::from_str(&stdout).expect("stdout is JSON");
    let fixture: Value = serde_json::from_str(&std::fs::read_to_string(FIXTURE).unwrap()).unwrap();
    let cases = fixture["cases"].as_array().unwrap();
    let results = out["results"].as_array().expect("{\"results\": [...]}");
    assert_eq!(results.len(), cases.len());
    for (case, result) in cases.iter().zip(results) {
        let name = case["name"].as_str().unwrap();
        assert_eq!(result["name"], case["name"]);
        for key in [
            "advantages",
            "returns",
            "combined",
            "weights",
            "head_gammas",
        ] {
            let (a, e) = (floats(&result[key]), floats(&case["expected"][key]));
            assert_eq!(a.len(), e.len(), "{name}: {key} length");
            for (i, (a, e)) in a.iter().zip(&e).enumerate() {
                assert!(
                    (a - e).abs() <= 1e-6 + 1e-5 * e.abs(),
                    "{name}: {key}[{i}] = {a}, expected {e}"
                );
            }
        }
    }
}

#[test]
fn one_case_on_stdin() {
    let case = r#"{"gammas": [0.9, 0.99], "lambda": 0.95, "combine": "hyperbolic", "k": 0.1,
        "rewards": [[1.0]], "terminated": [[1]], "truncated": [[0]], "values": [[[0.5, 2.0]], [[9.0, 9.0]]]}"#;
    let (code, stdout, stderr) = run(case, &[]);
    assert_eq!(code, 0, "stderr: {stderr}");
    let out: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(floats(&out["advantages"]), vec![0.5, -1.0]);
    assert_eq!(floats(&out["head_gammas"]), vec![0.9, 0.99]);
    assert_eq!(out["weights"].as_array().unwrap().len(), 2);
}

fn assert_rejected(input: &str, field: &str) {
    let (code, stdout, stderr) = run(input, &[]);
    assert_eq!(code, 2, "exit code for {input}; stderr {stderr}");
    assert!(stdout.is_empty(), "no output on error");
    assert_eq!(stderr.trim().lines().count(), 1, "one-line error: {stderr}");
    assert!(
        stderr.contains(field),
        "error should name `{field}`: {stderr}"
    );
}

const GOOD: &str = r#"{"gammas": [0.9, 0.99], "lambda": 0.95, "combine": "mean",
    "rewards": [[1.0, 0.0]], "terminated": [[0, 0]], "truncated": [[0, 1]],
    "values": [[[0.5, 2.0], [0.1, 0.2]], [[9.0, 9.0], [1.0, 1.0]]]}"#;

#[test]
fn malformed_inputs_name_the_field() {
    assert_eq!(run(GOOD, &[]).0, 0);
    // wrong shape
    assert_rejected(&GOOD.replace("[1.0, 1.0]]]", "[1.0]]]"), "values[1][1]");
    assert_rejected(
        &GOOD.replace(r#""rewards": [[1.0, 0.0]]"#, r#""rewards": [[1.0]]"#),
        "terminated[0]",
    );
    // γ ≥ 1, unsorted γ
    assert_rejected(&GOOD.replace("[0.9, 0.99]", "[0.9, 1.0]"), "gammas[1]");
    assert_rejected(&GOOD.replace("[0.9, 0.99]", "[0.99, 0.9]"), "gammas[1]");
    // unknown combine mode
    assert_rejected(&GOOD.replace("\"mean\"", "\"median\""), "combine");
    // NaN (as Python's json writes it)
    assert_rejected(
        &GOOD.replace("[[1.0, 0.0]]", "[[NaN, 0.0]]"),
        "rewards[0][0]",
    );
    // beyond f32's range (the buffers are f32): refused, not computed to `null`
    assert_rejected(
        &GOOD.replace("[[1.0, 0.0]]", "[[1e308, 0.0]]"),
        "rewards[0][0]: 1e308 is beyond f32's range",
    );
    // each number fits f32, the advantage r + γ·V' − V does not
    assert_rejected(
        &GOOD
            .replace("[[1.0, 0.0]]", "[[3e38, 0.0]]")
            .replace("[[0.5, 2.0]", "[[-3e38, 2.0]"),
        "rewards: with these rewards and values advantages[0][0] overflows f32",
    );
    // a batch names the case
    assert_rejected(
        &format!(r#"{{"cases": [{GOOD}, {}]}}"#, GOOD.replace("0.95", "2")),
        "cases[1].lambda",
    );
    // not JSON at all, missing file
    assert_rejected("{", "JSON");
    let (code, _, stderr) = run("", &["--input", "/nonexistent/cases.json"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--input"));
}
