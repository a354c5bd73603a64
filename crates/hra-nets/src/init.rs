//! Host-side parameter initialisers (algorithms.md §1.3; burn.md G4–G6).
//!
//! Every weight is drawn here, on the host, from one seeded [`StdRng`], and then loaded into the
//! module with `Param::from_data`. This sidesteps Burn's lazy initialisation (G4: the draw order
//! would depend on the first forward), the bias-shares-the-initializer problem (G5) and Burn's very
//! slow tensor-op QR for orthogonal matrices (G6: 96 s for 2048×256), and it makes a model a pure
//! function of its seed: the same seed gives bit-identical weights on every backend.

use rand::Rng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

/// Xavier/Glorot uniform: `U(-b, b)` with `b = gain · sqrt(6 / (fan_in + fan_out))` (PyTorch
/// `xavier_uniform_`; for a conv, fans are channels × kernel area).
pub fn xavier_uniform(
    rng: &mut StdRng,
    n: usize,
    fan_in: usize,
    fan_out: usize,
    gain: f64,
) -> Vec<f32> {
    let bound = gain * (6.0 / (fan_in + fan_out) as f64).sqrt();
    (0..n)
        .map(|_| rng.random_range(-bound..bound) as f32)
        .collect()
}

/// `U(-b, b)` with `b = 1/sqrt(fan_in)`: PyTorch's default Conv2d/Linear weight and bias init
/// (`kaiming_uniform_(a = √5)`), used by the rl-starter-files MiniGrid CNN's convolutions.
pub fn torch_default_uniform(rng: &mut StdRng, n: usize, fan_in: usize) -> Vec<f32> {
    let bound = 1.0 / (fan_in as f64).sqrt();
    (0..n)
        .map(|_| rng.random_range(-bound..bound) as f32)
        .collect()
}

/// A `rows × cols` row-major matrix with orthonormal rows (if `rows ≤ cols`) or orthonormal
/// columns (if `rows ≥ cols`), scaled by `gain`: PyTorch's `orthogonal_` on a weight of shape
/// `[rows, cols]` (QR of a standard-normal matrix, signs fixed so that `diag(R) > 0`).
///
/// Modified Gram–Schmidt in f64 over the columns of the tall orientation. Gram–Schmidt yields
/// `diag(R) > 0` by construction, which is exactly PyTorch's sign correction.
pub fn orthogonal(rng: &mut StdRng, rows: usize, cols: usize, gain: f64) -> Vec<f32> {
    // Tall orientation m × k (m ≥ k), stored column by column.
    let (m, k) = if rows >= cols {
        (rows, cols)
    } else {
        (cols, rows)
    };
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(k);
    // PyTorch draws the [rows, cols] matrix row-major and transposes it when rows < cols; the
    // draw order does not matter for the distribution, only for bit-compatibility with torch,
    // which we do not claim.
    let raw: Vec<f64> = (0..m * k).map(|_| StandardNormal.sample(rng)).collect();
    for j in 0..k {
        columns.push((0..m).map(|i| raw[i * k + j]).collect());
    }
    for j in 0..k {
        for p in 0..j {
            let (done, rest) = columns.split_at_mut(j);
            let q = &done[p];
            let v = &mut rest[0];
            let dot: f64 = q.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
            for (vi, qi) in v.iter_mut().zip(q) {
                *vi -= dot * qi;
            }
        }
        let norm = columns[j].iter().map(|x| x * x).sum::<f64>().sqrt();
        for x in &mut columns[j] {
            *x /= norm;
        }
    }
    let mut out = vec![0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            // Tall matrix element (i, j): if rows ≥ cols it is (r, c); otherwise it is (c, r).
            let value = if rows >= cols {
                columns[c][r]
            } else {
                columns[r][c]
            };
            out[r * cols + c] = (gain * value) as f32;
        }
    }
    out
}

/// rl-starter-files' `init_params` for Linear layers: each output unit's weight row drawn from
/// N(0, 1) and rescaled to unit L2 norm; returned row-major as `[out, in]`.
pub fn row_normalized_normal(rng: &mut StdRng, out_dim: usize, in_dim: usize) -> Vec<f32> {
    let mut w = Vec::with_capacity(out_dim * in_dim);
    for _ in 0..out_dim {
        let row: Vec<f64> = (0..in_dim).map(|_| StandardNormal.sample(rng)).collect();
        let norm = row.iter().map(|x| x * x).sum::<f64>().sqrt();
        w.extend(row.iter().map(|x| (x / norm) as f32));
    }
    w
}

/// Transposes a row-major `[rows, cols]` matrix into `[cols, rows]` (PyTorch `[out, in]` to Burn's
/// `[in, out]` Linear layout, burn.md G11).
pub fn transpose(m: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let mut t = vec![0f32; m.len()];
    for r in 0..rows {
        for c in 0..cols {
            t[c * rows + r] = m[r * cols + c];
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn gram(m: &[f32], rows: usize, cols: usize, by_rows: bool) -> f64 {
        // Max deviation of the Gram matrix of rows (or columns) from the identity.
        let n = if by_rows { rows } else { cols };
        let len = if by_rows { cols } else { rows };
        let at = |i: usize, t: usize| if by_rows { m[i * cols + t] } else { m[t * cols + i] } as f64;
        let mut worst: f64 = 0.0;
        for a in 0..n {
            for b in 0..n {
                let dot: f64 = (0..len).map(|t| at(a, t) * at(b, t)).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                worst = worst.max((dot - want).abs());
            }
        }
        worst
    }

    #[test]
    fn orthogonal_wide_has_orthonormal_rows_and_tall_orthonormal_columns() {
        let mut rng = StdRng::seed_from_u64(3);
        let wide = orthogonal(&mut rng, 5, 64, 1.0);
        assert!(gram(&wide, 5, 64, true) < 1e-5);
        let tall = orthogonal(&mut rng, 64, 7, 1.0);
        assert!(gram(&tall, 64, 7, false) < 1e-5);
        let square = orthogonal(&mut rng, 16, 16, 2f64.sqrt());
        let norm0: f64 = square[..16].iter().map(|x| (*x as f64).powi(2)).sum();
        assert!(
            (norm0 - 2.0).abs() < 1e-5,
            "gain scales every row to norm sqrt(2): {norm0}"
        );
    }

    #[test]
    fn xavier_bound_and_spread() {
        let mut rng = StdRng::seed_from_u64(1);
        let w = xavier_uniform(&mut rng, 20_000, 16 * 9, 32 * 9, 1.0);
        let bound = (6.0f64 / (48.0 * 9.0)).sqrt() as f32;
        assert!(w.iter().all(|x| x.abs() <= bound));
        // Variance of U(-b, b) is b²/3.
        let var = w.iter().map(|x| (*x as f64).powi(2)).sum::<f64>() / w.len() as f64;
        let want = (bound as f64).powi(2) / 3.0;
        assert!((var - want).abs() / want < 0.05, "var {var} vs {want}");
    }

    #[test]
    fn row_normalized_rows_have_unit_norm() {
        let mut rng = StdRng::seed_from_u64(2);
        let w = row_normalized_normal(&mut rng, 4, 9);
        for r in 0..4 {
            let n: f32 = w[r * 9..(r + 1) * 9].iter().map(|x| x * x).sum();
            assert!((n - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn transpose_round_trip() {
        let m: Vec<f32> = (0..6).map(|x| x as f32).collect();
        let t = transpose(&m, 2, 3);
        assert_eq!(t, vec![0.0, 3.0, 1.0, 4.0, 2.0, 5.0]);
        assert_eq!(transpose(&t, 3, 2), m);
    }
}
