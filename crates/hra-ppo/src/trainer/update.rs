//! Phase 3 of [`TrainerOn::update`], the update epochs (algorithms.md §1.4 step 5): a fresh
//! permutation of the rollout per epoch, one PPO step per minibatch — gathered on the host and
//! uploaded ([`PpoStep::run`]) on the CPU backends, selected on the device from the rollout
//! uploaded once per update ([`PpoStep::run_inputs`]) on wgpu and cuda; and the minibatch
//! statistics summed for the update's metrics.

use burn::prelude::*;
use rand::seq::SliceRandom;

use hra_nets::{InputLayout, TrunkModule};

use super::TrainerOn;
use crate::PpoError;
#[cfg(doc)]
use crate::step::PpoStep;
use crate::step::{Minibatch, MinibatchStats};

/// Sums of the per-minibatch statistics of one update; [`super::UpdateMetrics`] reports their means.
#[derive(Debug, Default)]
pub(super) struct MinibatchSums {
    minibatches: usize,
    pub(super) policy_loss: f64,
    /// Of the mean over heads.
    pub(super) value_loss: f64,
    pub(super) value_loss_per_head: Vec<f64>,
    pub(super) entropy: f64,
    pub(super) approx_kl: f64,
    pub(super) clip_fraction: f64,
    pub(super) grad_norm: f64,
}

impl MinibatchSums {
    fn new(heads: usize) -> Self {
        Self {
            value_loss_per_head: vec![0.0; heads],
            ..Self::default()
        }
    }

    /// Adds one minibatch's statistics.
    fn add(&mut self, stats: &MinibatchStats) {
        self.policy_loss += stats.policy_loss;
        self.value_loss += stats.value_loss;
        for (s, v) in self
            .value_loss_per_head
            .iter_mut()
            .zip(&stats.value_loss_per_head)
        {
            *s += v;
        }
        self.entropy += stats.entropy;
        self.approx_kl += stats.approx_kl;
        self.clip_fraction += stats.clip_fraction;
        self.grad_norm += stats.grad_norm;
        self.minibatches += 1;
    }

    /// `sum` averaged over the update's minibatches.
    pub(super) fn mean(&self, sum: f64) -> f64 {
        sum / self.minibatches.max(1) as f64
    }
}

impl<T: TrunkModule> TrainerOn<T> {
    /// Whether the update selects its minibatches on the device from the rollout uploaded once
    /// (wgpu, cuda) rather than gathering each on the host and uploading it (flex, ndarray): a
    /// device that is not the CPU's, and an observation layout with one row per transition (the
    /// CPU kernels' patch layout has four). Both give the same rows, bit for bit.
    pub fn gathers_on_device(&self) -> bool {
        let one_row_each = matches!(
            self.learner.model().input_layout(),
            InputLayout::Nchw | InputLayout::Nhwc
        );
        !hra_nets::is_cpu(&self.device) && one_row_each
    }

    /// Runs `ppo.epochs` passes of PPO steps over the rollout in `self.buf` (its advantages and
    /// returns already computed); returns the learning rate used and the summed statistics.
    ///
    /// # Errors
    /// [`PpoError::NonFinite`] from the first step whose loss or gradient norm is not finite;
    /// that step changed nothing.
    pub(super) fn update_epochs(&mut self) -> Result<(f64, MinibatchSums), PpoError> {
        let ppo = &self.cfg.ppo;
        let lr = if ppo.anneal_lr {
            ppo.learning_rate * (1.0 - self.update as f64 / self.total_updates as f64)
        } else {
            ppo.learning_rate
        };
        let (batch, size, epochs) = (ppo.batch_size(), ppo.minibatch_size(), ppo.epochs);
        let h = self.heads.head_gammas.len();
        let mut order: Vec<usize> = (0..batch).collect();
        let mut sums = MinibatchSums::new(h);
        let mut mb = Minibatch::zeros(size, h, self.obs_len);
        let on_device = self
            .gathers_on_device()
            .then(|| self.buf.upload(&self.learner, batch, h));
        for _epoch in 0..epochs {
            order.shuffle(&mut self.rng);
            for chunk in order.chunks_exact(size) {
                let result = match &on_device {
                    Some(rollout) => {
                        let rows: Vec<i64> = chunk.iter().map(|&i| i as i64).collect();
                        let rows = Tensor::<1, Int>::from_data(
                            TensorData::new(rows, [size]),
                            self.learner.device(),
                        );
                        self.learner.run_inputs(rollout.select(&rows), lr, None)
                    }
                    None => {
                        self.buf.gather(chunk, &mut mb);
                        self.learner.run(&mb, lr, None)
                    }
                };
                let stats = result.map_err(|e| PpoError::NonFinite {
                    update: self.update + 1,
                    term: e.term,
                    value: e.value,
                })?;
                sums.add(&stats);
            }
        }
        Ok((lr, sums))
    }
}
