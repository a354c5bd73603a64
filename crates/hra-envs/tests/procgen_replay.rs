//! The procgen port against traces of the real procgen 0.10.7 (`tests/data/procgen/`).

use std::path::{Path, PathBuf};

use hra_envs::procgen::rng::{Mt19937, RandGen};
use hra_envs::procgen::seeding::LevelSeeder;
use hra_envs::procgen::{
    DistributionMode, GameId, NUM_ACTIONS, ProcgenError, ProcgenGame, ProcgenOptions,
    read_trace_file, replay_trace, replay_trace_as,
};

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/procgen")
}

/// The trace files of one game, sorted.
fn traces_of(game: GameId) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(data_dir())
        .expect("tests/data/procgen exists")
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            name.starts_with(&format!("{}-", game.name())) && name.ends_with(".json.gz")
        })
        .collect();
    out.sort();
    out
}

fn read(path: &Path) -> String {
    read_trace_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Replays every trace of `game`; prints the first mismatches of a failing one.
fn check_game(game: GameId) {
    let files = traces_of(game);
    assert!(!files.is_empty(), "no {game} traces in tests/data/procgen");
    let mut failed = Vec::new();
    for mode in ["easy", "hard"] {
        assert!(
            files
                .iter()
                .any(|p| p.to_string_lossy().contains(&format!("-{mode}-"))),
            "no {mode} trace of {game}"
        );
    }
    for path in &files {
        let report = replay_trace_as(game, &read(path)).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        println!("{name}: {report}");
        if !report.is_exact() {
            for m in report.mismatches.iter().take(10) {
                println!("    {m}");
            }
            failed.push(name);
        }
        assert!(report.steps > 0);
    }
    assert!(failed.is_empty(), "traces with mismatches: {failed:?}");
}

#[test]
fn maze_traces_replay_exactly() {
    check_game(GameId::Maze);
}

#[test]
fn heist_traces_replay_exactly() {
    check_game(GameId::Heist);
}

#[test]
fn bigfish_traces_replay_exactly() {
    check_game(GameId::BigFish);
}

#[test]
fn miner_traces_replay_exactly() {
    check_game(GameId::Miner);
}

#[test]
fn chaser_traces_replay_exactly() {
    check_game(GameId::Chaser);
}

#[test]
fn coinrun_traces_replay_exactly() {
    check_game(GameId::CoinRun);
}

#[test]
fn leaper_traces_replay_exactly() {
    check_game(GameId::Leaper);
}

#[test]
fn coinrun_traces_with_walking_enemies_replay_exactly() {
    // levels 63 and 114 hold walking enemies (entity type 5) that move along their paths; the
    // replay compares their positions at every step
    for (name, enemies) in [
        ("coinrun-easy-L63x1.json.gz", 3),
        ("coinrun-easy-L114x1.json.gz", 9),
    ] {
        let text = read(&data_dir().join(name));
        let report = replay_trace_as(GameId::CoinRun, &text).unwrap();
        assert!(report.is_exact(), "{name}: {report}");
        let trace: serde_json::Value = serde_json::from_str(&text).unwrap();
        let step0 = &trace["steps"][0]["entities"];
        let walking = |s: &serde_json::Value| {
            s.as_array()
                .unwrap()
                .iter()
                .filter(|e| e[0].as_i64() == Some(hra_envs::procgen::ids::coinrun::ENEMY as i64))
                .map(|e| e[1].as_f64().unwrap())
                .collect::<Vec<f64>>()
        };
        let (first, later) = (walking(step0), walking(&trace["steps"][50]["entities"]));
        assert_eq!(first.len(), enemies, "{name}");
        assert!(first != later, "{name}: the enemies do not walk");
    }
}

#[test]
fn jumper_traces_replay_exactly() {
    check_game(GameId::Jumper);
}

#[test]
fn caveflyer_traces_replay_exactly() {
    check_game(GameId::CaveFlyer);
}

#[test]
fn starpilot_traces_replay_exactly() {
    check_game(GameId::StarPilot);
}

#[test]
fn climber_traces_replay_exactly() {
    check_game(GameId::Climber);
}

#[test]
fn ninja_traces_replay_exactly() {
    check_game(GameId::Ninja);
}

#[test]
fn fruitbot_traces_replay_exactly() {
    check_game(GameId::FruitBot);
}

#[test]
fn plunder_traces_replay_exactly() {
    check_game(GameId::Plunder);
}

#[test]
fn dodgeball_traces_replay_exactly() {
    check_game(GameId::Dodgeball);
}

#[test]
fn bossfight_traces_replay_exactly() {
    check_game(GameId::BossFight);
}

#[test]
fn the_level_seeding_trace_changes_levels() {
    let report = replay_trace(&read(&data_dir().join("maze-easy-L1000x50.json.gz"))).unwrap();
    assert!(report.is_exact(), "{report}");
    assert!(report.episodes_ended >= 1);
}

#[test]
fn replay_reports_where_a_trace_differs() {
    let text = read(&data_dir().join("maze-easy-L2x1.json.gz"));
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let r = v["steps"][5]["step_rand_int"].as_i64().unwrap();
    v["steps"][5]["step_rand_int"] = (r + 1).into();
    let x = v["steps"][9]["entities"][0][1].as_f64().unwrap();
    v["steps"][9]["entities"][0][1] = (x + 0.5).into();
    v["steps"][12]["entities"][0][0] = 3.into();
    let report = replay_trace(&v.to_string()).unwrap();
    assert_eq!(report.mismatch_count, 3, "{:?}", report.mismatches);
    let m = &report.mismatches;
    assert_eq!((m[0].step, m[0].field.as_str()), (Some(5), "step_rand_int"));
    assert_eq!(m[0].expected, (r + 1).to_string());
    assert_eq!(m[0].got, r.to_string());
    assert_eq!((m[1].step, m[1].field.as_str()), (Some(9), "entities[0].x"));
    assert_eq!(
        (m[2].step, m[2].field.as_str()),
        (Some(12), "entities[0].type")
    );
    assert!(report.to_string().contains("3 mismatches"));
}

#[test]
fn a_trace_of_another_game_is_an_error() {
    let maze = read(&traces_of(GameId::Maze)[0]);
    let err = replay_trace_as(GameId::Heist, &maze).unwrap_err();
    assert!(
        matches!(err, ProcgenError::TraceGameMismatch { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("maze") && err.to_string().contains("heist"));

    let nonsense = maze.replacen("\"game\":\"maze\"", "\"game\":\"mase\"", 1);
    assert_eq!(
        replay_trace(&nonsense).unwrap_err(),
        ProcgenError::UnknownGame("mase".into())
    );
}

#[test]
fn malformed_traces_and_bad_options_are_errors() {
    assert!(matches!(
        replay_trace("{\"game\": \"maze\"}"),
        Err(ProcgenError::MalformedTrace(_))
    ));
    let maze = read(&traces_of(GameId::Maze)[0]);
    let memory = maze.replacen(
        "\"distribution_mode\":\"easy\"",
        "\"distribution_mode\":\"memory\"",
        1,
    );
    assert!(matches!(
        replay_trace(&memory),
        Err(ProcgenError::UnsupportedDistributionMode { .. })
    ));
    let weird = maze.replacen(
        "\"distribution_mode\":\"easy\"",
        "\"distribution_mode\":\"medium\"",
        1,
    );
    assert_eq!(
        replay_trace(&weird).unwrap_err(),
        ProcgenError::UnknownDistributionMode("medium".into())
    );

    let opts = ProcgenOptions {
        start_level: i32::MAX as u32,
        num_levels: 10,
        ..ProcgenOptions::new(GameId::Maze)
    };
    assert!(matches!(
        ProcgenGame::new(opts),
        Err(ProcgenError::LevelRangeTooLarge(_))
    ));
    let mut game = ProcgenGame::new(ProcgenOptions::new(GameId::Maze)).unwrap();
    assert_eq!(
        game.try_act(NUM_ACTIONS),
        Err(ProcgenError::InvalidAction(15))
    );
    assert_eq!(GameId::parse("bigfish").unwrap(), GameId::BigFish);
    assert!(matches!(
        DistributionMode::parse_for(GameId::BigFish, "extreme"),
        Err(ProcgenError::UnsupportedDistributionMode { .. })
    ));
}

#[test]
fn mt19937_matches_the_cpp_standard() {
    // [rand.predef]: the 10000th consecutive output of a default-constructed mt19937
    let mut mt = Mt19937::default();
    let v = (0..10_000).map(|_| mt.next_u32()).last().unwrap();
    assert_eq!(v, 4_123_659_995);
    // the first outputs of seed 5489 (the reference implementation mt19937ar.c)
    let mut mt = Mt19937::new(5489);
    assert_eq!(mt.next_u32(), 3_499_211_612);
    assert_eq!(mt.next_u32(), 581_869_302);
}

#[test]
fn randgen_derives_numbers_like_procgen() {
    // mt19937(0): 2357136044, 2546248239, 3071714933, ...
    let mut r = RandGen::seeded(0);
    assert_eq!(r.randint_raw(), 2_357_136_044u32 as i32);
    let mut r = RandGen::seeded(0);
    assert_eq!(r.randn(10), (2_357_136_044u32 % 10) as i32);
    assert_eq!(r.randint(5, 8), 5 + (2_546_248_239u32 % 3) as i32);
    let x = (3_071_714_933f64 / 4_294_967_296f64) as f32;
    assert_eq!(r.rand01(), x);
    // rand01 of seed 0 is bg_pct_x of level 0 in every trace
    assert!((f64::from(RandGen::seeded(0).rand01()) - 0.548_813_52).abs() < 1e-7);
    // randrange, choose_n without enough elements, simple_choose distinct
    let mut r = RandGen::seeded(3);
    let v = r.randrange(2.0, 4.0);
    assert!((2.0..=4.0).contains(&v));
    assert_eq!(r.choose_n(&[1, 2, 3], 5), vec![1, 2, 3]);
    let picks = r.simple_choose(10, 10);
    let mut sorted = picks.clone();
    sorted.sort();
    assert_eq!(sorted, (0..10).collect::<Vec<_>>());
    // randint over the full int range (num_levels = 0)
    let mut r = RandGen::seeded(1);
    let mut s = RandGen::seeded(1);
    assert_eq!(
        r.randint(0, i32::MAX),
        (s.randint_raw() as u32 % i32::MAX as u32) as i32
    );
}

#[test]
fn level_seeds_follow_vecgame() {
    // num_levels = 1: always the start level
    let mut one = LevelSeeder::new(0, 1, 7, 0);
    assert!((0..5).all(|_| one.next_seed() == 7));
    // the 50-level trace starts at level 1040
    let mut fifty = LevelSeeder::new(1007, 50, 1000, 0);
    assert_eq!(fifty.next_seed(), 1040);
    assert_eq!(fifty.range(), (1000, 1050));
    let mut any = LevelSeeder::new(5, 0, 0, 3);
    assert_eq!(any.range(), (0, i32::MAX));
    assert!(any.next_seed() >= 0);
}

/// SplitMix64 for the fuzz actions.
struct Mix(u64);

impl Mix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

fn fuzz(game: GameId, mode: DistributionMode, steps: usize, seed: u64) {
    let opts = ProcgenOptions {
        distribution_mode: mode,
        rand_seed: seed as u32,
        ..ProcgenOptions::new(game)
    };
    let mut env = ProcgenGame::new(opts).unwrap();
    let (w, h) = (env.grid().width(), env.grid().height());
    let mut mix = Mix(seed);
    let mut episodes = 0;
    for _ in 0..steps {
        let (reward, first) = env.act((mix.next() % NUM_ACTIONS as u64) as usize);
        assert!(reward.is_finite());
        // fruitbot's food costs 4 (`PENALTY`); every other ported game's rewards are positive
        assert!(
            reward >= 0.0 || game == GameId::FruitBot,
            "{game}: reward {reward}"
        );
        episodes += usize::from(first);
        let g = env.grid();
        assert_eq!((g.width(), g.height()), (w, h), "{game}: grid size changed");
        assert_eq!(g.cells().len(), (w * h) as usize);
        let a = env.agent();
        assert_eq!(a.kind, 0, "{game}: entity 0 is not the agent");
        // what every game guarantees: an agent out of the world ends the episode. (A grown
        // bigfish at a wall is blocked in all directions by its out-of-world corners and
        // procgen's snap-back can then move its centre past the edge, as in the C++.)
        assert!(
            a.x + a.rx >= 0.0
                && a.y + a.ry >= 0.0
                && a.x - a.rx <= w as f32
                && a.y - a.ry <= h as f32,
            "{game}: agent ({}, {}) out of the world",
            a.x,
            a.y
        );
        if game != GameId::BigFish && game != GameId::Leaper {
            // blocking tests the corners at 98% of the radius, so the agent may overlap a wall
            // by 2% (a growing bigfish may overlap more, and a leaper log carries the frog past
            // the edge until it is out of the world, which ends the episode)
            let (sx, sy) = (0.02 * a.rx + 1e-3, 0.02 * a.ry + 1e-3);
            assert!(
                a.x - a.rx >= -sx && a.x + a.rx <= w as f32 + sx,
                "{game}: agent x {} outside the world",
                a.x
            );
            assert!(
                a.y - a.ry >= -sy && a.y + a.ry <= h as f32 + sy,
                "{game}: agent y {} outside the world",
                a.y
            );
        }
        assert!(env.cur_time() >= 0 && env.cur_time() < env.timeout());
        assert!(
            env.entities()
                .iter()
                .all(|e| e.x.is_finite() && e.y.is_finite())
        );
    }
    assert!(
        episodes > 0 || steps < 6000,
        "{game}: no episode ended in {steps} steps"
    );
}

#[test]
fn random_play_keeps_invariants() {
    // 10⁴ random steps per game (2 modes × 5,000); `cargo test --release -- --ignored` runs 10⁶
    for game in GameId::ALL {
        for mode in [DistributionMode::Easy, DistributionMode::Hard] {
            fuzz(game, mode, 5_000, 11);
        }
    }
}

#[test]
#[ignore = "long; run with --release -- --ignored"]
/// 10⁶ random steps per game: 2 modes × 4 seeds × 125,000 steps.
fn random_play_keeps_invariants_long() {
    for game in GameId::ALL {
        for mode in [DistributionMode::Easy, DistributionMode::Hard] {
            for seed in 0..4 {
                fuzz(game, mode, 125_000, seed);
            }
        }
    }
}

/// Traces of the real procgen 0.10.7 played by a scripted policy that reads the state, for
/// rules random actions never reach (`tests/data/procgen/scripted/README.md`).
#[test]
fn scripted_traces_replay_exactly() {
    let dir = data_dir().join("scripted");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/data/procgen/scripted exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".json.gz"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 8, "the eight scripted traces");
    let mut failed = Vec::new();
    for path in &files {
        let report = replay_trace(&read(path)).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        println!("{name}: {report}");
        if !report.is_exact() {
            for m in report.mismatches.iter().take(10) {
                println!("    {m}");
            }
            failed.push(name);
        }
    }
    assert!(failed.is_empty(), "traces with mismatches: {failed:?}");
}
