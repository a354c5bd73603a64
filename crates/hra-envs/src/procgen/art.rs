//! Our own art for the procgen games, drawn in code: flat colours and simple shapes, no PNG.
//!
//! Every sprite is a 16 × 16 RGBA bitmap (alpha 0 or 255) built from shape tests at the texel
//! centres, sampled nearest-neighbour into the entity's rectangle by `render.rs` (as Qt draws a
//! PNG into a `QRectF` without smoothing). Sprites that face a direction face the way the
//! unreflected procgen PNG does, so `is_reflected` and `rotation` turn them the same way:
//! maze's mouse faces left, heist's astronaut and bigfish's fish face right.
//!
//! Colours stand in for the PNGs they replace: sand walls and cheese in maze, dirt walls,
//! blue/green/red keys and locks and a yellow gem in heist, an orange player fish among green,
//! pink and pale-yellow fish in bigfish. Backgrounds are one colour per `background_index` with
//! soft vertical bands, so that the `bg_pct_x` offset shows as in procgen.

use std::sync::OnceLock;

/// An RGB colour.
pub type Rgb = [u8; 3];

/// Texels per sprite side.
pub const TEX: usize = 16;

/// A 16 × 16 sprite: RGBA texels, row-major from the top; alpha is 0 (transparent) or 255.
#[derive(Clone)]
pub struct Sprite {
    /// Texels, `[r, g, b, a]`.
    pub texels: [[u8; 4]; TEX * TEX],
}

impl Sprite {
    /// Builds a sprite from `f(u, v)` at the texel centres (`u` right, `v` down, both in `0..1`).
    fn from_fn(f: impl Fn(f32, f32) -> Option<Rgb>) -> Self {
        let mut texels = [[0u8; 4]; TEX * TEX];
        for j in 0..TEX {
            for i in 0..TEX {
                let u = (i as f32 + 0.5) / TEX as f32;
                let v = (j as f32 + 0.5) / TEX as f32;
                if let Some([r, g, b]) = f(u, v) {
                    texels[j * TEX + i] = [r, g, b, 255];
                }
            }
        }
        Self { texels }
    }
}

/// How a rectangle is painted.
#[derive(Clone, Copy)]
pub enum Art<'a> {
    /// A sprite stretched over the rectangle.
    Sprite(&'a Sprite),
    /// The whole rectangle in one colour.
    Solid(Rgb),
    /// An ellipse inscribed in the rectangle (the generic fallback for unknown entities).
    Disc(Rgb),
}

fn inside_ellipse(u: f32, v: f32, cu: f32, cv: f32, ru: f32, rv: f32) -> bool {
    let (du, dv) = ((u - cu) / ru, (v - cv) / rv);
    du * du + dv * dv <= 1.0
}

/// `v.round().clamp(0.0, 255.0) as u8` without the libm call: `v + 0.5` is exact in `f64`, and
/// the saturating `as u8` truncates it (negative values and NaN give 0, large ones 255).
#[inline]
pub(crate) fn round_to_u8(v: f32) -> u8 {
    (f64::from(v) + 0.5) as u8
}

fn shade(c: Rgb, f: f32) -> Rgb {
    c.map(|x| round_to_u8(f32::from(x) * f))
}

/// `c` scaled by `f` (tests compare drawn pixels with shaded palette colours).
#[cfg(test)]
pub fn shade_public(c: Rgb, f: f32) -> Rgb {
    shade(c, f)
}

// ---- palette --------------------------------------------------------------------------------

/// Maze walls (`sandCenter.png`).
pub const SAND: Rgb = [222, 196, 140];
/// Heist walls (`dirtCenter.png`).
pub const DIRT: Rgb = [166, 112, 62];
/// Maze's cheese.
pub const CHEESE: Rgb = [250, 204, 40];
/// Heist's gem.
pub const GEM: Rgb = [255, 226, 60];
/// Heist key and lock colours by `image_theme`: blue, green, red (procgen's PNG order).
pub const KEY_COLOURS: [Rgb; 3] = [[40, 110, 235], [40, 185, 60], [225, 45, 45]];
/// Bigfish's player fish.
pub const PLAYER_FISH: Rgb = [255, 138, 20];
/// Bigfish's other fish by `image_theme`.
pub const FISH_COLOURS: [Rgb; 3] = [[110, 215, 90], [240, 105, 175], [245, 235, 130]];

/// Floors of the top-down games (maze, heist): procgen's 9 `topdown_backgrounds`.
pub const TOPDOWN_BACKGROUNDS: [Rgb; 9] = [
    [66, 110, 58],
    [92, 124, 70],
    [84, 86, 96],
    [58, 70, 102],
    [46, 96, 94],
    [100, 78, 110],
    [84, 62, 52],
    [40, 58, 42],
    [108, 110, 122],
];
/// Water of bigfish: procgen's 7 `water_backgrounds`.
pub const WATER_BACKGROUNDS: [Rgb; 7] = [
    [28, 62, 124],
    [20, 82, 140],
    [36, 104, 150],
    [18, 50, 92],
    [26, 92, 112],
    [52, 70, 132],
    [12, 40, 82],
];

/// Width / height of our background pictures (procgen's are PNGs of their own sizes); what
/// sticks out of a square world is cut off, shifted by `bg_pct_x` as in `draw_background`.
pub const BACKGROUND_ASPECT: f32 = 1.5;

/// A colour from two ints, for objects of games this art does not know.
pub fn hashed_colour(a: i32, b: i32) -> Rgb {
    let mut h = (a as u32).wrapping_mul(0x9E37_79B1) ^ (b as u32).wrapping_mul(0x85EB_CA77);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    // keep it bright enough to stand out from dark backgrounds
    [
        96 + (h & 0x9F) as u8,
        96 + ((h >> 8) & 0x9F) as u8,
        96 + ((h >> 16) & 0x9F) as u8,
    ]
}

/// Background colour `index` of a game whose art is unknown: a dark grey-blue tint per index.
pub fn generic_background(index: i32) -> Rgb {
    let c = hashed_colour(index, 7);
    c.map(|x| x / 3)
}

/// The shade of a background at `u` (0..1 across the picture's width): soft vertical bands.
#[inline]
pub fn band_factor(u: f32) -> f32 {
    let t = (u * 6.0).fract();
    let tri = (2.0 * t - 1.0).abs(); // 1 at band edges, 0 in the middle
    0.92 + 0.16 * tri
}

/// A background colour at band position `u`.
pub fn banded(c: Rgb, u: f32) -> Rgb {
    shade(c, band_factor(u))
}

// ---- sprites --------------------------------------------------------------------------------

/// All sprites, built once.
pub struct Sprites {
    /// Maze agent, facing left.
    pub mouse: Sprite,
    /// Maze goal.
    pub cheese: Sprite,
    /// Heist agent, facing right.
    pub astronaut: Sprite,
    /// Heist keys by theme.
    pub keys: [Sprite; 3],
    /// Heist locks by theme.
    pub locks: [Sprite; 3],
    /// Heist exit.
    pub gem: Sprite,
    /// Bigfish player, facing right.
    pub player_fish: Sprite,
    /// Bigfish other fish by theme, facing right.
    pub fish: [Sprite; 3],
    /// Explosion frames 1..5 (reserved assets every game shares).
    pub explosions: [Sprite; 5],
    /// Trail particle.
    pub trail: Sprite,
    /// The agent of a game this art does not know: a white disc with a dark core.
    pub generic_agent: Sprite,
}

/// The sprites.
pub fn sprites() -> &'static Sprites {
    static S: OnceLock<Sprites> = OnceLock::new();
    S.get_or_init(build)
}

fn fish_sprite(body: Rgb) -> Sprite {
    let fin = shade(body, 0.75);
    Sprite::from_fn(|u, v| {
        if inside_ellipse(u, v, 0.78, 0.4, 0.06, 0.07) {
            return Some([20, 20, 30]);
        }
        if inside_ellipse(u, v, 0.58, 0.5, 0.4, 0.4) {
            // a fin across the back
            if inside_ellipse(u, v, 0.5, 0.32, 0.14, 0.1) {
                return Some(fin);
            }
            return Some(body);
        }
        // tail: a triangle opening to the left
        if u < 0.26 && (v - 0.5).abs() < (0.26 - u) * 1.7 + 0.04 {
            return Some(fin);
        }
        None
    })
}

fn key_sprite(c: Rgb) -> Sprite {
    // chunky, so that a key two pixels high still reads as a bar of its colour
    let dark = shade(c, 0.6);
    Sprite::from_fn(|u, v| {
        let ring = inside_ellipse(u, v, 0.24, 0.5, 0.24, 0.5);
        let hole = inside_ellipse(u, v, 0.22, 0.5, 0.07, 0.13);
        if ring && !hole {
            return Some(c);
        }
        if (0.4..0.97).contains(&u) && (0.2..0.8).contains(&v) {
            return Some(c);
        }
        if ((0.7..0.8).contains(&u) || (0.86..0.96).contains(&u)) && v >= 0.8 {
            return Some(dark);
        }
        None
    })
}

fn lock_sprite(c: Rgb) -> Sprite {
    let edge = shade(c, 0.65);
    Sprite::from_fn(|u, v| {
        let hole = inside_ellipse(u, v, 0.5, 0.44, 0.1, 0.1)
            || ((0.46..0.54).contains(&u) && (0.44..0.72).contains(&v));
        if hole {
            return Some([24, 20, 28]);
        }
        if !(0.06..0.94).contains(&u) || !(0.06..0.94).contains(&v) {
            return Some(edge);
        }
        Some(c)
    })
}

fn disc_sprite(outer: Rgb, inner: Rgb, r_inner: f32) -> Sprite {
    Sprite::from_fn(|u, v| {
        if inside_ellipse(u, v, 0.5, 0.5, r_inner, r_inner) {
            Some(inner)
        } else if inside_ellipse(u, v, 0.5, 0.5, 0.48, 0.48) {
            Some(outer)
        } else {
            None
        }
    })
}

fn build() -> Sprites {
    let mouse = Sprite::from_fn(|u, v| {
        // facing left: nose, eye and ear on the left, tail to the right
        if inside_ellipse(u, v, 0.08, 0.56, 0.07, 0.07) {
            return Some([240, 120, 150]);
        }
        if inside_ellipse(u, v, 0.22, 0.46, 0.05, 0.05) {
            return Some([15, 15, 20]);
        }
        if inside_ellipse(u, v, 0.36, 0.22, 0.11, 0.11) {
            return Some([235, 150, 170]);
        }
        if inside_ellipse(u, v, 0.26, 0.54, 0.2, 0.2) {
            return Some([200, 200, 210]);
        }
        if inside_ellipse(u, v, 0.6, 0.6, 0.34, 0.3) {
            return Some([150, 150, 162]);
        }
        if u > 0.86 && (v - 0.72).abs() < 0.05 {
            return Some([230, 140, 160]);
        }
        None
    });
    let cheese = Sprite::from_fn(|u, v| {
        // a wedge: flat bottom, slanted top towards the right
        let top = 0.22 + 0.3 * u;
        if !(0.06..0.94).contains(&u) || v < top || v > 0.86 {
            return None;
        }
        if inside_ellipse(u, v, 0.34, 0.62, 0.08, 0.08)
            || inside_ellipse(u, v, 0.7, 0.74, 0.06, 0.06)
        {
            return Some([205, 150, 20]);
        }
        Some(CHEESE)
    });
    let astronaut = Sprite::from_fn(|u, v| {
        // facing right: visor on the right, backpack on the left
        if inside_ellipse(u, v, 0.7, 0.5, 0.17, 0.24) {
            return Some([70, 190, 240]);
        }
        if (0.04..0.24).contains(&u) && (0.2..0.8).contains(&v) {
            return Some([130, 130, 145]);
        }
        if inside_ellipse(u, v, 0.52, 0.5, 0.42, 0.46) {
            return Some([238, 238, 244]);
        }
        None
    });
    let gem = Sprite::from_fn(|u, v| {
        let d = (u - 0.5).abs();
        let crown = (0.12..0.4).contains(&v) && d < 0.32 + (v - 0.12) * 0.6;
        let point = (0.4..0.92).contains(&v) && d < 0.48 * (0.92 - v) / 0.52;
        if crown && v < 0.22 && d < 0.2 {
            return Some([255, 250, 200]);
        }
        if crown || point {
            return Some(if u < 0.5 { GEM } else { shade(GEM, 0.85) });
        }
        None
    });
    let explosion = |k: usize| {
        let f = 1.0 - 0.15 * k as f32;
        disc_sprite(shade([255, 110, 20], f), shade([255, 220, 80], f), 0.22)
    };
    Sprites {
        mouse,
        cheese,
        astronaut,
        keys: KEY_COLOURS.map(key_sprite),
        locks: KEY_COLOURS.map(lock_sprite),
        gem,
        player_fish: fish_sprite(PLAYER_FISH),
        fish: FISH_COLOURS.map(fish_sprite),
        explosions: [0, 1, 2, 3, 4].map(explosion),
        trail: disc_sprite([240, 240, 240], [255, 255, 255], 0.2),
        generic_agent: disc_sprite([245, 245, 245], [30, 30, 40], 0.2),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn round_to_u8_is_round_then_clamp() {
        let mut values = vec![
            -1e9f32, -0.7, -0.5, -0.3, 0.0, 0.49999997, 0.5, 1.5, 2.5, 254.5, 255.0, 255.4, 255.6,
            1e9,
        ];
        values.extend((0..100_000).map(|i| i as f32 * 0.002_71 - 10.0));
        for v in values {
            assert_eq!(
                super::round_to_u8(v),
                v.round().clamp(0.0, 255.0) as u8,
                "{v}"
            );
        }
        assert_eq!(super::round_to_u8(f32::NAN), 0);
    }
}
