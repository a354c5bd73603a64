//! BossFight (`games/bossfight.cpp`): shoot down a boss ship through its rounds while dodging
//! its bullet patterns; its shield reflects shots while it is up.

use super::DistributionMode;
use super::engine::{
    AGENT, Asset, EXPLOSION, Engine, Entity, GameLogic, PLAYER, SPACE_BACKGROUNDS,
};

/// Entity type of the agent's shot.
pub const PLAYER_BULLET: i32 = 1;
/// Entity type of the boss.
pub const BOSS: i32 = 2;
/// Entity type of the boss's shield (drawn only while it is up).
pub const SHIELDS: i32 = 3;
/// Entity type of the boss's shot.
pub const ENEMY_BULLET: i32 = 4;
/// Entity type of the fading trail a boss shot leaves each step.
pub const LASER_TRAIL: i32 = 5;
/// Entity type of an agent shot the shield turned away.
pub const REFLECTED_BULLET: i32 = 6;
/// Entity type of a meteor that shields the agent from boss shots.
pub const BARRIER: i32 = 7;

/// `const int COMPLETION_BONUS = 10.0f` in the C++.
const COMPLETION_BONUS: f32 = 10.0;
/// `const int POSITIVE_REWARD = 1.0f`: each round the boss loses.
const POSITIVE_REWARD: f32 = 1.0;
const BOSS_R: f32 = 3.0;
const NUM_ATTACK_MODES: i32 = 4;
const NUM_LASER_THEMES: i32 = 3;
const PLAYER_BULLET_VEL: f32 = 1.0;
const BOTTOM_MARGIN: i32 = 6;
const BOSS_VEL_TIMEOUT: i32 = 20;
const BOSS_DAMAGED_TIMEOUT: i32 = 40;
/// Index of the boss in the entity list: it is added right after the agent and, like the
/// shield after it, never erased.
const BOSS_IDX: usize = 1;
/// Index of the shield.
const SHIELDS_IDX: usize = 2;
const PI: f32 = std::f32::consts::PI;
const BOSS_BULLET_R: f32 = 0.5;
const PLAYER_BULLET_R: f32 = 0.25;
const BARRIER_R: f32 = 0.6;
/// Steps between two of the agent's shots.
const AGENT_FIRE_DELAY: i32 = 3;

/// `vel * cos(theta)` for a `float` angle as `bossfight.cpp` computes it: the unqualified
/// `cos(theta)` there resolves to the C library's `double cos(double)` (libstdc++'s `<cmath>`
/// puts the `float` overloads in `std` only, and nothing brings them into the global
/// namespace), so the product is a `double` rounded to `float` at the assignment. Checked
/// against the five random-action traces: rounded to their 5 decimals, this matches all
/// 147,632 coordinates and velocities of boss shots, trails and reflected shots; the `float`
/// overloads miss 10 of them.
fn scaled_cos(scale: f32, theta: f32) -> f32 {
    (f64::from(scale) * f64::from(theta).cos()) as f32
}

/// `vel * sin(theta)` with the `double` overload, as [`scaled_cos`].
fn scaled_sin(scale: f32, theta: f32) -> f32 {
    (f64::from(scale) * f64::from(theta).sin()) as f32
}

/// BossFight's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct BossFight {
    attack_modes: Vec<i32>,
    last_fire_time: i32,
    time_to_swap: i32,
    invulnerable_duration: i32,
    vulnerable_duration: i32,
    num_rounds: i32,
    round_num: i32,
    round_health: i32,
    boss_vel_timeout: i32,
    curr_vel_timeout: i32,
    attack_mode: i32,
    player_laser_theme: i32,
    boss_laser_theme: i32,
    damaged_until_time: i32,
    shields_are_up: bool,
    base_fire_prob: f32,
    boss_bullet_vel: f32,
    rand_pct: f32,
    rand_fire_pct: f32,
    rand_pct_x: f32,
    rand_pct_y: f32,
}

impl BossFight {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.timeout = 4000;
        eng.main_width = 20;
        eng.main_height = 20;
        eng.mixrate = 0.5;
        eng.maxspeed = 0.85;
    }

    /// Whether the boss's shield is up (it is drawn only then).
    pub fn shields_are_up(&self) -> bool {
        self.shields_are_up
    }

    /// `prepare_boss`: shield up, the round's attack mode, the boss at rest.
    fn prepare_boss(&mut self, eng: &mut Engine) {
        self.shields_are_up = true;
        self.curr_vel_timeout = self.boss_vel_timeout;
        self.time_to_swap = self.invulnerable_duration;
        self.attack_mode = self.attack_modes[self.round_num as usize % self.attack_modes.len()];
        let boss = &mut eng.entities[BOSS_IDX];
        boss.vx = 0.0;
        boss.vy = 0.0;
    }

    /// `boss_fire`: a boss shot from its centre at angle `theta`.
    fn boss_fire(&self, eng: &mut Engine, bullet_r: f32, vel: f32, theta: f32) {
        let (x, y) = (eng.entities[BOSS_IDX].x, eng.entities[BOSS_IDX].y);
        let (vx, vy) = (scaled_cos(vel, theta), scaled_sin(vel, theta));
        let b = eng.add_entity(x, y, vx, vy, bullet_r, ENEMY_BULLET);
        let b = &mut eng.entities[b];
        b.image_theme = self.boss_laser_theme;
        b.expire_time = 50;
        b.vrot = PI / 8.0;
    }

    /// `passive_attack_mode`: now and then a shot downwards while the shield is down.
    fn passive_attack(&self, eng: &mut Engine) {
        if self.rand_fire_pct < self.base_fire_prob {
            let theta = PI * (1.0 + self.rand_pct);
            self.boss_fire(eng, BOSS_BULLET_R, self.boss_bullet_vel, theta);
        }
    }

    /// `active_attack`: the round's bullet pattern (`attack_mode_0` … `attack_mode_3`).
    fn active_attack(&self, eng: &mut Engine) {
        let t = eng.cur_time;
        let vel = self.boss_bullet_vel;
        match self.attack_mode {
            // a fan of five shots downwards every 8 steps
            0 if t % 8 == 0 => {
                for i in 0..5 {
                    // `PI * 1.5` is a double, `(i - 2) * PI / 8` a float
                    let spread = (i - 2) as f32 * PI / 8.0;
                    let theta = (f64::from(PI) * 1.5 + f64::from(spread)) as f32;
                    self.boss_fire(eng, BOSS_BULLET_R, vel, theta);
                }
            }
            // four shots at right angles, the cross sweeping back and forth, every 5 steps
            1 if t % 5 == 0 => {
                let k = (8 - (t / 5) % 16).abs();
                for i in 0..4 {
                    let quarter = i as f32 * PI / 2.0;
                    let sweep = 1.25 + 0.5 * f64::from(k) / 8.0;
                    let theta = (f64::from(PI) * sweep + f64::from(quarter)) as f32;
                    self.boss_fire(eng, BOSS_BULLET_R, vel, theta);
                }
            }
            // a ring of eight shots at a random offset every 10 steps
            2 if t % 10 == 0 => {
                let num_bullets = 8;
                let offset = self.rand_pct * 2.0 * PI;
                for i in 0..num_bullets {
                    let theta = 2.0 * PI / num_bullets as f32 * i as f32 + offset;
                    self.boss_fire(eng, BOSS_BULLET_R, vel, theta);
                }
            }
            // one shot downwards at a random angle every 4 steps
            3 if t % 4 == 0 => {
                let theta = PI * (1.0 + self.rand_pct);
                self.boss_fire(eng, BOSS_BULLET_R, vel, theta);
            }
            _ => {}
        }
    }

    /// `damaged_mode`: explosions on the boss every third step after it lost a round.
    fn damaged_mode(&self, eng: &mut Engine) {
        if eng.cur_time % 3 == 0 {
            let boss = &eng.entities[BOSS_IDX];
            let pos_x = boss.x + (2.0 * self.rand_pct_x - 1.0) * boss.rx;
            let pos_y = boss.y + (2.0 * self.rand_pct_y - 1.0) * boss.ry;
            eng.add_entity(pos_x, pos_y, 0.0, 0.0, 0.75, EXPLOSION);
        }
    }

    /// `spawn_barriers`: one to three meteors above the agent, each kept only if it touches
    /// nothing.
    fn spawn_barriers(&self, eng: &mut Engine) {
        let num_barriers = eng.rand_gen.randn(3) + 1;
        for _ in 0..num_barriers {
            let agent_ry = eng.entities[AGENT].ry;
            // `2 * ry + barrier_r + .5`: the last sum is a double
            let min_y = (f64::from(2.0 * agent_ry + BARRIER_R) + 0.5) as f32;
            let ent_y = eng.rand_gen.rand01() * (BOTTOM_MARGIN as f32 - min_y - BARRIER_R) + min_y;
            let ent_x =
                eng.rand_gen.rand01() * (eng.main_width as f32 - 2.0 * BARRIER_R) + BARRIER_R;
            let mut e = Entity::new(ent_x, ent_y, 0.0, 0.0, BARRIER_R, BARRIER_R, BARRIER);
            eng.choose_random_theme_of(self, &mut e);
            eng.match_aspect_ratio_of(self, &mut e, true);
            e.health = 3.0;
            e.collides_with_entities = true;
            if !eng.has_any_collision_of(&e, 0.0) {
                eng.entities.push(e);
            }
        }
    }

    /// An agent shot hit `target`: the shield reflects it, the unshielded boss loses health
    /// (and a round when its health reaches a multiple of the round health).
    fn player_bullet_hit(&mut self, eng: &mut Engine, src: usize, target: usize) {
        let mut will_erase = false;
        match eng.entities[target].kind {
            SHIELDS if self.shields_are_up => {
                // `PI * (1.25 + .5 * rand_pct)` is a double expression rounded to float
                let theta = (f64::from(PI) * (1.25 + 0.5 * f64::from(self.rand_pct))) as f32;
                let s = &mut eng.entities[src];
                s.kind = REFLECTED_BULLET;
                // `PLAYER_BULLET_VEL * sin(theta) * .5`, all in double (the int velocity is 1)
                s.vy = (f64::from(PLAYER_BULLET_VEL) * f64::from(theta).sin() * 0.5) as f32;
                s.vx = (f64::from(PLAYER_BULLET_VEL) * f64::from(theta).cos() * 0.5) as f32;
                s.expire_time = 4;
                s.life_time = 0;
                s.alpha_decay = 0.8;
            }
            BOSS if !self.shields_are_up => {
                eng.entities[target].health -= 1.0;
                will_erase = true;
                let health = eng.entities[target].health;
                if (health as i32) % self.round_health == 0 {
                    eng.step_data.reward += POSITIVE_REWARD;
                    if health == 0.0 {
                        eng.step_data.done = true;
                        eng.step_data.reward += COMPLETION_BONUS;
                        eng.step_data.level_complete = true;
                    } else {
                        self.round_num += 1;
                        self.prepare_boss(eng);
                        self.curr_vel_timeout = BOSS_DAMAGED_TIMEOUT;
                        self.damaged_until_time = eng.cur_time + BOSS_DAMAGED_TIMEOUT;
                    }
                }
            }
            _ => {}
        }
        if will_erase && !eng.entities[src].will_erase {
            eng.entities[src].will_erase = true;
            let r = (0.5 * f64::from(eng.entities[src].rx)) as f32;
            let (tvx, tvy) = (eng.entities[target].vx, eng.entities[target].vy);
            let explosion = eng.spawn_child(src, EXPLOSION, r, false);
            let x = &mut eng.entities[explosion];
            x.vx = tvx;
            x.vy = tvy;
        }
    }

    /// A meteor stopped a shot or a trail.
    fn barrier_hit(eng: &mut Engine, src: usize, target: usize) {
        match eng.entities[target].kind {
            ENEMY_BULLET | PLAYER_BULLET => {
                eng.entities[target].will_erase = true;
                let r = (0.5 * f64::from(eng.entities[target].rx)) as f32;
                eng.spawn_child(target, EXPLOSION, r, false);
            }
            LASER_TRAIL => eng.entities[target].will_erase = true,
            _ => {}
        }
        if eng.entities[src].health <= 0.0 {
            if !eng.entities[src].will_erase {
                let r = (0.5 * f64::from(eng.entities[src].rx)) as f32;
                let (svx, svy) = (eng.entities[src].vx, eng.entities[src].vy);
                let explosion = eng.spawn_child(src, EXPLOSION, r, false);
                let x = &mut eng.entities[explosion];
                x.vx = svx;
                x.vy = svy;
            }
            eng.entities[src].will_erase = true;
        }
    }
}

impl GameLogic for BossFight {
    fn backgrounds(&self) -> &'static [&'static str] {
        SPACE_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        const LASERS: [Asset; 3] = [
            ("misc_assets/laserGreen14.png", 48, 46),
            ("misc_assets/laserRed11.png", 37, 37),
            ("misc_assets/laserBlue09.png", 48, 46),
        ];
        match kind {
            PLAYER => &[
                ("misc_assets/playerShip1_blue.png", 99, 75),
                ("misc_assets/playerShip1_green.png", 99, 75),
                ("misc_assets/playerShip2_orange.png", 112, 75),
                ("misc_assets/playerShip3_red.png", 98, 75),
            ],
            BOSS => &[
                ("misc_assets/enemyShipBlack1.png", 93, 84),
                ("misc_assets/enemyShipBlue2.png", 104, 84),
                ("misc_assets/enemyShipGreen3.png", 103, 84),
                ("misc_assets/enemyShipRed4.png", 82, 84),
            ],
            ENEMY_BULLET | PLAYER_BULLET => &LASERS,
            SHIELDS => &[("misc_assets/shield2.png", 143, 119)],
            BARRIER => &[
                ("misc_assets/spaceMeteors_001.png", 215, 211),
                ("misc_assets/spaceMeteors_002.png", 212, 218),
                ("misc_assets/spaceMeteors_003.png", 214, 227),
                ("misc_assets/spaceMeteors_004.png", 220, 221),
                ("misc_assets/meteorGrey_big1.png", 101, 84),
                ("misc_assets/meteorGrey_big2.png", 120, 98),
                ("misc_assets/meteorGrey_big3.png", 89, 82),
                ("misc_assets/meteorGrey_big4.png", 98, 96),
            ],
            _ => &[],
        }
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        if matches!(eng.entities[idx].kind, BOSS | BARRIER | ENEMY_BULLET) {
            eng.step_data.done = true;
        }
    }

    fn handle_collision(&mut self, eng: &mut Engine, src: usize, target: usize) {
        match eng.entities[src].kind {
            PLAYER_BULLET => self.player_bullet_hit(eng, src, target),
            BARRIER => Self::barrier_hit(eng, src, target),
            _ => {}
        }
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        self.damaged_until_time = 0;
        self.last_fire_time = 0;
        let easy = eng.distribution_mode == DistributionMode::Easy;
        self.boss_bullet_vel = if easy { 0.5 } else { 0.75 };
        let max_extra_invulnerable = if easy { 1 } else { 3 };
        eng.center_agent = false;

        let (cx, cy) = ((eng.main_width / 2) as f32, (eng.main_height / 2) as f32);
        let boss = eng.add_entity(cx, cy, 0.0, 0.0, BOSS_R, BOSS);
        debug_assert_eq!(boss, BOSS_IDX);
        eng.choose_random_theme(&*self, boss);
        eng.match_aspect_ratio(&*self, boss, true);
        let b = &eng.entities[boss];
        // `1.2 * boss->rx` is a double product
        let (srx, sry) = (
            (1.2 * f64::from(b.rx)) as f32,
            (1.2 * f64::from(b.ry)) as f32,
        );
        let (bx, by) = (b.x, b.y);
        let shields = eng.add_entity_rxy(bx, by, 0.0, 0.0, srx, sry, SHIELDS);
        debug_assert_eq!(shields, SHIELDS_IDX);

        self.boss_vel_timeout = BOSS_VEL_TIMEOUT;
        self.base_fire_prob = 0.1;
        self.round_health = eng.rand_gen.randn(9) + 1;
        self.num_rounds = 1 + eng.rand_gen.randn(5);
        self.invulnerable_duration = 2 + eng.rand_gen.randn(max_extra_invulnerable + 1);
        // "essentially infinite"
        self.vulnerable_duration = 500;
        eng.entities[BOSS_IDX].health = (self.round_health * self.num_rounds) as f32;

        eng.choose_random_theme(&*self, AGENT);
        self.player_laser_theme = eng.rand_gen.randn(NUM_LASER_THEMES);
        self.boss_laser_theme = eng.rand_gen.randn(NUM_LASER_THEMES);
        self.attack_modes.clear();
        for _ in 0..self.num_rounds {
            let mode = eng.rand_gen.randn(NUM_ATTACK_MODES);
            self.attack_modes.push(mode);
        }
        self.round_num = 0;
        self.prepare_boss(eng);

        eng.agent().rx = 0.75;
        eng.match_aspect_ratio(&*self, AGENT, true);
        eng.reposition_agent();
        let agent = eng.agent();
        agent.y = agent.ry;

        // `barriers_moves_right`, `barrier_vel` and `barrier_spawn_prob` are set but unused
        eng.rand_gen.randbool();
        self.spawn_barriers(eng);
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);

        let (bx, by) = (eng.entities[BOSS_IDX].x, eng.entities[BOSS_IDX].y);
        let shields = &mut eng.entities[SHIELDS_IDX];
        shields.x = bx;
        shields.y = by;

        self.rand_pct = eng.rand_gen.rand01();
        self.rand_fire_pct = eng.rand_gen.rand01();
        self.rand_pct_x = eng.rand_gen.rand01();
        self.rand_pct_y = eng.rand_gen.rand01();

        if self.curr_vel_timeout <= 0 {
            let (w, h) = (eng.main_width as f32, eng.main_height as f32);
            let dest_x = self.rand_pct_x * (w - 2.0 * BOSS_R) + BOSS_R;
            let dest_y = self.rand_pct_y * (h - 2.0 * BOSS_R - BOTTOM_MARGIN as f32)
                + BOSS_R
                + BOTTOM_MARGIN as f32;
            let timeout = self.boss_vel_timeout as f32;
            let boss = &mut eng.entities[BOSS_IDX];
            boss.vx = (dest_x - boss.x) / timeout;
            boss.vy = (dest_y - boss.y) / timeout;
            self.curr_vel_timeout = self.boss_vel_timeout;
            if self.time_to_swap > 0 {
                self.time_to_swap -= 1;
            } else {
                self.time_to_swap = if self.shields_are_up {
                    self.vulnerable_duration
                } else {
                    self.invulnerable_duration
                };
                self.shields_are_up = !self.shields_are_up;
            }
        } else {
            self.curr_vel_timeout -= 1;
        }

        if eng.special_action == 1 && eng.cur_time - self.last_fire_time >= AGENT_FIRE_DELAY {
            let (ax, ay) = (eng.entities[AGENT].x, eng.entities[AGENT].y);
            let b = eng.add_entity(
                ax,
                ay,
                0.0,
                PLAYER_BULLET_VEL,
                PLAYER_BULLET_R,
                PLAYER_BULLET,
            );
            let b = &mut eng.entities[b];
            b.image_theme = self.player_laser_theme;
            b.collides_with_entities = true;
            b.expire_time = 25;
            self.last_fire_time = eng.cur_time;
        }

        if self.damaged_until_time >= eng.cur_time {
            self.damaged_mode(eng);
        } else if self.shields_are_up {
            self.active_attack(eng);
        } else {
            self.passive_attack(eng);
        }

        for i in (0..eng.entities.len()).rev() {
            if eng.entities[i].kind != ENEMY_BULLET {
                continue;
            }
            let e = &eng.entities[i];
            let v_trail = 0.5f32;
            let mut trail = Entity::new(
                e.x,
                e.y,
                e.vx * v_trail,
                e.vy * v_trail,
                e.rx,
                e.ry,
                LASER_TRAIL,
            );
            trail.alpha_decay = 0.7;
            trail.image_type = ENEMY_BULLET;
            trail.image_theme = self.boss_laser_theme;
            trail.vrot = e.vrot;
            trail.rotation = e.rotation;
            trail.expire_time = 8;
            eng.entities.push(trail);
        }
    }
}
