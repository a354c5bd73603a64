//! CoinRun (`games/coinrun.cpp`): a side-scrolling platformer; run and jump to the coin at the
//! right end past pits of lava, saws and walking enemies.

use super::DistributionMode;
use super::draw;
use super::engine::{
    AGENT, Asset, Engine, GameLogic, PLATFORM_BACKGROUNDS, PLAYER, TRAIL, WALL_OBJ,
};
use super::painter::RectF;

/// Grid id of the coin (the goal).
pub const GOAL: i32 = 1;
/// Entity type of a saw.
pub const SAW: i32 = 2;
/// Second saw animation sprite.
pub const SAW2: i32 = 3;
/// Entity type of a walking enemy.
pub const ENEMY: i32 = 5;
/// First walking-enemy sprite.
pub const ENEMY1: i32 = 6;
/// Second walking-enemy sprite.
pub const ENEMY2: i32 = 7;
/// Sprite of the jumping agent.
pub const PLAYER_JUMP: i32 = 9;
/// First walking-agent sprite.
pub const PLAYER_RIGHT1: i32 = 12;
/// Second walking-agent sprite.
pub const PLAYER_RIGHT2: i32 = 13;
/// Grid id of ground.
pub const WALL_MID: i32 = 15;
/// Grid id of the ground's top row.
pub const WALL_TOP: i32 = 16;
/// Grid id of lava.
pub const LAVA_MID: i32 = 17;
/// Grid id of the lava's top row.
pub const LAVA_TOP: i32 = 18;
/// Invisible grid id that turns walking enemies around.
pub const ENEMY_BARRIER: i32 = 19;
/// Entity type of a crate (solid from above).
pub const CRATE: i32 = 20;
const GOAL_REWARD: f32 = 10.0;
const NUM_GROUND_THEMES: i32 = 6;

const PLAYER_STAND: [Asset; 5] = [
    (
        "kenney/Players/128x256/Beige/alienBeige_stand.png",
        128,
        256,
    ),
    ("kenney/Players/128x256/Blue/alienBlue_stand.png", 128, 256),
    (
        "kenney/Players/128x256/Green/alienGreen_stand.png",
        128,
        256,
    ),
    ("kenney/Players/128x256/Pink/alienPink_stand.png", 128, 256),
    (
        "kenney/Players/128x256/Yellow/alienYellow_stand.png",
        128,
        256,
    ),
];
const PLAYER_JUMPS: [Asset; 5] = [
    ("kenney/Players/128x256/Beige/alienBeige_jump.png", 128, 256),
    ("kenney/Players/128x256/Blue/alienBlue_jump.png", 128, 256),
    ("kenney/Players/128x256/Green/alienGreen_jump.png", 128, 256),
    ("kenney/Players/128x256/Pink/alienPink_jump.png", 128, 256),
    (
        "kenney/Players/128x256/Yellow/alienYellow_jump.png",
        128,
        256,
    ),
];
const PLAYER_WALK1: [Asset; 5] = [
    (
        "kenney/Players/128x256/Beige/alienBeige_walk1.png",
        128,
        256,
    ),
    ("kenney/Players/128x256/Blue/alienBlue_walk1.png", 128, 256),
    (
        "kenney/Players/128x256/Green/alienGreen_walk1.png",
        128,
        256,
    ),
    ("kenney/Players/128x256/Pink/alienPink_walk1.png", 128, 256),
    (
        "kenney/Players/128x256/Yellow/alienYellow_walk1.png",
        128,
        256,
    ),
];
const PLAYER_WALK2: [Asset; 5] = [
    (
        "kenney/Players/128x256/Beige/alienBeige_walk2.png",
        128,
        256,
    ),
    ("kenney/Players/128x256/Blue/alienBlue_walk2.png", 128, 256),
    (
        "kenney/Players/128x256/Green/alienGreen_walk2.png",
        128,
        256,
    ),
    ("kenney/Players/128x256/Pink/alienPink_walk2.png", 128, 256),
    (
        "kenney/Players/128x256/Yellow/alienYellow_walk2.png",
        128,
        256,
    ),
];
const WALKERS: [Asset; 9] = [
    ("kenney/Enemies/slimeBlock.png", 128, 128),
    ("kenney/Enemies/slimePurple.png", 128, 128),
    ("kenney/Enemies/slimeBlue.png", 128, 128),
    ("kenney/Enemies/slimeGreen.png", 128, 128),
    ("kenney/Enemies/mouse.png", 128, 128),
    ("kenney/Enemies/snail.png", 128, 128),
    ("kenney/Enemies/ladybug.png", 128, 128),
    ("kenney/Enemies/wormGreen.png", 128, 128),
    ("kenney/Enemies/wormPink.png", 128, 128),
];
const WALKERS_MOVE: [Asset; 9] = [
    ("kenney/Enemies/slimeBlock_move.png", 128, 128),
    ("kenney/Enemies/slimePurple_move.png", 128, 128),
    ("kenney/Enemies/slimeBlue_move.png", 128, 128),
    ("kenney/Enemies/slimeGreen_move.png", 128, 128),
    ("kenney/Enemies/mouse_move.png", 128, 128),
    ("kenney/Enemies/snail_move.png", 128, 128),
    ("kenney/Enemies/ladybug_move.png", 128, 128),
    ("kenney/Enemies/wormGreen_move.png", 128, 128),
    ("kenney/Enemies/wormPink_move.png", 128, 128),
];
const GROUND_TOPS: [Asset; 6] = [
    ("kenney/Ground/Dirt/dirtMid.png", 128, 128),
    ("kenney/Ground/Grass/grassMid.png", 128, 128),
    ("kenney/Ground/Planet/planetMid.png", 128, 128),
    ("kenney/Ground/Sand/sandMid.png", 128, 128),
    ("kenney/Ground/Snow/snowMid.png", 128, 128),
    ("kenney/Ground/Stone/stoneMid.png", 128, 128),
];
const GROUND_CENTRES: [Asset; 6] = [
    ("kenney/Ground/Dirt/dirtCenter.png", 128, 128),
    ("kenney/Ground/Grass/grassCenter.png", 128, 128),
    ("kenney/Ground/Planet/planetCenter.png", 128, 128),
    ("kenney/Ground/Sand/sandCenter.png", 128, 128),
    ("kenney/Ground/Snow/snowCenter.png", 128, 128),
    ("kenney/Ground/Stone/stoneCenter.png", 128, 128),
];
const CRATES: [Asset; 4] = [
    ("kenney/Tiles/boxCrate.png", 128, 128),
    ("kenney/Tiles/boxCrate_double.png", 128, 128),
    ("kenney/Tiles/boxCrate_single.png", 128, 128),
    ("kenney/Tiles/boxCrate_warning.png", 128, 128),
];

fn is_wall(kind: i32) -> bool {
    kind == WALL_MID || kind == WALL_TOP
}

/// The C++ `clip_abs`: `x` limited to `[-y, y]`.
fn clip_abs(x: f32, y: f32) -> f32 {
    if x > y {
        y
    } else if x < -y {
        -y
    } else {
        x
    }
}

fn is_lava(kind: i32) -> bool {
    kind == LAVA_MID || kind == LAVA_TOP
}

/// CoinRun's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct CoinRun {
    last_agent_y: f32,
    /// Theme of the ground tiles.
    pub wall_theme: i32,
    has_support: bool,
    facing_right: bool,
    /// Set by the crate test inside the collision code (`is_blocked_ents`).
    is_on_crate: bool,
    gravity: f32,
    air_control: f32,
    max_jump: f32,
}

impl CoinRun {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.visibility = 13.0;
        eng.mixrate = 0.2;
        eng.main_width = 64;
        eng.main_height = 64;
        eng.out_of_bounds_object = WALL_MID;
    }

    fn fill_block_top(eng: &mut Engine, x: i32, y: i32, dx: i32, dy: i32, fill: i32, top: i32) {
        assert!(dy > 0, "coinrun block without height");
        eng.fill_elem(x, y, dx, dy - 1, fill);
        eng.fill_elem(x, y + dy - 1, dx, 1, top);
    }

    fn fill_ground_block(eng: &mut Engine, x: i32, y: i32, dx: i32, dy: i32) {
        Self::fill_block_top(eng, x, y, dx, dy, WALL_MID, WALL_TOP);
    }

    fn fill_lava_block(eng: &mut Engine, x: i32, y: i32, dx: i32, dy: i32) {
        Self::fill_block_top(eng, x, y, dx, dy, LAVA_MID, LAVA_TOP);
    }

    fn init_floor_and_walls(eng: &mut Engine) {
        let (w, h) = (eng.main_width, eng.main_height);
        eng.fill_elem(0, 0, w, 1, WALL_TOP);
        eng.fill_elem(0, 0, 1, h, WALL_MID);
        eng.fill_elem(w - 1, 0, 1, h, WALL_MID);
        eng.fill_elem(0, h - 1, w, 1, WALL_MID);
    }

    fn cell_centre(v: i32) -> f32 {
        (f64::from(v) + 0.5) as f32
    }

    fn create_saw_enemy(eng: &mut Engine, x: i32, y: i32) {
        eng.add_entity(
            Self::cell_centre(x),
            Self::cell_centre(y),
            0.0,
            0.0,
            0.5,
            SAW,
        );
    }

    fn create_enemy(&self, eng: &mut Engine, x: i32, y: i32) {
        let vx = (0.15 * f64::from(eng.rand_gen.randn(2) * 2 - 1)) as f32;
        let e = eng.add_entity(
            Self::cell_centre(x),
            Self::cell_centre(y),
            vx,
            0.0,
            0.5,
            ENEMY,
        );
        let ent = &mut eng.entities[e];
        ent.smart_step = true;
        ent.image_type = ENEMY1;
        ent.render_z = 1;
        eng.choose_random_theme(self, e);
    }

    fn create_crate(&self, eng: &mut Engine, x: i32, y: i32) {
        let e = eng.add_entity(
            Self::cell_centre(x),
            Self::cell_centre(y),
            0.0,
            0.0,
            0.5,
            CRATE,
        );
        eng.choose_random_theme(self, e);
    }

    fn generate_coin_to_the_right(&self, eng: &mut Engine) {
        let max_difficulty = 3;
        let dif = eng.rand_gen.randn(max_difficulty) + 1;
        let num_sections = eng.rand_gen.randn(dif) + dif;
        let mut curr_x = 5;
        let mut curr_y = 1;
        let pit_threshold = dif;
        let danger_type = eng.rand_gen.randn(3);
        let w = eng.main_width;

        let max_dy_f = self.max_jump * self.max_jump / (2.0 * self.gravity);
        let max_dx_f = eng.maxspeed * 2.0 * self.max_jump / self.gravity;
        let max_dy = (f64::from(max_dy_f) - 0.5) as i32;
        let max_dx = (f64::from(max_dx_f) - 0.5) as i32;
        let allow_monsters = eng.distribution_mode != DistributionMode::Easy;

        for _ in 0..num_sections {
            if curr_x + 15 >= w {
                break;
            }
            let mut dy = eng.rand_gen.randn(4) + 1 + dif / 3;
            dy = dy.min(max_dy);
            if curr_y >= 20 || (curr_y >= 5 && eng.rand_gen.randn(2) == 1) {
                dy = -dy;
            }
            let dx = eng.rand_gen.randn(2 * dif) + 3 + dif / 3;
            curr_y = (curr_y + dy).max(1);

            let use_pit = dx > 7 && curr_y > 3 && eng.rand_gen.randn(20) >= pit_threshold;
            if use_pit {
                let x1 = eng.rand_gen.randn(3) + 1;
                let mut x2 = eng.rand_gen.randn(3) + 1;
                let mut pit_width = dx - x1 - x2;
                if pit_width > max_dx {
                    pit_width = max_dx;
                    x2 = dx - x1 - pit_width;
                }
                Self::fill_ground_block(eng, curr_x, 0, x1, curr_y);
                Self::fill_ground_block(eng, curr_x + dx - x2, 0, x2, curr_y);
                let lava_height = eng.rand_gen.randn(curr_y - 3) + 1;
                match danger_type {
                    0 => Self::fill_lava_block(eng, curr_x + x1, 1, pit_width, lava_height),
                    1 => {
                        for ei in 0..pit_width {
                            Self::create_saw_enemy(eng, curr_x + x1 + ei, 1);
                        }
                    }
                    _ => {
                        for ei in 0..pit_width {
                            self.create_enemy(eng, curr_x + x1 + ei, 1);
                        }
                    }
                }
                if pit_width > 4 {
                    let (x3, w1) = match pit_width {
                        5 => {
                            let x3 = 1 + eng.rand_gen.randn(2);
                            (x3, 1 + eng.rand_gen.randn(2))
                        }
                        6 => {
                            let x3 = 2 + eng.rand_gen.randn(2);
                            (x3, 1 + eng.rand_gen.randn(2))
                        }
                        _ => {
                            let x3 = 2 + eng.rand_gen.randn(2);
                            let x4 = 2 + eng.rand_gen.randn(2);
                            (x3, pit_width - x3 - x4)
                        }
                    };
                    Self::fill_ground_block(eng, curr_x + x1 + x3, curr_y - 1, w1, 1);
                }
            } else {
                Self::fill_ground_block(eng, curr_x, 0, dx, curr_y);
                let mut ob1_x = -1;
                let mut ob2_x = -1;
                if eng.rand_gen.randn(10) < 2 * dif && dx > 3 {
                    ob1_x = curr_x + eng.rand_gen.randn(dx - 2) + 1;
                    Self::create_saw_enemy(eng, ob1_x, curr_y);
                }
                if eng.rand_gen.randn(10) < dif && dx > 3 && max_dx >= 4 && allow_monsters {
                    ob2_x = curr_x + eng.rand_gen.randn(dx - 2) + 1;
                    self.create_enemy(eng, ob2_x, curr_y);
                }
                for _ in 0..2 {
                    let crate_x = curr_x + eng.rand_gen.randn(dx - 2) + 1;
                    if eng.rand_gen.randn(2) == 1 && ob1_x != crate_x && ob2_x != crate_x {
                        let pile_height = eng.rand_gen.randn(3) + 1;
                        for j in 0..pile_height {
                            self.create_crate(eng, crate_x, curr_y + j);
                        }
                    }
                }
            }

            if !is_wall(eng.get_obj(curr_x - 1, curr_y)) {
                eng.set_obj(curr_x - 1, curr_y, ENEMY_BARRIER);
            }
            curr_x += dx;
            eng.set_obj(curr_x, curr_y, ENEMY_BARRIER);
        }

        eng.set_obj(curr_x, curr_y, GOAL);
        Self::fill_ground_block(eng, curr_x, 0, 1, curr_y);
        let h = eng.main_height;
        eng.fill_elem(curr_x + 1, 0, w - curr_x - 1, h, WALL_MID);
    }

    fn can_support(&self, eng: &Engine, obj: i32) -> bool {
        is_wall(obj) || obj == eng.out_of_bounds_object
    }
}

impl GameLogic for CoinRun {
    fn backgrounds(&self) -> &'static [&'static str] {
        PLATFORM_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            PLAYER => &PLAYER_STAND,
            PLAYER_JUMP => &PLAYER_JUMPS,
            PLAYER_RIGHT1 => &PLAYER_WALK1,
            PLAYER_RIGHT2 => &PLAYER_WALK2,
            ENEMY1 => &WALKERS,
            ENEMY2 => &WALKERS_MOVE,
            GOAL => &[("kenney/Items/coinGold.png", 128, 128)],
            WALL_TOP => &GROUND_TOPS,
            WALL_MID => &GROUND_CENTRES,
            LAVA_TOP => &[("kenney/Tiles/lavaTop_low.png", 128, 128)],
            LAVA_MID => &[("kenney/Tiles/lava.png", 128, 128)],
            SAW => &[("kenney/Enemies/sawHalf.png", 128, 128)],
            SAW2 => &[("kenney/Enemies/sawHalf_move.png", 128, 128)],
            CRATE => &CRATES,
            _ => &[],
        }
    }

    /// `CoinRun::get_adjusted_image_rect`: the alien's sprites are taller than its box.
    fn adjusted_image_rect(&self, _eng: &Engine, kind: i32, rect: RectF) -> RectF {
        if kind == PLAYER || kind == PLAYER_JUMP || kind == PLAYER_RIGHT1 || kind == PLAYER_RIGHT2 {
            // the C++ literals are doubles
            draw::adjust_rect(rect, RectF::new(0.0, -0.7415, 1.0, 1.7415))
        } else {
            rect
        }
    }

    /// `CoinRun::theme_for_grid_obj`: ground in the level's wall theme.
    fn theme_for_grid_obj(&self, _eng: &Engine, kind: i32) -> i32 {
        if is_wall(kind) { self.wall_theme } else { 0 }
    }

    /// `CoinRun::image_for_type`: the agent standing (still on support) or walking (two sprites
    /// alternating every 5 steps, the first while in the air); enemy barriers invisible.
    fn image_for_type(&self, eng: &Engine, kind: i32) -> i32 {
        if kind == PLAYER {
            match eng.agent_walk_frame(self.has_support) {
                None => PLAYER,
                Some(true) => PLAYER_RIGHT1,
                Some(false) => PLAYER_RIGHT2,
            }
        } else if kind == ENEMY_BARRIER {
            -1
        } else {
            kind.abs()
        }
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        let kind = eng.entities[idx].kind;
        if kind == ENEMY || kind == SAW {
            eng.step_data.done = true;
        }
    }

    fn will_reflect(&self, src: i32, target: i32) -> bool {
        src == ENEMY && (is_wall(target) || target == ENEMY_BARRIER)
    }

    fn handle_grid_collision(&mut self, eng: &mut Engine, idx: usize, kind: i32, _x: i32, _y: i32) {
        if eng.entities[idx].kind != PLAYER {
            return;
        }
        if kind == GOAL {
            eng.step_data.reward += GOAL_REWARD;
            eng.step_data.done = true;
            eng.step_data.level_complete = true;
        } else if is_lava(kind) {
            eng.step_data.done = true;
        }
    }

    fn update_agent_velocity(&mut self, eng: &mut Engine) {
        let mixrate_x = if self.has_support {
            eng.mixrate
        } else {
            eng.mixrate * self.air_control
        };
        let (avx, avy, maxspeed) = (eng.action_vx, eng.action_vy, eng.maxspeed);
        let (has_support, max_jump, gravity) = (self.has_support, self.max_jump, self.gravity);
        let a = eng.agent();
        a.vx = (1.0 - mixrate_x) * a.vx + mixrate_x * maxspeed * avx;
        if a.vx.abs() < mixrate_x * maxspeed {
            a.vx = 0.0;
        }
        if avy > 0.0 {
            a.vy = max_jump;
        } else if has_support {
            a.vy = (f64::from(a.vy) + 0.2 * f64::from(avy)) as f32;
        }
        if !(has_support && avy > 0.0) {
            a.vy -= gravity;
            a.vy = clip_abs(a.vy, max_jump);
        }
    }

    fn is_blocked_ents(
        &mut self,
        eng: &Engine,
        src: usize,
        target: usize,
        is_horizontal: bool,
    ) -> bool {
        let t = &eng.entities[target];
        if t.kind == CRATE && !is_horizontal {
            // the C++ tests the agent here whoever the mover is
            let a = &eng.entities[AGENT];
            if a.vy >= 0.0 || eng.action_vy < 0.0 || self.last_agent_y < t.y + t.ry + a.ry {
                return false;
            }
            self.is_on_crate = true;
            return true;
        }
        self.is_blocked(eng, src, t.kind, is_horizontal)
    }

    fn is_blocked(&mut self, eng: &Engine, src: usize, target: i32, _is_horizontal: bool) -> bool {
        target == WALL_OBJ
            || target == eng.out_of_bounds_object
            || (eng.entities[src].kind == PLAYER && is_wall(target))
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        self.gravity = 0.2;
        self.max_jump = 1.5;
        self.air_control = 0.15;
        eng.maxspeed = 0.5;
        self.has_support = false;
        self.facing_right = true;

        match eng.distribution_mode {
            DistributionMode::Easy => {
                eng.entities[AGENT].image_theme = 0;
                self.wall_theme = 0;
                eng.background_index = 0;
            }
            DistributionMode::Hard => {
                eng.choose_random_theme(&*self, AGENT);
                self.wall_theme = eng.rand_gen.randn(NUM_GROUND_THEMES);
            }
        }

        let agent = eng.agent();
        agent.rx = 0.5;
        agent.ry = 0.5787;
        agent.x = 1.0 + agent.rx;
        agent.y = 1.0 + agent.ry;
        self.last_agent_y = agent.y;
        self.is_on_crate = false;

        Self::init_floor_and_walls(eng);
        self.generate_coin_to_the_right(eng);
    }

    fn set_action_xy(&mut self, eng: &mut Engine, move_action: i32) {
        eng.action_vx = (move_action / 3 - 1) as f32;
        eng.action_vy = (move_action % 3 - 1) as f32;
        if eng.action_vx > 0.0 {
            self.facing_right = true;
        }
        if eng.action_vx < 0.0 {
            self.facing_right = false;
        }
        let (below_1, below_2) = eng.cells_below_agent();
        self.has_support =
            (self.is_on_crate || self.can_support(eng, below_1) || self.can_support(eng, below_2))
                && eng.entities[AGENT].vy == 0.0;
        self.is_on_crate = false;
        if eng.action_vy == 1.0 && !self.has_support {
            eng.action_vy = 0.0;
        }
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);

        eng.face_agent_along_action(false);

        let cur_time = eng.cur_time;
        for i in (0..eng.entities.len()).rev() {
            let (kind, x, y, ry, vx) = {
                let e = &eng.entities[i];
                (e.kind, e.x, e.y, e.ry, e.vx)
            };
            if kind == ENEMY {
                let ty = (f64::from(y) - f64::from(ry) * 0.5) as f32;
                eng.entities.push(super::engine::Entity::new(
                    x, ty, 0.0, 0.01, 0.3, 0.2, TRAIL,
                ));
                let trail = eng.entities.last_mut().expect("just pushed");
                trail.expire_time = 8;
                trail.alpha = 0.5;
                let e = &mut eng.entities[i];
                e.image_type = if cur_time / 5 % 2 == 0 {
                    ENEMY1
                } else {
                    ENEMY2
                };
                e.is_reflected = vx > 0.0;
            } else if kind == SAW {
                eng.entities[i].image_type = if cur_time % 2 == 0 { SAW } else { SAW2 };
            }
        }

        self.last_agent_y = eng.entities[AGENT].y;
    }
}
