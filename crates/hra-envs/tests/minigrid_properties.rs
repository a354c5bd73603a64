//! Property and fuzz tests of the MiniGrid envs: invariants under random play (≥ 10⁶ steps per
//! id in release, fewer in debug), bounded generation, determinism.

use hra_envs::minigrid::{self, MiniGrid, Obj};
use hra_envs::{Env, ObsMode, SplitMix64};

/// Random steps per env id.
const FUZZ_STEPS: u64 = if cfg!(debug_assertions) {
    30_000
} else {
    1_000_000
};

fn is_standable(cell: Option<Obj>) -> bool {
    cell.is_none_or(Obj::can_overlap)
}

#[test]
fn random_play_keeps_the_invariants() {
    for &id in minigrid::IDS {
        let mut env = MiniGrid::new(id, ObsMode::Symbolic).unwrap();
        let mut rng = SplitMix64::new(0xF0225);
        let mut seed = 0u64;
        env.try_reset(seed).unwrap();
        let max_steps = env.max_steps();
        let (mut episodes, mut successes, mut door_toggles) = (0u64, 0u64, 0u64);
        let mut obs = [0u8; 147];
        for _ in 0..FUZZ_STEPS {
            // Biased towards forward/toggle so that doors open and goals get reached.
            let action = match rng.below(10) {
                0..=3 => 2,
                4 => 0,
                5 => 1,
                6 | 7 => 5,
                _ => rng.below(7) as usize,
            };
            let before = env.grid().clone();
            let step = Env::step(&mut env, action);
            let (x, y) = env.agent_pos();
            assert!(env.grid().in_bounds(x, y), "{id}: agent left the grid");
            let under = env.grid().get(x, y);
            assert!(
                is_standable(under),
                "{id}: agent inside {under:?} at ({x},{y})"
            );
            assert!(!matches!(under, Some(Obj::Wall(_))));
            assert!(env.step_count() <= max_steps, "{id}: step_count past max");
            assert!(
                (0.0..1.0).contains(&step.reward),
                "{id}: reward {}",
                step.reward
            );
            assert_eq!(step.reward > 0.0, step.terminated, "{id}: reward iff goal");
            if step.terminated {
                assert_eq!(under, Some(Obj::Goal), "{id}: terminated off the goal");
            }
            assert_eq!(step.truncated, env.step_count() >= max_steps);
            if before != *env.grid() {
                door_toggles += 1;
                assert_eq!(action, 5, "{id}: only toggle changes the grid here");
            }
            env.observe(&mut obs);
            assert_eq!(&obs[(6 * 7 + 3) * 3..(6 * 7 + 3) * 3 + 3], &[1, 0, 0]);
            assert!(obs.chunks(3).all(|c| c[0] <= 10 && c[1] <= 5 && c[2] <= 2));
            if step.done() {
                episodes += 1;
                successes += u64::from(step.terminated);
                seed += 1;
                env.try_reset(seed).unwrap();
                assert_eq!(env.step_count(), 0);
            }
        }
        assert!(episodes > FUZZ_STEPS / 150, "{id}: {episodes} episodes");
        // Random play only reaches the goal often enough to count on in the small layouts.
        if id.contains("N2-S4") || id.contains("FourRooms") {
            assert!(successes > 0, "{id}: no success in {episodes} episodes");
        }
        if id.contains("MultiRoom") {
            assert!(door_toggles > 0, "{id}: no door ever toggled");
        }
    }
}

#[test]
fn generation_terminates_and_builds_valid_levels() {
    let seeds = if cfg!(debug_assertions) { 300 } else { 5_000 };
    for &id in minigrid::IDS {
        let mut env = MiniGrid::new(id, ObsMode::Symbolic).unwrap();
        for seed in 0..seeds {
            env.try_reset(seed).unwrap();
            let (ax, ay) = env.agent_pos();
            assert_eq!(
                env.grid().get(ax, ay),
                None,
                "{id} seed {seed}: agent on an object"
            );
            let (gx, gy) = env.goal_pos().unwrap();
            assert_eq!(env.grid().get(gx, gy), Some(Obj::Goal));
            assert_ne!((ax, ay), (gx, gy));
            let rooms = env.rooms();
            if id.contains("MultiRoom") {
                let want: usize = match id {
                    "MiniGrid-MultiRoom-N2-S4-v0" => 2,
                    "MiniGrid-MultiRoom-N4-S5-v1" => 4,
                    _ => 6,
                };
                assert_eq!(rooms.len(), want, "{id} seed {seed}");
                let inside = |r: &minigrid::Room, (x, y): (i32, i32)| {
                    x > r.top.0
                        && y > r.top.1
                        && x < r.top.0 + r.size.0 - 1
                        && y < r.top.1 + r.size.1 - 1
                };
                assert!(
                    inside(&rooms[0], (ax, ay)),
                    "{id} seed {seed}: agent not in room 0"
                );
                assert!(inside(rooms.last().unwrap(), (gx, gy)));
                for w in rooms.windows(2) {
                    let door = w[1].entry_door_pos;
                    assert_eq!(w[0].exit_door_pos, Some(door));
                    assert!(matches!(
                        env.grid().get(door.0, door.1),
                        Some(Obj::Door {
                            open: false,
                            locked: false,
                            ..
                        })
                    ));
                }
            } else {
                assert!(rooms.is_empty());
            }
        }
    }
}

#[test]
fn same_seed_same_rollout_in_both_obs_modes() {
    for &id in minigrid::IDS {
        for mode in [ObsMode::Symbolic, ObsMode::Rgb] {
            let mut a = hra_envs::make(id, mode).unwrap();
            let mut b = hra_envs::make(id, mode).unwrap();
            let len = a.spec().obs_len();
            let (mut oa, mut ob) = (vec![0u8; len], vec![0u8; len]);
            let mut rng = SplitMix64::new(5);
            for ep in 0..5u64 {
                a.reset(100 + ep);
                b.reset(100 + ep);
                loop {
                    let action = rng.below(7) as usize;
                    let (sa, sb) = (a.step(action), b.step(action));
                    assert_eq!(sa.reward.to_bits(), sb.reward.to_bits());
                    assert_eq!((sa.terminated, sa.truncated), (sb.terminated, sb.truncated));
                    a.observe(&mut oa);
                    b.observe(&mut ob);
                    assert!(oa == ob, "{id} {mode:?}: observations diverged");
                    if sa.done() {
                        break;
                    }
                }
            }
        }
    }
}

#[test]
fn different_seeds_give_different_levels() {
    let mut env = MiniGrid::new("MiniGrid-MultiRoom-N4-S5-v1", ObsMode::Symbolic).unwrap();
    let levels: std::collections::BTreeSet<String> = (0..50)
        .map(|s| {
            env.try_reset(s).unwrap();
            env.ascii()
        })
        .collect();
    assert!(levels.len() >= 49, "only {} distinct levels", levels.len());
}

#[test]
#[should_panic(expected = "after the episode ended")]
fn stepping_after_the_end_panics() {
    let mut env = MiniGrid::new("MiniGrid-MultiRoom-N2-S4-v0", ObsMode::Symbolic).unwrap();
    for _ in 0..41 {
        Env::step(&mut env, 6);
    }
}

#[test]
fn pickup_drop_keys_boxes_and_locked_doors() {
    // The semantics these two envs never exercise (§3, §5), on a hand-built state.
    use minigrid::Color;
    let mut env = MiniGrid::new("MiniGrid-FourRooms-v0", ObsMode::Symbolic).unwrap();
    let mut grid = vec![0u8; 19 * 19 * 3];
    for c in grid.chunks_mut(3) {
        c.copy_from_slice(&[1, 0, 0]);
    }
    let put = |g: &mut Vec<u8>, x: usize, y: usize, enc: [u8; 3]| {
        g[(x * 19 + y) * 3..(x * 19 + y) * 3 + 3].copy_from_slice(&enc)
    };
    put(&mut grid, 5, 4, [5, 4, 0]); // yellow key, north of the agent
    put(&mut grid, 6, 5, [4, 4, 2]); // locked yellow door, east
    put(&mut grid, 4, 5, [7, 2, 0]); // blue box, west (empty)
    env.set_state(&grid, (5, 5), 3, None, 0).unwrap();
    let step = |env: &mut MiniGrid, a: usize| Env::step(env, a);
    step(&mut env, 5); // toggling a key does nothing
    assert_eq!(env.grid().get(5, 4), Some(Obj::Key(Color::Yellow)));
    step(&mut env, 3); // pickup
    assert_eq!(env.carrying(), Some(Obj::Key(Color::Yellow)));
    assert_eq!(env.grid().get(5, 4), None);
    let mut obs = [0u8; 147];
    env.observe_numpy_image(&mut obs);
    assert_eq!(
        &obs[(3 * 7 + 6) * 3..(3 * 7 + 6) * 3 + 3],
        &[5, 4, 0],
        "sees what it carries"
    );
    step(&mut env, 1); // face east, the locked door
    step(&mut env, 2);
    assert_eq!(env.agent_pos(), (5, 5), "a locked door blocks");
    step(&mut env, 5); // unlock with the key
    assert_eq!(
        env.grid().get(6, 5),
        Some(Obj::Door {
            color: Color::Yellow,
            open: true,
            locked: false
        })
    );
    assert_eq!(
        env.carrying(),
        Some(Obj::Key(Color::Yellow)),
        "key is not consumed"
    );
    step(&mut env, 5); // close again: now unlocked, closed
    assert_eq!(env.grid().get(6, 5), Some(Obj::closed_door(Color::Yellow)));
    step(&mut env, 1); // face south, empty cell
    step(&mut env, 4); // drop
    assert_eq!(env.grid().get(5, 6), Some(Obj::Key(Color::Yellow)));
    assert_eq!(env.carrying(), None);
    step(&mut env, 4); // dropping onto an object does nothing
    step(&mut env, 1); // face west, the box
    step(&mut env, 5); // toggle the empty box: it disappears
    assert_eq!(env.grid().get(4, 5), None);
}

/// A layout that cannot be built: a walled grid with no free cell for the agent.
#[derive(Debug)]
struct Solid;

impl minigrid::Layout for Solid {
    fn width(&self) -> i32 {
        5
    }
    fn height(&self) -> i32 {
        5
    }
    fn max_steps(&self) -> u32 {
        10
    }
    fn mission(&self) -> &'static str {
        "nowhere to stand"
    }
    fn generate(&self, g: &mut minigrid::Generator<'_>) -> Result<(), String> {
        for y in 0..5 {
            g.grid().horz_wall(0, y, 5);
        }
        g.place_agent((0, 0), (5, 5))
    }
}

/// A new env is a layout away: a 5×5 room with the goal in a corner.
#[derive(Debug)]
struct Corner;

impl minigrid::Layout for Corner {
    fn width(&self) -> i32 {
        5
    }
    fn height(&self) -> i32 {
        5
    }
    fn max_steps(&self) -> u32 {
        10
    }
    fn mission(&self) -> &'static str {
        "reach the corner"
    }
    fn generate(&self, g: &mut minigrid::Generator<'_>) -> Result<(), String> {
        g.grid().wall_rect(0, 0, 5, 5);
        g.grid().set(3, 3, Some(Obj::Goal));
        g.set_goal_pos((3, 3));
        g.set_agent((1, 3), 0);
        Ok(())
    }
}

#[test]
fn impossible_layouts_fail_with_a_generation_error() {
    use std::sync::Arc;
    let err = MiniGrid::with_layout("Solid-v0", Arc::new(Solid), ObsMode::Symbolic).unwrap_err();
    assert!(
        matches!(&err, hra_envs::EnvError::Generation { id, seed: 0, reason } if id == "Solid-v0" && reason.contains("no free cell")),
        "{err}"
    );
    // 30 rooms never fit in 25×25: the outer loop gives up after its bound instead of spinning.
    let err = MiniGrid::with_layout(
        "MultiRoom-N30",
        Arc::new(minigrid::MultiRoom::new(30, 30, 10)),
        ObsMode::Symbolic,
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("could not chain 30 rooms"),
        "{err}"
    );
}

#[test]
fn a_custom_layout_plays() {
    let mut env =
        MiniGrid::with_layout("Corner-v0", std::sync::Arc::new(Corner), ObsMode::Symbolic).unwrap();
    assert_eq!(env.ascii().lines().nth(3).unwrap(), "WG>>  GGWG");
    assert_eq!(Env::step(&mut env, 2).reward, 0.0);
    let s = Env::step(&mut env, 2);
    assert!(s.terminated && !s.truncated);
    assert_eq!(s.reward.to_bits(), (1.0 - 0.9 * (2.0 / 10.0f64)).to_bits());
}
