//! Burn modules for hra (docs/algorithms.md §1.3; code map in docs/ARCHITECTURE.md).
//!
//! [`ActorCritic`] = a trunk, a [`PolicyHead`] producing categorical logits, and [`ValueHeads`]
//! producing one value per discount γ_i (HRA: n heads). The trunks ([`Arch`]):
//! - [`ImpalaTrunk`] (§1.3): one feature shared by actor and critic;
//! - the rl-starter-files [`MinigridCnn`]: likewise shared, with 64-unit tanh heads;
//! - [`ApdacTrunk`] (§2.1, §2.3): IMPALA stages 1–2 shared, then a value branch and a policy
//!   branch with squeeze-and-excitation attention ([`apdac`]), each with its own feature, so the
//!   critic sees only the value branch and the actor only the policy branch.
//!
//! Inputs are u8 HWC observations converted once to f32 times a scale, in the trunk's layout
//! ([`ActorCritic::obs_tensor`], [`obs_to_tensor`]).
//!
//! On flex and ndarray the IMPALA and APDAC convolutions and max-pools run channels-last through
//! this crate's own kernels with hand-written backward passes ([`nhwc_kernels`], [`nhwc_ops`];
//! docs/performance.md): the same function as Burn's `Conv2d`/`MaxPool2d`, about 4× faster.
//!
//! All weights are drawn on the host from a seeded RNG ([`init`]), so a model is a pure function of
//! `(config, shapes, seed)` and identical on every backend. Burn 0.22: no backend type parameter;
//! the device (flex / ndarray / wgpu, plain or autodiff) is chosen at run time.

#![deny(missing_docs)]

pub mod apdac;
pub mod impala;
pub mod init;
mod layers;
pub mod minigrid_cnn;
pub mod nhwc_kernels;
pub mod nhwc_ops;
pub mod patch_conv;

use burn::module::Param;
use burn::nn::Linear;
use burn::prelude::*;
use burn::tensor::activation::tanh;
use rand::SeedableRng;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use apdac::ApdacTrunk;
pub use impala::ImpalaTrunk;
pub use minigrid_cnn::MinigridCnn;

use layers::Init;

/// Which trunk the network uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Arch {
    /// IMPALA CNN of §1.3 (any input size; 7×7 symbolic gives a 32-d flatten, 64×64 a 2048-d one).
    Impala,
    /// rl-starter-files MiniGrid CNN with 64-unit tanh heads (the PyTorch peer's network).
    MinigridCnn,
    /// APDAC (§2.1, §2.3): IMPALA stages 1–2 shared, then separate value and policy branches
    /// with SE attention; `channels` must have exactly 3 entries (author `[16, 32, 32]`).
    Apdac,
}

/// Network configuration (the `net` section of a run config).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetConfig {
    /// `"impala"`, `"minigrid-cnn"` or `"apdac"`.
    pub arch: Arch,
    /// IMPALA stage channels (author: `[16, 32, 32]`); for `apdac` exactly 3: stages 1–2, then
    /// both branches; ignored by `minigrid-cnn`.
    pub channels: Vec<usize>,
    /// IMPALA / APDAC feature size after the fc layer(s) (author: 256); ignored by
    /// `minigrid-cnn` (64).
    pub hidden: usize,
    /// The author's in-place-ReLU residual (skip carries relu(x)), §1.3; `true` = faithful.
    pub relu_skip: bool,
    /// Factor applied to the u8 observation: `1/255` for RGB pixels (§1.1), e.g. `0.1` for
    /// MiniGrid's symbolic codes (values 0–10).
    pub obs_scale: f32,
}

impl Default for NetConfig {
    /// The author's IMPALA network on pixels.
    fn default() -> Self {
        Self {
            arch: Arch::Impala,
            channels: vec![16, 32, 32],
            hidden: 256,
            relu_skip: true,
            obs_scale: 1.0 / 255.0,
        }
    }
}

/// A field of [`NetConfig`], or a shape [`NetConfig::resolve`] is given, as errors name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NetField {
    /// [`NetConfig::arch`].
    Arch,
    /// [`NetConfig::channels`].
    Channels,
    /// [`NetConfig::hidden`].
    Hidden,
    /// [`NetConfig::obs_scale`].
    ObsScale,
    /// The number of actions.
    NumActions,
    /// The number of value heads.
    NumHeads,
    /// The observation shape.
    ObsShape,
}

impl NetField {
    /// The field's name (as in [`NetConfig`]'s serde form).
    pub fn name(self) -> &'static str {
        match self {
            Self::Arch => "arch",
            Self::Channels => "channels",
            Self::Hidden => "hidden",
            Self::ObsScale => "obs_scale",
            Self::NumActions => "num_actions",
            Self::NumHeads => "num_heads",
            Self::ObsShape => "obs_shape",
        }
    }
}

impl std::fmt::Display for NetField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Invalid network configuration for the given shapes: which field, what is wrong, the fix.
#[derive(Debug, Error, PartialEq)]
#[error("{field}: {problem}")]
pub struct NetError {
    /// The offending field.
    pub field: NetField,
    /// What is wrong and how to fix it.
    pub problem: String,
}

impl NetError {
    fn new(field: NetField, problem: impl Into<String>) -> Self {
        Self {
            field,
            problem: problem.into(),
        }
    }
}

/// A [`NetConfig`] checked against the shapes it is built for; [`ResolvedNet::init`] builds it.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedNet {
    config: NetConfig,
    obs_hwc: [usize; 3],
    num_actions: usize,
    num_heads: usize,
}

impl NetConfig {
    /// Checks this config against observations of shape `obs_hwc = [H, W, C]`, `num_actions`
    /// logits and `num_heads` value heads.
    ///
    /// # Errors
    /// A [`NetError`] naming the field: a zero size or empty channel list, a non-positive
    /// `obs_scale`, an observation too small for the trunk, or (`apdac`) a channel list that is
    /// not 3 entries or whose SE blocks would have no bottleneck unit.
    pub fn resolve(
        &self,
        obs_hwc: [usize; 3],
        num_actions: usize,
        num_heads: usize,
    ) -> Result<ResolvedNet, NetError> {
        let [h, w, c] = obs_hwc;
        if num_actions == 0 {
            return Err(NetError::new(NetField::NumActions, "must be at least 1"));
        }
        if num_heads == 0 {
            return Err(NetError::new(NetField::NumHeads, "must be at least 1"));
        }
        if c == 0 || h == 0 || w == 0 {
            return Err(NetError::new(
                NetField::ObsShape,
                format!("{h}x{w}x{c} has a zero side"),
            ));
        }
        if !(self.obs_scale > 0.0 && self.obs_scale.is_finite()) {
            return Err(NetError::new(
                NetField::ObsScale,
                format!(
                    "{} must be a positive number (1/255 for pixels, 1 for symbolic codes)",
                    self.obs_scale
                ),
            ));
        }
        match self.arch {
            Arch::Impala => {
                if self.channels.is_empty() || self.channels.contains(&0) {
                    return Err(NetError::new(
                        NetField::Channels,
                        "give at least one positive channel count, e.g. [16, 32, 32]",
                    ));
                }
                if self.hidden == 0 {
                    return Err(NetError::new(
                        NetField::Hidden,
                        "must be at least 1 (author: 256)",
                    ));
                }
            }
            Arch::Apdac => {
                if self.channels.len() != 3 || self.channels.contains(&0) {
                    return Err(NetError::new(
                        NetField::Channels,
                        format!(
                            "`apdac` needs exactly 3 positive channel counts (stage 1, stage 2, \
                             branches), e.g. [16, 32, 32]; got {:?}",
                            self.channels
                        ),
                    ));
                }
                // The SE blocks see stage 2's channels (the branch input) and the branch channels;
                // their bottleneck is C / 8 units, rounded down.
                if self.channels[1] < apdac::SE_REDUCTION || self.channels[2] < apdac::SE_REDUCTION
                {
                    return Err(NetError::new(
                        NetField::Channels,
                        format!(
                            "`apdac`'s SE attention needs at least {r} channels in stage 2 and \
                             in the branches (bottleneck C/{r}); got {:?}, e.g. use [16, 32, 32]",
                            self.channels,
                            r = apdac::SE_REDUCTION
                        ),
                    ));
                }
                if self.hidden == 0 {
                    return Err(NetError::new(
                        NetField::Hidden,
                        "must be at least 1 (author: 256)",
                    ));
                }
            }
            Arch::MinigridCnn => {
                if minigrid_cnn::embedding_size(h, w).is_none() {
                    return Err(NetError::new(
                        NetField::Arch,
                        format!(
                            "`minigrid-cnn` needs at least a 7x7 observation, the env gives {h}x{w}"
                        ),
                    ));
                }
            }
        }
        Ok(ResolvedNet {
            config: self.clone(),
            obs_hwc,
            num_actions,
            num_heads,
        })
    }
}

/// Memory layout a trunk takes its observation tensor in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputLayout {
    /// `[B, C, H, W]` (PyTorch's layout; the IMPALA trunk on Burn's `Conv2d`).
    Nchw,
    /// `[B, H, W, C]`, channels last, as observations are stored.
    Nhwc,
    /// Channels last, unfolded (im2col) for a valid stride-1 `k×k` conv that is followed by a
    /// 2×2 max-pool, and grouped by pool-window offset: `[4·B, PH, PW, k·k·C]`
    /// ([`patch_conv::im2col_pool_windows`]). The rl-starter CNN's first conv + pool then are
    /// four matmuls and three elementwise maxima, and the unfolding happens in the u8 → f32
    /// conversion the observation needs anyway.
    PoolWindowPatches {
        /// Kernel side `k`.
        kernel: usize,
    },
}

/// Trunk variants.
// One trunk per model: the variants' size difference costs nothing, and boxing would hide the
// module from Burn's derive.
#[allow(clippy::large_enum_variant)]
#[derive(Module, Debug)]
pub enum Trunk {
    /// IMPALA trunk.
    Impala(ImpalaTrunk),
    /// rl-starter-files CNN.
    MinigridCnn(MinigridCnn),
    /// APDAC: shared stages, then a value and a policy branch.
    Apdac(ApdacTrunk),
}

impl Trunk {
    /// The layout [`Trunk::forward`] expects.
    pub fn input_layout(&self) -> InputLayout {
        match self {
            Trunk::Impala(_) | Trunk::Apdac(_) => InputLayout::Nchw,
            Trunk::MinigridCnn(_) => InputLayout::PoolWindowPatches { kernel: 2 },
        }
    }

    /// The actor's feature: the shared feature, or for APDAC the policy branch's (the value
    /// branch is not computed; [`Trunk::features`] gives both).
    ///
    /// # Shapes
    /// `x` in [`Trunk::input_layout`] `-> [B, F]`
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        match self {
            Trunk::Impala(t) => t.forward(x),
            Trunk::MinigridCnn(t) => t.forward(x),
            Trunk::Apdac(t) => t.policy_feature(x),
        }
    }

    /// `(actor feature, critic feature)`: the same tensor twice for the shared trunks, the policy
    /// and the value branch's features for APDAC.
    ///
    /// # Shapes
    /// `x` in [`Trunk::input_layout`] `-> ([B, F], [B, F])`
    pub fn features(&self, x: Tensor<4>) -> (Tensor<2>, Tensor<2>) {
        match self {
            Trunk::Apdac(t) => t.forward(x),
            Trunk::Impala(_) | Trunk::MinigridCnn(_) => {
                let h = self.forward(x); // [B, F]
                (h.clone(), h)
            }
        }
    }
}

/// Actor head: `Linear(F → A)` (IMPALA, orthogonal gain 0.01) or `Linear(F→64) → tanh →
/// Linear(64 → A)` (rl-starter-files).
#[derive(Module, Debug)]
pub struct PolicyHead {
    hidden: Option<Linear>,
    out: Linear,
}

impl PolicyHead {
    /// # Shapes
    /// `h: [B, F] -> logits [B, A]`
    pub fn forward(&self, h: Tensor<2>) -> Tensor<2> {
        let h = match &self.hidden {
            Some(l) => tanh(l.forward(h)), // [B, 64]
            None => h,                     // [B, F]
        };
        self.out.forward(h) // [B, A]
    }
}

/// Critic: one value per head, `Linear(F → H)` (IMPALA, orthogonal gain 1) or
/// `Linear(F→64) → tanh → Linear(64 → H)` (rl-starter-files).
#[derive(Module, Debug)]
pub struct ValueHeads {
    hidden: Option<Linear>,
    out: Linear,
}

impl ValueHeads {
    /// # Shapes
    /// `h: [B, F] -> values [B, H]`
    pub fn forward(&self, h: Tensor<2>) -> Tensor<2> {
        let h = match &self.hidden {
            Some(l) => tanh(l.forward(h)), // [B, 64]
            None => h,                     // [B, F]
        };
        self.out.forward(h) // [B, H]
    }
}

/// Trunk + policy head + n value heads. For APDAC the trunk yields two features (policy and value
/// branch) and each head reads its own; the heads are single Linears then.
#[derive(Module, Debug)]
pub struct ActorCritic {
    trunk: Trunk,
    policy: PolicyHead,
    values: ValueHeads,
    #[module(skip)]
    num_actions: usize,
    #[module(skip)]
    num_heads: usize,
    #[module(skip)]
    obs_hwc: [usize; 3],
    #[module(skip)]
    obs_scale: f32,
}

impl ResolvedNet {
    /// The config it was resolved from.
    pub fn config(&self) -> &NetConfig {
        &self.config
    }

    /// Observation shape `[H, W, C]`.
    pub fn obs_hwc(&self) -> [usize; 3] {
        self.obs_hwc
    }

    /// Number of actions (logits).
    pub fn num_actions(&self) -> usize {
        self.num_actions
    }

    /// Number of value heads.
    pub fn num_heads(&self) -> usize {
        self.num_heads
    }

    /// Builds the network on `device`, drawing every weight from `seed` (see [`init`]): the
    /// same `(config, shapes, seed)` gives the same weights on every backend.
    pub fn init(&self, seed: u64, device: &Device) -> ActorCritic {
        let cfg = &self.config;
        let [h, w, c] = self.obs_hwc;
        let (num_actions, num_heads) = (self.num_actions, self.num_heads);
        let mut rng = StdRng::seed_from_u64(seed);
        let (trunk, policy, values) = match cfg.arch {
            Arch::Impala => {
                let trunk = ImpalaTrunk::new(
                    c,
                    [h, w],
                    &cfg.channels,
                    cfg.hidden,
                    cfg.relu_skip,
                    &mut rng,
                    device,
                );
                let (policy, values) =
                    linear_heads(cfg.hidden, num_actions, num_heads, &mut rng, device);
                (Trunk::Impala(trunk), policy, values)
            }
            Arch::Apdac => {
                let channels = <[usize; 3]>::try_from(cfg.channels.as_slice())
                    .expect("NetConfig::resolve checked 3 channel counts");
                // The author's order: trunk (shared, value branch, policy branch, fc_v, fc_p),
                // then the heads (apdac.rs module docs).
                let trunk = ApdacTrunk::new(
                    c,
                    [h, w],
                    channels,
                    cfg.hidden,
                    cfg.relu_skip,
                    &mut rng,
                    device,
                );
                let (policy, values) =
                    linear_heads(cfg.hidden, num_actions, num_heads, &mut rng, device);
                (Trunk::Apdac(trunk), policy, values)
            }
            Arch::MinigridCnn => {
                let emb = minigrid_cnn::embedding_size(h, w)
                    .expect("NetConfig::resolve checked the observation size");
                let trunk = MinigridCnn::new(c, &mut rng, device);
                let a_hidden = layers::linear(emb, 64, Init::RowNormalized, &mut rng, device);
                let a_out = layers::linear(64, num_actions, Init::RowNormalized, &mut rng, device);
                let c_hidden = layers::linear(emb, 64, Init::RowNormalized, &mut rng, device);
                let c_out = layers::linear(64, num_heads, Init::RowNormalized, &mut rng, device);
                (
                    Trunk::MinigridCnn(trunk),
                    PolicyHead {
                        hidden: Some(a_hidden),
                        out: a_out,
                    },
                    ValueHeads {
                        hidden: Some(c_hidden),
                        out: c_out,
                    },
                )
            }
        };
        ActorCritic {
            trunk,
            policy,
            values,
            num_actions,
            num_heads,
            obs_hwc: self.obs_hwc,
            obs_scale: cfg.obs_scale,
        }
    }
}

/// The one-layer heads of the IMPALA and APDAC nets (§1.3), drawn in the author's module order:
/// critic `Linear(hidden → H)` orthogonal gain 1, then actor `Linear(hidden → A)` gain 0.01.
fn linear_heads(
    hidden: usize,
    num_actions: usize,
    num_heads: usize,
    rng: &mut StdRng,
    device: &Device,
) -> (PolicyHead, ValueHeads) {
    let critic = layers::linear(hidden, num_heads, Init::Orthogonal(1.0), rng, device);
    let actor = layers::linear(hidden, num_actions, Init::Orthogonal(0.01), rng, device);
    (
        PolicyHead {
            hidden: None,
            out: actor,
        },
        ValueHeads {
            hidden: None,
            out: critic,
        },
    )
}

impl ActorCritic {
    /// Builds the network for observations of shape `obs_hwc = [H, W, C]`, `num_actions` logits
    /// and `num_heads` value heads, drawing every weight from `seed` (see [`init`]): shorthand
    /// for [`NetConfig::resolve`] then [`ResolvedNet::init`].
    ///
    /// ```
    /// use burn::prelude::*;
    /// use hra_nets::{ActorCritic, Arch, NetConfig};
    ///
    /// let device = Device::flex();
    /// let cfg = NetConfig { arch: Arch::MinigridCnn, obs_scale: 1.0, ..NetConfig::default() };
    /// // 7×7×3 MiniGrid views, 7 actions, 5 value heads (one per γ).
    /// let net = ActorCritic::new(&cfg, [7, 7, 3], 7, 5, 1, &device)?;
    /// let obs = vec![1u8; 2 * 7 * 7 * 3]; // a batch of 2, u8 HWC
    /// let (logits, values) = net.forward(net.obs_tensor(&obs, 2, &device));
    /// assert_eq!(logits.dims(), [2, 7]);
    /// assert_eq!(values.dims(), [2, 5]);
    /// # Ok::<(), hra_nets::NetError>(())
    /// ```
    pub fn new(
        cfg: &NetConfig,
        obs_hwc: [usize; 3],
        num_actions: usize,
        num_heads: usize,
        seed: u64,
        device: &Device,
    ) -> Result<Self, NetError> {
        Ok(cfg
            .resolve(obs_hwc, num_actions, num_heads)?
            .init(seed, device))
    }

    /// The layout [`ActorCritic::forward`] expects its observation tensor in.
    pub fn input_layout(&self) -> InputLayout {
        self.trunk.input_layout()
    }

    /// `batch` u8 HWC observations (concatenated) as the f32 tensor [`ActorCritic::forward`]
    /// takes: this net's layout, times its `obs_scale` ([`obs_to_tensor`]).
    pub fn obs_tensor(&self, obs: &[u8], batch: usize, device: &Device) -> Tensor<4> {
        obs_to_tensor(
            obs,
            batch,
            self.obs_hwc,
            self.obs_scale,
            self.input_layout(),
            device,
        )
    }

    /// Number of actions (logits).
    pub fn num_actions(&self) -> usize {
        self.num_actions
    }

    /// Number of value heads.
    pub fn num_heads(&self) -> usize {
        self.num_heads
    }

    /// Number of trainable scalars (every float parameter; Burn's [`Module::num_params`]), e.g.
    /// 626,256 for the author's IMPALA net and 1,199,088 for APDAC on 64×64×3 with 15 actions and
    /// one head.
    pub fn num_params(&self) -> usize {
        Module::num_params(self)
    }

    /// The same network with a constant critic: every head outputs `value` for every input (zero
    /// output weights, bias = `value`). The constant-value critic of the analytic tests (docs/ARCHITECTURE.md, "Tests").
    pub fn with_constant_values(mut self, value: f32) -> Self {
        let w = self.values.out.weight.val();
        let device = w.device();
        let [d_in, d_out] = w.dims();
        self.values.out.weight = Param::from_data(
            TensorData::new(vec![0f32; d_in * d_out], [d_in, d_out]),
            &device,
        );
        self.values.out.bias = Some(Param::from_data(
            TensorData::new(vec![value; d_out], [d_out]),
            &device,
        ));
        self
    }

    /// # Shapes
    /// `obs` in [`ActorCritic::input_layout`] (e.g. `[B, C, H, W]`) `-> (logits [B, A], values [B, H])`
    pub fn forward(&self, obs: Tensor<4>) -> (Tensor<2>, Tensor<2>) {
        // Shared trunks: one feature, cloned (a handle, not a copy); APDAC: one per branch.
        let (h_policy, h_value) = self.trunk.features(obs); // [B, F] each
        let logits = self.policy.forward(h_policy); // [B, A]
        let values = self.values.forward(h_value); // [B, H]
        (logits, values)
    }
}

/// Converts `batch` u8 HWC observations (concatenated) into one f32 tensor times `scale` in
/// `layout` (`[B, C, H, W]`, `[B, H, W, C]` or unfolded patches), in a single host pass (§1.1:
/// uint8 HWC → float CHW / 255).
///
/// # Panics
/// If `obs.len() != batch · H · W · C`.
pub fn obs_to_tensor(
    obs: &[u8],
    batch: usize,
    hwc: [usize; 3],
    scale: f32,
    layout: InputLayout,
    device: &Device,
) -> Tensor<4> {
    let [h, w, c] = hwc;
    let per = h * w * c;
    assert_eq!(
        obs.len(),
        batch * per,
        "obs_to_tensor: obs.len() must be batch × H × W × C"
    );
    match layout {
        InputLayout::PoolWindowPatches { kernel } => {
            let [ph, pw] = [(h + 1 - kernel) / 2, (w + 1 - kernel) / 2];
            let out = patch_conv::im2col_pool_windows(obs, batch, hwc, kernel, scale);
            Tensor::from_data(
                TensorData::new(out, [4 * batch, ph, pw, kernel * kernel * c]),
                device,
            )
        }
        InputLayout::Nhwc => {
            let out: Vec<f32> = obs.iter().map(|&v| v as f32 * scale).collect();
            Tensor::from_data(TensorData::new(out, [batch, h, w, c]), device)
        }
        InputLayout::Nchw => {
            let mut out = vec![0f32; obs.len()];
            for b in 0..batch {
                let src = &obs[b * per..(b + 1) * per];
                let dst = &mut out[b * per..(b + 1) * per];
                for y in 0..h {
                    for x in 0..w {
                        for ch in 0..c {
                            dst[(ch * h + y) * w + x] = src[(y * w + x) * c + ch] as f32 * scale;
                        }
                    }
                }
            }
            Tensor::from_data(TensorData::new(out, [batch, c, h, w]), device)
        }
    }
}

#[cfg(test)]
mod apdac_tests;
#[cfg(test)]
mod nhwc_tests;
#[cfg(test)]
mod tests;
