//! The agent's egocentric view (docs/minigrid.md §6): the 7×7 cells in front of the agent,
//! `process_vis` on bit rows, and the symbolic observations built from it. The RGB agent view
//! (§7) is `render.rs`'s, drawn from `View::codes_and_mask`.

use super::grid::DIR_TO_VEC;
use super::level::State;
use super::objects::{CODE_EMPTY, OPAQUE, code};

/// `agent_view_size` (§1): the view is `VIEW × VIEW`.
pub(super) const VIEW: usize = 7;
/// Cells in the view.
pub(super) const VIEW_CELLS: usize = VIEW * VIEW;
/// Index of the agent's own view cell `(3, 6)` in `vy * 7 + vx` order.
pub(super) const AGENT_CELL: usize = 6 * VIEW + 3;

/// Per direction, the packed-code offset of view cell `vy * 7 + vx` from the agent's cell, for
/// one grid stride (computed once per env).
#[derive(Debug, Clone)]
pub(super) struct ViewOffsets([[i32; VIEW_CELLS]; 4]);

impl ViewOffsets {
    /// The offsets in a grid whose packed codes have rows of `stride` cells.
    pub(super) fn new(stride: i32) -> Self {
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
        Self(offsets)
    }
}

/// The agent's view of one episode state: the state and its grid's [`ViewOffsets`].
pub(super) struct View<'a> {
    /// The episode state seen.
    pub(super) st: &'a State,
    /// The view offsets of `st`'s grid.
    pub(super) offsets: &'a ViewOffsets,
}

impl View<'_> {
    /// The packed codes of the observed view (`vy * 7 + vx`), unseen cells 0, and the
    /// visibility rows (bit `vx` of `mask[vy]`), §6.
    #[inline]
    pub(super) fn codes_and_mask(&self) -> ([u32; VIEW_CELLS], [u8; VIEW]) {
        let st = self.st;
        let codes = st.grid.codes();
        let base = st.grid.code_index(st.agent_pos.0, st.agent_pos.1) as i32;
        let offs = &self.offsets.0[usize::from(st.agent_dir)];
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
    pub(super) fn visibility(&self) -> [[bool; VIEW]; VIEW] {
        let (_, rows) = self.codes_and_mask();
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
    pub(super) fn write_numpy_image(&self, out: &mut [u8]) {
        assert_eq!(out.len(), VIEW_CELLS * 3, "image buffer must be 7*7*3");
        let (view, _) = self.codes_and_mask();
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

    /// The symbolic observation (`[7, 7, 3]` HWC, the module docs' layout).
    pub(super) fn write_symbolic_hwc(&self, out: &mut [u8]) {
        let out: &mut [u8; VIEW_CELLS * 3] = out
            .try_into()
            .expect("symbolic observation buffer must be 7*7*3 bytes");
        let (view, _) = self.codes_and_mask();
        for (k, c) in view.iter().enumerate() {
            out[k * 3] = *c as u8;
            out[k * 3 + 1] = (*c >> 8) as u8;
            out[k * 3 + 2] = (*c >> 16) as u8;
        }
    }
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
