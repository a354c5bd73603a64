//! Observations (crafter.md §12): the 64 × 64 × 3 RGB image of the 9 × 7 local view plus the
//! 9 × 2 inventory rows, with Crafter's daylight blend and sleep darkening; the symbolic
//! observation; and a full-world render for GIFs.

use std::sync::OnceLock;

use super::rules::{Item, Material, AREA, ITEM_COUNT, ITEM_MAX, VIEW_H, VIEW_W};
use super::textures::{textures, Sprite, SpriteId, UNIT};
use super::world::{Object, ObjectKind, World};

/// RGB observation side in pixels.
pub const OBS_SIZE: usize = 64;
/// Bytes of one RGB observation.
pub const RGB_LEN: usize = OBS_SIZE * OBS_SIZE * 3;
/// World-view width in pixels (9 cells × 7).
const VIEW_PX_W: usize = VIEW_W as usize * UNIT;
/// World-view height in pixels (7 cells × 7).
const VIEW_PX_H: usize = VIEW_H as usize * UNIT;
const STRIDE: usize = OBS_SIZE * 3;

/// Symbolic observation shape `[9, 9, 3]` (see [`observe_symbolic`]).
pub const SYMBOLIC_SHAPE: [usize; 3] = [9, 9, 3];
/// Bytes of one symbolic observation.
pub const SYMBOLIC_LEN: usize = 9 * 9 * 3;

/// The sprite an object is drawn with.
pub fn sprite_of(obj: &Object, player_sleeping: bool) -> SpriteId {
    match obj.kind {
        ObjectKind::Player if player_sleeping => SpriteId::PlayerSleep,
        ObjectKind::Player => SpriteId::player(obj.facing),
        ObjectKind::Cow => SpriteId::Cow,
        ObjectKind::Zombie => SpriteId::Zombie,
        ObjectKind::Skeleton => SpriteId::Skeleton,
        ObjectKind::Arrow => SpriteId::arrow(obj.facing),
        ObjectKind::Plant if obj.ripe() => SpriteId::PlantRipe,
        ObjectKind::Plant => SpriteId::Plant,
    }
}

#[inline]
fn blit(out: &mut [u8], stride: usize, x0: usize, y0: usize, tex: &Sprite, opaque: bool) {
    for ty in 0..UNIT {
        let row = (y0 + ty) * stride + x0 * 3;
        let dst = &mut out[row..row + UNIT * 3];
        if opaque {
            for tx in 0..UNIT {
                dst[tx * 3..tx * 3 + 3].copy_from_slice(&tex.rgb[ty][tx]);
            }
        } else {
            for tx in 0..UNIT {
                if tex.alpha[ty][tx] {
                    dst[tx * 3..tx * 3 + 3].copy_from_slice(&tex.rgb[ty][tx]);
                }
            }
        }
    }
}

struct LightTables {
    /// Vignette `1 − exp(−0.5 r² / 0.5²)` over the 63 × 49 view, r over [−1, 1]² (crafter.md §12).
    vignette: Vec<f32>,
    /// Grey noise values in [32, 127], indexed with a per-step offset.
    noise: Vec<f32>,
}

fn light_tables() -> &'static LightTables {
    static T: OnceLock<LightTables> = OnceLock::new();
    T.get_or_init(|| {
        let mut vignette = Vec::with_capacity(VIEW_PX_W * VIEW_PX_H);
        for py in 0..VIEW_PX_H {
            for px in 0..VIEW_PX_W {
                let x = -1.0 + 2.0 * px as f64 / (VIEW_PX_W - 1) as f64;
                let y = -1.0 + 2.0 * py as f64 / (VIEW_PX_H - 1) as f64;
                let r2 = x * x + y * y;
                vignette.push((1.0 - (-0.5 * r2 / (0.5 * 0.5)).exp()) as f32);
            }
        }
        let mut rng = super::rng::Rng::new(0x6e69_6768_74); // "night"
        let noise = (0..NOISE_LEN).map(|_| (32.0 + 95.0 * rng.uniform()) as f32).collect();
        LightTables { vignette, noise }
    })
}

const NOISE_LEN: usize = 8192;

/// Writes the 64 × 64 × 3 RGB observation of `world` into `out` (crafter.md §12).
///
/// The night noise is deterministic in (`noise_key`, step), drawn from a fixed table rather than
/// the world's stream, so observing never changes the game (crafter.md §12 [suggestion]).
pub fn observe_rgb(world: &World, noise_key: u64, out: &mut [u8]) {
    assert_eq!(out.len(), RGB_LEN, "Crafter RGB observations are 64 × 64 × 3 bytes");
    let tex = textures();
    let (px, py) = world.player_pos();
    let sleeping = world.player.sleeping;
    // World view: cell (gx, gy) shows player + (gx − 4, gy − 3).
    for gy in 0..VIEW_H {
        for gx in 0..VIEW_W {
            let pos = (px + gx - VIEW_W / 2, py + gy - VIEW_H / 2);
            let (x0, y0) = (gx as usize * UNIT, gy as usize * UNIT);
            let m = world.material(pos);
            blit(out, STRIDE, x0, y0, &tex.materials[m as usize], true);
            if let Some(obj) = world.object_at(pos).and_then(|s| world.object(s)) {
                blit(out, STRIDE, x0, y0, &tex.objects[sprite_of(obj, sleeping) as usize], false);
            }
        }
        // Last pixel column stays black.
        for ty in 0..UNIT {
            let i = (gy as usize * UNIT + ty) * STRIDE + VIEW_PX_W * 3;
            out[i..i + 3].fill(0);
        }
    }
    light(out, world.daylight as f32, noise_key.wrapping_add(u64::from(world.step)), sleeping);
    // Inventory rows on black, and the last pixel row.
    out[VIEW_PX_H * STRIDE..].fill(0);
    for (i, &count) in world.player.inventory.iter().enumerate().take(ITEM_COUNT) {
        if count <= 0 {
            continue;
        }
        let x0 = (i % 9) * UNIT;
        let y0 = VIEW_PX_H + (i / 9) * UNIT;
        let icon = &tex.icons[i];
        for y in 0..5 {
            for x in 0..5 {
                if icon.alpha[y][x] {
                    let o = (y0 + y) * STRIDE + (x0 + x) * 3;
                    out[o..o + 3].copy_from_slice(&icon.rgb[y][x]);
                }
            }
        }
        // The count digit in white at offset (2, 2), a 4 × 4 box (3 × 4 glyph with a 1 px margin).
        let glyph = &tex.digits[count.clamp(0, ITEM_MAX) as usize];
        for (y, row) in glyph.iter().enumerate() {
            for (x, &on) in row.iter().enumerate() {
                if on {
                    let o = (y0 + 2 + y) * STRIDE + (x0 + 3 + x) * 3;
                    out[o..o + 3].fill(255);
                }
            }
        }
    }
}

/// Daylight and sleep post-processing of the world view (crafter.md §12), in closed form:
/// with d = daylight, m = 2(0.5 − d)·vignette (0 when d ≥ 0.5), n the grey noise and L the luma,
/// `out = [d + 0.2(1−d)(1−m)]·c + 0.3(1−d)(1−m)·L + 0.5(1−d)·m·n + 0.5(1−d)·tint`, which is
/// noise blend → saturation 40 % → 50/50 tint (0, 16, 64) → `d·view + (1−d)·night`.
/// Sleeping then fully desaturates and blends 50/50 with (0, 0, 16).
fn light(out: &mut [u8], d: f32, key: u64, sleeping: bool) {
    const TINT: [f32; 3] = [0.0, 16.0, 64.0];
    const SLEEP_TINT: [f32; 3] = [0.0, 0.0, 16.0];
    let t = light_tables();
    let night = 1.0 - d;
    let amount = if d < 0.5 { 2.0 * (0.5 - d) } else { 0.0 };
    let tint = [0.5 * night * TINT[0], 0.5 * night * TINT[1], 0.5 * night * TINT[2]];
    let offset = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as usize % NOISE_LEN;
    for py in 0..VIEW_PX_H {
        let row = &mut out[py * STRIDE..py * STRIDE + VIEW_PX_W * 3];
        let vig = &t.vignette[py * VIEW_PX_W..(py + 1) * VIEW_PX_W];
        for (px, pix) in row.chunks_exact_mut(3).enumerate() {
            let m = amount * vig[px];
            let keep = 1.0 - m;
            let a = d + 0.2 * night * keep;
            let b = 0.3 * night * keep;
            let e = if amount > 0.0 { 0.5 * night * m * t.noise[(offset + py * VIEW_PX_W + px) % NOISE_LEN] } else { 0.0 };
            let (r, g, bl) = (f32::from(pix[0]), f32::from(pix[1]), f32::from(pix[2]));
            let luma = 0.299 * r + 0.587 * g + 0.114 * bl;
            let base = b * luma + e;
            let mut o = [a * r + base + tint[0], a * g + base + tint[1], a * bl + base + tint[2]];
            if sleeping {
                let l = 0.299 * o[0] + 0.587 * o[1] + 0.114 * o[2];
                o = [0.5 * l + 0.5 * SLEEP_TINT[0], 0.5 * l + 0.5 * SLEEP_TINT[1], 0.5 * l + 0.5 * SLEEP_TINT[2]];
            }
            pix[0] = o[0].clamp(0.0, 255.0) as u8;
            pix[1] = o[1].clamp(0.0, 255.0) as u8;
            pix[2] = o[2].clamp(0.0, 255.0) as u8;
        }
    }
}

/// Object class ids of the symbolic observation (0 = none).
pub fn symbolic_object_id(obj: &Object) -> u8 {
    match obj.kind {
        ObjectKind::Player => 1,
        ObjectKind::Cow => 2,
        ObjectKind::Zombie => 3,
        ObjectKind::Skeleton => 4,
        ObjectKind::Arrow => 5,
        ObjectKind::Plant if obj.ripe() => 7,
        ObjectKind::Plant => 6,
    }
}

/// Writes the symbolic observation, shape `[9, 9, 3]` (rows, columns, channels), into `out`:
///
/// * rows 0..7 are the 9 × 7 local view (the player at row 3, column 4): channel 0 the material id
///   (0 = outside, 1..=12 as in crafter.md §2), channel 1 the object class (0 none, 1 player, 2 cow,
///   3 zombie, 4 skeleton, 5 arrow, 6 plant, 7 ripe plant), channel 2 the facing + 1 of the player
///   or an arrow (1 left, 2 right, 3 up, 4 down), else 0;
/// * rows 7..9 are the 18 inventory slots in the order of crafter.md §2 (slot i at row 7 + i / 9,
///   column i % 9): channel 0 the count 0..=9; slot 16 holds the daylight × 255 and slot 17 the
///   sleeping flag (0/1) in channel 0; channels 1 and 2 are 0.
pub fn observe_symbolic(world: &World, out: &mut [u8]) {
    assert_eq!(out.len(), SYMBOLIC_LEN, "Crafter symbolic observations are 9 × 9 × 3 bytes");
    out.fill(0);
    let (px, py) = world.player_pos();
    for gy in 0..VIEW_H {
        for gx in 0..VIEW_W {
            let pos = (px + gx - VIEW_W / 2, py + gy - VIEW_H / 2);
            let o = ((gy * 9 + gx) * 3) as usize;
            out[o] = world.material(pos) as u8;
            if let Some(obj) = world.object_at(pos).and_then(|s| world.object(s)) {
                out[o + 1] = symbolic_object_id(obj);
                if matches!(obj.kind, ObjectKind::Player | ObjectKind::Arrow) {
                    out[o + 2] = obj.facing as u8 + 1;
                }
            }
        }
    }
    for (i, &count) in world.player.inventory.iter().enumerate() {
        out[((7 * 9 + i) * 3) as usize] = count.clamp(0, ITEM_MAX) as u8;
    }
    out[(7 * 9 + 16) * 3] = (world.daylight.clamp(0.0, 1.0) * 255.0).round() as u8;
    out[(7 * 9 + 17) * 3] = u8::from(world.player.sleeping);
}

/// Renders the whole 64 × 64 world at `scale` × 7 pixels per cell, without lighting: returns
/// (width, height, RGB bytes). For GIFs and debugging.
pub fn render_world(world: &World, scale: usize) -> (usize, usize, Vec<u8>) {
    let scale = scale.max(1);
    let tex = textures();
    let side = AREA as usize * UNIT;
    let mut base = vec![0u8; side * side * 3];
    let stride = side * 3;
    for y in 0..AREA {
        for x in 0..AREA {
            let (x0, y0) = (x as usize * UNIT, y as usize * UNIT);
            blit(&mut base, stride, x0, y0, &tex.materials[world.material((x, y)) as usize], true);
            if let Some(obj) = world.object_at((x, y)).and_then(|s| world.object(s)) {
                blit(&mut base, stride, x0, y0, &tex.objects[sprite_of(obj, world.player.sleeping) as usize], false);
            }
        }
    }
    if scale == 1 {
        return (side, side, base);
    }
    let big = side * scale;
    let mut out = vec![0u8; big * big * 3];
    for y in 0..big {
        for x in 0..big {
            let s = ((y / scale) * side + x / scale) * 3;
            let d = (y * big + x) * 3;
            out[d..d + 3].copy_from_slice(&base[s..s + 3]);
        }
    }
    (big, big, out)
}

/// Mean colour of a material texture (for tests and docs).
pub fn material_mean_color(m: Material) -> [f64; 3] {
    let t = &textures().materials[m as usize];
    let mut sum = [0.0; 3];
    for row in &t.rgb {
        for px in row {
            for c in 0..3 {
                sum[c] += f64::from(px[c]);
            }
        }
    }
    sum.map(|s| s / (UNIT * UNIT) as f64)
}

/// Index of `item` in the inventory rows (slot i at column i % 9, row i / 9; crafter.md §12).
pub fn inventory_slot(item: Item) -> (usize, usize) {
    (item as usize % 9, item as usize / 9)
}
