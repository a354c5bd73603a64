//! The rl-starter-files MiniGrid CNN (the PyTorch peer's network), for comparison runs.
//!
//! `conv 2×2 (3→16) → ReLU → max-pool 2×2 → conv 2×2 (16→32) → ReLU → conv 2×2 (32→64) → ReLU →
//! flatten`. On a 7×7 input the embedding is 64. Its actor and critic heads are
//! `Linear(64→64) → tanh → Linear(64→out)` (see [`crate::PolicyHead`] / [`crate::ValueHeads`]).
//!
//! It runs channels-last on [`crate::patch_conv`]: the same function as PyTorch's
//! NCHW `Conv2d` / `MaxPool2d` with the same weights (tested against a Burn `Conv2d` reference),
//! at a fraction of the cost on 7×7 inputs. Its input is the observation already unfolded for the
//! first 2×2 conv and grouped by max-pool window ([`crate::InputLayout::PoolWindowPatches`]), so
//! conv 1 + pool are four matmuls and three elementwise maxima
//! ([`PatchConv2d::forward_pooled`]); its bias and ReLU are applied after the pool, on a 4×
//! smaller tensor (they commute with max exactly). The flatten follows PyTorch's `(c, y, x)`
//! order.

use burn::prelude::*;
use burn::tensor::activation::relu;
use rand::rngs::StdRng;

use crate::layers::{self, Init};
use crate::patch_conv::PatchConv2d;

/// rl-starter-files' `image_conv`.
#[derive(Module, Debug)]
pub struct MinigridCnn {
    conv0: PatchConv2d,
    conv1: PatchConv2d,
    conv2: PatchConv2d,
}

/// Embedding size for an `h × w` input: `((h−1)/2 − 2) · ((w−1)/2 − 2) · 64`, or `None` if the
/// input is too small (needs at least 7×7).
pub fn embedding_size(h: usize, w: usize) -> Option<usize> {
    let oh = (h.checked_sub(1)? / 2).checked_sub(2)?;
    let ow = (w.checked_sub(1)? / 2).checked_sub(2)?;
    (oh > 0 && ow > 0).then_some(oh * ow * 64)
}

/// A 2×2 conv with PyTorch's default init, drawn in PyTorch's layout and order (weight, bias).
fn conv2x2(cin: usize, cout: usize, rng: &mut StdRng, device: &Device) -> PatchConv2d {
    let (w, b) = layers::conv_weights(cin, cout, 2, Init::TorchDefault, rng);
    PatchConv2d::from_torch_layout(&w, b, cin, cout, 2, device)
}

impl MinigridCnn {
    pub(crate) fn new(in_channels: usize, rng: &mut StdRng, device: &Device) -> Self {
        Self {
            conv0: conv2x2(in_channels, 16, rng, device),
            conv1: conv2x2(16, 32, rng, device),
            conv2: conv2x2(32, 64, rng, device),
        }
    }

    /// # Shapes
    /// `windows: [4·B, (H−1)/2, (W−1)/2, 4·C]` (see [`crate::InputLayout::PoolWindowPatches`])
    /// `-> [B, embedding_size(H, W)]`
    pub fn forward(&self, windows: Tensor<4>) -> Tensor<2> {
        // relu(pool(conv + b)) = relu(pool(conv) + b): conv, pool, then bias and ReLU.
        let x = relu(self.conv0.forward_pooled(windows)); // [B, (H−1)/2, (W−1)/2, 16]
        let x = relu(self.conv1.forward(x)); // [B, (H−1)/2−1, .., 32]
        let x = relu(self.conv2.forward(x)); // [B, h, w, 64]
        let [b, h, w, c] = x.dims();
        if h * w == 1 {
            x.reshape([b, c]) // [B, 64]: (c, y, x) and (y, x, c) orders coincide
        } else {
            x.permute([0, 3, 1, 2]).flatten::<2>(1, 3) // [B, 64·h·w] in PyTorch's (c, y, x) order
        }
    }
}
