//! FruitBot (`games/fruitbot.cpp`): a robot drifts up a scrolling corridor, steering through
//! gaps in walls, collecting fruit and avoiding other food, to the presents at the top.

use super::DistributionMode;
use super::engine::{
    AGENT, Asset, Engine, Entity, GameLogic, PLAYER, TOPDOWN_BACKGROUNDS, WALL_OBJ,
};

/// Entity type of a wall segment (touching it ends the episode).
pub const BARRIER: i32 = 1;
/// Object id outside the world (blocks the agent).
pub const OUT_OF_BOUNDS_WALL: i32 = 2;
/// Entity type of the key the agent fires at locks.
pub const PLAYER_BULLET: i32 = 3;
/// Entity type of food to avoid (penalty).
pub const BAD_OBJ: i32 = 4;
/// Entity type of fruit to collect.
pub const GOOD_OBJ: i32 = 7;
/// Entity type of a door in a wall's gap (touching it ends the episode).
pub const LOCKED_DOOR: i32 = 10;
/// Entity type of the lock that opens its wall's door when hit by a key.
pub const LOCK: i32 = 11;
/// Entity type of the presents along the top row (the goal).
pub const PRESENT: i32 = 12;

const COMPLETION_BONUS: f32 = 10.0;
/// `const int POSITIVE_REWARD = 1.0f` in the C++.
const POSITIVE_REWARD: i32 = 1;
/// `const int PENALTY = -4.0f` in the C++.
const PENALTY: i32 = -4;
/// Steps between two shots, and a key's lifetime.
const KEY_DURATION: i32 = 8;
const DOOR_ASPECT_RATIO: f32 = 3.25;
const BULLET_VSCALE: f32 = 0.5;
const BULLET_R: f32 = 0.25;
const WALL_RY: f32 = 0.3;
const LOCK_RX: f32 = 0.25;
const LOCK_RY: f32 = 0.45;
/// Rows a wall is at least above the previous one.
const MIN_SEP: i32 = 4;
/// Rows at the top kept free of walls.
const BUF_H: i32 = 4;
const PI: f32 = std::f32::consts::PI;

/// Level layout parameters of one distribution mode (`game_reset`).
struct Layout {
    num_walls: i32,
    /// Fruit and food use the first this many of their themes.
    object_group_size: i32,
    door_prob: f32,
    /// Smallest gap in a wall, a fraction of the width.
    min_pct: f32,
}

const EASY_LAYOUT: Layout = Layout {
    num_walls: 5,
    object_group_size: 2,
    door_prob: 0.0,
    min_pct: 0.2,
};

const HARD_LAYOUT: Layout = Layout {
    num_walls: 10,
    object_group_size: 6,
    door_prob: 0.125,
    min_pct: 0.1,
};

/// FruitBot's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct FruitBot {
    last_fire_time: i32,
}

impl FruitBot {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.mixrate = 0.5;
        eng.maxspeed = 0.85;
        eng.out_of_bounds_object = OUT_OF_BOUNDS_WALL;
    }

    /// `add_walls`: a wall across the world at height `y` with a random gap (holding a door
    /// and its lock if `use_door`).
    fn add_walls(eng: &mut Engine, y: f32, use_door: bool, min_pct: f32) {
        let rw = eng.main_width as f32;
        // `min_pct + .2 * rand01()` is a double expression
        let mut pct = (f64::from(min_pct) + 0.2 * f64::from(eng.rand_gen.rand01())) as f32;
        if use_door {
            pct += 0.1;
            let lock_pct_w = 2.0 * LOCK_RX / rw;
            let door_pct_w = (WALL_RY * 2.0 * DOOR_ASPECT_RATIO) / rw;
            let num_doors = ((pct - 2.0 * lock_pct_w) / door_pct_w).ceil() as i32;
            pct = 2.0 * lock_pct_w + door_pct_w * num_doors as f32;
        }
        let gapw = pct * rw;
        let w1 = eng.rand_gen.rand01() * (rw - gapw);
        let w2 = rw - w1 - gapw;
        eng.add_entity_rxy(w1 / 2.0, y, 0.0, 0.0, w1 / 2.0, WALL_RY, BARRIER);
        eng.add_entity_rxy(rw - w2 / 2.0, y, 0.0, 0.0, w2 / 2.0, WALL_RY, BARRIER);
        if use_door {
            let is_on_right = eng.rand_gen.randn(2) as f32;
            let lock_x = w1 + LOCK_RX + is_on_right * (gapw - 2.0 * LOCK_RX);
            let door_x = w1 + gapw / 2.0 - (is_on_right * 2.0 - 1.0) * LOCK_RX;
            let door_rx = gapw / 2.0 - LOCK_RX;
            eng.add_entity_rxy(door_x, y, 0.0, 0.0, door_rx, WALL_RY, LOCKED_DOOR);
            let lock_y = y - LOCK_RY + WALL_RY;
            eng.add_entity_rxy(lock_x, lock_y, 0.0, 0.0, LOCK_RX, LOCK_RY, LOCK);
        }
    }
}

impl GameLogic for FruitBot {
    fn backgrounds(&self) -> &'static [&'static str] {
        TOPDOWN_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            PLAYER => &[("misc_assets/robot_3Dblue.png", 148, 154)],
            BARRIER | OUT_OF_BOUNDS_WALL => &[("misc_assets/tileStone_slope.png", 16, 16)],
            PLAYER_BULLET => &[("misc_assets/keyRed2.png", 32, 32)],
            BAD_OBJ => &[
                ("misc_assets/food1.png", 14, 25),
                ("misc_assets/food2.png", 28, 13),
                ("misc_assets/food3.png", 19, 19),
                ("misc_assets/food4.png", 21, 20),
                ("misc_assets/food5.png", 22, 24),
                ("misc_assets/food6.png", 22, 22),
            ],
            GOOD_OBJ => &[
                ("misc_assets/fruit1.png", 27, 28),
                ("misc_assets/fruit2.png", 24, 30),
                ("misc_assets/fruit3.png", 30, 22),
                ("misc_assets/fruit4.png", 20, 31),
                ("misc_assets/fruit5.png", 23, 23),
                ("misc_assets/fruit6.png", 22, 26),
            ],
            LOCKED_DOOR => &[("misc_assets/fenceYellow.png", 104, 32)],
            LOCK => &[("misc_assets/lockRed2.png", 70, 105)],
            PRESENT => &[
                ("misc_assets/present1.png", 26, 26),
                ("misc_assets/present2.png", 26, 26),
                ("misc_assets/present3.png", 26, 26),
            ],
            _ => &[],
        }
    }

    /// `bg_tile_ratio = -1` of the `FruitBotGame` constructor: the background is stacked up the
    /// corridor in squares.
    fn bg_tile_ratio(&self) -> f32 {
        -1.0
    }

    /// `FruitBotGame::get_tile_aspect_ratio`: walls are rows of square stones, doors rows of
    /// fence pieces.
    fn tile_aspect_ratio(&self, e: &Entity) -> f32 {
        match e.kind {
            BARRIER => 1.0,
            LOCKED_DOOR => DOOR_ASPECT_RATIO,
            _ => 0.0,
        }
    }

    fn choose_world_dim(&mut self, eng: &mut Engine) {
        eng.main_width = match eng.distribution_mode {
            DistributionMode::Easy => 10,
            DistributionMode::Hard => 20,
        };
        eng.main_height = 60;
    }

    fn will_reflect(&self, src: i32, target: i32) -> bool {
        src == BAD_OBJ && (target == BARRIER || target == WALL_OBJ)
    }

    fn is_blocked(&mut self, eng: &Engine, src: usize, target: i32, _is_horizontal: bool) -> bool {
        target == WALL_OBJ
            || target == eng.out_of_bounds_object
            || (eng.entities[src].kind == PLAYER && target == OUT_OF_BOUNDS_WALL)
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        match eng.entities[idx].kind {
            BARRIER | LOCKED_DOOR => eng.step_data.done = true,
            BAD_OBJ => {
                eng.step_data.reward += PENALTY as f32;
                eng.entities[idx].will_erase = true;
            }
            GOOD_OBJ => {
                eng.step_data.reward += POSITIVE_REWARD as f32;
                eng.entities[idx].will_erase = true;
            }
            PRESENT => {
                eng.step_data.reward += COMPLETION_BONUS;
                eng.step_data.done = true;
                eng.step_data.level_complete = true;
            }
            _ => {}
        }
    }

    fn handle_collision(&mut self, eng: &mut Engine, src: usize, target: usize) {
        if eng.entities[src].kind != PLAYER_BULLET {
            return;
        }
        match eng.entities[target].kind {
            BARRIER => eng.entities[src].will_erase = true,
            LOCK => {
                eng.entities[src].will_erase = true;
                eng.entities[target].will_erase = true;
                // the first door of the lock's wall, in entity order
                let lock_y = eng.entities[target].y;
                if let Some(door) = eng
                    .entities
                    .iter_mut()
                    .find(|e| e.kind == LOCKED_DOOR && (e.y - lock_y).abs() < 1.0)
                {
                    door.will_erase = true;
                }
            }
            _ => {}
        }
    }

    /// The view spans the world's width and looks ahead of the agent.
    fn choose_center(&self, eng: &Engine) -> (f32, f32, f32) {
        let a = &eng.entities[AGENT];
        let half_w = f64::from(eng.main_width) / 2.0;
        // `agent->y + main_width / 2.0 - 2 * agent->ry` is a double expression
        let cy = (f64::from(a.y) + half_w - f64::from(2.0 * a.ry)) as f32;
        (half_w as f32, cy, eng.main_width as f32)
    }

    fn set_action_xy(&mut self, eng: &mut Engine, move_action: i32) {
        eng.action_vx = (move_action / 3 - 1) as f32;
        eng.action_vy = 0.2;
        eng.action_vrot = 0.0;
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        self.last_fire_time = 0;
        let layout = match eng.distribution_mode {
            DistributionMode::Easy => &EASY_LAYOUT,
            DistributionMode::Hard => &HARD_LAYOUT,
        };
        let partition = eng.rand_gen.partition(
            eng.main_height - MIN_SEP * layout.num_walls - BUF_H,
            layout.num_walls,
        );
        let mut curr_h = 0;
        for part in partition {
            let dy = MIN_SEP + part;
            curr_h += dy;
            // no draw for walls too close to the previous one
            let use_door = dy > 5 && eng.rand_gen.rand01() < layout.door_prob;
            Self::add_walls(eng, curr_h as f32, use_door, layout.min_pct);
        }

        let agent_ry = eng.entities[AGENT].ry;
        eng.agent().y = agent_ry;

        let num_good = eng.rand_gen.randn(10) + 10;
        let num_bad = eng.rand_gen.randn(10) + 10;
        let (w, h) = (eng.main_width, eng.main_height);
        for i in 0..w {
            // `i + .5`, `main_height - .5`: double sums, exact in f32
            let present =
                eng.add_entity_rxy(i as f32 + 0.5, h as f32 - 0.5, 0.0, 0.0, 0.5, 0.5, PRESENT);
            eng.choose_random_theme(&*self, present);
        }
        let (wf, hf) = (w as f32, h as f32);
        eng.spawn_entities(num_good, 0.5, GOOD_OBJ, 0.0, 0.0, wf, hf);
        eng.spawn_entities(num_bad, 0.5, BAD_OBJ, 0.0, 0.0, wf, hf);
        for i in 0..eng.entities.len() {
            let kind = eng.entities[i].kind;
            if kind == GOOD_OBJ || kind == BAD_OBJ {
                eng.entities[i].image_theme = eng.rand_gen.randn(layout.object_group_size);
                eng.fit_aspect_ratio(&*self, i);
            }
        }
        eng.agent().rotation = -PI / 2.0;
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);
        if eng.special_action == 1 && eng.cur_time - self.last_fire_time >= KEY_DURATION {
            let (x, y) = (eng.entities[AGENT].x, eng.entities[AGENT].y);
            let bullet = eng.add_entity(x, y, 0.0, BULLET_VSCALE, BULLET_R, PLAYER_BULLET);
            let b = &mut eng.entities[bullet];
            b.expire_time = KEY_DURATION;
            b.collides_with_entities = true;
            self.last_fire_time = eng.cur_time;
        }
    }
}
