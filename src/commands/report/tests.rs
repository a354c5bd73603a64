//! Unit tests of `hra report`'s score files: bad input names the field, algorithms keep the file order.

use super::*;

fn message(text: &str) -> String {
    match parse_input(text, "f.json") {
        Ok(_) => panic!("{text} parsed"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_input_names_the_field() {
    let m = message(r#"{"tasks": ["a", "b"], "scores": {"x": [[1, 2], [1]]}}"#);
    assert!(m.contains("scores.x[1]: 1 scores but tasks lists 2"), "{m}");
    let m = message(r#"{"tasks": ["a"], "scores": {"x": [[NaN]]}}"#);
    assert!(m.contains("NaN is not a finite score"), "{m}");
    let m = message(r#"{"tasks": ["a"], "scores": {"x": [[-Infinity]]}}"#);
    assert!(m.contains("-Infinity is not a finite score"), "{m}");
    let m = message(r#"{"tasks": ["a"], "scores": {"x": [[1e999]]}}"#);
    assert!(m.contains("beyond f64's range"), "{m}");
    let m = message(r#"{"tasks": ["a"], "scores": {"x": [["1"]]}}"#);
    assert!(m.contains("scores.x[0][0] = \"1\""), "{m}");
    let m = message(r#"{"tasks": ["a"], "scores": {"x": []}}"#);
    assert!(m.contains("scores.x has no runs"), "{m}");
    let m = message(r#"{"tasks": ["a"], "scores": {"x": [[1]]}, "reps": 0}"#);
    assert!(m.contains("reps = 0"), "{m}");
    let m = message(r#"{"scores": {"x": [[1]]}}"#);
    assert!(m.contains("no tasks field"), "{m}");
    let m = message(r#"{"tasks": ["a"], "scores": {}}"#);
    assert!(m.contains("scores is empty"), "{m}");
    let m = message(r#"{"tasks": ["a"], "score": {}}"#);
    assert!(m.contains("unknown field \"score\""), "{m}");
}

#[test]
fn algorithms_keep_the_file_order() {
    let input = parse_input(
        r#"{"tasks": ["a"], "scores": {"z": [[1]], "b": [[2]]}}"#,
        "f",
    )
    .unwrap();
    let names: Vec<&str> = input.algos.iter().map(|(a, _)| a.as_str()).collect();
    assert_eq!(names, ["z", "b"]);
    let report = compute(&input, 10, 0);
    assert_eq!(report.probability_of_improvement.0[0].0, "z>b");
    assert!(table(&input, &report).contains("z > b"));
}
