//! Procgen's pictures drawn as procgen 0.10.7 draws them: `BasicAbstractGame::game_draw` and its
//! parts on the real assets ([`ProcgenAssets`]) through the Qt raster emulation of
//! [`Painter`](super::painter::Painter).
//!
//! `game_draw` = `draw_background` then `draw_foreground`; each is a [`GameLogic`] method whose
//! default calls the `basic_*` function here (the C++ base class), so a game overrides only what
//! its C++ overrides, in its own file:
//!
//! 1. `draw_background`: black, then the level's background image over the world rectangle,
//!    scaled to the world's height and shifted by `bg_pct_x` (or tiled when `bg_tile_ratio < 0`);
//! 2. `draw_foreground`: entities with `render_z == -1`, the grid (every cell in view, through
//!    `draw_image` with `RENDER_EPS` growth), entities with `render_z` 0 then 1;
//! 3. `draw_image`: `image_for_type` (negative: nothing), types ≥ 100 through `draw_grid_obj`,
//!    others the PNG of `asset_for_type(type)[theme]` (mirrored when `is_reflected`), placed in
//!    `adjusted_image_rect`, at the entity's `alpha`, rotated about its centre by `rotation`, or
//!    tiled by `tile_aspect_ratio`.

use std::sync::{Arc, Mutex, OnceLock};

use super::assets::{Image, ProcgenAssets};
use super::engine::{Engine, Entity, GameLogic, INVALID_OBJ, SPACE};
use super::painter::{Painter, RectF};
use super::render::{RENDER_EPS, View};

/// Grid ids from here on have no PNG (`USE_ASSET_THRESHOLD`): `draw_grid_obj` draws them.
pub(crate) const USE_ASSET_THRESHOLD: i32 = 100;
/// Image index stride between themes (`MAX_ASSETS`).
const MAX_ASSETS: i32 = 100;

/// How many themes an image type can have (`MAX_IMAGE_THEMES`).
const MAX_IMAGE_THEMES: usize = 10;

/// The sprites one game has drawn, by image index and reflection (`basic_assets` and
/// `basic_reflections` of the C++): a draw looks its picture up by index instead of by path.
#[derive(Debug)]
pub struct SpriteCache {
    slots: Box<[OnceLock<Arc<Image>>]>,
}

impl Default for SpriteCache {
    fn default() -> Self {
        Self {
            slots: (0..MAX_ASSETS as usize * MAX_IMAGE_THEMES * 2)
                .map(|_| OnceLock::new())
                .collect(),
        }
    }
}

impl SpriteCache {
    /// The slot of image `img_type` in `theme`, plain or mirrored (`None` past the C++'s limits).
    fn slot(&self, img_type: i32, theme: i32, reflected: bool) -> Option<&OnceLock<Arc<Image>>> {
        let idx = usize::try_from(img_type + theme * MAX_ASSETS).ok()?;
        self.slots.get(idx * 2 + usize::from(reflected))
    }
}

/// One picture being drawn: the painter, the frame's view (`prepare_for_drawing`) and the assets.
pub(crate) struct Frame<'a, 'p> {
    /// Where to draw.
    pub p: &'a mut Painter<'p>,
    /// World-to-pixel mapping of this frame.
    pub view: View,
    /// The imported pictures.
    pub assets: &'a ProcgenAssets,
    /// The game's sprites by image index.
    pub sprites: &'a SpriteCache,
    /// The background and grid of an earlier frame, reused while they cannot have changed.
    layer: Option<(&'a LayerCache, LayerKey)>,
    /// Whether `draw_background` restored the cached layer (the grid is in it too).
    restored: bool,
}

/// What the background and the grid layer of a frame depend on besides the grid cells: the
/// picture size, the level's background and world size, the view, and whatever the game says
/// its grid art depends on ([`GameLogic::static_layer_state`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct LayerKey {
    size: usize,
    background_index: i32,
    bg_pct_x: u32,
    main_width: i32,
    main_height: i32,
    unit: u32,
    x_off: u32,
    y_off: u32,
    game_state: u64,
}

/// The canvas right after `draw_background` and the grid of `draw_foreground`, with what it was
/// drawn from. A frame whose key and grid match starts from a copy of it instead of drawing the
/// background picture and every cell again (most of a step's drawing in the games whose view
/// stands still). Entities drawn under the grid (`render_z == -1`) are part of the layer and of
/// its key; games whose art outside entities changes otherwise opt out through
/// [`GameLogic::static_layer_state`].
#[derive(Debug, Default)]
pub struct LayerCache {
    inner: Mutex<Option<Layer>>,
}

#[derive(Debug, Default)]
struct Layer {
    /// The key of the frame drawn last: a layer is only kept once two frames in a row share a
    /// key (a view that moves every step would only pay for copies).
    last_key: Option<LayerKey>,
    /// The background alone (after `draw_background`).
    background_key: Option<LayerKey>,
    background: Vec<u32>,
    /// The background and the grid (after the grid of `draw_foreground`).
    full_key: Option<LayerKey>,
    grid: Vec<i32>,
    full: Vec<u32>,
}

impl Frame<'_, '_> {
    /// `draw_background`'s shortcut: the cached background (and grid, when it is unchanged) of
    /// this frame's key; `false` when the background must be drawn.
    fn restore_layer(&mut self, eng: &Engine) -> bool {
        let Some((cache, key)) = self.layer else {
            return false;
        };
        let mut guard = cache.inner.lock().unwrap_or_else(|p| p.into_inner());
        let l = guard.get_or_insert_with(Layer::default);
        let steady = l.last_key == Some(key);
        l.last_key = Some(key);
        if !steady {
            self.layer = None; // nothing to reuse or keep this frame
            return false;
        }
        if l.full_key == Some(key) && l.grid == eng.grid.cells() {
            self.p.buffer_mut().copy_from_slice(&l.full);
            self.restored = true;
            return true;
        }
        if l.background_key == Some(key) {
            self.p.buffer_mut().copy_from_slice(&l.background);
            return true;
        }
        false
    }

    /// Keeps the canvas as the background of this frame's key.
    fn save_background(&mut self) {
        let Some((cache, key)) = self.layer else {
            return;
        };
        let mut guard = cache.inner.lock().unwrap_or_else(|p| p.into_inner());
        let l = guard.get_or_insert_with(Layer::default);
        if l.background_key != Some(key) {
            l.background_key = Some(key);
            l.background.clear();
            l.background.extend_from_slice(self.p.buffer_mut());
        }
    }

    /// Keeps the canvas as the background and grid of this frame's key (after the grid).
    fn save_layer(&mut self, eng: &Engine) {
        let Some((cache, key)) = self.layer else {
            return;
        };
        let mut guard = cache.inner.lock().unwrap_or_else(|p| p.into_inner());
        let l = guard.get_or_insert_with(Layer::default);
        l.full_key = Some(key);
        l.grid.clear();
        l.grid.extend_from_slice(eng.grid.cells());
        l.full.clear();
        l.full.extend_from_slice(self.p.buffer_mut());
    }
}

impl<'a> Frame<'a, '_> {
    /// `get_screen_rect` in Qt's coordinates.
    pub fn screen_rect(&self, x: f32, y: f32, dx: f32, dy: f32, eps: f32) -> RectF {
        let r = self.view.screen_rect(x, y, dx, dy, eps);
        RectF::from_f32(r.x, r.y, r.w, r.h)
    }

    /// `get_abs_rect`: a box in fractions of `view_dim` (HUD items).
    pub fn abs_rect(&self, x: f32, y: f32, dx: f32, dy: f32) -> RectF {
        let u = self.view.unit;
        RectF::from_f32(x * u, y * u, dx * u, dy * u)
    }

    /// `get_object_rect`: where an entity is drawn (before rotation).
    pub fn object_rect(&self, e: &Entity) -> RectF {
        let r = self.view.object_rect(e);
        RectF::from_f32(r.x, r.y, r.w, r.h)
    }
}

/// Draws `game_draw` of `logic` in state `eng` into `p` (`size × size`).
pub(crate) fn game_draw<L: GameLogic + ?Sized>(
    logic: &L,
    eng: &Engine,
    view: View,
    assets: &ProcgenAssets,
    sprites: &SpriteCache,
    layer: Option<&LayerCache>,
    p: &mut Painter<'_>,
) {
    let layer = match (layer, logic.static_layer_state(eng)) {
        (Some(cache), Some(game_state)) => Some((
            cache,
            LayerKey {
                size: p.width(),
                background_index: eng.background_index,
                bg_pct_x: eng.bg_pct_x.to_bits(),
                main_width: eng.main_width,
                main_height: eng.main_height,
                unit: view.unit.to_bits(),
                x_off: view.x_off.to_bits(),
                y_off: view.y_off.to_bits(),
                game_state: game_state ^ under_grid_entities(eng),
            },
        )),
        _ => None,
    };
    let mut f = Frame {
        p,
        view,
        assets,
        sprites,
        layer,
        restored: false,
    };
    logic.game_draw(eng, &mut f);
}

/// A hash of what the entities drawn under the grid (`render_z == -1`, miner's exit) look
/// like: they are part of the cached layer.
fn under_grid_entities(eng: &Engine) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    for e in eng.entities.iter().filter(|e| e.render_z == -1) {
        (
            e.image_type,
            e.image_theme,
            e.is_reflected,
            e.use_abs_coords,
        )
            .hash(&mut h);
        for v in [e.x, e.y, e.rx, e.ry, e.rotation, e.alpha] {
            v.to_bits().hash(&mut h);
        }
    }
    h.finish()
}

/// `BasicAbstractGame::game_draw`.
pub(crate) fn basic_game_draw<L: GameLogic + ?Sized>(logic: &L, eng: &Engine, f: &mut Frame) {
    logic.draw_background(eng, f);
    logic.draw_foreground(eng, f);
}

/// `BasicAbstractGame::draw_background`.
pub(crate) fn basic_draw_background<L: GameLogic + ?Sized>(logic: &L, eng: &Engine, f: &mut Frame) {
    if f.restore_layer(eng) {
        return;
    }
    let (w, h) = (f.p.width() as f64, f.p.height() as f64);
    f.p.fill_rect(RectF::new(0.0, 0.0, w, h), [0, 0, 0], 255);
    let (mw, mh) = (eng.main_width as f32, eng.main_height as f32);
    let main = f.screen_rect(0.0, mh, mw, mh, 0.0);
    let path = logic.backgrounds()[eng.background_index as usize];
    let assets: &ProcgenAssets = f.assets;
    let bg = assets.background(path);
    let tile_ratio = logic.bg_tile_ratio();
    if tile_ratio < 0.0 {
        tile_image(f.p, bg, main, tile_ratio, true);
    } else {
        let bgw = bg.width as f32;
        let bgh = bg.height as f32;
        let bg_ar = bgw / bgh;
        let world_ar = (f64::from(eng.main_width) / f64::from(eng.main_height)) as f32;
        let extra_w = bg_ar - world_ar;
        let offset_x = eng.bg_pct_x * extra_w;
        let r = adjust_rect(main, RectF::from_f32(-offset_x, 0.0, bg_ar / world_ar, 1.0));
        f.p.draw_image(r, bg, true);
    }
    f.save_background();
}

/// `adjust_rect` of `qt-utils.h`: `adj` in fractions of `rect`.
pub(crate) fn adjust_rect(rect: RectF, adj: RectF) -> RectF {
    RectF::new(
        rect.x + adj.x * rect.w,
        rect.y + adj.y * rect.h,
        adj.w * rect.w,
        adj.h * rect.h,
    )
}

/// `BasicAbstractGame::draw_foreground` (without `paint_vel_info`, which the envs leave off).
pub(crate) fn basic_draw_foreground<L: GameLogic + ?Sized>(logic: &L, eng: &Engine, f: &mut Frame) {
    if !f.restored {
        draw_entities(logic, eng, f, -1);
        draw_grid(logic, eng, f);
        f.save_layer(eng);
    }
    draw_entities(logic, eng, f, 0);
    draw_entities(logic, eng, f, 1);
}

/// The grid part of `draw_foreground`: every cell in view through `draw_image`.
fn draw_grid<L: GameLogic + ?Sized>(logic: &L, eng: &Engine, f: &mut Frame) {
    let (lx, hx, ly, hy) = if f.view.center_agent {
        // the C++ member `visibility` as `prepare_for_drawing` left it: some games' `choose_center`
        // sets it (fruitbot, climber), so it is `choose_center`'s, not the engine's field
        let (_, _, visibility) = logic.choose_center(eng);
        let margin = visibility / 2.0 + 1.0;
        (
            (f.view.center_x - margin) as i32,
            (f.view.center_x + margin) as i32,
            (f.view.center_y - margin) as i32,
            (f.view.center_y + margin) as i32,
        )
    } else {
        (0, eng.main_width - 1, 0, eng.main_height - 1)
    };
    for x in lx..=hx {
        for y in ly..=hy {
            let kind = eng.grid.get(x, y).unwrap_or(eng.out_of_bounds_object);
            if kind == INVALID_OBJ {
                continue;
            }
            let theme = logic.theme_for_grid_obj(eng, kind);
            let r = f.screen_rect(x as f32, (y + 1) as f32, 1.0, 1.0, RENDER_EPS);
            draw_image(logic, eng, f, r, 0.0, false, kind, theme, 1.0, 0.0);
        }
    }
}

/// `draw_entities`: every entity of layer `render_z`, in list order.
pub(crate) fn draw_entities<L: GameLogic + ?Sized>(
    logic: &L,
    eng: &Engine,
    f: &mut Frame,
    render_z: i32,
) {
    for e in &eng.entities {
        if e.render_z == render_z {
            draw_entity(logic, eng, f, e);
        }
    }
}

/// `draw_entity`.
pub(crate) fn draw_entity<L: GameLogic + ?Sized>(
    logic: &L,
    eng: &Engine,
    f: &mut Frame,
    e: &Entity,
) {
    if logic.should_draw_entity(eng, e) {
        let r = f.object_rect(e);
        let tile_ratio = logic.tile_aspect_ratio(e);
        draw_image(
            logic,
            eng,
            f,
            r,
            e.rotation,
            e.is_reflected,
            e.image_type,
            e.image_theme,
            e.alpha,
            tile_ratio,
        );
    }
}

/// The PNG procgen draws for image index `type + theme × 100` (`lookup_asset`'s path), or `None`
/// for a type with no PNG.
pub(crate) fn asset_path<L: GameLogic + ?Sized>(
    logic: &L,
    eng: &Engine,
    img_type: i32,
    theme: i32,
) -> Option<&'static str> {
    let img_idx = img_type + theme * MAX_ASSETS;
    let kind = img_idx % MAX_ASSETS;
    let theme = eng.mask_theme(logic, img_idx / MAX_ASSETS, kind);
    let names = Engine::assets_of(logic, kind);
    names.get(theme as usize).map(|a| a.0)
}

/// `BasicAbstractGame::draw_image`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_image<L: GameLogic + ?Sized>(
    logic: &L,
    eng: &Engine,
    f: &mut Frame,
    base_rect: RectF,
    rotation: f32,
    is_reflected: bool,
    base_type: i32,
    theme: i32,
    alpha: f32,
    tile_ratio: f32,
) {
    let img_type = logic.image_for_type(eng, base_type);
    if img_type < 0 {
        return;
    }
    if img_type >= USE_ASSET_THRESHOLD {
        if img_type != SPACE {
            logic.draw_grid_obj(eng, f, base_rect, img_type, theme);
        }
        return;
    }
    let rect = logic.adjusted_image_rect(eng, img_type, base_rect);
    let lookup = || {
        let path = asset_path(logic, eng, img_type, theme);
        // a type without a PNG would be drawn with a generated asset (`AssetGen`); no game
        // that hra ports draws one
        debug_assert!(path.is_some(), "type {img_type} has no PNG");
        path.map(|p| {
            if is_reflected {
                Arc::clone(f.assets.mirrored(p))
            } else {
                Arc::clone(f.assets.image(p))
            }
        })
    };
    // the C++ asserts `theme < MAX_IMAGE_THEMES`, so every drawable image has a slot
    let sprites: &SpriteCache = f.sprites;
    let Some(slot) = sprites.slot(img_type, theme, is_reflected) else {
        debug_assert!(
            false,
            "image {img_type} theme {theme} is past procgen's limits"
        );
        return;
    };
    let img: &Image = match slot.get() {
        Some(img) => img,
        None => match lookup() {
            Some(img) => slot.get_or_init(|| img),
            None => return,
        },
    };
    if alpha != 1.0 {
        f.p.save();
        f.p.set_opacity(f64::from(alpha));
    }
    if rotation == 0.0 {
        tile_image(f.p, img, rect, tile_ratio, false);
    } else {
        f.p.save();
        let (cx, cy) = rect.center();
        f.p.translate(cx, cy);
        f.p.rotate(f64::from(rotation * 180.0 / std::f32::consts::PI));
        f.p.draw_image(
            RectF::new(-rect.w / 2.0, -rect.h / 2.0, rect.w, rect.h),
            img,
            false,
        );
        f.p.restore();
    }
    if alpha != 1.0 {
        f.p.restore();
    }
}

/// `BasicAbstractGame::tile_image`: `rect` filled with copies of `img` side by side
/// (`tile_ratio > 0`) or stacked (`< 0`), each `|tile_ratio|` times as wide (tall) as the other
/// side; `0` draws it once.
pub(crate) fn tile_image(
    p: &mut Painter<'_>,
    img: &Image,
    rect: RectF,
    tile_ratio: f32,
    opaque: bool,
) {
    if tile_ratio == 0.0 {
        p.draw_image(rect, img, opaque);
        return;
    }
    // the C++ counts tiles in double (qreal sides × float ratio), keeps the tile sides in float
    if tile_ratio < 0.0 {
        let ratio = -tile_ratio;
        let num = ((rect.h / (rect.w * f64::from(ratio))) as i32).max(1);
        let tile_h = (rect.h / f64::from(num)) as f32;
        let tile_w = rect.w as f32;
        for i in 0..num {
            let r = RectF::new(
                rect.x,
                rect.y + f64::from(tile_h * i as f32),
                f64::from(tile_w),
                f64::from(tile_h),
            );
            p.draw_image(r, img, opaque);
        }
    } else {
        let num = ((rect.w / (rect.h * f64::from(tile_ratio))) as i32).max(1);
        let tile_w = (rect.w / f64::from(num)) as f32;
        let tile_h = rect.h as f32;
        for i in 0..num {
            let r = RectF::new(
                rect.x + f64::from(tile_w * i as f32),
                rect.y,
                f64::from(tile_w),
                f64::from(tile_h),
            );
            p.draw_image(r, img, opaque);
        }
    }
}
