//! Leaper (`games/leaper.cpp`): a Frogger-like game; hop across lanes of cars, then across
//! water on floating logs, to the finish line.

use super::DistributionMode;
use super::draw;
use super::engine::{AGENT, Asset, Engine, Entity, GameLogic, PLAYER, TOPDOWN_BACKGROUNDS};
use super::painter::RectF;

/// Entity type of a log.
pub const LOG: i32 = 1;
/// Grid id of a road lane.
pub const ROAD: i32 = 2;
/// Grid id of a water lane.
pub const WATER: i32 = 3;
/// Entity type of a car.
pub const CAR: i32 = 4;
/// Entity type of the finish line.
pub const FINISH_LINE: i32 = 5;
const MONSTER_RADIUS: f32 = 0.25;
const LOG_RADIUS: f32 = 0.45;
const GOAL_REWARD: f32 = 10.0;
const NSTEP: i32 = 5;
const FROG_ANIMATION_FRAMES: i32 = NSTEP;
const PI: f32 = std::f32::consts::PI;

/// `2 / (NSTEP - 1.0)` rounded to float.
fn max_speed() -> f32 {
    (2.0 / (f64::from(NSTEP) - 1.0)) as f32
}

/// `MAX_SPEED / NSTEP` in float.
fn vel_decay() -> f32 {
    max_speed() / NSTEP as f32
}

/// Leaper's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct Leaper {
    bottom_road_y: i32,
    road_lane_speeds: Vec<f32>,
    bottom_water_y: i32,
    water_lane_speeds: Vec<f32>,
    goal_y: i32,
}

impl Leaper {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.maxspeed = max_speed();
        eng.timeout = 500;
    }

    /// Side of the square world of a distribution mode.
    pub fn world_dim(mode: DistributionMode) -> i32 {
        match mode {
            DistributionMode::Easy => 9,
            DistributionMode::Hard => 15,
        }
    }

    fn rand_sign(eng: &mut Engine) -> f32 {
        if eng.rand_gen.rand01() < 0.5 {
            1.0
        } else {
            -1.0
        }
    }

    fn choose_extra_space(eng: &mut Engine) -> i32 {
        match eng.distribution_mode {
            DistributionMode::Easy => 0,
            DistributionMode::Hard => eng.rand_gen.randn(2),
        }
    }

    /// New cars and logs entering their lanes at random (a collision-free spot only).
    fn spawn_entities(&self, eng: &mut Engine) {
        let w = eng.main_width as f32;
        for (lane, &speed) in self.road_lane_speeds.iter().enumerate() {
            let spawn_prob = (f64::from(speed.abs()) / 6.0) as f32;
            if eng.rand_gen.rand01() < spawn_prob {
                let x = if speed > 0.0 {
                    -MONSTER_RADIUS
                } else {
                    w + MONSTER_RADIUS
                };
                let y = (f64::from(self.bottom_road_y + lane as i32) + 0.5) as f32;
                let mut m =
                    Entity::new(x, y, speed, 0.0, 2.0 * MONSTER_RADIUS, MONSTER_RADIUS, CAR);
                eng.choose_random_theme_of(self, &mut m);
                if speed < 0.0 {
                    m.rotation = PI;
                }
                if !eng.has_any_collision_of(&m, 0.0) {
                    eng.entities.push(m);
                }
            }
        }
        for (lane, &speed) in self.water_lane_speeds.iter().enumerate() {
            let spawn_prob = (f64::from(speed.abs()) / 2.0) as f32;
            if eng.rand_gen.rand01() < spawn_prob {
                let x = if speed > 0.0 {
                    -LOG_RADIUS
                } else {
                    w + LOG_RADIUS
                };
                let y = (f64::from(self.bottom_water_y + lane as i32) + 0.5) as f32;
                let m = Entity::new(x, y, speed, 0.0, LOG_RADIUS, LOG_RADIUS, LOG);
                if !eng.has_any_collision_of(&m, 0.0) {
                    eng.entities.push(m);
                }
            }
        }
    }
}

/// Shrinks a speed towards zero by one decay step, keeping its sign.
fn decay_vel(vel: &mut f32) {
    let vel_sign = if *vel > 0.0 {
        1.0
    } else if *vel == 0.0 {
        0.0
    } else {
        -1.0
    };
    let mut v = vel.abs() - vel_decay();
    if v < 0.0 {
        v = 0.0;
    }
    *vel = v * vel_sign;
}

impl GameLogic for Leaper {
    fn backgrounds(&self) -> &'static [&'static str] {
        TOPDOWN_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            ROAD => &[("misc_assets/roadTile6b.png", 64, 48)],
            WATER => &[("misc_assets/terrainTile6.png", 64, 64)],
            CAR => &[
                ("misc_assets/car_yellow_5.png", 121, 70),
                ("misc_assets/car_black_1.png", 131, 71),
                ("misc_assets/car_blue_2.png", 116, 71),
                ("misc_assets/car_green_3.png", 131, 70),
                ("misc_assets/car_red_4.png", 131, 70),
            ],
            LOG => &[("misc_assets/elementWood044.png", 70, 70)],
            PLAYER => &[
                ("misc_assets/frog1.png", 91, 144),
                ("misc_assets/frog2.png", 93, 144),
                ("misc_assets/frog4.png", 93, 144),
                ("misc_assets/frog6.png", 94, 144),
                ("misc_assets/frog7.png", 93, 144),
            ],
            FINISH_LINE => &[("misc_assets/finish2.png", 16, 16)],
            _ => &[],
        }
    }

    /// `LeaperGame::get_tile_aspect_ratio`: the finish line is tiled with square flags.
    fn tile_aspect_ratio(&self, e: &Entity) -> f32 {
        if e.kind == FINISH_LINE { 1.0 } else { 0.0 }
    }

    /// `LeaperGame::get_adjusted_image_rect`: the frog's sprite is taller than its box.
    fn adjusted_image_rect(&self, _eng: &Engine, kind: i32, rect: RectF) -> RectF {
        if kind == PLAYER {
            // the C++ literals are doubles
            draw::adjust_rect(rect, RectF::new(0.0, -0.275, 1.0, 1.55))
        } else {
            rect
        }
    }

    fn should_preserve_type_themes(&self, kind: i32) -> bool {
        kind == PLAYER
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        match eng.entities[idx].kind {
            CAR => eng.step_data.done = true,
            FINISH_LINE if eng.entities[AGENT].vx == 0.0 && eng.entities[AGENT].vy == 0.0 => {
                eng.step_data.reward += GOAL_REWARD;
                eng.step_data.done = true;
                eng.step_data.level_complete = true;
            }
            _ => {}
        }
    }

    fn choose_world_dim(&mut self, eng: &mut Engine) {
        let dim = Self::world_dim(eng.distribution_mode);
        eng.main_width = dim;
        eng.main_height = dim;
    }

    fn update_agent_velocity(&mut self, eng: &mut Engine) {
        let (avx, avy, maxspeed) = (eng.action_vx, eng.action_vy, eng.maxspeed);
        let a = eng.agent();
        if a.vx == 0.0 && a.vy == 0.0 {
            if avx != 0.0 {
                a.vx = maxspeed * avx;
                a.image_theme = 1;
                a.rotation = if a.vx > 0.0 { 1.0 } else { -1.0 } * PI / 2.0;
            } else if avy != 0.0 {
                a.vy = maxspeed * avy;
                a.image_theme = 1;
                a.rotation = if a.vy > 0.0 { 0.0 } else { PI };
            }
        }
        decay_vel(&mut a.vx);
        decay_vel(&mut a.vy);
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        eng.center_agent = false;
        let agent = eng.agent();
        agent.y = agent.ry;

        let (min_car_speed, max_car_speed, min_log_speed, max_log_speed) =
            match eng.distribution_mode {
                DistributionMode::Easy => (0.03f32, 0.12f32, 0.025f32, 0.075f32),
                DistributionMode::Hard => (0.05, 0.2, 0.05, 0.1),
            };
        let w = eng.main_width;

        self.bottom_road_y = Self::choose_extra_space(eng) + 1;
        let max_diff = match eng.distribution_mode {
            DistributionMode::Easy => 3,
            DistributionMode::Hard => 4,
        };
        let difficulty = eng.rand_gen.randn(max_diff + 1);
        let extra_lane_option = match eng.distribution_mode {
            DistributionMode::Easy => 0,
            DistributionMode::Hard => eng.rand_gen.randn(4),
        };

        let num_road_lanes = difficulty + i32::from(extra_lane_option == 2);
        self.road_lane_speeds.clear();
        for lane in 0..num_road_lanes {
            let sign = Self::rand_sign(eng);
            let speed = sign * eng.rand_gen.randrange(min_car_speed, max_car_speed);
            self.road_lane_speeds.push(speed);
            eng.fill_elem(0, self.bottom_road_y + lane, w, 1, ROAD);
        }

        self.bottom_water_y =
            self.bottom_road_y + num_road_lanes + Self::choose_extra_space(eng) + 1;
        self.water_lane_speeds.clear();
        let num_water_lanes = difficulty + i32::from(extra_lane_option == 3);
        let mut curr_sign = Self::rand_sign(eng) as i32;
        for lane in 0..num_water_lanes {
            let speed = curr_sign as f32 * eng.rand_gen.randrange(min_log_speed, max_log_speed);
            self.water_lane_speeds.push(speed);
            curr_sign = -curr_sign;
            eng.fill_elem(0, self.bottom_water_y + lane, w, 1, WATER);
        }

        self.goal_y = self.bottom_water_y + num_water_lanes + 1;

        // let traffic fill the lanes before the episode starts
        let warmup = w as f32 / min_car_speed.min(min_log_speed);
        let mut i = 0;
        while (i as f32) < warmup {
            self.spawn_entities(eng);
            eng.step_entities(self);
            i += 1;
        }

        let half_w = (f64::from(w) / 2.0) as f32;
        let goal_y = (f64::from(self.goal_y) - 0.5) as f32;
        eng.entities.push(Entity::new(
            half_w,
            goal_y,
            0.0,
            0.0,
            half_w,
            0.5,
            FINISH_LINE,
        ));
    }

    fn game_step(&mut self, eng: &mut Engine) {
        let agent = eng.agent();
        if agent.image_theme >= 1 {
            agent.image_theme = (agent.image_theme + 1) % FROG_ANIMATION_FRAMES;
        }

        eng.basic_game_step(self);
        self.spawn_entities(eng);

        let mut standing_on_log = false;
        let mut log_vx = 0.0f32;
        let margin = -eng.entities[AGENT].rx;
        for i in 0..eng.entities.len() {
            if eng.entities[i].kind == LOG && eng.has_collision(AGENT, i, margin) {
                standing_on_log = true;
                log_vx = eng.entities[i].vx;
            }
        }

        let a = &eng.entities[AGENT];
        if eng.get_obj(a.x as i32, a.y as i32) == WATER
            && !standing_on_log
            && a.vx == 0.0
            && a.vy == 0.0
        {
            eng.step_data.done = true;
        }
        if standing_on_log {
            eng.agent().x += log_vx;
        }
        if eng.is_out_of_bounds(&eng.entities[AGENT]) {
            eng.step_data.done = true;
        }
    }
}
