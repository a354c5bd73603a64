//! The MiniGrid engine: state, `step` (§5), the egocentric view with `process_vis` (§6), renders.

use std::fmt;
use std::sync::Arc;

use super::grid::Grid;
use super::objects::{CODE_EMPTY, OPAQUE, Obj, code, object_idx};
use super::render::{Atlas, POV_RGB_LEN};
use super::rng::NumpyRng;
use crate::{Env, EnvError, EnvSpec, ObsMode, Step};

/// `agent_view_size` (§1): the view is `VIEW × VIEW`.
const VIEW: usize = 7;
/// Cells in the view.
const VIEW_CELLS: usize = VIEW * VIEW;
/// Index of the agent's own view cell `(3, 6)` in `vy * 7 + vx` order.
const AGENT_CELL: usize = 6 * VIEW + 3;
/// RGB tile size of the agent view (`RGBImgPartialObsWrapper` default).
const TILE: usize = 8;

/// `DIR_TO_VEC` (§4).
const DIR_TO_VEC: [(i32, i32); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

/// The 7 MiniGrid actions (§5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Action {
    /// Turn left.
    Left = 0,
    /// Turn right.
    Right = 1,
    /// Move forward.
    Forward = 2,
    /// Pick up the object in front.
    Pickup = 3,
    /// Drop the carried object in front.
    Drop = 4,
    /// Toggle (open/close/unlock) the object in front.
    Toggle = 5,
    /// No-op.
    Done = 6,
}

impl Action {
    /// All actions by index.
    pub const ALL: [Action; 7] = [
        Action::Left,
        Action::Right,
        Action::Forward,
        Action::Pickup,
        Action::Drop,
        Action::Toggle,
        Action::Done,
    ];
}

/// A MultiRoom room (as in the traces' `initial_state.rooms`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Room {
    /// Top-left corner (a wall cell).
    pub top: (i32, i32),
    /// Size including walls.
    pub size: (i32, i32),
    /// Entry door (for room 0: its top-left corner).
    pub entry_door_pos: (i32, i32),
    /// Exit door, `None` for the last room.
    pub exit_door_pos: Option<(i32, i32)>,
}

/// A level generator (`MiniGridEnv._gen_grid`): a new MiniGrid env is one of these.
pub trait Layout: Send + Sync + fmt::Debug {
    /// Grid width.
    fn width(&self) -> i32;
    /// Grid height.
    fn height(&self) -> i32;
    /// Step limit (truncation).
    fn max_steps(&self) -> u32;
    /// The mission string.
    fn mission(&self) -> &'static str;
    /// Builds the level into `g`'s empty grid and places the agent; draws only from
    /// `g`'s RNG. An error names what could not be placed.
    fn generate(&self, g: &mut Generator<'_>) -> Result<(), String>;
}

#[derive(Debug, Clone)]
struct State {
    grid: Grid,
    rng: NumpyRng,
    agent_pos: (i32, i32),
    agent_dir: u8,
    carrying: Option<Obj>,
    step_count: u32,
    goal_pos: Option<(i32, i32)>,
    rooms: Vec<Room>,
    /// Reused scratch room list for generators (no allocation per reset).
    room_scratch: Vec<Room>,
    ended: bool,
}

/// What a [`Layout`] builds a level with: the grid, the RNG helpers of §8 and the agent.
pub struct Generator<'a> {
    st: &'a mut State,
}

impl Generator<'_> {
    /// The grid (empty, of the layout's size, when `generate` starts).
    pub fn grid(&mut self) -> &mut Grid {
        &mut self.st.grid
    }

    /// `_rand_int(lo, hi)` = `np_random.integers(lo, hi)`, hi exclusive.
    pub fn rand_int(&mut self, lo: i32, hi: i32) -> i32 {
        self.st.rng.integers(i64::from(lo), i64::from(hi)) as i32
    }

    /// `_rand_elem(seq)`.
    pub fn rand_elem<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.rand_int(0, items.len() as i32) as usize]
    }

    /// `place_obj(obj, top, size)` (§8): rejection-samples a free cell not under the agent, `x`
    /// drawn before `y`; gives up after [`MAX_PLACE_TRIES`](super::MAX_PLACE_TRIES) tries.
    pub fn place_obj(
        &mut self,
        obj: Option<Obj>,
        top: (i32, i32),
        size: (i32, i32),
    ) -> Result<(i32, i32), String> {
        let top = (top.0.max(0), top.1.max(0));
        let (w, h) = (self.st.grid.width(), self.st.grid.height());
        for _ in 0..super::MAX_PLACE_TRIES {
            let x = self.rand_int(top.0, (top.0 + size.0).min(w));
            let y = self.rand_int(top.1, (top.1 + size.1).min(h));
            if self.st.grid.get(x, y).is_some() || (x, y) == self.st.agent_pos {
                continue;
            }
            self.st.grid.set(x, y, obj);
            return Ok((x, y));
        }
        Err(format!(
            "no free cell for {obj:?} in the {size:?} rectangle at {top:?} after {} tries",
            super::MAX_PLACE_TRIES
        ))
    }

    /// `place_agent(top, size)`: a free cell, then a random direction.
    pub fn place_agent(&mut self, top: (i32, i32), size: (i32, i32)) -> Result<(), String> {
        self.st.agent_pos = (-1, -1);
        self.st.agent_pos = self.place_obj(None, top, size)?;
        self.st.agent_dir = self.rand_int(0, 4) as u8;
        Ok(())
    }

    /// Places the agent at a fixed cell and direction.
    pub fn set_agent(&mut self, pos: (i32, i32), dir: u8) {
        self.st.agent_pos = pos;
        self.st.agent_dir = dir % 4;
    }

    /// Records the goal position (informational, like Python's `goal_pos`).
    pub fn set_goal_pos(&mut self, pos: (i32, i32)) {
        self.st.goal_pos = Some(pos);
    }

    /// The room list (MultiRoom), empty when `generate` starts.
    pub fn rooms(&mut self) -> &mut Vec<Room> {
        &mut self.st.rooms
    }

    /// A scratch room list kept across resets so generators need not allocate (contents
    /// unspecified).
    pub fn room_scratch(&mut self) -> &mut Vec<Room> {
        &mut self.st.room_scratch
    }
}

/// A MiniGrid environment: a [`Layout`] plus the engine. See the [module docs](super).
#[derive(Clone)]
pub struct MiniGrid {
    spec: EnvSpec,
    layout: Arc<dyn Layout>,
    obs_mode: ObsMode,
    /// Per direction, the packed-code offset of view cell `vy * 7 + vx` from the agent's cell.
    offsets: [[i32; VIEW_CELLS]; 4],
    st: State,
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

impl MiniGrid {
    /// The registered env `id` (see [`super::IDS`]), reset to seed 0.
    pub fn new(id: &str, obs_mode: ObsMode) -> Result<Self, EnvError> {
        let layout = super::layout(id).ok_or_else(|| EnvError::UnknownEnv {
            id: id.to_string(),
            known: crate::registered_ids().join(", "),
        })?;
        Self::with_layout(id, layout, obs_mode)
    }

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
        let obs_shape = match obs_mode {
            ObsMode::Symbolic => [VIEW, VIEW, 3],
            ObsMode::Rgb => [VIEW * TILE, VIEW * TILE, 3],
        };
        let spec = EnvSpec {
            id: id.to_string(),
            num_actions: Action::ALL.len(),
            obs_shape,
            max_episode_steps: layout.max_steps(),
        };
        let grid = Grid::new(w, h);
        let stride = grid.stride();
        let mut offsets = [[0i32; VIEW_CELLS]; 4];
        for (dir, offs) in offsets.iter_mut().enumerate() {
            let (fx, fy) = DIR_TO_VEC[dir];
            let (rx, ry) = (-fy, fx);
            for vy in 0..VIEW as i32 {
                for vx in 0..VIEW as i32 {
                    // §6.3 closed form: world = agent + f * (6 - vy) + r * (vx - 3).
                    let dx = fx * (6 - vy) + rx * (vx - 3);
                    let dy = fy * (6 - vy) + ry * (vx - 3);
                    offs[(vy * VIEW as i32 + vx) as usize] = dx + dy * stride;
                }
            }
        }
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
            Some(Obj::Wall(super::Color::Grey))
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

    /// The packed codes of the observed view (`vy * 7 + vx`), unseen cells 0, and the
    /// visibility rows (bit `vx` of `mask[vy]`), §6.
    #[inline]
    fn view(&self) -> ([u32; VIEW_CELLS], [u8; VIEW]) {
        let st = &self.st;
        let codes = st.grid.codes();
        let base = st.grid.code_index(st.agent_pos.0, st.agent_pos.1) as i32;
        let offs = &self.offsets[usize::from(st.agent_dir)];
        let mut view = [0u32; VIEW_CELLS];
        let mut clear = [0u8; VIEW];
        for (vy, row_clear) in clear.iter_mut().enumerate() {
            let mut t = 0u8;
            for vx in 0..VIEW {
                let k = vy * VIEW + vx;
                let c = codes[(base + offs[k]) as usize];
                view[k] = c;
                t |= u8::from(c & OPAQUE == 0) << vx;
            }
            *row_clear = t;
        }
        let mask = process_vis(&clear);
        for vy in 0..VIEW {
            for vx in 0..VIEW {
                if mask[vy] & (1 << vx) == 0 {
                    view[vy * VIEW + vx] = 0;
                }
            }
        }
        // §6.5: the agent's cell shows what it carries, else empty (after process_vis).
        view[AGENT_CELL] = match st.carrying {
            Some(obj) => code(Some(obj)),
            None => CODE_EMPTY,
        };
        (view, mask)
    }

    /// The visibility mask of the current view, `mask[vx][vy]` (§6.4).
    pub fn visibility(&self) -> [[bool; VIEW]; VIEW] {
        let (_, rows) = self.view();
        let mut m = [[false; VIEW]; VIEW];
        for (vx, col) in m.iter_mut().enumerate() {
            for (vy, v) in col.iter_mut().enumerate() {
                *v = rows[vy] & (1 << vx) != 0;
            }
        }
        m
    }

    /// The symbolic view in numpy's `obs["image"]` layout: `out[(vx * 7 + vy) * 3 + c]`.
    ///
    /// # Panics
    /// If `out.len() != 147`.
    pub fn observe_numpy_image(&self, out: &mut [u8]) {
        assert_eq!(out.len(), VIEW_CELLS * 3, "image buffer must be 7*7*3");
        let (view, _) = self.view();
        for vy in 0..VIEW {
            for vx in 0..VIEW {
                let c = view[vy * VIEW + vx];
                let o = (vx * VIEW + vy) * 3;
                out[o] = c as u8;
                out[o + 1] = (c >> 8) as u8;
                out[o + 2] = (c >> 16) as u8;
            }
        }
    }

    fn observe_symbolic_hwc(&self, out: &mut [u8]) {
        let out: &mut [u8; VIEW_CELLS * 3] = out
            .try_into()
            .expect("symbolic observation buffer must be 7*7*3 bytes");
        let (view, _) = self.view();
        for (k, c) in view.iter().enumerate() {
            out[k * 3] = *c as u8;
            out[k * 3 + 1] = (*c >> 8) as u8;
            out[k * 3 + 2] = (*c >> 16) as u8;
        }
    }

    fn observe_rgb(&self, out: &mut [u8]) {
        let out: &mut [u8; POV_RGB_LEN] = out
            .try_into()
            .expect("RGB observation buffer must be 56*56*3 bytes");
        let atlas = Atlas::tile8();
        let (view, _) = self.view();
        // §7 POV: unseen → plain empty tile; seen → highlighted; the agent's cell gets the
        // upward triangle (agent_dir = 3) over what it carries.
        let mut tiles = [0usize; VIEW_CELLS];
        for (k, (t, &c)) in tiles.iter_mut().zip(view.iter()).enumerate() {
            let enc = [c as u8, (c >> 8) as u8, (c >> 16) as u8];
            let seen = enc[0] != object_idx::UNSEEN;
            let agent = (k == AGENT_CELL).then_some(3);
            *t = atlas.index(enc, agent, seen);
        }
        super::render::blit_pov(atlas, &tiles, out);
    }

    /// Full-grid render (`RGBImgObsWrapper` / `env.render()`, §7): `(height * ts) × (width * ts)`
    /// RGB, row-major; `highlight` shades the cells the agent sees. Returns `(rows, cols, pixels)`.
    pub fn render_full(&self, tile_size: usize, highlight: bool) -> (usize, usize, Vec<u8>) {
        let owned;
        let atlas = if tile_size == TILE {
            Atlas::tile8()
        } else {
            owned = Atlas::new(tile_size);
            &owned
        };
        let st = &self.st;
        let (w, h) = (st.grid.width(), st.grid.height());
        let mut hl = vec![false; (w * h) as usize];
        if highlight {
            let vis = self.visibility();
            let (fx, fy) = DIR_TO_VEC[usize::from(st.agent_dir)];
            let (rx, ry) = (-fy, fx);
            for (vx, col) in vis.iter().enumerate() {
                for (vy, &seen) in col.iter().enumerate() {
                    let (a, b) = (6 - vy as i32, vx as i32 - 3);
                    let (x, y) = (
                        st.agent_pos.0 + fx * a + rx * b,
                        st.agent_pos.1 + fy * a + ry * b,
                    );
                    if seen && st.grid.in_bounds(x, y) {
                        hl[(y * w + x) as usize] = true;
                    }
                }
            }
        }
        let (rows, cols) = (h as usize * tile_size, w as usize * tile_size);
        let mut img = vec![0u8; rows * cols * 3];
        let row_bytes = tile_size * 3;
        for y in 0..h {
            for x in 0..w {
                let enc = st.grid.get(x, y).map(Obj::encode);
                let agent = ((x, y) == st.agent_pos).then_some(st.agent_dir);
                let tile = atlas.tile(enc, agent, hl[(y * w + x) as usize]);
                for py in 0..tile_size {
                    let d = ((y as usize * tile_size + py) * cols + x as usize * tile_size) * 3;
                    img[d..d + row_bytes]
                        .copy_from_slice(&tile[py * row_bytes..(py + 1) * row_bytes]);
                }
            }
        }
        (rows, cols, img)
    }

    /// `pprint_grid()` / `str(env)`: two characters per cell, rows joined by `\n` (§10 `ascii`).
    pub fn ascii(&self) -> String {
        let st = &self.st;
        let (w, h) = (st.grid.width(), st.grid.height());
        let mut out = String::with_capacity(((2 * w + 1) * h) as usize);
        for y in 0..h {
            for x in 0..w {
                if (x, y) == st.agent_pos {
                    let c = ['>', 'V', '<', '^'][usize::from(st.agent_dir)];
                    out.push(c);
                    out.push(c);
                    continue;
                }
                let Some(obj) = st.grid.get(x, y) else {
                    out.push_str("  ");
                    continue;
                };
                let (kind, color) = match obj {
                    Obj::Door { open: true, .. } => ('_', '_'),
                    Obj::Door {
                        locked: true,
                        color,
                        ..
                    } => ('L', initial(color)),
                    Obj::Door { color, .. } => ('D', initial(color)),
                    Obj::Wall(c) => ('W', initial(c)),
                    Obj::Floor(c) => ('F', initial(c)),
                    Obj::Key(c) => ('K', initial(c)),
                    Obj::Ball(c) => ('A', initial(c)),
                    Obj::Box { color, .. } => ('B', initial(color)),
                    Obj::Goal => ('G', 'G'),
                    Obj::Lava => ('V', 'R'),
                };
                out.push(kind);
                out.push(color);
            }
            if y + 1 < h {
                out.push('\n');
            }
        }
        out
    }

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
}

fn initial(c: super::Color) -> char {
    c.name()
        .chars()
        .next()
        .map_or('?', |ch| ch.to_ascii_uppercase())
}

/// `Grid.process_vis` (§6.4) on bit rows: bit `vx` of `clear[vy]` says view cell `(vx, vy)` lets
/// sight through; returns the visibility rows. Each row runs the left-to-right sweep then the
/// right-to-left one; a sweep's chain along its row is a closure under shifting by one.
#[inline]
fn process_vis(clear: &[u8; VIEW]) -> [u8; VIEW] {
    const ALL: u8 = 0x7F;
    const LEFT6: u8 = 0x3F; // i in 0..=5 propagate right
    const RIGHT6: u8 = 0x7E; // i in 1..=6 propagate left
    let mut mask = [0u8; VIEW];
    mask[VIEW - 1] = 1 << 3;
    for j in (0..VIEW).rev() {
        let t = clear[j];
        let mut m = mask[j];
        loop {
            let next = m | (((m & t & LEFT6) << 1) & ALL);
            if next == m {
                break;
            }
            m = next;
        }
        let src_l = m & t & LEFT6;
        loop {
            let next = m | ((m & t & RIGHT6) >> 1);
            if next == m {
                break;
            }
            m = next;
        }
        let src_r = m & t & RIGHT6;
        mask[j] = m;
        if j > 0 {
            mask[j - 1] |= src_l | (src_l << 1) | src_r | (src_r >> 1);
        }
    }
    mask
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
            ObsMode::Symbolic => self.observe_symbolic_hwc(out),
            ObsMode::Rgb => self.observe_rgb(out),
        }
    }

    fn try_reset(&mut self, seed: u64) -> Result<(), EnvError> {
        MiniGrid::try_reset(self, seed)
    }

    fn render_text(&self) -> Option<String> {
        Some(self.ascii())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Straight port of the Python `process_vis` loops, for comparison.
    fn process_vis_naive(clear: &[[bool; 7]; 7]) -> [[bool; 7]; 7] {
        // indexed [i][j] = [vx][vy]
        let mut mask = [[false; 7]; 7];
        mask[3][6] = true;
        for j in (0..7).rev() {
            for i in 0..6 {
                if !mask[i][j] || !clear[i][j] {
                    continue;
                }
                mask[i + 1][j] = true;
                if j > 0 {
                    mask[i + 1][j - 1] = true;
                    mask[i][j - 1] = true;
                }
            }
            for i in (1..7).rev() {
                if !mask[i][j] || !clear[i][j] {
                    continue;
                }
                mask[i - 1][j] = true;
                if j > 0 {
                    mask[i - 1][j - 1] = true;
                    mask[i][j - 1] = true;
                }
            }
        }
        mask
    }

    #[test]
    fn bit_process_vis_matches_the_python_loops() {
        let mut rng = crate::SplitMix64::new(11);
        for _ in 0..20_000 {
            let mut rows = [0u8; 7];
            let mut grid = [[false; 7]; 7];
            let density = rng.below(4);
            for (vy, row) in rows.iter_mut().enumerate() {
                for (vx, col) in grid.iter_mut().enumerate() {
                    let clear = rng.below(4) >= density;
                    col[vy] = clear;
                    *row |= u8::from(clear) << vx;
                }
            }
            let fast = process_vis(&rows);
            let slow = process_vis_naive(&grid);
            for vy in 0..7 {
                for (vx, col) in slow.iter().enumerate() {
                    assert_eq!(fast[vy] & (1 << vx) != 0, col[vy], "cell ({vx},{vy})");
                }
            }
        }
    }
}
