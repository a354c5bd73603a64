//! Squeeze-and-excitation (SE) channel attention (algorithms.md §2.1): a building block of
//! hra-apdac's APDAC branches, kept here with the other layers; [`SE_REDUCTION`] is also what
//! [`crate::NetConfig::resolve`] checks an `apdac` channel list against.

use burn::nn::Linear;
use burn::prelude::*;
use burn::tensor::activation::{relu, sigmoid};
use rand::rngs::StdRng;

use crate::layers::{self, Init};

/// SE reduction ratio `r` (§2.1): the bottleneck has `C / r` units (rounded down, as PyTorch's
/// `c // r`).
pub const SE_REDUCTION: usize = 8;

/// Squeeze-and-excitation: mean over H and W → `Linear(C → C/8)` → ReLU → `Linear(C/8 → C)` →
/// sigmoid → scale each channel by its gate. Both Linears have no bias.
#[derive(Module, Debug)]
pub struct SqueezeExcite {
    /// `Linear(C → C/8)`, no bias.
    pub fc1: Linear,
    /// `Linear(C/8 → C)`, no bias.
    pub fc2: Linear,
}

impl SqueezeExcite {
    /// Draws `fc1` then `fc2` with PyTorch's default Linear init `U(±1/sqrt(fan_in))`.
    pub fn new(c: usize, rng: &mut StdRng, device: &Device) -> Self {
        let mid = c / SE_REDUCTION;
        Self {
            fc1: layers::linear_no_bias(c, mid, Init::TorchDefault, rng, device),
            fc2: layers::linear_no_bias(mid, c, Init::TorchDefault, rng, device),
        }
    }

    /// # Shapes
    /// `x: [B, C, H, W] -> [B, C, H, W]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let [b, c, _, _] = x.dims();
        let squeezed = x.clone().flatten::<3>(2, 3).mean_dim(2).reshape([b, c]); // [B, C]
        let z = relu(self.fc1.forward(squeezed)); // [B, C/8]
        let gate = sigmoid(self.fc2.forward(z)).reshape([b, c, 1, 1]); // [B, C, 1, 1]
        x * gate // [B, C, H, W] (gate broadcast over H, W)
    }

    /// [`Self::forward`] on channels-last input.
    ///
    /// # Shapes
    /// `x: [B, H, W, C] -> [B, H, W, C]`
    pub fn forward_nhwc(&self, x: Tensor<4>) -> Tensor<4> {
        let [b, _, _, c] = x.dims();
        let squeezed = x.clone().flatten::<3>(1, 2).mean_dim(1).reshape([b, c]); // [B, C]
        let z = relu(self.fc1.forward(squeezed)); // [B, C/8]
        let gate = sigmoid(self.fc2.forward(z)).reshape([b, 1, 1, c]); // [B, 1, 1, C]
        x * gate
    }
}
