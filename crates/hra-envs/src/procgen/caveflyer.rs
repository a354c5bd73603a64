//! CaveFlyer (`games/caveflyer.cpp`): steer a rotating, thrusting ship through a cave to a
//! friendly saucer, shooting red saucers for points and avoiding meteors and patrolling ships.

use std::collections::BTreeSet;

use super::DistributionMode;
use super::engine::{
    AGENT, Asset, EXPLOSION, Engine, GameLogic, PLAYER, SPACE, SPACE_BACKGROUNDS, WALL_OBJ,
};
use super::roomgen;

/// Entity type of the friendly saucer (the goal).
pub const GOAL: i32 = 1;
/// Entity type of a meteor.
pub const OBSTACLE: i32 = 2;
/// Entity type of a red saucer to shoot.
pub const TARGET: i32 = 3;
/// Entity type of the agent's laser bolt.
pub const PLAYER_BULLET: i32 = 4;
/// Entity type of a patrolling enemy ship.
pub const ENEMY: i32 = 5;
/// Grid id of the cave wall.
pub const CAVEWALL: i32 = 8;
/// Entity type of an exhaust puff behind the thrusting ship.
pub const EXHAUST: i32 = 9;
/// Temporary grid id of the path to the goal while the level is built.
pub const MARKER: i32 = 1003;
const GOAL_REWARD: f32 = 10.0;
const TARGET_REWARD: f32 = 3.0;
const PI: f32 = std::f32::consts::PI;
/// Hits a red saucer takes.
const TARGET_HEALTH: f32 = 5.0;
/// Free cells per meteor (and per saucer, and per enemy ship).
const CELLS_PER_OBJECT: i32 = 80;
/// Automaton steps before and after the cave is pruned to the goal path.
const CAVE_SMOOTHING: i32 = 4;
/// Widening of the path to the goal, in cells.
const PATH_WIDENING: i32 = 4;
/// Reverse thrust relative to forward thrust (a `float`).
const REVERSE_THRUST: f32 = 0.33;
const BULLET_RX: f32 = 0.1;
const BULLET_RY: f32 = 0.25;
const BULLET_LIFE: i32 = 10;
const EXHAUST_LIFE: i32 = 4;
const EXHAUST_GROW_RATE: f32 = 1.25;
const EXHAUST_ALPHA_DECAY: f32 = 0.8;

/// CaveFlyer's own state on top of the engine (none: the C++ game keeps only its generator).
#[derive(Debug, Clone, Default)]
pub(crate) struct CaveFlyer;

/// The ship's heading: `-1 * rotation + PI / 2`, in `float`.
fn heading(eng: &Engine) -> f32 {
    -eng.entities[AGENT].rotation + PI / 2.0
}

/// `cos(theta)` and `sin(theta)` of a `float` heading as caveflyer.cpp computes them: it includes
/// no `<math.h>`, so the unqualified calls resolve to the C `double` functions (procgen 0.10.7's
/// `libenv.so` calls the double `sincos` here), and products with them are `double`.
fn cos_sin(theta: f32) -> (f64, f64) {
    let t = f64::from(theta);
    (t.cos(), t.sin())
}

impl CaveFlyer {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.mixrate = 0.9;
    }

    fn fill_grid(eng: &mut Engine, v: i32) {
        for i in 0..eng.grid_size {
            eng.set_obj_index(i, v);
        }
    }

    /// Meteors, red saucers and enemy ships on distinct free cells, a third of them each.
    fn place_objects(eng: &mut Engine, free_cells: &[i32]) {
        let chunk_size = free_cells.len() as i32 / CELLS_PER_OBJECT;
        let num_objs = 3 * chunk_size;
        let picks = eng
            .rand_gen
            .simple_choose(free_cells.len() as i32, num_objs);
        for (i, &pick) in (0..).zip(&picks) {
            let cell = free_cells[pick as usize];
            if i < chunk_size {
                let e = eng.spawn_entity_at_idx(cell, 0.5, OBSTACLE);
                eng.entities[e].collides_with_entities = true;
            } else if i < 2 * chunk_size {
                let e = eng.spawn_entity_at_idx(cell, 0.5, TARGET);
                eng.entities[e].health = TARGET_HEALTH;
                eng.entities[e].collides_with_entities = true;
            } else {
                let e = eng.spawn_entity_at_idx(cell, 0.5, ENEMY);
                // `(.1 * rand01() + .1) * (randn(2) * 2 - 1)`: a double, left operand drawn first
                let speed = 0.1 * f64::from(eng.rand_gen.rand01()) + 0.1;
                let dir = f64::from(eng.rand_gen.randn(2) * 2 - 1);
                let vel = (speed * dir) as f32;
                let horizontal = eng.rand_gen.rand01() < 0.5;
                let ent = &mut eng.entities[e];
                if horizontal {
                    ent.vx = vel;
                } else {
                    ent.vy = vel;
                }
                ent.smart_step = true;
                ent.collides_with_entities = true;
            }
        }
    }

    /// Bolts touching the cave wall burst.
    fn burst_bullets_at_walls(eng: &mut Engine) {
        for i in (0..eng.entities.len()).rev() {
            let e = &eng.entities[i];
            if e.kind == ENEMY {
                let (vx, vy) = (e.vx, e.vy);
                eng.entities[i].face_direction(vx, vy, -PI / 2.0);
            }
            let e = &eng.entities[i];
            if e.kind != PLAYER_BULLET {
                continue;
            }
            let (x, y, rx, ry) = (e.x, e.y, e.rx, e.ry);
            let mut found_wall = false;
            for si in [-1.0f32, 1.0] {
                for sj in [-1.0f32, 1.0] {
                    let kind = eng.get_obj_from_floats(x + rx * si, y + ry * sj);
                    found_wall = found_wall || kind == CAVEWALL;
                }
            }
            if found_wall {
                eng.entities[i].will_erase = true;
                eng.spawn_child(i, EXPLOSION, (0.5 * f64::from(rx)) as f32, false);
            }
        }
    }
}

impl GameLogic for CaveFlyer {
    fn backgrounds(&self) -> &'static [&'static str] {
        SPACE_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            GOAL => &[("misc_assets/ufoGreen2.png", 91, 91)],
            OBSTACLE => &[("misc_assets/meteorBrown_big1.png", 101, 84)],
            TARGET => &[("misc_assets/ufoRed2.png", 91, 91)],
            PLAYER_BULLET => &[("misc_assets/laserBlue02.png", 13, 37)],
            ENEMY => &[("misc_assets/enemyShipBlue4.png", 82, 84)],
            PLAYER => &[("misc_assets/playerShip1_red.png", 99, 75)],
            CAVEWALL => &[("misc_assets/groundA.png", 128, 128)],
            EXHAUST => &[("misc_assets/towerDefense_tile295.png", 60, 60)],
            _ => &[],
        }
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        match eng.entities[idx].kind {
            GOAL => {
                eng.step_data.reward += GOAL_REWARD;
                eng.step_data.level_complete = true;
                eng.step_data.done = true;
            }
            OBSTACLE | ENEMY | TARGET => eng.step_data.done = true,
            _ => {}
        }
    }

    fn update_agent_velocity(&mut self, eng: &mut Engine) {
        let v_scale = self.agent_acceleration_scale();
        let (mixrate, maxspeed) = (eng.mixrate, eng.maxspeed);
        let (avx, avy) = (eng.action_vx, eng.action_vy);
        let a = eng.agent();
        // `mixrate * maxspeed * action_v * v_scale` in float, then `* .2` and the sum in double
        let dvx = f64::from(mixrate * maxspeed * avx * v_scale) * 0.2;
        let dvy = f64::from(mixrate * maxspeed * avy * v_scale) * 0.2;
        a.vx = (f64::from(a.vx) + dvx) as f32;
        a.vy = (f64::from(a.vy) + dvy) as f32;
        // decay_agent_velocity: `.9 * vx` is a double product
        a.vx = (0.9 * f64::from(a.vx)) as f32;
        a.vy = (0.9 * f64::from(a.vy)) as f32;
    }

    fn is_blocked(&mut self, eng: &Engine, src: usize, target: i32, _is_horizontal: bool) -> bool {
        target == WALL_OBJ
            || target == eng.out_of_bounds_object
            || (eng.entities[src].kind == PLAYER && target == CAVEWALL)
    }

    fn will_reflect(&self, src: i32, target: i32) -> bool {
        // the C++ compares with `out_of_bounds_object`, which is CAVEWALL while the game runs
        src == ENEMY && target == CAVEWALL
    }

    fn handle_collision(&mut self, eng: &mut Engine, src: usize, target: usize) {
        if eng.entities[target].kind != PLAYER_BULLET {
            return;
        }
        let erase_bullet = match eng.entities[src].kind {
            TARGET => {
                let s = &mut eng.entities[src];
                s.health -= 1.0;
                if s.health <= 0.0 && !s.will_erase {
                    let r = (0.5 * f64::from(s.rx)) as f32;
                    eng.spawn_child(src, EXPLOSION, r, false);
                    eng.entities[src].will_erase = true;
                    eng.step_data.reward += TARGET_REWARD;
                }
                true
            }
            OBSTACLE | ENEMY | GOAL => true,
            _ => false,
        };
        if erase_bullet && !eng.entities[target].will_erase {
            eng.entities[target].will_erase = true;
            let r = (0.5 * f64::from(eng.entities[target].rx)) as f32;
            let ex = eng.spawn_child(target, EXPLOSION, r, false);
            let (vx, vy) = (eng.entities[src].vx, eng.entities[src].vy);
            eng.entities[ex].vx = vx;
            eng.entities[ex].vy = vy;
        }
    }

    fn choose_world_dim(&mut self, eng: &mut Engine) {
        let dim = match eng.distribution_mode {
            DistributionMode::Easy => 30,
            DistributionMode::Hard => 40,
        };
        eng.main_width = dim;
        eng.main_height = dim;
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        eng.out_of_bounds_object = WALL_OBJ;

        for i in 0..eng.grid_size {
            let v = if eng.rand_gen.rand01() < 0.5 {
                WALL_OBJ
            } else {
                SPACE
            };
            eng.set_obj_index(i, v);
        }
        for _ in 0..CAVE_SMOOTHING {
            roomgen::update(eng);
        }

        let best_room = roomgen::find_best_room(eng);
        assert!(!best_room.is_empty(), "caveflyer level without open cells");
        Self::fill_grid(eng, WALL_OBJ);
        let free_cells: Vec<i32> = best_room.iter().copied().collect();
        for &i in &free_cells {
            eng.set_obj_index(i, SPACE);
        }

        let picks = eng.rand_gen.simple_choose(free_cells.len() as i32, 2);
        let agent_cell = free_cells[picks[0] as usize];
        let goal_cell = free_cells[picks[1] as usize];
        let w = eng.main_width;
        // `(cell % w) + .5` is an exact double sum
        let a = eng.agent();
        a.x = (agent_cell % w) as f32 + 0.5;
        a.y = (agent_cell / w) as f32 + 0.5;

        let goal = eng.spawn_entity_at_idx(goal_cell, 0.5, GOAL);
        eng.entities[goal].collides_with_entities = true;

        // prune the cave to the widened path from the agent to the goal, then smooth it again
        // keeping the path open
        let goal_path = roomgen::find_path(eng, agent_cell, goal_cell);
        let mut wide_path: BTreeSet<i32> = goal_path.iter().copied().collect();
        roomgen::expand_room(eng, &mut wide_path, PATH_WIDENING);
        Self::fill_grid(eng, WALL_OBJ);
        for &i in &wide_path {
            eng.set_obj_index(i, SPACE);
        }
        for _ in 0..CAVE_SMOOTHING {
            roomgen::update(eng);
            for &i in &goal_path {
                eng.set_obj_index(i, SPACE);
            }
        }

        // objects go on free cells off the path
        for &i in &goal_path {
            eng.set_obj_index(i, MARKER);
        }
        let mut free_cells = Vec::new();
        for i in 0..eng.grid_size {
            match eng.get_obj_index(i) {
                SPACE => free_cells.push(i),
                WALL_OBJ => eng.set_obj_index(i, CAVEWALL),
                _ => {}
            }
        }
        Self::place_objects(eng, &free_cells);

        for i in 0..eng.grid_size {
            if eng.get_obj_index(i) == MARKER {
                eng.set_obj_index(i, SPACE);
            }
        }

        eng.out_of_bounds_object = CAVEWALL;
        eng.visibility = match eng.distribution_mode {
            DistributionMode::Easy => 10.0,
            DistributionMode::Hard => 16.0,
        };
    }

    fn set_action_xy(&mut self, eng: &mut Engine, move_action: i32) {
        let mut acceleration = (move_action % 3 - 1) as f32;
        if acceleration < 0.0 {
            acceleration *= REVERSE_THRUST;
        }
        let theta = heading(eng);
        let (cos_t, sin_t) = cos_sin(theta);

        if acceleration > 0.0 {
            let a = &eng.entities[AGENT];
            let x = (f64::from(a.x) - f64::from(a.rx) * cos_t) as f32;
            let y = (f64::from(a.y) - f64::from(a.ry) * sin_t) as f32;
            let r = (0.5 * f64::from(a.rx)) as f32;
            let e = eng.add_entity(x, y, 0.0, 0.0, r, EXHAUST);
            let exhaust = &mut eng.entities[e];
            exhaust.expire_time = EXHAUST_LIFE;
            exhaust.rotation = -theta - PI / 2.0;
            exhaust.grow_rate = EXHAUST_GROW_RATE;
            exhaust.alpha_decay = EXHAUST_ALPHA_DECAY;
        }

        eng.action_vy = (f64::from(acceleration) * sin_t) as f32;
        eng.action_vx = (f64::from(acceleration) * cos_t) as f32;
        eng.action_vrot = (move_action / 3 - 1) as f32;
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);

        if eng.special_action == 1 {
            let (cos_t, sin_t) = cos_sin(heading(eng));
            let a = &eng.entities[AGENT];
            let (x, y, rotation) = (a.x, a.y, a.rotation);
            let b = eng.add_entity_rxy(
                x,
                y,
                cos_t as f32,
                sin_t as f32,
                BULLET_RX,
                BULLET_RY,
                PLAYER_BULLET,
            );
            let bullet = &mut eng.entities[b];
            bullet.expire_time = BULLET_LIFE;
            bullet.rotation = rotation;
        }

        Self::burst_bullets_at_walls(eng);
        eng.erase_if_needed();
    }
}
