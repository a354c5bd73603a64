//! The IMPALA CNN trunk exactly as the author runs it (algorithms.md §1.3).

use burn::nn::Linear;
use burn::nn::PaddingConfig2d;
use burn::nn::conv::Conv2d;
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;
use rand::rngs::StdRng;

use crate::layers::{self, Init};
use crate::nhwc_ops;

/// A 3×3 same `Conv2d` of this trunk applied to channels-last input through
/// [`nhwc_ops::conv3x3_same`] (same weights, same function).
///
/// # Shapes
/// `x: [B, H, W, C] -> [B, H, W, O]`
pub fn conv3x3_nhwc(conv: &Conv2d, x: Tensor<4>) -> Tensor<4> {
    let bias = conv.bias.as_ref().expect("the IMPALA convs have a bias");
    nhwc_ops::conv3x3_same(x, conv.weight.val(), bias.val())
}

/// Residual block of §1.3: two 3×3 same convs at the stage's channel count.
///
/// With `relu_skip` (the author's behaviour, a PyTorch in-place-ReLU quirk) the skip carries
/// `relu(x)`: `s = relu(x); y = s + conv1(relu(conv0(s)))`. Without it, the textbook block
/// `y = x + conv1(relu(conv0(relu(x))))`. No activation after the add in either case.
#[derive(Module, Debug)]
pub struct ResBlock {
    pub(crate) conv0: Conv2d,
    pub(crate) conv1: Conv2d,
    #[module(skip)]
    relu_skip: bool,
}

impl ResBlock {
    pub(crate) fn new(c: usize, relu_skip: bool, rng: &mut StdRng, device: &Device) -> Self {
        Self {
            conv0: layers::conv(c, c, 3, 1, Init::XavierZeroBias, rng, device),
            conv1: layers::conv(c, c, 3, 1, Init::XavierZeroBias, rng, device),
            relu_skip,
        }
    }

    /// # Shapes
    /// `x: [B, C, H, W] -> [B, C, H, W]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let s = if self.relu_skip { relu(x) } else { x }; // [B, C, H, W]
        let y = self.conv0.forward(relu(s.clone())); // [B, C, H, W] (relu(relu(x)) = relu(x))
        s + self.conv1.forward(relu(y)) // [B, C, H, W]
    }

    /// [`Self::forward`] on channels-last input through the NHWC kernels.
    ///
    /// # Shapes
    /// `x: [B, H, W, C] -> [B, H, W, C]`
    pub fn forward_nhwc(&self, x: Tensor<4>) -> Tensor<4> {
        let s = if self.relu_skip { relu(x) } else { x };
        let y = conv3x3_nhwc(&self.conv0, relu(s.clone()));
        s + conv3x3_nhwc(&self.conv1, relu(y))
    }
}

/// One IMPALA stage: conv 3×3 same → max-pool 3/2/1 (−∞ padding) → two residual blocks.
#[derive(Module, Debug)]
pub struct ConvSequence {
    pub(crate) conv: Conv2d,
    pub(crate) pool: MaxPool2d,
    pub(crate) res0: ResBlock,
    pub(crate) res1: ResBlock,
}

impl ConvSequence {
    /// A stage `cin → c`: conv 3×3, max-pool 3/2/1, two [`ResBlock`]s, drawn in that order.
    pub fn new(
        cin: usize,
        cout: usize,
        relu_skip: bool,
        rng: &mut StdRng,
        device: &Device,
    ) -> Self {
        Self {
            conv: layers::conv(cin, cout, 3, 1, Init::XavierZeroBias, rng, device),
            // Burn's max-pool pads with −∞ like PyTorch (burn.md G2; tested below).
            pool: MaxPool2dConfig::new([3, 3])
                .with_strides([2, 2])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(),
            res0: ResBlock::new(cout, relu_skip, rng, device),
            res1: ResBlock::new(cout, relu_skip, rng, device),
        }
    }

    /// # Shapes
    /// `x: [B, Cin, H, W] -> [B, Cout, ceil(H/2), ceil(W/2)]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let x = self.conv.forward(x); // [B, Cout, H, W]
        let x = self.pool.forward(x); // [B, Cout, ceil(H/2), ceil(W/2)]
        let x = self.res0.forward(x); // same
        self.res1.forward(x) // same
    }

    /// [`Self::forward`] on channels-last input through the NHWC kernels.
    ///
    /// # Shapes
    /// `x: [B, H, W, Cin] -> [B, ceil(H/2), ceil(W/2), Cout]`
    pub fn forward_nhwc(&self, x: Tensor<4>) -> Tensor<4> {
        let bias = self
            .conv
            .bias
            .as_ref()
            .expect("the IMPALA convs have a bias");
        // conv + pool fused: [B, ceil(H/2), ceil(W/2), Cout]
        let x = nhwc_ops::conv3x3_same_max_pool(x, self.conv.weight.val(), bias.val());
        let x = self.res0.forward_nhwc(x);
        self.res1.forward_nhwc(x)
    }
}

/// IMPALA trunk: stages → flatten (C, H, W order) → ReLU → Linear(→hidden) → ReLU.
#[derive(Module, Debug)]
pub struct ImpalaTrunk {
    pub(crate) stages: Vec<ConvSequence>,
    pub(crate) fc: Linear,
}

/// Spatial size after one stage: `floor((h + 2·1 − 3) / 2) + 1 = ceil(h / 2)`.
pub fn stage_out(h: usize) -> usize {
    h.div_ceil(2)
}

impl ImpalaTrunk {
    pub(crate) fn new(
        in_channels: usize,
        hw: [usize; 2],
        channels: &[usize],
        hidden: usize,
        relu_skip: bool,
        rng: &mut StdRng,
        device: &Device,
    ) -> Self {
        let mut cin = in_channels;
        let [mut h, mut w] = hw;
        let mut stages = Vec::with_capacity(channels.len());
        for &c in channels {
            stages.push(ConvSequence::new(cin, c, relu_skip, rng, device));
            cin = c;
            h = stage_out(h);
            w = stage_out(w);
        }
        let flat = cin * h * w;
        // fc: orthogonal, gain √2, bias 0 (§1.3).
        let fc = layers::linear(flat, hidden, Init::Orthogonal(2f64.sqrt()), rng, device);
        Self { stages, fc }
    }

    /// # Shapes
    /// `x: [B, C, H, W] -> [B, hidden]`
    ///
    /// On flex and ndarray the stages run channels-last through [`nhwc_ops`] (the same function
    /// with hand-written kernels, docs/performance.md); elsewhere through Burn's modules.
    pub fn forward(&self, mut x: Tensor<4>) -> Tensor<2> {
        if nhwc_ops::enabled_on(&x.device()) {
            let mut y = x.permute([0, 2, 3, 1]); // [B, H, W, C]
            for stage in &self.stages {
                y = stage.forward_nhwc(y); // [B, h_i, w_i, c_i]
            }
            x = y.permute([0, 3, 1, 2]); // [B, C, h, w] for PyTorch's flatten order
        } else {
            for stage in &self.stages {
                x = stage.forward(x); // [B, c_i, h_i, w_i]
            }
        }
        let x = relu(x.flatten::<2>(1, 3)); // [B, C·h·w], channel-major like PyTorch
        relu(self.fc.forward(x)) // [B, hidden]
    }
}
