//! The IMPALA trunk's two spatial operations on host slices, channels-last (NHWC), forward and
//! backward: the 3×3 "same" convolution (stride 1, zero padding 1) and the 3×3 max-pool with
//! stride 2 and padding 1 (padding never wins: PyTorch's −∞ padding). [`crate::nhwc_ops`] wires
//! them into Burn's autodiff for the CPU backends; docs/performance.md says why and how fast.
//!
//! Every function works per *chunk* of whole images, chunks spread over rayon's current pool, and
//! each chunk calls one single-threaded gemm on an unfolded (im2col) copy of its images, kept in
//! a per-thread scratch buffer that is reused between calls. Chunk boundaries depend only on the
//! shapes, and the weight gradient is reduced over a fixed number of partitions in a fixed
//! order, so results do not depend on the thread count or on scheduling.
//!
//! Layouts: images `x: [B, H, W, C]`; conv weights packed `[9·C, O]` with row `(ky·3 + kx)·C + c`
//! (from PyTorch's `[O, C, 3, 3]` by [`pack_conv3x3_weight`]); outputs `[B, H, W, O]`.

use std::cell::RefCell;
use std::mem::MaybeUninit;

use gemm::{Parallelism, gemm};
use rayon::prelude::*;

/// Defines `fn $name(args)` that runs the `#[inline(always)]` body `$portable(args)` compiled
/// for the widest vector unit the CPU has (AVX-512, else AVX2 + FMA, checked at run time), else
/// for the build's baseline target. The binary targets baseline x86-64 (SSE2), so without this
/// the copies and the pool's selects ran four floats at a time; gemm dispatches its own kernels
/// the same way.
macro_rules! simd_kernel {
    ($(#[$meta:meta])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) => $portable:ident) => {
        $(#[$meta])*
        fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2,fma")]
                fn avx512($($arg: $ty),*) {
                    $portable($($arg),*)
                }
                #[target_feature(enable = "avx2,fma")]
                fn avx2($($arg: $ty),*) {
                    $portable($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512bw")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                {
                    // SAFETY: the CPU has the features `avx512` is compiled for.
                    return unsafe { avx512($($arg),*) };
                }
                if std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
                {
                    // SAFETY: the CPU has the features `avx2` is compiled for.
                    return unsafe { avx2($($arg),*) };
                }
            }
            $portable($($arg),*)
        }
    };
}

/// Shape of a batch of channels-last images.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Nhwc {
    /// Images in the batch.
    pub batch: usize,
    /// Rows per image.
    pub height: usize,
    /// Columns per image.
    pub width: usize,
    /// Channels per pixel.
    pub channels: usize,
}

impl Nhwc {
    /// Floats in one image.
    pub fn image_len(self) -> usize {
        self.height * self.width * self.channels
    }

    /// Floats in the batch.
    pub fn len(self) -> usize {
        self.batch * self.image_len()
    }

    /// Whether the batch holds no float.
    pub fn is_empty(self) -> bool {
        self.len() == 0
    }

    /// The same images with `channels` channels.
    pub fn with_channels(self, channels: usize) -> Self {
        Self { channels, ..self }
    }

    /// The shape after the 3×3/2 max-pool with padding 1: `⌈H/2⌉ × ⌈W/2⌉`.
    pub fn pooled(self) -> Self {
        Self {
            height: self.height.div_ceil(2),
            width: self.width.div_ceil(2),
            ..self
        }
    }
}

/// Rows (pixels) one gemm should at least see: below this the per-call overhead of packing
/// shows, so small images are grouped several to a chunk.
const MIN_ROWS_PER_CHUNK: usize = 1024;

/// Partitions of the weight-gradient reduction: fixed, so the summation order (and therefore
/// every bit of the gradient) is the same for any thread count.
const WEIGHT_GRAD_PARTITIONS: usize = 16;

/// Images per chunk for `hw`-pixel images.
fn images_per_chunk(hw: usize) -> usize {
    MIN_ROWS_PER_CHUNK.div_ceil(hw.max(1)).max(1)
}

thread_local! {
    /// Per-thread scratch buffers (im2col patches, one chunk's conv output or its gradient, the
    /// gradient's patches): grown to the largest chunk seen, never shrunk, never zeroed (every
    /// use writes what it reads).
    static SCRATCH: RefCell<[Vec<f32>; 3]> = const { RefCell::new([Vec::new(), Vec::new(), Vec::new()]) };
}

/// Runs `f` with this thread's three scratch buffers, of at least `lens` floats.
fn with_scratch<R>(lens: [usize; 3], f: impl FnOnce([&mut [f32]; 3]) -> R) -> R {
    SCRATCH.with(|cell| {
        let mut buffers = cell.borrow_mut();
        let [a, b, c] = &mut *buffers;
        for (buffer, &len) in [&mut *a, &mut *b, &mut *c].into_iter().zip(&lens) {
            if buffer.len() < len {
                buffer.resize(len, 0.0);
            }
        }
        f([&mut a[..lens[0]], &mut b[..lens[1]], &mut c[..lens[2]]])
    })
}

/// A vector of `len` floats that the caller writes in full before reading
/// ([`assume_written`]); skips zero-filling tens of megabytes per layer.
fn unwritten(len: usize) -> Vec<MaybeUninit<f32>> {
    let mut v = Vec::with_capacity(len);
    // SAFETY: MaybeUninit<f32> needs no initialisation.
    unsafe { v.set_len(len) };
    v
}

/// # Safety
/// Every element of `v` must have been written.
unsafe fn assume_written(v: Vec<MaybeUninit<f32>>) -> Vec<f32> {
    let mut v = std::mem::ManuallyDrop::new(v);
    // SAFETY: same allocation, layout and length; all elements initialised (caller).
    unsafe { Vec::from_raw_parts(v.as_mut_ptr().cast::<f32>(), v.len(), v.capacity()) }
}

/// PyTorch's conv weight `w[o, c, ky, kx]` (`[O, C, 3, 3]`, row-major) packed for the gemm:
/// `packed[(ky·3 + kx)·C + c, o] = w[o, c, ky, kx]`.
pub fn pack_conv3x3_weight(oihw: &[f32], c_in: usize, c_out: usize) -> Vec<f32> {
    assert_eq!(oihw.len(), c_out * c_in * 9, "conv weight length");
    let mut packed = vec![0f32; oihw.len()];
    for o in 0..c_out {
        for c in 0..c_in {
            for k in 0..9 {
                packed[(k * c_in + c) * c_out + o] = oihw[(o * c_in + c) * 9 + k];
            }
        }
    }
    packed
}

/// The inverse of [`pack_conv3x3_weight`]: `[9·C, O]` back to `[O, C, 3, 3]`.
pub fn unpack_conv3x3_weight(packed: &[f32], c_in: usize, c_out: usize) -> Vec<f32> {
    assert_eq!(packed.len(), c_out * c_in * 9, "packed weight length");
    let mut oihw = vec![0f32; packed.len()];
    for o in 0..c_out {
        for c in 0..c_in {
            for k in 0..9 {
                oihw[(o * c_in + c) * 9 + k] = packed[(k * c_in + c) * c_out + o];
            }
        }
    }
    oihw
}

/// The packed weight of the input gradient, the same convolution with the kernel rotated by
/// 180° and the channel roles swapped:
/// `flipped[(ky·3 + kx)·O + o, c] = packed[((2−ky)·3 + (2−kx))·C + c, o]`.
fn flip_packed_weight(packed: &[f32], c_in: usize, c_out: usize) -> Vec<f32> {
    let mut flipped = vec![0f32; packed.len()];
    for k in 0..9 {
        for o in 0..c_out {
            for c in 0..c_in {
                flipped[(k * c_out + o) * c_in + c] = packed[((8 - k) * c_in + c) * c_out + o];
            }
        }
    }
    flipped
}

simd_kernel! {
    /// im2col of whole images for a 3×3 same kernel:
    /// `patches[(n·H + y)·W + x, (ky·3 + kx)·C + c] = img_n[y + ky − 1, x + kx − 1, c]`, zero outside.
    fn unfold3x3(images: &[f32], height: usize, width: usize, channels: usize, patches: &mut [f32])
        => unfold3x3_portable
}

#[inline(always)]
fn unfold3x3_portable(
    images: &[f32],
    height: usize,
    width: usize,
    channels: usize,
    patches: &mut [f32],
) {
    match channels {
        3 => unfold3x3_fixed::<3>(images, height, width, patches),
        16 => unfold3x3_fixed::<16>(images, height, width, patches),
        32 => unfold3x3_fixed::<32>(images, height, width, patches),
        64 => unfold3x3_fixed::<64>(images, height, width, patches),
        c => unfold3x3_any(images, height, width, c, patches),
    }
}

/// [`unfold3x3`] for a channel count known at compile time: each pixel moves as one `[f32; C]`,
/// and each kernel tap `(ky, kx)` is one branch-free strided copy of a source row.
#[inline(always)]
fn unfold3x3_fixed<const C: usize>(
    images: &[f32],
    height: usize,
    width: usize,
    patches: &mut [f32],
) {
    let (pixels, _) = images.as_chunks::<C>();
    let (rows, _) = patches.as_chunks_mut::<C>();
    let hw = height * width;
    for (image, image_rows) in pixels.chunks_exact(hw).zip(rows.chunks_exact_mut(9 * hw)) {
        for y in 0..height {
            let out_rows = &mut image_rows[y * width * 9..][..width * 9];
            for ky in 0..3 {
                let sy = (y + ky).wrapping_sub(1);
                if sy >= height {
                    for kx in 0..3 {
                        for x in 0..width {
                            out_rows[x * 9 + ky * 3 + kx] = [0.0; C];
                        }
                    }
                    continue;
                }
                let src = &image[sy * width..][..width];
                // kx = 0 reads x − 1: zero at x = 0.
                out_rows[ky * 3] = [0.0; C];
                for x in 1..width {
                    out_rows[x * 9 + ky * 3] = src[x - 1];
                }
                for x in 0..width {
                    out_rows[x * 9 + ky * 3 + 1] = src[x];
                }
                // kx = 2 reads x + 1: zero at x = W − 1.
                for x in 0..width - 1 {
                    out_rows[x * 9 + ky * 3 + 2] = src[x + 1];
                }
                out_rows[(width - 1) * 9 + ky * 3 + 2] = [0.0; C];
            }
        }
    }
}

/// [`unfold3x3`] for any channel count.
#[inline(always)]
fn unfold3x3_any(images: &[f32], height: usize, width: usize, c: usize, patches: &mut [f32]) {
    let row_len = 9 * c;
    let image_len = height * width * c;
    for (image, image_patches) in images
        .chunks_exact(image_len)
        .zip(patches.chunks_exact_mut(height * width * row_len))
    {
        for y in 0..height {
            for x in 0..width {
                let row = &mut image_patches[(y * width + x) * row_len..][..row_len];
                for ky in 0..3 {
                    let sy = (y + ky).wrapping_sub(1);
                    for kx in 0..3 {
                        let sx = (x + kx).wrapping_sub(1);
                        let dst = &mut row[(ky * 3 + kx) * c..][..c];
                        if sy < height && sx < width {
                            dst.copy_from_slice(&image[(sy * width + sx) * c..][..c]);
                        } else {
                            dst.fill(0.0);
                        }
                    }
                }
            }
        }
    }
}

/// `dst[m × n] (+)= lhs[m × k] · rhs[k × n]` with `dst` row-major and contiguous, on this thread.
///
/// # Safety
/// Each pointer must address a matrix of the stated shape and (row, column) strides; with
/// `accumulate == false` `dst` may be unwritten memory.
unsafe fn gemm_rows(
    (m, n, k): (usize, usize, usize),
    dst: *mut f32,
    accumulate: bool,
    (lhs, lhs_rs, lhs_cs): (*const f32, isize, isize),
    (rhs, rhs_rs, rhs_cs): (*const f32, isize, isize),
) {
    // SAFETY: forwarded from the caller.
    unsafe {
        gemm(
            m,
            n,
            k,
            dst,
            1,
            n as isize,
            accumulate,
            lhs,
            lhs_cs,
            lhs_rs,
            rhs,
            rhs_cs,
            rhs_rs,
            1.0,
            1.0,
            false,
            false,
            false,
            Parallelism::None,
        );
    }
}

/// One chunk's convolution: `y = bias + patches · packed` (`y: [rows, O]`, `patches: [rows, 9C]`).
fn conv_chunk(patches: &[f32], packed: &[f32], bias: &[f32], y: &mut [MaybeUninit<f32>]) {
    let c_out = bias.len();
    let rows = y.len() / c_out;
    let k = patches.len() / rows.max(1);
    for row in y.chunks_exact_mut(c_out) {
        for (dst, &b) in row.iter_mut().zip(bias) {
            dst.write(b);
        }
    }
    // SAFETY: patches [rows, k], packed [k, O], y [rows, O] (initialised with the bias above).
    unsafe {
        gemm_rows(
            (rows, c_out, k),
            y.as_mut_ptr().cast::<f32>(),
            true,
            (patches.as_ptr(), k as isize, 1),
            (packed.as_ptr(), c_out as isize, 1),
        );
    }
}

/// 3×3 same convolution, stride 1, zero padding 1:
/// `y[b, i, j, o] = bias[o] + Σ_{ky, kx, c} x[b, i + ky − 1, j + kx − 1, c] · w[o, c, ky, kx]`,
/// with `x` read as 0 outside the image.
///
/// # Shapes
/// `x: shape`, `packed: [9·C, O]` ([`pack_conv3x3_weight`]), `bias: [O]` → `[B, H, W, O]`
pub fn conv3x3_forward(x: &[f32], shape: Nhwc, packed: &[f32], bias: &[f32]) -> Vec<f32> {
    let (h, w, c) = (shape.height, shape.width, shape.channels);
    let c_out = bias.len();
    assert_eq!(x.len(), shape.len(), "conv input length");
    assert_eq!(packed.len(), 9 * c * c_out, "packed weight length");
    let per_chunk = images_per_chunk(h * w);
    let mut y = unwritten(shape.batch * h * w * c_out);
    y.par_chunks_mut(per_chunk * h * w * c_out)
        .zip(x.par_chunks(per_chunk * shape.image_len()))
        .for_each(|(y_chunk, x_chunk)| {
            let rows = x_chunk.len() / c;
            with_scratch([rows * 9 * c, 0, 0], |[patches, _, _]| {
                unfold3x3(x_chunk, h, w, c, patches);
                conv_chunk(patches, packed, bias, y_chunk);
            });
        });
    // SAFETY: every chunk of y was written by conv_chunk.
    unsafe { assume_written(y) }
}

/// [`conv3x3_forward`] followed by IMPALA's max-pool, one chunk of images at a time, so the
/// full-resolution convolution output never leaves the thread's scratch buffer. The pool is 3×3,
/// stride 2, padding 1 that never wins (PyTorch `MaxPool2d(3, 2, 1)`):
/// `y[b, i, j, o] = max_{ky, kx ∈ 0..3, inside} conv[b, 2i + ky − 1, 2j + kx − 1, o]`; the second
/// output is the winning window position `ky·3 + kx` per output (the first maximum in row-major
/// order, NaN winning like PyTorch), which the backward pass routes the gradient to.
///
/// # Shapes
/// `x: shape`, `packed: [9·C, O]`, `bias: [O]` → (`[B, ⌈H/2⌉, ⌈W/2⌉, O]`, window positions)
pub fn conv3x3_pool_forward(
    x: &[f32],
    shape: Nhwc,
    packed: &[f32],
    bias: &[f32],
) -> (Vec<f32>, Vec<u8>) {
    let (h, w, c) = (shape.height, shape.width, shape.channels);
    let c_out = bias.len();
    assert_eq!(x.len(), shape.len(), "conv input length");
    assert_eq!(packed.len(), 9 * c * c_out, "packed weight length");
    let out = shape.with_channels(c_out).pooled();
    let per_chunk = images_per_chunk(h * w);
    let mut pooled = vec![0f32; out.len()];
    let mut arg = vec![0u8; out.len()];
    pooled
        .par_chunks_mut(per_chunk * out.image_len())
        .zip(arg.par_chunks_mut(per_chunk * out.image_len()))
        .zip(x.par_chunks(per_chunk * shape.image_len()))
        .for_each(|((pooled_chunk, arg_chunk), x_chunk)| {
            let rows = x_chunk.len() / c;
            with_scratch([rows * 9 * c, rows * c_out, 0], |[patches, conv, _]| {
                unfold3x3(x_chunk, h, w, c, patches);
                // SAFETY: &mut [f32] viewed as &mut [MaybeUninit<f32>] (same layout), then written.
                let conv_slots = unsafe {
                    std::slice::from_raw_parts_mut(
                        conv.as_mut_ptr().cast::<MaybeUninit<f32>>(),
                        conv.len(),
                    )
                };
                conv_chunk(patches, packed, bias, conv_slots);
                let conv_shape = Nhwc {
                    batch: rows / (h * w),
                    ..shape.with_channels(c_out)
                };
                pool_images(conv, conv_shape, pooled_chunk, arg_chunk);
            });
        });
    (pooled, arg)
}

/// Gradients of [`conv3x3_forward`] (or [`conv3x3_pool_forward`]) given the output's gradient.
#[derive(Debug, Clone, PartialEq)]
pub struct Conv3x3Grads {
    /// `∂L/∂x: [B, H, W, C]`, when asked for.
    pub x: Option<Vec<f32>>,
    /// `∂L/∂packed: [9·C, O]`.
    pub packed_weight: Vec<f32>,
    /// `∂L/∂bias: [O]`.
    pub bias: Vec<f32>,
}

/// The gradient a convolution's backward pass receives.
#[derive(Debug, Clone, Copy)]
pub enum ConvOutputGrad<'a> {
    /// `∂L/∂y: [B, H, W, O]` of [`conv3x3_forward`].
    Dense(&'a [f32]),
    /// `∂L/∂pooled: [B, ⌈H/2⌉, ⌈W/2⌉, O]` and the window positions of [`conv3x3_pool_forward`].
    Pooled {
        /// The pooled output's gradient.
        grad: &'a [f32],
        /// The winning window positions.
        arg: &'a [u8],
    },
}

/// Backward pass of [`conv3x3_forward`] or [`conv3x3_pool_forward`], with `g = ∂L/∂y` (for the
/// pooled form first routed back through the pool, chunk by chunk:
/// `g[b, 2i + ky − 1, 2j + kx − 1, o] += ∂L/∂pooled[b, i, j, o]` at each winning `(ky, kx)`):
/// `∂L/∂packed = Σ_chunks patches(x)ᵀ · g`, `∂L/∂bias[o] = Σ_{b,i,j} g[b, i, j, o]`, and
/// `∂L/∂x = conv3x3(g, rot180(w) with in/out swapped)`, i.e.
/// `∂L/∂x[b, i, j, c] = Σ_{ky, kx, o} g[b, i + ky − 1, j + kx − 1, o] · w[o, c, 2 − ky, 2 − kx]`
/// (zero padding keeps `g` zero outside the image).
///
/// The weight and bias sums run over 16 fixed partitions of whole chunks,
/// each in chunk order, then over the partitions in order: the same bits for any thread count.
///
/// # Shapes
/// `x: shape`, `packed: [9·C, O]`
pub fn conv3x3_backward(
    x: &[f32],
    shape: Nhwc,
    packed: &[f32],
    output_grad: ConvOutputGrad<'_>,
    want_x_grad: bool,
) -> Conv3x3Grads {
    let (h, w, c) = (shape.height, shape.width, shape.channels);
    let c_out = packed.len() / (9 * c);
    let conv_shape = shape.with_channels(c_out);
    assert_eq!(x.len(), shape.len(), "conv input length");
    match output_grad {
        ConvOutputGrad::Dense(g) => {
            assert_eq!(g.len(), conv_shape.len(), "conv output-gradient length")
        }
        ConvOutputGrad::Pooled { grad, arg } => {
            assert_eq!(
                grad.len(),
                conv_shape.pooled().len(),
                "pool output-gradient length"
            );
            assert_eq!(arg.len(), grad.len(), "pool window-position length");
        }
    }
    let flipped = want_x_grad.then(|| flip_packed_weight(packed, c, c_out));
    let per_chunk = images_per_chunk(h * w);
    let chunks = shape.batch.div_ceil(per_chunk);
    let partitions = chunks.clamp(1, WEIGHT_GRAD_PARTITIONS);
    let image_range = |p: usize| {
        let first = (p * chunks / partitions) * per_chunk;
        let end = (((p + 1) * chunks / partitions) * per_chunk).min(shape.batch);
        first..end
    };
    // ∂L/∂x split by partition: each partition writes its own images.
    let mut dx = unwritten(if want_x_grad { shape.len() } else { 0 });
    let mut dx_parts: Vec<&mut [MaybeUninit<f32>]> = Vec::with_capacity(partitions);
    let mut rest = dx.as_mut_slice();
    for p in 0..partitions {
        let len = if want_x_grad {
            image_range(p).len() * shape.image_len()
        } else {
            0
        };
        let (part, tail) = rest.split_at_mut(len);
        dx_parts.push(part);
        rest = tail;
    }
    let partial: Vec<(Vec<f32>, Vec<f32>)> = dx_parts
        .into_par_iter()
        .enumerate()
        .map(|(p, dx_part)| {
            let mut dw = vec![0f32; 9 * c * c_out];
            let mut db = vec![0f32; c_out];
            let images = image_range(p);
            let mut image = images.start;
            while image < images.end {
                let n = per_chunk.min(images.end - image);
                let rows = n * h * w;
                let x_chunk = &x[image * shape.image_len()..][..n * shape.image_len()];
                let lens = [
                    rows * 9 * c,
                    rows * c_out,
                    if want_x_grad { rows * 9 * c_out } else { 0 },
                ];
                with_scratch(lens, |[patches, g_buf, g_patches]| {
                    let g: &[f32] = match output_grad {
                        ConvOutputGrad::Dense(g) => {
                            &g[image * conv_shape.image_len()..][..rows * c_out]
                        }
                        ConvOutputGrad::Pooled { grad, arg } => {
                            let pooled_len = conv_shape.pooled().image_len();
                            unpool_images(
                                &grad[image * pooled_len..][..n * pooled_len],
                                &arg[image * pooled_len..][..n * pooled_len],
                                Nhwc {
                                    batch: n,
                                    ..conv_shape
                                },
                                g_buf,
                            );
                            g_buf
                        }
                    };
                    unfold3x3(x_chunk, h, w, c, patches);
                    // dw[9C × O] += patchesᵀ[9C × rows] · g[rows × O]
                    // SAFETY: patches is [rows, 9C] read transposed, g [rows, O], dw [9C, O].
                    unsafe {
                        gemm_rows(
                            (9 * c, c_out, rows),
                            dw.as_mut_ptr(),
                            true,
                            (patches.as_ptr(), 1, 9 * c as isize),
                            (g.as_ptr(), c_out as isize, 1),
                        );
                    }
                    for row in g.chunks_exact(c_out) {
                        for (acc, v) in db.iter_mut().zip(row) {
                            *acc += v;
                        }
                    }
                    if let Some(flipped) = &flipped {
                        unfold3x3(g, h, w, c_out, g_patches);
                        let offset = (image - images.start) * shape.image_len();
                        let dx_chunk = &mut dx_part[offset..][..rows * c];
                        // SAFETY: g_patches [rows, 9O], flipped [9O, C], dx_chunk [rows, C],
                        // written in full (no accumulation).
                        unsafe {
                            gemm_rows(
                                (rows, c, 9 * c_out),
                                dx_chunk.as_mut_ptr().cast::<f32>(),
                                false,
                                (g_patches.as_ptr(), 9 * c_out as isize, 1),
                                (flipped.as_ptr(), c as isize, 1),
                            );
                        }
                    }
                });
                image += n;
            }
            (dw, db)
        })
        .collect();
    let mut parts = partial.into_iter();
    let (mut dw, mut db) = parts.next().expect("at least one partition");
    for (pw, pb) in parts {
        dw.iter_mut().zip(&pw).for_each(|(a, b)| *a += b);
        db.iter_mut().zip(&pb).for_each(|(a, b)| *a += b);
    }
    Conv3x3Grads {
        // SAFETY: every partition wrote all of its images' input gradient.
        x: want_x_grad.then(|| unsafe { assume_written(dx) }),
        packed_weight: dw,
        bias: db,
    }
}

simd_kernel! {
    /// 3×3 max-pool, stride 2, padding 1 that never wins (PyTorch `MaxPool2d(3, 2, 1)`) of whole
    /// images: `y[b, i, j, c] = max_{ky, kx ∈ 0..3, inside} x[b, 2i + ky − 1, 2j + kx − 1, c]`,
    /// together with the winning window position `ky·3 + kx` per output (the first maximum in
    /// row-major order, NaN winning like PyTorch), which [`unpool_images`] routes the gradient to.
    /// `y` and `arg` are `shape.pooled()`.
    fn pool_images(x: &[f32], shape: Nhwc, y: &mut [f32], arg: &mut [u8]) => pool_images_portable
}

#[inline(always)]
fn pool_images_portable(x: &[f32], shape: Nhwc, y: &mut [f32], arg: &mut [u8]) {
    match shape.channels {
        16 => pool_images_fixed::<16>(x, shape, y, arg),
        32 => pool_images_fixed::<32>(x, shape, y, arg),
        64 => pool_images_fixed::<64>(x, shape, y, arg),
        _ => pool_images_any(x, shape, y, arg),
    }
}

/// [`pool_images`] for a channel count known at compile time: the running maximum and its
/// position live in `[_; C]` registers.
#[inline(always)]
fn pool_images_fixed<const C: usize>(x: &[f32], shape: Nhwc, y: &mut [f32], arg: &mut [u8]) {
    let (h, w) = (shape.height, shape.width);
    let out = shape.pooled();
    let (oh, ow) = (out.height, out.width);
    let (pixels, _) = x.as_chunks::<C>();
    let (y_pixels, _) = y.as_chunks_mut::<C>();
    let (arg_pixels, _) = arg.as_chunks_mut::<C>();
    for ((x_img, y_img), arg_img) in pixels
        .chunks_exact(h * w)
        .zip(y_pixels.chunks_exact_mut(oh * ow))
        .zip(arg_pixels.chunks_exact_mut(oh * ow))
    {
        for i in 0..oh {
            for j in 0..ow {
                let mut best = [f32::NEG_INFINITY; C];
                let mut best_k = [first_in_window(i, j); C];
                for_each_in_window(i, j, h, w, |k, at| {
                    let src = &x_img[at];
                    for c in 0..C {
                        // `|`, not `||`: no branch, so the loop vectorises.
                        let wins = (src[c] > best[c]) | src[c].is_nan();
                        best[c] = if wins { src[c] } else { best[c] };
                        best_k[c] = if wins { k } else { best_k[c] };
                    }
                });
                y_img[i * ow + j] = best;
                arg_img[i * ow + j] = best_k;
            }
        }
    }
}

/// [`pool_images`] for any channel count.
#[inline(always)]
fn pool_images_any(x: &[f32], shape: Nhwc, y: &mut [f32], arg: &mut [u8]) {
    let (h, w, c) = (shape.height, shape.width, shape.channels);
    let out = shape.pooled();
    let (oh, ow) = (out.height, out.width);
    for ((x_img, y_img), arg_img) in x
        .chunks_exact(shape.image_len())
        .zip(y.chunks_exact_mut(out.image_len()))
        .zip(arg.chunks_exact_mut(out.image_len()))
    {
        for i in 0..oh {
            for j in 0..ow {
                let at = (i * ow + j) * c;
                let (best, best_k) = (&mut y_img[at..at + c], &mut arg_img[at..at + c]);
                best.fill(f32::NEG_INFINITY);
                best_k.fill(first_in_window(i, j));
                for_each_in_window(i, j, h, w, |k, at| {
                    let src = &x_img[at * c..][..c];
                    for ((m, mk), &v) in best.iter_mut().zip(best_k.iter_mut()).zip(src) {
                        let wins = (v > *m) | v.is_nan();
                        *m = if wins { v } else { *m };
                        *mk = if wins { k } else { *mk };
                    }
                });
            }
        }
    }
}

/// Calls `f(ky·3 + kx, sy·W + sx)` for each in-image position `(sy, sx) = (2i + ky − 1, 2j + kx − 1)`
/// of output `(i, j)`'s pool window, in row-major order.
#[inline(always)]
fn for_each_in_window(i: usize, j: usize, h: usize, w: usize, mut f: impl FnMut(u8, usize)) {
    for ky in 0..3 {
        let sy = (2 * i + ky).wrapping_sub(1);
        if sy >= h {
            continue;
        }
        for kx in 0..3 {
            let sx = (2 * j + kx).wrapping_sub(1);
            if sx < w {
                f((ky * 3 + kx) as u8, sy * w + sx);
            }
        }
    }
}

/// The window position PyTorch's max starts from (at −∞): the first in-image one.
#[inline(always)]
fn first_in_window(i: usize, j: usize) -> u8 {
    (usize::from(i == 0) * 3 + usize::from(j == 0)) as u8
}

simd_kernel! {
    /// The pool's backward pass for whole images, overwriting `dx` (`shape` is the pool's input):
    /// each output gradient goes to the position that won its window,
    /// `∂L/∂x[b, 2i + ky − 1, 2j + kx − 1, c] += dy[b, i, j, c]`; overlapping windows add up.
    fn unpool_images(dy: &[f32], arg: &[u8], shape: Nhwc, dx: &mut [f32]) => unpool_images_portable
}

#[inline(always)]
fn unpool_images_portable(dy: &[f32], arg: &[u8], shape: Nhwc, dx: &mut [f32]) {
    let (w, c) = (shape.width, shape.channels);
    let out = shape.pooled();
    let (oh, ow) = (out.height, out.width);
    dx.fill(0.0);
    for ((dx_img, dy_img), arg_img) in dx
        .chunks_exact_mut(shape.image_len())
        .zip(dy.chunks_exact(out.image_len()))
        .zip(arg.chunks_exact(out.image_len()))
    {
        for i in 0..oh {
            for j in 0..ow {
                let at = (i * ow + j) * c;
                for (ch, (&g, &k)) in dy_img[at..at + c]
                    .iter()
                    .zip(&arg_img[at..at + c])
                    .enumerate()
                {
                    // The winner is inside the image: k's row/column is ≥ 1 on the first row/column.
                    let (sy, sx) = (
                        2 * i + usize::from(k / 3) - 1,
                        2 * j + usize::from(k % 3) - 1,
                    );
                    dx_img[(sy * w + sx) * c + ch] += g;
                }
            }
        }
    }
}
