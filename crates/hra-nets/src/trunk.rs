//! The trunk of an [`crate::ActorCritic`]: what a trunk is ([`TrunkModule`]: its input layout,
//! the actor's and the critic's features, and how it and its heads are drawn from a seed) and
//! this crate's trunks ([`Trunk`]: IMPALA and the MiniGrid CNN). hra-apdac implements
//! [`TrunkModule`] for the APDAC network; the trainer is generic over it (static dispatch).

use burn::module::ModuleDisplay;
use burn::prelude::*;
use rand::rngs::StdRng;

use crate::heads::linear_heads;
use crate::layers::{self, Init};
use crate::{
    Arch, ImpalaTrunk, InputLayout, MinigridCnn, NetError, NetField, PolicyHead, ResolvedNet,
    ValueHeads, minigrid_cnn,
};

/// A network body [`crate::ActorCritic`] can stand on: it takes observations in its
/// [`TrunkModule::input_layout`] and gives the actor's and the critic's features; the heads on
/// top are drawn with it ([`TrunkModule::init`]). `Sync` so a policy can be evaluated on a thread
/// pool.
pub trait TrunkModule: Module + ModuleDisplay + Sync + Sized {
    /// The layout [`TrunkModule::forward`] expects.
    fn input_layout(&self) -> InputLayout;

    /// The actor's feature alone (a trunk with a separate critic branch skips computing it).
    ///
    /// # Shapes
    /// `x` in [`TrunkModule::input_layout`] `-> [B, F]`
    fn forward(&self, x: Tensor<4>) -> Tensor<2>;

    /// `(actor feature, critic feature)`: the same tensor twice for a shared trunk.
    ///
    /// # Shapes
    /// `x` in [`TrunkModule::input_layout`] `-> ([B, F], [B, F])`
    fn features(&self, x: Tensor<4>) -> (Tensor<2>, Tensor<2>);

    /// Draws the trunk, then its policy and value heads, from `rng` on `device`, in the order
    /// the author's code constructs them (the RNG order fixes every weight).
    ///
    /// # Errors
    /// A [`NetError`] naming `net.arch` when `net` is an architecture this trunk does not build.
    fn init(
        net: &ResolvedNet,
        rng: &mut StdRng,
        device: &Device,
    ) -> Result<(Self, PolicyHead, ValueHeads), NetError>;
}

/// This crate's trunks: the [`Arch`]s `impala` and `minigrid-cnn` (`apdac` is hra-apdac's).
// One trunk per model: the variants' size difference costs nothing, and boxing would hide the
// module from Burn's derive.
#[allow(clippy::large_enum_variant)]
#[derive(Module, Debug)]
pub enum Trunk {
    /// IMPALA trunk.
    Impala(ImpalaTrunk),
    /// rl-starter-files CNN.
    MinigridCnn(MinigridCnn),
}

impl TrunkModule for Trunk {
    fn input_layout(&self) -> InputLayout {
        match self {
            Trunk::Impala(_) => InputLayout::Nchw,
            Trunk::MinigridCnn(_) => InputLayout::PoolWindowPatches { kernel: 2 },
        }
    }

    /// The shared feature.
    fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        match self {
            Trunk::Impala(t) => t.forward(x),
            Trunk::MinigridCnn(t) => t.forward(x),
        }
    }

    /// The shared feature twice (a handle clone, not a copy).
    fn features(&self, x: Tensor<4>) -> (Tensor<2>, Tensor<2>) {
        let h = self.forward(x); // [B, F]
        (h.clone(), h)
    }

    /// IMPALA: the trunk, then the critic and the actor ([`linear_heads`]); the MiniGrid CNN: the
    /// trunk, then the actor's and the critic's two layers (rl-starter-files' order).
    fn init(
        net: &ResolvedNet,
        rng: &mut StdRng,
        device: &Device,
    ) -> Result<(Self, PolicyHead, ValueHeads), NetError> {
        let cfg = net.config();
        let [h, w, c] = net.obs_hwc();
        let (num_actions, num_heads) = (net.num_actions(), net.num_heads());
        match cfg.arch {
            Arch::Impala => {
                let trunk = ImpalaTrunk::new(
                    c,
                    [h, w],
                    &cfg.channels,
                    cfg.hidden,
                    cfg.relu_skip,
                    rng,
                    device,
                );
                let (policy, values) =
                    linear_heads(cfg.hidden, num_actions, num_heads, rng, device);
                Ok((Trunk::Impala(trunk), policy, values))
            }
            Arch::MinigridCnn => {
                let emb = minigrid_cnn::embedding_size(h, w)
                    .expect("NetConfig::resolve checked the observation size");
                let trunk = MinigridCnn::new(c, rng, device);
                let a_hidden = layers::linear(emb, 64, Init::RowNormalized, rng, device);
                let a_out = layers::linear(64, num_actions, Init::RowNormalized, rng, device);
                let c_hidden = layers::linear(emb, 64, Init::RowNormalized, rng, device);
                let c_out = layers::linear(64, num_heads, Init::RowNormalized, rng, device);
                Ok((
                    Trunk::MinigridCnn(trunk),
                    PolicyHead {
                        hidden: Some(a_hidden),
                        out: a_out,
                    },
                    ValueHeads {
                        hidden: Some(c_hidden),
                        out: c_out,
                    },
                ))
            }
            Arch::Apdac => Err(NetError {
                field: NetField::Arch,
                problem: "\"apdac\" is hra-apdac's network; build it with hra_apdac::Trunk \
                          (or pick \"impala\" or \"minigrid-cnn\")"
                    .to_string(),
            }),
        }
    }
}
