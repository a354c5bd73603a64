//! The `net` section of a run config ([`NetConfig`], [`Arch`]) and its one check against the
//! shapes a network is built for ([`NetConfig::resolve`] → [`ResolvedNet`]), with the typed
//! error that names the offending field ([`NetError`], [`NetField`]).

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::{minigrid_cnn, squeeze_excite::SE_REDUCTION};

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

/// A [`NetConfig`] checked against the shapes it is built for; [`crate::ActorCritic::init`]
/// builds it.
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
                if self.channels[1] < SE_REDUCTION || self.channels[2] < SE_REDUCTION {
                    return Err(NetError::new(
                        NetField::Channels,
                        format!(
                            "`apdac`'s SE attention needs at least {r} channels in stage 2 and \
                             in the branches (bottleneck C/{r}); got {:?}, e.g. use [16, 32, 32]",
                            self.channels,
                            r = SE_REDUCTION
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
}
