//! Throughput of a network on a backend, as PPO uses it: the training step of one minibatch
//! (the trainer's own [`PpoStep`]: forward, PPO loss, backward, global gradient clipping, Adam,
//! with a config's coefficients) and rollout inference (forward without autodiff).
//! `hra bench train-step` / `hra bench infer` and `benches/train_step.rs` run this code, so the
//! numbers users size their machine with are the benchmark's.
//!
//! The data are fixed synthetic tensors (observations, actions, advantages, old log-probs and
//! values, returns): the cost of a step does not depend on their values. Each phase ends with a
//! read or a device sync, so host timers measure the work also on asynchronous backends (wgpu).

use std::time::Instant;

use burn::prelude::*;
use hra_nets::{ActorCritic, NetConfig, NetError, Trunk, TrunkModule};

use crate::PpoConfig;
pub use crate::step::StepPhases;
use crate::step::{Minibatch, NonFinite, PpoStep};

/// What to measure: a network, an input shape and a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Workload {
    /// The network.
    pub net: NetConfig,
    /// Observation shape `[H, W, C]` (u8).
    pub obs_hwc: [usize; 3],
    /// Number of actions (logits).
    pub actions: usize,
    /// Number of value heads.
    pub heads: usize,
    /// Samples per step (the minibatch, or the rollout's envs for inference).
    pub batch: usize,
}

impl Workload {
    /// The network checked against the workload's shapes.
    ///
    /// # Errors
    /// The network does not fit the shapes ([`NetConfig::resolve`]).
    pub fn resolve(&self) -> Result<hra_nets::ResolvedNet, NetError> {
        self.net.resolve(self.obs_hwc, self.actions, self.heads)
    }
}

/// Synthetic inputs of a step.
fn synthetic_batch(w: &Workload) -> Minibatch {
    let (b, a, h) = (w.batch, w.actions, w.heads);
    Minibatch {
        size: b,
        heads: h,
        obs: (0..b * w.obs_hwc.iter().product::<usize>())
            .map(|i| (i * 31 % 251) as u8)
            .collect(),
        actions: (0..b).map(|i| (i % a) as i64).collect(),
        advantages: (0..b).map(|i| ((i % 7) as f32 - 3.0) / 2.0).collect(),
        old_logp: vec![-(a as f32).ln(); b],
        old_values: vec![0.1; b * h],
        returns: (0..b * h).map(|i| (i % 5) as f32 * 0.3).collect(),
    }
}

/// The trainer's PPO step of one minibatch, repeated on the same data, on a network of trunk `T`
/// (hra-nets' [`Trunk`] by default; `hra_apdac::Trunk` for APDAC).
pub struct TrainStep<T: TrunkModule = Trunk> {
    step: PpoStep<T>,
    batch: Minibatch,
    learning_rate: f64,
}

impl<T: TrunkModule> TrainStep<T> {
    /// The network of `workload` (seed 0) on `device`'s autodiff device, trained with `ppo`'s
    /// coefficients, Adam epsilon and (constant) learning rate.
    ///
    /// # Errors
    /// The network does not fit the workload's shapes.
    pub fn new(workload: &Workload, ppo: &PpoConfig, device: &Device) -> Result<Self, NetError> {
        let model = ActorCritic::init(&workload.resolve()?, 0, &device.clone().autodiff())?;
        Ok(Self {
            step: PpoStep::new(model, ppo, device),
            batch: synthetic_batch(workload),
            learning_rate: ppo.learning_rate,
        })
    }

    /// The network's parameter count.
    pub fn num_params(&self) -> usize {
        self.step.model().num_params()
    }

    /// One step; adds each phase's time to `phases`.
    ///
    /// # Errors
    /// [`NonFinite`] when a loss or the gradient norm is not finite (coefficients that make the
    /// network diverge); that step left the network unchanged.
    pub fn run(&mut self, phases: &mut StepPhases) -> Result<(), NonFinite> {
        self.step
            .run(&self.batch, self.learning_rate, Some(phases))
            .map(drop)
    }
}

/// Rollout inference: the forward pass on a plain device, logits and values read back, on a
/// network of trunk `T`.
pub struct Inference<T: TrunkModule = Trunk> {
    workload: Workload,
    device: Device,
    model: ActorCritic<T>,
    obs: Vec<u8>,
}

impl<T: TrunkModule> Inference<T> {
    /// The network of `workload` (seed 0) on `device`.
    ///
    /// # Errors
    /// The network does not fit the workload's shapes.
    pub fn new(workload: &Workload, device: &Device) -> Result<Self, NetError> {
        Ok(Self {
            model: ActorCritic::init(&workload.resolve()?, 0, device)?,
            device: device.clone(),
            obs: synthetic_batch(workload).obs,
            workload: workload.clone(),
        })
    }

    /// The network's parameter count.
    pub fn num_params(&self) -> usize {
        self.model.num_params()
    }

    /// One forward pass of the batch, its outputs read to the host.
    pub fn run(&mut self) {
        let obs = self
            .model
            .obs_tensor(&self.obs, self.workload.batch, &self.device);
        let (logits, values) = self.model.forward(obs);
        let _ = logits.into_data();
        let _ = values.into_data();
    }
}

/// Times `step` in `blocks` blocks after `warmup` untimed calls; each block repeats `step` until
/// it has run `min_block_s` seconds (at least once). Returns each block's seconds per call.
pub fn time_blocks(
    warmup: usize,
    blocks: usize,
    min_block_s: f64,
    mut step: impl FnMut(),
) -> Vec<f64> {
    for _ in 0..warmup {
        step();
    }
    (0..blocks)
        .map(|_| {
            let start = Instant::now();
            let mut calls = 0usize;
            while calls == 0 || start.elapsed().as_secs_f64() < min_block_s {
                step();
                calls += 1;
            }
            start.elapsed().as_secs_f64() / calls as f64
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use hra_nets::Arch;

    fn small() -> Workload {
        Workload {
            net: NetConfig {
                arch: Arch::Impala,
                ..NetConfig::default()
            },
            obs_hwc: [8, 8, 3],
            actions: 5,
            heads: 2,
            batch: 4,
        }
    }

    /// The logits of the step's own batch under the current network.
    fn logits(step: &TrainStep) -> Vec<f32> {
        let m = step.step.model();
        let obs = m.obs_tensor(&step.batch.obs, step.batch.size, step.step.device());
        m.forward(obs)
            .0
            .into_data()
            .try_to_vec::<f32>()
            .expect("f32")
    }

    #[test]
    fn a_train_step_updates_the_network_and_times_each_phase() {
        let mut step =
            TrainStep::new(&small(), &PpoConfig::default(), &Device::flex()).expect("net");
        let before = logits(&step);
        let mut phases = StepPhases::default();
        step.run(&mut phases).expect("finite");
        step.run(&mut phases).expect("finite");
        assert_ne!(logits(&step), before, "Adam moved the parameters");
        for t in [
            phases.forward_loss_s,
            phases.backward_s,
            phases.clip_s,
            phases.adam_s,
        ] {
            assert!(t > 0.0, "{phases:?}");
        }
    }

    #[test]
    fn inference_and_blocks() {
        let mut infer = Inference::<Trunk>::new(&small(), &Device::flex()).expect("net");
        let mut calls = 0;
        let blocks = time_blocks(1, 3, 0.0, || {
            infer.run();
            calls += 1;
        });
        assert_eq!(
            (blocks.len(), calls),
            (3, 4),
            "one warm-up, three blocks of one call"
        );
        assert!(blocks.iter().all(|&s| s > 0.0));
    }

    #[test]
    fn a_workload_the_net_cannot_take_is_an_error() {
        let mut w = small();
        w.net.channels = vec![];
        assert!(TrainStep::<Trunk>::new(&w, &PpoConfig::default(), &Device::flex()).is_err());
        assert!(Inference::<Trunk>::new(&w, &Device::flex()).is_err());
    }
}
