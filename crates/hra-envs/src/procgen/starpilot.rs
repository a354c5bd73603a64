//! StarPilot (`games/starpilot.cpp`): a side-scrolling shooter; shoot or dodge the waves of
//! flyers, turrets and meteors (and their bullets) until the finish line arrives at step 500.

use super::DistributionMode;
use super::cpp_sort;
use super::draw::{self, Frame};
use super::engine::{
    AGENT, Asset, EXPLOSION, Engine, Entity, GameLogic, PLAYER, SPACE_BACKGROUNDS,
};
use super::painter::RectF;

/// Entity type of the agent's bullets.
pub const BULLET_PLAYER: i32 = 1;
/// Entity type of a flyer's bullets.
pub const BULLET2: i32 = 2;
/// Entity type of a turret's bullets.
pub const BULLET3: i32 = 3;
/// Entity type of a flyer (shoots once, 2 hits).
pub const FLYER: i32 = 4;
/// Entity type of a meteor (500 hits, hard mode only).
pub const METEOR: i32 = 5;
/// Entity type of a cloud (harmless, drawn above the rest, hard mode only).
pub const CLOUD: i32 = 6;
/// Entity type of a turret (shoots periodically, 5 hits, hard mode only).
pub const TURRET: i32 = 7;
/// Entity type of a fast flyer (1 hit, hard mode only).
pub const FAST_FLYER: i32 = 8;
/// Entity type of the finish line (reward 10, arrives at step 500).
pub const FINISH_LINE: i32 = 9;

/// Velocity scale of every moving object.
const V_SCALE: f32 = 2.0 / 5.0;
const ENEMY_REWARD: f32 = 1.0;
const COMPLETION_BONUS: f32 = 10.0;
/// The step at which the finish line appears (and the last step that spawns enemies).
const SHOOTER_WIN_TIME: i32 = 500;
/// Object types `0..9` have per-type parameters (`hp_*` arrays).
const NUM_BASIC_OBJECTS: usize = 9;
const NUM_SHIP_THEMES: i32 = 7;
const PI: f32 = std::f32::consts::PI;
/// The agent's `maxspeed` (`init_hps`, easy and hard).
const AGENT_MAX_SPEED: f32 = 0.75;
/// The background strip is this many times as wide as tall (`BG_RATIO`).
const BG_RATIO: f32 = 18.0;
/// `char_dim` of `BasicAbstractGame` (world units per background scroll unit in `game_draw`).
const CHAR_DIM: i32 = 5;

/// The per-type parameters of `init_hps` (the C++ `hp_*` members), by object type.
#[derive(Debug, Clone, Default)]
struct Params {
    vs: [f32; NUM_BASIC_OBJECTS],
    healths: [f32; NUM_BASIC_OBJECTS],
    bullet_r: [f32; NUM_BASIC_OBJECTS],
    object_r: [f32; NUM_BASIC_OBJECTS],
    object_prob_weight: [f32; NUM_BASIC_OBJECTS],
    total_prob_weight: f32,
    slow_v: f32,
    spawn_right_threshold: f32,
    min_enemy_delta_t: i32,
    max_enemy_delta_t: i32,
    max_group_size: i32,
}

impl Params {
    /// `init_hps` of the C++ (which also sets the engine's `maxspeed` to [`AGENT_MAX_SPEED`]).
    fn new(mode: DistributionMode) -> Self {
        let scale = 1.0f32;
        let mut p = Params {
            vs: [1.0; NUM_BASIC_OBJECTS],
            healths: [0.0; NUM_BASIC_OBJECTS],
            object_prob_weight: [1.0; NUM_BASIC_OBJECTS],
            object_r: [scale / 2.0; NUM_BASIC_OBJECTS],
            ..Params::default()
        };
        // `scale / 2.5` is a double quotient rounded to float
        let default_bullet_r = (f64::from(scale) / 2.5) as f32;
        match mode {
            DistributionMode::Easy => {
                for t in [METEOR, CLOUD, TURRET, FAST_FLYER] {
                    p.object_prob_weight[t as usize] = 0.0;
                }
                p.vs[FLYER as usize] = 0.75;
                p.vs[BULLET2 as usize] = 1.25;
            }
            DistributionMode::Hard => p.vs[BULLET2 as usize] = 2.0,
        }
        p.healths[TURRET as usize] = 5.0;
        p.healths[FLYER as usize] = 2.0;
        p.healths[FAST_FLYER as usize] = 1.0;
        p.bullet_r = [default_bullet_r; NUM_BASIC_OBJECTS];
        p.healths[METEOR as usize] = 500.0;
        p.vs[FAST_FLYER as usize] = 1.5;
        p.vs[BULLET_PLAYER as usize] = 2.0;
        p.vs[BULLET3 as usize] = 2.0;
        for t in [TURRET, METEOR, CLOUD] {
            p.object_r[t as usize] = scale * 2.0;
        }
        p.object_prob_weight[FLYER as usize] = 3.0;
        p.slow_v = 0.5;
        p.max_group_size = 5;
        p.min_enemy_delta_t = 10;
        p.max_enemy_delta_t = p.min_enemy_delta_t + 20;
        p.spawn_right_threshold = 0.9;
        for t in [BULLET_PLAYER, BULLET2, BULLET3] {
            p.object_prob_weight[t as usize] = 0.0;
        }
        p.total_prob_weight = p.object_prob_weight[2..].iter().sum();
        p
    }
}

/// `cos(theta)` and `sin(theta)` of a `float` angle as `starpilot.cpp` computes them: the C
/// library's `double` functions, i.e. the unqualified calls resolve to `::cos(double)` /
/// `::sin(double)`, not to `<cmath>`'s `float` overloads, and the products with the `float`
/// speed are `double`, rounded once where assigned to a `float` (the same holds for the `sqrt`
/// of the bullets' aim). Settled against the traces: with `double` trig and `sqrt` all 58,412
/// entity floats of the five traces equal the port's values rounded to 5 decimals; with the
/// `float` overloads 25 of them (in easy-L2x1) differ in the 5th decimal.
fn cos_sin(theta: f32) -> (f64, f64) {
    (f64::from(theta).cos(), f64::from(theta).sin())
}

/// StarPilot's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct StarPilot {
    params: Params,
    /// Enemies waiting for their `spawn_time`, latest first (the last one enters next).
    spawners: Vec<Entity>,
}

impl StarPilot {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.main_width = 16;
        eng.main_height = 16;
    }

    fn is_lethal(kind: i32) -> bool {
        matches!(
            kind,
            FLYER | FAST_FLYER | BULLET2 | BULLET3 | TURRET | METEOR
        )
    }

    fn is_destructible(kind: i32) -> bool {
        matches!(kind, FLYER | FAST_FLYER | TURRET | METEOR)
    }

    fn should_fire(e: &Entity, cur_time: i32) -> bool {
        if e.fire_time <= 0 {
            return false;
        }
        if e.kind == TURRET {
            return (cur_time - e.spawn_time) % e.fire_time == 0;
        }
        cur_time - e.spawn_time == e.fire_time
    }

    /// `add_spawners`: the level's waves, one enemy type per wave, every 10 to 29 steps up to
    /// step 500.
    fn add_spawners(&mut self, eng: &mut Engine) {
        let p = self.params.clone();
        let (min_dt, max_dt) = (p.min_enemy_delta_t, p.max_enemy_delta_t);
        let mut t = 1 + eng.rand_gen.randint(min_dt, max_dt);
        let can_spawn_left = eng.distribution_mode != DistributionMode::Easy;
        while t <= SHOOTER_WIN_TIME {
            let mut group_size = 1;
            let start_weight = eng.rand_gen.rand01() * p.total_prob_weight;
            let mut curr_weight = start_weight;
            let mut kind = 2;
            while kind < NUM_BASIC_OBJECTS as i32 {
                curr_weight -= p.object_prob_weight[kind as usize];
                if curr_weight <= 0.0 {
                    break;
                }
                kind += 1;
            }
            if kind >= NUM_BASIC_OBJECTS as i32 {
                kind = NUM_BASIC_OBJECTS as i32 - 1;
            }
            let r = p.object_r[kind as usize];
            let mut flyer_theme = 0;
            let is_flyer = kind == FLYER || kind == FAST_FLYER;
            if is_flyer {
                group_size = eng.rand_gen.randint(0, p.max_group_size) + 1;
                flyer_theme = eng.rand_gen.randn(NUM_SHIP_THEMES);
            }
            let y_pos = eng.rand_pos(r, 0.0, eng.main_height as f32);

            for j in 0..group_size {
                let spawn_time = t + j * 5;
                let mut fire_time = eng.rand_gen.randint(10, 100);
                let k = 2.0 * PI / 4.0;
                // `(rand01() - .5) * k` is a double product rounded to the float `theta`
                let mut theta = ((f64::from(eng.rand_gen.rand01()) - 0.5) * f64::from(k)) as f32;
                let mut v_scale = p.vs[kind as usize];
                if eng.rand_gen.randint(0, 2) == 1 {
                    theta = 0.0;
                }
                let health = p.healths[kind as usize];
                if kind == METEOR || kind == CLOUD {
                    theta = 0.0;
                    v_scale = p.slow_v;
                    fire_time = -1;
                } else if kind == TURRET {
                    theta = 0.0;
                    v_scale = p.slow_v;
                    fire_time = eng.rand_gen.randint(20, 30);
                }
                v_scale *= V_SCALE;
                let (cos, sin) = cos_sin(theta);
                let mut vx = (-cos * f64::from(v_scale)) as f32;
                let vy = (sin * f64::from(v_scale)) as f32;

                let mut spawn_right = true;
                if is_flyer && eng.rand_gen.rand01() > p.spawn_right_threshold && can_spawn_left {
                    spawn_right = false;
                }
                let x_pos = if spawn_right {
                    eng.main_width as f32 + r
                } else {
                    vx = -vx;
                    -r
                };

                let mut spawner = Entity::new(x_pos, y_pos, vx, vy, r, r, kind);
                spawner.fire_time = fire_time;
                spawner.spawn_time = spawn_time;
                spawner.health = health;
                match kind {
                    CLOUD => {
                        spawner.render_z = 1;
                        eng.choose_random_theme_of(&*self, &mut spawner);
                    }
                    METEOR => eng.choose_random_theme_of(&*self, &mut spawner),
                    FLYER | FAST_FLYER => {
                        spawner.image_theme = flyer_theme;
                        spawner.rotation = if vx > 0.0 { -1.0 } else { 1.0 } * PI / 2.0;
                    }
                    TURRET => {
                        eng.choose_random_theme_of(&*self, &mut spawner);
                        eng.match_aspect_ratio_of(&*self, &mut spawner, true);
                    }
                    _ => {}
                }
                self.spawners.push(spawner);
            }
            t += eng.rand_gen.randint(min_dt, max_dt);
        }
    }

    /// An enemy's aimed bullet at the agent (a flyer's `BULLET2`, a turret's `BULLET3`).
    fn fire_at_agent(&self, eng: &mut Engine, shooter: usize) {
        let (mx, my, kind) = {
            let m = &eng.entities[shooter];
            (m.x, m.y, m.kind)
        };
        let bullet_type = if kind == TURRET { BULLET3 } else { BULLET2 };
        let bullet_r = self.params.bullet_r[kind as usize];
        let a = &eng.entities[AGENT];
        let mut b_vx = a.x - mx;
        let mut b_vy = a.y - my;
        let speed = self.params.vs[bullet_type as usize] * V_SCALE;
        // `speed / sqrt(float)` calls `::sqrt(double)` (see `cos_sin`): a double quotient
        let bv_scale = (f64::from(speed) / f64::from(b_vx * b_vx + b_vy * b_vy).sqrt()) as f32;
        b_vx *= bv_scale;
        b_vy *= bv_scale;
        let mut bullet = Entity::new(mx, my, b_vx, b_vy, bullet_r, bullet_r, bullet_type);
        bullet.face_direction(b_vx, b_vy, -PI / 2.0);
        eng.entities.push(bullet);
    }

    /// The agent's bullet, to the right (any special action but the second) or to the left.
    fn fire_from_agent(&self, eng: &mut Engine) {
        let bullet_r = self.params.bullet_r[PLAYER as usize];
        let theta = if eng.special_action == 2 { PI } else { 0.0 };
        let v_scale = self.params.vs[BULLET_PLAYER as usize] * V_SCALE;
        let (cos, sin) = cos_sin(theta);
        let vx = (cos * f64::from(v_scale)) as f32;
        let vy = (sin * f64::from(v_scale)) as f32;
        let a = &eng.entities[AGENT];
        let x_off = (f64::from(a.rx) * cos) as f32;
        let mut bullet = Entity::new(a.x + x_off, a.y, vx, vy, bullet_r, bullet_r, BULLET_PLAYER);
        bullet.collides_with_entities = true;
        bullet.face_direction(vx, vy, 0.0);
        bullet.rotation -= PI / 2.0;
        eng.entities.push(bullet);
    }
}

impl GameLogic for StarPilot {
    /// The background scrolls with time (`game_draw`): no frame reuses another's.
    fn static_layer_state(&self, _eng: &Engine) -> Option<u64> {
        None
    }

    fn backgrounds(&self) -> &'static [&'static str] {
        SPACE_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            PLAYER => &[("misc_assets/playerShip2_blue.png", 112, 75)],
            BULLET_PLAYER => &[("misc_assets/towerDefense_tile295.png", 60, 60)],
            BULLET2 => &[("misc_assets/towerDefense_tile296.png", 68, 68)],
            BULLET3 => &[("misc_assets/towerDefense_tile297.png", 76, 76)],
            FLYER | FAST_FLYER => &[
                ("misc_assets/spaceShips_001.png", 106, 80),
                ("misc_assets/spaceShips_002.png", 101, 74),
                ("misc_assets/spaceShips_003.png", 100, 94),
                ("misc_assets/spaceShips_004.png", 126, 108),
                ("misc_assets/spaceShips_005.png", 136, 84),
                ("misc_assets/spaceShips_006.png", 94, 148),
                ("misc_assets/spaceShips_007.png", 172, 151),
            ],
            METEOR => &[
                ("misc_assets/spaceMeteors_001.png", 215, 211),
                ("misc_assets/spaceMeteors_002.png", 212, 218),
                ("misc_assets/spaceMeteors_003.png", 214, 227),
                ("misc_assets/spaceMeteors_004.png", 220, 221),
                ("misc_assets/meteorGrey_big1.png", 101, 84),
                ("misc_assets/meteorGrey_big2.png", 120, 98),
                ("misc_assets/meteorGrey_big3.png", 89, 82),
                ("misc_assets/meteorGrey_big4.png", 98, 96),
            ],
            CLOUD => &[
                ("misc_assets/spaceEffect1.png", 41, 42),
                ("misc_assets/spaceEffect2.png", 56, 49),
                ("misc_assets/spaceEffect3.png", 59, 55),
                ("misc_assets/spaceEffect4.png", 52, 50),
                ("misc_assets/spaceEffect5.png", 63, 65),
                ("misc_assets/spaceEffect6.png", 73, 72),
                ("misc_assets/spaceEffect7.png", 87, 100),
                ("misc_assets/spaceEffect8.png", 100, 102),
                ("misc_assets/spaceEffect9.png", 69, 71),
            ],
            TURRET => &[
                ("misc_assets/spaceStation_018.png", 172, 52),
                ("misc_assets/spaceStation_019.png", 172, 52),
            ],
            FINISH_LINE => &[
                ("misc_assets/spaceRockets_001.png", 122, 374),
                ("misc_assets/spaceRockets_002.png", 157, 309),
                ("misc_assets/spaceRockets_003.png", 118, 315),
                ("misc_assets/spaceRockets_004.png", 136, 369),
            ],
            _ => &[],
        }
    }

    /// `StarPilotGame::game_draw`: black, then the space background tiled along a strip three
    /// frames high (`BG_RATIO` squares), scrolling left with time at the slow objects' speed, then
    /// the base `draw_foreground` (no `draw_background`).
    fn game_draw(&self, eng: &Engine, f: &mut Frame) {
        let (w, h) = (f.p.width() as i32, f.p.height() as i32);
        // `rect.height() / main_height`: an int quotient
        let scale = (h / eng.main_height) as f32;
        f.p.fill_rect(
            RectF::new(0.0, 0.0, f64::from(w), f64::from(h)),
            [0, 0, 0],
            255,
        );
        let bg_k = 3.0f32;
        let t = eng.cur_time as f32;
        let x_off = -t * scale * self.params.slow_v * 2.0 / CHAR_DIM as f32;
        let hf = h as f32;
        let r_bg = RectF::from_f32(
            x_off,
            -hf * (bg_k - 1.0) / 2.0,
            hf * bg_k * BG_RATIO,
            hf * bg_k,
        );
        let path = self.backgrounds()[eng.background_index as usize];
        let assets = f.assets;
        draw::tile_image(f.p, assets.background(path), r_bg, 1.0, true);
        self.draw_foreground(eng, f);
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        let kind = eng.entities[idx].kind;
        if kind == FINISH_LINE {
            eng.step_data.done = true;
            eng.step_data.reward += COMPLETION_BONUS;
            eng.step_data.level_complete = true;
        } else if Self::is_lethal(kind) {
            eng.step_data.done = true;
        }
    }

    fn handle_collision(&mut self, eng: &mut Engine, src: usize, target: usize) {
        let target_kind = eng.entities[target].kind;
        if eng.entities[src].kind == BULLET_PLAYER
            && target_kind != CLOUD
            && Self::is_destructible(target_kind)
        {
            eng.entities[src].will_erase = true;
            eng.entities[target].health -= 1.0;
            let (s, t) = (&eng.entities[src], &eng.entities[target]);
            // `.5 * src->rx` is a double product, exact in float
            let (x, y, vx, vy, r) = (s.x, s.y, t.vx, t.vy, 0.5 * s.rx);
            eng.add_entity(x, y, vx, vy, r, EXPLOSION);
        }
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        eng.center_agent = false;
        self.params = Params::new(eng.distribution_mode);
        eng.maxspeed = AGENT_MAX_SPEED;
        self.spawners.clear();
        self.add_spawners(eng);
        // `std::sort(spawners, spawn_cmp)`: latest spawn time first; ties in libstdc++'s order
        cpp_sort::sort_by(&mut self.spawners, |x, y| x.spawn_time > y.spawn_time);
        eng.agent().rotation = PI / 2.0;
        eng.choose_random_theme(&*self, AGENT);
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);

        let is_firing = eng.special_action != 0;
        for i in (0..eng.entities.len()).rev() {
            if eng.entities[i].kind == PLAYER {
                continue;
            }
            if Self::should_fire(&eng.entities[i], eng.cur_time) {
                self.fire_at_agent(eng, i);
            }
            let m = &eng.entities[i];
            if m.health <= 0.0 && Self::is_destructible(m.kind) && !m.will_erase {
                // `.5 * m->rx` is a double product, exact in float
                let r = 0.5 * m.rx;
                eng.spawn_child(i, EXPLOSION, r, true);
                eng.step_data.reward += ENEMY_REWARD;
                eng.entities[i].will_erase = true;
            }
        }

        while self
            .spawners
            .last()
            .is_some_and(|s| s.spawn_time == eng.cur_time)
        {
            let spawner = self.spawners.pop().expect("a spawner");
            eng.entities.push(spawner);
        }

        if is_firing {
            self.fire_from_agent(eng);
        }

        if eng.cur_time == SHOOTER_WIN_TIME {
            let (w, h) = (eng.main_width, eng.main_height);
            let vx = -self.params.slow_v * V_SCALE;
            // `main_height / 2` is an int quotient
            let finish = eng.add_entity_rxy(
                w as f32,
                (h / 2) as f32,
                vx,
                0.0,
                2.0,
                (h / 2) as f32,
                FINISH_LINE,
            );
            eng.choose_random_theme(&*self, finish);
            eng.match_aspect_ratio(&*self, finish, false);
            let e = &mut eng.entities[finish];
            e.x = w as f32 + e.rx;
        }
    }
}
