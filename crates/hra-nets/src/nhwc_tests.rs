//! The NHWC kernels against Burn's `Conv2d` / `MaxPool2d`, forward and backward, on flex and
//! ndarray (issue: equal within 1e-5 relative), and their determinism across thread counts.
#![allow(deprecated)] // Device::ndarray: burn-ndarray is deprecated upstream, still supported here.

use burn::module::Param;
use burn::nn::PaddingConfig2d;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::MaxPool2dConfig;
use burn::prelude::*;
use burn::tensor::Distribution;
use rand::SeedableRng;
use rand::rngs::StdRng;

use crate::impala::ConvSequence;
use crate::nhwc_kernels::{self, ConvOutputGrad, Nhwc};
use crate::nhwc_ops;

fn devices() -> Vec<Device> {
    vec![Device::flex(), Device::ndarray()]
}

fn values<const D: usize>(t: &Tensor<D>) -> Vec<f32> {
    t.to_data().to_vec::<f32>().unwrap()
}

/// `max |a − b| / max |b|`.
fn rel_err<const D: usize>(a: &Tensor<D>, b: &Tensor<D>) -> f32 {
    assert_eq!(a.dims(), b.dims());
    let (a, b) = (values(a), values(b));
    let scale = b.iter().fold(0f32, |m, v| m.max(v.abs())).max(1e-12);
    a.iter()
        .zip(&b)
        .fold(0f32, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

fn to_nhwc(x: Tensor<4>) -> Tensor<4> {
    x.permute([0, 2, 3, 1])
}

fn to_nchw(x: Tensor<4>) -> Tensor<4> {
    x.permute([0, 3, 1, 2])
}

fn conv(c: usize, o: usize, device: &Device) -> Conv2d {
    let conv = Conv2dConfig::new([c, o], [3, 3])
        .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
        .init(device);
    // A non-zero bias, so that its gradient and its commuting with the pool are exercised.
    let bias = Tensor::<1>::random([o], Distribution::Normal(0.0, 1.0), device);
    Conv2d {
        bias: Some(Param::from_tensor(bias)),
        ..conv
    }
}

/// Shapes `(B, H, W, C, O)`: odd sides, the first conv's 3 channels, the specialised 16/32 and
/// other channel counts, small images grouped several to a chunk and a batch of many chunks.
const SHAPES: [(usize, usize, usize, usize, usize); 5] = [
    (2, 7, 5, 3, 4),
    (3, 8, 8, 16, 16),
    (20, 4, 6, 5, 7),
    (70, 5, 3, 32, 32),
    (1, 1, 1, 2, 3),
];

/// Both ops (`pooled` or not) against Burn's modules: output, ∂x, ∂weight and ∂bias.
fn check_against_burn(pooled: bool) {
    for device in devices() {
        let device = device.autodiff();
        let pool = MaxPool2dConfig::new([3, 3])
            .with_strides([2, 2])
            .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
            .init();
        for &(b, h, w, c, o) in &SHAPES {
            let what = format!("{device:?} pooled={pooled} {b}x{h}x{w}x{c}->{o}");
            let conv = conv(c, o, &device);
            let x = Tensor::<4>::random([b, c, h, w], Distribution::Normal(0.0, 1.0), &device)
                .require_grad();
            let reference = if pooled {
                pool.forward(conv.forward(x.clone()))
            } else {
                conv.forward(x.clone())
            };
            let probe =
                Tensor::<4>::random(reference.dims(), Distribution::Normal(0.0, 1.0), &device);
            let grads = (reference.clone() * probe.clone()).sum().backward();
            let bias_param = conv.bias.as_ref().unwrap();
            let (ref_dx, ref_dw, ref_db) = (
                x.grad(&grads).unwrap(),
                conv.weight.val().grad(&grads).unwrap(),
                bias_param.val().grad(&grads).unwrap(),
            );

            let x2 = x.clone().detach().require_grad();
            let weight = conv.weight.val().detach().require_grad();
            let bias = bias_param.val().detach().require_grad();
            let y = if pooled {
                nhwc_ops::conv3x3_same_max_pool(to_nhwc(x2.clone()), weight.clone(), bias.clone())
            } else {
                nhwc_ops::conv3x3_same(to_nhwc(x2.clone()), weight.clone(), bias.clone())
            };
            let y = to_nchw(y);
            assert!(rel_err(&y, &reference) < 1e-5, "forward {what}");
            let grads = (y * probe).sum().backward();
            assert!(
                rel_err(&x2.grad(&grads).unwrap(), &ref_dx) < 1e-5,
                "dx {what}"
            );
            assert!(
                rel_err(&weight.grad(&grads).unwrap(), &ref_dw) < 1e-5,
                "dw {what}"
            );
            assert!(
                rel_err(&bias.grad(&grads).unwrap(), &ref_db) < 1e-5,
                "db {what}"
            );
        }
    }
}

#[test]
fn conv3x3_equals_burn_conv_forward_and_backward() {
    check_against_burn(false);
}

#[test]
fn conv3x3_max_pool_equals_burn_conv_then_pool_forward_and_backward() {
    check_against_burn(true);
}

#[test]
fn without_autodiff_the_ops_give_the_same_values() {
    let device = Device::flex();
    let conv = conv(4, 6, &device);
    let x = Tensor::<4>::random([3, 4, 9, 9], Distribution::Normal(0.0, 1.0), &device);
    let bias = conv.bias.as_ref().unwrap().val();
    let y = to_nchw(nhwc_ops::conv3x3_same_max_pool(
        to_nhwc(x.clone()),
        conv.weight.val(),
        bias,
    ));
    let pool = MaxPool2dConfig::new([3, 3])
        .with_strides([2, 2])
        .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
        .init();
    assert!(rel_err(&y, &pool.forward(conv.forward(x))) < 1e-5);
}

#[test]
fn pool_padding_never_wins_and_ties_go_to_the_first_position() {
    // All-negative input: a zero pad would win; PyTorch's −∞ pad does not.
    let device = Device::flex().autodiff();
    let x = Tensor::<4>::full([1, 1, 4, 4], -3.0, &device).require_grad();
    // Identity conv: weight 1 at the centre, bias 0.
    let mut w = [0f32; 9];
    w[4] = 1.0;
    let weight = Tensor::<4>::from_data(TensorData::new(w.to_vec(), [1, 1, 3, 3]), &device);
    let bias = Tensor::<1>::zeros([1], &device);
    let y = nhwc_ops::conv3x3_same_max_pool(to_nhwc(x.clone()), weight, bias);
    assert_eq!(values(&y), vec![-3.0; 4]);
    // Every window is a tie: the gradient goes to each window's first in-image position,
    // (0,0), (0,1), (1,0), (1,1) of the output grid → input (0,0), (0,1), (1,0), (1,1).
    let dx = x.grad(&y.sum().backward()).unwrap();
    let mut expected = vec![0f32; 16];
    for at in [0, 1, 4, 5] {
        expected[at] = 1.0;
    }
    assert_eq!(values(&dx), expected);
}

/// The IMPALA stage on the NHWC path equals the stage through Burn's modules, forward and
/// backward, with the author's relu-skip and without.
#[test]
fn impala_stage_nhwc_equals_burn_stage() {
    for device in devices() {
        let device = device.autodiff();
        for relu_skip in [true, false] {
            let mut rng = StdRng::seed_from_u64(7);
            let stage = ConvSequence::new(3, 16, relu_skip, &mut rng, &device);
            let x = Tensor::<4>::random([5, 3, 16, 12], Distribution::Normal(0.0, 1.0), &device)
                .require_grad();
            let reference = stage.forward(x.clone());
            let probe =
                Tensor::<4>::random(reference.dims(), Distribution::Normal(0.0, 1.0), &device);
            let grads = (reference.clone() * probe.clone()).sum().backward();
            let ref_dx = x.grad(&grads).unwrap();
            let ref_dw = stage.res1.conv0.weight.val().grad(&grads).unwrap();

            let x2 = x.clone().detach().require_grad();
            let y = to_nchw(stage.forward_nhwc(to_nhwc(x2.clone())));
            assert!(
                rel_err(&y, &reference) < 1e-5,
                "forward relu_skip={relu_skip}"
            );
            let grads = (y * probe).sum().backward();
            assert!(rel_err(&x2.grad(&grads).unwrap(), &ref_dx) < 1e-5, "dx");
            let dw = stage.res1.conv0.weight.val().grad(&grads).unwrap();
            assert!(rel_err(&dw, &ref_dw) < 1e-5, "res1.conv0 dw");
        }
    }
}

/// Same inputs, 1 or 2 threads: the same bits (fixed chunking and reduction order).
#[test]
fn gradients_do_not_depend_on_the_thread_count() {
    let shape = Nhwc {
        batch: 37,
        height: 10,
        width: 10,
        channels: 16,
    };
    let mut rng = StdRng::seed_from_u64(3);
    let mut draw = |n: usize| -> Vec<f32> {
        use rand::Rng;
        (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
    };
    let (x, packed, bias) = (draw(shape.len()), draw(9 * 16 * 8), draw(8));
    let pooled_grad = draw(shape.with_channels(8).pooled().len());
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let (_, arg) = nhwc_kernels::conv3x3_pool_forward(&x, shape, &packed, &bias);
            let grad = ConvOutputGrad::Pooled {
                grad: &pooled_grad,
                arg: &arg,
            };
            nhwc_kernels::conv3x3_backward(&x, shape, &packed, grad, true)
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn weight_packing_round_trips() {
    let oihw: Vec<f32> = (0..5 * 3 * 9).map(|i| i as f32).collect();
    let packed = nhwc_kernels::pack_conv3x3_weight(&oihw, 3, 5);
    // packed[(ky·3 + kx)·C + c, o] = w[o, c, ky, kx]: o = 4, c = 2, (ky, kx) = (1, 2).
    assert_eq!(
        packed[((3 + 2) * 3 + 2) * 5 + 4],
        oihw[((4 * 3 + 2) * 3 + 1) * 3 + 2]
    );
    assert_eq!(nhwc_kernels::unpack_conv3x3_weight(&packed, 3, 5), oihw);
}
