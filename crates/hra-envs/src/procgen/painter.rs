//! The part of Qt 5.13's raster `QPainter` that procgen's drawing uses, without antialiasing (how
//! `Game::observe` renders): an RGB32 target, `fillRect`, scaled and rotated `drawImage` with
//! nearest-neighbour sampling, opacity, `save`/`restore`, `translate`/`rotate`, and aliased
//! ellipses and lines for the few overlays that draw them.
//!
//! Each operation follows the raster engine's own integer arithmetic:
//! - `fillRect(QRectF)`: the pixels `[round(left), round(right)) × [round(top), round(bottom))`
//!   (`toNormalizedFillRect`), source-over with the colour's alpha times the opacity;
//! - `drawImage` under a translation or scale: `qt_scale_image_32bit` (or, for a premultiplied
//!   image at full opacity, its SSE2 twin with a slightly different fixed-point set-up) — the
//!   target's edges rounded, and the source stepped in 16.16 fixed point from the first pixel
//!   centre;
//! - `drawImage` under a rotation: `qt_transform_image` — the mapped quadrilateral split into
//!   three trapezoids scanned row by row, the source coordinate stepped in 16.16 fixed point and
//!   clamped to the image near the edges;
//! - blending: `Blend_ARGB32_on_32_SourceOver` (premultiplied `src + dst × (255 − αs) / 255`
//!   with Qt's `BYTE_MUL` rounding), `Blend_ARGB32_on_32_SourceAlpha` when the opacity is below 1
//!   (the source first scaled by `⌊opacity × 256⌋ × 255 / 256`), and opaque RGB32 images copied.
//!
//! Coordinates are `qreal` (`f64`) as in Qt; the game computes them in `float` before.

use super::assets::Image;

/// A rectangle as Qt's `QRectF`: left, top, width, height (`y` grows downwards).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RectF {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width.
    pub w: f64,
    /// Height.
    pub h: f64,
}

impl RectF {
    /// The rectangle `(x, y, w, h)`.
    pub fn new(x: f64, y: f64, w: f64, h: f64) -> Self {
        Self { x, y, w, h }
    }

    /// The rectangle from `float` coordinates (as the C++ passes them to `QRectF`).
    pub fn from_f32(x: f32, y: f32, w: f32, h: f32) -> Self {
        Self::new(f64::from(x), f64::from(y), f64::from(w), f64::from(h))
    }

    /// Right edge.
    pub fn right(&self) -> f64 {
        self.x + self.w
    }

    /// Bottom edge.
    pub fn bottom(&self) -> f64 {
        self.y + self.h
    }

    /// Centre.
    pub fn center(&self) -> (f64, f64) {
        (self.x + self.w / 2.0, self.y + self.h / 2.0)
    }
}

/// Qt 5's `qRound(double)`.
#[inline]
pub fn q_round(d: f64) -> i32 {
    if d >= 0.0 {
        (d + 0.5) as i32
    } else {
        (d - f64::from((d - 1.0) as i32) + 0.5) as i32 + (d - 1.0) as i32
    }
}

#[inline]
fn q_floor(d: f64) -> i32 {
    d.floor() as i32
}

#[inline]
fn q_ceil(d: f64) -> i32 {
    d.ceil() as i32
}

/// Qt's `BYTE_MUL`: every channel of `x` times `a / 255`, rounded as Qt rounds.
#[inline]
pub fn byte_mul(x: u32, a: u32) -> u32 {
    let mut t = (x & 0x00ff_00ff).wrapping_mul(a);
    t = (t + ((t >> 8) & 0x00ff_00ff) + 0x0080_0080) >> 8;
    t &= 0x00ff_00ff;
    let mut y = ((x >> 8) & 0x00ff_00ff).wrapping_mul(a);
    y = y + ((y >> 8) & 0x00ff_00ff) + 0x0080_0080;
    y &= 0xff00_ff00;
    y | t
}

/// How a source pixel lands on the target (`Blend_*` of `qblendfunctions.cpp`).
#[derive(Debug, Clone, Copy)]
enum Blend {
    /// An opaque (RGB32) image at full opacity: copied.
    Copy,
    /// Premultiplied source over the target.
    SourceOver,
    /// Premultiplied source times `alpha / 255`, then over the target.
    SourceAlpha(u32),
    /// An opaque image at opacity `alpha / 255` (`Blend_RGB32_on_RGB32_ConstAlpha`).
    ConstAlpha(u32),
}

impl Blend {
    #[inline]
    fn write(self, dst: &mut u32, src: u32) {
        match self {
            Blend::Copy => *dst = src | 0xff00_0000,
            Blend::SourceOver => {
                let a = src >> 24;
                if a == 255 {
                    *dst = src;
                } else if a > 0 {
                    *dst = src.wrapping_add(byte_mul(*dst, 255 - a));
                }
            }
            Blend::SourceAlpha(m) => {
                let s = byte_mul(src, m);
                *dst = s.wrapping_add(byte_mul(*dst, (!s) >> 24));
            }
            Blend::ConstAlpha(m) => {
                let s = byte_mul(src | 0xff00_0000, m);
                *dst = s.wrapping_add(byte_mul(*dst, 255 - m));
            }
        }
    }
}

/// An affine map as `QTransform`: `x' = m11 x + m21 y + dx`, `y' = m12 x + m22 y + dy`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Transform {
    m11: f64,
    m12: f64,
    m21: f64,
    m22: f64,
    dx: f64,
    dy: f64,
}

impl Transform {
    const IDENTITY: Self = Self {
        m11: 1.0,
        m12: 0.0,
        m21: 0.0,
        m22: 1.0,
        dx: 0.0,
        dy: 0.0,
    };

    fn map(&self, x: f64, y: f64) -> (f64, f64) {
        (
            self.m11 * x + self.m21 * y + self.dx,
            self.m12 * x + self.m22 * y + self.dy,
        )
    }

    fn is_rotating(&self) -> bool {
        self.m12 != 0.0 || self.m21 != 0.0
    }
}

/// What `save` keeps.
#[derive(Debug, Clone, Copy)]
struct State {
    opacity: f64,
    transform: Transform,
}

/// A `QPainter` on a `Format_RGB32` image (`0xffRRGGBB` per pixel, row-major).
#[derive(Debug)]
pub struct Painter<'a> {
    buf: &'a mut [u32],
    width: usize,
    height: usize,
    state: State,
    saved: Vec<State>,
}

impl<'a> Painter<'a> {
    /// A painter on `buf`, `width × height` pixels.
    pub fn new(buf: &'a mut [u32], width: usize, height: usize) -> Self {
        assert_eq!(buf.len(), width * height, "painter buffer size");
        Self {
            buf,
            width,
            height,
            state: State {
                opacity: 1.0,
                transform: Transform::IDENTITY,
            },
            saved: Vec::new(),
        }
    }

    /// Width of the target in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height of the target in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// `QPainter::save`.
    pub fn save(&mut self) {
        self.saved.push(self.state);
    }

    /// `QPainter::restore`.
    pub fn restore(&mut self) {
        if let Some(s) = self.saved.pop() {
            self.state = s;
        }
    }

    /// `QPainter::setOpacity` (clamped to `0..=1`).
    pub fn set_opacity(&mut self, opacity: f64) {
        self.state.opacity = opacity.clamp(0.0, 1.0);
    }

    /// `QPainter::translate`.
    pub fn translate(&mut self, dx: f64, dy: f64) {
        let t = &mut self.state.transform;
        t.dx += dx * t.m11 + dy * t.m21;
        t.dy += dy * t.m22 + dx * t.m12;
    }

    /// `QPainter::rotate` by `degrees` (clockwise on screen), as `QTransform::rotate` computes it.
    pub fn rotate(&mut self, degrees: f64) {
        if degrees == 0.0 {
            return;
        }
        let (sina, cosa) = if degrees == 90.0 || degrees == -270.0 {
            (1.0, 0.0)
        } else if degrees == 270.0 || degrees == -90.0 {
            (-1.0, 0.0)
        } else if degrees == 180.0 {
            (0.0, -1.0)
        } else {
            let b = 0.017_453_292_519_943_295 * degrees;
            (b.sin(), b.cos())
        };
        let t = self.state.transform;
        let (m11, m12) = (cosa * t.m11 + sina * t.m21, cosa * t.m12 + sina * t.m22);
        let (m21, m22) = (-sina * t.m11 + cosa * t.m21, -sina * t.m12 + cosa * t.m22);
        self.state.transform = Transform {
            m11,
            m12,
            m21,
            m22,
            ..t
        };
    }

    /// The opacity as the raster engine keeps it (`opacityChanged`:
    /// `intOpacity = (int) (opacity × 256)`, truncated).
    fn int_opacity(&self) -> u32 {
        (self.state.opacity * 256.0) as u32
    }

    /// `fillRect(rect, QColor(r, g, b, a))` without antialiasing.
    pub fn fill_rect(&mut self, rect: RectF, rgb: [u8; 3], alpha: u8) {
        debug_assert!(
            !self.state.transform.is_rotating(),
            "rotated fills are not used by procgen"
        );
        let t = self.state.transform;
        let (x1, y1) = t.map(rect.x, rect.y);
        let (x2, y2) = t.map(rect.right(), rect.bottom());
        let (mut ax, mut bx) = (q_round(x1), q_round(x2));
        let (mut ay, mut by) = (q_round(y1), q_round(y2));
        if bx < ax {
            std::mem::swap(&mut ax, &mut bx);
        }
        if by < ay {
            std::mem::swap(&mut ay, &mut by);
        }
        let ax = ax.clamp(0, self.width as i32) as usize;
        let bx = bx.clamp(0, self.width as i32) as usize;
        let ay = ay.clamp(0, self.height as i32) as usize;
        let by = by.clamp(0, self.height as i32) as usize;
        if ax >= bx || ay >= by {
            return;
        }
        // combineAlpha256 then qPremultiply, as the solid filler's colour is set up
        let a = (u32::from(alpha) * self.int_opacity()) >> 8;
        let colour =
            super::assets::premultiply(u32::from(rgb[0]), u32::from(rgb[1]), u32::from(rgb[2]), a);
        for y in ay..by {
            let row = &mut self.buf[y * self.width + ax..y * self.width + bx];
            if a >= 255 {
                row.fill(colour | 0xff00_0000);
            } else if a > 0 {
                let ia = 255 - a;
                for d in row {
                    *d = colour.wrapping_add(byte_mul(*d, ia));
                }
            }
        }
    }

    fn blend_for(&self, img: &Image, opaque: bool) -> Option<Blend> {
        let op = self.int_opacity();
        if op == 0 {
            return None;
        }
        let _ = img;
        Some(match (opaque, op >= 256) {
            (true, true) => Blend::Copy,
            (false, true) => Blend::SourceOver,
            (true, false) => Blend::ConstAlpha((op * 255) >> 8),
            (false, false) => Blend::SourceAlpha((op * 255) >> 8),
        })
    }

    /// `drawImage(target, image)` of a `Format_ARGB32_Premultiplied` image (`opaque = false`) or
    /// a `Format_RGB32` one (`opaque = true`: backgrounds), the whole image as source.
    pub fn draw_image(&mut self, target: RectF, img: &Image, opaque: bool) {
        if target.w == 0.0 || target.h == 0.0 {
            return;
        }
        let Some(blend) = self.blend_for(img, opaque) else {
            return;
        };
        let t = self.state.transform;
        if t.is_rotating() {
            self.transform_image(target, img, &t, blend);
        } else {
            let (x1, y1) = t.map(target.x, target.y);
            let (x2, y2) = t.map(target.right(), target.bottom());
            self.scale_image(RectF::new(x1, y1, x2 - x1, y2 - y1), img, blend);
        }
    }

    /// Qt's scaled `drawImage` with the whole image as source. Two routines of the Qt that
    /// procgen 0.10.7 links do it, with different fixed-point set-ups:
    /// - a premultiplied image at full opacity (`Blend::SourceOver`) goes through the SSE2
    ///   `qt_scale_image_argb32_on_argb32_sse2`: steps `ix = 65536 / (target / source)` and a
    ///   first offset `ceil((tx1 + 0.5 - left) * ix) - 1`;
    /// - everything else (opaque backgrounds, any image at partial opacity) through the generic
    ///   `qt_scale_image_32bit`: steps `ix = 65536 * (source / target)` and a first offset
    ///   `ceil((tx1 + 0.5 - left) * sx * 65536) - 1`.
    fn scale_image(&mut self, tr: RectF, img: &Image, blend: Blend) {
        let (sw, sh) = (img.width as f64, img.height as f64);
        let sse2 = matches!(blend, Blend::SourceOver);
        // `sx`, `sy` as each routine defines them (the sign is what the code below tests)
        let (sx, sy, ix, iy) = if sse2 {
            let (sx, sy) = (tr.w / sw, tr.h / sh);
            (sx, sy, (65536.0 / sx) as i32, (65536.0 / sy) as i32)
        } else {
            let (sx, sy) = (sw / tr.w, sh / tr.h);
            (sx, sy, (65536.0 * sx) as i32, (65536.0 * sy) as i32)
        };
        // the first source offset along one axis, from the distance of the first pixel centre
        let first = |d: f64, inv: f64, step: i32, down: bool| -> i32 {
            let v = if sse2 {
                d * f64::from(step)
            } else {
                d * inv * 65536.0
            };
            if down { q_floor(v) + 1 } else { q_ceil(v) - 1 }
        };
        let (cx1, cx2, cy1, cy2) = (0, self.width as i32, 0, self.height as i32);
        let mut tx1 = q_round(tr.x);
        let mut tx2 = q_round(tr.right());
        let mut ty1 = q_round(tr.y);
        let mut ty2 = q_round(tr.bottom());
        if tx2 < tx1 {
            std::mem::swap(&mut tx1, &mut tx2);
        }
        if ty2 < ty1 {
            std::mem::swap(&mut ty1, &mut ty2);
        }
        tx1 = tx1.max(cx1);
        tx2 = tx2.min(cx2);
        if tx1 >= tx2 {
            return;
        }
        ty1 = ty1.max(cy1);
        ty2 = ty2.min(cy2);
        if ty1 >= ty2 {
            return;
        }
        let mut h = ty2 - ty1;
        let mut w = tx2 - tx1;
        let (mut basex, mut srcy): (u32, u32);
        if sx < 0.0 {
            let dstx = first(f64::from(tx1) + 0.5 - tr.right(), sx, ix, true);
            basex = ((sw * 65536.0) as u32).wrapping_add(dstx as u32);
        } else {
            basex = first(f64::from(tx1) + 0.5 - tr.x, sx, ix, false) as u32;
        }
        if sy < 0.0 {
            let dsty = first(f64::from(ty1) + 0.5 - tr.bottom(), sy, iy, true);
            srcy = ((sh * 65536.0) as u32).wrapping_add(dsty as u32);
        } else {
            srcy = first(f64::from(ty1) + 0.5 - tr.y, sy, iy, false) as u32;
        }
        let srch = img.height as i32;
        let srcw = img.width as i32;
        // the bounds checks of the C++ (rounding can make w or h one too large)
        if (srcy >> 16) as i32 >= srch && iy < 0 {
            srcy = srcy.wrapping_add(iy as u32);
            h -= 1;
        }
        if (basex >> 16) as i32 >= srcw && ix < 0 {
            basex = basex.wrapping_add(ix as u32);
            w -= 1;
        }
        let yend = (srcy.wrapping_add((iy.wrapping_mul(h - 1)) as u32) as i32) >> 16;
        if yend < 0 || yend >= srch {
            h -= 1;
        }
        let xend = (basex.wrapping_add((ix.wrapping_mul(w - 1)) as u32) as i32) >> 16;
        if xend < 0 || xend >= srcw {
            w -= 1;
        }
        if w <= 0 || h <= 0 {
            return;
        }
        let stride = self.width;
        let mut row0 = ty1 as usize * stride + tx1 as usize;
        for _ in 0..h {
            let sy_i = (srcy >> 16) as usize;
            let src = &img.pixels[sy_i * img.width..(sy_i + 1) * img.width];
            let dst = &mut self.buf[row0..row0 + w as usize];
            let mut srcx = basex;
            for d in dst {
                blend.write(d, src[(srcx >> 16) as usize]);
                srcx = srcx.wrapping_add(ix as u32);
            }
            row0 += stride;
            srcy = srcy.wrapping_add(iy as u32);
        }
    }

    /// `qt_transform_image` with the whole image as source.
    fn transform_image(&mut self, target: RectF, img: &Image, t: &Transform, blend: Blend) {
        #[derive(Clone, Copy)]
        struct V {
            x: f64,
            y: f64,
            u: f64,
            v: f64,
        }
        let (sw, sh) = (img.width as f64, img.height as f64);
        let corner = |x: f64, y: f64, u: f64, v: f64| {
            let (mx, my) = t.map(x, y);
            V { x: mx, y: my, u, v }
        };
        // TopLeft, TopRight, BottomRight, BottomLeft
        let mut v = [
            corner(target.x, target.y, 0.0, 0.0),
            corner(target.right(), target.y, sw, 0.0),
            corner(target.right(), target.bottom(), sw, sh),
            corner(target.x, target.bottom(), 0.0, sh),
        ];
        let mut topmost = 0;
        for i in 1..4 {
            if v[i].y < v[topmost].y {
                topmost = i;
            }
        }
        match topmost {
            1 => v.rotate_left(1),
            2 => {
                v.swap(0, 2);
                v.swap(1, 3);
            }
            3 => v.rotate_right(1),
            _ => {}
        }
        let (dx1, dy1) = (v[1].x - v[0].x, v[1].y - v[0].y);
        let (dx2, dy2) = (v[3].x - v[0].x, v[3].y - v[0].y);
        if dx1 * dy2 - dx2 * dy1 > 0.0 {
            v.swap(1, 3);
        }
        let u = V {
            x: v[1].x - v[0].x,
            y: v[1].y - v[0].y,
            u: v[1].u - v[0].u,
            v: v[1].v - v[0].v,
        };
        let w = V {
            x: v[2].x - v[0].x,
            y: v[2].y - v[0].y,
            u: v[2].u - v[0].u,
            v: v[2].v - v[0].v,
        };
        let det = u.x * w.y - u.y * w.x;
        if det == 0.0 {
            return;
        }
        let inv = 1.0 / det;
        let m11 = (u.u * w.y - u.y * w.u) * inv;
        let m12 = (u.x * w.u - u.u * w.x) * inv;
        let m21 = (u.v * w.y - u.y * w.v) * inv;
        let m22 = (u.x * w.v - u.v * w.x) * inv;
        let mdx = v[0].u - m11 * v[0].x - m12 * v[0].y;
        let mdy = v[0].v - m21 * v[0].x - m22 * v[0].y;
        let g = Gradients {
            dudx: (m11 * 65536.0) as i64,
            dvdx: (m21 * 65536.0) as i64,
            dudy: (m12 * 65536.0) as i64,
            dvdy: (m22 * 65536.0) as i64,
            u0: i64::from(q_ceil((0.5 * m11 + 0.5 * m12 + mdx) * 65536.0) - 1),
            v0: i64::from(q_ceil((0.5 * m21 + 0.5 * m22 + mdy) * 65536.0) - 1),
        };
        let p = |a: V| (a.x, a.y);
        if v[1].y < v[3].y {
            self.rasterize(
                img,
                p(v[0]),
                p(v[1]),
                p(v[0]),
                p(v[3]),
                v[0].y,
                v[1].y,
                &g,
                blend,
            );
            self.rasterize(
                img,
                p(v[1]),
                p(v[2]),
                p(v[0]),
                p(v[3]),
                v[1].y,
                v[3].y,
                &g,
                blend,
            );
            self.rasterize(
                img,
                p(v[1]),
                p(v[2]),
                p(v[3]),
                p(v[2]),
                v[3].y,
                v[2].y,
                &g,
                blend,
            );
        } else {
            self.rasterize(
                img,
                p(v[0]),
                p(v[1]),
                p(v[0]),
                p(v[3]),
                v[0].y,
                v[3].y,
                &g,
                blend,
            );
            self.rasterize(
                img,
                p(v[0]),
                p(v[1]),
                p(v[3]),
                p(v[2]),
                v[3].y,
                v[1].y,
                &g,
                blend,
            );
            self.rasterize(
                img,
                p(v[1]),
                p(v[2]),
                p(v[3]),
                p(v[2]),
                v[1].y,
                v[2].y,
                &g,
                blend,
            );
        }
    }

    /// `qt_transform_image_rasterize`: one trapezoid between the left edge `tl → bl` and the
    /// right edge `tr → br`, rows `round(top_y)..round(bottom_y)`.
    #[allow(clippy::too_many_arguments)]
    fn rasterize(
        &mut self,
        img: &Image,
        tl: (f64, f64),
        bl: (f64, f64),
        tr: (f64, f64),
        br: (f64, f64),
        top_y: f64,
        bottom_y: f64,
        g: &Gradients,
        blend: Blend,
    ) {
        let from_y = i64::from(q_round(top_y)).max(0);
        let to_y = i64::from(q_round(bottom_y)).min(self.height as i64);
        if from_y >= to_y {
            return;
        }
        let left_slope = (bl.0 - tl.0) / (bl.1 - tl.1);
        let right_slope = (br.0 - tr.0) / (br.1 - tr.1);
        let dx_l = (left_slope * 65536.0) as i64;
        let dx_r = (right_slope * 65536.0) as i64;
        let mut x_l = ((tl.0 + (0.5 + from_y as f64 - tl.1) * left_slope + 0.5) * 65536.0) as i64;
        let mut x_r = ((tr.0 + (0.5 + from_y as f64 - tr.1) * right_slope + 0.5) * 65536.0) as i64;
        let (sw, sh) = (img.width as i64, img.height as i64);
        let inside = |u: i64, v: i64| {
            let (uu, vv) = (u >> 16, v >> 16);
            uu >= 0 && uu < sw && vv >= 0 && vv < sh
        };
        let clip_w = self.width as i64;
        for y in from_y..to_y {
            let from_x = (x_l >> 16).max(0);
            let to_x = (x_r >> 16).min(clip_w);
            if from_x < to_x {
                // the first and last pixels whose source lies inside the image
                let mut x1 = from_x;
                let mut u = x1 * g.dudx + y * g.dudy + g.u0;
                let mut v = x1 * g.dvdx + y * g.dvdy + g.v0;
                while x1 < to_x && !inside(u, v) {
                    u += g.dudx;
                    v += g.dvdx;
                    x1 += 1;
                }
                let mut x2 = to_x;
                u = (x2 - 1) * g.dudx + y * g.dudy + g.u0;
                v = (x2 - 1) * g.dvdx + y * g.dvdy + g.v0;
                while x2 > x1 && !inside(u, v) {
                    u -= g.dudx;
                    v -= g.dvdx;
                    x2 -= 1;
                }
                u = from_x * g.dudx + y * g.dudy + g.u0;
                v = from_x * g.dvdx + y * g.dvdy + g.v0;
                let row = y as usize * self.width;
                for x in from_x..to_x {
                    let (uu, vv) = if x < x1 || x >= x2 {
                        ((u >> 16).clamp(0, sw - 1), (v >> 16).clamp(0, sh - 1))
                    } else {
                        (u >> 16, v >> 16)
                    };
                    let src = img.pixels[vv as usize * img.width + uu as usize];
                    blend.write(&mut self.buf[row + x as usize], src);
                    u += g.dudx;
                    v += g.dvdx;
                }
            }
            x_l += dx_l;
            x_r += dx_r;
        }
    }

    /// An aliased filled ellipse in `rect` (`drawEllipse` with a solid brush and a pen of the same
    /// colour, `pen_width` pixels wide): the pixels whose centres lie inside the ellipse grown by
    /// half the pen. Qt strokes a polygonal outline; this matches it to within a pixel at the rim.
    pub fn fill_ellipse(&mut self, rect: RectF, rgb: [u8; 3], pen_width: f64) {
        let t = self.state.transform;
        let (cx, cy) = t.map(rect.center().0, rect.center().1);
        let rx = rect.w.abs() / 2.0 + pen_width / 2.0;
        let ry = rect.h.abs() / 2.0 + pen_width / 2.0;
        if rx <= 0.0 || ry <= 0.0 {
            return;
        }
        let colour = 0xff00_0000 | u32::from_be_bytes([0, rgb[0], rgb[1], rgb[2]]);
        let y0 = ((cy - ry).floor().max(0.0)) as usize;
        let y1 = ((cy + ry).ceil().min(self.height as f64)) as usize;
        let x0 = ((cx - rx).floor().max(0.0)) as usize;
        let x1 = ((cx + rx).ceil().min(self.width as f64)) as usize;
        for y in y0..y1 {
            let dy = (y as f64 + 0.5 - cy) / ry;
            for x in x0..x1 {
                let dx = (x as f64 + 0.5 - cx) / rx;
                if dx * dx + dy * dy <= 1.0 {
                    self.buf[y * self.width + x] = colour;
                }
            }
        }
    }

    /// An aliased line from `(x1, y1)` to `(x2, y2)`, `width` pixels wide with square caps (Qt's
    /// default pen): the pixels whose centres lie in the stroked rectangle.
    pub fn draw_line(&mut self, from: (f64, f64), to: (f64, f64), rgb: [u8; 3], width: f64) {
        let t = self.state.transform;
        let (ax, ay) = t.map(from.0, from.1);
        let (bx, by) = t.map(to.0, to.1);
        let (dx, dy) = (bx - ax, by - ay);
        let len = (dx * dx + dy * dy).sqrt();
        let half = width.max(1.0) / 2.0;
        let colour = 0xff00_0000 | u32::from_be_bytes([0, rgb[0], rgb[1], rgb[2]]);
        let (ux, uy) = if len > 0.0 {
            (dx / len, dy / len)
        } else {
            (1.0, 0.0)
        };
        let lo_x = (ax.min(bx) - half - 1.0).floor().max(0.0) as usize;
        let hi_x = (ax.max(bx) + half + 1.0).ceil().min(self.width as f64) as usize;
        let lo_y = (ay.min(by) - half - 1.0).floor().max(0.0) as usize;
        let hi_y = (ay.max(by) + half + 1.0).ceil().min(self.height as f64) as usize;
        for y in lo_y..hi_y {
            for x in lo_x..hi_x {
                let (px, py) = (x as f64 + 0.5 - ax, y as f64 + 0.5 - ay);
                let along = px * ux + py * uy;
                let across = -px * uy + py * ux;
                if along >= -half && along <= len + half && across.abs() <= half {
                    self.buf[y * self.width + x] = colour;
                }
            }
        }
    }
}

/// The 16.16 source-coordinate steps of `qt_transform_image`.
struct Gradients {
    dudx: i64,
    dvdx: i64,
    dudy: i64,
    dvdy: i64,
    u0: i64,
    v0: i64,
}

/// The RGB bytes of an RGB32 buffer (`bgr32_to_rgb888` of `game.cpp`, which reads Qt's
/// little-endian `0xffRRGGBB` words).
pub fn rgb32_to_rgb888(src: &[u32], dst: &mut [u8]) {
    for (d, &s) in dst.chunks_exact_mut(3).zip(src) {
        d[0] = (s >> 16) as u8;
        d[1] = (s >> 8) as u8;
        d[2] = s as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solid(w: usize, h: usize, c: u32) -> Image {
        Image {
            width: w,
            height: h,
            pixels: vec![c; w * h],
        }
    }

    #[test]
    fn q_round_rounds_halves_up() {
        assert_eq!(q_round(0.5), 1);
        assert_eq!(q_round(1.49), 1);
        assert_eq!(q_round(-0.5), 0);
        assert_eq!(q_round(-0.51), -1);
        assert_eq!(q_round(-1.5), -1);
    }

    #[test]
    fn fill_rect_covers_rounded_edges() {
        let mut buf = vec![0xff00_0000; 16];
        let mut p = Painter::new(&mut buf, 4, 4);
        p.fill_rect(RectF::new(0.6, 0.4, 1.8, 1.2), [255, 0, 0], 255);
        // x: round(0.6)=1 .. round(2.4)=2; y: round(0.4)=0 .. round(1.6)=2
        let red: Vec<usize> = (0..16).filter(|&i| buf[i] == 0xffff_0000).collect();
        assert_eq!(red, vec![1, 5]);
    }

    #[test]
    fn scaled_image_samples_nearest_pixel_centres() {
        // a 2x1 image (left red, right blue) stretched over 4 pixels
        let img = Image {
            width: 2,
            height: 1,
            pixels: vec![0xffff_0000, 0xff00_00ff],
        };
        let mut buf = vec![0xff00_0000; 4];
        let mut p = Painter::new(&mut buf, 4, 1);
        p.draw_image(RectF::new(0.0, 0.0, 4.0, 1.0), &img, false);
        assert_eq!(
            buf,
            vec![0xffff_0000, 0xffff_0000, 0xff00_00ff, 0xff00_00ff]
        );
    }

    #[test]
    fn half_opacity_blends_halfway() {
        let img = solid(1, 1, 0xffff_ffff);
        let mut buf = vec![0xff00_0000; 1];
        let mut p = Painter::new(&mut buf, 1, 1);
        p.set_opacity(0.5);
        p.draw_image(RectF::new(0.0, 0.0, 1.0, 1.0), &img, false);
        let r = (buf[0] >> 16) & 0xff;
        assert!((126..=128).contains(&r), "{r}");
    }

    #[test]
    fn a_quarter_turn_maps_rows_to_columns() {
        // 2x2 image: top row red, bottom row blue; rotated 90° clockwise about the centre the
        // top row lands on the right column.
        let img = Image {
            width: 2,
            height: 2,
            pixels: vec![0xffff_0000, 0xffff_0000, 0xff00_00ff, 0xff00_00ff],
        };
        let mut buf = vec![0xff00_0000; 4];
        let mut p = Painter::new(&mut buf, 2, 2);
        p.translate(1.0, 1.0);
        p.rotate(90.0);
        p.draw_image(RectF::new(-1.0, -1.0, 2.0, 2.0), &img, false);
        assert_eq!(
            buf,
            vec![0xff00_00ff, 0xffff_0000, 0xff00_00ff, 0xffff_0000]
        );
    }
}
