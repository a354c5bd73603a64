//! The device→host reads of an update (issue 26, item 2): on a GPU each read is a
//! synchronisation, so a rollout of T steps may read T + 1 times — once per step (on a CPU the
//! logits the actions are sampled from; on a GPU the actions, drawn there) and, once after the
//! last step, every step's values with the bootstrap row (on a GPU with the log-probabilities) —
//! and each minibatch step once (its statistics and gradient norm
//! together), whether it is gathered on the host or selected on the device. Counted by `hra_ppo::host_reads` on flex and, built with `--features wgpu`, on
//! wgpu (lavapipe on CI), so a change that reads more fails the suite. On wgpu the device's
//! memory in use is also held flat from update to update.

use burn::prelude::*;
use hra_envs::{ObsMode, VecEnv, VecEnvConfig};
use hra_ppo::{PpoConfig, Trainer, TrainerConfig};

mod support;

/// The default run shrunk to 4 envs × 16 steps on `device` (the MiniGrid CNN on the symbolic
/// view), and the minibatch steps an update makes.
fn tiny_trainer(device: Device) -> (Trainer, u64) {
    trainer_of(device, TrainerConfig::default().net, ObsMode::Symbolic)
}

/// The same run with a small IMPALA net (channels 4-4-4, hidden 16) on MiniGrid's 56×56 RGB
/// view: the net whose observations have one row per transition, so a GPU selects its
/// minibatches on the device.
fn tiny_impala_trainer(device: Device) -> (Trainer, u64) {
    let net = support::tiny_impala_net();
    trainer_of(device, net, ObsMode::Rgb)
}

fn trainer_of(device: Device, net: hra_nets::NetConfig, obs: ObsMode) -> (Trainer, u64) {
    let cfg = TrainerConfig {
        ppo: PpoConfig {
            num_envs: 4,
            num_steps: 16,
            minibatches: 2,
            ..PpoConfig::default()
        },
        net,
        ..TrainerConfig::default()
    };
    let steps = (cfg.ppo.epochs * cfg.ppo.minibatches) as u64;
    let envs = VecEnvConfig::new("MiniGrid-MultiRoom-N2-S4-v0", obs, 4, cfg.seed);
    let venv = VecEnv::new(&envs).expect("envs");
    let resolved = cfg.resolve(venv.spec()).expect("resolves");
    (
        Trainer::new(resolved, venv, device).expect("trainer"),
        steps,
    )
}

/// Two updates of `(trainer, steps)`: each one's rollout reads and whole-update reads, and the
/// minibatch steps an update makes.
fn update_reads((mut trainer, steps): (Trainer, u64)) -> (Vec<(u64, u64)>, u64) {
    assert_eq!(trainer.rollout_host_reads(), 0, "before the first update");
    let reads = (0..2)
        .map(|_| {
            let before = hra_ppo::host_reads();
            trainer.update().expect("update");
            (trainer.rollout_host_reads(), hra_ppo::host_reads() - before)
        })
        .collect();
    (reads, steps)
}

/// 16 env steps: 17 rollout reads; then one read per minibatch step.
fn assert_budget(trainer: (Trainer, u64)) {
    let (reads, steps) = update_reads(trainer);
    assert_eq!(
        reads,
        [(17, 17 + steps), (17, 17 + steps)],
        "{steps} minibatch steps"
    );
}

#[test]
fn an_update_reads_once_per_env_step_once_for_its_values_and_once_per_minibatch_on_flex() {
    assert_budget(tiny_trainer(Device::flex()));
    let impala = tiny_impala_trainer(Device::flex());
    assert!(
        !impala.0.gathers_on_device(),
        "the CPU gathers minibatches on the host"
    );
    assert_budget(impala);
}

#[cfg(feature = "wgpu")]
#[test]
fn on_wgpu_an_update_reads_within_its_budget_and_device_memory_does_not_grow() {
    let wgpu = || Device::wgpu(DeviceKind::DefaultDevice);
    let cnn = tiny_trainer(wgpu());
    assert!(
        !cnn.0.gathers_on_device(),
        "the MiniGrid CNN's patch layout has four rows per transition"
    );
    assert_budget(cnn);
    let impala = tiny_impala_trainer(wgpu());
    assert!(
        impala.0.gathers_on_device(),
        "wgpu selects IMPALA's minibatches from the rollout uploaded once"
    );
    assert_budget(impala);
    // In this test, not beside it: the device's memory is the process's, and another test on
    // wgpu running at the same time would count in it.
    device_memory_does_not_grow_from_update_to_update(wgpu());
}

/// Device memory in use after each of `updates` updates (synced first), as the device's
/// allocator reports it.
#[cfg(feature = "wgpu")]
fn memory_after_updates(device: Device, updates: usize) -> Vec<u64> {
    let (mut trainer, _) = tiny_trainer(device);
    (0..updates)
        .map(|_| {
            trainer.update().expect("update");
            trainer.device().sync().expect("sync");
            trainer
                .device()
                .memory_pool_usage()
                .expect("wgpu reports its pools")
                .bytes_in_use
        })
        .collect()
}

/// Device memory does not grow from update to update (Burn has reported leaks with per-thread
/// streams; the trainer keeps its work on one thread): after two updates (the first allocates
/// Adam's moments and the pools' pages) the bytes in use never rise. Measured on lavapipe:
/// 252,224 bytes after the first update, then 253,904 after every one of the next seven.
#[cfg(feature = "wgpu")]
fn device_memory_does_not_grow_from_update_to_update(device: Device) {
    let in_use = memory_after_updates(device, 6);
    let settled = in_use[1];
    assert!(
        in_use[2..].iter().all(|&b| b <= settled),
        "bytes in use after each update: {in_use:?}"
    );
}
