//! Bit-exact ports of MiniGrid's MultiRoom and FourRooms (minigrid 3.2.0), per
//! `docs/minigrid.md` (in the repository).
//!
//! | id | grid | rooms | room side | max_steps |
//! |---|---|---|---|---|
//! | `MiniGrid-MultiRoom-N2-S4-v0` | 25×25 | 2 | 4 | 40 |
//! | `MiniGrid-MultiRoom-N4-S5-v0` | 25×25 | **6** (minigrid 3.2's registration) | 4..5 | 120 |
//! | `MiniGrid-MultiRoom-N4-S5-v1` | 25×25 | 4 | 4..5 | 80 |
//! | `MiniGrid-MultiRoom-N6-v0` | 25×25 | 6 | 4..10 | 120 |
//! | `MiniGrid-FourRooms-v0` | 19×19 | 4 | 9 | 100 |
//!
//! `reset(seed)` builds exactly the level of Python's `env.reset(seed=seed)`: the generators draw
//! from a numpy-compatible `Generator(PCG64(SeedSequence(seed)))` ([`NumpyRng`], §9) in the same
//! order as minigrid (§8).
//!
//! # Actions (`Discrete(7)`, §5)
//! 0 turn left, 1 turn right, 2 forward, 3 pickup, 4 drop, 5 toggle (front cell), 6 done (no-op).
//!
//! # Observation
//! - [`ObsMode::Symbolic`](crate::ObsMode::Symbolic): the egocentric 7×7 view (§6) as
//!   `[7, 7, 3]` u8 **HWC**: byte `(vy * 7 + vx) * 3 + c` holds channel c (object, colour, state)
//!   of view cell `(vx, vy)`, where `vx` runs left to right and `vy` from the farthest row (0) to
//!   the agent's row (6); the agent is at `(3, 6)`. This is numpy's `obs["image"]` transposed (numpy
//!   is `[vx][vy][c]`), so both observation modes share one row/column convention;
//!   [`MiniGrid::observe_numpy_image`] writes numpy's layout. Unseen cells are `(0, 0, 0)`.
//! - [`ObsMode::Rgb`](crate::ObsMode::Rgb): `RGBImgPartialObsWrapper(tile_size=8)`, `[56, 56, 3]`
//!   HWC, bit-exact (§7).
//! - The agent's direction (`obs["direction"]`) is [`MiniGrid::agent_dir`].
//!
//! # Reward
//! `1 - 0.9 * (step_count / max_steps)` in f64 when the agent steps onto the goal, else 0 (§5).
//!
//! # Termination
//! Stepping onto the goal (or lava).
//!
//! # Truncation
//! `step_count >= max_steps`, independent of termination: a success on the last step sets both.
//!
//! After either, [`Env::step`](crate::Env::step) panics until the next reset (Python would keep
//! stepping; the vector env resets instead, see [`VecEnv`](crate::VecEnv)).
//!
//! # Modules, lowest first
//! Each module imports only from modules above it in this list, never back:
//!
//! 1. `objects` (cells and their encodings), `rng` (numpy's generator), `action`;
//! 2. `grid` (the cells of a level, `DIR_TO_VEC`);
//! 3. `level` (the episode `State`, the [`Layout`] trait and its [`Generator`]);
//!    `multiroom` and `fourrooms`, the layouts, import only `level`, `grid` and `objects`;
//! 4. `view` (the agent's 7×7 view of a `State`, the symbolic observations);
//! 5. [`render`] (tiles, the atlas, the RGB agent view and the full-grid render of a `View`);
//! 6. `ascii` (the text render of a `State`);
//! 7. `engine` ([`MiniGrid`]: reset, step, and the public faces of 4–6);
//! 8. this module, the registry ([`IDS`], [`layout`], [`spec`], [`MiniGrid::new`]), then
//!    [`trace`] (replays of recorded Python episodes).

mod action;
mod ascii;
mod engine;
mod fourrooms;
mod grid;
mod level;
mod multiroom;
mod objects;
pub mod render;
mod rng;
pub mod trace;
mod view;

/// Turns symbolic observations (`[N][7][7][3]` bytes in hra's layout, `[view y][view x][3]`,
/// rows of the picture first as every HWC observation) into Farama MiniGrid's own
/// `obs["image"]` layout (`[view x][view y][3]`), in place; being a transpose of a square, the
/// same call turns them back. For code written against the Python package (hra's Python
/// package hands MiniGrid's layout to its users).
///
/// ```
/// use hra_envs::minigrid::symbolic_to_image_layout;
/// let mut obs: Vec<u8> = (0..147).map(|i| i as u8).collect();
/// let hra = obs.clone();
/// symbolic_to_image_layout(&mut obs);
/// // image[x = 2][y = 5] is hra's [y = 5][x = 2]
/// assert_eq!(&obs[(2 * 7 + 5) * 3..][..3], &hra[(5 * 7 + 2) * 3..][..3]);
/// symbolic_to_image_layout(&mut obs);
/// assert_eq!(obs, hra);
/// ```
///
/// # Panics
/// If `obs.len()` is not a multiple of `7 * 7 * 3`.
pub fn symbolic_to_image_layout(obs: &mut [u8]) {
    const CELL: usize = 3;
    let len = view::VIEW_CELLS * CELL;
    assert_eq!(obs.len() % len, 0, "symbolic observations are [N][7][7][3]");
    for one in obs.chunks_exact_mut(len) {
        for y in 0..view::VIEW {
            for x in y + 1..view::VIEW {
                let (a, b) = ((y * view::VIEW + x) * CELL, (x * view::VIEW + y) * CELL);
                for c in 0..CELL {
                    one.swap(a + c, b + c);
                }
            }
        }
    }
}

pub use action::Action;
pub use ascii::ASCII_LEGEND;
pub use engine::MiniGrid;
pub use fourrooms::FourRooms;
pub use grid::Grid;
pub use level::{Generator, Layout, MAX_PLACE_TRIES, Room};
pub use multiroom::{MAX_ROOM_LAYOUT_ATTEMPTS, MultiRoom};
pub use objects::{Color, ContentsId, Obj, object_idx, state_idx};
pub use render::Atlas;
pub use rng::{NumpyRng, SeedSequence};

/// The registered MiniGrid ids, in a stable order.
pub const IDS: &[&str] = &[
    "MiniGrid-MultiRoom-N2-S4-v0",
    "MiniGrid-MultiRoom-N4-S5-v0",
    "MiniGrid-MultiRoom-N4-S5-v1",
    "MiniGrid-MultiRoom-N6-v0",
    "MiniGrid-FourRooms-v0",
];

/// The spec of the registered env `id` observing in `obs`, without building the env.
pub fn spec(id: &str, obs: crate::ObsMode) -> Option<crate::EnvSpec> {
    layout(id).map(|l| engine::spec_of(id, l.as_ref(), obs))
}

/// The layout registered under `id` (minigrid.md §1).
pub fn layout(id: &str) -> Option<std::sync::Arc<dyn Layout>> {
    use std::sync::Arc;
    Some(match id {
        "MiniGrid-MultiRoom-N2-S4-v0" => Arc::new(MultiRoom::new(2, 2, 4)),
        "MiniGrid-MultiRoom-N4-S5-v0" => Arc::new(MultiRoom::new(6, 6, 5)),
        "MiniGrid-MultiRoom-N4-S5-v1" => Arc::new(MultiRoom::new(4, 4, 5)),
        "MiniGrid-MultiRoom-N6-v0" => Arc::new(MultiRoom::new(6, 6, 10)),
        "MiniGrid-FourRooms-v0" => Arc::new(FourRooms),
        _ => return None,
    })
}

impl MiniGrid {
    /// The registered env `id` (see [`IDS`]), reset to seed 0.
    pub fn new(id: &str, obs_mode: crate::ObsMode) -> Result<Self, crate::EnvError> {
        let layout = layout(id).ok_or_else(|| crate::EnvError::UnknownEnv {
            id: id.to_string(),
            known: crate::registered_ids().join(", "),
        })?;
        Self::with_layout(id, layout, obs_mode)
    }
}
