//! Pixels of a [`ProcgenGame`] with procgen's geometry and our own art (`art.rs`).
//!
//! The drawing follows `BasicAbstractGame::game_draw` of procgen 0.10.7 step by step:
//!
//! 1. `prepare_for_drawing`: the view is centred on the world's middle
//!    (`center = main_width / 2, main_height / 2`); with `center_agent` off (games whose
//!    `game_reset` clears it, such as maze, heist, bigfish, miner, chaser and leaper) the visible
//!    side is `visibility = max(main_width, main_height)` world units, otherwise (coinrun, which
//!    keeps procgen's default `center_agent = true`) the game's `visibility` around the point its
//!    `choose_center` picks (the agent by default). `unit = 64 / visibility × size / 64`
//!    pixels per world unit, `view_dim = visibility`, `x_off = unit × (center_x − view_dim / 2)`,
//!    `y_off` likewise; world y grows upwards, pixel y downwards.
//! 2. `draw_background`: black, then the background picture of `background_index` over the
//!    world rectangle, scaled to its height and shifted left by `bg_pct_x × (bg_ar − world_ar)`
//!    world heights.
//! 3. `draw_foreground`: entities with `render_z == -1`; every grid cell that is not `SPACE`
//!    (rectangle `(x, y + 1)` to `(x + 1, y)` grown by `RENDER_EPS = 0.02` on each side; with
//!    `center_agent` only the cells within `visibility / 2 + 1` of the centre, out-of-bounds
//!    cells drawn as `out_of_bounds_object`); then entities with `render_z` 0, then 1 (the agent),
//!    each in entity order. An entity covers `(x − rx, y + ry)` to `(x + rx, y − ry)`, mirrored
//!    when `is_reflected` and rotated by `rotation` (radians, clockwise on screen) about its
//!    centre; entities with `use_abs_coords` (heist's key ring) are placed in fractions of the
//!    screen. Heist draws a ring key only once its key is held (`should_draw_entity`).
//!
//! A pixel is covered by a rectangle when its centre lies inside (Qt without antialiasing does
//! about the same); sprites are sampled nearest-neighbour. The 64 × 64 observation caches the
//! background and grid of a level (rebuilt when the grid, background or view changes), so a
//! step costs one 12 KiB copy plus the entities.

use super::art::{self, Art, Rgb, Sprite, TEX};
use std::sync::Arc;

use super::assets::ProcgenAssets;
use super::draw::{self, LayerCache, SpriteCache};
use super::engine::{
    EXPLOSION, EXPLOSION5, Entity, INVALID_OBJ, PLAYER, SPACE, TRAIL, WALL_OBJ, ceil_f32, floor_f32,
};
use super::painter::{Painter, rgb32_to_rgb888};
use super::{ProcgenGame, bigfish, bossfight, heist, maze};

/// Side of the observation in pixels (procgen's `RES_W`, `RES_H`).
pub const OBS_SIZE: usize = 64;
/// Bytes of one observation (`64 × 64 × 3`).
pub const OBS_LEN: usize = OBS_SIZE * OBS_SIZE * 3;
/// Side of the picture `render_rgb` draws for people (the same geometry at 4× resolution).
pub const RENDER_SIZE: usize = 256;
/// Growth of grid cells on each side, in world units (`RENDER_EPS`: closes gaps between cells).
pub const RENDER_EPS: f32 = 0.02;
/// Grid ids from here on have no PNG in procgen (games that use them draw them on their own).
const USE_ASSET_THRESHOLD: i32 = 100;

/// A rectangle in pixels (`x` right, `y` down), as Qt's `QRectF`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left edge.
    pub x: f32,
    /// Top edge.
    pub y: f32,
    /// Width.
    pub w: f32,
    /// Height.
    pub h: f32,
}

/// The world-to-pixel mapping of one frame (`prepare_for_drawing`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Picture side in pixels.
    pub size: usize,
    /// Pixels per world unit.
    pub unit: f32,
    /// World units across the picture.
    pub view_dim: f32,
    /// World point at the picture's centre, x.
    pub center_x: f32,
    /// World point at the picture's centre, y.
    pub center_y: f32,
    /// Horizontal shift in pixels.
    pub x_off: f32,
    /// Vertical shift in pixels.
    pub y_off: f32,
    /// Whether the view follows the agent (procgen's `options.center_agent`).
    pub center_agent: bool,
}

impl View {
    /// The view of `game` drawn `size` pixels square.
    pub fn of(game: &ProcgenGame, size: usize) -> Self {
        let eng = &game.engine;
        let (w, h) = (eng.main_width as f32, eng.main_height as f32);
        let mut center_x = w * 0.5;
        let mut center_y = h * 0.5;
        let visibility = if eng.center_agent {
            let (cx, cy, visibility) = game.logic().choose_center(eng);
            center_x = cx;
            center_y = cy;
            visibility
        } else {
            w.max(h)
        };
        let raw_unit = 64.0 / visibility;
        let unit = raw_unit * (size as f32 / 64.0);
        let view_dim = 64.0 / raw_unit;
        Self {
            size,
            unit,
            view_dim,
            center_x,
            center_y,
            x_off: unit * (center_x - view_dim / 2.0),
            y_off: unit * (center_y - view_dim / 2.0),
            center_agent: eng.center_agent,
        }
    }

    /// `get_screen_rect`: the world box with top-left `(x, y)` and size `dx × dy`, grown by `eps`.
    pub fn screen_rect(&self, x: f32, y: f32, dx: f32, dy: f32, eps: f32) -> Rect {
        Rect {
            x: (x - eps) * self.unit - self.x_off,
            y: (self.view_dim - y - eps) * self.unit + self.y_off,
            w: (dx + 2.0 * eps) * self.unit,
            h: (dy + 2.0 * eps) * self.unit,
        }
    }

    /// `get_object_rect`: where an entity is drawn (before rotation).
    pub fn object_rect(&self, e: &Entity) -> Rect {
        if e.use_abs_coords {
            let d = self.view_dim;
            return Rect {
                x: d * (e.x - e.rx) * self.unit,
                y: d * (e.y + e.ry) * self.unit,
                w: 2.0 * d * e.rx * self.unit,
                h: 2.0 * d * e.ry * self.unit,
            };
        }
        self.screen_rect(e.x - e.rx, e.y + e.ry, 2.0 * e.rx, 2.0 * e.ry, 0.0)
    }

    /// The pixel whose area holds the world point `(x, y)` (may lie outside the picture).
    pub fn to_pixel(&self, x: f32, y: f32) -> (f32, f32) {
        (
            x * self.unit - self.x_off,
            (self.view_dim - y) * self.unit + self.y_off,
        )
    }
}

/// Draws Procgen games as procgen 0.10.7 draws them (`Game::render_to_buf` without
/// antialiasing, then `bgr32_to_rgb888`) on the real assets (see `draw.rs`), keeping the sprites
/// it has looked up (one renderer per env).
#[derive(Debug)]
pub struct ProcgenRenderer {
    assets: Arc<ProcgenAssets>,
    sprites: SpriteCache,
    layer: LayerCache,
}

impl ProcgenRenderer {
    /// A renderer drawing with `assets`.
    pub fn new(assets: Arc<ProcgenAssets>) -> Self {
        Self {
            assets,
            sprites: SpriteCache::default(),
            layer: LayerCache::default(),
        }
    }

    /// `game` drawn `size × size` as RGB bytes into `out`.
    pub fn draw_into(&self, game: &ProcgenGame, size: usize, out: &mut [u8]) {
        self.draw_with(game, size, out, Some(&self.layer));
    }

    /// [`ProcgenRenderer::draw_into`] drawing everything, without the cached background and
    /// grid layer (what the cache must reproduce).
    pub fn draw_uncached_into(&self, game: &ProcgenGame, size: usize, out: &mut [u8]) {
        self.draw_with(game, size, out, None);
    }

    fn draw_with(
        &self,
        game: &ProcgenGame,
        size: usize,
        out: &mut [u8],
        layer: Option<&LayerCache>,
    ) {
        assert_eq!(out.len(), size * size * 3, "render buffer size");
        thread_local! {
            static CANVAS: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        CANVAS.with_borrow_mut(|buf| {
            // every frame starts by covering the whole canvas (black, or a cached layer)
            buf.resize(size * size, 0xff00_0000);
            let mut p = Painter::new(buf, size, size);
            draw::game_draw(
                game.logic(),
                &game.engine,
                View::of(game, size),
                &self.assets,
                &self.sprites,
                layer,
                &mut p,
            );
            rgb32_to_rgb888(buf, out);
        });
    }

    /// [`ProcgenRenderer::draw_into`] into a new buffer.
    pub fn draw(&self, game: &ProcgenGame, size: usize) -> Vec<u8> {
        let mut out = vec![0; size * size * 3];
        self.draw_into(game, size, &mut out);
        out
    }
}

/// The pixels `lo..hi` whose centres lie in `[a, a + len)`, clipped to `0..size`.
#[inline]
fn span(a: f32, len: f32, size: usize) -> (usize, usize) {
    let lo = ceil_f32(a - 0.5).clamp(0.0, size as f32);
    let hi = ceil_f32(a + len - 0.5).clamp(0.0, size as f32);
    if hi > lo {
        (lo as usize, hi as usize)
    } else {
        (0, 0)
    }
}

#[inline]
fn put(out: &mut [u8], o: usize, c: Rgb, alpha: f32) {
    if alpha >= 1.0 {
        out[o..o + 3].copy_from_slice(&c);
    } else {
        let keep = 1.0 - alpha;
        for k in 0..3 {
            let v = f32::from(out[o + k]) * keep + f32::from(c[k]) * alpha;
            out[o + k] = art::round_to_u8(v);
        }
    }
}

/// Paints `art` into `rect`, mirrored by `reflected`, rotated by `rotation` about its centre.
fn draw_art(
    out: &mut [u8],
    size: usize,
    rect: Rect,
    rotation: f32,
    reflected: bool,
    art: Art<'_>,
    alpha: f32,
) {
    if !(rect.w > 0.0 && rect.h > 0.0) || alpha <= 0.0 {
        return;
    }
    let stride = size * 3;
    // a round disc looks the same however it is turned: drawn unrotated, without the trigonometry
    let round = matches!(art, Art::Disc(_)) && (rect.w - rect.h).abs() <= 1e-4 * rect.w;
    if rotation == 0.0 || round {
        let (x0, x1) = span(rect.x, rect.w, size);
        let (y0, y1) = span(rect.y, rect.h, size);
        if x0 == x1 || y0 == y1 {
            return;
        }
        match art {
            Art::Solid(c) => {
                if alpha >= 1.0 {
                    // pixel by pixel: the rectangles are small (a grid cell is a few pixels),
                    // where a `memmove` call per row costs more than the writes
                    for y in y0..y1 {
                        let row = &mut out[y * stride + x0 * 3..y * stride + x1 * 3];
                        for px in row.chunks_exact_mut(3) {
                            px.copy_from_slice(&c);
                        }
                    }
                } else {
                    for y in y0..y1 {
                        for x in x0..x1 {
                            put(out, y * stride + x * 3, c, alpha);
                        }
                    }
                }
            }
            Art::Sprite(s) => {
                let (sx, sy) = (TEX as f32 / rect.w, TEX as f32 / rect.h);
                for y in y0..y1 {
                    let v = ((y as f32 + 0.5 - rect.y) * sy) as usize;
                    let trow = &s.texels[v.min(TEX - 1) * TEX..][..TEX];
                    for x in x0..x1 {
                        let mut u = (((x as f32 + 0.5 - rect.x) * sx) as usize).min(TEX - 1);
                        if reflected {
                            u = TEX - 1 - u;
                        }
                        let t = trow[u];
                        if t[3] != 0 {
                            put(out, y * stride + x * 3, [t[0], t[1], t[2]], alpha);
                        }
                    }
                }
            }
            Art::Disc(c) => {
                let (cx, cy) = (rect.x + rect.w / 2.0, rect.y + rect.h / 2.0);
                let (inv_rx, inv_ry) = (2.0 / rect.w, 2.0 / rect.h);
                // wide discs: per row only the chord, one pixel wider on each side than the exact
                // test needs; small ones test the whole row
                let chords = x1 - x0 > 8;
                for y in y0..y1 {
                    let dy = (y as f32 + 0.5 - cy) * inv_ry;
                    let rest = 1.0 - dy * dy;
                    if rest < 0.0 {
                        continue;
                    }
                    let (a, b) = if chords {
                        let half = rest.sqrt() * rect.w / 2.0;
                        span(cx - half - 1.0, 2.0 * half + 2.0, size)
                    } else {
                        (x0, x1)
                    };
                    for x in a.max(x0)..b.min(x1) {
                        let dx = (x as f32 + 0.5 - cx) * inv_rx;
                        if dx * dx + dy * dy <= 1.0 {
                            put(out, y * stride + x * 3, c, alpha);
                        }
                    }
                }
            }
        }
        return;
    }
    // Rotated: Qt translates to the centre and rotates by `rotation` (clockwise on screen, y
    // down); each pixel centre is taken back into the unrotated rectangle.
    let (sin, cos) = rotation.sin_cos();
    let (cx, cy) = (rect.x + rect.w / 2.0, rect.y + rect.h / 2.0);
    let hw = 0.5 * (rect.w * cos.abs() + rect.h * sin.abs());
    let hh = 0.5 * (rect.w * sin.abs() + rect.h * cos.abs());
    let (x0, x1) = span(cx - hw, 2.0 * hw, size);
    let (y0, y1) = span(cy - hh, 2.0 * hh, size);
    // u = (dx cos + dy sin) / w + 1/2 and v = (-dx sin + dy cos) / h + 1/2, per unit of dx and dy
    let (u_dx, u_dy) = (cos / rect.w, sin / rect.w);
    let (v_dx, v_dy) = (-sin / rect.h, cos / rect.h);
    // wide boxes: per row, only the dx where u and v can lie in [0, 1) (widened by a pixel and a
    // half on each side; the exact test decides every pixel); small ones test the whole row
    let narrow_rows = x1 - x0 > 8;
    for y in y0..y1 {
        let dy = y as f32 + 0.5 - cy;
        let (u0, v0) = (dy * u_dy + 0.5, dy * v_dy + 0.5);
        let (mut a, mut b) = (x0, x1);
        if narrow_rows {
            let (mut lo, mut hi) = (x0 as f32 - cx, x1 as f32 - cx);
            for (slope, at0) in [(u_dx, u0), (v_dx, v0)] {
                if slope.abs() > 1e-9 {
                    let (e0, e1) = (-at0 / slope, (1.0 - at0) / slope);
                    lo = lo.max(e0.min(e1) - 1.5);
                    hi = hi.min(e0.max(e1) + 1.5);
                }
            }
            if hi <= lo {
                continue;
            }
            a = (lo + cx).max(x0 as f32) as usize;
            b = (ceil_f32(hi + cx).max(0.0) as usize).min(x1);
        }
        let row = &mut out[y * stride..(y + 1) * stride];
        // (u, v) of the pixel centres of this row, and the pixels inside the unit square
        let inside = (a..b).filter_map(|x| {
            let dx = x as f32 + 0.5 - cx;
            let (u, v) = (dx * u_dx + u0, dx * v_dx + v0);
            ((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v)).then_some((x * 3, u, v))
        });
        match art {
            Art::Solid(c) => inside.for_each(|(o, _, _)| put(row, o, c, alpha)),
            Art::Disc(c) => inside.for_each(|(o, u, v)| {
                let (du, dv) = (2.0 * u - 1.0, 2.0 * v - 1.0);
                if du * du + dv * dv <= 1.0 {
                    put(row, o, c, alpha);
                }
            }),
            Art::Sprite(s) => inside.for_each(|(o, u, v)| {
                let mut ui = ((u * TEX as f32) as usize).min(TEX - 1);
                if reflected {
                    ui = TEX - 1 - ui;
                }
                let vi = ((v * TEX as f32) as usize).min(TEX - 1);
                let t = s.texels[vi * TEX + ui];
                if t[3] != 0 {
                    put(row, o, [t[0], t[1], t[2]], alpha);
                }
            }),
        }
    }
}

/// Which art set a game uses (games without their own fall back to generic shapes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Family {
    Maze,
    Heist,
    BigFish,
    Other,
}

fn family(game: &ProcgenGame) -> Family {
    // By name, so that games added to `GameId` later fall through to `Other`.
    match game.game().name() {
        "maze" => Family::Maze,
        "heist" => Family::Heist,
        "bigfish" => Family::BigFish,
        _ => Family::Other,
    }
}

fn background_colour(fam: Family, index: i32) -> Rgb {
    let i = index.max(0) as usize;
    match fam {
        Family::Maze | Family::Heist => {
            art::TOPDOWN_BACKGROUNDS[i % art::TOPDOWN_BACKGROUNDS.len()]
        }
        Family::BigFish => art::WATER_BACKGROUNDS[i % art::WATER_BACKGROUNDS.len()],
        Family::Other => art::generic_background(index),
    }
}

fn grid_art(fam: Family, kind: i32) -> Option<Art<'static>> {
    if kind == SPACE || kind < 0 {
        return None;
    }
    if kind >= USE_ASSET_THRESHOLD {
        // procgen's games draw such ids themselves (chaser's orbs); unknown games get a dot
        return (fam == Family::Other).then(|| Art::Disc(art::hashed_colour(kind, 1)));
    }
    let s = art::sprites();
    Some(match (fam, kind) {
        (Family::Maze, WALL_OBJ) => Art::Solid(art::SAND),
        (Family::Maze, maze::GOAL) => Art::Sprite(&s.cheese),
        (Family::Heist, WALL_OBJ) => Art::Solid(art::DIRT),
        (_, WALL_OBJ) => Art::Solid([120, 120, 128]),
        (_, k) => Art::Solid(art::hashed_colour(k, 0)),
    })
}

fn entity_art(fam: Family, e: &Entity) -> Art<'static> {
    let s = art::sprites();
    let theme = e.image_theme.max(0) as usize;
    let ty = e.image_type.abs();
    let pick = |arr: &'static [Sprite; 3]| Art::Sprite(&arr[theme % 3]);
    match (fam, ty) {
        (_, EXPLOSION..=EXPLOSION5) => Art::Sprite(&s.explosions[(ty - EXPLOSION) as usize]),
        (_, TRAIL) => Art::Sprite(&s.trail),
        (Family::Maze, PLAYER) => Art::Sprite(&s.mouse),
        (Family::Heist, PLAYER) => Art::Sprite(&s.astronaut),
        (Family::Heist, heist::KEY) => pick(&s.keys),
        (Family::Heist, heist::LOCKED_DOOR) => pick(&s.locks),
        (Family::Heist, heist::EXIT) => Art::Sprite(&s.gem),
        (Family::BigFish, PLAYER) => Art::Sprite(&s.player_fish),
        (Family::BigFish, bigfish::FISH) => pick(&s.fish),
        (_, PLAYER) => Art::Sprite(&s.generic_agent),
        (_, t) => Art::Disc(art::hashed_colour(t, e.image_theme)),
    }
}

/// `should_draw_entity`: heist shows a ring key once its key is held, bossfight the boss's
/// shield while it is up.
fn should_draw(game: &ProcgenGame, fam: Family, e: &Entity) -> bool {
    if fam == Family::Heist && e.kind == heist::KEY_ON_RING {
        return game
            .heist_keys()
            .and_then(|k| k.get(e.image_theme.max(0) as usize).copied())
            .unwrap_or(false);
    }
    if e.kind == bossfight::SHIELDS
        && let Some(up) = game.bossfight_shields_up()
    {
        return up;
    }
    true
}

fn draw_entities(out: &mut [u8], view: &View, game: &ProcgenGame, fam: Family, z: i32) {
    for e in game.entities() {
        if e.render_z == z && should_draw(game, fam, e) {
            let rect = view.object_rect(e);
            draw_art(
                out,
                view.size,
                rect,
                e.rotation,
                e.is_reflected,
                entity_art(fam, e),
                e.alpha,
            );
        }
    }
}

/// `draw_background`: black, then the level's background picture over the world rectangle.
fn draw_background(out: &mut [u8], view: &View, game: &ProcgenGame, fam: Family) {
    let eng = &game.engine;
    let (w, h) = (eng.main_width as f32, eng.main_height as f32);
    let main = view.screen_rect(0.0, h, w, h, 0.0);
    let world_ar = w / h;
    let bg_ar = art::BACKGROUND_ASPECT;
    let offset_x = eng.bg_pct_x * (bg_ar - world_ar);
    // adjust_rect(main, (-offset_x, 0, bg_ar / world_ar, 1))
    let bg = Rect {
        x: main.x - offset_x * main.w,
        y: main.y,
        w: main.w * bg_ar / world_ar,
        h: main.h,
    };
    let colour = background_colour(fam, eng.background_index);
    let size = view.size;
    let (x0, x1) = span(bg.x, bg.w, size);
    let (y0, y1) = span(bg.y, bg.h, size);
    let stride = size * 3;
    if x0 == x1 || y0 == y1 {
        out.fill(0);
        return;
    }
    // black where the picture does not reach (a moving view can show beyond the world)
    out[..y0 * stride].fill(0);
    out[y1 * stride..].fill(0);
    for y in y0..y1 {
        out[y * stride..y * stride + x0 * 3].fill(0);
        out[y * stride + x1 * 3..(y + 1) * stride].fill(0);
    }
    // one row, then copies (the picture only varies across)
    let first = y0 * stride;
    for x in x0..x1 {
        let u = (x as f32 + 0.5 - bg.x) / bg.w;
        out[first + x * 3..first + x * 3 + 3].copy_from_slice(&art::banded(colour, u));
    }
    let (a, b) = (first + x0 * 3, first + x1 * 3);
    for y in y0 + 1..y1 {
        out.copy_within(a..b, y * stride + x0 * 3);
    }
}

/// The grid part of `draw_foreground`.
fn draw_grid(out: &mut [u8], view: &View, game: &ProcgenGame, fam: Family) {
    let eng = &game.engine;
    let (lx, hx, ly, hy) = if view.center_agent {
        let margin = eng.visibility / 2.0 + 1.0;
        (
            (view.center_x - margin) as i32,
            (view.center_x + margin) as i32,
            (view.center_y - margin) as i32,
            (view.center_y + margin) as i32,
        )
    } else {
        (0, eng.main_width - 1, 0, eng.main_height - 1)
    };
    // Only the cells that reach into the picture (the others would be clipped away whole): cell
    // x covers pixels from (x − eps) · unit − x_off, cell y from (view_dim − y − 1 − eps) · unit +
    // y_off, so the world window is x_off / unit … + view_dim, likewise in y; a margin of two
    // cells keeps every partly visible one.
    let (wx, wy) = (view.x_off / view.unit, view.y_off / view.unit);
    let lx = lx.max(floor_f32(wx - 2.0) as i32);
    let hx = hx.min(ceil_f32(wx + view.view_dim + 2.0) as i32);
    let ly = ly.max(floor_f32(wy - 2.0) as i32);
    let hy = hy.min(ceil_f32(wy + view.view_dim + 2.0) as i32);
    for x in lx..=hx {
        for y in ly..=hy {
            let kind = eng.get_obj(x, y);
            if kind == INVALID_OBJ {
                continue;
            }
            if let Some(a) = grid_art(fam, kind) {
                let r = if kind >= USE_ASSET_THRESHOLD {
                    let d = 0.3; // a dot of 0.4 cells in the middle
                    view.screen_rect(x as f32 + d, (y + 1) as f32 - d, 0.4, 0.4, 0.0)
                } else {
                    view.screen_rect(x as f32, (y + 1) as f32, 1.0, 1.0, RENDER_EPS)
                };
                draw_art(out, view.size, r, 0.0, false, a, 1.0);
            }
        }
    }
}

/// Whether anything is drawn below the grid (then the background + grid layer is not static).
fn has_under_grid_entities(game: &ProcgenGame) -> bool {
    game.entities().iter().any(|e| e.render_z == -1)
}

fn draw_static(out: &mut [u8], view: &View, game: &ProcgenGame, fam: Family) {
    draw_background(out, view, game, fam);
    draw_entities(out, view, game, fam, -1);
    draw_grid(out, view, game, fam);
}

fn draw_dynamic(out: &mut [u8], view: &View, game: &ProcgenGame, fam: Family) {
    draw_entities(out, view, game, fam, 0);
    draw_entities(out, view, game, fam, 1);
}

/// Draws `game` into `out` (`size × size × 3` bytes, RGB, row-major from the top) from scratch.
///
/// # Panics
/// If `out.len() != size * size * 3`.
pub fn render_into(game: &ProcgenGame, size: usize, out: &mut [u8]) {
    assert_eq!(
        out.len(),
        size * size * 3,
        "procgen picture of {size} × {size} × 3 bytes"
    );
    let view = View::of(game, size);
    let fam = family(game);
    draw_static(out, &view, game, fam);
    draw_dynamic(out, &view, game, fam);
}

/// Draws `game` at `size × size` pixels from scratch.
pub fn render(game: &ProcgenGame, size: usize) -> Vec<u8> {
    let mut out = vec![0; size * size * 3];
    render_into(game, size, &mut out);
    out
}

/// What the cached background + grid layer was drawn from.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LayerKey {
    game: super::GameId,
    background_index: i32,
    bg_pct_x: u32,
    width: i32,
    height: i32,
}

/// The 64 × 64 observation renderer: [`render_into`] with the background and grid of the level
/// cached between steps. [`ObsRenderer::draw`] is always correct; [`ObsRenderer::refresh`]
/// (called by the env after each reset and step) only makes it fast.
#[derive(Debug, Clone)]
pub struct ObsRenderer {
    layer: Vec<u8>,
    key: Option<LayerKey>,
    grid: Vec<i32>,
}

impl Default for ObsRenderer {
    fn default() -> Self {
        Self::new()
    }
}

impl ObsRenderer {
    /// An empty cache.
    pub fn new() -> Self {
        Self {
            layer: vec![0; OBS_LEN],
            key: None,
            grid: Vec::new(),
        }
    }

    fn key_of(game: &ProcgenGame) -> Option<LayerKey> {
        let eng = &game.engine;
        if eng.center_agent || has_under_grid_entities(game) {
            return None;
        }
        Some(LayerKey {
            game: game.game(),
            background_index: eng.background_index,
            bg_pct_x: eng.bg_pct_x.to_bits(),
            width: eng.main_width,
            height: eng.main_height,
        })
    }

    fn is_fresh(&self, game: &ProcgenGame) -> bool {
        self.key.is_some()
            && self.key == Self::key_of(game)
            && self.grid.as_slice() == game.grid().cells()
    }

    /// Redraws the cached layer if the level's background, view or grid changed.
    pub fn refresh(&mut self, game: &ProcgenGame) {
        if self.is_fresh(game) {
            return;
        }
        self.key = Self::key_of(game);
        if self.key.is_none() {
            return;
        }
        self.grid.clear();
        self.grid.extend_from_slice(game.grid().cells());
        let view = View::of(game, OBS_SIZE);
        draw_static(&mut self.layer, &view, game, family(game));
    }

    /// Writes the 64 × 64 × 3 observation of `game` into `out`.
    ///
    /// # Panics
    /// If `out.len() != 12288`.
    pub fn draw(&self, game: &ProcgenGame, out: &mut [u8]) {
        assert_eq!(
            out.len(),
            OBS_LEN,
            "procgen observations are 64 × 64 × 3 bytes"
        );
        let view = View::of(game, OBS_SIZE);
        let fam = family(game);
        if self.is_fresh(game) {
            out.copy_from_slice(&self.layer);
        } else {
            draw_static(out, &view, game, fam);
        }
        draw_dynamic(out, &view, game, fam);
    }
}

// ---- text -----------------------------------------------------------------------------------

fn grid_char(fam: Family, kind: i32) -> char {
    match (fam, kind) {
        (_, SPACE) => '.',
        (_, WALL_OBJ) => '#',
        (Family::Maze, maze::GOAL) => 'C',
        (_, INVALID_OBJ) => ' ',
        (_, k) => char::from(b'a' + (k.rem_euclid(26)) as u8),
    }
}

fn entity_char(game: &ProcgenGame, fam: Family, e: &Entity) -> char {
    let agent = game.agent();
    match (fam, e.kind) {
        (Family::Maze, PLAYER) => {
            if e.is_reflected {
                '>'
            } else {
                '<'
            }
        }
        (Family::BigFish, PLAYER) => {
            if e.is_reflected {
                '<'
            } else {
                '>'
            }
        }
        (Family::Heist, PLAYER) => heading_char(e.rotation),
        (_, PLAYER) => '@',
        (Family::Heist, heist::KEY) => ['b', 'g', 'r'][e.image_theme.rem_euclid(3) as usize],
        (Family::Heist, heist::LOCKED_DOOR) => {
            ['B', 'G', 'R'][e.image_theme.rem_euclid(3) as usize]
        }
        (Family::Heist, heist::EXIT) => '$',
        (Family::BigFish, bigfish::FISH) => {
            if e.rx > agent.rx {
                'X'
            } else {
                'o'
            }
        }
        (_, EXPLOSION..=EXPLOSION5) => '*',
        (_, TRAIL) => '\'',
        (_, k) => char::from_digit(k.rem_euclid(10) as u32, 10).unwrap_or('?'),
    }
}

/// The direction character of a heist rotation (`-atan2(dy, dx)`).
fn heading_char(rotation: f32) -> char {
    let octant = ((-rotation).rem_euclid(std::f32::consts::TAU) / std::f32::consts::FRAC_PI_4)
        .round() as i32
        % 8;
    ['>', '/', '^', '\\', '<', '/', 'v', '\\'][octant as usize]
}

/// The level as text: one line per grid row from the top (highest y), entities over the cells
/// they cover (agent last), then a status line and a legend.
///
/// Characters: `#` wall, `.` floor, `C` maze's cheese; `<` `>` the mouse / fish facing, heist's
/// agent by heading (`> / ^ \ < / v \`), `@` an agent of another game; heist's keys `b g r`,
/// locks `B G R`, gem `$`; bigfish's fish `o` (smaller: edible) and `X` (larger: deadly).
pub fn render_text(game: &ProcgenGame) -> String {
    let fam = family(game);
    let eng = &game.engine;
    let (w, h) = (
        eng.main_width.max(0) as usize,
        eng.main_height.max(0) as usize,
    );
    let mut rows: Vec<Vec<char>> = (0..h)
        .map(|r| {
            let y = (h - 1 - r) as i32;
            (0..w)
                .map(|x| grid_char(fam, eng.get_obj(x as i32, y)))
                .collect()
        })
        .collect();
    let mut mark = |e: &Entity, c: char| {
        if e.use_abs_coords {
            return;
        }
        // every cell the entity's box overlaps (at least its centre cell)
        let x0 = (e.x - e.rx).floor().max(0.0) as i64;
        let x1 = ((e.x + e.rx).ceil() as i64 - 1).max(x0);
        let y0 = (e.y - e.ry).floor().max(0.0) as i64;
        let y1 = ((e.y + e.ry).ceil() as i64 - 1).max(y0);
        for y in y0..=y1.min(h as i64 - 1) {
            for x in x0..=x1.min(w as i64 - 1) {
                rows[h - 1 - y as usize][x as usize] = c;
            }
        }
    };
    for e in game.entities().iter().skip(1) {
        if should_draw(game, fam, e) {
            mark(e, entity_char(game, fam, e));
        }
    }
    let agent = game.agent();
    mark(agent, entity_char(game, fam, agent));
    let mut s = String::with_capacity((w + 1) * h + 200);
    for row in rows {
        s.extend(row);
        s.push('\n');
    }
    s.push_str(&format!(
        "{} {}  level {}  step {}/{}  agent ({:.2}, {:.2}) r {:.3}",
        game.game(),
        game.options().distribution_mode.name(),
        game.level_seed(),
        game.cur_time(),
        game.timeout(),
        agent.x,
        agent.y,
        agent.rx
    ));
    if let Some(keys) = game.heist_keys() {
        let held: String = keys
            .iter()
            .zip(['b', 'g', 'r'])
            .filter(|(k, _)| **k)
            .map(|(_, c)| c)
            .collect();
        s.push_str(&format!("  keys held [{held}]"));
    }
    s.push('\n');
    s.push_str(match fam {
        Family::Maze => "legend: # wall  . floor  C cheese  < > mouse facing\n",
        Family::Heist => {
            "legend: # wall  . floor  b g r keys  B G R locks  $ gem  > / ^ \\ < v agent heading\n"
        }
        Family::BigFish => "legend: o smaller fish (edible)  X larger fish  < > player facing\n",
        Family::Other => "legend: # wall  . floor  @ agent  digits: entity type mod 10\n",
    });
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procgen::{DistributionMode, GameId, Logic, ProcgenOptions};

    fn game(id: GameId, mode: DistributionMode, rand_seed: u32) -> ProcgenGame {
        ProcgenGame::new(ProcgenOptions {
            distribution_mode: mode,
            rand_seed,
            ..ProcgenOptions::new(id)
        })
        .unwrap()
    }

    /// Every grid object the view shows is drawn where it is, in the games whose view follows
    /// the agent (the grid loop only visits the cells that reach into the picture).
    #[test]
    fn grid_cells_in_a_moving_view_are_drawn_at_their_place() {
        for id in [
            GameId::CaveFlyer,
            GameId::Jumper,
            GameId::CoinRun,
            GameId::Ninja,
            GameId::Climber,
        ] {
            let mut checked = 0;
            for seed in 0..4 {
                let mut g = game(id, DistributionMode::Easy, seed);
                for t in 0..40 {
                    g.act([7, 8, 5, 1][t % 4]);
                }
                let out = render(&g, 64);
                let view = View::of(&g, 64);
                assert!(view.center_agent, "{id}");
                let fam = family(&g);
                let grid = g.grid();
                for y in 0..grid.height() {
                    for x in 0..grid.width() {
                        let kind = grid.get(x, y).unwrap();
                        let Some(Art::Solid(c)) = grid_art(fam, kind) else {
                            continue;
                        };
                        let (wx, wy) = (x as f32 + 0.5, y as f32 + 0.5);
                        let covered = g.entities().iter().any(|e| {
                            (e.x - wx).abs() < e.rx + 1.0 && (e.y - wy).abs() < e.ry + 1.0
                        });
                        let (px, py) = view.to_pixel(wx, wy);
                        if covered || !(1.0..63.0).contains(&px) || !(1.0..63.0).contains(&py) {
                            continue;
                        }
                        let o = (py as usize * 64 + px as usize) * 3;
                        assert_eq!(&out[o..o + 3], &c, "{id} seed {seed}: cell ({x}, {y})");
                        checked += 1;
                    }
                }
            }
            assert!(checked > 20, "{id}: only {checked} cells checked");
        }
    }

    #[test]
    fn spans_take_the_pixels_whose_centres_are_inside() {
        assert_eq!(span(0.0, 1.0, 64), (0, 1));
        assert_eq!(span(0.4, 0.2, 64), (0, 1));
        assert_eq!(span(0.6, 0.2, 64), (0, 0));
        assert_eq!(span(2.56, 2.56, 64), (3, 5)); // centres 2.5 (out), 3.5, 4.5 (in), 5.5 (out)
        assert_eq!(span(-10.0, 100.0, 64), (0, 64));
        assert_eq!(span(70.0, 3.0, 64), (0, 0));
    }

    #[test]
    fn whole_world_views_fill_the_picture() {
        for (id, side) in [
            (GameId::Maze, None),
            (GameId::Heist, None),
            (GameId::BigFish, Some(20.0)),
        ] {
            for mode in [DistributionMode::Easy, DistributionMode::Hard] {
                let g = game(id, mode, 0);
                let v = View::of(&g, 64);
                let w = side.unwrap_or(g.grid().width() as f32);
                assert!(!v.center_agent);
                assert!((v.unit - 64.0 / w).abs() < 1e-5, "{id} {mode:?}");
                assert!((v.view_dim - w).abs() < 1e-4);
                let r = v.screen_rect(0.0, w, w, w, 0.0);
                assert!(r.x.abs() < 1e-3 && r.y.abs() < 1e-3 && (r.w - 64.0).abs() < 1e-3);
                // 4× picture: 4× the pixels per unit, same layout
                assert!((View::of(&g, 256).unit - 4.0 * v.unit).abs() < 1e-4);
            }
        }
    }

    /// Heist's key ring: `KEY_ON_RING` keys sit in the top-right corner (absolute coordinates,
    /// rotated a quarter turn) and show only once held.
    #[test]
    fn heist_ring_keys_appear_top_right_when_held() {
        for seed in 0..40 {
            let mut g = game(GameId::Heist, DistributionMode::Hard, seed);
            let ring: Vec<Entity> = g
                .entities()
                .iter()
                .filter(|e| e.kind == heist::KEY_ON_RING)
                .cloned()
                .collect();
            if ring.is_empty() {
                continue;
            }
            let v = View::of(&g, 64);
            let r = v.object_rect(&ring[0]);
            // x = 1 - 0.03 * 1.25 = 0.9625, rx = 0.03: 64 × (0.9325 .. 0.9925)
            assert!((r.x - 64.0 * 0.9325).abs() < 1e-3, "{r:?}");
            assert!((r.w - 64.0 * 0.06).abs() < 1e-3, "{r:?}");
            assert!(r.y < 4.0 && r.y > 0.0, "{r:?}");
            let before = render(&g, 64);
            if let Logic::Heist(h) = &mut g.logic {
                h.has_keys[0] = true;
            }
            let after = render(&g, 64);
            let changed: Vec<(usize, usize)> = (0..64 * 64)
                .filter(|i| before[i * 3..i * 3 + 3] != after[i * 3..i * 3 + 3])
                .map(|i| (i % 64, i / 64))
                .collect();
            assert!(!changed.is_empty(), "seed {seed}: the held key shows");
            for &(x, y) in &changed {
                assert!(x >= 58 && y <= 8, "seed {seed}: ring pixel ({x}, {y})");
                let i = (y * 64 + x) * 3;
                let px = [after[i], after[i + 1], after[i + 2]];
                let blue = art::KEY_COLOURS[0];
                assert!(px == blue || px == art::shade_public(blue, 0.6), "{px:?}");
            }
            // rotated a quarter turn: taller than wide
            let xs = changed.iter().map(|p| p.0);
            let ys = changed.iter().map(|p| p.1);
            let w = xs.clone().max().unwrap() - xs.min().unwrap() + 1;
            let h = ys.clone().max().unwrap() - ys.min().unwrap() + 1;
            assert!(h >= w, "seed {seed}: {w} × {h}");
            return;
        }
        panic!("no heist level with keys among 40");
    }

    #[test]
    fn reflection_mirrors_and_rotation_turns_sprites() {
        let s = &art::sprites().player_fish;
        let rect = Rect {
            x: 8.0,
            y: 8.0,
            w: 32.0,
            h: 32.0,
        };
        let draw = |rot: f32, refl: bool| {
            let mut out = vec![0u8; 48 * 48 * 3];
            draw_art(&mut out, 48, rect, rot, refl, Art::Sprite(s), 1.0);
            out
        };
        let plain = draw(0.0, false);
        let mirrored = draw(0.0, true);
        let at = |o: &[u8], x: usize, y: usize| o[(y * 48 + x) * 3..(y * 48 + x) * 3 + 3].to_vec();
        for y in 8..40 {
            for x in 8..40 {
                assert_eq!(at(&plain, x, y), at(&mirrored, 47 - x, y));
            }
        }
        // a half turn equals mirroring both ways
        let turned = draw(std::f32::consts::PI, false);
        let mut same = 0;
        for y in 8..40 {
            for x in 8..40 {
                same += usize::from(at(&plain, x, y) == at(&turned, 47 - x, 47 - y));
            }
        }
        assert!(same >= 32 * 32 - 40, "{same}");
    }
}
