//! Observations into tensors: the memory layout a trunk takes ([`InputLayout`]) and the one
//! host pass from u8 HWC observations to an f32 tensor in that layout ([`obs_to_tensor`]).

use burn::prelude::*;

use crate::patch_conv;

/// Memory layout a trunk takes its observation tensor in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputLayout {
    /// `[B, C, H, W]` (PyTorch's layout; the IMPALA trunk on Burn's `Conv2d`).
    Nchw,
    /// `[B, H, W, C]`, channels last, as observations are stored.
    Nhwc,
    /// Channels last, unfolded (im2col) for a valid stride-1 `k×k` conv that is followed by a
    /// 2×2 max-pool, and grouped by pool-window offset: `[4·B, PH, PW, k·k·C]`
    /// ([`patch_conv::im2col_pool_windows`]). The rl-starter CNN's first conv + pool then are
    /// four matmuls and three elementwise maxima, and the unfolding happens in the u8 → f32
    /// conversion the observation needs anyway.
    PoolWindowPatches {
        /// Kernel side `k`.
        kernel: usize,
    },
}

/// Converts `batch` u8 HWC observations (concatenated) into one f32 tensor times `scale` in
/// `layout` (`[B, C, H, W]`, `[B, H, W, C]` or unfolded patches) (§1.1: uint8 HWC → float
/// CHW / 255). On a CPU backend ([`is_cpu`](crate::is_cpu)) in a single host pass; on a GPU the
/// bytes go up as they are, four to a 32-bit word, and are unpacked, scaled and laid out there
/// (`unpack_on_device`): a quarter of an f32 upload, and the same floats bit for bit (a byte's
/// `f32` times `scale` is one rounding wherever it is computed).
///
/// # Panics
/// If `obs.len() != batch · H · W · C`.
pub fn obs_to_tensor(
    obs: &[u8],
    batch: usize,
    hwc: [usize; 3],
    scale: f32,
    layout: InputLayout,
    device: &Device,
) -> Tensor<4> {
    let [h, w, c] = hwc;
    let per = h * w * c;
    assert_eq!(
        obs.len(),
        batch * per,
        "obs_to_tensor: obs.len() must be batch × H × W × C"
    );
    match layout {
        InputLayout::Nhwc | InputLayout::Nchw if !crate::is_cpu(device) => {
            unpack_on_device(obs, batch, hwc, scale, layout, device)
        }
        InputLayout::PoolWindowPatches { kernel } => {
            let [ph, pw] = [(h + 1 - kernel) / 2, (w + 1 - kernel) / 2];
            let out = patch_conv::im2col_pool_windows(obs, batch, hwc, kernel, scale);
            Tensor::from_data(
                TensorData::new(out, [4 * batch, ph, pw, kernel * kernel * c]),
                device,
            )
        }
        InputLayout::Nhwc => {
            let out: Vec<f32> = obs.iter().map(|&v| v as f32 * scale).collect();
            Tensor::from_data(TensorData::new(out, [batch, h, w, c]), device)
        }
        InputLayout::Nchw => {
            let mut out = vec![0f32; obs.len()];
            for b in 0..batch {
                let src = &obs[b * per..(b + 1) * per];
                let dst = &mut out[b * per..(b + 1) * per];
                for y in 0..h {
                    for x in 0..w {
                        for ch in 0..c {
                            dst[(ch * h + y) * w + x] = src[(y * w + x) * c + ch] as f32 * scale;
                        }
                    }
                }
            }
            Tensor::from_data(TensorData::new(out, [batch, c, h, w]), device)
        }
    }
}

/// The GPU half of [`obs_to_tensor`] for the `Nhwc` and `Nchw` layouts: `obs` packed
/// little-endian four bytes to an `i32` word (byte `k` of word `i` is `obs[4i + k]`; the last
/// word zero-padded), since wgpu's shaders have no 8-bit storage, then on the device each byte
/// is `(word >> 8k) & 0xFF`, converted to `f32`, times `scale`, and the `[B, H, W, C]` result
/// permuted to `[B, C, H, W]` for `Nchw`.
fn unpack_on_device(
    obs: &[u8],
    batch: usize,
    [h, w, c]: [usize; 3],
    scale: f32,
    layout: InputLayout,
    device: &Device,
) -> Tensor<4> {
    let words: Vec<i32> = obs
        .chunks(4)
        .map(|bytes| {
            let mut word = [0u8; 4];
            word[..bytes.len()].copy_from_slice(bytes);
            i32::from_le_bytes(word)
        })
        .collect();
    let n = words.len();
    let packed = Tensor::<1, Int>::from_data(TensorData::new(words, [n]), device);
    let bytes: Vec<Tensor<1, Int>> = (0..4)
        .map(|k| {
            packed
                .clone()
                .bitwise_right_shift_scalar(8 * k)
                .bitwise_and_scalar(0xFF)
        })
        .collect();
    let hwc = Tensor::stack::<2>(bytes, 1)
        .reshape([4 * n])
        .slice(0..obs.len())
        .float()
        .mul_scalar(scale)
        .reshape([batch, h, w, c]);
    match layout {
        InputLayout::Nchw => hwc.permute([0, 3, 1, 2]),
        _ => hwc,
    }
}
