//! APDAC network tests (algorithms.md §2.1, §2.3): parameter counts, shapes, the SE block by hand,
//! SE init, gradient routing through the two branches, resolve errors, seeded determinism and
//! backend agreement; the NHWC path against Burn's (moved whole from hra-nets with the network).
#![allow(deprecated)] // Device::ndarray: burn-ndarray is deprecated upstream, still supported here.

use super::*;
use crate::net::{ApdacBranch, AttnResBlock};
use burn::module::{ModuleVisitor, Param};
use burn::nn::Linear;
use burn::prelude::*;
use burn::tensor::Gradients;
use hra_nets::squeeze_excite::SqueezeExcite;
use hra_nets::{Arch, InputLayout, NetConfig, NetField, TrunkModule, obs_to_tensor};
use rand::SeedableRng;
use rand::rngs::StdRng;

fn flex() -> Device {
    Device::flex()
}

fn apdac() -> NetConfig {
    NetConfig {
        arch: Arch::Apdac,
        ..NetConfig::default()
    }
}

fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec_as::<f32>().expect("f32 data")
}

fn net(hwc: [usize; 3], actions: usize, heads: usize, seed: u64, d: &Device) -> ApdacNet {
    let resolved = apdac()
        .resolve(hwc, actions, heads)
        .expect("valid apdac config");
    ApdacNet::init(&resolved, seed, d).expect("valid apdac net")
}

fn parts(net: &ApdacNet) -> &ApdacTrunk {
    let Trunk::Apdac(t) = &net.trunk;
    t
}

/// A branch's parameters without its fc: convolutions and SE blocks.
fn branch_body_params(b: &ApdacBranch) -> usize {
    b.num_params() - b.fc.num_params()
}

fn branch_se_blocks(b: &ApdacBranch) -> [&SqueezeExcite; 4] {
    [&b.se_in, &b.se_pool, &b.res0.se, &b.res1.se]
}

#[test]
fn apdac_parameter_counts_match_the_author_net_on_64x64() {
    // §2.1 (15 actions): shared 51,360; each branch 47,264 (46,240 in convolutions + 4 SE × 256);
    // the two fcs 1,049,088; critic 257; actor 3,855; total 1,199,088.
    let one = net([64, 64, 3], 15, 1, 0, &flex());
    assert_eq!(one.num_params(), 1_199_088);
    let t = parts(&one);
    assert_eq!(
        t.stages.iter().map(|s| s.num_params()).sum::<usize>(),
        51_360
    );
    assert_eq!(
        t.stages.iter().map(|s| s.num_params()).collect::<Vec<_>>(),
        vec![9_728, 41_632]
    );
    for b in [&t.value, &t.policy] {
        assert_eq!(branch_body_params(b), 47_264);
        for se in branch_se_blocks(b) {
            assert_eq!(se.num_params(), 256);
        }
        let convs = b.conv.num_params()
            + b.res0.conv0.num_params()
            + b.res0.conv1.num_params()
            + b.res1.conv0.num_params()
            + b.res1.conv1.num_params();
        assert_eq!(convs, 46_240);
        assert_eq!(b.fc.weight.val().dims(), [2048, 256]);
    }
    assert_eq!(
        t.value.fc.num_params() + t.policy.fc.num_params(),
        1_049_088
    );
    assert_eq!(one.values.num_params(), 257);
    assert_eq!(one.policy.num_params(), 3_855);
    assert_eq!(t.num_params() + 257 + 3_855, 1_199_088);

    // HRA on APDAC (§2.3): one critic Linear(256 → n_γ), 256·5 + 5 = 1,285.
    let five = net([64, 64, 3], 15, 5, 0, &flex());
    assert_eq!(five.values.num_params(), 256 * 5 + 5);
    assert_eq!(five.num_params(), 1_199_088 + 1_028);
}

#[test]
fn apdac_parameter_counts_on_56x56() {
    // MiniGrid RGB: 56 → 28 → 14 → 7, fc input 32·7·7 = 1568; only the fcs change.
    assert_eq!(crate::net::flat_size([56, 56], 32), 1_568);
    assert_eq!(crate::net::flat_size([64, 64], 32), 2_048);
    let fc = 1_568 * 256 + 256; // 401,664
    let one = net([56, 56, 3], 15, 1, 0, &flex());
    let t = parts(&one);
    assert_eq!(t.value.fc.weight.val().dims(), [1_568, 256]);
    assert_eq!(t.value.fc.num_params(), fc);
    assert_eq!(branch_body_params(&t.policy), 47_264);
    let total = 51_360 + 2 * 47_264 + 2 * fc + 257 + 3_855;
    assert_eq!(total, 953_328);
    assert_eq!(one.num_params(), total);
    let five = net([56, 56, 3], 15, 5, 0, &flex());
    assert_eq!(five.num_params(), total + 1_028);
}

#[test]
fn apdac_output_shapes_and_layout() {
    let d = flex();
    for hwc in [[64, 64, 3], [56, 56, 3], [7, 7, 3]] {
        for heads in [1, 5] {
            let net = net(hwc, 15, heads, 1, &d);
            assert_eq!(net.input_layout(), InputLayout::Nchw);
            assert_eq!((net.num_actions(), net.num_heads()), (15, heads));
            let obs: Vec<u8> = (0..2 * hwc.iter().product::<usize>())
                .map(|i| (i * 31 % 256) as u8)
                .collect();
            let x = net.obs_tensor(&obs, 2, &d);
            assert_eq!(x.dims(), [2, 3, hwc[0], hwc[1]]);
            let t = parts(&net);
            let shared = t.shared(x.clone());
            let q = |s: usize| s.div_ceil(2).div_ceil(2);
            assert_eq!(shared.dims(), [2, 32, q(hwc[0]), q(hwc[1])]);
            let (fp, fv) = t.forward(x.clone());
            assert_eq!((fp.dims(), fv.dims()), ([2, 256], [2, 256]));
            let (fp, fv) = (floats(fp), floats(fv));
            assert_ne!(fp, fv, "two branches, two features");
            assert_eq!(floats(t.policy_feature(x.clone())), fp);
            assert_eq!(floats(t.value_feature(x.clone())), fv);
            assert_eq!(
                floats(TrunkModule::forward(&net.trunk, x.clone())),
                fp,
                "Trunk::forward = actor's"
            );
            let (logits, values) = net.forward(x);
            assert_eq!(logits.dims(), [2, 15], "{hwc:?}");
            assert_eq!(values.dims(), [2, heads], "{hwc:?}");
            assert!(
                floats(logits)
                    .iter()
                    .chain(&floats(values))
                    .all(|v| v.is_finite())
            );
        }
    }
}

#[test]
fn apdac_squeeze_excite_by_hand() {
    // C = 8 → bottleneck 1. Channel c of sample 0 holds [c, c, c+1, c+1] (mean c + ½); sample 1 is
    // its negative. fc1 = [1, −1, 0, 0, 0, 0, 0, ½] so z₀ = 0.5 − 1.5 + ½·7.5 = 2.75 and
    // z₁ = −2.75 → ReLU → 0; fc2 = [0, 1, −1, 2, −2, 0.5, 3, −0.25], gate_c = σ(fc2_c · z).
    // Sample 1's gates are all σ(0) = ½: its output is exactly x / 2.
    let d = flex();
    let w1 = [1f32, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5];
    let w2 = [0f32, 1.0, -1.0, 2.0, -2.0, 0.5, 3.0, -0.25];
    let se = SqueezeExcite {
        fc1: Linear {
            weight: Param::from_data(TensorData::new(w1.to_vec(), [8, 1]), &d),
            bias: None,
        },
        fc2: Linear {
            weight: Param::from_data(TensorData::new(w2.to_vec(), [1, 8]), &d),
            bias: None,
        },
    };
    let mut x = Vec::new();
    for sign in [1f32, -1.0] {
        for c in 0..8 {
            let c = c as f32;
            x.extend([c, c, c + 1.0, c + 1.0].map(|v| sign * v));
        }
    }
    let got = floats(se.forward(Tensor::<4>::from_data(
        TensorData::new(x.clone(), [2, 8, 2, 2]),
        &d,
    )));
    let sigmoid = |t: f64| 1.0 / (1.0 + (-t).exp());
    let z0: f64 = 0.5 - 1.5 + 0.5 * 7.5;
    assert_eq!(z0, 2.75);
    for (i, (&g, &xi)) in got.iter().zip(&x).enumerate() {
        let (b, c) = (i / 32, (i / 4) % 8);
        let gate = if b == 0 {
            sigmoid(w2[c] as f64 * z0)
        } else {
            0.5
        };
        let want = xi as f64 * gate;
        assert!((g as f64 - want).abs() < 1e-6, "[{b}, {c}]: {g} vs {want}");
    }
    // Spot values: channel 1 of sample 0 is [1, 1, 2, 2] · σ(2.75) = [0.9399, …, 1.8798].
    assert!((got[4] - 0.939_913).abs() < 1e-5, "{}", got[4]);
    assert!((got[6] - 1.879_826).abs() < 1e-5, "{}", got[6]);
    // Channel 0 (fc2 weight 0): gate ½.
    assert_eq!(&got[..4], &[0.0, 0.0, 0.5, 0.5]);
}

/// Collects every float parameter's shape and values, in visit order.
struct Collect(Vec<(Vec<usize>, Vec<f32>)>);
impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        let v = p.val();
        self.0.push((v.dims().to_vec(), floats(v)));
    }
}

fn params_of<M: Module>(m: &M) -> Vec<(Vec<usize>, Vec<f32>)> {
    let mut c = Collect(Vec::new());
    m.visit(&mut c);
    c.0
}

#[test]
fn apdac_se_linears_keep_pytorch_default_init() {
    // U(±1/sqrt(fan_in)): ±0.177 for 32 → 4, ±0.5 for 4 → 32; no bias.
    let net = net([64, 64, 3], 15, 1, 3, &flex());
    let t = parts(&net);
    let mut all = Vec::new();
    for b in [&t.value, &t.policy] {
        for se in branch_se_blocks(b) {
            assert!(se.fc1.bias.is_none() && se.fc2.bias.is_none());
            let p = params_of(se);
            assert_eq!(p.len(), 2, "two weights, no bias");
            for ((shape, w), want_shape) in p.iter().zip([[32usize, 4], [4, 32]]) {
                assert_eq!(shape, &want_shape.to_vec(), "Burn's [in, out] layout");
                let bound = 1.0 / (shape[0] as f32).sqrt();
                assert!(w.iter().all(|x| x.abs() <= bound), "within ±{bound}");
                let max = w.iter().fold(0f32, |m, x| m.max(x.abs()));
                assert!(max > 0.7 * bound, "fills its range: {max} vs {bound}");
                assert!(w.iter().any(|x| *x != w[0]), "not all equal");
            }
            all.push(p);
        }
    }
    // Eight SE blocks, eight different draws.
    for i in 0..all.len() {
        for j in i + 1..all.len() {
            assert_ne!(all[i], all[j], "SE {i} and {j}");
        }
    }
    assert!((1.0f32 / 32f32.sqrt() - 0.177).abs() < 1e-3);
}

#[test]
fn apdac_other_layers_follow_the_impala_init() {
    let net = net([64, 64, 3], 15, 5, 9, &flex());
    let t = parts(&net);
    for b in [&t.value, &t.policy] {
        // Branch conv: Xavier uniform over (32 + 32)·9, zero bias.
        let w = floats(b.conv.weight.val());
        let bound = (6.0f32 / (64 * 9) as f32).sqrt();
        assert!(w.iter().all(|x| x.abs() <= bound));
        assert!(
            floats(b.conv.bias.as_ref().expect("bias").val())
                .iter()
                .all(|x| *x == 0.0)
        );
        // fc: orthogonal √2, columns of the [2048, 256] weight have squared norm 2.
        let w = floats(b.fc.weight.val());
        let n: f32 = (0..2048).map(|i| w[i * 256 + 7].powi(2)).sum();
        assert!((n - 2.0).abs() < 1e-3, "{n}");
    }
    let a = floats(net.policy.out.weight.val());
    let n0: f32 = (0..256).map(|i| a[i * 15].powi(2)).sum::<f32>().sqrt();
    assert!((n0 - 0.01).abs() < 1e-5, "actor norm {n0}");
    let v = floats(net.values.out.weight.val());
    let n4: f32 = (0..256).map(|i| v[i * 5 + 4].powi(2)).sum::<f32>().sqrt();
    assert!((n4 - 1.0).abs() < 1e-4, "critic norm {n4}");
    // The two branches are drawn separately (no weight sharing).
    assert_ne!(params_of(&t.value), params_of(&t.policy));
}

#[test]
fn apdac_attention_block_relu_skip() {
    // Zero-bias convs on an all-negative input: relu(x) = 0, the convs output 0 and SE(0) = 0.
    // Author's block: y = relu(x) + 0 = 0. Textbook block: y = x + 0 = x.
    let d = flex();
    let x = || Tensor::<4>::from_data(TensorData::new(vec![-2f32; 8 * 9], [1, 8, 3, 3]), &d);
    let quirk = AttnResBlock::new(8, true, &mut StdRng::seed_from_u64(0), &d);
    assert!(floats(quirk.forward(x())).iter().all(|v| *v == 0.0));
    let plain = AttnResBlock::new(8, false, &mut StdRng::seed_from_u64(0), &d);
    assert!(floats(plain.forward(x())).iter().all(|v| *v == -2.0));
}

/// Each float parameter's gradient (`None` where the loss does not reach it).
struct GradsOf<'a> {
    grads: &'a Gradients,
    out: Vec<Option<Vec<f32>>>,
}
impl ModuleVisitor for GradsOf<'_> {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        self.out.push(p.val().grad(self.grads).map(floats));
    }
}

fn grads_of<M: Module>(m: &M, grads: &Gradients) -> Vec<Option<Vec<f32>>> {
    let mut v = GradsOf {
        grads,
        out: Vec::new(),
    };
    m.visit(&mut v);
    v.out
}

/// Gradients per part: shared stages, value branch, policy branch, critic, actor.
struct PartGrads {
    shared: Vec<Option<Vec<f32>>>,
    value: Vec<Option<Vec<f32>>>,
    policy: Vec<Option<Vec<f32>>>,
    critic: Vec<Option<Vec<f32>>>,
    actor: Vec<Option<Vec<f32>>>,
}

fn is_zero(g: &Option<Vec<f32>>) -> bool {
    g.as_ref().is_none_or(|g| g.iter().all(|x| *x == 0.0))
}

fn is_nonzero(g: &Option<Vec<f32>>) -> bool {
    g.as_ref().is_some_and(|g| g.iter().any(|x| *x != 0.0))
}

/// Forward on a fresh graph, backward of `w_logits · Σ logits·gl + w_values · Σ values·gv`.
fn part_grads(net: &ApdacNet, w_logits: f32, w_values: f32, d: &Device) -> PartGrads {
    let (b, hwc) = (3, [12, 12, 3]);
    let obs: Vec<u8> = (0..b * 12 * 12 * 3).map(|i| (i * 37 % 251) as u8).collect();
    let x = obs_to_tensor(&obs, b, hwc, 1.0 / 255.0, InputLayout::Nchw, d);
    let (logits, values) = net.forward(x);
    let gl: Vec<f32> = (0..b * 5)
        .map(|i| ((i * 7 % 5) as f32 - 2.0) * 0.3)
        .collect();
    let gv: Vec<f32> = (0..b * 2).map(|i| (i as f32) - 2.5).collect();
    let gl = Tensor::<2>::from_data(TensorData::new(gl, [b, 5]), d);
    let gv = Tensor::<2>::from_data(TensorData::new(gv, [b, 2]), d);
    let loss = match (w_logits != 0.0, w_values != 0.0) {
        (true, true) => (logits * gl).sum() * w_logits + (values * gv).sum() * w_values,
        (true, false) => (logits * gl).sum() * w_logits,
        (false, true) => (values * gv).sum() * w_values,
        (false, false) => unreachable!("some loss"),
    };
    let grads = loss.backward();
    let t = parts(net);
    let shared: Vec<_> = t.stages.iter().flat_map(|s| grads_of(s, &grads)).collect();
    PartGrads {
        shared,
        value: grads_of(&t.value, &grads),
        policy: grads_of(&t.policy, &grads),
        critic: grads_of(&net.values, &grads),
        actor: grads_of(&net.policy, &grads),
    }
}

#[test]
fn apdac_gradients_route_through_their_own_branch() {
    // §2.1, gradient flow: the value loss reaches the shared stages only through the value branch,
    // the policy loss only through the policy branch, and the two add up in the shared stages.
    let d = flex().autodiff();
    // "Every parameter gets a gradient" needs a seed whose SE bottlenecks (4 ReLU units) are not
    // all dead on this batch: for about one seed in four, one SE's units are all negative at init,
    // its gate is the constant ½ and its two Linears get exactly zero gradient (as in PyTorch).
    let net = net([12, 12, 3], 5, 2, 1, &d);
    // A larger policy weight: the actor's gain 0.01 makes its gradients small.
    let (wl, wv) = (50.0, 1.0);

    let v = part_grads(&net, 0.0, wv, &d);
    assert!(
        v.policy.iter().chain(&v.actor).all(is_zero),
        "value loss leaks into the policy"
    );
    assert!(
        v.shared
            .iter()
            .chain(&v.value)
            .chain(&v.critic)
            .all(is_nonzero)
    );

    let p = part_grads(&net, wl, 0.0, &d);
    assert!(
        p.value.iter().chain(&p.critic).all(is_zero),
        "policy loss leaks into the critic"
    );
    assert!(
        p.shared
            .iter()
            .chain(&p.policy)
            .chain(&p.actor)
            .all(is_nonzero)
    );

    let both = part_grads(&net, wl, wv, &d);
    assert_eq!(both.shared.len(), v.shared.len());
    for (i, ((gb, gv), gp)) in both.shared.iter().zip(&v.shared).zip(&p.shared).enumerate() {
        let (gb, gv, gp) = (
            gb.as_ref().expect("grad"),
            gv.as_ref().expect("grad"),
            gp.as_ref().expect("grad"),
        );
        let sum: Vec<f64> = gv
            .iter()
            .zip(gp)
            .map(|(a, b)| *a as f64 + *b as f64)
            .collect();
        let err = gb
            .iter()
            .zip(&sum)
            .map(|(a, s)| (*a as f64 - s).powi(2))
            .sum::<f64>()
            .sqrt();
        let norm = sum.iter().map(|s| s * s).sum::<f64>().sqrt();
        assert!(
            err <= 1e-5 * norm,
            "shared param {i}: ‖both − (v + p)‖ = {err}, ‖v + p‖ = {norm}"
        );
        // Both contributions matter (neither branch's share is negligible).
        let nv = gv.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
        let np = gp.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
        assert!(nv > 0.0 && np > 0.0);
    }
    // Each head's gradient equals its own loss's alone.
    for (a, b) in both
        .value
        .iter()
        .zip(&v.value)
        .chain(both.policy.iter().zip(&p.policy))
    {
        let (a, b) = (a.as_ref().expect("grad"), b.as_ref().expect("grad"));
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-5 * (1.0 + y.abs()), "{x} vs {y}");
        }
    }
}

#[test]
fn apdac_resolve_errors_name_the_fix() {
    let shape = [64, 64, 3];
    for channels in [vec![16, 32], vec![16, 32, 32, 32], vec![], vec![16, 0, 32]] {
        let cfg = NetConfig {
            channels: channels.clone(),
            ..apdac()
        };
        let err = cfg.resolve(shape, 15, 1).expect_err("bad channels");
        assert_eq!(err.field, NetField::Channels, "{channels:?}: {err}");
        assert!(err.problem.contains("exactly 3"), "{err}");
        assert!(err.problem.contains("[16, 32, 32]"), "{err}");
    }
    for channels in [vec![16, 4, 32], vec![16, 32, 7]] {
        let cfg = NetConfig {
            channels,
            ..apdac()
        };
        let err = cfg
            .resolve(shape, 15, 1)
            .expect_err("SE without bottleneck");
        assert_eq!(err.field, NetField::Channels, "{err}");
        assert!(err.problem.contains("at least 8"), "{err}");
    }
    // Stage 1 may be narrower than 8 (no SE sees it); non-multiples of 8 round down like PyTorch.
    let cfg = NetConfig {
        channels: vec![4, 12, 20],
        ..apdac()
    };
    let n = ApdacNet::init(&cfg.resolve([8, 8, 3], 4, 2).expect("valid"), 0, &flex())
        .expect("an apdac net");
    assert_eq!(parts(&n).value.se_pool.fc1.weight.val().dims(), [20, 2]);
    assert_eq!(parts(&n).value.se_in.fc1.weight.val().dims(), [12, 1]);
    let err = NetConfig {
        hidden: 0,
        ..apdac()
    }
    .resolve(shape, 15, 1)
    .expect_err("hidden 0");
    assert_eq!(err.field, NetField::Hidden);
    // A 1×1 observation still works (every stage keeps one pixel).
    assert!(apdac().resolve([1, 1, 3], 15, 1).is_ok());
}

#[test]
fn apdac_constant_values_zero_the_critic() {
    let d = flex();
    let net = net([16, 16, 3], 6, 3, 2, &d).with_constant_values(1.25);
    let obs: Vec<u8> = (0..2 * 16 * 16 * 3).map(|i| (i * 13 % 256) as u8).collect();
    let (logits, values) = net.forward(net.obs_tensor(&obs, 2, &d));
    assert_eq!(floats(values), vec![1.25; 6]);
    assert!(floats(logits).iter().any(|l| *l != 0.0));
}

fn outputs_of(seed: u64, device: &Device) -> (Vec<f32>, Vec<f32>) {
    let hwc = [20, 20, 3];
    let net = net(hwc, 7, 3, seed, device);
    let obs: Vec<u8> = (0..2 * 20 * 20 * 3).map(|i| (i * 7 % 251) as u8).collect();
    let (l, v) = net.forward(net.obs_tensor(&obs, 2, device));
    (floats(l), floats(v))
}

#[test]
fn apdac_same_seed_same_network_different_seed_different_network() {
    let d = flex();
    let a = params_of(&net([20, 20, 3], 7, 3, 5, &d));
    assert_eq!(a, params_of(&net([20, 20, 3], 7, 3, 5, &d)));
    assert_ne!(a, params_of(&net([20, 20, 3], 7, 3, 6, &d)));
    assert_eq!(outputs_of(5, &d), outputs_of(5, &d));
    assert_ne!(outputs_of(5, &d).1, outputs_of(6, &d).1);
}

#[test]
#[allow(deprecated)] // Device::ndarray is deprecated upstream (burn.md G8); we support it on purpose.
fn apdac_flex_and_ndarray_agree_on_the_same_seed() {
    let (lf, vf) = outputs_of(11, &flex());
    let (ln, vn) = outputs_of(11, &Device::ndarray());
    assert_eq!((lf.len(), vf.len()), (14, 6));
    for (a, b) in lf.iter().chain(&vf).zip(ln.iter().chain(&vn)) {
        assert!((a - b).abs() <= 1e-4 * (1.0 + a.abs()), "{a} vs {b}");
    }
}

fn devices() -> Vec<Device> {
    vec![Device::flex(), Device::ndarray()]
}

/// `max |a − b| / max |b|`.
fn rel_err<const D: usize>(a: &Tensor<D>, b: &Tensor<D>) -> f32 {
    assert_eq!(a.dims(), b.dims());
    let (a, b) = (floats(a.clone()), floats(b.clone()));
    let scale = b.iter().fold(0f32, |m, v| m.max(v.abs())).max(1e-12);
    a.iter()
        .zip(&b)
        .fold(0f32, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// The APDAC trunk (shared stages, two attention branches) on the NHWC path equals its Burn
/// path, forward and backward.
/// A tensor of uniform values in [-1, 1) drawn from `rng` on the host, so a test's inputs are the
/// same every run.
fn seeded_uniform<const D: usize>(
    shape: [usize; D],
    rng: &mut StdRng,
    device: &Device,
) -> Tensor<D> {
    use rand::Rng;
    let values: Vec<f32> = (0..shape.iter().product::<usize>())
        .map(|_| rng.random_range(-1.0f32..1.0))
        .collect();
    Tensor::from_data(TensorData::new(values, shape), device)
}

#[test]
fn apdac_trunk_nhwc_equals_burn_path() {
    for device in devices() {
        let device = device.autodiff();
        let mut rng = StdRng::seed_from_u64(11);
        let trunk = ApdacTrunk::new(3, [20, 20], [16, 32, 32], 64, true, &mut rng, &device);
        let x = seeded_uniform([4, 3, 20, 20], &mut rng, &device).require_grad();
        // Burn path: the NCHW modules called directly.
        let shared = trunk.shared(x.clone());
        let (ref_p, ref_v) = (
            trunk.policy.forward(shared.clone()),
            trunk.value.forward(shared),
        );
        let probe_p = seeded_uniform(ref_p.dims(), &mut rng, &device);
        let probe_v = seeded_uniform(ref_v.dims(), &mut rng, &device);
        let loss =
            (ref_p.clone() * probe_p.clone()).sum() + (ref_v.clone() * probe_v.clone()).sum();
        let grads = loss.backward();
        let ref_dx = x.grad(&grads).unwrap();
        let ref_dw = trunk.policy.res1.conv1.weight.val().grad(&grads).unwrap();

        let x2 = x.clone().detach().require_grad();
        let (p, v) = trunk.forward(x2.clone()); // NHWC on flex and ndarray
        assert!(rel_err(&p, &ref_p) < 1e-5, "policy feature");
        assert!(rel_err(&v, &ref_v) < 1e-5, "value feature");
        let grads = ((p * probe_p).sum() + (v * probe_v).sum()).backward();
        assert!(rel_err(&x2.grad(&grads).unwrap(), &ref_dx) < 1e-5, "dx");
        let dw = trunk.policy.res1.conv1.weight.val().grad(&grads).unwrap();
        assert!(rel_err(&dw, &ref_dw) < 1e-5, "policy res1.conv1 dw");
        assert!(rel_err(&trunk.value_feature(x.clone()), &ref_v) < 1e-5);
        assert!(rel_err(&trunk.policy_feature(x), &ref_p) < 1e-5);
    }
}

/// The checkpoint layout of APDAC runs written when the APDAC trunk was a variant of
/// `hra_nets::Trunk`: every trunk parameter sits under `trunk.Apdac.` (the record key is the
/// module path), so those checkpoints load into [`Trunk`].
#[test]
fn apdac_record_keys_stay_under_trunk_apdac() {
    #[derive(Default)]
    struct Paths {
        stack: Vec<String>,
        found: Vec<String>,
    }
    impl ModuleVisitor for Paths {
        fn enter_module(&mut self, name: &str, _container_type: &str) {
            self.stack.push(name.to_string());
        }
        fn exit_module(&mut self, _name: &str, _container_type: &str) {
            self.stack.pop();
        }
        fn visit_float<const D: usize>(&mut self, _param: &Param<Tensor<D>>) {
            self.found.push(self.stack.join("."));
        }
    }
    let mut paths = Paths::default();
    net([16, 16, 3], 6, 2, 0, &flex()).visit(&mut paths);
    let trunk: Vec<&String> = paths
        .found
        .iter()
        .filter(|p| p.starts_with("trunk"))
        .collect();
    assert!(!trunk.is_empty());
    assert!(
        trunk.iter().all(|p| p.starts_with("trunk.Apdac.")),
        "{trunk:?}"
    );
    assert!(
        paths
            .found
            .iter()
            .any(|p| p.starts_with("trunk.Apdac.policy.res1.conv1"))
    );
}

/// [`Trunk`] builds the APDAC network alone; another architecture is an error naming `net.arch`.
#[test]
fn the_apdac_trunk_refuses_other_architectures() {
    let cfg = NetConfig {
        arch: Arch::Impala,
        ..NetConfig::default()
    };
    let resolved = cfg
        .resolve([64, 64, 3], 15, 1)
        .expect("a valid IMPALA config");
    let err = ApdacNet::init(&resolved, 0, &flex()).expect_err("not APDAC");
    assert_eq!(err.field, NetField::Arch, "{err}");
}
