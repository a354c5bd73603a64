//! Jumper (`games/jumper.cpp`): a bunny double-jumps through an open cave to a carrot, avoiding
//! the spikes on the ground.

use std::collections::BTreeSet;

use super::DistributionMode;
use super::draw::{self, Frame};
use super::engine::{
    AGENT, Asset, Engine, Entity, GameLogic, PLATFORM_BACKGROUNDS, PLAYER, SPACE, TRAIL, WALL_OBJ,
};
use super::mazegen::MazeGen;
use super::painter::RectF;
use super::roomgen;

/// Entity type of the carrot (the goal).
pub const GOAL: i32 = 1;
/// Entity type of a spike (grid id while the level is built).
pub const SPIKE: i32 = 2;
/// Grid id of the cave wall.
pub const CAVEWALL: i32 = 6;
/// Grid id of a cave wall with open space above it.
pub const CAVEWALL_TOP: i32 = 7;
/// Sprite of the jumping agent.
pub const PLAYER_JUMP: i32 = 9;
/// First walking-left sprite.
pub const PLAYER_LEFT1: i32 = 10;
/// Second walking-left sprite.
pub const PLAYER_LEFT2: i32 = 11;
/// First walking-right sprite.
pub const PLAYER_RIGHT1: i32 = 12;
/// Second walking-right sprite.
pub const PLAYER_RIGHT2: i32 = 13;
const GOAL_REWARD: f32 = 10.0;
/// World cells per maze cell of the layout maze.
const MAZE_SCALE: i32 = 3;
/// Steps after a jump before the next one.
const JUMP_COOLDOWN: i32 = 3;
const NUM_WALL_THEMES: i32 = 4;
/// Jumps the agent may chain before it touches ground again.
const MAX_JUMPS: i32 = 2;
/// Chance of a wall in a cell of a maze wall / of a maze corridor (`double` literals).
const WALL_PROB_IN_WALL: f64 = 0.8;
const WALL_PROB_IN_CORRIDOR: f64 = 0.2;
/// Chance of a spike on flat ground (a `float`).
const SPIKE_PROB: f32 = 0.2;
/// Widening of the path to the goal, in cells.
const PATH_WIDENING: i32 = 4;
const SPIKE_RX: f32 = 0.23;
const SPIKE_RY: f32 = 0.4;
const AGENT_RX: f32 = 0.254;
const AGENT_RY: f32 = 0.4;
/// Downward acceleration per step, and the fall speed it stops at.
const GRAVITY: f32 = 0.15;
const MAX_FALL_SPEED: f32 = 2.0;

const BUNNY_WALK1: [Asset; 1] = [("misc_assets/bunny2_walk1.png", 121, 201)];
const BUNNY_WALK2: [Asset; 1] = [("misc_assets/bunny2_walk2.png", 121, 207)];
const WALL_TOPS: [Asset; 4] = [
    ("platformer/tileBlue_05.png", 64, 64),
    ("platformer/tileGreen_05.png", 64, 64),
    ("platformer/tileYellow_06.png", 64, 64),
    ("platformer/tileBrown_06.png", 64, 53),
];
const WALLS: [Asset; 4] = [
    ("platformer/tileBlue_08.png", 64, 64),
    ("platformer/tileGreen_08.png", 64, 64),
    ("platformer/tileYellow_09.png", 64, 64),
    ("platformer/tileBrown_09.png", 64, 64),
];

/// Colour of the compass disc (`clock_color`).
const CLOCK_COLOR: [u8; 3] = [168, 166, 158];
/// Colour of the compass needle and the distance bar (`highlight_color`).
const HIGHLIGHT_COLOR: [u8; 3] = [252, 186, 3];
/// The puff under the agent on a jump in the air: white at alpha 120.
const PUFF_COLOR: [u8; 4] = [255, 255, 255, 120];

/// `get_theta`: the angle from `src` to `target` (float differences, `atan2`).
fn theta(src: &Entity, target: &Entity) -> f32 {
    let dx = target.x - src.x;
    let dy = target.y - src.y;
    dy.atan2(dx)
}

/// `get_distance`: float differences, `sqrt` of the float sum.
fn distance(p0: &Entity, p1: &Entity) -> f32 {
    let dx = p0.x - p1.x;
    let dy = p0.y - p1.y;
    (dx * dx + dy * dy).sqrt()
}

fn is_wall(kind: i32) -> bool {
    kind == CAVEWALL || kind == CAVEWALL_TOP
}

/// Jumper's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct Jumper {
    jump_count: i32,
    /// -1 on a step that starts a jump, else 0 (drawn as a puff under the agent).
    jump_delta: i32,
    jump_time: i32,
    has_support: bool,
    facing_right: bool,
    /// Theme of the cave wall tiles.
    pub wall_theme: i32,
}

impl Jumper {
    /// The settings of the C++ constructor (none beyond the engine's defaults).
    pub fn configure(_eng: &mut Engine) {}

    fn is_space_on_ground(eng: &Engine, x: i32, y: i32) -> bool {
        if eng.get_obj(x, y) != SPACE || eng.get_obj(x, y + 1) != SPACE {
            return false;
        }
        let below = eng.get_obj(x, y - 1);
        below == CAVEWALL || below == eng.out_of_bounds_object
    }

    fn is_top_wall(eng: &Engine, x: i32, y: i32) -> bool {
        eng.get_obj(x, y) == CAVEWALL && eng.get_obj(x, y + 1) == SPACE
    }

    fn is_left_wall(eng: &Engine, x: i32, y: i32) -> bool {
        eng.get_obj(x, y) == CAVEWALL && eng.get_obj(x + 1, y) == SPACE
    }

    fn is_right_wall(eng: &Engine, x: i32, y: i32) -> bool {
        eng.get_obj(x, y) == CAVEWALL && eng.get_obj(x - 1, y) == SPACE
    }

    fn can_support(eng: &Engine, obj: i32) -> bool {
        is_wall(obj) || obj == eng.out_of_bounds_object
    }

    /// `compass_dim` (set by the C++ `game_reset`): the compass side in world units.
    fn compass_dim(eng: &Engine) -> f32 {
        match eng.distribution_mode {
            DistributionMode::Easy => 3.0,
            DistributionMode::Hard => 2.0,
        }
    }

    /// `draw_compass`: a disc in the top-right corner with a needle towards the carrot, a bar
    /// below it as long as the distance to the carrot (in world diagonals), and a puff under the
    /// agent on a jump in the air.
    fn draw_compass(&self, eng: &Engine, f: &mut Frame) {
        let compass_dim = Self::compass_dim(eng);
        let view_dim = f.view.view_dim;
        // `view_dim - compass_dim - .25` is a double expression passed as a float
        let left = (f64::from(view_dim - compass_dim) - 0.25) as f32;
        let compass_rect = f.abs_rect(left, 0.25, compass_dim, compass_dim);
        f.p.draw_ellipse(
            compass_rect,
            Some([CLOCK_COLOR[0], CLOCK_COLOR[1], CLOCK_COLOR[2], 255]),
            Some((CLOCK_COLOR, 1)),
        );

        // `rect.width() / (256.0 / compass_dim)` in double, stored in a float, passed as the int
        // pen width of `set_pen_brush_color`
        let pen_thickness = (f.p.width() as f64 / (256.0 / f64::from(compass_dim))) as f32;
        let pen_width = pen_thickness as i32;
        let (ccx, ccy) = compass_rect.center();
        let (cx, cy) = (ccx as f32, ccy as f32);
        let cr = (compass_rect.w / 2.0 * 0.95) as f32;
        let agent = &eng.entities[AGENT];
        let goal = eng
            .entities
            .iter()
            .find(|e| e.kind == GOAL)
            .expect("jumper has a goal");
        let theta = theta(agent, goal);
        // the float arguments select `drawLine(int, int, int, int)`: each is truncated
        let x2 = cx + cr * theta.cos();
        let y2 = cy - cr * theta.sin();
        f.p.draw_line_pen(
            (f64::from(cx as i32), f64::from(cy as i32)),
            (f64::from(x2 as i32), f64::from(y2 as i32)),
            HIGHLIGHT_COLOR,
            pen_width,
        );

        let dist = distance(agent, goal);
        let dist_pct = (f64::from(dist) / (f64::from(eng.main_width) * 2f64.sqrt())) as f32;
        let bar_thickness = compass_dim / 8.0;
        let top = (0.25 + f64::from(compass_dim)) as f32;
        let dist_rect = f.abs_rect(left, top, compass_dim * dist_pct, bar_thickness);
        f.p.fill_rect(dist_rect, HIGHLIGHT_COLOR, 255);

        if self.jump_delta < 0 && !self.has_support {
            let r1 = f.object_rect(agent);
            // `QRect(int, int, int, int)` from qreal expressions: truncated
            let puff = RectF::new(
                f64::from(r1.x as i32),
                f64::from((r1.y + r1.h * (5.0 / 6.0)) as i32),
                f64::from(r1.w as i32),
                f64::from((r1.h / 3.0) as i32),
            );
            f.p.draw_ellipse(puff, Some(PUFF_COLOR), None);
        }
    }

    fn fill_grid(eng: &mut Engine, v: i32) {
        for i in 0..eng.grid_size {
            eng.set_obj_index(i, v);
        }
    }

    /// Random walls, denser inside the walls of a coarse no-dead-end maze, smoothed into caves
    /// with a cave-wall border.
    fn carve_caves(eng: &mut Engine) {
        let w = eng.main_width;
        let mut maze_gen = MazeGen::new(w / MAZE_SCALE);
        maze_gen.generate_maze_no_dead_ends(&mut eng.rand_gen);
        for i in 0..eng.grid_size {
            let obj = maze_gen
                .grid
                .at((i % w) / MAZE_SCALE + 1, (i / w) / MAZE_SCALE + 1);
            let prob = if obj == WALL_OBJ {
                WALL_PROB_IN_WALL
            } else {
                WALL_PROB_IN_CORRIDOR
            };
            // a float draw against a double literal: compared in double
            let v = if f64::from(eng.rand_gen.rand01()) < prob {
                WALL_OBJ
            } else {
                SPACE
            };
            eng.set_obj_index(i, v);
        }
        for _ in 0..2 {
            roomgen::update(eng);
        }
        let h = eng.main_height;
        for i in 0..w {
            eng.set_obj(i, 0, CAVEWALL);
            eng.set_obj(i, h - 1, CAVEWALL);
        }
        for i in 0..h {
            eng.set_obj(0, i, CAVEWALL);
            eng.set_obj(w - 1, i, CAVEWALL);
        }
    }

    /// Spikes on flat ground (marked in the grid first), then random gaps in walls three cells
    /// high.
    fn place_spikes_and_gaps(eng: &mut Engine) {
        let w = eng.main_width;
        for i in 0..eng.grid_size {
            let (x, y) = (i % w, i / w);
            if Self::is_space_on_ground(eng, x, y)
                && Self::is_space_on_ground(eng, x - 1, y)
                && Self::is_space_on_ground(eng, x + 1, y)
                && eng.rand_gen.rand01() < SPIKE_PROB
            {
                eng.set_obj(x, y, SPIKE);
            }
        }
        for i in 0..eng.grid_size {
            let (x, y) = (i % w, i / w);
            if (0..3).all(|k| Self::is_left_wall(eng, x, y + k)) {
                let dy = eng.rand_gen.randn(3);
                eng.set_obj(x, y + dy, SPACE);
            }
            if (0..3).all(|k| Self::is_right_wall(eng, x, y + k)) {
                let dy = eng.rand_gen.randn(3);
                eng.set_obj(x, y + dy, SPACE);
            }
        }
    }
}

impl GameLogic for Jumper {
    fn backgrounds(&self) -> &'static [&'static str] {
        PLATFORM_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            PLAYER => &[("misc_assets/bunny2_ready.png", 121, 191)],
            SPIKE => &[("misc_assets/spikeMan_stand.png", 90, 155)],
            GOAL => &[("misc_assets/carrot.png", 78, 70)],
            PLAYER_JUMP => &[("misc_assets/bunny2_jump.png", 150, 181)],
            PLAYER_RIGHT1 | PLAYER_LEFT1 => &BUNNY_WALK1,
            PLAYER_RIGHT2 | PLAYER_LEFT2 => &BUNNY_WALK2,
            CAVEWALL_TOP => &WALL_TOPS,
            CAVEWALL => &WALLS,
            _ => &[],
        }
    }

    /// `Jumper::image_for_type`: the bunny stands still on the ground, else walks (two frames
    /// alternating every 5 steps, the first in the air).
    fn image_for_type(&self, eng: &Engine, kind: i32) -> i32 {
        if kind == PLAYER {
            return match (eng.agent_walk_frame(self.has_support), self.facing_right) {
                (None, _) => PLAYER,
                (Some(true), true) => PLAYER_RIGHT1,
                (Some(false), true) => PLAYER_RIGHT2,
                (Some(true), false) => PLAYER_LEFT1,
                (Some(false), false) => PLAYER_LEFT2,
            };
        }
        kind.abs()
    }

    /// `Jumper::theme_for_grid_obj`: the level's wall theme for both wall kinds.
    fn theme_for_grid_obj(&self, _eng: &Engine, kind: i32) -> i32 {
        if is_wall(kind) { self.wall_theme } else { 0 }
    }

    /// `Jumper::game_draw`: the base picture, then the compass (every mode hra has; the C++
    /// skips it only in memory mode).
    fn game_draw(&self, eng: &Engine, f: &mut Frame) {
        draw::basic_game_draw(self, eng, f);
        self.draw_compass(eng, f);
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        match eng.entities[idx].kind {
            GOAL => {
                eng.step_data.reward += GOAL_REWARD;
                eng.step_data.level_complete = true;
                eng.step_data.done = true;
            }
            SPIKE => eng.step_data.done = true,
            _ => {}
        }
    }

    fn update_agent_velocity(&mut self, eng: &mut Engine) {
        let v_scale = self.agent_acceleration_scale();
        let (mixrate, maxspeed) = (eng.mixrate, eng.maxspeed);
        let (avx, avy) = (eng.action_vx, eng.action_vy);
        let a = eng.agent();
        a.vx = (1.0 - mixrate) * a.vx + mixrate * maxspeed * avx * v_scale;
        if avy != 0.0 {
            a.vy = maxspeed * avy * 2.0;
        }
    }

    fn is_blocked(&mut self, eng: &Engine, src: usize, target: i32, _is_horizontal: bool) -> bool {
        target == WALL_OBJ
            || target == eng.out_of_bounds_object
            || (eng.entities[src].kind == PLAYER && is_wall(target))
    }

    fn choose_world_dim(&mut self, eng: &mut Engine) {
        let dim = match eng.distribution_mode {
            DistributionMode::Easy => 20,
            DistributionMode::Hard => 40,
        };
        eng.main_width = dim;
        eng.main_height = dim;
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        eng.visibility = match eng.distribution_mode {
            DistributionMode::Easy => 12.0,
            DistributionMode::Hard => 16.0,
        };
        eng.basic_game_reset(self);
        eng.out_of_bounds_object = WALL_OBJ;

        self.wall_theme = eng.rand_gen.randn(NUM_WALL_THEMES);
        self.jump_count = 0;
        self.jump_delta = 0;
        self.jump_time = 0;
        self.has_support = false;
        self.facing_right = true;

        Self::carve_caves(eng);

        let best_room = roomgen::find_best_room(eng);
        assert!(!best_room.is_empty(), "jumper level without open cells");
        Self::fill_grid(eng, CAVEWALL);
        let free_cells: Vec<i32> = best_room.iter().copied().collect();
        for &i in &free_cells {
            eng.set_obj_index(i, SPACE);
        }
        let goal_cell = eng.rand_gen.choose_one(&free_cells);

        let w = eng.main_width;
        let agent_candidates: Vec<i32> = (0..eng.grid_size)
            .filter(|&i| Self::is_space_on_ground(eng, i % w, i / w))
            .collect();
        let agent_cell = eng.rand_gen.choose_one(&agent_candidates);

        // prune the cave to the widened path from the agent to the goal
        let goal_path = roomgen::find_path(eng, agent_cell, goal_cell);
        let mut wide_path: BTreeSet<i32> = goal_path.iter().copied().collect();
        roomgen::expand_room(eng, &mut wide_path, PATH_WIDENING);
        Self::fill_grid(eng, CAVEWALL);
        for &i in &wide_path {
            eng.set_obj_index(i, SPACE);
        }

        eng.spawn_entity_at_idx(goal_cell, 0.5, GOAL);
        Self::place_spikes_and_gaps(eng);

        // `(cell % w) + .5` is an exact double sum; `(cell / w) + ry` a float sum
        let a = eng.agent();
        a.x = (agent_cell % w) as f32 + 0.5;
        a.y = (agent_cell / w) as f32 + a.ry;

        for cell in eng.cells_with_type(SPIKE) {
            eng.set_obj_index(cell, SPACE);
            eng.add_entity_rxy(
                (cell % w) as f32 + 0.5,
                (cell / w) as f32 + SPIKE_RY,
                0.0,
                0.0,
                SPIKE_RX,
                SPIKE_RY,
                SPIKE,
            );
        }

        for i in 0..eng.grid_size {
            let (x, y) = (i % w, i / w);
            if Self::is_top_wall(eng, x, y) {
                eng.set_obj(x, y, CAVEWALL_TOP);
            }
        }

        let a = eng.agent();
        a.rx = AGENT_RX;
        a.ry = AGENT_RY;
        eng.out_of_bounds_object = CAVEWALL;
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

        // `agent->x - (agent->rx - .01)` and the like are double expressions
        let (below_1, below_2) = eng.cells_below_agent();

        self.jump_delta = 0;
        self.has_support = Self::can_support(eng, below_1) || Self::can_support(eng, below_2);
        if self.has_support {
            self.jump_count = MAX_JUMPS;
        }
        if eng.action_vy == 1.0
            && self.jump_count > 0
            && eng.cur_time - self.jump_time > JUMP_COOLDOWN
        {
            self.jump_count -= 1;
            self.jump_delta = -1;
        } else {
            eng.action_vy = 0.0;
        }
        if eng.action_vy > 0.0 {
            self.jump_time = eng.cur_time;
        }
        eng.action_vrot = 0.0;
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);

        eng.face_agent_along_action(false);

        let a = &eng.entities[AGENT];
        let (x, y, ry, vx, vy) = (a.x, a.y, a.ry, a.vx, a.vy);
        // `fabs(float)` sums in float, compared with the double `.05`
        if f64::from(vx.abs() + vy.abs()) > 0.05 {
            let trail_y = (f64::from(y) - f64::from(ry) * 0.5) as f32;
            let t = eng.add_entity_rxy(x, trail_y, 0.0, 0.01, 0.3, 0.2, TRAIL);
            let trail = &mut eng.entities[t];
            trail.expire_time = 8;
            trail.alpha = 0.5;
        }

        let a = eng.agent();
        if a.vy > -MAX_FALL_SPEED {
            a.vy -= GRAVITY;
        }
    }
}
