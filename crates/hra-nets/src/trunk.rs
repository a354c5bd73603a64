//! The trunk of an [`crate::ActorCritic`]: one enum over the architectures ([`Trunk`]), giving
//! the actor's and the critic's features and the [`InputLayout`] its observations come in.

use burn::prelude::*;

use crate::{ApdacTrunk, ImpalaTrunk, InputLayout, MinigridCnn};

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
