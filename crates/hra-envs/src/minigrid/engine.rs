//! The MiniGrid engine (docs/minigrid.md §4, §5): the env, `reset` (a [`Layout`] generating
//! into its `State`), `set_state` for trace replays, and `step`. The agent's view is
//! `view.rs`, the RGB renders `render.rs` (the text render is `ascii.rs`), the level generators
//! `multiroom.rs` and `fourrooms.rs`; this module calls them, they do not know the env.

use std::fmt;
use std::sync::Arc;

use super::Action;
use super::ascii;
use super::grid::{DIR_TO_VEC, Grid};
use super::level::{Generator, Layout, Room, State};
use super::objects::{Color, Obj};
use super::render::{self, Atlas, TILE};
use super::rng::NumpyRng;
use super::view::{VIEW, View, ViewOffsets};
use crate::{Env, EnvError, EnvSpec, ObsMode, Step};

/// A MiniGrid environment: a [`Layout`] plus the engine. See the [module docs](super).
#[derive(Clone)]
pub struct MiniGrid {
    pub(super) spec: EnvSpec,
    pub(super) layout: Arc<dyn Layout>,
    pub(super) obs_mode: ObsMode,
    /// Where the agent's view cells lie in the grid's packed codes.
    pub(super) offsets: ViewOffsets,
    pub(super) st: State,
}

impl fmt::Debug for MiniGrid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MiniGrid")
            .field("id", &self.spec.id)
            .field("obs_mode", &self.obs_mode)
            .field("agent_pos", &self.st.agent_pos)
            .field("agent_dir", &self.st.agent_dir)
            .field("step_count", &self.st.step_count)
            .finish_non_exhaustive()
    }
}

/// The spec of a MiniGrid env of `layout` observing in `obs_mode` (built without an env).
pub(super) fn spec_of(id: &str, layout: &dyn Layout, obs_mode: ObsMode) -> EnvSpec {
    let obs_shape = match obs_mode {
        ObsMode::Symbolic => [VIEW, VIEW, 3],
        ObsMode::Rgb => [VIEW * TILE, VIEW * TILE, 3],
    };
    EnvSpec {
        id: id.to_string(),
        num_actions: Action::ALL.len(),
        obs_shape,
        max_episode_steps: layout.max_steps(),
    }
}

impl MiniGrid {
    /// A MiniGrid env with a custom layout, reset to seed 0.
    pub fn with_layout(
        id: &str,
        layout: Arc<dyn Layout>,
        obs_mode: ObsMode,
    ) -> Result<Self, EnvError> {
        let (w, h) = (layout.width(), layout.height());
        if w <= 0 || h <= 0 {
            return Err(EnvError::InvalidConfig(format!(
                "layout of `{id}` has size {w}x{h}"
            )));
        }
        let spec = spec_of(id, layout.as_ref(), obs_mode);
        let grid = Grid::new(w, h);
        let offsets = ViewOffsets::new(grid.stride());
        if obs_mode == ObsMode::Rgb {
            Atlas::tile8(); // build the shared atlas now, not inside the first step
        }
        let mut env = Self {
            spec,
            layout,
            obs_mode,
            offsets,
            st: State {
                grid,
                rng: NumpyRng::from_seed(0),
                agent_pos: (-1, -1),
                agent_dir: 0,
                carrying: None,
                step_count: 0,
                goal_pos: None,
                rooms: Vec::new(),
                room_scratch: Vec::new(),
                ended: false,
            },
        };
        env.try_reset(0)?;
        Ok(env)
    }

    /// `reset(seed=seed)`: re-seeds the numpy RNG, then generates (§5, §9).
    pub fn try_reset(&mut self, seed: u64) -> Result<(), EnvError> {
        self.st.rng = NumpyRng::from_seed(seed);
        self.generate().map_err(|reason| EnvError::Generation {
            id: self.spec.id.clone(),
            seed,
            reason,
        })
    }

    /// `reset()` without a seed: generates the next level from the current RNG stream (§5).
    /// The error's `seed` field is `u64::MAX` (there is no seed).
    pub fn reset_unseeded(&mut self) -> Result<(), EnvError> {
        self.generate().map_err(|reason| EnvError::Generation {
            id: self.spec.id.clone(),
            seed: u64::MAX,
            reason,
        })
    }

    fn generate(&mut self) -> Result<(), String> {
        let st = &mut self.st;
        st.agent_pos = (-1, -1);
        st.agent_dir = 0;
        st.grid.clear(self.layout.width(), self.layout.height());
        st.rooms.clear();
        st.goal_pos = None;
        st.carrying = None;
        st.step_count = 0;
        st.ended = false;
        let layout = Arc::clone(&self.layout);
        layout.generate(&mut Generator { st })?;
        if !self
            .st
            .grid
            .in_bounds(self.st.agent_pos.0, self.st.agent_pos.1)
        {
            return Err("the layout did not place the agent".into());
        }
        Ok(())
    }

    /// Replaces the state by a trace's `initial_state`: `grid_enc[(x * height + y) * 3 + c]`
    /// (numpy `grid.encode()` layout), agent, carried object, step count. Clears rooms and goal.
    pub fn set_state(
        &mut self,
        grid_enc: &[u8],
        agent_pos: (i32, i32),
        agent_dir: u8,
        carrying: Option<Obj>,
        step_count: u32,
    ) -> Result<(), EnvError> {
        let (w, h) = (self.layout.width(), self.layout.height());
        let bad = |what: String| EnvError::InvalidConfig(format!("set_state: {what}"));
        if grid_enc.len() != (w * h * 3) as usize {
            return Err(bad(format!(
                "grid has {} bytes, {w}x{h}x3 = {} expected",
                grid_enc.len(),
                w * h * 3
            )));
        }
        if agent_dir > 3 {
            return Err(bad(format!("agent_dir {agent_dir} is not in 0..=3")));
        }
        let mut grid = Grid::new(w, h);
        for x in 0..w {
            for y in 0..h {
                let i = ((x * h + y) * 3) as usize;
                let enc = [grid_enc[i], grid_enc[i + 1], grid_enc[i + 2]];
                let obj = Obj::decode(enc).map_err(|e| bad(format!("cell ({x}, {y}): {e}")))?;
                grid.set(x, y, obj);
            }
        }
        if !grid.in_bounds(agent_pos.0, agent_pos.1) {
            return Err(bad(format!("agent_pos {agent_pos:?} is outside the grid")));
        }
        self.st.grid = grid;
        self.st.agent_pos = agent_pos;
        self.st.agent_dir = agent_dir;
        self.st.carrying = carrying;
        self.st.step_count = step_count;
        self.st.goal_pos = None;
        self.st.rooms.clear();
        self.st.ended = false;
        Ok(())
    }

    /// `step(action)` (§5). Returns reward and the two end flags.
    ///
    /// # Panics
    /// If `action >= 7`, or the episode already ended (reset first).
    pub fn step_action(&mut self, action: Action) -> Step {
        assert!(
            !self.st.ended,
            "MiniGrid::step after the episode ended; call reset first"
        );
        let max_steps = self.layout.max_steps();
        let st = &mut self.st;
        st.step_count += 1;
        let mut reward = 0.0;
        let mut terminated = false;
        let (dx, dy) = DIR_TO_VEC[usize::from(st.agent_dir)];
        let fwd = (st.agent_pos.0 + dx, st.agent_pos.1 + dy);
        let in_grid = st.grid.in_bounds(fwd.0, fwd.1);
        // Outside the grid behaves like a wall (cannot happen in walled layouts).
        let fwd_cell = if in_grid {
            st.grid.get(fwd.0, fwd.1)
        } else {
            Some(Obj::Wall(Color::Grey))
        };
        match action {
            Action::Left => st.agent_dir = (st.agent_dir + 3) % 4,
            Action::Right => st.agent_dir = (st.agent_dir + 1) % 4,
            Action::Forward => {
                if fwd_cell.is_none_or(Obj::can_overlap) {
                    st.agent_pos = fwd;
                }
                match fwd_cell {
                    Some(Obj::Goal) => {
                        terminated = true;
                        reward = 1.0 - 0.9 * (f64::from(st.step_count) / f64::from(max_steps));
                    }
                    Some(Obj::Lava) => terminated = true,
                    _ => {}
                }
            }
            Action::Pickup => {
                if let Some(obj) = fwd_cell
                    && obj.can_pickup()
                    && st.carrying.is_none()
                {
                    st.carrying = Some(obj);
                    st.grid.set(fwd.0, fwd.1, None);
                }
            }
            Action::Drop => {
                if fwd_cell.is_none() && in_grid && st.carrying.is_some() {
                    st.grid.set(fwd.0, fwd.1, st.carrying.take());
                }
            }
            Action::Toggle => match fwd_cell {
                Some(Obj::Door {
                    color,
                    open,
                    locked,
                }) => {
                    let new = if locked {
                        if st.carrying == Some(Obj::Key(color)) {
                            Some(Obj::Door {
                                color,
                                open: true,
                                locked: false,
                            })
                        } else {
                            None
                        }
                    } else {
                        Some(Obj::Door {
                            color,
                            open: !open,
                            locked,
                        })
                    };
                    if let Some(door) = new {
                        st.grid.set(fwd.0, fwd.1, Some(door));
                    }
                }
                Some(Obj::Box { contents, .. }) => {
                    let inner = contents.and_then(|id| st.grid.contents(id));
                    st.grid.set(fwd.0, fwd.1, inner);
                }
                _ => {}
            },
            Action::Done => {}
        }
        let truncated = st.step_count >= max_steps;
        st.ended = terminated || truncated;
        Step {
            reward,
            terminated,
            truncated,
        }
    }
}

impl MiniGrid {
    /// Agent cell `(x, y)`.
    pub fn agent_pos(&self) -> (i32, i32) {
        self.st.agent_pos
    }

    /// Agent direction (0 right, 1 down, 2 left, 3 up) = `obs["direction"]`.
    pub fn agent_dir(&self) -> u8 {
        self.st.agent_dir
    }

    /// The carried object.
    pub fn carrying(&self) -> Option<Obj> {
        self.st.carrying
    }

    /// Steps taken in this episode.
    pub fn step_count(&self) -> u32 {
        self.st.step_count
    }

    /// Step limit.
    pub fn max_steps(&self) -> u32 {
        self.layout.max_steps()
    }

    /// The mission string.
    pub fn mission(&self) -> &'static str {
        self.layout.mission()
    }

    /// The world grid.
    pub fn grid(&self) -> &Grid {
        &self.st.grid
    }

    /// Where the generator put the goal (`None` after [`set_state`](Self::set_state)).
    pub fn goal_pos(&self) -> Option<(i32, i32)> {
        self.st.goal_pos
    }

    /// MultiRoom's rooms (empty for other layouts).
    pub fn rooms(&self) -> &[Room] {
        &self.st.rooms
    }

    /// Whether the episode has ended (terminated or truncated).
    pub fn is_done(&self) -> bool {
        self.st.ended
    }

    /// The observation mode.
    pub fn obs_mode(&self) -> ObsMode {
        self.obs_mode
    }

    /// The numpy RNG state (for parity tests).
    pub fn rng(&self) -> &NumpyRng {
        &self.st.rng
    }

    /// `pprint_grid()` / `str(env)`: two characters per cell, rows joined by `\n` (§10 `ascii`;
    /// key: [`ASCII_LEGEND`](ascii::ASCII_LEGEND)).
    pub fn ascii(&self) -> String {
        ascii::grid_text(&self.st)
    }

    /// The agent's view of the current state (§6).
    #[inline]
    fn agent_view(&self) -> View<'_> {
        View {
            st: &self.st,
            offsets: &self.offsets,
        }
    }

    /// The visibility mask of the current view, `mask[vx][vy]` (§6.4).
    pub fn visibility(&self) -> [[bool; VIEW]; VIEW] {
        self.agent_view().visibility()
    }

    /// The symbolic view in numpy's `obs["image"]` layout: `out[(vx * 7 + vy) * 3 + c]`.
    ///
    /// # Panics
    /// If `out.len() != 147`.
    pub fn observe_numpy_image(&self, out: &mut [u8]) {
        self.agent_view().write_numpy_image(out);
    }

    /// Full-grid render (`RGBImgObsWrapper` / `env.render()`, §7): `(height * ts) × (width * ts)`
    /// RGB, row-major; `highlight` shades the cells the agent sees. Returns `(rows, cols, pixels)`.
    pub fn render_full(&self, tile_size: usize, highlight: bool) -> (usize, usize, Vec<u8>) {
        render::full_grid(&self.agent_view(), tile_size, highlight)
    }
}

impl Env for MiniGrid {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// # Panics
    /// If the generator gives up (never observed for the registered ids; use `try_reset`).
    fn reset(&mut self, seed: u64) {
        if let Err(e) = MiniGrid::try_reset(self, seed) {
            panic!("{e}");
        }
    }

    fn step(&mut self, action: usize) -> Step {
        let action = *Action::ALL
            .get(action)
            .unwrap_or_else(|| panic!("MiniGrid action {action} is not in 0..7"));
        self.step_action(action)
    }

    fn observe(&self, out: &mut [u8]) {
        match self.obs_mode {
            ObsMode::Symbolic => self.agent_view().write_symbolic_hwc(out),
            ObsMode::Rgb => render::agent_view_rgb(&self.agent_view(), out),
        }
    }

    fn try_reset(&mut self, seed: u64) -> Result<(), EnvError> {
        MiniGrid::try_reset(self, seed)
    }

    fn render_text(&self) -> Option<String> {
        Some(self.ascii())
    }

    /// The whole grid at 8 pixels a tile with the agent's view shaded (`env.render()`).
    fn render_rgb(&self) -> Option<crate::RgbImage> {
        let (height, width, pixels) = self.render_full(8, true);
        Some(crate::RgbImage {
            width,
            height,
            pixels,
        })
    }
}
