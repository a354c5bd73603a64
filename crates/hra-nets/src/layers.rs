//! Building Conv2d / Linear modules from host-drawn weights (see [`crate::init`]): the
//! building blocks every trunk draws its layers with, hra-apdac's included.

use burn::module::Param;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{Linear, PaddingConfig2d};
use burn::prelude::*;
use rand::rngs::StdRng;

use crate::init;

/// How a layer's weights are drawn.
#[derive(Debug, Clone, Copy)]
pub enum Init {
    /// Xavier uniform weights (gain 1), zero bias: the author's IMPALA convs (§1.3).
    XavierZeroBias,
    /// Orthogonal weights with this gain, zero bias: the author's fc / critic / actor (§1.3).
    Orthogonal(f64),
    /// PyTorch defaults `U(±1/sqrt(fan_in))` for weight and bias: rl-starter-files convs.
    TorchDefault,
    /// Unit-norm rows drawn from N(0,1), zero bias: rl-starter-files `init_params` for Linear.
    RowNormalized,
}

/// A `k×k` conv `cin → cout` with bias and symmetric `pad` (burn.md G2: four-value padding).
pub fn conv(
    cin: usize,
    cout: usize,
    k: usize,
    pad: usize,
    how: Init,
    rng: &mut StdRng,
    device: &Device,
) -> Conv2d {
    // Burn builds the struct (and its lazy params, never drawn); we then overwrite both params.
    let mut conv = Conv2dConfig::new([cin, cout], [k, k])
        .with_padding(PaddingConfig2d::Explicit(pad, pad, pad, pad))
        .with_bias(true)
        .init(device);
    let (w, b) = conv_weights(cin, cout, k, how, rng);
    // Weight layout [out, in, kh, kw] (same as PyTorch).
    conv.weight = Param::from_data(TensorData::new(w, [cout, cin, k, k]), device);
    conv.bias = Some(Param::from_data(TensorData::new(b, [cout]), device));
    conv
}

/// Draws a `k×k` conv's weight (PyTorch layout `[cout, cin, k, k]`, row-major) and bias.
pub(crate) fn conv_weights(
    cin: usize,
    cout: usize,
    k: usize,
    how: Init,
    rng: &mut StdRng,
) -> (Vec<f32>, Vec<f32>) {
    let fan_in = cin * k * k;
    let fan_out = cout * k * k;
    let n = cout * cin * k * k;
    match how {
        Init::XavierZeroBias => (
            init::xavier_uniform(rng, n, fan_in, fan_out, 1.0),
            vec![0.0; cout],
        ),
        Init::TorchDefault => {
            let w = init::torch_default_uniform(rng, n, fan_in);
            (w, init::torch_default_uniform(rng, cout, fan_in))
        }
        Init::Orthogonal(_) | Init::RowNormalized => {
            unreachable!("conv layers use Xavier or PyTorch-default init only")
        }
    }
}

/// A Linear `d_in → d_out` with zero or default bias, weights stored `[d_in, d_out]` (G11).
pub fn linear(d_in: usize, d_out: usize, how: Init, rng: &mut StdRng, device: &Device) -> Linear {
    let weight = linear_weight(d_in, d_out, how, rng, device);
    let bias = match how {
        Init::TorchDefault => init::torch_default_uniform(rng, d_out, d_in),
        _ => vec![0.0; d_out],
    };
    Linear {
        weight,
        bias: Some(Param::from_data(TensorData::new(bias, [d_out]), device)),
    }
}

/// A Linear `d_in → d_out` without bias (APDAC's SE layers), weights stored `[d_in, d_out]`; only
/// the weight is drawn (PyTorch's `bias=False` layers draw nothing for a bias).
pub fn linear_no_bias(
    d_in: usize,
    d_out: usize,
    how: Init,
    rng: &mut StdRng,
    device: &Device,
) -> Linear {
    Linear {
        weight: linear_weight(d_in, d_out, how, rng, device),
        bias: None,
    }
}

/// A Linear's weight, drawn in PyTorch's `[out, in]` orientation, stored in Burn's `[in, out]`.
fn linear_weight(
    d_in: usize,
    d_out: usize,
    how: Init,
    rng: &mut StdRng,
    device: &Device,
) -> Param<Tensor<2>> {
    let w_out_in = match how {
        Init::Orthogonal(gain) => init::orthogonal(rng, d_out, d_in, gain),
        Init::RowNormalized => init::row_normalized_normal(rng, d_out, d_in),
        Init::XavierZeroBias => init::xavier_uniform(rng, d_in * d_out, d_in, d_out, 1.0),
        Init::TorchDefault => init::torch_default_uniform(rng, d_in * d_out, d_in),
    };
    let w = init::transpose(&w_out_in, d_out, d_in);
    Param::from_data(TensorData::new(w, [d_in, d_out]), device)
}
