//! Every case of `tests/data/advantage-cases.json` (provenance in `tests/data/README.md`) through the library:
//! advantages, returns, combined advantage, weights and head discounts within
//! 1e-5 relative / 1e-6 absolute (f32 kernels against the f64 oracle); with the `serde` feature,
//! also through the case parser of `hra_core::cases` (what `hra advantages` runs).

use hra_core::combine::{Combiner, GammaReading, Hyperbolic, RiemannRule, combine, resolve};
use hra_core::gae::{GaeInputs, multi_head_gae};
use serde_json::Value;

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/advantage-cases.json"
);

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().expect("number")],
        other => panic!("expected numbers, got {other}"),
    }
}

fn close(actual: f64, expected: f64) -> bool {
    (actual - expected).abs() <= 1e-6 + 1e-5 * expected.abs()
}

fn assert_all_close(name: &str, what: &str, actual: &[f64], expected: &[f64]) {
    assert_eq!(actual.len(), expected.len(), "{name}: {what} length");
    for (i, (a, e)) in actual.iter().zip(expected).enumerate() {
        assert!(close(*a, *e), "{name}: {what}[{i}] = {a}, expected {e}");
    }
}

fn combiner(case: &Value) -> Combiner {
    match &case["combine"] {
        Value::String(s) if s == "mean" => Combiner::Mean,
        Value::String(s) if s == "largest" => Combiner::Largest,
        Value::String(s) if s == "hyperbolic" => Combiner::Hyperbolic(Hyperbolic {
            k: case["k"].as_f64().expect("k"),
            gammas_are: match case["gammas_are"].as_str() {
                Some("abscissae") => GammaReading::Abscissae,
                _ => GammaReading::HeadDiscounts,
            },
            riemann: match case["riemann"].as_str() {
                Some("upper") => RiemannRule::Upper,
                _ => RiemannRule::Lower,
            },
            normalize: false,
        }),
        Value::Object(o) => Combiner::Single(o["single"].as_u64().expect("single") as usize),
        other => panic!("unknown combine {other}"),
    }
}

#[test]
fn every_fixture_case_matches() {
    let text = std::fs::read_to_string(FIXTURE)
        .expect("tests/data/advantage-cases.json is part of the crate");
    let doc: Value = serde_json::from_str(&text).expect("fixture is JSON");
    let cases = doc["cases"].as_array().expect("cases");
    assert!(cases.len() >= 28, "fixture shrank: {} cases", cases.len());
    for case in cases {
        let name = case["name"].as_str().unwrap_or("?");
        let expected = &case["expected"];
        let configured = floats(&case["gammas"]);
        let resolved = resolve(&configured, &combiner(case)).expect("fixture combiner is valid");
        assert_all_close(
            name,
            "head_gammas",
            resolved.head_gammas.as_slice(),
            &floats(&expected["head_gammas"]),
        );
        assert_all_close(
            name,
            "weights",
            &resolved.weights,
            &floats(&expected["weights"]),
        );

        let rewards: Vec<f32> = floats(&case["rewards"]).iter().map(|&v| v as f32).collect();
        let envs = case["rewards"][0].as_array().expect("[T][N]").len();
        let flag = |key: &str| {
            floats(&case[key])
                .iter()
                .map(|&v| v != 0.0)
                .collect::<Vec<bool>>()
        };
        let (terminated, truncated) = (flag("terminated"), flag("truncated"));
        let values: Vec<f32> = floats(&case["values"]).iter().map(|&v| v as f32).collect();
        let bootstrap = case["bootstrap_truncated"].as_bool().unwrap_or(false);
        let final_values: Option<Vec<f32>> = bootstrap.then(|| {
            floats(&case["final_values"])
                .iter()
                .map(|&v| v as f32)
                .collect()
        });
        let gammas = resolved.head_gammas.as_slice().to_vec();
        let n = rewards.len() * gammas.len();
        let (mut adv, mut ret, mut comb) = (vec![0.0; n], vec![0.0; n], vec![0.0; rewards.len()]);
        let inputs = GaeInputs {
            num_envs: envs,
            gammas: &gammas,
            lambda: case["lambda"].as_f64().expect("lambda"),
            rewards: &rewards,
            terminated: &terminated,
            truncated: &truncated,
            values: &values,
            final_values: final_values.as_deref(),
        };
        multi_head_gae(&inputs, &mut adv, &mut ret);
        combine(&adv, &resolved.weights_f32(), &mut comb);
        let widen = |x: &[f32]| x.iter().map(|&v| v as f64).collect::<Vec<f64>>();
        assert_all_close(
            name,
            "advantages",
            &widen(&adv),
            &floats(&expected["advantages"]),
        );
        assert_all_close(name, "returns", &widen(&ret), &floats(&expected["returns"]));
        assert_all_close(
            name,
            "combined",
            &widen(&comb),
            &floats(&expected["combined"]),
        );
    }
}

#[cfg(feature = "serde")]
#[test]
fn every_fixture_case_through_the_case_parser() {
    use hra_core::cases::{Input, Output, compute_json, parse};
    let text = std::fs::read_to_string(FIXTURE).expect("fixture");
    let input = parse(&text).expect("the fixture parses");
    let Input::Batch(cases) = &input else {
        panic!("the fixture is a batch");
    };
    let output = input.compute().expect("every case computes");
    let printed = compute_json(&text).expect("computes");
    assert_eq!(printed, serde_json::to_string(&output).expect("serialises"));
    let out: Value = serde_json::from_str(&printed).expect("JSON");
    let Output::Batch { results } = output else {
        panic!("a batch answers a batch");
    };
    let doc: Value = serde_json::from_str(&text).expect("fixture is JSON");
    let fixture = doc["cases"].as_array().expect("cases");
    let printed = out["results"].as_array().expect("results");
    assert_eq!((cases.len(), results.len()), (fixture.len(), printed.len()));
    for ((case, parsed), result) in fixture.iter().zip(cases).zip(printed) {
        let name = case["name"].as_str().expect("named");
        assert_eq!(parsed.name(), Some(name));
        let result = result.as_object().expect("one object per case");
        assert_eq!(result.len(), 6, "{name}: name and five outputs");
        for (key, actual) in result {
            if key == "name" {
                assert_eq!(actual, &case["name"]);
            } else {
                assert_all_close(name, key, &floats(actual), &floats(&case["expected"][key]));
            }
        }
    }
}
