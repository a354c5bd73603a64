//! Miner (`games/miner.cpp`): dig through dirt on a grid, collect every diamond while boulders
//! and diamonds fall, then reach the exit.

use super::DistributionMode;
use super::engine::{AGENT, Asset, Engine, GameLogic, PLATFORM_BACKGROUNDS, PLAYER, SPACE};

/// Grid id of a resting boulder.
pub const BOULDER: i32 = 1;
/// Grid id of a resting diamond.
pub const DIAMOND: i32 = 2;
/// Grid id of a falling boulder.
pub const MOVING_BOULDER: i32 = 3;
/// Grid id of a falling diamond.
pub const MOVING_DIAMOND: i32 = 4;
/// Entity type of an enemy (declared by the C++, never spawned).
pub const ENEMY: i32 = 5;
/// Entity type of the exit.
pub const EXIT: i32 = 6;
/// Grid id of dirt.
pub const DIRT: i32 = 9;
/// What lies outside the world (blocks the agent).
pub const OOB_WALL: i32 = 10;
const COMPLETION_BONUS: f32 = 10.0;
const DIAMOND_REWARD: f32 = 1.0;

/// Miner's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct Miner {
    /// Diamonds left after the last step; kept across resets like the C++ member.
    diamonds_remaining: i32,
}

impl Miner {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.main_width = 20;
        eng.main_height = 20;
        eng.mixrate = 0.5;
        eng.maxspeed = 0.5;
        eng.has_useful_vel_info = false;
        eng.out_of_bounds_object = OOB_WALL;
        eng.visibility = 8.0;
    }

    /// Side of the square world of a distribution mode.
    pub fn world_dim(mode: DistributionMode) -> i32 {
        match mode {
            DistributionMode::Easy => 10,
            DistributionMode::Hard => 20,
        }
    }

    fn agent_index(eng: &Engine) -> i32 {
        let a = &eng.entities[AGENT];
        a.y as i32 * eng.main_width + a.x as i32
    }

    fn is_free(eng: &Engine, idx: i32) -> bool {
        eng.get_obj_index(idx) == SPACE && Self::agent_index(eng) != idx
    }

    fn choose_new_vel(eng: &mut Engine, idx: usize) {
        let horizontal = eng.rand_gen.randbool();
        let vel = (eng.rand_gen.randn(2) * 2 - 1) as f32;
        let e = &mut eng.entities[idx];
        if horizontal {
            e.vx = vel;
            e.vy = 0.0;
        } else {
            e.vx = 0.0;
            e.vy = vel;
        }
    }

    /// Pushes a boulder one cell sideways when the agent walks into it and the cell behind is
    /// empty.
    fn handle_push(eng: &mut Engine) {
        let agent_idx = Self::agent_index(eng);
        let agent_x = agent_idx % eng.main_width;
        let (avx, vx) = (eng.action_vx, eng.entities[AGENT].vx);
        if avx == 1.0
            && vx == 0.0
            && agent_x < eng.main_width - 2
            && eng.get_obj_index(agent_idx + 1) == BOULDER
            && eng.get_obj_index(agent_idx + 2) == SPACE
        {
            eng.set_obj_index(agent_idx + 1, SPACE);
            eng.set_obj_index(agent_idx + 2, BOULDER);
            eng.entities[AGENT].x += 1.0;
        } else if avx == -1.0
            && vx == 0.0
            && agent_x > 1
            && eng.get_obj_index(agent_idx - 1) == BOULDER
            && eng.get_obj_index(agent_idx - 2) == SPACE
        {
            eng.set_obj_index(agent_idx - 1, SPACE);
            eng.set_obj_index(agent_idx - 2, BOULDER);
            eng.entities[AGENT].x -= 1.0;
        }
    }
}

fn moving_type(kind: i32) -> i32 {
    match kind {
        DIAMOND => MOVING_DIAMOND,
        BOULDER => MOVING_BOULDER,
        other => other,
    }
}

fn stationary_type(kind: i32) -> i32 {
    match kind {
        MOVING_DIAMOND => DIAMOND,
        MOVING_BOULDER => BOULDER,
        other => other,
    }
}

fn is_moving(kind: i32) -> bool {
    kind == MOVING_BOULDER || kind == MOVING_DIAMOND
}

fn is_round(kind: i32) -> bool {
    matches!(kind, BOULDER | MOVING_BOULDER | DIAMOND | MOVING_DIAMOND)
}

impl GameLogic for Miner {
    fn backgrounds(&self) -> &'static [&'static str] {
        PLATFORM_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            PLAYER => &[("misc_assets/robot_greenDrive1.png", 158, 120)],
            BOULDER => &[("misc_assets/elementStone007.png", 70, 70)],
            DIAMOND => &[("misc_assets/gemBlue.png", 72, 51)],
            EXIT => &[("misc_assets/window.png", 128, 128)],
            DIRT => &[("misc_assets/dirt.png", 16, 16)],
            OOB_WALL => &[("misc_assets/tile_bricksGrey.png", 64, 64)],
            _ => &[],
        }
    }

    fn is_blocked(&mut self, eng: &Engine, src: usize, target: i32, _is_horizontal: bool) -> bool {
        if target == super::engine::WALL_OBJ || target == eng.out_of_bounds_object {
            return true;
        }
        eng.entities[src].kind == PLAYER
            && (target == BOULDER || target == MOVING_BOULDER || target == OOB_WALL)
    }

    /// `MinerGame::image_for_type`: falling boulders and diamonds look like resting ones.
    fn image_for_type(&self, _eng: &Engine, kind: i32) -> i32 {
        match kind {
            MOVING_BOULDER => BOULDER,
            MOVING_DIAMOND => DIAMOND,
            _ => kind.abs(),
        }
    }

    fn will_reflect(&self, src: i32, target: i32) -> bool {
        src == ENEMY
            && matches!(
                target,
                BOULDER | DIAMOND | MOVING_BOULDER | MOVING_DIAMOND | OOB_WALL
            )
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        match eng.entities[idx].kind {
            ENEMY => eng.step_data.done = true,
            EXIT if self.diamonds_remaining == 0 => {
                eng.step_data.reward += COMPLETION_BONUS;
                eng.step_data.level_complete = true;
                eng.step_data.done = true;
            }
            _ => {}
        }
    }

    fn set_action_xy(&mut self, eng: &mut Engine, move_action: i32) {
        eng.basic_set_action_xy(move_action);
        if eng.action_vx != 0.0 {
            eng.action_vy = 0.0;
        }
    }

    fn choose_world_dim(&mut self, eng: &mut Engine) {
        let dim = Self::world_dim(eng.distribution_mode);
        eng.main_width = dim;
        eng.main_height = dim;
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.basic_game_reset(self);
        let agent = eng.agent();
        agent.rx = 0.5;
        agent.ry = 0.5;

        let w = eng.main_width;
        let main_area = eng.main_height * w;
        eng.center_agent = false;
        eng.grid_step = true;

        let diamond_pct = 12.0f32 / 400.0;
        let boulder_pct = 80.0f32 / 400.0;
        let num_diamonds = (diamond_pct * eng.grid_size as f32) as i32;
        let num_boulders = (boulder_pct * eng.grid_size as f32) as i32;

        let obj_idxs = eng
            .rand_gen
            .simple_choose(main_area, num_diamonds + num_boulders + 1);
        let (agent_x, agent_y) = (obj_idxs[0] % w, obj_idxs[0] / w);
        let agent = eng.agent();
        agent.x = (f64::from(agent_x) + 0.5) as f32;
        agent.y = (f64::from(agent_y) + 0.5) as f32;

        for i in 0..main_area {
            eng.set_obj_index(i, DIRT);
        }
        for &cell in &obj_idxs[1..=num_diamonds as usize] {
            eng.set_obj_index(cell, DIAMOND);
        }
        for &cell in &obj_idxs[1 + num_diamonds as usize..] {
            eng.set_obj_index(cell, BOULDER);
        }

        // taken before the agent's cell is cleared, so that cell counts as dirt here
        let dirt_cells = eng.cells_with_type(DIRT);
        eng.set_obj(agent_x, agent_y, SPACE);
        for i in -1..=1 {
            for j in -1..=1 {
                let (ox, oy) = (agent_x + i, agent_y + j);
                if eng.get_obj(ox, oy) == BOULDER {
                    eng.set_obj(ox, oy, DIRT);
                }
            }
        }

        let exit_candidates: Vec<i32> = dirt_cells
            .into_iter()
            .filter(|&cell| {
                let above = eng.get_obj_index(cell + w);
                above == DIRT || above == eng.out_of_bounds_object
            })
            .collect();
        assert!(
            !exit_candidates.is_empty(),
            "miner level without an exit cell"
        );
        let exit_cell = exit_candidates[eng.rand_gen.randn(exit_candidates.len() as i32) as usize];
        eng.set_obj_index(exit_cell, SPACE);
        let ex = (f64::from(exit_cell % w) + 0.5) as f32;
        let ey = (f64::from(exit_cell / w) + 0.5) as f32;
        let e = eng.add_entity(ex, ey, 0.0, 0.0, 0.5, EXIT);
        eng.entities[e].render_z = -1;
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);

        eng.face_agent_along_action(false);

        Self::handle_push(eng);

        let (ax, ay) = (eng.entities[AGENT].x as i32, eng.entities[AGENT].y as i32);
        let agent_obj = eng.get_obj(ax, ay);
        if agent_obj == DIAMOND {
            eng.step_data.reward += DIAMOND_REWARD;
        }
        if agent_obj == DIRT || agent_obj == DIAMOND {
            eng.set_obj(ax, ay, SPACE);
        }

        let w = eng.main_width;
        let main_area = w * eng.main_height;
        let mut diamonds = 0;
        for idx in 0..main_area {
            let obj = eng.get_obj_index(idx);
            let obj_x = idx % w;
            let a = &eng.entities[AGENT];
            // a double expression truncated to int
            let agent_idx = ((f64::from(a.y) - 0.5) * f64::from(w) + (f64::from(a.x) - 0.5)) as i32;
            let stat = stationary_type(obj);
            if stat == DIAMOND {
                diamonds += 1;
            }
            if !is_round(obj) {
                continue;
            }
            let below = idx - w;
            let obj2 = eng.get_obj_index(below);
            let agent_below = agent_idx == below;
            if obj2 == SPACE && !agent_below {
                eng.set_obj_index(idx, SPACE);
                eng.set_obj_index(below, moving_type(obj));
            } else if agent_below && is_moving(obj) {
                eng.step_data.done = true;
            } else if is_round(obj2)
                && obj_x > 0
                && Self::is_free(eng, idx - 1)
                && Self::is_free(eng, idx - w - 1)
            {
                eng.set_obj_index(idx, SPACE);
                eng.set_obj_index(idx - 1, stat);
            } else if is_round(obj2)
                && obj_x < w - 1
                && Self::is_free(eng, idx + 1)
                && Self::is_free(eng, idx - w + 1)
            {
                eng.set_obj_index(idx, SPACE);
                eng.set_obj_index(idx + 1, stat);
            } else {
                eng.set_obj_index(idx, stat);
            }
        }
        self.diamonds_remaining = diamonds;

        for i in 0..eng.entities.len() {
            if eng.entities[i].kind == ENEMY && eng.rand_gen.randn(6) == 0 {
                Self::choose_new_vel(eng, i);
            }
        }
    }
}
