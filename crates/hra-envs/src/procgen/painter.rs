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

    /// The target's pixels.
    pub fn buffer_mut(&mut self) -> &mut [u32] {
        self.buf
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

    /// The opacity as the raster engine keeps it (`intOpacity = int(opacity × 256)`).
    fn int_opacity(&self) -> u32 {
        // `QRasterPaintEngine::opacityChanged`: `intOpacity = (int) (opacity * 256)`, truncated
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

    fn blend_for(&self, opaque: bool) -> Option<Blend> {
        let op = self.int_opacity();
        if op == 0 {
            return None;
        }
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
        let Some(blend) = self.blend_for(opaque) else {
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
        let rows = ScaledRows {
            first: ty1 as usize * self.width + tx1 as usize,
            w: w as usize,
            h: h as usize,
            basex,
            srcy,
            ix: ix as u32,
            iy: iy as u32,
        };
        // one loop per blend, so the per-pixel work has no branch on the blend
        match blend {
            Blend::Copy => rows.run(self, img, |d, s| *d = s | 0xff00_0000),
            Blend::SourceOver => rows.run(self, img, |d, s| Blend::SourceOver.write(d, s)),
            b => rows.run(self, img, |d, s| b.write(d, s)),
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

    /// The premultiplied `0xAARRGGBB` of a solid brush or pen colour at the painter's opacity
    /// (`qPremultiply(combineAlpha256(colour, intOpacity))`).
    fn solid_colour(&self, rgba: [u8; 4]) -> u32 {
        let a = (u32::from(rgba[3]) * self.int_opacity()) >> 8;
        super::assets::premultiply(
            u32::from(rgba[0]),
            u32::from(rgba[1]),
            u32::from(rgba[2]),
            a,
        )
    }

    /// One span of a solid colour (`blendColor` on RGB32 at full coverage): copied when opaque,
    /// else source-over.
    fn blend_span(&mut self, x: i32, len: i32, y: i32, colour: u32) {
        if len <= 0 {
            return;
        }
        let row = y as usize * self.width;
        let a = colour >> 24;
        for d in &mut self.buf[row + x as usize..row + (x + len) as usize] {
            if a == 255 {
                *d = colour;
            } else if a > 0 {
                *d = colour.wrapping_add(byte_mul(*d, 255 - a));
            }
        }
    }

    /// `drawEllipse(rect)` without antialiasing, as `QRasterPaintEngine::drawEllipse` does it:
    /// with a solid brush `brush` (RGBA) or none, and a solid pen `pen` (RGB, integer width as
    /// `set_pen_brush_color` passes it) or `Qt::NoPen`.
    ///
    /// - A rectangle on whole pixels with a pen at most one pixel wide (or none) is drawn by
    ///   `drawEllipse_midpoint_i`;
    /// - otherwise (`QPaintEngineEx::drawEllipse`) the four Béziers of `qt_curves_for_arc` are
    ///   filled by the aliased scan converter (`QOutlineMapper` flattening, `QRasterizer`) and
    ///   stroked by `QCosmeticStroker::drawPath`. A pen wider than one pixel (never at procgen's
    ///   64-pixel size) is approximated by [`Painter::fill_ellipse`].
    pub fn draw_ellipse(
        &mut self,
        rect: RectF,
        brush: Option<[u8; 4]>,
        pen: Option<([u8; 3], i32)>,
    ) {
        debug_assert!(
            !self.state.transform.is_rotating(),
            "rotated ellipses are not used by procgen"
        );
        // QPainter::drawEllipse draws `r.normalized()`
        let mut rect = rect;
        if rect.w < 0.0 {
            rect = RectF::new(rect.x + rect.w, rect.y, -rect.w, rect.h);
        }
        if rect.h < 0.0 {
            rect = RectF::new(rect.x, rect.y + rect.h, rect.w, -rect.h);
        }
        // a solid pen of width <= 1 under no scaling is a "fast pen" (the cosmetic stroker)
        let fast_pen = pen.is_none_or(|(_, w)| w <= 1);
        if !fast_pen {
            if let Some(b) = brush {
                let pw = f64::from(pen.map_or(0, |p| p.1));
                self.fill_ellipse(rect, [b[0], b[1], b[2]], pw);
            }
            return;
        }
        let brush_colour = brush.map(|b| self.solid_colour(b));
        let pen_colour = pen.map(|(c, _)| self.solid_colour([c[0], c[1], c[2], 255]));
        let t = self.state.transform;
        if rect.w.max(rect.h) < 32767.0 && rect.w > 0.0 && rect.h > 0.0 {
            let (x1, y1) = t.map(rect.x, rect.y);
            let (x2, y2) = t.map(rect.right(), rect.bottom());
            let r = RectF::new(x1.min(x2), y1.min(y2), (x2 - x1).abs(), (y2 - y1).abs());
            // `QRect(int(r.x()), int(r.y()), int_dim(r.x(), r.width()), int_dim(r.y(), r.height()))`
            let bx = r.x as i32;
            let by = r.y as i32;
            let bw = (r.x + r.w) as i32 - r.x as i32;
            let bh = (r.y + r.h) as i32 - r.y as i32;
            let same = q_fuzzy_compare(f64::from(bx), r.x)
                && q_fuzzy_compare(f64::from(by), r.y)
                && q_fuzzy_compare(f64::from(bw), r.w)
                && q_fuzzy_compare(f64::from(bh), r.h);
            if same {
                self.ellipse_midpoint((bx, by, bw, bh), pen_colour, brush_colour);
                return;
            }
        }
        // QPaintEngineEx::drawEllipse: qt_curves_for_arc(rect, 0, -360)
        let (x, y, w, h) = (rect.x, rect.y, rect.w, rect.h);
        if w == 0.0 && h == 0.0 {
            return;
        }
        let w2 = w / 2.0;
        let w2k = w2 * QT_PATH_KAPPA;
        let h2 = h / 2.0;
        let h2k = h2 * QT_PATH_KAPPA;
        let pts = [
            (x + w, y + h2),
            (x + w, y + h2 + h2k),
            (x + w2 + w2k, y + h),
            (x + w2, y + h),
            (x + w2 - w2k, y + h),
            (x, y + h2 + h2k),
            (x, y + h2),
            (x, y + h2 - h2k),
            (x + w2 - w2k, y),
            (x + w2, y),
            (x + w2 + w2k, y),
            (x + w, y + h2 - h2k),
            (x + w, y + h2),
        ];
        if let Some(c) = brush_colour {
            self.fill_bezier_path(&pts, c);
        }
        if let Some(c) = pen_colour {
            let dev: Vec<(f64, f64)> = pts.iter().map(|&(px, py)| t.map(px, py)).collect();
            let mut s = CosmeticStroker::new(self.width, self.height, c);
            s.draw_closed_cubics(self, &dev);
        }
    }

    /// `drawLine(x1, y1, x2, y2)` with a solid pen of integer width `width` and square caps
    /// (`QRasterPaintEngine::drawLines`): a pen at most one pixel wide goes through
    /// `QCosmeticStroker::drawLine`; a wider one (never at procgen's 64-pixel size) is
    /// approximated by [`Painter::draw_line`].
    pub fn draw_line_pen(&mut self, from: (f64, f64), to: (f64, f64), rgb: [u8; 3], width: i32) {
        if width > 1 {
            self.draw_line(from, to, rgb, f64::from(width));
            return;
        }
        let colour = self.solid_colour([rgb[0], rgb[1], rgb[2], 255]);
        let t = self.state.transform;
        let mut s = CosmeticStroker::new(self.width, self.height, colour);
        if from == to {
            // drawPoints: the pixel at the rounded point
            let (px, py) = t.map(from.0, from.1);
            s.draw_pixel(self, q_round(px), q_round(py));
            return;
        }
        let (ax, ay) = t.map(from.0, from.1);
        let (bx, by) = t.map(to.0, to.1);
        s.last_pixel = (-1, -1);
        s.stroke(self, ax, ay, bx, by, CAP_BEGIN | CAP_END);
    }

    /// The fill of a closed path of cubic Béziers (`pts[0]` then three points per curve) by the
    /// aliased raster engine: `QOutlineMapper::convertPath` (each curve flattened by
    /// `QBezier::addToPolygon` at threshold 0.25, points mapped and rounded to 26.6 fixed point)
    /// and `QRasterizer::rasterize` (odd-even fill of pixel centres).
    fn fill_bezier_path(&mut self, pts: &[(f64, f64)], colour: u32) {
        let t = self.state.transform;
        let mut poly = vec![pts[0]];
        for c in pts[1..].chunks_exact(3) {
            let last = *poly.last().expect("path has a start");
            add_bezier_to_polygon(&mut poly, [last, c[0], c[1], c[2]], 0.25);
        }
        // closeSubpath
        if poly.last() != poly.first() {
            poly.push(poly[0]);
        }
        let fixed: Vec<(i64, i64)> = poly
            .iter()
            .map(|&(x, y)| {
                let (dx, dy) = t.map(x, y);
                (i64::from(q_round(dx * 64.0)), i64::from(q_round(dy * 64.0)))
            })
            .collect();
        self.rasterize_aliased(&fixed, false, colour);
    }

    /// `QRasterizer::rasterize` of one closed contour of 26.6 points without antialiasing
    /// (`QScanConverter`): rows whose centre lies within the outline, each span from the
    /// rounded crossing of one edge to the next where the winding (odd-even or non-zero) says
    /// inside.
    fn rasterize_aliased(&mut self, points: &[(i64, i64)], winding_fill: bool, colour: u32) {
        if points.len() < 3 {
            return;
        }
        let min_y = points.iter().map(|p| p.1).min().expect("points");
        let max_y = points.iter().map(|p| p.1).max().expect("points");
        let top = ((min_y + 32) >> 6).max(0) as i32;
        let bottom = ((max_y - 32) >> 6).min(self.height as i64 - 1) as i32;
        if top > bottom {
            return;
        }
        let mut sc = ScanConverter {
            top,
            bottom,
            left_fp: 0,
            right_fp: (self.width as i64) << 16,
            lines: Vec::new(),
        };
        for pair in points.windows(2) {
            sc.merge_line(pair[0], pair[1]);
        }
        let mask = if winding_fill { !0 } else { 1 };
        let mut lines = sc.lines;
        lines.sort_by_key(|l| l.top);
        let mut active: Vec<ScanLine> = Vec::new();
        let mut next = 0;
        let first_top = lines.first().map_or(bottom + 1, |l| l.top);
        let mut crossings: Vec<(i32, i32)> = Vec::new();
        for y in first_top..=bottom {
            while next < lines.len() && lines[next].top == y {
                active.push(lines[next]);
                next += 1;
            }
            crossings.clear();
            crossings.extend(active.iter().map(|l| ((l.x >> 16) as i32, l.winding)));
            crossings.sort_by_key(|c| c.0);
            let (mut x, mut winding) = (0, 0);
            for &(cx, cw) in &crossings {
                if winding & mask != 0 {
                    self.blend_span(x, cx - x, y, colour);
                }
                x = cx;
                winding += cw;
            }
            active.retain_mut(|l| {
                if l.bottom == y {
                    false
                } else {
                    l.x += l.delta;
                    true
                }
            });
        }
    }

    /// `drawEllipse_midpoint_i`: the integer midpoint ellipse in `(x, y, w, h)`, its outline in
    /// `pen` and its inside in `brush` (spans clipped to the picture).
    fn ellipse_midpoint(
        &mut self,
        rect: (i32, i32, i32, i32),
        pen: Option<u32>,
        brush: Option<u32>,
    ) {
        let a = f64::from(rect.2) / 2.0;
        let b = f64::from(rect.3) / 2.0;
        let mut d = b * b - (a * a * b) + 0.25 * a * a;
        let mut x = 0;
        let mut y = (rect.3 + 1) / 2;
        let mut startx = x;
        while a * a * f64::from(2 * y - 1) > 2.0 * b * b * f64::from(x + 1) {
            if d < 0.0 {
                d += b * b * f64::from(2 * x + 3);
                x += 1;
            } else {
                d += b * b * f64::from(2 * x + 3) + a * a * f64::from(-2 * y + 2);
                self.ellipse_points(startx, y, x - startx + 1, rect, pen, brush);
                x += 1;
                startx = x;
                y -= 1;
            }
        }
        self.ellipse_points(startx, y, x - startx + 1, rect, pen, brush);
        d = b * b * (f64::from(x) + 0.5) * (f64::from(x) + 0.5)
            + a * a * (f64::from((y - 1) * (y - 1)) - b * b);
        let miny = rect.3 & 1;
        while y > miny {
            if d < 0.0 {
                d += b * b * f64::from(2 * x + 2) + a * a * f64::from(-2 * y + 3);
                x += 1;
            } else {
                d += a * a * f64::from(-2 * y + 3);
            }
            y -= 1;
            self.ellipse_points(x, y, 1, rect, pen, brush);
        }
    }

    /// `drawEllipsePoints`: the four outline spans of one step of the midpoint ellipse (`x`, `y`
    /// relative to the middle of `rect`) and the two fill spans between them.
    fn ellipse_points(
        &mut self,
        x: i32,
        y: i32,
        length: i32,
        rect: (i32, i32, i32, i32),
        pen: Option<u32>,
        brush: Option<u32>,
    ) {
        if length == 0 {
            return;
        }
        let (rx, ry, rw, rh) = rect;
        let midx = rx + (rw + 1) / 2;
        let midy = ry + (rh + 1) / 2;
        let x = x + midx;
        let y = midy - y;
        // (x, len, y): top left, top right, bottom left, bottom right
        let o0x = midx + (midx - x) - (length - 1) - (rw & 1);
        let o0len = length.min(x - o0x);
        let o2y = midy + (midy - y) - (rh & 1);
        let outline = [
            (o0x, o0len, y),
            (x, length, y),
            (o0x, o0len, o2y),
            (x, length, o2y),
        ];
        if let Some(c) = brush
            && outline[0].0 + outline[0].1 < outline[1].0
        {
            let f0x = outline[0].0 + outline[0].1 - 1;
            let f1x = outline[2].0 + outline[2].1 - 1;
            let fill = [
                (f0x, (outline[1].0 - f0x).max(0), outline[1].2),
                (f1x, (outline[3].0 - f1x).max(0), outline[3].2),
            ];
            let n = if fill[0].2 >= fill[1].2 { 1 } else { 2 };
            for (sx, len, sy) in self.intersect_spans(&fill[..n]) {
                self.blend_span(sx, len, sy, c);
            }
        }
        if let Some(c) = pen {
            let n = if outline[1].2 >= outline[2].2 { 2 } else { 4 };
            for (sx, len, sy) in self.intersect_spans(&outline[..n]) {
                self.blend_span(sx, len, sy, c);
            }
        }
    }

    /// `qt_intersect_spans` with the picture as clip: spans `(x, len, y)` (ordered by `y`) cut
    /// to it.
    fn intersect_spans(&self, spans: &[(i32, i32, i32)]) -> Vec<(i32, i32, i32)> {
        let (maxx, maxy) = (self.width as i32 - 1, self.height as i32 - 1);
        let mut out = Vec::new();
        for &(x, len, y) in spans {
            if y > maxy {
                break;
            }
            if y < 0 || x > maxx || x + len <= 0 {
                continue;
            }
            let (nx, nlen) = if x < 0 {
                (0, (len + x).min(maxx + 1))
            } else {
                (x, len.min(maxx - x + 1))
            };
            if nlen > 0 {
                out.push((nx, nlen, y));
            }
        }
        out
    }
}

/// `QT_PATH_KAPPA`: the control-point distance of a quarter ellipse, per radius.
const QT_PATH_KAPPA: f64 = 0.5522847498;

/// Qt's `qFuzzyCompare(double, double)`.
fn q_fuzzy_compare(p1: f64, p2: f64) -> bool {
    (p1 - p2).abs() * 1_000_000_000_000.0 <= p1.abs().min(p2.abs())
}

/// A cubic Bézier: start, two control points, end.
type Cubic = [(f64, f64); 4];

/// `QBezier::addToPolygon`: the cubic `b` flattened by recursive halving until it is within
/// `threshold` of its chord (at most 9 levels); the end points of the pieces are appended.
fn add_bezier_to_polygon(poly: &mut Vec<(f64, f64)>, b: Cubic, threshold: f64) {
    let mut stack = vec![(b, 9)];
    while let Some(&(b, level)) = stack.last() {
        let [(x1, y1), (x2, y2), (x3, y3), (x4, y4)] = b;
        let y4y1 = y4 - y1;
        let x4x1 = x4 - x1;
        let mut l = x4x1.abs() + y4y1.abs();
        let d = if l > 1.0 {
            (x4x1 * (y1 - y2) - y4y1 * (x1 - x2)).abs()
                + (x4x1 * (y1 - y3) - y4y1 * (x1 - x3)).abs()
        } else {
            l = 1.0;
            (x1 - x2).abs() + (y1 - y2).abs() + (x1 - x3).abs() + (y1 - y3).abs()
        };
        stack.pop();
        if d < threshold * l || level == 0 {
            poly.push((x4, y4));
        } else {
            let (first, second) = split_bezier(b);
            // the first half is handled first
            stack.push((second, level - 1));
            stack.push((first, level - 1));
        }
    }
}

/// `QBezier::split`: the halves of a cubic at `t = 0.5`.
fn split_bezier(b: Cubic) -> (Cubic, Cubic) {
    let mid = |p: (f64, f64), q: (f64, f64)| ((p.0 + q.0) * 0.5, (p.1 + q.1) * 0.5);
    let m12 = mid(b[0], b[1]);
    let m23 = mid(b[1], b[2]);
    let m34 = mid(b[2], b[3]);
    let m123 = mid(m12, m23);
    let m234 = mid(m23, m34);
    let m = mid(m123, m234);
    ([b[0], m12, m123, m], [m, m234, m34, b[3]])
}

/// An edge of `QScanConverter`: its crossing of the first row's centre (16.16, plus half a
/// pixel), the step per row, its rows and winding.
#[derive(Debug, Clone, Copy)]
struct ScanLine {
    x: i64,
    delta: i64,
    top: i32,
    bottom: i32,
    winding: i32,
}

/// The edge list of `QScanConverter` (aliased, no legacy rounding).
struct ScanConverter {
    top: i32,
    bottom: i32,
    left_fp: i64,
    right_fp: i64,
    lines: Vec<ScanLine>,
}

impl ScanConverter {
    /// `QScanConverter::mergeLine` of the 26.6 edge `a → b`.
    fn merge_line(&mut self, a: (i64, i64), b: (i64, i64)) {
        let (mut a, mut b) = (a, b);
        let mut winding = 1;
        if a.1 > b.1 {
            std::mem::swap(&mut a, &mut b);
            winding = -1;
        }
        let mut i_top = self.top.max(((a.1 + 32) >> 6) as i32);
        let mut i_bottom = self.bottom.min(((b.1 - 32) >> 6) as i32);
        if i_top > i_bottom {
            return;
        }
        let a_fp = 32768 + (a.0 << 10);
        if b.0 == a.0 {
            self.lines.push(ScanLine {
                x: a_fp.clamp(self.left_fp, self.right_fp),
                delta: 0,
                top: i_top,
                bottom: i_bottom,
                winding,
            });
            return;
        }
        let slope = (b.0 - a.0) as f64 / (b.1 - a.1) as f64;
        let slope_fp = (slope * 65536.0) as i64;
        let mut x_fp = a_fp + ((slope_fp * ((i64::from(i_top) << 16) + 32768 - (a.1 << 10))) >> 16);
        for edge in [self.left_fp, self.right_fp] {
            if self.clip(
                &mut x_fp,
                &mut i_top,
                &mut i_bottom,
                slope_fp,
                edge,
                winding,
            ) {
                return;
            }
        }
        self.lines.push(ScanLine {
            x: x_fp,
            delta: slope_fp,
            top: i_top,
            bottom: i_bottom,
            winding,
        });
    }

    /// `QScanConverter::clip`: the part of an edge beyond the left or right side of the clip
    /// replaced by a vertical edge on that side; `true` when nothing of the edge is left.
    fn clip(
        &mut self,
        x_fp: &mut i64,
        i_top: &mut i32,
        i_bottom: &mut i32,
        slope_fp: i64,
        edge_fp: i64,
        winding: i32,
    ) -> bool {
        let right = edge_fp == self.right_fp;
        let vertical = |top: i32, bottom: i32| ScanLine {
            x: edge_fp,
            delta: 0,
            top,
            bottom,
            winding,
        };
        if *x_fp == edge_fp {
            if (slope_fp > 0) ^ right {
                return false;
            }
            self.lines.push(vertical(*i_top, *i_bottom));
            return true;
        }
        let last_fp = *x_fp + slope_fp * i64::from(*i_bottom - *i_top);
        if last_fp == edge_fp {
            if (slope_fp < 0) ^ right {
                return false;
            }
            self.lines.push(vertical(*i_top, *i_bottom));
            return true;
        }
        if (last_fp < edge_fp) ^ (*x_fp < edge_fp) {
            let delta_y = ((edge_fp - *x_fp) as f64 / (slope_fp as f64 * (1.0 / 65536.0))) as i64;
            if (*x_fp < edge_fp) ^ right {
                // the top part lies outside
                let i_height = ((delta_y + 1) >> 16) as i32;
                let i_middle = *i_top + i_height;
                self.lines.push(vertical(*i_top, i_middle));
                if i_middle != *i_bottom {
                    *x_fp += slope_fp * i64::from(i_height + 1);
                    *i_top = i_middle + 1;
                } else {
                    return true;
                }
            } else {
                // the bottom part lies outside
                let i_height = (delta_y >> 16) as i32;
                let i_middle = *i_top + i_height;
                if i_middle != *i_bottom {
                    self.lines.push(vertical(i_middle + 1, *i_bottom));
                    *i_bottom = i_middle;
                }
            }
            return false;
        } else if (*x_fp < edge_fp) ^ right {
            self.lines.push(vertical(*i_top, *i_bottom));
            return true;
        }
        false
    }
}

const CAP_BEGIN: i32 = 1;
const CAP_END: i32 = 2;
const TOP_TO_BOTTOM: u8 = 0x1;
const BOTTOM_TO_TOP: u8 = 0x2;
const LEFT_TO_RIGHT: u8 = 0x4;
const RIGHT_TO_LEFT: u8 = 0x8;
const VERTICAL_MASK: u8 = 0x3;
const HORIZONTAL_MASK: u8 = 0xc;

/// `QCosmeticStroker` for a solid, undashed pen without antialiasing on an RGB32 picture (the
/// `drawPixelARGB32Opaque` path): one-pixel lines stepped in 26.6 / 16.16 fixed point, with its
/// dropout control between consecutive segments.
struct CosmeticStroker {
    xmin: f64,
    xmax: f64,
    ymin: f64,
    ymax: f64,
    colour: u32,
    last_dir: u8,
    last_pixel: (i32, i32),
    last_axis_aligned: bool,
}

/// `F16Dot16FixedDiv`.
fn f16dot16_fixed_div(x: i32, y: i32) -> i32 {
    if x.abs() > 0x7fff {
        ((i64::from(x) << 16) / i64::from(y)) as i32
    } else {
        (x << 16) / y
    }
}

/// `toF26Dot6`: truncated.
fn to_f26dot6(x: f64) -> i32 {
    (x * 64.0) as i32
}

/// `swapCaps`.
fn swap_caps(caps: i32) -> i32 {
    ((caps & CAP_BEGIN) << 1) | ((caps & CAP_END) >> 1)
}

/// `capAdjust`: the line grown by half a pixel at its capped ends.
fn cap_adjust(caps: i32, x1: &mut i32, x2: &mut i32, y: &mut i32, yinc: i32) {
    if caps & CAP_BEGIN != 0 {
        *x1 -= 32;
        *y -= yinc >> 1;
    }
    if caps & CAP_END != 0 {
        *x2 += 32;
    }
}

impl CosmeticStroker {
    /// `QCosmeticStroker(state, deviceRect)` + `setup()` for a `w × h` picture.
    fn new(w: usize, h: usize, colour: u32) -> Self {
        Self {
            xmin: -1.0,
            xmax: w as f64 + 1.0,
            ymin: -1.0,
            ymax: h as f64 + 1.0,
            colour,
            last_dir: LEFT_TO_RIGHT,
            last_pixel: (-1, -1),
            last_axis_aligned: false,
        }
    }

    /// `drawPixelARGB32Opaque`: the pen colour over the pixel, inside the picture only.
    fn draw_pixel(&self, p: &mut Painter<'_>, x: i32, y: i32) {
        if x < 0 || y < 0 || x >= p.width as i32 || y >= p.height as i32 {
            return;
        }
        let d = &mut p.buf[y as usize * p.width + x as usize];
        *d = self
            .colour
            .wrapping_add(byte_mul(*d, 255 - (self.colour >> 24)));
    }

    /// `QCosmeticStroker::clipLine`: the line cut to one pixel around the picture; `true` when
    /// nothing is left.
    fn clip_line(&mut self, x1: &mut f64, y1: &mut f64, x2: &mut f64, y2: &mut f64) -> bool {
        if *x1 < self.xmin {
            if *x2 <= self.xmin {
                self.last_pixel.0 = -1;
                return true;
            }
            *y1 += (*y2 - *y1) / (*x2 - *x1) * (self.xmin - *x1);
            *x1 = self.xmin;
        } else if *x1 > self.xmax {
            if *x2 >= self.xmax {
                self.last_pixel.0 = -1;
                return true;
            }
            *y1 += (*y2 - *y1) / (*x2 - *x1) * (self.xmax - *x1);
            *x1 = self.xmax;
        }
        if *x2 < self.xmin {
            self.last_pixel.0 = -1;
            *y2 += (*y2 - *y1) / (*x2 - *x1) * (self.xmin - *x2);
            *x2 = self.xmin;
        } else if *x2 > self.xmax {
            self.last_pixel.0 = -1;
            *y2 += (*y2 - *y1) / (*x2 - *x1) * (self.xmax - *x2);
            *x2 = self.xmax;
        }
        if *y1 < self.ymin {
            if *y2 <= self.ymin {
                self.last_pixel.0 = -1;
                return true;
            }
            *x1 += (*x2 - *x1) / (*y2 - *y1) * (self.ymin - *y1);
            *y1 = self.ymin;
        } else if *y1 > self.ymax {
            if *y2 >= self.ymax {
                self.last_pixel.0 = -1;
                return true;
            }
            *x1 += (*x2 - *x1) / (*y2 - *y1) * (self.ymax - *y1);
            *y1 = self.ymax;
        }
        if *y2 < self.ymin {
            self.last_pixel.0 = -1;
            *x2 += (*x2 - *x1) / (*y2 - *y1) * (self.ymin - *y2);
            *y2 = self.ymin;
        } else if *y2 > self.ymax {
            self.last_pixel.0 = -1;
            *x2 += (*x2 - *x1) / (*y2 - *y1) * (self.ymax - *y2);
            *y2 = self.ymax;
        }
        false
    }

    /// `drawLine<drawPixel, NoDasher>` (aliased): one segment, skipping a pixel the previous
    /// segment drew and filling one it left out when the direction turns.
    fn stroke(
        &mut self,
        p: &mut Painter<'_>,
        rx1: f64,
        ry1: f64,
        rx2: f64,
        ry2: f64,
        caps: i32,
    ) -> bool {
        let mut caps = caps;
        let mut did_draw = (rx2 - rx1).abs() + (ry2 - ry1).abs() >= 1.0;
        let (mut rx1, mut ry1, mut rx2, mut ry2) = (rx1, ry1, rx2, ry2);
        if self.clip_line(&mut rx1, &mut ry1, &mut rx2, &mut ry2) {
            return true;
        }
        let mut x1 = to_f26dot6(rx1);
        let mut y1 = to_f26dot6(ry1);
        let mut x2 = to_f26dot6(rx2);
        let mut y2 = to_f26dot6(ry2);
        let dx = (x2 - x1).abs();
        let dy = (y2 - y1).abs();
        let mut last = self.last_pixel;
        if dx < dy {
            // vertical
            let mut dir = TOP_TO_BOTTOM;
            let mut swapped = false;
            if y1 > y2 {
                swapped = true;
                std::mem::swap(&mut y1, &mut y2);
                std::mem::swap(&mut x1, &mut x2);
                caps = swap_caps(caps);
                dir = BOTTOM_TO_TOP;
            }
            let xinc = f16dot16_fixed_div(x2 - x1, y2 - y1);
            let mut x = x1 << 10;
            if (self.last_dir ^ VERTICAL_MASK) == dir {
                caps |= if swapped { CAP_END } else { CAP_BEGIN };
            }
            cap_adjust(caps, &mut y1, &mut y2, &mut x, xinc);
            let mut y = (y1 + 32) >> 6;
            let mut ys = (y2 + 32) >> 6;
            let round = if xinc > 0 { 32 } else { 0 };
            if y != ys {
                x = x.wrapping_add((((y << 6) + round - y1).wrapping_mul(xinc)) >> 6);
                let mut first = (x >> 16, y);
                last = (
                    (x.wrapping_add((ys - y - 1).wrapping_mul(xinc))) >> 16,
                    ys - 1,
                );
                if swapped {
                    std::mem::swap(&mut first, &mut last);
                }
                let axis_aligned = xinc.abs() < (1 << 14);
                if self.last_pixel.0 >= 0 {
                    if first == self.last_pixel {
                        // remove the duplicated pixel
                        if swapped {
                            ys -= 1;
                        } else {
                            y += 1;
                            x = x.wrapping_add(xinc);
                        }
                    } else if self.last_dir != dir
                        && (((axis_aligned && self.last_axis_aligned)
                            && self.last_pixel.0 != first.0
                            && self.last_pixel.1 != first.1)
                            || (self.last_pixel.0 - first.0).abs() > 1
                            || (self.last_pixel.1 - first.1).abs() > 1)
                    {
                        // insert the missing pixel
                        if swapped {
                            ys += 1;
                        } else {
                            y -= 1;
                            x = x.wrapping_sub(xinc);
                        }
                    }
                }
                self.last_dir = dir;
                self.last_axis_aligned = axis_aligned;
                loop {
                    self.draw_pixel(p, x >> 16, y);
                    x = x.wrapping_add(xinc);
                    y += 1;
                    if y >= ys {
                        break;
                    }
                }
                did_draw = true;
            }
        } else {
            // horizontal
            if dx == 0 {
                return true;
            }
            let mut dir = LEFT_TO_RIGHT;
            let mut swapped = false;
            if x1 > x2 {
                swapped = true;
                std::mem::swap(&mut x1, &mut x2);
                std::mem::swap(&mut y1, &mut y2);
                caps = swap_caps(caps);
                dir = RIGHT_TO_LEFT;
            }
            let yinc = f16dot16_fixed_div(y2 - y1, x2 - x1);
            let mut y = y1 << 10;
            if (self.last_dir ^ HORIZONTAL_MASK) == dir {
                caps |= if swapped { CAP_END } else { CAP_BEGIN };
            }
            cap_adjust(caps, &mut x1, &mut x2, &mut y, yinc);
            let mut x = (x1 + 32) >> 6;
            let mut xs = (x2 + 32) >> 6;
            let round = if yinc > 0 { 32 } else { 0 };
            if x != xs {
                y = y.wrapping_add((((x << 6) + round - x1).wrapping_mul(yinc)) >> 6);
                let mut first = (x, y >> 16);
                last = (
                    xs - 1,
                    (y.wrapping_add((xs - x - 1).wrapping_mul(yinc))) >> 16,
                );
                if swapped {
                    std::mem::swap(&mut first, &mut last);
                }
                let axis_aligned = yinc.abs() < (1 << 14);
                if self.last_pixel.0 >= 0 {
                    if first == self.last_pixel {
                        if swapped {
                            xs -= 1;
                        } else {
                            x += 1;
                            y = y.wrapping_add(yinc);
                        }
                    } else if self.last_dir != dir
                        && (((axis_aligned && self.last_axis_aligned)
                            && self.last_pixel.0 != first.0
                            && self.last_pixel.1 != first.1)
                            || (self.last_pixel.0 - first.0).abs() > 1
                            || (self.last_pixel.1 - first.1).abs() > 1)
                    {
                        if swapped {
                            xs += 1;
                        } else {
                            x -= 1;
                            y = y.wrapping_sub(yinc);
                        }
                    }
                }
                self.last_dir = dir;
                self.last_axis_aligned = axis_aligned;
                loop {
                    self.draw_pixel(p, x, y >> 16);
                    y = y.wrapping_add(yinc);
                    x += 1;
                    if x >= xs {
                        break;
                    }
                }
                did_draw = true;
            }
        }
        self.last_pixel = last;
        did_draw
    }

    /// `calculateLastPoint`: the direction and last pixel of a closed contour's final segment,
    /// for the dropout control of its first one.
    fn calculate_last_point(&mut self, rx1: f64, ry1: f64, rx2: f64, ry2: f64) {
        self.last_pixel = (-1, -1);
        let (mut rx1, mut ry1, mut rx2, mut ry2) = (rx1, ry1, rx2, ry2);
        if self.clip_line(&mut rx1, &mut ry1, &mut rx2, &mut ry2) {
            return;
        }
        let mut x1 = to_f26dot6(rx1);
        let mut y1 = to_f26dot6(ry1);
        let mut x2 = to_f26dot6(rx2);
        let mut y2 = to_f26dot6(ry2);
        let dx = (x2 - x1).abs();
        let dy = (y2 - y1).abs();
        if dx < dy {
            let mut swapped = false;
            if y1 > y2 {
                swapped = true;
                std::mem::swap(&mut y1, &mut y2);
                std::mem::swap(&mut x1, &mut x2);
            }
            let xinc = f16dot16_fixed_div(x2 - x1, y2 - y1);
            let mut x = x1 << 10;
            let y = (y1 + 32) >> 6;
            let ys = (y2 + 32) >> 6;
            let round = if xinc > 0 { 32 } else { 0 };
            if y != ys {
                x = x.wrapping_add((((y << 6) + round - y1).wrapping_mul(xinc)) >> 6);
                if swapped {
                    self.last_pixel = (x >> 16, y);
                    self.last_dir = BOTTOM_TO_TOP;
                } else {
                    self.last_pixel = (
                        (x.wrapping_add((ys - y - 1).wrapping_mul(xinc))) >> 16,
                        ys - 1,
                    );
                    self.last_dir = TOP_TO_BOTTOM;
                }
                self.last_axis_aligned = xinc.abs() < (1 << 14);
            }
        } else {
            if dx == 0 {
                return;
            }
            let mut swapped = false;
            if x1 > x2 {
                swapped = true;
                std::mem::swap(&mut x1, &mut x2);
                std::mem::swap(&mut y1, &mut y2);
            }
            let yinc = f16dot16_fixed_div(y2 - y1, x2 - x1);
            let mut y = y1 << 10;
            let x = (x1 + 32) >> 6;
            let xs = (x2 + 32) >> 6;
            let round = if yinc > 0 { 32 } else { 0 };
            if x != xs {
                y = y.wrapping_add((((x << 6) + round - x1).wrapping_mul(yinc)) >> 6);
                if swapped {
                    self.last_pixel = (x, y >> 16);
                    self.last_dir = RIGHT_TO_LEFT;
                } else {
                    self.last_pixel = (
                        xs - 1,
                        (y.wrapping_add((xs - x - 1).wrapping_mul(yinc))) >> 16,
                    );
                    self.last_dir = LEFT_TO_RIGHT;
                }
                self.last_axis_aligned = yinc.abs() < (1 << 14);
            }
        }
    }

    /// `QCosmeticStroker::drawPath` of one closed subpath of cubics in device coordinates
    /// (`pts[0]`, then three points per curve, the last equal to `pts[0]`), without caps.
    fn draw_closed_cubics(&mut self, p: &mut Painter<'_>, pts: &[(f64, f64)]) {
        let n = pts.len();
        self.last_pixel = (i32::MIN, i32::MIN);
        let closed = pts[0] == pts[n - 1];
        if closed {
            let (a, b) = (pts[n - 2], pts[n - 1]);
            self.calculate_last_point(a.0, a.1, b.0, b.1);
        }
        let mut cur = pts[0];
        for c in pts[1..].chunks_exact(3) {
            self.render_cubic(p, cur, c[0], c[1], c[2]);
            cur = c[2];
        }
    }

    /// `renderCubic` + `renderCubicSubdivision`: a cubic halved (at most 6 times) until both
    /// control points lie within a quarter of the chord's taxicab length of it, each piece
    /// stroked as a line.
    fn render_cubic(
        &mut self,
        p: &mut Painter<'_>,
        p1: (f64, f64),
        p2: (f64, f64),
        p3: (f64, f64),
        p4: (f64, f64),
    ) {
        const MAX_SUBDIVISIONS: usize = 6;
        let mut points = [(0.0f64, 0.0f64); 3 * MAX_SUBDIVISIONS + 4];
        points[3] = p1;
        points[2] = p2;
        points[1] = p3;
        points[0] = p4;
        self.render_cubic_subdivision(p, &mut points, 0, MAX_SUBDIVISIONS);
    }

    fn render_cubic_subdivision(
        &mut self,
        p: &mut Painter<'_>,
        points: &mut [(f64, f64)],
        at: usize,
        level: usize,
    ) {
        if level > 0 {
            let q = &points[at..];
            let dx = q[3].0 - q[0].0;
            let dy = q[3].1 - q[0].1;
            let len = 0.25 * (dx.abs() + dy.abs());
            if (dx * (q[0].1 - q[2].1) - dy * (q[0].0 - q[2].0)).abs() >= len
                || (dx * (q[0].1 - q[1].1) - dy * (q[0].0 - q[1].0)).abs() >= len
            {
                split_cubic(&mut points[at..]);
                self.render_cubic_subdivision(p, points, at + 3, level - 1);
                self.render_cubic_subdivision(p, points, at, level - 1);
                return;
            }
        }
        let (s, e) = (points[at + 3], points[at]);
        self.stroke(p, s.0, s.1, e.0, e.1, 0);
    }
}

/// `splitCubic` of `qcosmeticstroker.cpp`: the reversed cubic `points[0..4]` (end first) halved
/// into `points[3..7]` (the first half, reversed) and `points[0..4]` (the second).
fn split_cubic(points: &mut [(f64, f64)]) {
    let half = 0.5;
    points[6].0 = points[3].0;
    let c = points[1].0;
    let d = points[2].0;
    let a = (points[0].0 + c) * half;
    points[1].0 = a;
    let b = (points[3].0 + d) * half;
    points[5].0 = b;
    let c = (c + d) * half;
    let a = (a + c) * half;
    points[2].0 = a;
    let b = (b + c) * half;
    points[4].0 = b;
    points[3].0 = (a + b) * half;

    points[6].1 = points[3].1;
    let c = points[1].1;
    let d = points[2].1;
    let a = (points[0].1 + c) * half;
    points[1].1 = a;
    let b = (points[3].1 + d) * half;
    points[5].1 = b;
    let c = (c + d) * half;
    let a = (a + c) * half;
    points[2].1 = a;
    let b = (b + c) * half;
    points[4].1 = b;
    points[3].1 = (a + b) * half;
}

/// The target rows of `qt_scale_image_32bit` and their 16.16 source stepping.
struct ScaledRows {
    first: usize,
    w: usize,
    h: usize,
    basex: u32,
    srcy: u32,
    ix: u32,
    iy: u32,
}

impl ScaledRows {
    #[inline]
    fn run(&self, p: &mut Painter<'_>, img: &Image, write: impl Fn(&mut u32, u32)) {
        let stride = p.width;
        let mut row0 = self.first;
        let mut srcy = self.srcy;
        for _ in 0..self.h {
            let sy = (srcy >> 16) as usize;
            let src = &img.pixels[sy * img.width..(sy + 1) * img.width];
            let dst = &mut p.buf[row0..row0 + self.w];
            let mut srcx = self.basex;
            for d in dst {
                write(d, src[(srcx >> 16) as usize]);
                srcx = srcx.wrapping_add(self.ix);
            }
            row0 += stride;
            srcy = srcy.wrapping_add(self.iy);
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
    let rgb = |s: u32| [(s >> 16) as u8, (s >> 8) as u8, s as u8];
    // four pixels at a time into twelve bytes (the compiler keeps these in registers)
    let mut d4 = dst.chunks_exact_mut(12);
    let mut s4 = src.chunks_exact(4);
    for (d, s) in (&mut d4).zip(&mut s4) {
        let [a, b, c, e] = [rgb(s[0]), rgb(s[1]), rgb(s[2]), rgb(s[3])];
        d.copy_from_slice(&[
            a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2], e[0], e[1], e[2],
        ]);
    }
    for (d, &s) in d4.into_remainder().chunks_exact_mut(3).zip(s4.remainder()) {
        d.copy_from_slice(&rgb(s));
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
    fn opacity_is_truncated_as_the_raster_engine_does() {
        let mut buf = vec![0; 1];
        let mut p = Painter::new(&mut buf, 1, 1);
        p.set_opacity(0.32);
        // 0.32 * 256 = 81.92: `(int)` gives 81 where rounding would give 82
        assert_eq!(p.int_opacity(), 81);
    }

    #[test]
    fn a_cosmetic_line_with_square_caps_covers_both_ends() {
        let mut buf = vec![0xff00_0000; 64];
        let mut p = Painter::new(&mut buf, 8, 8);
        p.draw_line_pen((1.0, 1.0), (5.0, 1.0), [255, 0, 0], 0);
        let red: Vec<usize> = (0..64).filter(|&i| buf[i] == 0xffff_0000).collect();
        assert_eq!(red, vec![9, 10, 11, 12, 13]);
    }

    #[test]
    fn a_whole_pixel_ellipse_without_pen_fills_the_midpoint_spans() {
        // drawEllipse_midpoint_i with Qt::NoPen draws only the fill spans between the outline
        // spans: the rim rows (here the top one) stay empty
        let mut buf = vec![0xff00_0000; 100];
        let mut p = Painter::new(&mut buf, 10, 10);
        p.draw_ellipse(RectF::new(1.0, 2.0, 8.0, 6.0), Some([0, 255, 0, 255]), None);
        let rows: Vec<String> = (0..10)
            .map(|y| {
                (0..10)
                    .map(|x| {
                        if buf[y * 10 + x] == 0xff00_ff00 {
                            '#'
                        } else {
                            '.'
                        }
                    })
                    .collect()
            })
            .collect();
        let want = [
            "..........",
            "..........",
            "..........",
            "..######..",
            ".########.",
            ".########.",
            ".########.",
            "..######..",
            "..........",
            "..........",
        ];
        assert_eq!(rows, want);
    }

    #[test]
    fn a_stroked_ellipse_on_fractional_coordinates_stays_near_its_rect() {
        // procgen jumper's compass at 64 pixels: (46.67, 1.33), 16 × 16
        let mut buf = vec![0xff00_0000; 64 * 64];
        let mut p = Painter::new(&mut buf, 64, 64);
        let r = RectF::new(46.0 + 2.0 / 3.0, 4.0 / 3.0, 16.0, 16.0);
        p.draw_ellipse(r, Some([9, 9, 9, 255]), Some(([9, 9, 9], 1)));
        let on = |x: usize, y: usize| buf[y * 64 + x] == 0xff09_0909;
        let count = (0..64 * 64).filter(|&i| buf[i] == 0xff09_0909).count();
        // about the disc's area, pi * 8.5^2 with the one-pixel outline
        assert!((200..260).contains(&count), "{count}");
        assert!(on(54, 9) && on(47, 9) && on(54, 2) && on(54, 16));
        for y in 0..64 {
            for x in 0..64 {
                if on(x, y) {
                    assert!((46..64).contains(&x) && (1..19).contains(&y), "({x}, {y})");
                }
            }
        }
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
