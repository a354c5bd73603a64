//! The heads on top of a trunk's features: the actor's categorical logits ([`PolicyHead`]) and
//! the critic's one value per discount ([`ValueHeads`]).

use burn::nn::Linear;
use burn::prelude::*;
use burn::tensor::activation::tanh;
use rand::rngs::StdRng;

use crate::layers::{self, Init};

/// Actor head: `Linear(F → A)` (IMPALA, orthogonal gain 0.01) or `Linear(F→64) → tanh →
/// Linear(64 → A)` (rl-starter-files).
#[derive(Module, Debug)]
pub struct PolicyHead {
    /// The rl-starter-files hidden layer (`Linear(F → 64)`, then tanh); `None` for IMPALA.
    pub hidden: Option<Linear>,
    /// The logits layer.
    pub out: Linear,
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
    /// The rl-starter-files hidden layer (`Linear(F → 64)`, then tanh); `None` for IMPALA.
    pub hidden: Option<Linear>,
    /// The values layer, one output per head.
    pub out: Linear,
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

/// The one-layer heads of the IMPALA net and of hra-apdac's APDAC net (§1.3), drawn in the
/// author's module order:
/// critic `Linear(hidden → H)` orthogonal gain 1, then actor `Linear(hidden → A)` gain 0.01.
pub fn linear_heads(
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
