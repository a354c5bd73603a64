//! RGB rendering bit-exact with minigrid's `Grid.render_tile` (minigrid.md §7): supersampled
//! shapes in f64, highlight, 3×3 box downsample with truncation; plus a precomputed tile atlas so
//! the 56×56 agent view is 392 row copies. Draws the agent's `View` (the RGB observation) and
//! the whole grid.

use std::sync::OnceLock;

use super::grid::DIR_TO_VEC;
use super::objects::{Color, Obj, object_idx, state_idx};
use super::view::{AGENT_CELL, VIEW, VIEW_CELLS, View};

/// RGB tile size of the agent view (`RGBImgPartialObsWrapper` default).
pub(super) const TILE: usize = 8;

/// `subdivs` of `render_tile` (§7.1).
const SUBDIVS: usize = 3;

/// One supersampled canvas being drawn on: `size × size` RGB u8, row-major.
struct Canvas {
    size: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn new(size: usize) -> Self {
        Self {
            size,
            px: vec![0; size * size * 3],
        }
    }

    /// `fill_coords`: every pixel whose centre `((x+.5)/S, (y+.5)/S)` passes `inside` (§7.1).
    fn fill(&mut self, inside: impl Fn(f64, f64) -> bool, color: [u8; 3]) {
        let s = self.size as f64;
        for y in 0..self.size {
            let yf = (y as f64 + 0.5) / s;
            for x in 0..self.size {
                let xf = (x as f64 + 0.5) / s;
                if inside(xf, yf) {
                    let i = (y * self.size + x) * 3;
                    self.px[i..i + 3].copy_from_slice(&color);
                }
            }
        }
    }
}

fn rect(x0: f64, x1: f64, y0: f64, y1: f64) -> impl Fn(f64, f64) -> bool {
    move |x, y| x >= x0 && x <= x1 && y >= y0 && y <= y1
}

fn circle(cx: f64, cy: f64, r: f64) -> impl Fn(f64, f64) -> bool {
    move |x, y| (x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r
}

/// `point_in_line` with numpy's dtypes: endpoints, direction and length in f32, the per-pixel
/// math in f64 (used by lava only; §7.3).
fn line(x0: f64, y0: f64, x1: f64, y1: f64, r: f64) -> impl Fn(f64, f64) -> bool {
    let p0 = [x0 as f32, y0 as f32];
    let d = [x1 as f32 - p0[0], y1 as f32 - p0[1]];
    let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let dir = [f64::from(d[0] / dist), f64::from(d[1] / dist)];
    let (p0x, p0y) = (f64::from(p0[0]), f64::from(p0[1]));
    let dist = f64::from(dist);
    let (xmin, xmax) = (x0.min(x1) - r, x0.max(x1) + r);
    let (ymin, ymax) = (y0.min(y1) - r, y0.max(y1) + r);
    move |x, y| {
        if x < xmin || x > xmax || y < ymin || y > ymax {
            return false;
        }
        let (qx, qy) = (x - p0x, y - p0y);
        let a = (qx * dir[0] + qy * dir[1]).max(0.0).min(dist);
        let (px, py) = (p0x + a * dir[0], p0y + a * dir[1]);
        let (ex, ey) = (x - px, y - py);
        (ex * ex + ey * ey).sqrt() <= r
    }
}

/// The agent triangle rotated to `dir` about the centre (§7.4), with numpy's dtypes: vertices and
/// the `v0`/`v1` dot products in f32, everything involving the pixel in f64.
fn agent_triangle(dir: u8) -> impl Fn(f64, f64) -> bool {
    let theta = 0.5 * std::f64::consts::PI * f64::from(dir);
    let (c, s) = ((-theta).cos(), (-theta).sin());
    let a = [0.12f32, 0.19f32];
    let b = [0.87f32, 0.50f32];
    let cc = [0.12f32, 0.81f32];
    let v0 = [cc[0] - a[0], cc[1] - a[1]];
    let v1 = [b[0] - a[0], b[1] - a[1]];
    let dot00 = v0[0] * v0[0] + v0[1] * v0[1];
    let dot01 = v0[0] * v1[0] + v0[1] * v1[1];
    let dot11 = v1[0] * v1[0] + v1[1] * v1[1];
    let inv = 1.0f32 / (dot00 * dot11 - dot01 * dot01);
    let (dot00, dot01, dot11, inv) = (
        f64::from(dot00),
        f64::from(dot01),
        f64::from(dot11),
        f64::from(inv),
    );
    let v0 = [f64::from(v0[0]), f64::from(v0[1])];
    let v1 = [f64::from(v1[0]), f64::from(v1[1])];
    let a = [f64::from(a[0]), f64::from(a[1])];
    move |x, y| {
        let (dx, dy) = (x - 0.5, y - 0.5);
        let x2 = 0.5 + dx * c - dy * s;
        let y2 = 0.5 + dy * c + dx * s;
        let v2 = [x2 - a[0], y2 - a[1]];
        let dot02 = v0[0] * v2[0] + v0[1] * v2[1];
        let dot12 = v1[0] * v2[0] + v1[1] * v2[1];
        let u = (dot11 * dot02 - dot01 * dot12) * inv;
        let v = (dot00 * dot12 - dot01 * dot02) * inv;
        u >= 0.0 && v >= 0.0 && (u + v) < 1.0
    }
}

fn scaled(c: [u8; 3], f: f64) -> [u8; 3] {
    c.map(|v| (f64::from(v) * f) as u8)
}

/// Draws the object of encoding `(t, c, s)` (`WorldObj.decode(...).render`, §7.3).
fn draw_object(canvas: &mut Canvas, enc: [u8; 3]) {
    use object_idx as o;
    let [t, ci, s] = enc;
    let c = Color::from_idx(ci).unwrap_or(Color::Grey).rgb();
    const BLACK: [u8; 3] = [0, 0, 0];
    match t {
        o::WALL => canvas.fill(rect(0.0, 1.0, 0.0, 1.0), c),
        o::GOAL => canvas.fill(rect(0.0, 1.0, 0.0, 1.0), Color::Green.rgb()),
        o::FLOOR => canvas.fill(rect(0.031, 1.0, 0.031, 1.0), scaled(c, 0.5)),
        o::DOOR if s == state_idx::OPEN => {
            canvas.fill(rect(0.88, 1.00, 0.00, 1.00), c);
            canvas.fill(rect(0.92, 0.96, 0.04, 0.96), BLACK);
        }
        o::DOOR if s == state_idx::LOCKED => {
            canvas.fill(rect(0.00, 1.00, 0.00, 1.00), c);
            canvas.fill(rect(0.06, 0.94, 0.06, 0.94), scaled(c, 0.45));
            canvas.fill(rect(0.52, 0.75, 0.50, 0.56), c);
        }
        o::DOOR => {
            canvas.fill(rect(0.00, 1.00, 0.00, 1.00), c);
            canvas.fill(rect(0.04, 0.96, 0.04, 0.96), BLACK);
            canvas.fill(rect(0.08, 0.92, 0.08, 0.92), c);
            canvas.fill(rect(0.12, 0.88, 0.12, 0.88), BLACK);
            canvas.fill(circle(0.75, 0.50, 0.08), c);
        }
        o::KEY => {
            canvas.fill(rect(0.50, 0.63, 0.31, 0.88), c);
            canvas.fill(rect(0.38, 0.50, 0.59, 0.66), c);
            canvas.fill(rect(0.38, 0.50, 0.81, 0.88), c);
            canvas.fill(circle(0.56, 0.28, 0.190), c);
            canvas.fill(circle(0.56, 0.28, 0.064), BLACK);
        }
        o::BALL => canvas.fill(circle(0.5, 0.5, 0.31), c),
        o::BOX => {
            canvas.fill(rect(0.12, 0.88, 0.12, 0.88), c);
            canvas.fill(rect(0.18, 0.82, 0.18, 0.82), BLACK);
            canvas.fill(rect(0.16, 0.84, 0.47, 0.53), c);
        }
        o::LAVA => {
            canvas.fill(rect(0.0, 1.0, 0.0, 1.0), [255, 128, 0]);
            for i in 0..3 {
                let ylo = 0.3 + 0.2 * f64::from(i);
                let yhi = 0.4 + 0.2 * f64::from(i);
                canvas.fill(line(0.1, ylo, 0.3, yhi, 0.03), BLACK);
                canvas.fill(line(0.3, yhi, 0.5, ylo, 0.03), BLACK);
                canvas.fill(line(0.5, ylo, 0.7, yhi, 0.03), BLACK);
                canvas.fill(line(0.7, yhi, 0.9, ylo, 0.03), BLACK);
            }
        }
        _ => {}
    }
}

/// `Grid.render_tile(obj, agent_dir, highlight, tile_size)` (§7): `obj` is an encoding (`None`
/// for an empty cell), the result `tile_size × tile_size` RGB, row-major.
pub fn render_tile(
    obj: Option<[u8; 3]>,
    agent_dir: Option<u8>,
    highlight: bool,
    tile_size: usize,
) -> Vec<u8> {
    let size = tile_size * SUBDIVS;
    let mut canvas = Canvas::new(size);
    // §7.2 grid lines.
    canvas.fill(rect(0.0, 0.031, 0.0, 1.0), [100, 100, 100]);
    canvas.fill(rect(0.0, 1.0, 0.0, 0.031), [100, 100, 100]);
    if let Some(enc) = obj {
        draw_object(&mut canvas, enc);
    }
    if let Some(dir) = agent_dir {
        canvas.fill(agent_triangle(dir), [255, 0, 0]);
    }
    if highlight {
        // §7.5 highlight_img: v + 0.3 * (255 - v), clipped, truncated.
        for v in &mut canvas.px {
            *v = (f64::from(*v) + 0.3 * f64::from(255 - *v)).clamp(0.0, 255.0) as u8;
        }
    }
    // §7.6 downsample: mean over the 3 x-subpixels, then over the 3 sub-rows, truncated.
    let mut out = vec![0u8; tile_size * tile_size * 3];
    for ty in 0..tile_size {
        for tx in 0..tile_size {
            for ch in 0..3 {
                let mut row_means = [0f64; SUBDIVS];
                for (sy, m) in row_means.iter_mut().enumerate() {
                    let y = ty * SUBDIVS + sy;
                    let mut sum = 0f64;
                    for sx in 0..SUBDIVS {
                        let x = tx * SUBDIVS + sx;
                        sum += f64::from(canvas.px[(y * size + x) * 3 + ch]);
                    }
                    *m = sum / SUBDIVS as f64;
                }
                let mean = (row_means[0] + row_means[1] + row_means[2]) / SUBDIVS as f64;
                out[(ty * tile_size + tx) * 3 + ch] = mean as u8;
            }
        }
    }
    out
}

/// Number of object slots in the atlas: none + 5 plain kinds × 6 colours + door 6 × 3 states +
/// goal + lava (the 51 encodings of `rgb_tiles8.json`).
const NUM_OBJ_SLOTS: usize = 51;
/// Agent slots: none, then directions 0..=3.
const NUM_AGENT_SLOTS: usize = 5;

/// Every tile a MiniGrid cell can render to at one tile size, precomputed.
#[derive(Debug, Clone)]
pub struct Atlas {
    tile_size: usize,
    tile_bytes: usize,
    /// `tiles[(slot * 5 + agent) * 2 + highlight]`, each `tile_bytes` long.
    tiles: Vec<u8>,
    /// Object slot of encoding `(t, c, s)` at `(t * 6 + c) * 3 + s`.
    lut: [u8; 11 * 6 * 3],
}

/// Encodings in atlas slot order (slot 0 = empty).
fn slot_encodings() -> Vec<Option<[u8; 3]>> {
    use object_idx as o;
    let mut v = vec![None];
    for t in [o::WALL, o::FLOOR, o::KEY, o::BALL, o::BOX] {
        for c in 0..6 {
            v.push(Some([t, c, 0]));
        }
    }
    for c in 0..6 {
        for s in 0..3 {
            v.push(Some([o::DOOR, c, s]));
        }
    }
    v.push(Some([o::GOAL, Color::Green.idx(), 0]));
    v.push(Some([o::LAVA, Color::Red.idx(), 0]));
    debug_assert_eq!(v.len(), NUM_OBJ_SLOTS);
    v
}

impl Atlas {
    /// Renders all 510 tiles at `tile_size`.
    pub fn new(tile_size: usize) -> Self {
        let tile_bytes = tile_size * tile_size * 3;
        let mut tiles = Vec::with_capacity(NUM_OBJ_SLOTS * NUM_AGENT_SLOTS * 2 * tile_bytes);
        let mut lut = [0u8; 11 * 6 * 3];
        for (slot, enc) in slot_encodings().into_iter().enumerate() {
            if let Some([t, c, s]) = enc {
                lut[(usize::from(t) * 6 + usize::from(c)) * 3 + usize::from(s)] = slot as u8;
            }
            for agent in 0..NUM_AGENT_SLOTS {
                let dir = (agent > 0).then(|| agent as u8 - 1);
                for highlight in [false, true] {
                    tiles.extend_from_slice(&render_tile(enc, dir, highlight, tile_size));
                }
            }
        }
        Self {
            tile_size,
            tile_bytes,
            tiles,
            lut,
        }
    }

    /// The shared atlas at tile size 8 (the `RGBImgPartialObsWrapper` default), built once.
    pub fn tile8() -> &'static Atlas {
        static ATLAS: OnceLock<Atlas> = OnceLock::new();
        ATLAS.get_or_init(|| Atlas::new(8))
    }

    /// Tile size in pixels.
    pub fn tile_size(&self) -> usize {
        self.tile_size
    }

    /// Index of the tile of encoding `enc` (`t` = unseen or empty → no object).
    #[inline]
    pub(crate) fn index(&self, enc: [u8; 3], agent_dir: Option<u8>, highlight: bool) -> usize {
        let [t, c, s] = enc.map(usize::from);
        let slot = if t <= 1 || t > 10 || c > 5 || s > 2 {
            0
        } else {
            usize::from(self.lut[(t * 6 + c) * 3 + s])
        };
        let agent = agent_dir.map_or(0, |d| usize::from(d) + 1);
        (slot * NUM_AGENT_SLOTS + agent) * 2 + usize::from(highlight)
    }

    /// The pixels of tile `index`.
    #[inline]
    pub(crate) fn pixels(&self, index: usize) -> &[u8] {
        &self.tiles[index * self.tile_bytes..(index + 1) * self.tile_bytes]
    }

    /// `render_tile(enc, agent_dir, highlight)` from the atlas.
    pub fn tile(&self, enc: Option<[u8; 3]>, agent_dir: Option<u8>, highlight: bool) -> &[u8] {
        self.pixels(self.index(enc.unwrap_or([1, 0, 0]), agent_dir, highlight))
    }
}

/// Bytes of one 56×56×3 agent view at tile 8.
pub const POV_RGB_LEN: usize = VIEW * 8 * VIEW * 8 * 3;

/// Copies the 49 tiles `tiles[vy * 7 + vx]` of the tile-8 atlas into the 56×56×3 frame `out`.
#[inline]
pub(crate) fn blit_pov(atlas: &Atlas, tiles: &[usize; VIEW * VIEW], out: &mut [u8; POV_RGB_LEN]) {
    const ROW: usize = 8 * 3;
    for vy in 0..VIEW {
        for py in 0..8 {
            let dst_row = (vy * 8 + py) * VIEW * ROW;
            for vx in 0..VIEW {
                let src = &atlas.pixels(tiles[vy * VIEW + vx])[py * ROW..(py + 1) * ROW];
                let d = dst_row + vx * ROW;
                out[d..d + ROW].copy_from_slice(src);
            }
        }
    }
}

/// `RGBImgPartialObsWrapper` output (§7) as the pure function of the symbolic image it is:
/// `image` in numpy layout (`[vx][vy][c]`, 147 bytes), `out` the 56×56×3 frame. Unseen cells are
/// plain empty tiles, seen cells highlighted, the agent's cell carries the upward triangle.
///
/// # Panics
/// If `image.len() != 147` or `out.len() != 56 * 56 * 3`.
pub fn pov_from_image(image: &[u8], out: &mut [u8]) {
    assert_eq!(image.len(), VIEW * VIEW * 3, "image must be 7*7*3");
    let out: &mut [u8; POV_RGB_LEN] = out.try_into().expect("out must be 56*56*3");
    let atlas = Atlas::tile8();
    let mut tiles = [0usize; VIEW * VIEW];
    for vx in 0..VIEW {
        for vy in 0..VIEW {
            let o = (vx * VIEW + vy) * 3;
            let enc = [image[o], image[o + 1], image[o + 2]];
            let agent = (vx == 3 && vy == 6).then_some(3);
            tiles[vy * VIEW + vx] = atlas.index(enc, agent, enc[0] != object_idx::UNSEEN);
        }
    }
    blit_pov(atlas, &tiles, out);
}

/// The RGB agent view (`RGBImgPartialObsWrapper`, §7) of `view` into the 56×56×3 frame `out`.
///
/// # Panics
/// If `out.len() != 56 * 56 * 3`.
pub(super) fn agent_view_rgb(view: &View<'_>, out: &mut [u8]) {
    let out: &mut [u8; POV_RGB_LEN] = out
        .try_into()
        .expect("RGB observation buffer must be 56*56*3 bytes");
    let atlas = Atlas::tile8();
    let (view, _) = view.codes_and_mask();
    // §7 POV: unseen → plain empty tile; seen → highlighted; the agent's cell gets the
    // upward triangle (agent_dir = 3) over what it carries.
    let mut tiles = [0usize; VIEW_CELLS];
    for (k, (t, &c)) in tiles.iter_mut().zip(view.iter()).enumerate() {
        let enc = [c as u8, (c >> 8) as u8, (c >> 16) as u8];
        let seen = enc[0] != object_idx::UNSEEN;
        let agent = (k == AGENT_CELL).then_some(3);
        *t = atlas.index(enc, agent, seen);
    }
    blit_pov(atlas, &tiles, out);
}

/// Full-grid render of `view`'s state (`RGBImgObsWrapper` / `env.render()`, §7):
/// `(height * ts) × (width * ts)` RGB, row-major; `highlight` shades the cells the agent sees.
/// Returns `(rows, cols, pixels)`.
pub(super) fn full_grid(
    view: &View<'_>,
    tile_size: usize,
    highlight: bool,
) -> (usize, usize, Vec<u8>) {
    let owned;
    let atlas = if tile_size == TILE {
        Atlas::tile8()
    } else {
        owned = Atlas::new(tile_size);
        &owned
    };
    let st = view.st;
    let (w, h) = (st.grid.width(), st.grid.height());
    let mut hl = vec![false; (w * h) as usize];
    if highlight {
        let vis = view.visibility();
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
                img[d..d + row_bytes].copy_from_slice(&tile[py * row_bytes..(py + 1) * row_bytes]);
            }
        }
    }
    (rows, cols, img)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_values_of_the_spec() {
        // minigrid.md §7 "Reference values at tile 8".
        let empty = render_tile(None, None, false, 8);
        assert_eq!(&empty[0..3], &[55, 55, 55]);
        assert_eq!(empty[3], 33);
        assert_eq!(empty[8 * 3], 33);
        assert_eq!(empty[(8 + 1) * 3], 0);
        let hl = render_tile(None, None, true, 8);
        assert_eq!([hl[0], hl[3], hl[(8 + 1) * 3]], [114, 99, 76]);
        let wall = render_tile(Some([2, 5, 0]), None, false, 8);
        assert!(wall.iter().all(|&v| v == 100));
        let goal = render_tile(Some([8, 1, 0]), None, true, 8);
        assert_eq!(&goal[(9) * 3..(9) * 3 + 3], &[76, 255, 76]);
    }

    #[test]
    fn atlas_matches_direct_rendering() {
        let atlas = Atlas::new(8);
        for enc in slot_encodings() {
            for dir in [None, Some(0), Some(3)] {
                for h in [false, true] {
                    assert_eq!(atlas.tile(enc, dir, h), &render_tile(enc, dir, h, 8)[..]);
                }
            }
        }
    }
}
