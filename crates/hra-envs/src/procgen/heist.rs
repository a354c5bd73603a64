//! Heist (`games/heist.cpp`): collect the coloured keys in order to open the matching locks and
//! reach the gem.

use super::DistributionMode;
use super::engine::{
    AGENT, AGENT_OBJ, Asset, DOOR_OBJ, EXIT_OBJ, Engine, Entity, GameLogic, KEY_OBJ, PLAYER, SPACE,
    TOPDOWN_BACKGROUNDS, WALL_OBJ,
};
use super::mazegen::{MAZE_OFFSET, MazeGen};

/// Entity type of a lock (its `image_theme` is the key colour that opens it).
pub const LOCKED_DOOR: i32 = 1;
/// Entity type of a key lying in the maze.
pub const KEY: i32 = 2;
/// Entity type of the gem (the exit).
pub const EXIT: i32 = 9;
/// Entity type of a key shown on the HUD key ring (drawn once collected).
pub const KEY_ON_RING: i32 = 11;
const COMPLETION_BONUS: f32 = 10.0;
const PI: f32 = std::f32::consts::PI;

/// Heist's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct Heist {
    world_dim: i32,
    num_keys: i32,
    /// `has_keys[k]`: key `k` was collected this episode.
    pub has_keys: Vec<bool>,
}

impl Heist {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.has_useful_vel_info = false;
        eng.main_width = 20;
        eng.main_height = 20;
        eng.out_of_bounds_object = WALL_OBJ;
        eng.visibility = 8.0;
    }

    /// Side of the square world of a distribution mode.
    pub fn world_dim(mode: DistributionMode) -> i32 {
        match mode {
            DistributionMode::Easy => 9,
            DistributionMode::Hard => 13,
        }
    }
}

impl GameLogic for Heist {
    fn backgrounds(&self) -> &'static [&'static str] {
        TOPDOWN_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            WALL_OBJ => &[("kenney/Ground/Dirt/dirtCenter.png", 128, 128)],
            EXIT => &[("misc_assets/gemYellow.png", 70, 48)],
            PLAYER => &[("misc_assets/spaceAstronauts_008.png", 37, 44)],
            KEY => &[
                ("misc_assets/keyBlue.png", 84, 52),
                ("misc_assets/keyGreen.png", 84, 52),
                ("misc_assets/keyRed.png", 84, 52),
            ],
            LOCKED_DOOR => &[
                ("misc_assets/lock_blue.png", 70, 70),
                ("misc_assets/lock_green.png", 70, 70),
                ("misc_assets/lock_red.png", 70, 70),
            ],
            _ => &[],
        }
    }

    fn should_preserve_type_themes(&self, kind: i32) -> bool {
        kind == KEY || kind == LOCKED_DOOR
    }

    fn is_blocked_ents(
        &mut self,
        eng: &Engine,
        src: usize,
        target: usize,
        is_horizontal: bool,
    ) -> bool {
        let t = &eng.entities[target];
        if t.kind == LOCKED_DOOR {
            return !self.has_keys[t.image_theme as usize];
        }
        self.is_blocked(eng, src, t.kind, is_horizontal)
    }

    /// `HeistGame::should_draw_entity`: a key on the HUD ring only once it is collected.
    fn should_draw_entity(&self, _eng: &Engine, e: &Entity) -> bool {
        if e.kind == KEY_ON_RING {
            self.has_keys[e.image_theme as usize]
        } else {
            true
        }
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        let (kind, theme) = (eng.entities[idx].kind, eng.entities[idx].image_theme);
        match kind {
            EXIT => {
                eng.step_data.done = true;
                eng.step_data.reward = COMPLETION_BONUS;
                eng.step_data.level_complete = true;
            }
            KEY => {
                eng.entities[idx].will_erase = true;
                self.has_keys[theme as usize] = true;
            }
            LOCKED_DOOR if self.has_keys[theme as usize] => {
                eng.entities[idx].will_erase = true;
            }
            _ => {}
        }
    }

    fn choose_world_dim(&mut self, eng: &mut Engine) {
        self.world_dim = Self::world_dim(eng.distribution_mode);
        eng.maxspeed = 0.75;
        eng.main_width = self.world_dim;
        eng.main_height = self.world_dim;
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);

        let min_maze_dim = 5;
        let max_diff = (self.world_dim - min_maze_dim) / 2;
        let difficulty = eng.rand_gen.randn(max_diff + 1);
        eng.center_agent = false;
        self.num_keys = (difficulty + eng.rand_gen.randn(2)).min(3);
        self.has_keys = vec![false; self.num_keys as usize];

        let maze_dim = difficulty * 2 + min_maze_dim;
        let maze_scale = (f64::from(eng.main_height) / f64::from(self.world_dim)) as f32;
        let ent_r = (0.375 * f64::from(maze_scale)) as f32;
        let agent = eng.agent();
        agent.rx = ent_r;
        agent.ry = ent_r;
        let r_door = maze_scale / 2.0;

        let mut maze_gen = MazeGen::new(maze_dim);
        maze_gen.generate_maze_with_doors(&mut eng.rand_gen, self.num_keys);

        // out of the way while keys and the exit are placed
        let agent = eng.agent();
        agent.x = -1.0;
        agent.y = -1.0;

        let off_x = eng.rand_gen.randn(self.world_dim - maze_dim + 1);
        let off_y = eng.rand_gen.randn(self.world_dim - maze_dim + 1);
        for i in 0..eng.grid_size {
            eng.set_obj_index(i, WALL_OBJ);
        }

        for i in 0..maze_dim {
            for j in 0..maze_dim {
                let (x, y) = (off_x + i, off_y + j);
                let obj = maze_gen.grid.at(i + MAZE_OFFSET, j + MAZE_OFFSET);
                let obj_x = ((f64::from(x) + 0.5) * f64::from(maze_scale)) as f32;
                let obj_y = ((f64::from(y) + 0.5) * f64::from(maze_scale)) as f32;
                let (cell_x, cell_y) = (maze_scale * x as f32, maze_scale * y as f32);
                if obj != WALL_OBJ {
                    eng.set_obj(x, y, SPACE);
                }
                if obj >= KEY_OBJ {
                    let e =
                        eng.spawn_entity(ent_r, KEY, cell_x, cell_y, maze_scale, maze_scale, true);
                    eng.entities[e].image_theme = obj - KEY_OBJ - 1;
                    eng.match_aspect_ratio(&*self, e, true);
                } else if obj >= DOOR_OBJ {
                    let e = eng.add_entity(obj_x, obj_y, 0.0, 0.0, r_door, LOCKED_DOOR);
                    eng.entities[e].image_theme = obj - DOOR_OBJ - 1;
                } else if obj == EXIT_OBJ {
                    let e =
                        eng.spawn_entity(ent_r, EXIT, cell_x, cell_y, maze_scale, maze_scale, true);
                    eng.match_aspect_ratio(&*self, e, true);
                } else if obj == AGENT_OBJ {
                    let agent = eng.agent();
                    agent.x = obj_x;
                    agent.y = obj_y;
                }
            }
        }

        let ring_key_r = 0.03f32;
        for i in 0..self.num_keys {
            let x = (1.0 - f64::from(ring_key_r) * (f64::from(2 * i) + 1.25)) as f32;
            let y = (f64::from(ring_key_r) * 0.75) as f32;
            let e = eng.add_entity(x, y, 0.0, 0.0, ring_key_r, KEY_ON_RING);
            let ent = &mut eng.entities[e];
            ent.image_theme = i;
            ent.image_type = KEY;
            ent.rotation = PI / 2.0;
            ent.render_z = 1;
            ent.use_abs_coords = true;
            eng.match_aspect_ratio(&*self, e, true);
        }
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);
        let (avx, avy) = (eng.action_vx, eng.action_vy);
        eng.entities[AGENT].face_direction(avx, avy, 0.0);
    }
}
