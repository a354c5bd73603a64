//! Throughput of a network on a backend, as PPO uses it: the training step (forward, PPO loss,
//! backward, global gradient clipping, Adam) of one minibatch, and rollout inference (forward
//! without autodiff). `hra bench train-step` / `hra bench infer` and `benches/train_step.rs`
//! run this code, so the numbers users size their machine with are the benchmark's.
//!
//! The data are fixed synthetic tensors (observations, actions, advantages, old log-probs and
//! values, returns): the cost of a step does not depend on their values. Each phase ends with a
//! read or a device sync, so host timers measure the work also on asynchronous backends (wgpu).

use std::time::Instant;

use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use hra_nets::{ActorCritic, NetConfig, NetError};

use crate::{clip, losses};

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

/// Seconds spent in each phase of the training step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepPhases {
    /// Forward pass and the PPO loss (ends with reading the loss).
    pub forward_loss_s: f64,
    /// Backward pass (gradients of every parameter).
    pub backward_s: f64,
    /// Global gradient-norm clipping (ends with reading the norm).
    pub clip_s: f64,
    /// Adam's update of every parameter (ends with a device sync).
    pub adam_s: f64,
}

impl StepPhases {
    /// Sum of the phases.
    pub fn total_s(&self) -> f64 {
        self.forward_loss_s + self.backward_s + self.clip_s + self.adam_s
    }
}

/// Synthetic inputs of a step.
struct Batch {
    obs: Vec<u8>,
    actions: Vec<i64>,
    advantages: Vec<f32>,
    old_logp: Vec<f32>,
    old_values: Vec<f32>,
    returns: Vec<f32>,
}

impl Batch {
    fn new(w: &Workload) -> Self {
        let (b, a, h) = (w.batch, w.actions, w.heads);
        Self {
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
}

/// The PPO training step of one minibatch, repeated on the same data.
pub struct TrainStep {
    workload: Workload,
    device: Device,
    model: Option<ActorCritic>,
    optim: ModuleOptimizer,
    batch: Batch,
}

impl TrainStep {
    /// The network of `workload` (seed 0) on `device`'s autodiff device, with Adam (eps 1e-5).
    ///
    /// # Errors
    /// The network does not fit the workload's shapes.
    pub fn new(workload: &Workload, device: &Device) -> Result<Self, NetError> {
        let train = device.clone().autodiff();
        let model = ActorCritic::new(
            &workload.net,
            workload.obs_hwc,
            workload.actions,
            workload.heads,
            0,
            &train,
        )?;
        Ok(Self {
            workload: workload.clone(),
            device: train,
            model: Some(model),
            optim: AdamConfig::new().with_epsilon(1e-5).init(),
            batch: Batch::new(workload),
        })
    }

    /// The network's parameter count.
    pub fn num_params(&self) -> usize {
        self.model.as_ref().map_or(0, ActorCritic::num_params)
    }

    /// One step; adds each phase's time to `phases`.
    pub fn run(&mut self, phases: &mut StepPhases) {
        let (b, h) = (self.workload.batch, self.workload.heads);
        let d = &self.device;
        let x = &self.batch;
        let clock = Instant::now();
        let m = self
            .model
            .take()
            .expect("the model is put back after every step");
        let obs = m.obs_tensor(&x.obs, b, d);
        let actions = Tensor::<2, Int>::from_data(TensorData::new(x.actions.clone(), [b, 1]), d);
        let old_logp = Tensor::<1>::from_data(TensorData::new(x.old_logp.clone(), [b]), d);
        let adv = Tensor::<1>::from_data(TensorData::new(x.advantages.clone(), [b]), d);
        let old_v = Tensor::<2>::from_data(TensorData::new(x.old_values.clone(), [b, h]), d);
        let returns = Tensor::<2>::from_data(TensorData::new(x.returns.clone(), [b, h]), d);
        let (logits, values) = m.forward(obs);
        let logp = losses::log_prob(logits.clone(), actions);
        let entropy = losses::entropy(logits);
        let (pg, _) = losses::policy_loss(logp, old_logp, adv, 0.2);
        let vl = losses::value_loss_per_head(values, old_v, returns, Some(0.2));
        let total = losses::total_loss(pg, vl, entropy, 0.5, 0.01);
        let _: f32 = total.clone().into_scalar::<f32>();
        phases.forward_loss_s += clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        let grads = GradientsParams::from_grads(total.backward(), &m);
        phases.backward_s += clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        let (grads, norm) = clip::clip_global_norm(&m, grads, 0.5);
        if let Some(norm) = norm {
            let _: f32 = norm.into_scalar::<f32>();
        }
        phases.clip_s += clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        self.model = Some(self.optim.step(5e-4, m, grads));
        let _ = d.sync();
        phases.adam_s += clock.elapsed().as_secs_f64();
    }
}

/// Rollout inference: the forward pass on a plain device, logits and values read back.
pub struct Inference {
    workload: Workload,
    device: Device,
    model: ActorCritic,
    obs: Vec<u8>,
}

impl Inference {
    /// The network of `workload` (seed 0) on `device`.
    ///
    /// # Errors
    /// The network does not fit the workload's shapes.
    pub fn new(workload: &Workload, device: &Device) -> Result<Self, NetError> {
        Ok(Self {
            model: ActorCritic::new(
                &workload.net,
                workload.obs_hwc,
                workload.actions,
                workload.heads,
                0,
                device,
            )?,
            device: device.clone(),
            obs: Batch::new(workload).obs,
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
        let m = step.model.as_ref().expect("model");
        let obs = m.obs_tensor(&step.batch.obs, step.workload.batch, &step.device);
        m.forward(obs)
            .0
            .into_data()
            .try_to_vec::<f32>()
            .expect("f32")
    }

    #[test]
    fn a_train_step_updates_the_network_and_times_each_phase() {
        let mut step = TrainStep::new(&small(), &Device::flex()).expect("net");
        let before = logits(&step);
        let mut phases = StepPhases::default();
        step.run(&mut phases);
        step.run(&mut phases);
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
        let mut infer = Inference::new(&small(), &Device::flex()).expect("net");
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
        assert!(TrainStep::new(&w, &Device::flex()).is_err());
        assert!(Inference::new(&w, &Device::flex()).is_err());
    }
}
