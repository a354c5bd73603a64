//! Burn modules for hra (docs/algorithms.md §1.3; code map in docs/ARCHITECTURE.md).
//!
//! [`ActorCritic`] = a trunk, a [`PolicyHead`] producing categorical logits, and [`ValueHeads`]
//! producing one value per discount γ_i (HRA: n heads). A trunk is any [`TrunkModule`]; this
//! crate's ([`Trunk`], the default) are:
//! - [`ImpalaTrunk`] (§1.3): one feature shared by actor and critic;
//! - the rl-starter-files [`MinigridCnn`]: likewise shared, with 64-unit tanh heads.
//!
//! The APDAC network (`Arch::Apdac`, §2.1, §2.3: IMPALA stages 1–2 shared, then a value and a
//! policy branch with squeeze-and-excitation attention) lives in hra-apdac, built from this
//! crate's blocks ([`layers`], [`impala`], [`squeeze_excite`], [`nhwc_ops`], [`linear_heads`]);
//! the `net` config and its shape checks, `apdac`'s included, stay here.
//!
//! Inputs are u8 HWC observations converted once to f32 times a scale, in the trunk's layout
//! ([`ActorCritic::obs_tensor`], [`obs_to_tensor`]).
//!
//! On flex and ndarray the IMPALA (and hra-apdac's APDAC) convolutions and max-pools run
//! channels-last through this crate's own kernels with hand-written backward passes
//! ([`nhwc_kernels`], [`nhwc_ops`]; docs/performance.md): the same function as Burn's
//! `Conv2d`/`MaxPool2d`, about 4× faster.
//!
//! Where things live: the `net` config and its check against the shapes (`config.rs`:
//! [`NetConfig`], [`Arch`], [`NetConfig::resolve`] → [`ResolvedNet`], [`NetError`]), the
//! observation layout and conversion (`input.rs`: [`InputLayout`], [`obs_to_tensor`]), the
//! trunk trait and this crate's trunks (`trunk.rs`: [`TrunkModule`], [`Trunk`]), the heads
//! (`heads.rs`: [`PolicyHead`], [`ValueHeads`], [`linear_heads`]) and the whole network
//! (`actor_critic.rs`: [`ActorCritic`], [`ActorCritic::init`]); the building blocks are public
//! modules ([`layers`], [`impala`], [`squeeze_excite`], [`minigrid_cnn`], [`patch_conv`],
//! [`nhwc_ops`]). Every item is re-exported here, so its path is `hra_nets::Item` whatever file
//! holds it.
//!
//! All weights are drawn on the host from a seeded RNG ([`init`]), so a model is a pure function of
//! `(config, shapes, seed)` and identical on every backend. Burn 0.22: no backend type parameter;
//! the device (flex / ndarray / wgpu, plain or autodiff) is chosen at run time.

#![deny(missing_docs)]

mod actor_critic;
mod config;
mod device_kind;
mod heads;
pub mod impala;
pub mod init;
mod input;
pub mod layers;
pub mod minigrid_cnn;
pub mod nhwc_kernels;
pub mod nhwc_ops;
pub mod patch_conv;
pub mod squeeze_excite;
mod trunk;

pub use actor_critic::ActorCritic;
pub use config::{Arch, NetConfig, NetError, NetField, ResolvedNet};
pub use device_kind::is_cpu;
pub use heads::{PolicyHead, ValueHeads, linear_heads};
pub use impala::ImpalaTrunk;
pub use input::{InputLayout, obs_to_tensor};
pub use minigrid_cnn::MinigridCnn;
pub use trunk::{Trunk, TrunkModule};

#[cfg(test)]
mod nhwc_tests;
#[cfg(test)]
mod tests;
