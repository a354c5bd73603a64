//! The level-generation API (docs/minigrid.md §8): the [`Layout`] trait a level generator
//! implements, the [`Generator`] it builds a level with (grid, numpy RNG helpers, agent), the
//! episode [`State`] it generates into, and MultiRoom's [`Room`]s.

use std::fmt;

use super::grid::Grid;
use super::objects::Obj;
use super::rng::NumpyRng;

/// Max `place_obj` tries before generation gives up (Python: unbounded). A room interior always
/// has free cells, so hitting it means a broken layout, not bad luck.
pub const MAX_PLACE_TRIES: u32 = 100_000;

/// The mutable state of one MiniGrid episode: what a [`Layout`] generates into, what the engine
/// steps and what the view and the renders read.
#[derive(Debug, Clone)]
pub(super) struct State {
    pub(super) grid: Grid,
    pub(super) rng: NumpyRng,
    pub(super) agent_pos: (i32, i32),
    pub(super) agent_dir: u8,
    pub(super) carrying: Option<Obj>,
    pub(super) step_count: u32,
    pub(super) goal_pos: Option<(i32, i32)>,
    pub(super) rooms: Vec<Room>,
    /// Reused scratch room list for generators (no allocation per reset).
    pub(super) room_scratch: Vec<Room>,
    pub(super) ended: bool,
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

/// What a [`Layout`] builds a level with: the grid, the RNG helpers of §8 and the agent.
pub struct Generator<'a> {
    pub(super) st: &'a mut State,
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
    /// drawn before `y`; gives up after [`MAX_PLACE_TRIES`] tries.
    pub fn place_obj(
        &mut self,
        obj: Option<Obj>,
        top: (i32, i32),
        size: (i32, i32),
    ) -> Result<(i32, i32), String> {
        let top = (top.0.max(0), top.1.max(0));
        let (w, h) = (self.st.grid.width(), self.st.grid.height());
        for _ in 0..MAX_PLACE_TRIES {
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
            MAX_PLACE_TRIES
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
