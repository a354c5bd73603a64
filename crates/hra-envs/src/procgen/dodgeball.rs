//! Dodgeball (`games/dodgeball.cpp`): rooms split by lava walls; hit every enemy with a ball
//! while dodging theirs, then reach the opened door.

use super::DistributionMode;
use super::engine::{AGENT, Asset, Engine, Entity, GameLogic, PLAYER, TOPDOWN_BACKGROUNDS};

/// Entity type of a lava wall (touching it ends the episode).
pub const LAVA_WALL: i32 = 1;
/// Entity type of a ball the agent threw.
pub const PLAYER_BALL: i32 = 3;
/// Entity type of an enemy.
pub const ENEMY: i32 = 4;
/// Entity type of the exit door (open once no enemy is left).
pub const DOOR: i32 = 5;
/// Entity type of a ball an enemy threw.
pub const ENEMY_BALL: i32 = 6;
/// Sprite type of the open door (the door entity keeps type [`DOOR`]).
pub const DOOR_OPEN: i32 = 7;
/// Entity type of the cloud a hit enemy leaves.
pub const DUST_CLOUD: i32 = 8;
/// Grid id outside the world (enemies bounce off it, the agent is blocked by it).
pub const OOB_WALL: i32 = 10;

const COMPLETION_BONUS: f32 = 10.0;
/// `const int ENEMY_REWARD = 2.0f` in the C++.
const ENEMY_REWARD: f32 = 2.0;
const NUM_ENEMY_THEMES: i32 = 7;
const ENEMY_VEL: f32 = 0.05;
const PI: f32 = std::f32::consts::PI;
/// Spin of a ball (`PI * 0.23f`, all `float`).
const BALL_V_ROT: f32 = PI * 0.23;
const ENEMY_FIRE_DELAY: i32 = 50;
/// Steps between two of the agent's throws.
const AGENT_FIRE_DELAY: i32 = 7;
const BALL_EXPIRE_TIME: i32 = 50;

/// An axis-aligned room (`QRectF`: `double` fields that only ever hold `float` values).
#[derive(Debug, Clone, Copy)]
struct Room {
    x: f32,
    y: f32,
    w: f32,
    h: f32,
}

/// The sizes of one distribution mode (`game_reset`'s branches).
struct ModeParams {
    num_iterations: i32,
    thickness: f32,
    enemy_r: f32,
    ball_r: f32,
    ball_vscale: f32,
    maxspeed: f32,
    agent_r: f32,
    exit_r: f32,
}

impl ModeParams {
    fn of(mode: DistributionMode) -> Self {
        let (thickness, enemy_r, exit_r, ball_r, ball_vscale) =
            (0.3f32, 0.5f32, 0.75f32, 0.25f32, 0.25f32);
        match mode {
            DistributionMode::Easy => Self {
                num_iterations: 2,
                thickness: thickness * 2.0,
                enemy_r: enemy_r * 2.0,
                ball_r: ball_r * 2.0,
                ball_vscale: ball_vscale * 2.0,
                maxspeed: 0.75,
                agent_r: 1.0,
                exit_r: exit_r * 2.0,
            },
            // `x *= 1.5` multiplies by a double and rounds back to float
            DistributionMode::Hard => Self {
                num_iterations: 4,
                thickness: (f64::from(thickness) * 1.5) as f32,
                enemy_r: (f64::from(enemy_r) * 1.5) as f32,
                ball_r: (f64::from(ball_r) * 1.5) as f32,
                ball_vscale: (f64::from(ball_vscale) * 1.5) as f32,
                maxspeed: 0.5,
                agent_r: 0.75,
                exit_r,
            },
        }
    }
}

/// Dodgeball's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct Dodgeball {
    rooms: Vec<Room>,
    min_dim: f32,
    hard_min_dim: f32,
    ball_vscale: f32,
    ball_r: f32,
    last_fire_time: i32,
    num_enemies: i32,
}

impl Dodgeball {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.mixrate = 0.5;
        eng.out_of_bounds_object = OOB_WALL;
    }

    /// `add_room`: keeps a room big enough to be split again or to walk through.
    fn add_room(&mut self, room: Room) {
        if (room.w >= self.min_dim || room.h >= self.min_dim)
            && room.w >= self.hard_min_dim
            && room.h >= self.hard_min_dim
        {
            self.rooms.push(room);
        }
    }

    /// `split_room`: a lava wall with a gap across the room, and the parts left as new rooms.
    fn split_room(&mut self, eng: &mut Engine, room: Room, thickness: f32) {
        let mut will_split_width = eng.rand_gen.rand01() < 0.5;
        let choice2 = eng.rand_gen.rand01() < 0.5;
        if room.w < self.min_dim {
            will_split_width = false;
        }
        if room.h < self.min_dim {
            will_split_width = true;
        }
        let Room {
            x: rx,
            y: ry,
            w: rw,
            h: rh,
        } = room;
        // `.25 * (randn(3) + 1)`: a quarter, a half or three quarters, exact in float
        let gap = 0.25 * (eng.rand_gen.randn(3) + 1) as f32;
        let pct = 1.0 - gap;
        if !will_split_width {
            let wh = pct * rh;
            let (wy, remy) = if choice2 {
                (ry, ry + pct * rh)
            } else {
                (ry + (1.0 - pct) * rh, ry)
            };
            eng.add_entity_rxy(
                rx + rw / 2.0,
                wy + wh / 2.0,
                0.0,
                0.0,
                thickness,
                wh / 2.0,
                LAVA_WALL,
            );
            let nextw = rw / 2.0 - thickness;
            self.add_room(Room {
                x: rx,
                y: wy,
                w: nextw,
                h: wh,
            });
            self.add_room(Room {
                x: rx + rw / 2.0 + thickness,
                y: wy,
                w: nextw,
                h: wh,
            });
            self.add_room(Room {
                x: rx,
                y: remy,
                w: rw,
                h: rh - wh,
            });
        } else {
            let ww = pct * rw;
            let (wx, remx) = if choice2 {
                (rx, rx + pct * rw)
            } else {
                (rx + (1.0 - pct) * rw, rx)
            };
            eng.add_entity_rxy(
                wx + ww / 2.0,
                ry + rh / 2.0,
                0.0,
                0.0,
                ww / 2.0,
                thickness,
                LAVA_WALL,
            );
            let nexth = rh / 2.0 - thickness;
            self.add_room(Room {
                x: wx,
                y: ry,
                w: ww,
                h: nexth,
            });
            self.add_room(Room {
                x: wx,
                y: ry + rh / 2.0 + thickness,
                w: ww,
                h: nexth,
            });
            self.add_room(Room {
                x: remx,
                y: ry,
                w: rw - ww,
                h: rh,
            });
        }
    }

    /// `choose_vel`: a random axis and direction at enemy speed, kept for 25–74 steps.
    fn choose_vel(eng: &mut Engine, idx: usize) {
        let vel = ENEMY_VEL * (eng.rand_gen.randn(2) * 2 - 1) as f32;
        let horizontal = eng.rand_gen.randn(2) == 0;
        let spawn_time = eng.rand_gen.randn(50) + 25;
        let e = &mut eng.entities[idx];
        if horizontal {
            e.vx = vel;
            e.vy = 0.0;
        } else {
            e.vy = vel;
            e.vx = 0.0;
        }
        e.spawn_time = spawn_time;
    }

    /// `fire_ball`: an enemy ball from enemy `idx` along `(vx, vy)`.
    fn fire_ball(&self, eng: &mut Engine, idx: usize, vx: f32, vy: f32) {
        let (x, y) = (eng.entities[idx].x, eng.entities[idx].y);
        let ball = eng.add_entity(
            x,
            y,
            vx * self.ball_vscale,
            vy * self.ball_vscale,
            self.ball_r,
            ENEMY_BALL,
        );
        eng.entities[idx].fire_time = eng.cur_time + eng.rand_gen.randn(4);
        let b = &mut eng.entities[ball];
        b.vrot = BALL_V_ROT;
        b.expire_time = BALL_EXPIRE_TIME;
    }

    /// An enemy's turn: a new heading when its timer runs out, and a throw (with a turn towards
    /// the agent) when it is lined up with the agent and may fire.
    fn step_enemy(&self, eng: &mut Engine, i: usize) {
        if eng.entities[i].spawn_time == 0 {
            Self::choose_vel(eng, i);
        } else {
            eng.entities[i].spawn_time -= 1;
        }
        let can_fire = eng.cur_time - eng.entities[i].fire_time >= ENEMY_FIRE_DELAY;
        if can_fire {
            let (ax, ay) = (eng.entities[AGENT].x, eng.entities[AGENT].y);
            let (ex, ey) = (eng.entities[i].x, eng.entities[i].y);
            let (dx, dy) = (ex - ax, ey - ay);
            let bvelx: f32 = if ex < ax { 1.0 } else { -1.0 };
            let bvely: f32 = if ey < ay { 1.0 } else { -1.0 };
            if dx.abs() < 1.0 {
                self.fire_ball(eng, i, 0.0, bvely);
                let e = &mut eng.entities[i];
                e.vx = 0.0;
                e.vy = bvely * ENEMY_VEL;
            } else if dy.abs() < 1.0 {
                self.fire_ball(eng, i, bvelx, 0.0);
                let e = &mut eng.entities[i];
                e.vx = bvelx * ENEMY_VEL;
                e.vy = 0.0;
            }
        }
        let e = &mut eng.entities[i];
        let (vx, vy) = (e.vx, e.vy);
        e.face_direction(vx, vy, 0.0);
    }
}

impl GameLogic for Dodgeball {
    fn backgrounds(&self) -> &'static [&'static str] {
        TOPDOWN_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            PLAYER => &[("misc_assets/character12.png", 38, 43)],
            PLAYER_BALL => &[("misc_assets/ball_soccer1.png", 18, 18)],
            ENEMY => &[
                ("misc_assets/character1.png", 35, 43),
                ("misc_assets/character2.png", 35, 43),
                ("misc_assets/character3.png", 35, 43),
                ("misc_assets/character4.png", 35, 43),
                ("misc_assets/character5.png", 35, 43),
                ("misc_assets/character6.png", 35, 43),
                ("misc_assets/character7.png", 35, 43),
                ("misc_assets/character8.png", 35, 43),
                ("misc_assets/character9.png", 38, 43),
                ("misc_assets/character10.png", 38, 43),
                ("misc_assets/character11.png", 38, 43),
            ],
            DOOR => &[("misc_assets/blockRed.png", 64, 64)],
            ENEMY_BALL => &[("misc_assets/ball_soccer2.png", 18, 18)],
            DOOR_OPEN => &[("misc_assets/blockGreen.png", 64, 64)],
            LAVA_WALL | OOB_WALL => &[("misc_assets/tileStone_slope2.png", 12, 12)],
            DUST_CLOUD => &[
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
            _ => &[],
        }
    }

    /// `DodgeballGame::image_for_type`: the door green once every enemy is out.
    fn image_for_type(&self, _eng: &Engine, kind: i32) -> i32 {
        if kind == DOOR {
            if self.num_enemies == 0 {
                DOOR_OPEN
            } else {
                DOOR
            }
        } else {
            kind.abs()
        }
    }

    /// `DodgeballGame::get_tile_aspect_ratio`: lava walls tiled along their long side.
    fn tile_aspect_ratio(&self, e: &Entity) -> f32 {
        if e.kind == LAVA_WALL {
            if e.rx > e.ry { 1.0 } else { -1.0 }
        } else {
            0.0
        }
    }

    fn will_reflect(&self, src: i32, target: i32) -> bool {
        src == ENEMY && (target == LAVA_WALL || target == OOB_WALL)
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        match eng.entities[idx].kind {
            ENEMY | ENEMY_BALL | LAVA_WALL => eng.step_data.done = true,
            DOOR if self.num_enemies == 0 => {
                eng.step_data.done = true;
                eng.step_data.reward += COMPLETION_BONUS;
                eng.step_data.level_complete = true;
            }
            _ => {}
        }
    }

    fn handle_collision(&mut self, eng: &mut Engine, src: usize, target: usize) {
        let src_kind = eng.entities[src].kind;
        match eng.entities[target].kind {
            PLAYER_BALL if src_kind == LAVA_WALL => eng.entities[target].will_erase = true,
            PLAYER_BALL if src_kind == ENEMY => {
                eng.entities[src].health -= 1.0;
                eng.entities[target].will_erase = true;
                let s = &eng.entities[src];
                if s.health <= 0.0 && !s.will_erase {
                    eng.entities[src].will_erase = true;
                    eng.step_data.reward += ENEMY_REWARD;
                    let r = eng.entities[src].rx;
                    let cloud = eng.spawn_child(src, DUST_CLOUD, r, false);
                    let c = &mut eng.entities[cloud];
                    c.vrot = PI / 0.3;
                    c.grow_rate = 1.0 / 1.2;
                    c.expire_time = 4;
                    c.alpha_decay = 0.9;
                    eng.choose_step_random_theme(&*self, cloud);
                }
            }
            ENEMY_BALL if src_kind == LAVA_WALL => eng.entities[target].will_erase = true,
            _ => {}
        }
    }

    fn choose_world_dim(&mut self, eng: &mut Engine) {
        eng.main_width = 20;
        eng.main_height = 20;
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        eng.center_agent = false;
        self.last_fire_time = 0;
        self.rooms.clear();
        self.rooms.push(Room {
            x: 0.0,
            y: 0.0,
            w: eng.main_width as f32,
            h: eng.main_height as f32,
        });

        let p = ModeParams::of(eng.distribution_mode);
        self.ball_r = p.ball_r;
        self.ball_vscale = p.ball_vscale;
        eng.maxspeed = p.maxspeed;
        let agent = eng.agent();
        agent.rx = p.agent_r;
        agent.ry = p.agent_r;
        // `... + .5` is a double sum rounded to float
        self.hard_min_dim = (f64::from(4.0 * p.agent_r + 2.0 * p.thickness) + 0.5) as f32;
        self.min_dim = (f64::from(p.agent_r * 8.0) + 0.5) as f32;

        for _ in 0..p.num_iterations {
            if self.rooms.is_empty() {
                break;
            }
            let idx = eng.rand_gen.randn(self.rooms.len() as i32) as usize;
            let room = self.rooms.remove(idx);
            self.split_room(eng, room, p.thickness);
        }

        let (w, h) = (eng.main_width as f32, eng.main_height as f32);
        let exit_r = p.exit_r;
        let door_half = exit_r; // `doorlen / 2` with `doorlen = 2 * exit_r`
        match eng.rand_gen.randn(4) {
            0 => eng.spawn_entity_rxy(door_half, exit_r, DOOR, 0.0, 0.0, w, 2.0 * exit_r, true),
            1 => eng.spawn_entity_rxy(
                door_half,
                exit_r,
                DOOR,
                0.0,
                h - 2.0 * exit_r,
                w,
                2.0 * exit_r,
                true,
            ),
            2 => eng.spawn_entity_rxy(exit_r, door_half, DOOR, 0.0, 0.0, 2.0 * exit_r, h, true),
            _ => eng.spawn_entity_rxy(
                exit_r,
                door_half,
                DOOR,
                w - 2.0 * exit_r,
                0.0,
                2.0 * exit_r,
                h,
                true,
            ),
        };

        eng.reposition_agent();

        self.num_enemies = eng.rand_gen.randn(3 + 1) + 3;
        eng.spawn_entities(self.num_enemies, p.enemy_r, ENEMY, 0.0, 0.0, w, h);

        let enemy_theme = eng.rand_gen.randn(NUM_ENEMY_THEMES);
        for i in 0..eng.entities.len() {
            match eng.entities[i].kind {
                ENEMY => {
                    let e = &mut eng.entities[i];
                    e.image_theme = enemy_theme;
                    e.health = 1.0;
                    e.spawn_time = 0;
                    e.fire_time = 10;
                    e.collides_with_entities = true;
                    e.smart_step = true;
                    Self::choose_vel(eng, i);
                    let e = &mut eng.entities[i];
                    let (vx, vy) = (e.vx, e.vy);
                    e.face_direction(vx, vy, 0.0);
                }
                LAVA_WALL => eng.entities[i].collides_with_entities = true,
                _ => {}
            }
        }

        eng.agent().face_direction(1.0, 0.0, 0.0);
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);

        let vx = (eng.last_move_action / 3 - 1) as f32;
        let vy = (eng.last_move_action % 3 - 1) as f32;
        eng.agent().face_direction(vx, vy, 0.0);

        if eng.special_action == 1 && eng.cur_time - self.last_fire_time >= AGENT_FIRE_DELAY {
            let (ax, ay) = (eng.entities[AGENT].x, eng.entities[AGENT].y);
            let ball = eng.add_entity(
                ax,
                ay,
                vx * self.ball_vscale,
                vy * self.ball_vscale,
                self.ball_r,
                PLAYER_BALL,
            );
            let b = &mut eng.entities[ball];
            b.collides_with_entities = true;
            b.expire_time = BALL_EXPIRE_TIME;
            b.vrot = BALL_V_ROT;
            self.last_fire_time = eng.cur_time;
        }

        self.num_enemies = 0;
        let (w, h) = (eng.main_width as f32, eng.main_height as f32);
        for i in (0..eng.entities.len()).rev() {
            match eng.entities[i].kind {
                ENEMY => {
                    self.num_enemies += 1;
                    self.step_enemy(eng, i);
                }
                PLAYER_BALL | ENEMY_BALL => {
                    let e = &mut eng.entities[i];
                    if e.x < e.rx || e.x > w - e.rx || e.y < e.ry || e.y > h - e.ry {
                        e.will_erase = true;
                    }
                }
                _ => {}
            }
        }

        eng.erase_if_needed();
    }
}
