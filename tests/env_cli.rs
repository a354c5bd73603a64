//! `hra env replay | bench | show`: exit codes, output, golden ASCII.

use std::path::PathBuf;
use std::process::{Command, Output};

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("crates/hra-envs/tests/data/minigrid")
}

fn traces() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(fixtures())
        .expect("the MiniGrid traces live in crates/hra-envs/tests/data/minigrid")
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("MiniGrid-")
        })
        .collect();
    v.sort();
    v
}

fn hra(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hra"))
        .args(args)
        .output()
        .expect("hra runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn temp_file(name: &str, contents: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("hra-env-cli-{}-{name}", std::process::id()));
    std::fs::write(&p, contents).unwrap();
    p
}

/// `hra env replay FILES…`: exit code 0 and one line per file, returned.
fn replay_all(files: &[PathBuf]) -> String {
    let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
    let mut args = vec!["env", "replay"];
    args.extend(names.iter().map(String::as_str));
    let out = hra(&args);
    let text = stdout(&out);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        text.lines().count(),
        files.len(),
        "one line per file:\n{text}"
    );
    text
}

#[test]
fn replay_of_every_recorded_trace_has_zero_mismatches() {
    let files = traces();
    assert_eq!(files.len(), 5);
    let text = replay_all(&files);
    let mut steps = 0;
    for line in text.lines() {
        assert!(line.ends_with("mismatches 0"), "{line}");
        let s: usize = line
            .split("steps ")
            .nth(1)
            .and_then(|r| r.split(',').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no step count in {line}"));
        steps += s;
    }
    assert_eq!(steps, 416 + 1605 + 1030 + 900 + 1108);
}

#[test]
fn replay_mismatch_exits_1_with_the_first_one_in_detail() {
    let path = fixtures().join("MiniGrid-MultiRoom-N2-S4-v0.seed0.json");
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["episodes"][2]["steps"][1]["agent_pos"] = serde_json::json!([0, 0]);
    let bad = temp_file("mismatch.json", &doc.to_string());
    let out = hra(&["env", "replay", bad.to_str().unwrap()]);
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("mismatches 1"), "{text}");
    assert!(
        text.contains("episode 2 step t=2: agent_pos differs"),
        "{text}"
    );
    assert!(text.contains("expected: (0, 0)"), "{text}");
    std::fs::remove_file(bad).ok();
}

#[test]
fn malformed_or_missing_traces_exit_2() {
    let bad = temp_file(
        "malformed.json",
        "{\"schema\": \"minigrid-trace/1\", \"episodes\": 3}",
    );
    let out = hra(&["env", "replay", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("malformed trace") && err.contains("malformed.json"),
        "{err}"
    );
    std::fs::remove_file(bad).ok();

    let out = hra(&["env", "replay", "/nonexistent/trace.json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read trace"));

    // A trace that would replay nothing (no episode, or an episode without steps) is refused,
    // not passed with 0 mismatches.
    let path = fixtures().join("MiniGrid-MultiRoom-N2-S4-v0.seed0.json");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut no_episodes = doc.clone();
    no_episodes["episodes"] = serde_json::json!([]);
    let mut no_steps = doc;
    no_steps["episodes"][1]["steps"] = serde_json::json!([]);
    no_steps["episodes"][1]["actions"] = serde_json::json!([]);
    for (name, trace, needle) in [
        ("no-episodes.json", no_episodes, "field `episodes` is empty"),
        ("no-steps.json", no_steps, "episode 1: `steps` is empty"),
    ] {
        let bad = temp_file(name, &trace.to_string());
        let out = hra(&["env", "replay", bad.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{needle:?} not in {err}");
        std::fs::remove_file(bad).ok();
    }
}

#[test]
fn show_prints_the_level_of_python_reset_seed_0() {
    // Golden: the trace's `ascii` (Python's pprint_grid) of reset(seed=0).
    let path = fixtures().join("MiniGrid-MultiRoom-N4-S5-v1.seed0.json");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(doc["episodes"][0]["reset_seed"], 0);
    let want: Vec<&str> = doc["episodes"][0]["initial_state"]["ascii"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap())
        .collect();
    let out = hra(&["env", "show", "MiniGrid-MultiRoom-N4-S5-v1", "--seed", "0"]);
    assert_eq!(out.status.code(), Some(0));
    let text = stdout(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "MiniGrid-MultiRoom-N4-S5-v1  seed 0");
    assert_eq!(&lines[1..26], &want[..], "\n{text}");
    assert!(
        lines[26].starts_with("agent (") && lines[26].contains("4 rooms, max_steps 80"),
        "{}",
        lines[26]
    );
    assert!(lines[27].starts_with("legend:"));
}

#[test]
fn unknown_env_and_bad_args_exit_2() {
    let out = hra(&["env", "show", "MiniGrid-Nope-v0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("MiniGrid-FourRooms-v0"));
    let out = hra(&["env", "bench", "MiniGrid-Nope-v0", "--steps", "10"]);
    assert_eq!(out.status.code(), Some(2));
    let out = hra(&["env", "bench", "MiniGrid-FourRooms-v0", "--obs", "pixels"]);
    assert_eq!(out.status.code(), Some(2));
    let out = hra(&["env", "bench", "MiniGrid-FourRooms-v0", "--threads", "0"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn bench_prints_the_table() {
    for obs in ["symbolic", "rgb"] {
        let out = hra(&[
            "env",
            "bench",
            "MiniGrid-FourRooms-v0",
            "--steps",
            "3000",
            "--envs",
            "4",
            "--obs",
            obs,
            "--resets",
            "20",
        ]);
        let text = stdout(&out);
        assert_eq!(out.status.code(), Some(0), "{text}");
        for row in ["single env", "VecEnv x4 threads=1", "VecEnv x4 threads=2"] {
            let line = text
                .lines()
                .find(|l| l.starts_with(row))
                .unwrap_or_else(|| panic!("no row {row}:\n{text}"));
            let cols: Vec<&str> = line[28..].split_whitespace().collect();
            assert_eq!(cols[0].parse::<u64>().unwrap(), 3000, "{line}");
            assert!(cols[3].parse::<f64>().unwrap() > 0.0, "{line}");
        }
        assert!(text.contains("mean reset (level generation):"), "{text}");
    }
}

fn procgen_traces() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("crates/hra-envs/tests/data/procgen");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("the procgen traces live in crates/hra-envs/tests/data/procgen")
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".json.gz"))
        .collect();
    v.sort();
    v
}

#[test]
fn replay_of_every_procgen_trace_has_zero_mismatches() {
    let files = procgen_traces();
    // five per game (easy L0, L1, L2, L1000x50, hard L0) and coinrun's two levels with enemies
    let expected = 5 * hra_envs::procgen::GameId::ALL.len() + 2;
    assert_eq!(
        files.len(),
        expected,
        "every shared trace of the ported games"
    );
    let text = replay_all(&files);
    for (line, file) in text.lines().zip(&files) {
        let game = file.file_name().unwrap().to_string_lossy();
        let game = game.split('-').next().unwrap();
        assert!(line.contains(&format!("procgen {game}:")), "{line}");
        assert!(line.ends_with("mismatches 0"), "{line}");
    }
}

#[test]
fn procgen_replay_mismatch_exits_1_and_bad_traces_exit_2() {
    let files = procgen_traces();
    let maze = files
        .iter()
        .find(|p| p.ends_with("maze-easy-L0x1.json.gz"))
        .unwrap();
    let mut doc: serde_json::Value =
        serde_json::from_str(&hra_envs::procgen::read_trace_file(maze).unwrap()).unwrap();
    doc["steps"][3]["step_rand_int"] = serde_json::json!(-1);
    let bad = temp_file("procgen-mismatch.json", &doc.to_string());
    let out = hra(&["env", "replay", bad.to_str().unwrap()]);
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("first mismatch"), "{text}");
    assert!(text.contains("step 3: step_rand_int"), "{text}");
    std::fs::remove_file(bad).ok();

    // A trace of another game than --game asks for, an unknown game, a MiniGrid trace with
    // --game, a trace of no procgen game: one line on stderr, exit 2.
    let minigrid = fixtures().join("MiniGrid-MultiRoom-N2-S4-v0.seed0.json");
    let mut unported = doc.clone();
    unported["game"] = serde_json::json!("pacman");
    let unported = temp_file("procgen-pacman.json", &unported.to_string());
    let mut stepless = doc.clone();
    stepless["steps"] = serde_json::json!([]);
    let stepless = temp_file("procgen-no-steps.json", &stepless.to_string());
    for (args, needle) in [
        (
            vec!["--game", "heist", maze.to_str().unwrap()],
            "trace is of game `maze`, expected `heist`",
        ),
        (
            vec!["--game", "pong", maze.to_str().unwrap()],
            "--game: unknown procgen game `pong`",
        ),
        (
            vec!["--game", "maze", minigrid.to_str().unwrap()],
            "a MiniGrid trace, not procgen maze",
        ),
        (
            vec![stepless.to_str().unwrap()],
            "malformed procgen trace: `steps` is empty",
        ),
        (
            vec![unported.to_str().unwrap()],
            "unknown procgen game `pacman`: use bigfish, bossfight, caveflyer, chaser, climber, coinrun, dodgeball, fruitbot, heist, jumper, leaper, maze, miner, ninja, plunder, starpilot",
        ),
    ] {
        let mut a = vec!["env", "replay"];
        a.extend(args);
        let out = hra(&a);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{needle:?} not in {err}");
    }
    std::fs::remove_file(unported).ok();
    std::fs::remove_file(stepless).ok();
}

#[test]
fn procgen_ids_of_unknown_games_and_modes_are_one_line_errors() {
    for (id, needle) in [
        (
            "procgen-pong-v0",
            "unknown procgen game `pong`: use bigfish",
        ),
        (
            "procgen-coinrun-extreme-v0",
            "`extreme` is not supported for coinrun: use procgen-coinrun-v0 (easy) or procgen-coinrun-hard-v0 (hard)",
        ),
        (
            "procgen-maze-memory-v0",
            "`memory` is not supported for maze",
        ),
        (
            "procgen-maze-hard",
            "use procgen-maze-v0 (easy) or procgen-maze-hard-v0 (hard)",
        ),
    ] {
        for cmd in ["bench", "show"] {
            let out = hra(&["env", cmd, id]);
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{cmd} {id}: {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{err}");
            assert!(err.contains(needle), "{needle:?} not in {err}");
        }
    }
}

#[test]
fn show_and_bench_procgen() {
    let out = hra(&["env", "show", "procgen-maze-v0", "--seed", "3"]);
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(text.starts_with("procgen-maze-v0  seed 3\n"), "{text}");
    assert!(
        text.contains('#') && text.contains('C'),
        "walls and cheese:\n{text}"
    );
    assert_eq!(
        stdout(&hra(&["env", "show", "procgen-maze-v0", "--seed", "3"])),
        text,
        "the same level for the same seed"
    );
    assert_ne!(
        stdout(&hra(&["env", "show", "procgen-maze-v0", "--seed", "4"])),
        text
    );

    // RGB by default for procgen; no ratio against figures stored from another machine, the
    // side-by-side script is named instead.
    let out = hra(&[
        "env",
        "bench",
        "procgen-heist-v0",
        "--steps",
        "50000",
        "--envs",
        "4",
        "--threads",
        "1",
        "--resets",
        "10",
        "--art",
        "hra",
    ]);
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(text.contains("obs=rgb [64, 64, 3]"), "{text}");
    assert!(!text.contains(" vs "), "{text}");
    assert!(text.contains("tools/procgen_speed.py"), "{text}");
    let out = hra(&[
        "env",
        "bench",
        "procgen-heist-v0",
        "--obs",
        "symbolic",
        "--art",
        "hra",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("has no symbolic observation"));
}

fn procgen_data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("crates/hra-envs/tests/data/procgen")
}

fn hra_with_cache(cache: &std::path::Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hra"))
        .args(args)
        .env("HRA_CACHE_DIR", cache)
        .output()
        .expect("hra runs")
}

fn png_size(path: &std::path::Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG", "{} is a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

/// `hra env frames TRACE --at … --out STRIP.png --art hra`: a strip of 64×64 frames side by side;
/// bad `--at` lists are one-line errors with exit 2.
#[test]
fn frames_writes_a_strip_of_observations() {
    let trace = procgen_data().join("coinrun-easy-L0x1.json.gz");
    let out = std::env::temp_dir().join(format!("hra-env-cli-{}-strip.png", std::process::id()));
    let t = trace.to_str().unwrap();
    let o = hra(&[
        "env",
        "frames",
        t,
        "--at",
        "0,1,2,5",
        "--out",
        out.to_str().unwrap(),
        "--art",
        "hra",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(png_size(&out), (4 * 64, 64));
    let o = hra(&[
        "env",
        "frames",
        t,
        "--at",
        "2,1",
        "--out",
        out.to_str().unwrap(),
        "--art",
        "hra",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--at"));
    let o = hra(&[
        "env",
        "frames",
        t,
        "--at",
        "0,99999",
        "--out",
        out.to_str().unwrap(),
        "--art",
        "hra",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("steps"));
    let _ = std::fs::remove_file(&out);
}

/// Without imported assets the drawing commands stop with one line naming the import command;
/// a file that is not the pinned wheel is refused with exit 2 and leaves no cache behind.
#[test]
fn procgen_art_needs_the_import_and_the_pinned_wheel() {
    let cache = std::env::temp_dir().join(format!("hra-env-cli-{}-cache", std::process::id()));
    let _ = std::fs::remove_dir_all(&cache);
    std::fs::create_dir_all(&cache).unwrap();
    let png = cache.join("x.png");
    let trace = procgen_data().join("maze-easy-L0x1.json.gz");
    for args in [
        vec![
            "env",
            "show",
            "procgen-coinrun-v0",
            "--png",
            png.to_str().unwrap(),
        ],
        vec![
            "env",
            "frames",
            trace.to_str().unwrap(),
            "--at",
            "0",
            "--out",
            png.to_str().unwrap(),
        ],
        vec!["env", "bench", "procgen-maze-v0", "--steps", "10"],
    ] {
        let o = hra_with_cache(&cache, &args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("hra env assets procgen"), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    }
    // hra's own art needs nothing
    let o = hra_with_cache(
        &cache,
        &[
            "env",
            "show",
            "procgen-coinrun-v0",
            "--png",
            png.to_str().unwrap(),
            "--art",
            "hra",
            "--scale",
            "2",
        ],
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(png_size(&png), (128, 128));
    // a wrong wheel, and one that is not there: one line naming --wheel, exit 2, no cache
    let fake =
        cache.join("procgen-0.10.7-cp310-cp310-manylinux_2_17_x86_64.manylinux2014_x86_64.whl");
    std::fs::write(&fake, b"not a wheel").unwrap();
    for (wheel, needle) in [
        (fake, "SHA-256"),
        (cache.join("nowhere.whl"), "cannot read"),
    ] {
        let o = hra_with_cache(
            &cache,
            &[
                "env",
                "assets",
                "procgen",
                "--wheel",
                wheel.to_str().unwrap(),
            ],
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(needle) && err.contains("--wheel"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!cache.join("procgen-0.10.7").exists());
    }
    let _ = std::fs::remove_dir_all(&cache);
}
