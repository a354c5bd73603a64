//! Chaser (`games/chaser.cpp`): a Pac-Man-like maze; eat every orb, and after taking a large
//! orb eat the enemies for a while instead of being caught by them.

use super::DistributionMode;
use super::draw::Frame;
use super::engine::{
    AGENT, Asset, Engine, GameLogic, PLAYER, SPACE, TOPDOWN_SIMPLE_BACKGROUNDS, WALL_OBJ,
};
use super::mazegen::{MAZE_OFFSET, MazeGen};
use super::painter::RectF;

/// Entity type of a large orb (makes the enemies edible for a while).
pub const LARGE_ORB: i32 = 2;
/// Sprite of an edible enemy.
pub const ENEMY_WEAK: i32 = 3;
/// Entity type of an enemy egg (hatches into an enemy after 50 steps).
pub const ENEMY_EGG: i32 = 4;
/// Grid id of a maze wall.
pub const MAZE_WALL: i32 = 5;
/// Entity type of an enemy (also its first animation sprite).
pub const ENEMY: i32 = 6;
/// Second enemy animation sprite.
pub const ENEMY2: i32 = 7;
/// Third enemy animation sprite.
pub const ENEMY3: i32 = 8;
/// Temporary grid id used while the level is built.
pub const MARKER: i32 = 1001;
/// Grid id of a small orb (drawn as a green square).
pub const ORB: i32 = 1002;
const ORB_REWARD: f32 = 0.04;
/// Side of a small orb's square, in cells.
const ORB_DIM: f32 = 0.3;
const COMPLETION_BONUS: f32 = 10.0;
const INVALID_IDX: i32 = -2;
const EAT_TIMEOUT: i32 = 75;
const EGG_TIMEOUT: i32 = 50;

/// Chaser's own state on top of the engine.
#[derive(Debug, Clone, Default)]
pub(crate) struct Chaser {
    /// Non-wall cells (where new eggs may appear).
    free_cells: Vec<i32>,
    is_space: Vec<bool>,
    eat_time: i32,
    total_enemies: i32,
    total_orbs: i32,
    orbs_collected: i32,
    maze_dim: i32,
}

impl Chaser {
    /// The settings of the C++ constructor.
    pub fn configure(eng: &mut Engine) {
        eng.mixrate = 1.0;
        eng.maxspeed = 0.5;
        eng.has_useful_vel_info = false;
    }

    fn can_eat_enemies(&self, eng: &Engine) -> bool {
        eng.cur_time - self.eat_time < EAT_TIMEOUT
    }

    fn spawn_egg(&self, eng: &mut Engine, cell: i32) {
        let x = (f64::from(cell % self.maze_dim) + 0.5) as f32;
        let y = (f64::from(cell / self.maze_dim) + 0.5) as f32;
        let e = eng.add_entity(x, y, 0.0, 0.0, 0.5, ENEMY_EGG);
        eng.entities[e].health = EGG_TIMEOUT as f32;
    }

    fn grid_idx(eng: &Engine, x: i32, y: i32) -> i32 {
        eng.to_grid_idx(x, y).unwrap_or(INVALID_IDX)
    }

    fn manhattan_dist(eng: &Engine, a: i32, b: i32) -> i32 {
        let w = eng.main_width;
        ((a % w) - (b % w)).abs() + ((a / w) - (b / w)).abs()
    }

    /// The 4-neighbours inside the grid, in the C++ order (-x, -y, +y, +x).
    fn adjacent(eng: &Engine, idx: i32) -> Vec<i32> {
        let (x, y) = (idx % eng.main_width, idx / eng.main_width);
        [(-1, 0), (0, -1), (0, 1), (1, 0)]
            .into_iter()
            .filter_map(|(dx, dy)| eng.to_grid_idx(x + dx, y + dy))
            .collect()
    }

    /// Picks a new heading for the enemy `i` standing still or at a cell centre: towards the
    /// agent (away from it while edible) on even step ints, a random open way otherwise, never
    /// straight back.
    fn steer_enemy(&self, eng: &mut Engine, i: usize, vscale: f32) {
        let (ex, ey, evx, evy) = {
            let e = &eng.entities[i];
            (e.x, e.y, e.vx, e.vy)
        };
        let x = (f64::from(ex) - 0.5) as f32;
        let y = (f64::from(ey) - 0.5) as f32;
        let dist_scale = if self.can_eat_enemies(eng) { -1 } else { 1 };
        let enemy_idx = Self::grid_idx(eng, x as i32, y as i32);
        let (ax, ay) = (eng.entities[AGENT].x, eng.entities[AGENT].y);
        let agent_idx = Self::grid_idx(eng, ax as i32, ay as i32);
        let at_junction = (f64::from(x) - f64::from(x).round()).abs()
            + (f64::from(y) - f64::from(y).round()).abs()
            < 0.01;
        let aggressive = eng.step_rand_int % 2 == 0;
        if !((evx == 0.0 && evy == 0.0) || at_junction) {
            return;
        }
        let px = (f64::from(x) - sign(evx)) as i32;
        let py = (f64::from(y) - sign(evy)) as i32;
        let prev_idx = Self::grid_idx(eng, px, py);
        let mut min_dist = 2 * eng.main_width;
        let mut options = Vec::new();
        for adj in Self::adjacent(eng, enemy_idx) {
            if !self.is_space[adj as usize] || adj == prev_idx {
                continue;
            }
            if aggressive {
                let md = Self::manhattan_dist(eng, adj, agent_idx) * dist_scale;
                if md < min_dist {
                    min_dist = md;
                    options.clear();
                    options.push(adj);
                } else if md == min_dist {
                    options.push(adj);
                }
            } else {
                options.push(adj);
            }
        }
        // the C++ divides by zero here; the no-dead-end maze never leaves an enemy without a way
        if options.is_empty() {
            return;
        }
        let neighbor = options[(eng.step_rand_int as usize) % options.len()];
        let nx = (neighbor % eng.main_width) as f32;
        let ny = (neighbor / eng.main_width) as f32;
        let e = &mut eng.entities[i];
        e.vx = (nx - x) * vscale;
        e.vy = (ny - y) * vscale;
    }
}

/// The C++ `sign(double)`.
fn sign(x: f32) -> f64 {
    if x > 0.0 {
        1.0
    } else if x == 0.0 {
        0.0
    } else {
        -1.0
    }
}

impl GameLogic for Chaser {
    fn backgrounds(&self) -> &'static [&'static str] {
        TOPDOWN_SIMPLE_BACKGROUNDS
    }

    fn asset_for_type(&self, kind: i32) -> &'static [Asset] {
        match kind {
            PLAYER => &[("misc_assets/enemyFloating_1b.png", 46, 46)],
            ENEMY => &[("misc_assets/enemyFlying_1.png", 64, 64)],
            ENEMY2 => &[("misc_assets/enemyFlying_2.png", 64, 64)],
            ENEMY3 => &[("misc_assets/enemyFlying_3.png", 64, 64)],
            LARGE_ORB => &[("misc_assets/yellowCrystal.png", 36, 34)],
            ENEMY_WEAK => &[("misc_assets/enemyWalking_1b.png", 48, 48)],
            ENEMY_EGG => &[("misc_assets/enemySpikey_1b.png", 44, 44)],
            MAZE_WALL => &[("misc_assets/tileStone_slope.png", 16, 16)],
            _ => &[],
        }
    }

    fn update_agent_velocity(&mut self, eng: &mut Engine) {
        let (avx, avy, maxspeed) = (eng.action_vx, eng.action_vy, eng.maxspeed);
        let a = eng.agent();
        if avx != 0.0 {
            a.vx = maxspeed * avx;
        }
        if avy != 0.0 {
            a.vy = maxspeed * avy;
        }
        a.vx = (sign(a.vx) * f64::from(maxspeed)) as f32;
        a.vy = (sign(a.vy) * f64::from(maxspeed)) as f32;
    }

    fn is_blocked(&mut self, eng: &Engine, _src: usize, target: i32, _is_horizontal: bool) -> bool {
        target == MAZE_WALL || target == WALL_OBJ || target == eng.out_of_bounds_object
    }

    /// `ChaserGame::image_for_type`: an enemy is drawn weak while it can be eaten, otherwise
    /// animated through its three sprites (1, 2, 3, 2, … every 2 steps).
    fn image_for_type(&self, eng: &Engine, kind: i32) -> i32 {
        if kind == ENEMY {
            if self.can_eat_enemies(eng) {
                ENEMY_WEAK
            } else {
                let mut rem = (eng.cur_time / 2) % 4;
                if rem == 3 {
                    rem = 1;
                }
                ENEMY + rem
            }
        } else {
            kind.abs()
        }
    }

    /// `ChaserGame::draw_grid_obj`: a small orb is a green square `ORB_DIM` of its cell,
    /// centred (the base class would fill other types with a monochrome colour; the grid holds
    /// no others when drawn).
    fn draw_grid_obj(&self, _eng: &Engine, f: &mut Frame, rect: RectF, kind: i32, _theme: i32) {
        if kind == ORB {
            // `(1 - ORB_DIM)` and `ORB_DIM` are floats, the rect's sides qreal
            let margin = f64::from(1.0 - ORB_DIM);
            let dim = f64::from(ORB_DIM);
            let r = RectF::new(
                rect.x + rect.w * margin / 2.0,
                rect.y + rect.h * margin / 2.0,
                rect.w * dim,
                rect.h * dim,
            );
            f.p.fill_rect(r, [0, 255, 0], 255);
        }
    }

    fn handle_agent_collision(&mut self, eng: &mut Engine, idx: usize) {
        match eng.entities[idx].kind {
            LARGE_ORB => {
                self.eat_time = eng.cur_time;
                eng.step_data.reward += ORB_REWARD;
                eng.entities[idx].will_erase = true;
            }
            ENEMY => {
                if self.can_eat_enemies(eng) {
                    eng.entities[idx].will_erase = true;
                } else {
                    eng.step_data.done = true;
                }
            }
            _ => {}
        }
    }

    fn choose_world_dim(&mut self, eng: &mut Engine) {
        eng.main_width = self.maze_dim;
        eng.main_height = self.maze_dim;
    }

    fn game_reset(&mut self, eng: &mut Engine) {
        let extra_orb_sign = match eng.distribution_mode {
            DistributionMode::Easy => {
                self.maze_dim = 11;
                self.total_enemies = 3;
                0
            }
            DistributionMode::Hard => {
                self.maze_dim = 13;
                self.total_enemies = 3;
                -1
            }
        };
        eng.basic_game_reset(self);
        eng.center_agent = false;
        let agent = eng.agent();
        agent.rx = 0.5;
        agent.ry = 0.5;
        self.eat_time = -EAT_TIMEOUT;

        let md = self.maze_dim;
        let (w, h) = (eng.main_width, eng.main_height);
        eng.fill_elem(0, 0, w, h, MAZE_WALL);

        let mut maze_gen = MazeGen::new(md);
        maze_gen.generate_maze_no_dead_ends(&mut eng.rand_gen);

        const NUM_QUADRANTS: i32 = 4;
        let extra_quad = eng.rand_gen.randn(NUM_QUADRANTS);
        let orbs_for_quadrant: Vec<i32> = (0..NUM_QUADRANTS)
            .map(|i| 1 + if i == extra_quad { extra_orb_sign } else { 0 })
            .collect();
        let mut quadrants: Vec<Vec<i32>> = vec![Vec::new(); NUM_QUADRANTS as usize];
        let half = f64::from(md) / 2.0;
        for i in 0..md {
            for j in 0..md {
                let obj = maze_gen.grid.at(i + MAZE_OFFSET, j + MAZE_OFFSET);
                eng.set_obj(i, j, if obj == WALL_OBJ { MAZE_WALL } else { obj });
                if obj == SPACE {
                    let idx = j * md + i;
                    let q =
                        usize::from(f64::from(i) >= half) * 2 + usize::from(f64::from(j) >= half);
                    quadrants[q].push(idx);
                }
            }
        }

        for (quadrant, &num_orbs) in quadrants.iter().zip(&orbs_for_quadrant) {
            let picks = eng.rand_gen.simple_choose(quadrant.len() as i32, num_orbs);
            for j in picks {
                let cell = quadrant[j as usize];
                let x = (f64::from(cell % w) + 0.5) as f32;
                let y = (f64::from(cell / w) + 0.5) as f32;
                eng.add_entity(x, y, 0.0, 0.0, 0.4, LARGE_ORB);
                eng.set_obj_index(cell, MARKER);
            }
        }

        let free_cells = eng.cells_with_type(SPACE);
        let picks = eng
            .rand_gen
            .simple_choose(free_cells.len() as i32, 1 + self.total_enemies);
        let start = free_cells[picks[0] as usize];
        let agent = eng.agent();
        agent.x = (f64::from(start % md) + 0.5) as f32;
        agent.y = (f64::from(start / md) + 0.5) as f32;
        for &p in &picks[1..] {
            let cell = free_cells[p as usize];
            eng.set_obj_index(cell, MARKER);
            self.spawn_egg(eng, cell);
        }
        // every free cell, egg cells included, gets a small orb; only large-orb cells stay marked
        for &cell in &free_cells {
            eng.set_obj_index(cell, ORB);
        }
        self.total_orbs = free_cells.len() as i32;
        self.orbs_collected = 0;
        for cell in eng.cells_with_type(MARKER) {
            eng.set_obj_index(cell, SPACE);
        }

        self.is_space = (0..eng.grid_size)
            .map(|i| eng.get_obj_index(i) != MAZE_WALL)
            .collect();
        self.free_cells = (0..eng.grid_size)
            .filter(|&i| self.is_space[i as usize])
            .collect();
    }

    fn game_step(&mut self, eng: &mut Engine) {
        eng.basic_game_step(self);

        let default_enemy_speed = 0.5f32;
        let vscale = if self.can_eat_enemies(eng) {
            (f64::from(default_enemy_speed) * 0.5) as f32
        } else {
            default_enemy_speed
        };

        let mut num_enemies = 0;
        for j in (0..eng.entities.len()).rev() {
            match eng.entities[j].kind {
                ENEMY_EGG => {
                    num_enemies += 1;
                    let egg = &mut eng.entities[j];
                    egg.health -= 1.0;
                    if egg.health == 0.0 {
                        egg.will_erase = true;
                        let (x, y) = (egg.x, egg.y);
                        let e = eng.add_entity(x, y, 0.0, 0.0, 0.5, ENEMY);
                        eng.entities[e].smart_step = true;
                    }
                }
                ENEMY => {
                    num_enemies += 1;
                    self.steer_enemy(eng, j, vscale);
                }
                _ => {}
            }
        }

        if num_enemies < self.total_enemies {
            let cell = self.free_cells[(eng.step_rand_int as usize) % self.free_cells.len()];
            self.spawn_egg(eng, cell);
        }

        let a = &eng.entities[AGENT];
        let agent_idx = a.y as i32 * eng.main_width + a.x as i32;
        if eng.get_obj_index(agent_idx) == ORB {
            eng.set_obj_index(agent_idx, SPACE);
            eng.step_data.reward += ORB_REWARD;
            self.orbs_collected += 1;
        }
        if self.orbs_collected == self.total_orbs {
            eng.step_data.reward += COMPLETION_BONUS;
            eng.step_data.level_complete = true;
            eng.step_data.done = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procgen::{GameId, Logic, ProcgenGame, ProcgenOptions};

    /// A script that places the agent on one orb after another (with the enemies removed)
    /// collects every orb: each gives `ORB_REWARD`, the last one also the completion bonus,
    /// and ends the level as complete.
    #[test]
    fn eating_the_last_orb_completes_the_level_with_the_bonus() {
        for mode in [DistributionMode::Easy, DistributionMode::Hard] {
            let opts = ProcgenOptions {
                distribution_mode: mode,
                num_levels: 1,
                ..ProcgenOptions::new(GameId::Chaser)
            };
            let mut game = ProcgenGame::new(opts).unwrap();
            let total = match &game.logic {
                Logic::Chaser(c) => c.total_orbs,
                _ => unreachable!("a chaser game"),
            };
            assert!(total > 0);
            for eaten in 1..=total {
                if let Logic::Chaser(c) = &mut game.logic {
                    c.total_enemies = 0;
                }
                let eng = &mut game.engine;
                eng.entities
                    .retain(|e| !matches!(e.kind, ENEMY | ENEMY_EGG | LARGE_ORB));
                let cell = eng.cells_with_type(ORB)[0];
                let w = eng.main_width;
                let agent = eng.agent();
                agent.x = (cell % w) as f32 + 0.5;
                agent.y = (cell / w) as f32 + 0.5;
                let (reward, first) = game.act(4); // NOOP
                if eaten < total {
                    assert_eq!((reward, first), (ORB_REWARD, false), "{mode:?} orb {eaten}");
                } else {
                    assert_eq!(reward, ORB_REWARD + COMPLETION_BONUS, "{mode:?}");
                    assert!(first && game.level_complete(), "{mode:?}");
                }
            }
        }
    }
}
