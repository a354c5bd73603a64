//! Channels-last (NHWC) convolution and max-pooling for small inputs, written as im2col + one
//! matmul so that both passes run on the backend's gemm.
//!
//! Why: the rl-starter-files CNN ([`crate::MinigridCnn`]) convolves 7×7 MiniGrid images with
//! 2×2 kernels. On such tiny planes Burn-flex's conv kernels (a per-`(batch, c_out, c_in)`
//! plane loop for few input channels, `conv_transpose` for the input gradient) spent about half
//! of a PPO update in loop overhead (profiled with `perf` on `benches/train_sps.rs`). The same
//! convolution as `k²` shifted slices concatenated on the channel axis and multiplied by a
//! `[k²·C_in, C_out]` matrix is mathematically identical (only the float summation order
//! differs), is differentiated by autodiff through `slice`/`cat`/`matmul`, and works on every
//! backend.
//!
//! Equations (valid padding, stride 1, `x: [B, H, W, C]`, `H' = H − k + 1`, `W' = W − k + 1`):
//! `patches[b, y, x, (ky·k + kx)·C + c] = x[b, y + ky, x + kx, c]` and
//! `y[b, y, x, o] = bias[o] + Σ_j patches[b, y, x, j] · weight[j, o]`, where
//! `weight[(ky·k + kx)·C + c, o] = w_torch[o, c, ky, kx]` (PyTorch's `[out, in, kh, kw]`).

use burn::module::Param;
use burn::prelude::*;

/// A valid (unpadded), stride-1, `k×k` convolution with bias on NHWC tensors.
#[derive(Module, Debug)]
pub struct PatchConv2d {
    /// `[k·k·C_in, C_out]`, rows ordered `(ky, kx, c_in)`.
    pub(crate) weight: Param<Tensor<2>>,
    /// `[C_out]`.
    pub(crate) bias: Param<Tensor<1>>,
    #[module(skip)]
    kernel: usize,
}

impl PatchConv2d {
    /// Builds the layer from weights in PyTorch's layout `[c_out, c_in, k, k]` (row-major) and a
    /// `[c_out]` bias, so that a PyTorch-initialised conv gives the same function.
    ///
    /// # Panics
    /// If `weight.len() != c_out·c_in·k·k` or `bias.len() != c_out`.
    pub fn from_torch_layout(
        weight: &[f32],
        bias: Vec<f32>,
        c_in: usize,
        c_out: usize,
        kernel: usize,
        device: &Device,
    ) -> Self {
        let k = kernel;
        assert_eq!(weight.len(), c_out * c_in * k * k, "conv weight length");
        assert_eq!(bias.len(), c_out, "conv bias length");
        let mut w = vec![0f32; weight.len()];
        for o in 0..c_out {
            for c in 0..c_in {
                for ky in 0..k {
                    for kx in 0..k {
                        w[((ky * k + kx) * c_in + c) * c_out + o] =
                            weight[((o * c_in + c) * k + ky) * k + kx];
                    }
                }
            }
        }
        Self {
            weight: Param::from_data(TensorData::new(w, [k * k * c_in, c_out]), device),
            bias: Param::from_data(TensorData::new(bias, [c_out]), device),
            kernel,
        }
    }

    /// The convolution followed by a 2×2 max-pool (stride 2, floor mode) and the bias, on input
    /// already unfolded and grouped by pool-window offset ([`im2col_pool_windows`]): one matmul
    /// per window offset `(dy, dx)`, then three elementwise `max_pair`s. No slicing of tracked
    /// tensors, so the backward pass has no scatter or zero-filled slice gradients.
    ///
    /// `pool(conv(x) + b) = pool(conv(x)) + b` exactly (a per-channel constant commutes with max),
    /// so this equals `max_pool_2x2(self.forward(x))`. Ties go to the first element of the
    /// window in row-major order, like PyTorch.
    ///
    /// # Shapes
    /// `windows: [4·B, PH, PW, k·k·C_in]` (blocks of `B` rows for offsets (0,0), (0,1), (1,0),
    /// (1,1)) `-> [B, PH, PW, C_out]`
    pub fn forward_pooled(&self, windows: Tensor<4>) -> Tensor<4> {
        let [four_b, ph, pw, kkc] = windows.dims();
        let b = four_b / 4;
        let c_out = self.weight.dims()[1];
        let offset = |j: usize| {
            windows
                .clone()
                .slice([j * b..(j + 1) * b, 0..ph, 0..pw, 0..kkc])
                .reshape([b * ph * pw, kkc])
                .matmul(self.weight.val()) // [B·PH·PW, O]
        };
        let top = offset(0).max_pair(offset(1)); // row dy = 0: max over dx
        let bottom = offset(2).max_pair(offset(3)); // row dy = 1
        let pooled = top.max_pair(bottom) + self.bias.val().unsqueeze::<2>(); // [B·PH·PW, O]
        pooled.reshape([b, ph, pw, c_out])
    }

    /// # Shapes
    /// `x: [B, H, W, C_in] -> [B, H − k + 1, W − k + 1, C_out]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let [b, h, w, c] = x.dims();
        let k = self.kernel;
        let (oh, ow) = (h + 1 - k, w + 1 - k);
        let [kkc, c_out] = self.weight.dims();
        debug_assert_eq!(kkc, k * k * c, "input channels");
        let patches = if oh == 1 && ow == 1 {
            // The kernel covers the whole input: the patch is the row-major (y, x, c) image.
            x.reshape([b, kkc]) // [B, k·k·C]
        } else {
            let shifted: Vec<Tensor<4>> = (0..k * k)
                .map(|j| {
                    let (ky, kx) = (j / k, j % k);
                    x.clone().slice([0..b, ky..ky + oh, kx..kx + ow, 0..c]) // [B, H', W', C]
                })
                .collect();
            Tensor::cat(shifted, 3).reshape([b * oh * ow, kkc]) // [B·H'·W', k·k·C]
        };
        let y = patches.matmul(self.weight.val()) + self.bias.val().unsqueeze::<2>(); // [B·H'·W', O]
        y.reshape([b, oh, ow, c_out])
    }
}

/// 2×2 max-pool with stride 2 on NHWC tensors, floor mode (PyTorch `MaxPool2d(2)`: a trailing odd
/// row or column is dropped).
///
/// `y[b, i, j, c] = max(x[b, 2i, 2j, c], x[b, 2i, 2j+1, c], x[b, 2i+1, 2j, c], x[b, 2i+1, 2j+1, c])`
///
/// Written as two elementwise `max_pair`s of strided slices (columns, then rows), not `max_dim`:
/// flex's arg-max reduction and the scatter in its backward cost more than a whole small conv.
/// Ties go to the first element in row-major window order, like PyTorch's gradient. (The
/// rl-starter CNN fuses its pool into [`PatchConv2d::forward_pooled`] instead.)
///
/// # Shapes
/// `x: [B, H, W, C] -> [B, ⌊H/2⌋, ⌊W/2⌋, C]`
pub fn max_pool_2x2(x: Tensor<4>) -> Tensor<4> {
    let [b, h, w, c] = x.dims();
    let (oh, ow) = (h / 2, w / 2);
    let x = if h % 2 == 1 || w % 2 == 1 {
        x.slice([0..b, 0..2 * oh, 0..2 * ow, 0..c])
    } else {
        x
    };
    let x = x.reshape([b * oh, 2, ow, 2, c]); // [B·H/2, dy, W/2, dx, C]
    let r = b * oh;
    let left = x.clone().slice([0..r, 0..2, 0..ow, 0..1, 0..c]);
    let right = x.slice([0..r, 0..2, 0..ow, 1..2, 0..c]);
    let cols = left.max_pair(right); // [B·H/2, 2, W/2, 1, C]
    let top = cols.clone().slice([0..r, 0..1, 0..ow, 0..1, 0..c]);
    let bottom = cols.slice([0..r, 1..2, 0..ow, 0..1, 0..c]);
    top.max_pair(bottom).reshape([b, oh, ow, c])
}

/// im2col of `batch` u8 HWC images for a valid stride-1 `k×k` convolution followed by a 2×2
/// max-pool (floor mode), times `scale`, grouped by pool-window offset `j = 2·dy + dx`:
/// `out[j·B + b, i, l, (ky·k + kx)·C + c] = scale · img[b, 2i + dy + ky, 2l + dx + kx, c]`, shape
/// `[4·B, PH, PW, k·k·C]` with `PH = ⌊(H−k+1)/2⌋`, `PW = ⌊(W−k+1)/2⌋` (row-major). The input of
/// [`PatchConv2d::forward_pooled`].
///
/// # Panics
/// If `obs.len() != batch·H·W·C` or the image is smaller than `(k+1)×(k+1)`.
pub fn im2col_pool_windows(
    obs: &[u8],
    batch: usize,
    hwc: [usize; 3],
    k: usize,
    scale: f32,
) -> Vec<f32> {
    let [h, w, c] = hwc;
    assert_eq!(
        obs.len(),
        batch * h * w * c,
        "im2col_pool_windows: obs length"
    );
    assert!(
        k >= 1 && k < h && k < w,
        "im2col_pool_windows: kernel {k} too big for {h}x{w}"
    );
    let (ph, pw) = ((h + 1 - k) / 2, (w + 1 - k) / 2);
    let mut out = Vec::with_capacity(4 * batch * ph * pw * k * k * c);
    for (dy, dx) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
        for img in obs.chunks_exact(h * w * c) {
            for i in 0..ph {
                for l in 0..pw {
                    let (y, x) = (2 * i + dy, 2 * l + dx);
                    for ky in 0..k {
                        let row = &img[((y + ky) * w + x) * c..((y + ky) * w + x + k) * c];
                        out.extend(row.iter().map(|&v| v as f32 * scale));
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::module::Param as P;
    use burn::nn::conv::Conv2dConfig;
    use burn::nn::pool::MaxPool2dConfig;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_into_vec_as::<f32>().expect("f32 data")
    }

    fn random(n: usize, seed: u64) -> Vec<f32> {
        let mut rng = StdRng::seed_from_u64(seed);
        (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect()
    }

    fn assert_close(a: &[f32], b: &[f32], what: &str) {
        assert_eq!(a.len(), b.len(), "{what}: lengths");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                (x - y).abs() <= 1e-5 * (1.0 + x.abs()),
                "{what}[{i}]: {x} vs {y}"
            );
        }
    }

    /// Patch conv on NHWC == Burn's Conv2d on NCHW, forward and all three gradients.
    fn check_against_burn_conv(b: usize, hw: [usize; 2], c_in: usize, c_out: usize, k: usize) {
        let dev = Device::flex().autodiff();
        let [h, w] = hw;
        let wt = random(c_out * c_in * k * k, 1);
        let bias = random(c_out, 2);
        let x = random(b * c_in * h * w, 3); // NCHW
        let mut reference = Conv2dConfig::new([c_in, c_out], [k, k]).init(&dev);
        reference.weight = P::from_data(TensorData::new(wt.clone(), [c_out, c_in, k, k]), &dev);
        reference.bias = Some(P::from_data(TensorData::new(bias.clone(), [c_out]), &dev));
        let ours = PatchConv2d::from_torch_layout(&wt, bias, c_in, c_out, k, &dev);

        let x_ref = Tensor::<4>::from_data(TensorData::new(x.clone(), [b, c_in, h, w]), &dev)
            .require_grad();
        let x_ours = Tensor::<4>::from_data(TensorData::new(x, [b, c_in, h, w]), &dev)
            .permute([0, 2, 3, 1])
            .require_grad();
        let y_ref = reference.forward(x_ref.clone()); // [B, O, H', W']
        let y_ours = ours.forward(x_ours.clone()).permute([0, 3, 1, 2]); // [B, O, H', W']
        assert_close(&floats(y_ours.clone()), &floats(y_ref.clone()), "forward");

        // A non-uniform upstream gradient: d/dy of Σ y·g.
        let g = Tensor::<4>::from_data(
            TensorData::new(random(y_ref.dims().iter().product(), 4), y_ref.dims()),
            &dev,
        );
        let gr = (y_ref * g.clone()).sum().backward();
        let go = (y_ours * g).sum().backward();
        let dx_ref = floats(x_ref.grad(&gr).expect("dx"));
        let dx_ours = floats(x_ours.grad(&go).expect("dx").permute([0, 3, 1, 2]));
        assert_close(&dx_ours, &dx_ref, "input grad");
        let db_ref = floats(
            reference
                .bias
                .as_ref()
                .expect("bias")
                .val()
                .grad(&gr)
                .expect("db"),
        );
        assert_close(
            &floats(ours.bias.val().grad(&go).expect("db")),
            &db_ref,
            "bias grad",
        );
        // Our weight gradient, permuted back to PyTorch's layout.
        let dw_ours = floats(ours.weight.val().grad(&go).expect("dw"));
        let dw_ref = floats(reference.weight.val().grad(&gr).expect("dw"));
        let mut dw_torch = vec![0f32; dw_ours.len()];
        for o in 0..c_out {
            for c in 0..c_in {
                for j in 0..k * k {
                    dw_torch[(o * c_in + c) * k * k + j] = dw_ours[(j * c_in + c) * c_out + o];
                }
            }
        }
        assert_close(&dw_torch, &dw_ref, "weight grad");
    }

    #[test]
    fn patch_conv_equals_burn_conv_forward_and_backward() {
        check_against_burn_conv(3, [7, 7], 3, 16, 2); // rl-starter conv 1
        check_against_burn_conv(2, [3, 3], 16, 32, 2); // conv 2
        check_against_burn_conv(2, [2, 2], 32, 64, 2); // conv 3: kernel covers the input
        check_against_burn_conv(2, [5, 6], 4, 3, 3); // odd sizes, k = 3
    }

    #[test]
    fn pooled_window_conv_equals_conv_then_pool_forward_and_backward() {
        let dev = Device::flex().autodiff();
        // 7×7 (the MiniGrid view) and an odd conv output (6×5 → floor drops a column).
        for (b, hwc) in [(3, [7, 7, 3]), (2, [7, 6, 2])] {
            let [h, w, c] = hwc;
            let obs: Vec<u8> = (0..b * h * w * c).map(|i| (i * 13 % 17) as u8).collect();
            let wt = random(8 * c * 4, 5);
            let ours = PatchConv2d::from_torch_layout(&wt, random(8, 6), c, 8, 2, &dev);
            let reference = PatchConv2d::from_torch_layout(&wt, random(8, 6), c, 8, 2, &dev);
            let x = Tensor::<4>::from_data(
                TensorData::new(obs.iter().map(|&v| v as f32 * 0.5).collect(), [b, h, w, c]),
                &dev,
            );
            let (ph, pw) = (h.saturating_sub(1) / 2, w.saturating_sub(1) / 2);
            let windows = Tensor::<4>::from_data(
                TensorData::new(
                    im2col_pool_windows(&obs, b, hwc, 2, 0.5),
                    [4 * b, ph, pw, 4 * c],
                ),
                &dev,
            );
            let want = max_pool_2x2(reference.forward(x));
            let got = ours.forward_pooled(windows);
            assert_eq!(got.dims(), want.dims());
            assert_close(&floats(got.clone()), &floats(want.clone()), "forward");
            let g = Tensor::<4>::from_data(
                TensorData::new(random(want.dims().iter().product(), 8), want.dims()),
                &dev,
            );
            let gw = (want * g.clone()).sum().backward();
            let go = (got * g).sum().backward();
            let grad = |conv: &PatchConv2d, grads| {
                (
                    floats(conv.weight.val().grad(grads).expect("dw")),
                    floats(conv.bias.val().grad(grads).expect("db")),
                )
            };
            let (dw_o, db_o) = grad(&ours, &go);
            let (dw_r, db_r) = grad(&reference, &gw);
            assert_close(&dw_o, &dw_r, "weight grad");
            assert_close(&db_o, &db_r, "bias grad");
        }
    }

    #[test]
    fn max_pool_2x2_equals_burn_max_pool_forward_and_backward() {
        let dev = Device::flex().autodiff();
        for (b, h, w, c) in [(2, 6, 6, 16), (1, 5, 7, 3), (3, 8, 4, 1)] {
            let x = random(b * c * h * w, 7);
            let x_ref = Tensor::<4>::from_data(TensorData::new(x.clone(), [b, c, h, w]), &dev)
                .require_grad();
            let x_ours = Tensor::<4>::from_data(TensorData::new(x, [b, c, h, w]), &dev)
                .permute([0, 2, 3, 1])
                .require_grad();
            let pool = MaxPool2dConfig::new([2, 2]).with_strides([2, 2]).init();
            let y_ref = pool.forward(x_ref.clone());
            let y_ours = max_pool_2x2(x_ours.clone()).permute([0, 3, 1, 2]);
            assert_eq!(y_ref.dims(), y_ours.dims());
            assert_close(
                &floats(y_ours.clone()),
                &floats(y_ref.clone()),
                "pool forward",
            );
            let gr = (y_ref * 3.0).sum().backward();
            let go = (y_ours * 3.0).sum().backward();
            let dx_ours = floats(x_ours.grad(&go).expect("dx").permute([0, 3, 1, 2]));
            assert_close(&dx_ours, &floats(x_ref.grad(&gr).expect("dx")), "pool grad");
        }
    }

    #[test]
    fn max_pool_2x2_ties_send_the_gradient_to_the_first_window_element() {
        // Post-ReLU zeros tie often. One 2×2 window [[0, 5], [5, 0]]: PyTorch routes the gradient to
        // the first maximum in row-major order, (0, 1).
        let dev = Device::flex().autodiff();
        let x = Tensor::<4>::from_data(
            TensorData::new(vec![0f32, 5.0, 5.0, 0.0], [1, 2, 2, 1]),
            &dev,
        )
        .require_grad();
        let g = max_pool_2x2(x.clone()).sum().backward();
        assert_eq!(floats(x.grad(&g).expect("dx")), vec![0.0, 1.0, 0.0, 0.0]);
        let x = Tensor::<4>::from_data(TensorData::new(vec![0f32; 4], [1, 2, 2, 1]), &dev)
            .require_grad();
        let g = max_pool_2x2(x.clone()).sum().backward();
        assert_eq!(floats(x.grad(&g).expect("dx")), vec![1.0, 0.0, 0.0, 0.0]);
    }
}
