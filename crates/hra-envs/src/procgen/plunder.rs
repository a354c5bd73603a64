//! Plunder (`games/plunder.cpp`): a ship at the bottom fires cannonballs at the ships sailing
//! across the lanes above, hitting those of the legend's colour before its ammunition runs out.

use super::DistributionMode;
use super::draw::{self, Frame};
use super::engine::{
    AGENT, Asset, EXPLOSION, Engine, Entity, GameLogic, WATER_SURFACE_BACKGROUNDS,
};

/// Entity type of a cannonball.
pub const PLAYER_BULLET: i32 = 1;
/// Entity type of the legend ship that shows which ships are targets.
pub const TARGET_LEGEND: i32 = 2;
/// Entity type of the legend's backdrop.
pub const TARGET_BACKGROUND: i32 = 3;
/// Entity type of a wooden panel that stops cannonballs (hard mode).
pub const PANEL: i32 = 6;
/// Entity type of a sailing ship (also the image type of the agent and the legend).
pub const SHIP: i32 = 7;

const COMPLETION_BONUS: f32 = 10.0;
const POSITIVE_REWARD: f32 = 1.0;
const TARGET_QUOTA: i32 = 20;
const SPAWN_PROB: f32 = 0.06;
const NUM_LANES: i32 = 5;
const NUM_TOTAL_SHIP_TYPES: i32 = 6;
/// Ship colours in play per level: the first half of them are targets.
const NUM_CURRENT_SHIP_TYPES: i32 = 2;
const PANEL_WIDTH: f32 = 1.2;
const PANEL_RY: f32 = 0.5;
const KEY_SCALE: f32 = 1.5;
const LEGEND_R: f32 = 2.0;
const BULLET_R: f32 = 0.25;
const BULLET_LIFETIME: i32 = 50;
/// Steps between two shots.
const FIRE_INTERVAL: i32 = 3;
/// Ammunition ("juice"): the level is lost when it runs out.
const JUICE_PER_STEP: f32 = 0.0015;
const JUICE_PER_SHOT: f32 = 0.02;
const JUICE_PER_HIT: f32 = 0.1;
const PI: f32 = std::f32::consts::PI;

/// Plunder's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct Plunder {
    last_fire_time: i32,
    lane_directions: Vec<bool>,
    target_bools: Vec<bool>,
    image_permutation: Vec<i32>,
    lane_vels: Vec<f32>,
    targets_hit: i32,
    juice_left: f32,
    r_scale: f32,
    min_agent_x: f32,
}

impl Plunder {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.timeout = 4000;
        eng.main_width = 20;
        eng.main_height = 20;
        eng.mixrate = 0.5;
        eng.maxspeed = 0.85;
        eng.has_useful_vel_info = false;
    }

    /// A new ship entering a random lane, unless it would overlap another entity.
    fn spawn_ship(&self, eng: &mut Engine) {
        let ent_r = self.r_scale;
        let lane = eng.rand_gen.randn(NUM_LANES);
        let half_h = eng.main_height / 2;
        // `(lane * .11 + .4) * (main_height / 2 - ent_r) + main_height / 2` is a double
        // expression around the float `main_height / 2 - ent_r`
        let ent_y = ((f64::from(lane) * 0.11 + 0.4) * f64::from(half_h as f32 - ent_r)
            + f64::from(half_h)) as f32;
        let moves_right = self.lane_directions[lane as usize];
        let ent_vx = self.lane_vels[lane as usize] * if moves_right { 1.0 } else { -1.0 };
        let mut ship = Entity::new(0.0, ent_y, ent_vx, 0.0, ent_r, ent_r, SHIP);
        ship.image_type = SHIP;
        let theme = eng.rand_gen.randn(NUM_CURRENT_SHIP_TYPES);
        ship.image_theme = self.image_permutation[theme as usize];
        eng.match_aspect_ratio_of(self, &mut ship, true);
        ship.x = if moves_right {
            -ent_r
        } else {
            eng.main_width as f32 + ent_r
        };
        ship.is_reflected = !moves_right;
        if !eng.has_any_collision_of(&ship, 0.0) {
            eng.entities.push(ship);
        }
    }
}

impl GameLogic for Plunder {
    fn backgrounds(&self) -> &'static [&'static str] {
        WATER_SURFACE_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            SHIP => &[
                ("misc_assets/ship_1.png", 113, 66),
                ("misc_assets/ship_2.png", 113, 66),
                ("misc_assets/ship_3.png", 113, 66),
                ("misc_assets/ship_4.png", 113, 66),
                ("misc_assets/ship_5.png", 113, 66),
                ("misc_assets/ship_6.png", 113, 66),
            ],
            PLAYER_BULLET => &[("misc_assets/cannonBall.png", 10, 10)],
            PANEL => &[("misc_assets/panel_wood.png", 128, 128)],
            TARGET_BACKGROUND => &[("misc_assets/target_red2.png", 128, 128)],
            _ => &[],
        }
    }

    fn should_preserve_type_themes(&self, kind: i32) -> bool {
        kind == SHIP
    }

    /// `PlunderGame::game_draw`: the base drawing, then two bars along the top: the ammunition
    /// left (green) and the share of the target quota hit (pink).
    fn game_draw(&self, eng: &Engine, f: &mut Frame) {
        draw::basic_game_draw(self, eng, f);
        let juice_color = [66, 245, 135];
        let progress_color = [245, 66, 144];
        let mw = eng.main_width as f32;
        let juice = f.abs_rect(0.25, 0.25, mw * self.juice_left, 0.5);
        f.p.fill_rect(juice, juice_color, 255);
        // `main_width * (targets_hit * 1.0 / target_quota)`: double, passed as a float
        let progress_w = (f64::from(eng.main_width)
            * (f64::from(self.targets_hit) / f64::from(TARGET_QUOTA)))
            as f32;
        let progress = f.abs_rect(0.25, 0.75, progress_w, 0.5);
        f.p.fill_rect(progress, progress_color, 255);
    }

    fn handle_collision(&mut self, eng: &mut Engine, src: usize, target: usize) {
        if eng.entities[src].kind != PLAYER_BULLET {
            return;
        }
        match eng.entities[target].kind {
            SHIP => {
                eng.entities[target].will_erase = true;
                eng.entities[src].will_erase = true;
                if self.target_bools[eng.entities[target].image_theme as usize] {
                    self.targets_hit += 1;
                    eng.step_data.reward += POSITIVE_REWARD;
                    self.juice_left += JUICE_PER_HIT;
                } else {
                    self.juice_left -= JUICE_PER_HIT;
                }
            }
            PANEL => eng.entities[src].will_erase = true,
            _ => {}
        }
        let t = &eng.entities[target];
        if t.will_erase {
            // `.5 * target->rx` is a double product, exact in f32
            let (x, y, vx, vy, r) = (t.x, t.y, t.vx / 2.0, t.vy / 2.0, 0.5 * t.rx);
            eng.add_entity(x, y, vx, vy, r, EXPLOSION);
        }
    }

    fn set_action_xy(&mut self, eng: &mut Engine, move_action: i32) {
        eng.action_vx = (move_action / 3 - 1) as f32;
        eng.action_vy = 0.0;
        eng.action_vrot = 0.0;
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        eng.agent().image_type = SHIP;
        self.juice_left = 1.0;
        self.targets_hit = 0;
        self.r_scale = match eng.distribution_mode {
            DistributionMode::Easy => 1.5,
            DistributionMode::Hard => 1.0,
        };

        let image_idxs: Vec<i32> = (0..NUM_TOTAL_SHIP_TYPES).collect();
        self.image_permutation = eng.rand_gen.choose_n(&image_idxs, NUM_TOTAL_SHIP_TYPES);
        self.target_bools = vec![false; NUM_TOTAL_SHIP_TYPES as usize];
        for i in 0..NUM_CURRENT_SHIP_TYPES / 2 {
            self.target_bools[self.image_permutation[i as usize] as usize] = true;
        }
        self.lane_directions.clear();
        self.lane_vels.clear();
        for _ in 0..NUM_LANES {
            self.lane_directions.push(eng.rand_gen.rand01() < 0.5);
            // `.15 + .1 * rand01()` is a double expression stored as float
            let vel = 0.15 + 0.1 * f64::from(eng.rand_gen.rand01());
            self.lane_vels.push(vel as f32);
        }

        let num_panels = match eng.distribution_mode {
            DistributionMode::Easy => 0,
            DistributionMode::Hard => eng.rand_gen.randn(4),
        };
        let (w, h) = (eng.main_width as f32, eng.main_height as f32);
        for _ in 0..num_panels {
            // `.25 * main_height` is a double product, exact in f32
            eng.spawn_entity_rxy(
                PANEL_WIDTH,
                PANEL_RY,
                PANEL,
                0.0,
                0.25 * h,
                w,
                0.25 * h,
                true,
            );
        }

        eng.add_entity(LEGEND_R, LEGEND_R, 0.0, 0.0, LEGEND_R, TARGET_BACKGROUND);
        let legend_r = self.r_scale * KEY_SCALE;
        let legend = eng.add_entity(LEGEND_R, LEGEND_R, 0.0, 0.0, legend_r, TARGET_LEGEND);
        eng.entities[legend].image_theme = self.image_permutation[0];
        eng.entities[legend].image_type = SHIP;
        eng.match_aspect_ratio(&*self, legend, true);
        eng.entities[legend].rotation = PI / 2.0;

        self.last_fire_time = 0;
        eng.center_agent = false;

        let r_scale = self.r_scale;
        let half = NUM_CURRENT_SHIP_TYPES / 2;
        let theme = self.image_permutation[(eng.rand_gen.randn(half) + half) as usize];
        let agent = eng.agent();
        agent.rx = r_scale;
        agent.rotation = -PI / 2.0;
        agent.image_theme = theme;
        eng.match_aspect_ratio(&*self, AGENT, true);
        eng.reposition_agent();
        let agent = eng.agent();
        agent.y = 1.0 + agent.ry;
        self.min_agent_x = 2.0 * LEGEND_R + agent.rx;
        if agent.x < self.min_agent_x {
            agent.x = self.min_agent_x;
        }
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);
        self.juice_left -= JUICE_PER_STEP;

        if eng.rand_gen.rand01() < SPAWN_PROB {
            self.spawn_ship(eng);
        }

        if eng.special_action == 1 && eng.cur_time - self.last_fire_time >= FIRE_INTERVAL {
            let (x, y) = (eng.entities[AGENT].x, eng.entities[AGENT].y);
            let bullet = eng.add_entity(x, y, 0.0, 1.0, BULLET_R, PLAYER_BULLET);
            let b = &mut eng.entities[bullet];
            b.collides_with_entities = true;
            b.expire_time = BULLET_LIFETIME;
            self.last_fire_time = eng.cur_time;
            self.juice_left -= JUICE_PER_SHOT;
        }

        if self.juice_left <= 0.0 {
            eng.step_data.done = true;
        } else if self.juice_left >= 1.0 {
            self.juice_left = 1.0;
        }

        if self.targets_hit >= TARGET_QUOTA {
            eng.step_data.done = true;
            eng.step_data.reward += COMPLETION_BONUS;
            eng.step_data.level_complete = true;
        }

        // the agent keeps clear of the legend
        let min_agent_x = self.min_agent_x;
        let agent = eng.agent();
        if agent.x < min_agent_x {
            agent.x = min_agent_x;
        }
    }
}
