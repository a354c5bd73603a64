//! Helpers shared by the root integration tests.

/// A CSV's rows without the wall-clock columns (`sps` and the `*_s` timings): what the same seed
/// on the same CPU backend must reproduce.
pub fn deterministic_columns(csv: &str) -> Vec<String> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let keep: Vec<bool> = header
        .iter()
        .map(|c| *c != "sps" && !c.ends_with("_s"))
        .collect();
    lines
        .map(|l| {
            l.split(',')
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(v, _)| v)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}
