//! The rl-starter-files MiniGrid CNN (the PyTorch peer's network), for comparison runs.
//!
//! `conv 2×2 (3→16) → ReLU → max-pool 2×2 → conv 2×2 (16→32) → ReLU → conv 2×2 (32→64) → ReLU →
//! flatten`. On a 7×7 input the embedding is 64. Its actor and critic heads are
//! `Linear(64→64) → tanh → Linear(64→out)` (see [`crate::PolicyHead`] / [`crate::ValueHeads`]).

use burn::nn::conv::Conv2d;
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;
use rand::rngs::StdRng;

use crate::layers::{self, Init};

/// rl-starter-files' `image_conv`.
#[derive(Module, Debug)]
pub struct MinigridCnn {
    conv0: Conv2d,
    pool: MaxPool2d,
    conv1: Conv2d,
    conv2: Conv2d,
}

/// Embedding size for an `h × w` input: `((h−1)/2 − 2) · ((w−1)/2 − 2) · 64`, or `None` if the
/// input is too small (needs at least 7×7).
pub fn embedding_size(h: usize, w: usize) -> Option<usize> {
    let oh = (h.checked_sub(1)? / 2).checked_sub(2)?;
    let ow = (w.checked_sub(1)? / 2).checked_sub(2)?;
    (oh > 0 && ow > 0).then_some(oh * ow * 64)
}

impl MinigridCnn {
    pub(crate) fn new(in_channels: usize, rng: &mut StdRng, device: &Device) -> Self {
        Self {
            conv0: layers::conv(in_channels, 16, 2, 0, Init::TorchDefault, rng, device),
            pool: MaxPool2dConfig::new([2, 2]).with_strides([2, 2]).init(),
            conv1: layers::conv(16, 32, 2, 0, Init::TorchDefault, rng, device),
            conv2: layers::conv(32, 64, 2, 0, Init::TorchDefault, rng, device),
        }
    }

    /// # Shapes
    /// `x: [B, C, H, W] -> [B, embedding_size(H, W)]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let x = relu(self.conv0.forward(x)); // [B, 16, H−1, W−1]
        let x = self.pool.forward(x); // [B, 16, (H−1)/2, (W−1)/2]
        let x = relu(self.conv1.forward(x)); // [B, 32, (H−1)/2−1, ..]
        let x = relu(self.conv2.forward(x)); // [B, 64, (H−1)/2−2, ..]
        x.flatten::<2>(1, 3) // [B, 64·h·w]
    }
}
