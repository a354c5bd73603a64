//! Ninja (`games/ninja.cpp`): a side-scrolling platformer with charged jumps; leap across ledges
//! past bombs and the fire below to the mushroom, throwing stars to clear bombs.

use super::DistributionMode;
use super::draw::{self, Frame};
use super::engine::{
    AGENT, Asset, EXPLOSION, Engine, GameLogic, PLATFORM_BACKGROUNDS, PLAYER, SPACE, WALL_OBJ,
};

/// Entity type of the goal (a mushroom).
pub const GOAL: i32 = 1;
/// Grid id of a bomb.
pub const BOMB: i32 = 6;
/// Entity type of a thrown star.
pub const THROWING_STAR: i32 = 7;
/// Sprite of the jumping agent.
pub const PLAYER_JUMP: i32 = 9;
/// First walking-agent sprite.
pub const PLAYER_RIGHT1: i32 = 12;
/// Second walking-agent sprite.
pub const PLAYER_RIGHT2: i32 = 13;
/// Grid id of the fire along the bottom.
pub const FIRE: i32 = 14;
/// Grid id of a wall.
pub const WALL_MID: i32 = 20;

const GOAL_REWARD: f32 = 10.0;
const NUM_WALL_THEMES: i32 = 3;
const MAX_DIFFICULTY: i32 = 3;
/// Steps between two throws.
const FIRE_COOLDOWN: i32 = 3;
/// Speed of a thrown star (world units per step).
const STAR_SPEED: f32 = 1.0;
/// Steps a star lives.
const STAR_LIFETIME: i32 = 15;
/// Width of the solid start area on the left.
const START_X: i32 = 5;
/// Ceilings are this far above a section's highest ledge.
const CEILING_HEIGHT: i32 = 11;
const PI: f32 = std::f32::consts::PI;
/// Colour of the jump-charge bar (`charge_color`).
const CHARGE_COLOR: [u8; 3] = [66, 245, 135];

const WALLS: [Asset; 3] = [
    ("misc_assets/tile_bricksGrey.png", 64, 64),
    ("misc_assets/tile_bricksGrown.png", 64, 64),
    ("misc_assets/tile_bricksRed.png", 64, 64),
];
const GOALS: [Asset; 6] = [
    ("platformer/shroom1.png", 70, 70),
    ("platformer/shroom2.png", 70, 70),
    ("platformer/shroom3.png", 70, 70),
    ("platformer/shroom4.png", 70, 70),
    ("platformer/shroom5.png", 70, 70),
    ("platformer/shroom6.png", 70, 70),
];

fn is_wall(kind: i32) -> bool {
    kind == WALL_MID
}

/// Ninja's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct Ninja {
    has_support: bool,
    facing_right: bool,
    last_fire_time: i32,
    /// Theme of the wall tiles.
    pub wall_theme: i32,
    gravity: f32,
    air_control: f32,
    /// How much of the full jump the agent has charged, `0..=1` (drawn as a bar).
    pub jump_charge: f32,
    jump_charge_inc: f32,
    max_jump: f32,
    /// A star that `is_blocked` found hitting a wall this sub-step: the C++ zeroes its velocity
    /// inside `is_blocked`, the port right after the blocking test
    /// ([`GameLogic::after_grid_block_test`]).
    stuck_star: Option<usize>,
}

impl Ninja {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.main_width = 64;
        eng.main_height = 64;
        eng.out_of_bounds_object = WALL_MID;
    }

    /// `fill_block_top`: a `dx × dy` block whose top row is `top` (nothing if `dy <= 0`).
    #[allow(clippy::too_many_arguments)]
    fn fill_block_top(eng: &mut Engine, x: i32, y: i32, dx: i32, dy: i32, fill: i32, top: i32) {
        if dy <= 0 {
            return;
        }
        eng.fill_elem(x, y, dx, dy - 1, fill);
        eng.fill_elem(x, y + dy - 1, dx, 1, top);
    }

    fn fill_ground_block(eng: &mut Engine, x: i32, y: i32, dx: i32, dy: i32) {
        Self::fill_block_top(eng, x, y, dx, dy, WALL_MID, WALL_MID);
    }

    fn init_floor_and_walls(eng: &mut Engine) {
        let (w, h) = (eng.main_width, eng.main_height);
        eng.fill_elem(0, 0, w, 1, WALL_MID);
        eng.fill_elem(0, 0, 1, h, WALL_MID);
        eng.fill_elem(w - 1, 0, 1, h, WALL_MID);
        eng.fill_elem(0, h - 1, w, 1, WALL_MID);
    }

    fn generate_coin_to_the_right(&self, eng: &mut Engine, difficulty: i32) {
        let mut min_gap = difficulty - 1;
        let mut min_plat_w = 1;
        let mut inc_dy = 4;
        if eng.distribution_mode == DistributionMode::Easy {
            min_gap = (min_gap - 1).max(0);
            min_plat_w = 3;
            inc_dy = 2;
        }

        // `.25 * (difficulty - 1)`: 0, .25 or .5, exact in float
        let bomb_prob = (0.25 * f64::from(difficulty - 1)) as f32;
        let max_gap_inc = if difficulty == 1 { 1 } else { 2 };

        let num_sections = eng.rand_gen.randn(difficulty) + difficulty;
        let (w, h) = (eng.main_width, eng.main_height);
        let mut curr_x = START_X;
        let mut curr_y = h / 2;
        let mut min_y = curr_y;

        let max_dy_f = self.max_jump * self.max_jump / (2.0 * self.gravity);
        let max_dy = (f64::from(max_dy_f) - 0.5) as i32;

        Self::fill_ground_block(eng, 0, 0, START_X, curr_y);
        eng.fill_elem(0, curr_y + 8, START_X, h - curr_y - 8, WALL_MID);

        for _ in 0..num_sections {
            let prev_x = curr_x;
            let prev_y = curr_y;
            let num_edges = eng.rand_gen.randn(2) + 1;
            let mut max_y = -1;
            let mut last_edge_y = -1;

            for j in 0..num_edges {
                curr_x = prev_x + j;
                if curr_x + 15 >= w {
                    break;
                }
                curr_y = prev_y;

                let mut dy = (eng.rand_gen.randn(inc_dy) + 1 + difficulty / 3).min(max_dy);
                // near the top always down; otherwise down with probability .4 (no draw at the top)
                if curr_y >= h - 15 || (curr_y >= 5 && f64::from(eng.rand_gen.rand01()) < 0.4) {
                    dy = -dy;
                }
                curr_y = (curr_y + dy).max(3);
                if (curr_y - last_edge_y).abs() <= 1 {
                    curr_y = last_edge_y + 2;
                }

                let dx = min_plat_w + eng.rand_gen.randn(3);
                Self::fill_ground_block(eng, curr_x, curr_y - 1, dx, 1);
                curr_x += dx;
                curr_x += min_gap + eng.rand_gen.randn(max_gap_inc + 1);

                max_y = max_y.max(curr_y);
                min_y = min_y.min(curr_y);
                last_edge_y = curr_y;
            }

            if eng.rand_gen.rand01() < bomb_prob {
                let bomb_x = eng.rand_gen.randn(curr_x - prev_x + 1) + prev_x;
                eng.set_obj(bomb_x, max_y + 2, BOMB);
            }

            let ceiling_start = max_y - 1 + CEILING_HEIGHT;
            Self::fill_ground_block(
                eng,
                prev_x,
                ceiling_start,
                curr_x - prev_x,
                h - ceiling_start,
            );
        }

        let goal = eng.add_entity(
            (f64::from(curr_x) + 0.5) as f32,
            (f64::from(curr_y) + 0.5) as f32,
            0.0,
            0.0,
            0.5,
            GOAL,
        );
        eng.choose_random_theme(self, goal);

        Self::fill_ground_block(eng, curr_x, curr_y - 1, 1, 1);
        eng.fill_elem(curr_x, curr_y + 6, 1, h - curr_y - 6, WALL_MID);

        let fire_y = (min_y - 2).max(1);
        Self::fill_ground_block(eng, START_X, 0, w - START_X, fire_y);
        eng.fill_elem(START_X, fire_y, w - START_X, 1, FIRE);
        eng.fill_elem(curr_x + 1, 0, w - curr_x - 1, h, WALL_MID);
    }

    fn can_support(&self, eng: &Engine, obj: i32) -> bool {
        is_wall(obj) || obj == eng.out_of_bounds_object
    }
}

impl GameLogic for Ninja {
    fn backgrounds(&self) -> &'static [&'static str] {
        PLATFORM_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            WALL_MID => &WALLS,
            GOAL => &GOALS,
            PLAYER => &[("platformer/zombie_idle.png", 80, 110)],
            PLAYER_JUMP => &[("platformer/zombie_jump.png", 80, 110)],
            PLAYER_RIGHT1 => &[("platformer/zombie_walk1.png", 80, 110)],
            PLAYER_RIGHT2 => &[("platformer/zombie_walk2.png", 80, 110)],
            BOMB | FIRE => &[("misc_assets/bomb.png", 128, 128)],
            THROWING_STAR => &[("misc_assets/saw.png", 128, 128)],
            _ => &[],
        }
    }

    /// `Ninja::image_for_type`: the agent idles on the ground, else walks (two frames alternating
    /// every 5 steps, the first in the air); the sprite is mirrored by `is_reflected`.
    fn image_for_type(&self, eng: &Engine, kind: i32) -> i32 {
        if kind == PLAYER {
            return match eng.agent_walk_frame(self.has_support) {
                None => PLAYER,
                Some(true) => PLAYER_RIGHT1,
                Some(false) => PLAYER_RIGHT2,
            };
        }
        kind.abs()
    }

    /// `Ninja::theme_for_grid_obj`: the level's wall theme for walls.
    fn theme_for_grid_obj(&self, _eng: &Engine, kind: i32) -> i32 {
        if is_wall(kind) { self.wall_theme } else { 0 }
    }

    /// `Ninja::game_draw`: the base picture, then the jump-charge bar on the left, growing
    /// upwards from half a unit above the bottom.
    fn game_draw(&self, eng: &Engine, f: &mut Frame) {
        draw::basic_game_draw(self, eng, f);
        let bar_height = 3.0 * self.jump_charge;
        // `visibility - .5 - bar_height` is a double expression passed as a float
        let top = (f64::from(eng.visibility) - 0.5 - f64::from(bar_height)) as f32;
        let r = f.abs_rect(0.25, top, 0.5, bar_height);
        f.p.fill_rect(r, CHARGE_COLOR, 255);
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        match eng.entities[idx].kind {
            EXPLOSION => eng.step_data.done = true,
            GOAL => {
                eng.step_data.reward += GOAL_REWARD;
                eng.step_data.level_complete = true;
                eng.step_data.done = true;
            }
            _ => {}
        }
    }

    fn handle_grid_collision(&mut self, eng: &mut Engine, idx: usize, kind: i32, x: i32, y: i32) {
        match eng.entities[idx].kind {
            PLAYER if kind == FIRE || kind == BOMB => eng.step_data.done = true,
            THROWING_STAR => {
                if kind == BOMB {
                    eng.entities[idx].will_erase = true;
                    eng.set_obj(x, y, SPACE);
                    eng.add_entity(
                        (f64::from(x) + 0.5) as f32,
                        (f64::from(y) + 0.5) as f32,
                        0.0,
                        0.0,
                        0.5,
                        EXPLOSION,
                    );
                }
                if is_wall(kind) {
                    eng.entities[idx].will_erase = true;
                }
            }
            _ => {}
        }
    }

    fn update_agent_velocity(&mut self, eng: &mut Engine) {
        let mixrate_x = if self.has_support {
            eng.mixrate
        } else {
            eng.mixrate * self.air_control
        };
        let (avx, avy, maxspeed) = (eng.action_vx, eng.action_vy, eng.maxspeed);
        let a = &mut eng.entities[AGENT];
        a.vx = (1.0 - mixrate_x) * a.vx + mixrate_x * maxspeed * avx;
        if avy < 1.0 && self.jump_charge > 0.0 {
            a.vy = self.jump_charge * self.max_jump;
            self.jump_charge = 0.0;
        }
        if !self.has_support && a.vy > -2.0 {
            a.vy -= self.gravity;
        }
    }

    fn is_blocked(&mut self, eng: &Engine, src: usize, target: i32, _is_horizontal: bool) -> bool {
        if is_wall(target) {
            match eng.entities[src].kind {
                PLAYER => return true,
                THROWING_STAR => {
                    // throwing stars stick to walls
                    self.stuck_star = Some(src);
                    return true;
                }
                _ => {}
            }
        }
        target == WALL_OBJ || target == eng.out_of_bounds_object
    }

    fn after_grid_block_test(&mut self, eng: &mut Engine, src: usize) {
        if self.stuck_star.take() == Some(src) {
            let star = &mut eng.entities[src];
            star.vx = 0.0;
            star.vy = 0.0;
        }
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        self.gravity = 0.2;
        self.max_jump = 1.5;
        self.air_control = 0.15;
        eng.maxspeed = 0.5;
        self.has_support = false;
        self.facing_right = true;
        self.jump_charge = 0.0;
        self.jump_charge_inc = 0.25;
        eng.visibility = 16.0;

        let h = eng.main_height;
        let agent = eng.agent();
        agent.rx = 0.5;
        agent.ry = 0.5;
        agent.x = 1.0 + agent.rx;
        agent.y = (h / 2) as f32 + agent.ry;

        if eng.distribution_mode == DistributionMode::Easy {
            self.max_jump = 1.25;
            self.jump_charge_inc = 1.0;
            eng.visibility = 10.0;
        }

        let difficulty = eng.rand_gen.randn(MAX_DIFFICULTY) + 1;
        self.last_fire_time = 0;
        self.wall_theme = eng.rand_gen.randn(NUM_WALL_THEMES);

        Self::init_floor_and_walls(eng);
        self.generate_coin_to_the_right(eng, difficulty);
    }

    fn set_action_xy(&mut self, eng: &mut Engine, move_action: i32) {
        eng.action_vx = (move_action / 3 - 1) as f32;
        eng.action_vy = ((move_action % 3) - 1).max(0) as f32;
        if eng.action_vx > 0.0 {
            self.facing_right = true;
        }
        if eng.action_vx < 0.0 {
            self.facing_right = false;
        }
        let (below_1, below_2) = eng.cells_below_agent();
        self.has_support = self.can_support(eng, below_1) || self.can_support(eng, below_2);

        if self.has_support && eng.action_vy == 1.0 {
            self.jump_charge = (self.jump_charge + self.jump_charge_inc).min(1.0);
        } else {
            eng.action_vy = 0.0;
        }
        if !self.has_support {
            self.jump_charge = 0.0;
        }
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);

        eng.face_agent_along_action(false);

        if eng.special_action > 0 && eng.cur_time - self.last_fire_time >= FIRE_COOLDOWN {
            let mut theta = match eng.special_action {
                2 => PI / 4.0,
                3 => PI / 2.0,
                4 => -PI / 4.0,
                _ => 0.0,
            };
            let a = &eng.entities[AGENT];
            if a.is_reflected {
                theta = PI - theta;
            }
            // `cos(theta)` / `sin(theta)` of a float: for the eight angles a throw can have, the
            // float overloads (`cosf`, `sinf`) and the double ones rounded to float give the same
            // bits, so which one the C++ picks does not matter
            let (vx, vy) = (STAR_SPEED * theta.cos(), STAR_SPEED * theta.sin());
            let (x, y) = (a.x, a.y);
            let star = eng.add_entity(x, y, vx, vy, 0.25, THROWING_STAR);
            let star = &mut eng.entities[star];
            star.collides_with_entities = true;
            star.expire_time = STAR_LIFETIME;
            star.smart_step = true;
            self.last_fire_time = eng.cur_time;
        }
    }
}
