//! The APDAC network (algorithms.md §2.1; HRA on APDAC: §2.3): IMPALA stages 1–2 shared, then a
//! value branch and a policy branch, each a third IMPALA-like stage with squeeze-and-excitation
//! (SE) attention and its own fc layer, with no weight sharing between the branches.
//!
//! ```text
//! obs [B,C,H,W] ─ stage 1 ─ stage 2 ─┬─ value branch  → feature_v [B,hidden] → critic Linear(→ n_γ)
//!                                    └─ policy branch → feature_p [B,hidden] → actor  Linear(→ A)
//! branch: SE → conv 3×3 → max-pool 3/2/1 → SE → attention res block ×2 → flatten → ReLU → fc → ReLU
//! ```
//!
//! The critic and actor Linears live in [`ValueHeads`] / [`PolicyHead`] like the other trunks'
//! heads; [`ApdacTrunk`] returns the two branch features. [`Trunk`] is the [`TrunkModule`] the
//! trainer is instantiated with (`hra_ppo::Trainer<hra_apdac::Trunk>`); the layers, the IMPALA
//! stages, the SE block and the NHWC kernels are hra-nets' building blocks.
//!
//! Initialisation (§2.1): convolutions Xavier uniform with zero bias, the branch fcs orthogonal
//! √2, critic orthogonal 1, actor orthogonal 0.01 (all as §1.3); the SE Linears (no bias) keep
//! PyTorch's default `U(±1/sqrt(fan_in))`.
//!
//! **Order of the RNG draws** (the author's module construction order in `ResNetBaseWithAttn`,
//! then `APDACnet`): stage 1, stage 2, the *value* branch (SE fc1, fc2; conv; SE; res block 0:
//! conv0, conv1, SE; res block 1), the *policy* branch (same order), the value fc, the policy fc,
//! then (in [`Trunk`]'s [`TrunkModule::init`]) the critic and the actor. PyTorch re-draws the
//! convolutions afterwards in `apply_init_`, so its stream is not reproduced bit for bit (we never
//! claim that); what matters is that the weights are a pure function of the seed.

use burn::nn::Linear;
use burn::nn::PaddingConfig2d;
use burn::nn::conv::Conv2d;
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;
use hra_nets::impala::{ConvSequence, conv3x3_nhwc, stage_out};
use hra_nets::layers::{self, Init};
use hra_nets::nhwc_ops;
use hra_nets::squeeze_excite::SqueezeExcite;
use hra_nets::{
    Arch, InputLayout, NetError, NetField, PolicyHead, ResolvedNet, TrunkModule, ValueHeads,
    linear_heads,
};
use rand::rngs::StdRng;

/// Residual block with attention (§2.1 step 5): [`hra_nets::impala::ResBlock`] with an SE on the
/// residual branch before the add.
///
/// With `relu_skip` (the author's in-place-ReLU quirk, §1.3): `s = relu(x); u = SE(conv1(relu(
/// conv0(s)))); y = s + u`. Without it: `s = x; u = SE(conv1(relu(conv0(relu(x))))); y = s + u`.
#[derive(Module, Debug)]
pub struct AttnResBlock {
    pub(crate) conv0: Conv2d,
    pub(crate) conv1: Conv2d,
    pub(crate) se: SqueezeExcite,
    #[module(skip)]
    relu_skip: bool,
}

impl AttnResBlock {
    /// Draws `conv0`, `conv1`, then the SE (the author's constructor order).
    pub(crate) fn new(c: usize, relu_skip: bool, rng: &mut StdRng, device: &Device) -> Self {
        Self {
            conv0: layers::conv(c, c, 3, 1, Init::XavierZeroBias, rng, device),
            conv1: layers::conv(c, c, 3, 1, Init::XavierZeroBias, rng, device),
            se: SqueezeExcite::new(c, rng, device),
            relu_skip,
        }
    }

    /// # Shapes
    /// `x: [B, C, H, W] -> [B, C, H, W]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let s = if self.relu_skip { relu(x) } else { x }; // [B, C, H, W]
        let y = self.conv0.forward(relu(s.clone())); // [B, C, H, W] (relu(relu(x)) = relu(x))
        let u = self.se.forward(self.conv1.forward(relu(y))); // [B, C, H, W]
        s + u
    }

    /// [`Self::forward`] on channels-last input through the NHWC kernels.
    ///
    /// # Shapes
    /// `x: [B, H, W, C] -> [B, H, W, C]`
    pub fn forward_nhwc(&self, x: Tensor<4>) -> Tensor<4> {
        let s = if self.relu_skip { relu(x) } else { x };
        let y = conv3x3_nhwc(&self.conv0, relu(s.clone()));
        s + self.se.forward_nhwc(conv3x3_nhwc(&self.conv1, relu(y)))
    }
}

/// One APDAC branch (§2.1): SE on the input → conv 3×3 same `Cin → C` → max-pool 3/2/1 (−∞
/// padding) → SE → two [`AttnResBlock`]s → flatten (C, H, W order) → ReLU → `Linear(→ hidden)`
/// (orthogonal √2, bias 0) → ReLU.
#[derive(Module, Debug)]
pub struct ApdacBranch {
    pub(crate) se_in: SqueezeExcite,
    pub(crate) conv: Conv2d,
    pub(crate) pool: MaxPool2d,
    pub(crate) se_pool: SqueezeExcite,
    pub(crate) res0: AttnResBlock,
    pub(crate) res1: AttnResBlock,
    pub(crate) fc: Linear,
}

/// A branch without its fc: the author draws both branches' convolutions before either fc.
struct BranchBody {
    se_in: SqueezeExcite,
    conv: Conv2d,
    se_pool: SqueezeExcite,
    res0: AttnResBlock,
    res1: AttnResBlock,
}

impl BranchBody {
    fn new(cin: usize, c: usize, relu_skip: bool, rng: &mut StdRng, device: &Device) -> Self {
        Self {
            se_in: SqueezeExcite::new(cin, rng, device),
            conv: layers::conv(cin, c, 3, 1, Init::XavierZeroBias, rng, device),
            se_pool: SqueezeExcite::new(c, rng, device),
            res0: AttnResBlock::new(c, relu_skip, rng, device),
            res1: AttnResBlock::new(c, relu_skip, rng, device),
        }
    }

    fn with_fc(self, fc: Linear) -> ApdacBranch {
        ApdacBranch {
            se_in: self.se_in,
            conv: self.conv,
            // Burn's max-pool pads with −∞ like PyTorch (burn.md G2), as in the IMPALA stages.
            pool: MaxPool2dConfig::new([3, 3])
                .with_strides([2, 2])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(),
            se_pool: self.se_pool,
            res0: self.res0,
            res1: self.res1,
            fc,
        }
    }
}

impl ApdacBranch {
    /// # Shapes
    /// `x: [B, Cin, h, w] -> [B, hidden]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let x = self.se_in.forward(x); // [B, Cin, h, w]
        let x = self.conv.forward(x); // [B, C, h, w]
        let x = self.pool.forward(x); // [B, C, ceil(h/2), ceil(w/2)]
        let x = self.se_pool.forward(x); // same
        let x = self.res0.forward(x); // same
        let x = self.res1.forward(x); // same
        let x = relu(x.flatten::<2>(1, 3)); // [B, C·h'·w'], channel-major like PyTorch
        relu(self.fc.forward(x)) // [B, hidden]
    }

    /// [`Self::forward`] on channels-last input through the NHWC kernels (conv and pool fused).
    ///
    /// # Shapes
    /// `x: [B, h, w, Cin] -> [B, hidden]`
    pub fn forward_nhwc(&self, x: Tensor<4>) -> Tensor<2> {
        let x = self.se_in.forward_nhwc(x);
        let bias = self
            .conv
            .bias
            .as_ref()
            .expect("the APDAC convs have a bias");
        let x = nhwc_ops::conv3x3_same_max_pool(x, self.conv.weight.val(), bias.val());
        let x = self.se_pool.forward_nhwc(x);
        let x = self.res0.forward_nhwc(x);
        let x = self.res1.forward_nhwc(x); // [B, h', w', C]
        let x = relu(x.permute([0, 3, 1, 2]).flatten::<2>(1, 3)); // PyTorch's (C, h, w) order
        relu(self.fc.forward(x)) // [B, hidden]
    }
}

/// The APDAC body: two shared IMPALA stages ([`ConvSequence`]), then the value and the policy
/// [`ApdacBranch`].
#[derive(Module, Debug)]
pub struct ApdacTrunk {
    pub(crate) stages: Vec<ConvSequence>,
    pub(crate) value: ApdacBranch,
    pub(crate) policy: ApdacBranch,
}

/// Size of a branch's flattened output for an `[h, w]` observation and branch channels `c`:
/// three halvings (`ceil`), e.g. `32·8·8 = 2048` for 64×64, `32·7·7 = 1568` for 56×56.
pub fn flat_size(hw: [usize; 2], c: usize) -> usize {
    let [h, w] = hw.map(|s| stage_out(stage_out(stage_out(s))));
    c * h * w
}

impl ApdacTrunk {
    /// `channels = [c1, c2, c3]`: stages 1–2 get `c1`, `c2`, both branches `c3` (author
    /// `[16, 32, 32]`). Draw order: see the module docs.
    pub(crate) fn new(
        in_channels: usize,
        hw: [usize; 2],
        channels: [usize; 3],
        hidden: usize,
        relu_skip: bool,
        rng: &mut StdRng,
        device: &Device,
    ) -> Self {
        let [c1, c2, c3] = channels;
        let stages = vec![
            ConvSequence::new(in_channels, c1, relu_skip, rng, device),
            ConvSequence::new(c1, c2, relu_skip, rng, device),
        ];
        // Value branch before the policy branch, both before the fcs: `layer3v`, `layer3p`, `fcv`,
        // `fcp` in the author's constructor.
        let value = BranchBody::new(c2, c3, relu_skip, rng, device);
        let policy = BranchBody::new(c2, c3, relu_skip, rng, device);
        let flat = flat_size(hw, c3);
        let fc_v = layers::linear(flat, hidden, Init::Orthogonal(2f64.sqrt()), rng, device);
        let fc_p = layers::linear(flat, hidden, Init::Orthogonal(2f64.sqrt()), rng, device);
        Self {
            stages,
            value: value.with_fc(fc_v),
            policy: policy.with_fc(fc_p),
        }
    }

    /// The shared stages' output.
    ///
    /// # Shapes
    /// `x: [B, C, H, W] -> [B, c2, ceil(ceil(H/2)/2), ceil(ceil(W/2)/2)]`
    pub fn shared(&self, mut x: Tensor<4>) -> Tensor<4> {
        for stage in &self.stages {
            x = stage.forward(x);
        }
        x
    }

    /// The policy branch's feature alone (the value branch is not computed).
    ///
    /// # Shapes
    /// `x: [B, C, H, W] -> [B, hidden]`
    pub fn policy_feature(&self, x: Tensor<4>) -> Tensor<2> {
        match self.shared_nhwc(&x) {
            Some(shared) => self.policy.forward_nhwc(shared),
            None => self.policy.forward(self.shared(x)),
        }
    }

    /// The value branch's feature alone (the policy branch is not computed).
    ///
    /// # Shapes
    /// `x: [B, C, H, W] -> [B, hidden]`
    pub fn value_feature(&self, x: Tensor<4>) -> Tensor<2> {
        match self.shared_nhwc(&x) {
            Some(shared) => self.value.forward_nhwc(shared),
            None => self.value.forward(self.shared(x)),
        }
    }

    /// The shared stages' output channels-last, on a device that runs the NHWC kernels
    /// ([`nhwc_ops::enabled_on`]); `None` elsewhere.
    ///
    /// # Shapes
    /// `x: [B, C, H, W] -> [B, H/4, W/4, c2]`
    fn shared_nhwc(&self, x: &Tensor<4>) -> Option<Tensor<4>> {
        if !nhwc_ops::enabled_on(&x.device()) {
            return None;
        }
        let mut y = x.clone().permute([0, 2, 3, 1]);
        for stage in &self.stages {
            y = stage.forward_nhwc(y);
        }
        Some(y)
    }

    /// `(policy feature, value feature)`; the shared stages run once and feed both branches, so
    /// their gradient is the sum of what the two losses send back (§2.1, gradient flow).
    ///
    /// # Shapes
    /// `x: [B, C, H, W] -> ([B, hidden], [B, hidden])`
    pub fn forward(&self, x: Tensor<4>) -> (Tensor<2>, Tensor<2>) {
        if let Some(shared) = self.shared_nhwc(&x) {
            let value = self.value.forward_nhwc(shared.clone()); // [B, hidden]
            return (self.policy.forward_nhwc(shared), value);
        }
        let x = self.shared(x); // [B, c2, H/4, W/4]
        let value = self.value.forward(x.clone()); // [B, hidden]
        let policy = self.policy.forward(x); // [B, hidden]
        (policy, value)
    }
}

/// The trunks hra-apdac builds: the APDAC network alone. An enum of one variant so the record
/// keys of a checkpoint stay `trunk.Apdac.…`, as when the APDAC trunk was a variant of
/// [`hra_nets::Trunk`] (old checkpoints load unchanged).
#[derive(Module, Debug)]
pub enum Trunk {
    /// APDAC: shared stages, then a value and a policy branch.
    Apdac(ApdacTrunk),
}

impl TrunkModule for Trunk {
    fn input_layout(&self) -> InputLayout {
        InputLayout::Nchw
    }

    /// The policy branch's feature (the value branch is not computed).
    fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let Trunk::Apdac(t) = self;
        t.policy_feature(x)
    }

    /// The policy and the value branch's features.
    fn features(&self, x: Tensor<4>) -> (Tensor<2>, Tensor<2>) {
        let Trunk::Apdac(t) = self;
        t.forward(x)
    }

    /// The trunk (shared stages, value branch, policy branch, fc_v, fc_p), then the critic and
    /// the actor ([`linear_heads`]): the author's order (module docs).
    fn init(
        net: &ResolvedNet,
        rng: &mut StdRng,
        device: &Device,
    ) -> Result<(Self, PolicyHead, ValueHeads), NetError> {
        let cfg = net.config();
        if cfg.arch != Arch::Apdac {
            return Err(NetError {
                field: NetField::Arch,
                problem: format!(
                    "hra_apdac::Trunk builds the APDAC network, not {:?}; set net.arch = \"apdac\" \
                     (or build it with hra_nets::Trunk)",
                    cfg.arch
                ),
            });
        }
        let [h, w, c] = net.obs_hwc();
        let channels = <[usize; 3]>::try_from(cfg.channels.as_slice())
            .expect("NetConfig::resolve checked 3 channel counts");
        let trunk = ApdacTrunk::new(c, [h, w], channels, cfg.hidden, cfg.relu_skip, rng, device);
        let (policy, values) =
            linear_heads(cfg.hidden, net.num_actions(), net.num_heads(), rng, device);
        Ok((Trunk::Apdac(trunk), policy, values))
    }
}
