//! Maze (`games/maze.cpp`): a mouse walks a grid maze, one cell per step, to the cheese.

use super::DistributionMode;
use super::engine::{
    AGENT, Asset, Engine, GameLogic, PLAYER, SPACE, TOPDOWN_BACKGROUNDS, WALL_OBJ,
};
use super::mazegen::{MAZE_OFFSET, MazeGen};

/// Grid id of the cheese (the goal).
pub const GOAL: i32 = 2;
const REWARD: f32 = 10.0;

/// Maze's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct Maze {
    maze_dim: i32,
    world_dim: i32,
}

impl Maze {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.timeout = 500;
        eng.random_agent_start = false;
        eng.has_useful_vel_info = false;
        eng.out_of_bounds_object = WALL_OBJ;
        eng.visibility = 8.0;
    }

    /// Side of the square world of a distribution mode.
    pub fn world_dim(mode: DistributionMode) -> i32 {
        match mode {
            DistributionMode::Easy => 15,
            DistributionMode::Hard => 25,
        }
    }
}

impl GameLogic for Maze {
    fn backgrounds(&self) -> &'static [&'static str] {
        TOPDOWN_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            WALL_OBJ => &[("kenney/Ground/Sand/sandCenter.png", 128, 128)],
            GOAL => &[("misc_assets/cheese.png", 27, 27)],
            PLAYER => &[("kenney/Enemies/mouse_move.png", 128, 128)],
            _ => &[],
        }
    }

    fn choose_world_dim(&mut self, eng: &mut Engine) {
        self.world_dim = Self::world_dim(eng.distribution_mode);
        eng.main_width = self.world_dim;
        eng.main_height = self.world_dim;
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        eng.grid_step = true;

        self.maze_dim = eng.rand_gen.randn((self.world_dim - 1) / 2) * 2 + 3;
        let margin = (self.world_dim - self.maze_dim) / 2;
        let mut maze_gen = MazeGen::new(self.maze_dim);
        eng.center_agent = false;

        let agent = eng.agent();
        agent.rx = 0.5;
        agent.ry = 0.5;
        agent.x = margin as f32 + 0.5;
        agent.y = margin as f32 + 0.5;

        maze_gen.generate_maze(&mut eng.rand_gen);
        maze_gen.place_objects(&mut eng.rand_gen, GOAL, 1);

        for i in 0..eng.grid_size {
            eng.set_obj_index(i, WALL_OBJ);
        }
        for i in 0..self.maze_dim {
            for j in 0..self.maze_dim {
                let kind = maze_gen.grid.at(i + MAZE_OFFSET, j + MAZE_OFFSET);
                eng.set_obj(margin + i, margin + j, kind);
            }
        }
        if margin > 0 {
            for i in 0..self.maze_dim + 2 {
                eng.set_obj(margin - 1, margin + i - 1, WALL_OBJ);
                eng.set_obj(margin + self.maze_dim, margin + i - 1, WALL_OBJ);
                eng.set_obj(margin + i - 1, margin - 1, WALL_OBJ);
                eng.set_obj(margin + i - 1, margin + self.maze_dim, WALL_OBJ);
            }
        }
    }

    fn set_action_xy(&mut self, eng: &mut Engine, move_action: i32) {
        eng.basic_set_action_xy(move_action);
        if eng.action_vx != 0.0 {
            eng.action_vy = 0.0;
        }
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);
        let avx = eng.action_vx;
        let agent = &mut eng.entities[AGENT];
        if avx > 0.0 {
            agent.is_reflected = true;
        }
        if avx < 0.0 {
            agent.is_reflected = false;
        }
        let (ix, iy) = (agent.x as i32, agent.y as i32);
        if eng.get_obj(ix, iy) == GOAL {
            eng.set_obj(ix, iy, SPACE);
            eng.step_data.reward += REWARD;
            eng.step_data.level_complete = true;
        }
        eng.step_data.done = eng.step_data.reward > 0.0;
    }
}
