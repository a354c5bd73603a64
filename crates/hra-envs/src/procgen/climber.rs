//! Climber (`games/climber.cpp`): a vertical platformer; jump up a tower of platforms and collect
//! every coin while dodging patrolling enemies.

use super::DistributionMode;
use super::engine::{AGENT, Asset, Engine, GameLogic, PLATFORM_BACKGROUNDS, PLAYER, WALL_OBJ};

/// Entity type of a coin.
pub const COIN: i32 = 1;
/// Entity type of a patrolling enemy.
pub const ENEMY: i32 = 5;
/// First enemy sprite.
pub const ENEMY1: i32 = 6;
/// Second enemy sprite.
pub const ENEMY2: i32 = 7;
/// Sprite of the jumping agent.
pub const PLAYER_JUMP: i32 = 9;
/// First walking-agent sprite.
pub const PLAYER_RIGHT1: i32 = 12;
/// Second walking-agent sprite.
pub const PLAYER_RIGHT2: i32 = 13;
/// Grid id of a wall (the tower's sides and the world's edge).
pub const WALL_MID: i32 = 15;
/// Grid id of a platform (and the floor).
pub const WALL_TOP: i32 = 16;
/// Invisible grid id that turns enemies around (climber never places it).
pub const ENEMY_BARRIER: i32 = 19;

const COIN_REWARD: f32 = 1.0;
const COMPLETION_BONUS: f32 = 10.0;
/// How far (world units) an enemy walks either side of where it spawned.
const PATROL_RANGE: f32 = 4.0;
const NUM_WALL_THEMES: i32 = 4;
/// Platforms are not started within this many cells of the side walls' outer edge.
const MARGIN_X: i32 = 3;
/// The smallest rise from one platform to the next.
const MIN_DELTA_Y: i32 = 3;
/// Probability that a platform gets an enemy, easy and hard.
const ENEMY_PROB_EASY: f32 = 0.2;
const ENEMY_PROB_HARD: f32 = 0.5;

const PLAYER_STAND: [Asset; 4] = [
    ("platformer/playerBlue_stand.png", 45, 54),
    ("platformer/playerGreen_stand.png", 38, 50),
    ("platformer/playerGrey_stand.png", 36, 45),
    ("platformer/playerRed_stand.png", 39, 48),
];
const PLAYER_JUMPS: [Asset; 4] = [
    ("platformer/playerBlue_walk4.png", 49, 45),
    ("platformer/playerGreen_walk4.png", 48, 43),
    ("platformer/playerGrey_walk4.png", 48, 36),
    ("platformer/playerRed_walk4.png", 49, 42),
];
const PLAYER_WALK1: [Asset; 4] = [
    ("platformer/playerBlue_walk1.png", 45, 54),
    ("platformer/playerGreen_walk1.png", 38, 50),
    ("platformer/playerGrey_walk1.png", 36, 45),
    ("platformer/playerRed_walk1.png", 39, 48),
];
const PLAYER_WALK2: [Asset; 4] = [
    ("platformer/playerBlue_walk2.png", 45, 54),
    ("platformer/playerGreen_walk2.png", 38, 48),
    ("platformer/playerGrey_walk2.png", 37, 43),
    ("platformer/playerRed_walk2.png", 39, 45),
];
const WALL_TOPS: [Asset; 4] = [
    ("platformer/tileBlue_05.png", 64, 64),
    ("platformer/tileGreen_05.png", 64, 64),
    ("platformer/tileYellow_06.png", 64, 64),
    ("platformer/tileBrown_06.png", 64, 53),
];
const WALL_MIDS: [Asset; 4] = [
    ("platformer/tileBlue_08.png", 64, 64),
    ("platformer/tileGreen_08.png", 64, 64),
    ("platformer/tileYellow_09.png", 64, 64),
    ("platformer/tileBrown_09.png", 64, 64),
];

fn is_wall(kind: i32) -> bool {
    kind == WALL_MID || kind == WALL_TOP
}

/// Climber's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct Climber {
    has_support: bool,
    facing_right: bool,
    coin_quota: i32,
    coins_collected: i32,
    /// Theme of the wall tiles.
    pub wall_theme: i32,
    gravity: f32,
    air_control: f32,
    max_jump: f32,
}

impl Climber {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.out_of_bounds_object = WALL_MID;
    }

    fn init_floor_and_walls(eng: &mut Engine) {
        let (w, h) = (eng.main_width, eng.main_height);
        eng.fill_elem(0, 0, w, 1, WALL_TOP);
        eng.fill_elem(0, 0, 1, h, WALL_MID);
        eng.fill_elem(w - 1, 0, 1, h, WALL_MID);
        eng.fill_elem(0, h - 1, w, 1, WALL_MID);
    }

    /// `choose_delta_y`: the rise to the next platform, `3..=max_jump² / (2 gravity)`.
    fn choose_delta_y(&self, eng: &mut Engine) -> i32 {
        let max_dy = (self.max_jump * self.max_jump / (2.0 * self.gravity)) as i32;
        eng.rand_gen.randn(max_dy - MIN_DELTA_Y + 1) + MIN_DELTA_Y
    }

    /// `(v + .5)` of the C++, a double sum stored as float.
    fn cell_centre(v: i32) -> f32 {
        (f64::from(v) + 0.5) as f32
    }

    fn generate_platforms(&mut self, eng: &mut Engine) {
        let difficulty = eng.rand_gen.randn(3);
        let min_platforms = difficulty * difficulty + 1;
        let max_platforms = (difficulty + 1) * (difficulty + 1) + 1;
        let num_platforms = eng.rand_gen.randn(max_platforms - min_platforms + 1) + min_platforms;

        self.coin_quota = 0;
        self.coins_collected = 0;

        let w = eng.main_width;
        let mut curr_x = eng.rand_gen.randn(w - 4) + 2;
        let mut curr_y = 0;
        let enemy_prob = match eng.distribution_mode {
            DistributionMode::Easy => ENEMY_PROB_EASY,
            DistributionMode::Hard => ENEMY_PROB_HARD,
        };

        for i in 0..num_platforms {
            let delta_y = self.choose_delta_y(eng);

            // only spawn enemies that won't be trapped in tight spaces
            let can_spawn_enemy = curr_x >= MARGIN_X && curr_x <= w - MARGIN_X;
            if can_spawn_enemy && eng.rand_gen.rand01() < enemy_prob {
                // The C++ draws both inside the argument list of `add_entity`; the compiler of
                // the released package evaluates the arguments right to left (velocity first),
                // as the traces confirm.
                let vx = (0.15 * f64::from(eng.rand_gen.randn(2) * 2 - 1)) as f32;
                let y = (f64::from(curr_y + eng.rand_gen.randn(2) + 2) + 0.5) as f32;
                let e = eng.add_entity(Self::cell_centre(curr_x), y, vx, 0.0, 0.5, ENEMY);
                let ent = &mut eng.entities[e];
                ent.image_type = ENEMY1;
                ent.smart_step = true;
                ent.climber_spawn_x = Self::cell_centre(curr_x);
                eng.match_aspect_ratio(&*self, e, true);
            }

            curr_y += delta_y;
            let plat_len = 2 + eng.rand_gen.randn(10);
            let mut vx = eng.rand_gen.randn(2) * 2 - 1;
            if curr_x < MARGIN_X {
                vx = 1;
            }
            if curr_x > w - MARGIN_X {
                vx = -1;
            }

            let mut candidates = Vec::new();
            for j in 0..plat_len {
                let nx = curr_x + (j + 1) * vx;
                if nx <= 0 || nx >= w - 1 {
                    break;
                }
                candidates.push(nx);
                eng.set_obj(nx, curr_y, WALL_TOP);
            }

            if eng.rand_gen.rand01() < 0.5 || i == num_platforms - 1 {
                let coin_x = eng.rand_gen.choose_one(&candidates);
                eng.add_entity(
                    Self::cell_centre(coin_x),
                    (f64::from(curr_y) + 1.5) as f32,
                    0.0,
                    0.0,
                    0.3,
                    COIN,
                );
                self.coin_quota += 1;
            }

            curr_x = eng.rand_gen.choose_one(&candidates);
        }
    }

    fn can_support(&self, eng: &Engine, obj: i32) -> bool {
        is_wall(obj) || obj == eng.out_of_bounds_object
    }
}

impl GameLogic for Climber {
    fn backgrounds(&self) -> &'static [&'static str] {
        PLATFORM_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            PLAYER => &PLAYER_STAND,
            PLAYER_JUMP => &PLAYER_JUMPS,
            PLAYER_RIGHT1 => &PLAYER_WALK1,
            PLAYER_RIGHT2 => &PLAYER_WALK2,
            WALL_TOP => &WALL_TOPS,
            WALL_MID => &WALL_MIDS,
            ENEMY1 => &[("platformer/enemySwimming_1.png", 44, 32)],
            ENEMY2 => &[("platformer/enemySwimming_2.png", 44, 32)],
            COIN => &[("platformer/yellowCrystal.png", 32, 30)],
            _ => &[],
        }
    }

    fn choose_world_dim(&mut self, eng: &mut Engine) {
        eng.main_width = match eng.distribution_mode {
            DistributionMode::Easy => 16,
            DistributionMode::Hard => 20,
        };
        eng.main_height = 64;
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        match eng.entities[idx].kind {
            ENEMY => eng.step_data.done = true,
            COIN => {
                eng.step_data.reward += COIN_REWARD;
                self.coins_collected += 1;
                eng.entities[idx].will_erase = true;
            }
            _ => {}
        }
    }

    /// `Climber::theme_for_grid_obj`: walls in the level's wall theme.
    fn theme_for_grid_obj(&self, _eng: &Engine, kind: i32) -> i32 {
        if is_wall(kind) { self.wall_theme } else { 0 }
    }

    /// `Climber::image_for_type`: the agent jumping (no support), standing (still on support)
    /// or walking (two sprites alternating every 5 steps); enemy barriers invisible.
    fn image_for_type(&self, eng: &Engine, kind: i32) -> i32 {
        if kind == PLAYER {
            if !self.has_support {
                return PLAYER_JUMP;
            }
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

    fn will_reflect(&self, src: i32, target: i32) -> bool {
        src == ENEMY && (is_wall(target) || target == ENEMY_BARRIER)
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
        if avy > 0.0 {
            a.vy = max_jump;
        }
        if !has_support && a.vy > -2.0 {
            a.vy -= gravity;
        }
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

        let agent = eng.agent();
        agent.rx = 0.5;
        agent.ry = 0.5;
        agent.x = 1.0 + agent.rx;
        agent.y = 1.0 + agent.ry;
        eng.choose_random_theme(&*self, AGENT);
        self.wall_theme = eng.rand_gen.randn(NUM_WALL_THEMES);

        Self::init_floor_and_walls(eng);
        self.generate_platforms(eng);
    }

    /// The view is the tower's width across, centred on the tower and a little above the agent.
    fn choose_center(&self, eng: &Engine) -> (f32, f32, f32) {
        let a = &eng.entities[AGENT];
        let half_width = f64::from(eng.main_width) / 2.0;
        let cy = f64::from(a.y) + half_width - 5.0 * f64::from(a.ry);
        (half_width as f32, cy as f32, eng.main_width as f32)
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
        if !(self.has_support && eng.action_vy == 1.0) {
            eng.action_vy = 0.0;
        }
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);

        eng.face_agent_along_action(false);

        let cur_time = eng.cur_time;
        for e in eng.entities.iter_mut().rev() {
            if e.kind != ENEMY {
                continue;
            }
            if e.x > e.climber_spawn_x + PATROL_RANGE {
                e.vx = -e.vx.abs();
            } else if e.x < e.climber_spawn_x - PATROL_RANGE {
                e.vx = e.vx.abs();
            }
            e.image_type = if cur_time / 5 % 2 == 0 {
                ENEMY1
            } else {
                ENEMY2
            };
            e.is_reflected = e.vx < 0.0;
        }

        if self.coin_quota == self.coins_collected {
            eng.step_data.done = true;
            eng.step_data.reward += COMPLETION_BONUS;
            eng.step_data.level_complete = true;
        }
    }
}
