//! The procgen games as hra envs: registry, observation shape and determinism, the agent's
//! pixels, the reset/step contract, and the env against the trace-checked `ProcgenGame`.

use std::collections::VecDeque;

use hra_envs::procgen::render::{OBS_LEN, View};
use hra_envs::procgen::{
    DistributionMode, GameId, ProcgenEnv, ProcgenGame, ProcgenOptions, SPACE, WALL_OBJ, env_id,
    env_ids, ids, level_seed_of, parse_env_id,
};
use hra_envs::{Env, EnvError, ObsMode, SplitMix64, make, registered_ids, spec};

const LEFT: usize = 1;
const DOWN: usize = 3;
const NOOP: usize = 4;
const UP: usize = 5;
const RIGHT: usize = 7;

fn obs(env: &dyn Env) -> Vec<u8> {
    let mut buf = vec![0u8; env.spec().obs_len()];
    env.observe(&mut buf);
    buf
}

#[test]
fn every_procgen_id_is_registered_with_an_rgb_spec() {
    let all = registered_ids();
    assert_eq!(env_ids().len(), 2 * GameId::ALL.len());
    for game in GameId::ALL {
        for mode in [DistributionMode::Easy, DistributionMode::Hard] {
            let id = env_id(game, mode);
            let want = match mode {
                DistributionMode::Easy => format!("procgen-{}-v0", game.name()),
                DistributionMode::Hard => format!("procgen-{}-hard-v0", game.name()),
            };
            assert_eq!(id, want);
            assert_eq!(parse_env_id(id), Some((game, mode)));
            assert!(all.contains(&id), "{id} registered");
            let env = make(id, ObsMode::Rgb).expect("makes");
            let s = env.spec();
            assert_eq!(
                (s.id.as_str(), s.num_actions, s.obs_shape),
                (id, 15, [64, 64, 3])
            );
            assert_eq!(&spec(id, ObsMode::Rgb).expect("spec"), s);
            let timeout = ProcgenGame::new(ProcgenOptions::new(game))
                .unwrap()
                .timeout();
            assert_eq!(s.max_episode_steps, timeout as u32, "{id}");
        }
    }
    assert_eq!(
        spec("procgen-maze-v0", ObsMode::Rgb)
            .unwrap()
            .max_episode_steps,
        500
    );
    assert_eq!(
        spec("procgen-heist-v0", ObsMode::Rgb)
            .unwrap()
            .max_episode_steps,
        1000
    );
    assert_eq!(
        spec("procgen-bigfish-hard-v0", ObsMode::Rgb)
            .unwrap()
            .max_episode_steps,
        6000
    );
    assert!(parse_env_id("procgen-maze-v1").is_none());
}

#[test]
fn symbolic_is_refused_with_a_one_line_error_naming_the_fix() {
    for &id in env_ids() {
        let err = make(id, ObsMode::Symbolic).err().expect("symbolic refused");
        assert_eq!(
            err,
            EnvError::UnsupportedObsMode {
                id: id.to_string(),
                mode: ObsMode::Symbolic
            }
        );
        assert_eq!(spec(id, ObsMode::Symbolic).expect_err("refused"), err);
        let msg = err.to_string();
        assert!(!msg.contains('\n'), "{msg}");
        assert!(msg.contains(id) && msg.contains("\"rgb\""), "{msg}");
    }
}

#[test]
fn level_seeds_are_procgens_below_2_31_and_hashed_into_the_upper_half_above() {
    for s in [0u64, 1, 199, 1 << 20, i32::MAX as u64 - 1] {
        assert_eq!(level_seed_of(s), s as i32);
    }
    let mut rng = SplitMix64::new(5);
    for _ in 0..10_000 {
        let s = (i32::MAX as u64) + rng.below(u64::MAX - i32::MAX as u64);
        let l = level_seed_of(s);
        assert!((1 << 30..i32::MAX).contains(&l), "{s} -> {l}");
        assert_eq!(level_seed_of(s), l);
    }
}

#[test]
fn same_seed_same_observations_whatever_came_before() {
    for &id in env_ids() {
        let mut a = make(id, ObsMode::Rgb).unwrap();
        let mut b = make(id, ObsMode::Rgb).unwrap();
        // b plays another level first, a bit into it
        b.reset(99);
        for k in 0..30 {
            if b.step(k % 15).done() {
                break;
            }
        }
        a.reset(12);
        b.reset(12);
        assert_eq!(obs(a.as_ref()).len(), OBS_LEN);
        assert_eq!(obs(a.as_ref()), obs(b.as_ref()), "{id} first frame");
        let mut rng = SplitMix64::new(1);
        for t in 0..300 {
            let act = rng.below(15) as usize;
            let (sa, sb) = (a.step(act), b.step(act));
            assert_eq!(sa, sb, "{id} step {t}");
            assert_eq!(obs(a.as_ref()), obs(b.as_ref()), "{id} step {t}");
            if sa.done() {
                break;
            }
        }
        a.reset(13);
        let other = obs(a.as_ref());
        b.reset(12);
        assert_ne!(
            other,
            obs(b.as_ref()),
            "{id}: levels 12 and 13 look different"
        );
    }
}

/// The env matches `ProcgenGame` (checked step-exactly against real procgen traces): reset to
/// the game's own first level and the same actions give the same states until the episode ends.
#[test]
fn the_env_plays_the_levels_of_procgen_game() {
    for game in GameId::ALL {
        for mode in [DistributionMode::Easy, DistributionMode::Hard] {
            for rand_seed in 0..3u32 {
                let mut g = ProcgenGame::new(ProcgenOptions {
                    distribution_mode: mode,
                    rand_seed,
                    ..ProcgenOptions::new(game)
                })
                .unwrap();
                let mut env = ProcgenEnv::new(game, mode);
                env.reset(g.level_seed() as u64);
                let e = env.game();
                assert_eq!(e.grid(), g.grid(), "{game} {mode:?}");
                assert_eq!(e.entities(), g.entities(), "{game} {mode:?}");
                let mut rng = SplitMix64::new(u64::from(rand_seed));
                for t in 0..400 {
                    let act = rng.below(15) as usize;
                    let (reward, first) = g.act(act);
                    let s = env.step(act);
                    assert_eq!(s.reward, f64::from(reward), "{game} {mode:?} step {t}");
                    assert_eq!(s.done(), first, "{game} {mode:?} step {t}");
                    if first {
                        assert_eq!(s.terminated, g.level_complete() || t + 1 < g.timeout());
                        break;
                    }
                    assert_eq!(
                        env.game().entities(),
                        g.entities(),
                        "{game} {mode:?} step {t}"
                    );
                    assert_eq!(env.game().grid(), g.grid(), "{game} {mode:?} step {t}");
                }
            }
        }
    }
}

fn agent_cell(env: &ProcgenEnv) -> (i32, i32) {
    let a = env.game().agent();
    (a.x as i32, a.y as i32)
}

/// Shortest action sequence from the agent to maze's cheese (grid steps of one cell).
fn solve_maze(env: &ProcgenEnv) -> Vec<usize> {
    let grid = env.game().grid();
    let (w, h) = (grid.width(), grid.height());
    let start = agent_cell(env);
    let mut prev = vec![None; (w * h) as usize];
    let mut queue = VecDeque::from([start]);
    let idx = |(x, y): (i32, i32)| (y * w + x) as usize;
    prev[idx(start)] = Some((start, NOOP));
    while let Some(c) = queue.pop_front() {
        if grid.get(c.0, c.1) == Some(ids::maze::GOAL) {
            let mut path = Vec::new();
            let mut at = c;
            while at != start {
                let (p, a) = prev[idx(at)].unwrap();
                path.push(a);
                at = p;
            }
            path.reverse();
            return path;
        }
        for (dx, dy, a) in [(-1, 0, LEFT), (1, 0, RIGHT), (0, 1, UP), (0, -1, DOWN)] {
            let n = (c.0 + dx, c.1 + dy);
            if grid.get(n.0, n.1).is_some_and(|k| k != WALL_OBJ) && prev[idx(n)].is_none() {
                prev[idx(n)] = Some((c, a));
                queue.push_back(n);
            }
        }
    }
    panic!("maze without a path to the cheese");
}

#[test]
fn maze_solved_is_terminated_with_reward_10() {
    for mode in [DistributionMode::Easy, DistributionMode::Hard] {
        let mut env = ProcgenEnv::new(GameId::Maze, mode);
        for seed in 0..20 {
            env.reset(seed);
            let path = solve_maze(&env);
            for (i, &a) in path.iter().enumerate() {
                let s = env.step(a);
                if i + 1 < path.len() {
                    assert!(!s.done() && s.reward == 0.0, "seed {seed} step {i}");
                } else {
                    assert!(s.terminated && !s.truncated, "seed {seed}");
                    assert_eq!(s.reward, 10.0);
                    assert!(env.game().level_complete());
                }
            }
            assert!(env.is_done());
            // no automatic reset: the level is still the same one, cheese eaten
            assert_eq!(env.game().level_seed(), seed as i32);
        }
    }
}

#[test]
fn timeout_is_truncation() {
    let mut env = make("procgen-maze-v0", ObsMode::Rgb).unwrap();
    env.reset(3);
    for t in 1..=500 {
        let s = env.step(NOOP);
        assert_eq!(s.reward, 0.0);
        assert!(!s.terminated);
        assert_eq!(s.truncated, t == 500, "step {t}");
    }
    // after a reset the episode runs again
    env.reset(3);
    assert!(!env.step(NOOP).done());
}

#[test]
#[should_panic(expected = "after the episode ended")]
fn stepping_a_finished_episode_panics() {
    let mut env = ProcgenEnv::new(GameId::Maze, DistributionMode::Easy);
    env.reset(0);
    for _ in 0..500 {
        env.step(NOOP);
    }
    env.step(NOOP);
}

/// Pixels inside `r` (by centre), as in the renderer.
fn pixels_in(view: &View, x0: f32, y0: f32, x1: f32, y1: f32) -> Vec<(usize, usize)> {
    let (px0, py0) = view.to_pixel(x0, y1);
    let (px1, py1) = view.to_pixel(x1, y0);
    let mut v = Vec::new();
    for y in 0..view.size {
        for x in 0..view.size {
            let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
            if cx >= px0 && cx < px1 && cy >= py0 && cy < py1 {
                v.push((x, y));
            }
        }
    }
    v
}

#[test]
fn the_agents_pixels_move_with_the_agent() {
    for (id, act) in [
        ("procgen-maze-v0", RIGHT),
        ("procgen-maze-v0", UP),
        ("procgen-maze-hard-v0", RIGHT),
        ("procgen-heist-v0", RIGHT),
        ("procgen-heist-v0", UP),
        ("procgen-heist-hard-v0", LEFT),
    ] {
        let (game, mode) = parse_env_id(id).unwrap();
        let mut env = ProcgenEnv::new(game, mode);
        let mut moved = 0;
        for seed in 0..40 {
            env.reset(seed);
            let before = obs(&env);
            let a0 = env.game().agent().clone();
            let n0 = env.game().entities().len();
            let s = env.step(act);
            let a1 = env.game().agent().clone();
            // only levels where nothing but the agent changed (no key picked up)
            let others_changed = env.game().entities().len() != n0;
            if s.done() || others_changed || (a0.x == a1.x && a0.y == a1.y) {
                continue;
            }
            moved += 1;
            let after = obs(&env);
            let view = View::of(env.game(), 64);
            let box_of = |a: &hra_envs::procgen::Entity| {
                pixels_in(&view, a.x - a.rx, a.y - a.ry, a.x + a.rx, a.y + a.ry)
            };
            let new = box_of(&a1);
            assert!(!new.is_empty(), "{id} seed {seed}: the agent covers pixels");
            // only the agent changed: every changed pixel lies in its old or new box (rotation
            // keeps heist's square agent inside the box grown by half a diagonal)
            let grow = |a: &hra_envs::procgen::Entity| {
                let r = a.rx * std::f32::consts::SQRT_2;
                pixels_in(&view, a.x - r, a.y - r, a.x + r, a.y + r)
            };
            let (old_g, new_g) = (grow(&a0), grow(&a1));
            let mut changed = 0;
            for y in 0..64 {
                for x in 0..64 {
                    let o = (y * 64 + x) * 3;
                    if before[o..o + 3] != after[o..o + 3] {
                        changed += 1;
                        assert!(
                            old_g.contains(&(x, y)) || new_g.contains(&(x, y)),
                            "{id} seed {seed}: pixel ({x}, {y}) changed away from the agent"
                        );
                    }
                }
            }
            assert!(changed > 0, "{id} seed {seed}: moving changes pixels");
            // and some of them are where the agent is now
            assert!(
                new.iter().any(|&(x, y)| {
                    let o = (y * 64 + x) * 3;
                    before[o..o + 3] != after[o..o + 3]
                }),
                "{id} seed {seed}: the agent is drawn at its new place"
            );
        }
        assert!(moved >= 5, "{id}: the agent moved in {moved} of 40 levels");
    }
}

/// Walls are drawn exactly over the wall cells, the whole world filling the 64 × 64 picture.
#[test]
fn maze_walls_cover_their_cells() {
    for mode in [DistributionMode::Easy, DistributionMode::Hard] {
        let mut env = ProcgenEnv::new(GameId::Maze, mode);
        for seed in 0..10 {
            env.reset(seed);
            let o = obs(&env);
            let g = env.game();
            let view = View::of(g, 64);
            let side = g.grid().width() as f32;
            assert!((view.unit - 64.0 / side).abs() < 1e-5);
            assert!(view.x_off.abs() < 1e-4 && view.y_off.abs() < 1e-4);
            let colour_at = |x: i32, y: i32| {
                let (px, py) = view.to_pixel(x as f32 + 0.5, y as f32 + 0.5);
                let i = (py as usize * 64 + px as usize) * 3;
                [o[i], o[i + 1], o[i + 2]]
            };
            let grid = g.grid();
            let wall = (0..grid.width())
                .flat_map(|x| (0..grid.height()).map(move |y| (x, y)))
                .find(|&(x, y)| grid.get(x, y) == Some(WALL_OBJ))
                .map(|(x, y)| colour_at(x, y));
            let Some(wall) = wall else { continue };
            let agent = agent_cell(&env);
            for x in 0..grid.width() {
                for y in 0..grid.height() {
                    let k = grid.get(x, y).unwrap();
                    if k == WALL_OBJ {
                        assert_eq!(colour_at(x, y), wall, "seed {seed} wall ({x}, {y})");
                    } else if k == SPACE && (x, y) != agent {
                        assert_ne!(colour_at(x, y), wall, "seed {seed} floor ({x}, {y})");
                    }
                }
            }
        }
    }
}

#[test]
fn every_procgen_id_renders() {
    for &id in env_ids() {
        let mut env = make(id, ObsMode::Rgb).unwrap();
        env.reset(5);
        let mut rng = SplitMix64::new(9);
        for _ in 0..50 {
            if env.step(rng.below(15) as usize).done() {
                env.reset(6);
            }
        }
        let o = obs(env.as_ref());
        let distinct: std::collections::HashSet<&[u8]> = o.chunks_exact(3).collect();
        assert!(distinct.len() >= 3, "{id}: {} colours", distinct.len());
        let img = env.render_rgb().expect("renders");
        assert_eq!((img.width, img.height), (256, 256));
        assert_eq!(img.pixels.len(), 256 * 256 * 3);
        // the big picture is the observation's geometry: its 4 × 4 blocks agree with the
        // observation on most pixels (edges may round differently)
        let mut same = 0;
        for y in 0..64 {
            for x in 0..64 {
                let big = ((y * 4 + 2) * 256 + x * 4 + 2) * 3;
                let small = (y * 64 + x) * 3;
                let close = img.pixels[big..big + 3]
                    .iter()
                    .zip(&o[small..small + 3])
                    .all(|(&p, &q)| p.abs_diff(q) <= 12);
                same += usize::from(close);
            }
        }
        assert!(
            same * 10 >= 64 * 64 * 8,
            "{id}: {same} of 4096 pixels agree"
        );
        let text = env.render_text().expect("text");
        let (game, _) = parse_env_id(id).unwrap();
        let env2 = ProcgenEnv::new(game, DistributionMode::Easy);
        let rows = env2.game().grid().height() as usize;
        assert!(text.lines().count() >= rows + 2, "{id}\n{text}");
    }
}

#[test]
fn text_shows_the_level() {
    let mut env = ProcgenEnv::new(GameId::Maze, DistributionMode::Easy);
    env.reset(1);
    let text = env.render_text().unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 15 + 2, "{text}");
    assert!(lines[..15].iter().all(|l| l.chars().count() == 15));
    let grid: String = lines[..15].concat();
    assert_eq!(grid.matches('C').count(), 1, "{text}");
    assert_eq!(
        grid.matches('<').count() + grid.matches('>').count(),
        1,
        "{text}"
    );
    let (x, y) = agent_cell(&env);
    assert!(matches!(
        lines[14 - y as usize].chars().nth(x as usize),
        Some('<' | '>')
    ));
    let mut fish = ProcgenEnv::new(GameId::BigFish, DistributionMode::Easy);
    fish.reset(2);
    for _ in 0..100 {
        if fish.step(NOOP).done() {
            break;
        }
    }
    let text = fish.render_text().unwrap();
    assert!(text.contains('o') || text.contains('X'), "{text}");
}
