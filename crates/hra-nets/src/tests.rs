//! hra-nets unit tests: parameter counts, shapes, init statistics, −∞ pooling, the relu-skip
//! quirk, seeded determinism and backend agreement (algorithms.md §1.3).

use super::*;
use burn::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;

use crate::layers::{self, Init};
use burn::module::{ModuleVisitor, Param};

fn flex() -> Device {
    Device::flex()
}

fn impala() -> NetConfig {
    NetConfig::default()
}

fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec_as::<f32>().expect("f32 data")
}

#[test]
fn impala_parameter_count_matches_the_author_net() {
    // §1.3: 64×64×3, 15 actions, 1 head = 626,256; a 5-head critic adds 1,028.
    let one = ActorCritic::new(&impala(), [64, 64, 3], 15, 1, 0, &flex()).expect("valid net");
    assert_eq!(one.num_params(), 626_256);
    let five = ActorCritic::new(&impala(), [64, 64, 3], 15, 5, 0, &flex()).expect("valid net");
    assert_eq!(five.num_params(), 626_256 + 1_028);
}

#[test]
fn impala_stage_counts() {
    // stage1 9,728; stage2 41,632; stage3 46,240; fc 524,544 (§1.3).
    let net = ActorCritic::new(&impala(), [64, 64, 3], 15, 1, 0, &flex()).expect("valid net");
    let Trunk::Impala(t) = &net.trunk else {
        panic!("impala trunk")
    };
    let counts: Vec<usize> = t.stages.iter().map(|s| s.num_params()).collect();
    assert_eq!(counts, vec![9_728, 41_632, 46_240]);
    assert_eq!(t.fc.num_params(), 524_544);
    assert_eq!(net.values.num_params(), 257);
    assert_eq!(net.policy.num_params(), 3_855);
}

#[test]
fn output_shapes_for_every_trunk_and_input() {
    let d = flex();
    let cases: Vec<(NetConfig, [usize; 3])> = vec![
        (impala(), [64, 64, 3]),
        (impala(), [56, 56, 3]),
        (impala(), [7, 7, 3]),
        (
            NetConfig {
                arch: Arch::MinigridCnn,
                ..impala()
            },
            [7, 7, 3],
        ),
        (
            NetConfig {
                arch: Arch::MinigridCnn,
                ..impala()
            },
            [9, 11, 3],
        ),
    ];
    for (cfg, hwc) in cases {
        let net = ActorCritic::new(&cfg, hwc, 7, 5, 1, &d).expect("valid net");
        let obs = vec![3u8; 4 * hwc.iter().product::<usize>()];
        let (logits, values) = net.forward(net.obs_tensor(&obs, 4, &d));
        assert_eq!(logits.dims(), [4, 7], "{:?} {hwc:?}", cfg.arch);
        assert_eq!(values.dims(), [4, 5], "{:?} {hwc:?}", cfg.arch);
    }
}

#[test]
fn minigrid_cnn_matches_rl_starter_sizes() {
    assert_eq!(minigrid_cnn::embedding_size(7, 7), Some(64));
    assert_eq!(minigrid_cnn::embedding_size(5, 5), None);
    // conv 3→16 (2×2) 208 + 16→32 2,080 + 32→64 8,256; actor 64·64+64 + 64·7+7; critic 64·64+64 + 64·1+1.
    let cfg = NetConfig {
        arch: Arch::MinigridCnn,
        ..impala()
    };
    let net = ActorCritic::new(&cfg, [7, 7, 3], 7, 1, 0, &flex()).expect("valid net");
    assert_eq!(
        net.num_params(),
        208 + 2_080 + 8_256 + (4_160 + 455) + (4_160 + 65)
    );
    let err = ActorCritic::new(&cfg, [5, 5, 3], 7, 1, 0, &flex()).expect_err("too small");
    assert_eq!(err.field, NetField::Arch, "{err}");
    assert!(err.problem.contains("7x7"), "{err}");
}

/// Collects every float parameter's values, in visit order.
struct Collect(Vec<(Vec<usize>, Vec<f32>)>);
impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        let v = p.val();
        self.0.push((v.dims().to_vec(), floats(v)));
    }
}

#[test]
fn init_statistics_follow_the_author() {
    let net = ActorCritic::new(&impala(), [64, 64, 3], 15, 5, 9, &flex()).expect("valid net");
    let Trunk::Impala(t) = &net.trunk else {
        panic!("impala trunk")
    };
    // Conv weights: Xavier uniform with fan = channels × 9, zero bias.
    let mut c = Collect(Vec::new());
    t.stages[1].visit(&mut c);
    let (shape, w) = &c.0[0];
    assert_eq!(shape, &vec![32, 16, 3, 3]);
    let bound = (6.0f32 / ((16 + 32) * 9) as f32).sqrt();
    assert!(w.iter().all(|x| x.abs() <= bound));
    let max = w.iter().fold(0f32, |m, x| m.max(x.abs()));
    assert!(
        max > 0.9 * bound,
        "uniform fills its range: {max} vs {bound}"
    );
    assert!(c.0[1].1.iter().all(|b| *b == 0.0), "conv bias 0");
    // fc: orthogonal gain √2 → W^T W = 2 I for the [2048, 256] Burn weight (columns orthogonal).
    let w = floats(t.fc.weight.val());
    for (a, b) in [(0usize, 0usize), (3, 3), (0, 1), (10, 200)] {
        let dot: f32 = (0..2048).map(|i| w[i * 256 + a] * w[i * 256 + b]).sum();
        let want = if a == b { 2.0 } else { 0.0 };
        assert!((dot - want).abs() < 1e-3, "fc col {a}·{b} = {dot}");
    }
    // Actor gain 0.01: every one of the 15 output columns has norm 0.01; critic gain 1.
    let a = floats(net.policy.out.weight.val());
    let n0: f32 = (0..256).map(|i| a[i * 15].powi(2)).sum::<f32>().sqrt();
    assert!((n0 - 0.01).abs() < 1e-5, "actor norm {n0}");
    let v = floats(net.values.out.weight.val());
    let n4: f32 = (0..256).map(|i| v[i * 5 + 4].powi(2)).sum::<f32>().sqrt();
    assert!((n4 - 1.0).abs() < 1e-4, "critic norm {n4}");
    assert!(
        floats(net.values.out.bias.as_ref().expect("bias").val())
            .iter()
            .all(|b| *b == 0.0)
    );
}

#[test]
fn max_pool_pads_with_negative_infinity() {
    // §1.5: all-negative input with padding 1 must not return 0 at the borders.
    let d = flex();
    let seq = impala::ConvSequence::new(1, 1, true, &mut StdRng::seed_from_u64(0), &d);
    let x = Tensor::<4>::from_data(TensorData::new(vec![-1f32; 16], [1, 1, 4, 4]), &d);
    let pooled = floats(seq.pool.forward(x));
    assert_eq!(pooled, vec![-1.0; 4]);
}

#[test]
fn relu_skip_carries_relu_of_the_input() {
    // Zero-bias convs on an all-negative input: relu(x) = 0, so every conv sees 0 and outputs 0.
    // Author's block: y = relu(x) + 0 = 0. Textbook block: y = x + 0 = x.
    let d = flex();
    let x = || Tensor::<4>::from_data(TensorData::new(vec![-2f32; 2 * 9], [1, 2, 3, 3]), &d);
    let quirk = impala::ResBlock::new(2, true, &mut StdRng::seed_from_u64(0), &d);
    assert!(floats(quirk.forward(x())).iter().all(|v| *v == 0.0));
    let plain = impala::ResBlock::new(2, false, &mut StdRng::seed_from_u64(0), &d);
    assert!(floats(plain.forward(x())).iter().all(|v| *v == -2.0));
}

fn logits_of(seed: u64, device: &Device) -> (Vec<f32>, Vec<f32>) {
    let hwc = [7, 7, 3];
    let net = ActorCritic::new(&impala(), hwc, 7, 3, seed, device).expect("valid net");
    let obs: Vec<u8> = (0..2 * 147).map(|i| (i * 7 % 11) as u8).collect();
    let (l, v) = net.forward(net.obs_tensor(&obs, 2, device));
    (floats(l), floats(v))
}

#[test]
fn same_seed_same_network_different_seed_different_network() {
    let d = flex();
    assert_eq!(logits_of(5, &d), logits_of(5, &d));
    assert_ne!(logits_of(5, &d).1, logits_of(6, &d).1);
}

#[test]
#[allow(deprecated)] // Device::ndarray is deprecated upstream (burn.md G8); we support it on purpose.
fn flex_and_ndarray_agree_on_the_same_seed() {
    let (lf, vf) = logits_of(11, &flex());
    let (ln, vn) = logits_of(11, &Device::ndarray());
    for (a, b) in lf.iter().chain(&vf).zip(ln.iter().chain(&vn)) {
        assert!((a - b).abs() <= 1e-5 * (1.0 + a.abs()), "{a} vs {b}");
    }
}

#[test]
fn obs_to_tensor_is_chw_or_hwc_times_scale() {
    let d = flex();
    // One 1×2×3 HWC observation: pixel (0,0) = [1,2,3], pixel (0,1) = [4,5,6].
    let t = obs_to_tensor(
        &[1, 2, 3, 4, 5, 6],
        1,
        [1, 2, 3],
        0.5,
        InputLayout::Nchw,
        &d,
    );
    assert_eq!(t.dims(), [1, 3, 1, 2]);
    assert_eq!(floats(t), vec![0.5, 2.0, 1.0, 2.5, 1.5, 3.0]);
    let t = obs_to_tensor(
        &[1, 2, 3, 4, 5, 6],
        1,
        [1, 2, 3],
        0.5,
        InputLayout::Nhwc,
        &d,
    );
    assert_eq!(t.dims(), [1, 1, 2, 3]);
    assert_eq!(floats(t), vec![0.5, 1.0, 1.5, 2.0, 2.5, 3.0]);
}

/// The rl-starter CNN written with Burn's NCHW `Conv2d` / `MaxPool2d`, drawing the same weights in
/// the same order: the reference our channels-last trunk must equal.
fn reference_minigrid_embedding(obs: &[u8], batch: usize, hwc: [usize; 3], seed: u64) -> Vec<f32> {
    use burn::nn::pool::MaxPool2dConfig;
    use burn::tensor::activation::relu;
    let d = flex();
    let mut rng = StdRng::seed_from_u64(seed);
    let c0 = layers::conv(hwc[2], 16, 2, 0, Init::TorchDefault, &mut rng, &d);
    let c1 = layers::conv(16, 32, 2, 0, Init::TorchDefault, &mut rng, &d);
    let c2 = layers::conv(32, 64, 2, 0, Init::TorchDefault, &mut rng, &d);
    let pool = MaxPool2dConfig::new([2, 2]).with_strides([2, 2]).init();
    let x = obs_to_tensor(obs, batch, hwc, 0.1, InputLayout::Nchw, &d);
    let x = pool.forward(relu(c0.forward(x)));
    let x = relu(c2.forward(relu(c1.forward(x))));
    floats(x.flatten::<2>(1, 3))
}

#[test]
fn channels_last_minigrid_cnn_equals_the_nchw_reference() {
    let d = flex();
    for hwc in [[7, 7, 3], [9, 11, 3]] {
        let obs: Vec<u8> = (0..3 * hwc.iter().product::<usize>())
            .map(|i| (i * 7 % 11) as u8)
            .collect();
        let mut rng = StdRng::seed_from_u64(4);
        let trunk = MinigridCnn::new(hwc[2], &mut rng, &d);
        let patches = obs_to_tensor(
            &obs,
            3,
            hwc,
            0.1,
            InputLayout::PoolWindowPatches { kernel: 2 },
            &d,
        );
        let ours = floats(trunk.forward(patches));
        let want = reference_minigrid_embedding(&obs, 3, hwc, 4);
        assert_eq!(ours.len(), want.len(), "{hwc:?}");
        for (a, b) in ours.iter().zip(&want) {
            assert!(
                (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                "{hwc:?}: {a} vs {b}"
            );
        }
    }
}

/// FNV-1a over the bit patterns of every parameter (visit order, with shapes) of a network.
fn weight_fingerprint(net: &ActorCritic) -> u64 {
    let mut c = Collect(Vec::new());
    net.visit(&mut c);
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x100_0000_01b3);
        }
    };
    for (shape, values) in &c.0 {
        for &d in shape {
            eat(d as u64);
        }
        for v in values {
            eat(v.to_bits() as u64);
        }
    }
    h
}

#[test]
fn impala_and_minigrid_cnn_weights_are_golden() {
    // Recorded before the APDAC net was added: adding an architecture must not move a single bit
    // of the existing ones (same seed → same weights). Weights are drawn on the host, so their
    // fingerprints are exact on every machine; outputs go through the backend's kernels, so they
    // are compared with a tolerance.
    let d = flex();
    let minigrid = NetConfig {
        arch: Arch::MinigridCnn,
        obs_scale: 0.1,
        ..impala()
    };
    let fingerprint = |cfg: &NetConfig, hwc, actions, heads, seed| {
        weight_fingerprint(&ActorCritic::new(cfg, hwc, actions, heads, seed, &d).expect("net"))
    };
    assert_eq!(
        fingerprint(&impala(), [64, 64, 3], 15, 1, 7),
        0x42c9_55d5_e0da_6ab5
    );
    assert_eq!(
        fingerprint(&impala(), [7, 7, 3], 7, 5, 3),
        0x8dc4_80fb_a314_ffa0
    );
    assert_eq!(
        fingerprint(&minigrid, [7, 7, 3], 7, 5, 3),
        0x2a49_4779_fec6_d76d
    );
    const OUT_BITS: [u32; 20] = [
        3090879457, 3087016441, 901233521, 930360616, 3079132450, 3087622245, 915782495,
        3088840204, 3084307872, 914210902, 934435644, 3064785478, 3088842117, 902395170, 999585455,
        3146668240, 1008818053, 999153781, 3146489138, 1008006863,
    ];
    let (l, v) = logits_of(5, &d);
    let got: Vec<f32> = l.into_iter().chain(v).collect();
    assert_eq!(got.len(), OUT_BITS.len());
    for (a, bits) in got.iter().zip(OUT_BITS) {
        let b = f32::from_bits(bits);
        assert!((a - b).abs() <= 1e-4 * b.abs() + 1e-10, "{a} vs {b}");
    }
}

#[test]
fn apdac_is_selected_by_its_serde_name() {
    // `net.arch = "apdac"` in a run config (kebab-case like "minigrid-cnn").
    use serde::Deserialize;
    use serde::de::IntoDeserializer;
    use serde::de::value::{Error, StrDeserializer};
    let de: StrDeserializer<'_, Error> = "apdac".into_deserializer();
    assert_eq!(Arch::deserialize(de), Ok(Arch::Apdac));
}

/// The APDAC network is hra-apdac's: this crate's trunks refuse `arch = "apdac"`, naming the
/// field.
#[test]
fn apdac_is_not_built_by_this_crates_trunks() {
    let cfg = NetConfig {
        arch: Arch::Apdac,
        ..NetConfig::default()
    };
    let err = ActorCritic::new(&cfg, [64, 64, 3], 15, 1, 0, &flex()).expect_err("hra-apdac's");
    assert_eq!(err.field, NetField::Arch, "{err}");
}
