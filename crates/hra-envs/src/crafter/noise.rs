//! 3-D OpenSimplex noise (Kurt Spencer's 2014 algorithm, public domain), written to give the values
//! of the Python `opensimplex` 0.4.5.1 package that Crafter's world generation uses (crafter.md §10):
//! the same 24 gradients, normalising constant 103 and LCG-seeded 256-entry permutation. The fixture
//! `opensimplex_noise3_test_vectors` pins it (tests below and in `tests/crafter_scenarios.rs`).

const STRETCH: f64 = -1.0 / 6.0; // (1/sqrt(3+1) - 1) / 3
const SQUISH: f64 = 1.0 / 3.0; // (sqrt(3+1) - 1) / 3
const NORM: f64 = 103.0;

/// The 24 gradient vectors of 3-D OpenSimplex, flattened (x, y, z).
const GRADIENTS: [i8; 72] = [
    -11, 4, 4, -4, 11, 4, -4, 4, 11, //
    11, 4, 4, 4, 11, 4, 4, 4, 11, //
    -11, -4, 4, -4, -11, 4, -4, -4, 11, //
    11, -4, 4, 4, -11, 4, 4, -4, 11, //
    -11, 4, -4, -4, 11, -4, -4, 4, -11, //
    11, 4, -4, 4, 11, -4, 4, 4, -11, //
    -11, -4, -4, -4, -11, -4, -4, -4, -11, //
    11, -4, -4, 4, -11, -4, 4, -4, -11,
];

const LCG_MUL: i64 = 6364136223846793005;
const LCG_INC: i64 = 1442695040888963407;

/// `floor` without the libm call that baseline x86-64 (no SSE4.1) compiles `f64::floor` to;
/// exact for |x| < 2^53.
#[inline(always)]
fn fast_floor(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x { t - 1 } else { t }
}

/// A seeded OpenSimplex generator.
#[derive(Clone)]
pub struct OpenSimplex {
    perm: [u8; 256],
    /// Gradient triple per permutation entry, pre-looked-up (`GRADIENTS[(perm % 24) * 3 ..]`).
    grad: [[f64; 3]; 256],
}

impl std::fmt::Debug for OpenSimplex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OpenSimplex").finish_non_exhaustive()
    }
}

impl OpenSimplex {
    /// Builds the permutation of `seed` exactly as opensimplex 0.4.5.1 does: three LCG steps, then
    /// a Fisher–Yates pass from 255 down with `r = (seed + 31) mod (i + 1)` (Python's non-negative
    /// modulo of the unwrapped sum).
    pub fn new(seed: i64) -> Self {
        let mut source: [u8; 256] = std::array::from_fn(|i| i as u8);
        let mut perm = [0u8; 256];
        let mut grad = [[0.0; 3]; 256];
        let mut s = seed;
        for _ in 0..3 {
            s = s.wrapping_mul(LCG_MUL).wrapping_add(LCG_INC);
        }
        for i in (0..256usize).rev() {
            s = s.wrapping_mul(LCG_MUL).wrapping_add(LCG_INC);
            let r = (i128::from(s) + 31).rem_euclid(i as i128 + 1) as usize;
            perm[i] = source[r];
            let g = (perm[i] as usize % 24) * 3;
            grad[i] = [
                f64::from(GRADIENTS[g]),
                f64::from(GRADIENTS[g + 1]),
                f64::from(GRADIENTS[g + 2]),
            ];
            source[r] = source[i];
        }
        Self { perm, grad }
    }

    #[inline(always)]
    fn extrapolate(&self, xsb: i64, ysb: i64, zsb: i64, dx: f64, dy: f64, dz: f64) -> f64 {
        let a = self.perm[(xsb & 0xFF) as usize] as i64;
        let b = self.perm[((a + ysb) & 0xFF) as usize] as i64;
        let g = &self.grad[((b + zsb) & 0xFF) as usize];
        g[0] * dx + g[1] * dy + g[2] * dz
    }

    /// `attn⁴ · (g · d)` with `attn = 2 − |d|²`, or 0 where `attn ≤ 0`. Branch-free: the clamped
    /// attenuation makes the product exactly ±0 there, which adds nothing, so the sum equals the
    /// reference's skip-if-not-positive (region branches are unpredictable enough already).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn contrib(&self, xsb: i64, ysb: i64, zsb: i64, dx: f64, dy: f64, dz: f64) -> f64 {
        let attn = (2.0 - dx * dx - dy * dy - dz * dz).max(0.0);
        let a2 = attn * attn;
        a2 * a2 * self.extrapolate(xsb, ysb, zsb, dx, dy, dz)
    }

    /// 3-D noise at (x, y, z), roughly in [−1, 1].
    pub fn noise3(&self, x: f64, y: f64, z: f64) -> f64 {
        // Place the input on the simplectic honeycomb.
        let stretch = (x + y + z) * STRETCH;
        let xs = x + stretch;
        let ys = y + stretch;
        let zs = z + stretch;
        // Rhombohedron super-cell origin.
        let (xsb, ysb, zsb) = (fast_floor(xs), fast_floor(ys), fast_floor(zs));
        let (xsbf, ysbf, zsbf) = (xsb as f64, ysb as f64, zsb as f64);
        let squish = (xsbf + ysbf + zsbf) * SQUISH;
        let xb = xsbf + squish;
        let yb = ysbf + squish;
        let zb = zsbf + squish;
        let xins = xs - xsbf;
        let yins = ys - ysbf;
        let zins = zs - zsbf;
        let in_sum = xins + yins + zins;
        let dx0 = x - xb;
        let dy0 = y - yb;
        let dz0 = z - zb;

        let mut value = 0.0;
        let (xsv0, ysv0, zsv0, dxe0, dye0, dze0);
        let (xsv1, ysv1, zsv1, dxe1, dye1, dze1);

        if in_sum <= 1.0 {
            // Tetrahedron at (0,0,0): the two closest of (1,0,0), (0,1,0), (0,0,1).
            let (mut a_point, mut a_score, mut b_point, mut b_score) = (1u8, xins, 2u8, yins);
            if a_score >= b_score && zins > b_score {
                b_score = zins;
                b_point = 4;
            } else if a_score < b_score && zins > a_score {
                a_score = zins;
                a_point = 4;
            }
            let wins = 1.0 - in_sum;
            if wins > a_score || wins > b_score {
                let c = if b_score > a_score { b_point } else { a_point };
                let (mut y0, mut y1, mut dy_0, mut dy_1);
                let (x0, x1, dx_0, dx_1) = if c & 1 == 0 {
                    (xsb - 1, xsb, dx0 + 1.0, dx0)
                } else {
                    (xsb + 1, xsb + 1, dx0 - 1.0, dx0 - 1.0)
                };
                if c & 2 == 0 {
                    y0 = ysb;
                    y1 = ysb;
                    dy_0 = dy0;
                    dy_1 = dy0;
                    if c & 1 == 0 {
                        y1 -= 1;
                        dy_1 += 1.0;
                    } else {
                        y0 -= 1;
                        dy_0 += 1.0;
                    }
                } else {
                    y0 = ysb + 1;
                    y1 = ysb + 1;
                    dy_0 = dy0 - 1.0;
                    dy_1 = dy0 - 1.0;
                }
                let (z0, z1, dz_0, dz_1) = if c & 4 == 0 {
                    (zsb, zsb - 1, dz0, dz0 + 1.0)
                } else {
                    (zsb + 1, zsb + 1, dz0 - 1.0, dz0 - 1.0)
                };
                (xsv0, ysv0, zsv0, dxe0, dye0, dze0) = (x0, y0, z0, dx_0, dy_0, dz_0);
                (xsv1, ysv1, zsv1, dxe1, dye1, dze1) = (x1, y1, z1, dx_1, dy_1, dz_1);
            } else {
                let c = a_point | b_point;
                let (x0, x1, dx_0, dx_1) = if c & 1 == 0 {
                    (xsb, xsb - 1, dx0 - 2.0 * SQUISH, dx0 + 1.0 - SQUISH)
                } else {
                    (
                        xsb + 1,
                        xsb + 1,
                        dx0 - 1.0 - 2.0 * SQUISH,
                        dx0 - 1.0 - SQUISH,
                    )
                };
                let (y0, y1, dy_0, dy_1) = if c & 2 == 0 {
                    (ysb, ysb - 1, dy0 - 2.0 * SQUISH, dy0 + 1.0 - SQUISH)
                } else {
                    (
                        ysb + 1,
                        ysb + 1,
                        dy0 - 1.0 - 2.0 * SQUISH,
                        dy0 - 1.0 - SQUISH,
                    )
                };
                let (z0, z1, dz_0, dz_1) = if c & 4 == 0 {
                    (zsb, zsb - 1, dz0 - 2.0 * SQUISH, dz0 + 1.0 - SQUISH)
                } else {
                    (
                        zsb + 1,
                        zsb + 1,
                        dz0 - 1.0 - 2.0 * SQUISH,
                        dz0 - 1.0 - SQUISH,
                    )
                };
                (xsv0, ysv0, zsv0, dxe0, dye0, dze0) = (x0, y0, z0, dx_0, dy_0, dz_0);
                (xsv1, ysv1, zsv1, dxe1, dye1, dze1) = (x1, y1, z1, dx_1, dy_1, dz_1);
            }
            // Contributions of (0,0,0), (1,0,0), (0,1,0), (0,0,1).
            value += self.contrib(xsb, ysb, zsb, dx0, dy0, dz0);
            let dx1 = dx0 - 1.0 - SQUISH;
            let dy1 = dy0 - 0.0 - SQUISH;
            let dz1 = dz0 - 0.0 - SQUISH;
            value += self.contrib(xsb + 1, ysb, zsb, dx1, dy1, dz1);
            let dx2 = dx0 - 0.0 - SQUISH;
            let dy2 = dy0 - 1.0 - SQUISH;
            let dz2 = dz1;
            value += self.contrib(xsb, ysb + 1, zsb, dx2, dy2, dz2);
            let dx3 = dx2;
            let dy3 = dy1;
            let dz3 = dz0 - 1.0 - SQUISH;
            value += self.contrib(xsb, ysb, zsb + 1, dx3, dy3, dz3);
        } else if in_sum >= 2.0 {
            // Tetrahedron at (1,1,1): the two closest of (1,1,0), (1,0,1), (0,1,1).
            let (mut a_point, mut a_score, mut b_point, mut b_score) = (6u8, xins, 5u8, yins);
            if a_score <= b_score && zins < b_score {
                b_score = zins;
                b_point = 3;
            } else if a_score > b_score && zins < a_score {
                a_score = zins;
                a_point = 3;
            }
            let wins = 3.0 - in_sum;
            if wins < a_score || wins < b_score {
                let c = if b_score < a_score { b_point } else { a_point };
                let (x0, x1, dx_0, dx_1) = if c & 1 != 0 {
                    (
                        xsb + 2,
                        xsb + 1,
                        dx0 - 2.0 - 3.0 * SQUISH,
                        dx0 - 1.0 - 3.0 * SQUISH,
                    )
                } else {
                    (xsb, xsb, dx0 - 3.0 * SQUISH, dx0 - 3.0 * SQUISH)
                };
                let (mut y0, mut y1, mut dy_0, mut dy_1);
                if c & 2 != 0 {
                    y0 = ysb + 1;
                    y1 = ysb + 1;
                    dy_0 = dy0 - 1.0 - 3.0 * SQUISH;
                    dy_1 = dy_0;
                    if c & 1 != 0 {
                        y1 += 1;
                        dy_1 -= 1.0;
                    } else {
                        y0 += 1;
                        dy_0 -= 1.0;
                    }
                } else {
                    y0 = ysb;
                    y1 = ysb;
                    dy_0 = dy0 - 3.0 * SQUISH;
                    dy_1 = dy_0;
                }
                let (z0, z1, dz_0, dz_1) = if c & 4 != 0 {
                    (
                        zsb + 1,
                        zsb + 2,
                        dz0 - 1.0 - 3.0 * SQUISH,
                        dz0 - 2.0 - 3.0 * SQUISH,
                    )
                } else {
                    (zsb, zsb, dz0 - 3.0 * SQUISH, dz0 - 3.0 * SQUISH)
                };
                (xsv0, ysv0, zsv0, dxe0, dye0, dze0) = (x0, y0, z0, dx_0, dy_0, dz_0);
                (xsv1, ysv1, zsv1, dxe1, dye1, dze1) = (x1, y1, z1, dx_1, dy_1, dz_1);
            } else {
                let c = a_point & b_point;
                let (x0, x1, dx_0, dx_1) = if c & 1 != 0 {
                    (
                        xsb + 1,
                        xsb + 2,
                        dx0 - 1.0 - SQUISH,
                        dx0 - 2.0 - 2.0 * SQUISH,
                    )
                } else {
                    (xsb, xsb, dx0 - SQUISH, dx0 - 2.0 * SQUISH)
                };
                let (y0, y1, dy_0, dy_1) = if c & 2 != 0 {
                    (
                        ysb + 1,
                        ysb + 2,
                        dy0 - 1.0 - SQUISH,
                        dy0 - 2.0 - 2.0 * SQUISH,
                    )
                } else {
                    (ysb, ysb, dy0 - SQUISH, dy0 - 2.0 * SQUISH)
                };
                let (z0, z1, dz_0, dz_1) = if c & 4 != 0 {
                    (
                        zsb + 1,
                        zsb + 2,
                        dz0 - 1.0 - SQUISH,
                        dz0 - 2.0 - 2.0 * SQUISH,
                    )
                } else {
                    (zsb, zsb, dz0 - SQUISH, dz0 - 2.0 * SQUISH)
                };
                (xsv0, ysv0, zsv0, dxe0, dye0, dze0) = (x0, y0, z0, dx_0, dy_0, dz_0);
                (xsv1, ysv1, zsv1, dxe1, dye1, dze1) = (x1, y1, z1, dx_1, dy_1, dz_1);
            }
            // Contributions of (1,1,0), (1,0,1), (0,1,1), (1,1,1).
            let dx3 = dx0 - 1.0 - 2.0 * SQUISH;
            let dy3 = dy0 - 1.0 - 2.0 * SQUISH;
            let dz3 = dz0 - 0.0 - 2.0 * SQUISH;
            value += self.contrib(xsb + 1, ysb + 1, zsb, dx3, dy3, dz3);
            let dx2 = dx3;
            let dy2 = dy0 - 0.0 - 2.0 * SQUISH;
            let dz2 = dz0 - 1.0 - 2.0 * SQUISH;
            value += self.contrib(xsb + 1, ysb, zsb + 1, dx2, dy2, dz2);
            let dx1 = dx0 - 0.0 - 2.0 * SQUISH;
            let dy1 = dy3;
            let dz1 = dz2;
            value += self.contrib(xsb, ysb + 1, zsb + 1, dx1, dy1, dz1);
            let dxa = dx0 - 1.0 - 3.0 * SQUISH;
            let dya = dy0 - 1.0 - 3.0 * SQUISH;
            let dza = dz0 - 1.0 - 3.0 * SQUISH;
            value += self.contrib(xsb + 1, ysb + 1, zsb + 1, dxa, dya, dza);
        } else {
            // Octahedron in between. Decide between (0,0,1) and (1,1,0).
            let p1 = xins + yins;
            let (a_score, mut a_point, mut a_far) = if p1 > 1.0 {
                (p1 - 1.0, 3u8, true)
            } else {
                (1.0 - p1, 4u8, false)
            };
            // Between (0,1,0) and (1,0,1).
            let p2 = xins + zins;
            let (b_score, mut b_point, mut b_far) = if p2 > 1.0 {
                (p2 - 1.0, 5u8, true)
            } else {
                (1.0 - p2, 2u8, false)
            };
            // The closer of (1,0,0) and (0,1,1) replaces the further of the two above, if closer.
            let p3 = yins + zins;
            if p3 > 1.0 {
                let score = p3 - 1.0;
                if a_score <= b_score && a_score < score {
                    a_point = 6;
                    a_far = true;
                } else if a_score > b_score && b_score < score {
                    b_point = 6;
                    b_far = true;
                }
            } else {
                let score = 1.0 - p3;
                if a_score <= b_score && a_score < score {
                    a_point = 1;
                    a_far = false;
                } else if a_score > b_score && b_score < score {
                    b_point = 1;
                    b_far = false;
                }
            }
            if a_far == b_far {
                if a_far {
                    // Both on the (1,1,1) side: one extra point is (1,1,1).
                    dxe0 = dx0 - 1.0 - 3.0 * SQUISH;
                    dye0 = dy0 - 1.0 - 3.0 * SQUISH;
                    dze0 = dz0 - 1.0 - 3.0 * SQUISH;
                    (xsv0, ysv0, zsv0) = (xsb + 1, ysb + 1, zsb + 1);
                    let c = a_point & b_point;
                    if c & 1 != 0 {
                        (dxe1, dye1, dze1) = (
                            dx0 - 2.0 - 2.0 * SQUISH,
                            dy0 - 2.0 * SQUISH,
                            dz0 - 2.0 * SQUISH,
                        );
                        (xsv1, ysv1, zsv1) = (xsb + 2, ysb, zsb);
                    } else if c & 2 != 0 {
                        (dxe1, dye1, dze1) = (
                            dx0 - 2.0 * SQUISH,
                            dy0 - 2.0 - 2.0 * SQUISH,
                            dz0 - 2.0 * SQUISH,
                        );
                        (xsv1, ysv1, zsv1) = (xsb, ysb + 2, zsb);
                    } else {
                        (dxe1, dye1, dze1) = (
                            dx0 - 2.0 * SQUISH,
                            dy0 - 2.0 * SQUISH,
                            dz0 - 2.0 - 2.0 * SQUISH,
                        );
                        (xsv1, ysv1, zsv1) = (xsb, ysb, zsb + 2);
                    }
                } else {
                    // Both on the (0,0,0) side: one extra point is (0,0,0).
                    (dxe0, dye0, dze0) = (dx0, dy0, dz0);
                    (xsv0, ysv0, zsv0) = (xsb, ysb, zsb);
                    let c = a_point | b_point;
                    if c & 1 == 0 {
                        (dxe1, dye1, dze1) =
                            (dx0 + 1.0 - SQUISH, dy0 - 1.0 - SQUISH, dz0 - 1.0 - SQUISH);
                        (xsv1, ysv1, zsv1) = (xsb - 1, ysb + 1, zsb + 1);
                    } else if c & 2 == 0 {
                        (dxe1, dye1, dze1) =
                            (dx0 - 1.0 - SQUISH, dy0 + 1.0 - SQUISH, dz0 - 1.0 - SQUISH);
                        (xsv1, ysv1, zsv1) = (xsb + 1, ysb - 1, zsb + 1);
                    } else {
                        (dxe1, dye1, dze1) =
                            (dx0 - 1.0 - SQUISH, dy0 - 1.0 - SQUISH, dz0 + 1.0 - SQUISH);
                        (xsv1, ysv1, zsv1) = (xsb + 1, ysb + 1, zsb - 1);
                    }
                }
            } else {
                // One point on each side.
                let (c1, c2) = if a_far {
                    (a_point, b_point)
                } else {
                    (b_point, a_point)
                };
                // A permutation of (1,1,−1).
                if c1 & 1 == 0 {
                    (dxe0, dye0, dze0) =
                        (dx0 + 1.0 - SQUISH, dy0 - 1.0 - SQUISH, dz0 - 1.0 - SQUISH);
                    (xsv0, ysv0, zsv0) = (xsb - 1, ysb + 1, zsb + 1);
                } else if c1 & 2 == 0 {
                    (dxe0, dye0, dze0) =
                        (dx0 - 1.0 - SQUISH, dy0 + 1.0 - SQUISH, dz0 - 1.0 - SQUISH);
                    (xsv0, ysv0, zsv0) = (xsb + 1, ysb - 1, zsb + 1);
                } else {
                    (dxe0, dye0, dze0) =
                        (dx0 - 1.0 - SQUISH, dy0 - 1.0 - SQUISH, dz0 + 1.0 - SQUISH);
                    (xsv0, ysv0, zsv0) = (xsb + 1, ysb + 1, zsb - 1);
                }
                // A permutation of (0,0,2).
                let (mut ex, mut ey, mut ez) =
                    (dx0 - 2.0 * SQUISH, dy0 - 2.0 * SQUISH, dz0 - 2.0 * SQUISH);
                let (mut sx, mut sy, mut sz) = (xsb, ysb, zsb);
                if c2 & 1 != 0 {
                    ex -= 2.0;
                    sx += 2;
                } else if c2 & 2 != 0 {
                    ey -= 2.0;
                    sy += 2;
                } else {
                    ez -= 2.0;
                    sz += 2;
                }
                (dxe1, dye1, dze1) = (ex, ey, ez);
                (xsv1, ysv1, zsv1) = (sx, sy, sz);
            }
            // Contributions of (1,0,0), (0,1,0), (0,0,1), (1,1,0), (1,0,1), (0,1,1).
            let dx1 = dx0 - 1.0 - SQUISH;
            let dy1 = dy0 - 0.0 - SQUISH;
            let dz1 = dz0 - 0.0 - SQUISH;
            value += self.contrib(xsb + 1, ysb, zsb, dx1, dy1, dz1);
            let dx2 = dx0 - 0.0 - SQUISH;
            let dy2 = dy0 - 1.0 - SQUISH;
            let dz2 = dz1;
            value += self.contrib(xsb, ysb + 1, zsb, dx2, dy2, dz2);
            let dx3 = dx2;
            let dy3 = dy1;
            let dz3 = dz0 - 1.0 - SQUISH;
            value += self.contrib(xsb, ysb, zsb + 1, dx3, dy3, dz3);
            let dx4 = dx0 - 1.0 - 2.0 * SQUISH;
            let dy4 = dy0 - 1.0 - 2.0 * SQUISH;
            let dz4 = dz0 - 0.0 - 2.0 * SQUISH;
            value += self.contrib(xsb + 1, ysb + 1, zsb, dx4, dy4, dz4);
            let dx5 = dx4;
            let dy5 = dy0 - 0.0 - 2.0 * SQUISH;
            let dz5 = dz0 - 1.0 - 2.0 * SQUISH;
            value += self.contrib(xsb + 1, ysb, zsb + 1, dx5, dy5, dz5);
            let dx6 = dx0 - 0.0 - 2.0 * SQUISH;
            let dy6 = dy4;
            let dz6 = dz5;
            value += self.contrib(xsb, ysb + 1, zsb + 1, dx6, dy6, dz6);
        }
        // The two extra vertices.
        value += self.contrib(xsv0, ysv0, zsv0, dxe0, dye0, dze0);
        value += self.contrib(xsv1, ysv1, zsv1, dxe1, dye1, dze1);
        value / NORM
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_two_reference_values() {
        // Two of the fixture's vectors (all 12 are checked in tests/crafter_scenarios.rs).
        let n = OpenSimplex::new(0);
        assert!((n.noise3(0.5, 0.25, 3.0) - -0.036162379490133276).abs() < 1e-12);
        let n = OpenSimplex::new(1234567);
        assert!((n.noise3(1.7, -2.3, 8.0) - -0.5896292324986218).abs() < 1e-12);
    }

    #[test]
    fn fast_floor_is_floor() {
        for x in [
            -2.5,
            -2.0,
            -1e-12,
            0.0,
            1e-12,
            0.999_999,
            1.0,
            3.7,
            -1e9 - 0.5,
            1e15 + 0.5,
        ] {
            assert_eq!(fast_floor(x), x.floor() as i64, "{x}");
        }
    }

    #[test]
    fn permutation_is_a_permutation() {
        let n = OpenSimplex::new(42);
        let mut seen = [false; 256];
        for &p in &n.perm {
            seen[p as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
    }
}
