//! `hra plot` end to end: two tiny runs (seeds 1 and 2 of one config) drawn as a PNG of the set
//! size and as an SVG whose legend names the seed group; bad input exits with code 2 and a
//! one-line message naming the problem.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

mod support;

fn hra() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hra"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    support::scratch_dir("plot", name)
}

fn text(o: &Output) -> String {
    support::output_text(o)
}

/// Two tiny runs of configs/tiny/multiroom-ppo.json, seeds 1 and 2, trained once per test
/// process.
fn tiny_runs() -> &'static [PathBuf; 2] {
    static RUNS: OnceLock<[PathBuf; 2]> = OnceLock::new();
    RUNS.get_or_init(|| {
        let dir = scratch("runs");
        let runs = [dir.join("seed1"), dir.join("seed2")];
        for (seed, out) in [1, 2].iter().zip(&runs) {
            let o = hra()
                .current_dir(root())
                .arg("train")
                .arg("configs/tiny/multiroom-ppo.json")
                .arg("--set")
                .arg(format!("seed={seed}"))
                .arg("--out")
                .arg(out)
                .output()
                .expect("run hra train");
            assert!(o.status.success(), "hra train seed {seed}: {}", text(&o));
        }
        runs
    })
}

fn plot(args: &[&Path]) -> Output {
    let mut cmd = hra();
    cmd.current_dir(root()).arg("plot");
    for a in args {
        cmd.arg(a);
    }
    cmd.output().expect("run hra plot")
}

/// Width and height of a PNG file, from its IHDR chunk, after checking the signature.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.len() > 33, "{}: too short for a PNG", path.display());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR", "first chunk is IHDR");
    let word =
        |at: usize| u32::from_be_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    (word(16), word(20))
}

/// The stderr of a run that must fail with code 2: one line naming `needle`.
fn assert_input_error(o: &Output, needle: &str) {
    assert_eq!(o.status.code(), Some(2), "{}", text(o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    assert!(stderr.contains(needle), "names {needle:?}: {stderr}");
}

#[test]
fn two_seeds_make_a_png_of_the_set_size() {
    let [a, b] = tiny_runs();
    let dir = scratch("png");
    let out = dir.join("curves.png");
    let o = plot(&[a, b, Path::new("--out"), &out]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("curves.png"),
        "{}",
        text(&o)
    );
    assert_eq!(png_size(&out), (1200, 500));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn svg_legend_names_the_seed_group() {
    let [a, b] = tiny_runs();
    let dir = scratch("svg");
    let out = dir.join("curves.svg");
    let o = plot(&[a, b, Path::new("--out"), &out]);
    assert!(o.status.success(), "{}", text(&o));
    let svg = std::fs::read_to_string(&out).expect("read svg");
    assert!(svg.starts_with("<svg"), "an SVG document");
    assert!(
        svg.contains("tiny-multiroom-ppo (2 seeds, mean ± std)"),
        "legend label of the group"
    );
    assert!(svg.contains("held-out test return"), "panel caption");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn one_run_defaults_to_curves_png_in_its_directory() {
    let [a, _] = tiny_runs();
    let dir = scratch("one");
    let run = dir.join("run");
    for entry in std::fs::read_dir(a).expect("run dir") {
        let path = entry.expect("entry").path();
        // curves.png too is left behind: the trainer may already have written one.
        if path.is_file() && !path.ends_with("curves.png") {
            std::fs::create_dir_all(&run).expect("copy dir");
            std::fs::copy(&path, run.join(path.file_name().expect("name"))).expect("copy");
        }
    }
    let o = plot(&[&run]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(png_size(&run.join("curves.png")), (1200, 500));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_inputs_exit_2_naming_the_problem() {
    let [a, _] = tiny_runs();
    let dir = scratch("bad");
    let missing = dir.join("no-such-run");
    assert_input_error(
        &plot(&[&missing, Path::new("--out"), &dir.join("x.png")]),
        "no-such-run: no such run directory",
    );
    let bmp = dir.join("x.bmp");
    assert_input_error(&plot(&[a, Path::new("--out"), &bmp]), "--out");
    assert!(!bmp.exists(), "nothing written");
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).expect("dir");
    assert_input_error(
        &plot(&[&empty, Path::new("--out"), &dir.join("x.png")]),
        "no metrics.csv",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
