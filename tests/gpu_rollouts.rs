//! What a GPU rollout does differently from a CPU one gives the CPU's numbers (issue 26,
//! item 2): observations go up as packed bytes and are unpacked and scaled on the device
//! (`hra_nets::obs_to_tensor`), and actions are drawn on the device from the uniforms the host
//! draws (`hra_ppo::policy::act`). Each is compared here on wgpu (lavapipe on CI) with the host
//! path on flex. Built with `--features wgpu`.
#![cfg(feature = "wgpu")]

use burn::prelude::*;
use hra_nets::{InputLayout, obs_to_tensor};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

mod support;

fn wgpu() -> Device {
    Device::wgpu(DeviceKind::DefaultDevice)
}

fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().iter::<f32>().collect()
}

/// Every byte value, in observations whose size is not a multiple of 4 (the packing's padded
/// last word), in both layouts: the same dims and the same floats bit for bit.
#[test]
fn observations_unpacked_on_wgpu_are_the_host_conversion_bit_for_bit() {
    let (batch, hwc) = (3, [5, 7, 3]); // 105 bytes per observation
    let obs: Vec<u8> = (0..batch * 105).map(|i| (i * 37 % 256) as u8).collect();
    assert!(obs.contains(&255) && obs.contains(&0) && obs.contains(&128));
    for layout in [InputLayout::Nchw, InputLayout::Nhwc] {
        let scale = 1.0 / 255.0;
        let host = obs_to_tensor(&obs, batch, hwc, scale, layout, &Device::flex());
        let gpu = obs_to_tensor(&obs, batch, hwc, scale, layout, &wgpu());
        assert_eq!(gpu.dims(), host.dims(), "{layout:?}");
        let (gpu, host) = (floats(gpu), floats(host));
        let differing = gpu
            .iter()
            .zip(&host)
            .filter(|(g, h)| g.to_bits() != h.to_bits())
            .count();
        assert_eq!(
            differing,
            0,
            "{layout:?}: {differing} of {} floats",
            host.len()
        );
    }
}

/// The same logits and the same uniform stream pick the same actions on wgpu (drawn on the
/// device, f32) as on flex (read back, drawn in f64), with log-probabilities to f32 rounding;
/// and the stream advances by one uniform per row on both, so the next draw agrees too.
#[test]
fn actions_drawn_on_wgpu_are_the_host_draws() {
    let (rows, num_actions) = (4096, 15);
    let mut make = StdRng::seed_from_u64(7);
    let logits: Vec<f32> = (0..rows * num_actions)
        .map(|i| match i % 5 {
            0 => make.random_range(-30.0..30.0), // near-one-hot rows
            _ => make.random_range(-3.0..3.0),
        })
        .collect();
    let tensor = |device: &Device| {
        Tensor::<2>::from_data(TensorData::new(logits.clone(), [rows, num_actions]), device)
    };
    let draw = |device: &Device| {
        let mut rng = StdRng::seed_from_u64(11);
        let (mut actions, mut logp) = (vec![0i64; rows], vec![0f32; rows]);
        if let Some(on_device) =
            hra_ppo::policy::act(tensor(device), &mut rng, &mut actions, &mut logp)
        {
            logp = floats(on_device);
        }
        (actions, logp, rng.random::<u64>())
    };
    let (cpu_actions, cpu_logp, cpu_next) = draw(&Device::flex());
    let (gpu_actions, gpu_logp, gpu_next) = draw(&wgpu());
    let differing: Vec<usize> = (0..rows)
        .filter(|&r| cpu_actions[r] != gpu_actions[r])
        .collect();
    assert!(
        differing.is_empty(),
        "rows {differing:?} drew different actions"
    );
    for r in 0..rows {
        let (c, g) = (cpu_logp[r], gpu_logp[r]);
        assert!(
            (c - g).abs() <= 1e-5 * (1.0 + c.abs()),
            "row {r}: log-prob {g} vs {c}"
        );
    }
    assert_eq!(gpu_next, cpu_next, "both draws took one uniform per row");
    let counts = (0..num_actions as i64)
        .map(|a| cpu_actions.iter().filter(|&&x| x == a).count())
        .filter(|&c| c > 0)
        .count();
    assert!(counts > num_actions / 2, "the draws cover most actions");
}

/// The values of a count of observations that changes from rollout to rollout (the truncated
/// episodes' final observations) run on a GPU in fixed batches, the last padded: the same
/// values as the CPU's one batch, none lost or shifted — 7 observations in batches of 3.
#[test]
fn values_in_fixed_batches_on_wgpu_are_the_cpu_values() {
    let net = support::tiny_impala_net();
    let (batch, hwc, heads) = (7, [8, 8, 3], 2);
    let obs: Vec<u8> = (0..batch * 192).map(|i| (i * 13 % 251) as u8).collect();
    let values = |device: &Device| {
        let model = hra_nets::ActorCritic::<hra_nets::Trunk>::new(&net, hwc, 5, heads, 3, device)
            .expect("net");
        hra_ppo::policy::values_in_batches_of(&model, &obs, batch, 3, device)
    };
    let (cpu, gpu) = (values(&Device::flex()), values(&wgpu()));
    assert_eq!(gpu.len(), batch * heads);
    for (k, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
        assert!(
            (g - c).abs() <= 1e-5 * (1.0 + c.abs()),
            "value {k}: {g} vs {c}"
        );
    }
}
