//! The NHWC kernels of [`crate::nhwc_kernels`] as Burn operations with hand-written backward
//! passes, for the CPU backends (flex and ndarray), through Burn's `#[backend_extension]`.
//!
//! Why: on flex, Burn's `Conv2d`/`MaxPool2d` spent most of an IMPALA training step in a
//! batch-as-channels weight-gradient convolution, a transposed convolution for the input gradient
//! and an arg-max pool with a scatter backward (docs/performance.md). Here each convolution is
//! one gemm per chunk of images in both directions and the pool keeps one byte per output.
//!
//! The weight stays in Burn's `[O, C, 3, 3]` layout (the `Conv2d` parameter, so checkpoints do
//! not change); it is packed per call, which costs `9·C·O` floats.
//!
//! [`supports`] says whether a device runs these ops; other backends (wgpu) keep Burn's modules.
//! [`set_cpu_kernels`] switches the trunks back to Burn's modules on CPU too (a process-wide
//! choice like PyTorch's `torch.backends.mkldnn.enabled`, for comparisons and as an escape hatch).

// burn-ndarray is deprecated upstream; hra still supports it as a backend.
#![allow(deprecated)]

use std::borrow::Cow;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::tensor::FloatTensor;
use burn::backend::{Autodiff, Backend, Dispatch, TensorMetadata, backend_extension};
use burn::prelude::*;
use burn::tensor::{DType, TensorData};

use crate::nhwc_kernels::{self, ConvOutputGrad, Nhwc};

/// The two operations, on any backend that implements them.
#[backend_extension(
    Autodiff,
    Flex: cfg(feature = "flex"),
    NdArray: cfg(feature = "ndarray")
)]
pub trait NhwcOps: burn::backend::Backend {
    /// 3×3 same convolution with bias ([`nhwc_kernels::conv3x3_forward`]).
    ///
    /// # Shapes
    /// `x: [B, H, W, C]`, `weight: [O, C, 3, 3]`, `bias: [O]` → `[B, H, W, O]`
    fn conv3x3_same(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
    ) -> FloatTensor<Self>;

    /// 3×3 same convolution with bias, then the 3×3/2 max-pool with padding 1
    /// ([`nhwc_kernels::conv3x3_pool_forward`]).
    ///
    /// # Shapes
    /// `x: [B, H, W, C]`, `weight: [O, C, 3, 3]`, `bias: [O]` → `[B, ⌈H/2⌉, ⌈W/2⌉, O]`
    fn conv3x3_same_max_pool(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
    ) -> FloatTensor<Self>;
}

/// Which implementation the IMPALA and APDAC trunks use on a CPU backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CpuKernels {
    /// This module's channels-last kernels (the default).
    Nhwc,
    /// Burn's `Conv2d` and `MaxPool2d`, channels-first.
    Burn,
}

impl CpuKernels {
    /// Both, in their command-line spelling.
    pub const ALL: [CpuKernels; 2] = [CpuKernels::Nhwc, CpuKernels::Burn];

    /// The command-line spelling.
    pub fn name(self) -> &'static str {
        match self {
            CpuKernels::Nhwc => "nhwc",
            CpuKernels::Burn => "burn",
        }
    }
}

static BURN_KERNELS_ON_CPU: AtomicBool = AtomicBool::new(false);

/// Chooses the CPU implementation for the whole process (both give the same function within
/// float rounding). Set it before building or running models: a switch mid-step is not defined.
pub fn set_cpu_kernels(kernels: CpuKernels) {
    BURN_KERNELS_ON_CPU.store(kernels == CpuKernels::Burn, Ordering::Relaxed);
}

/// The implementation [`set_cpu_kernels`] chose.
pub fn cpu_kernels() -> CpuKernels {
    if BURN_KERNELS_ON_CPU.load(Ordering::Relaxed) {
        CpuKernels::Burn
    } else {
        CpuKernels::Nhwc
    }
}

/// Whether the trunks run `device`'s convolutions through [`NhwcOps`]: [`supports`] and not
/// switched off by [`set_cpu_kernels`].
pub fn enabled_on(device: &Device) -> bool {
    cpu_kernels() == CpuKernels::Nhwc && supports(device)
}

/// Whether `device` (with or without autodiff) runs [`NhwcOps`]: the CPU backends, flex and
/// ndarray, do ([`is_cpu`](crate::is_cpu)).
pub fn supports(device: &Device) -> bool {
    crate::is_cpu(device)
}

/// [`NhwcOps::conv3x3_same`] on tensors: `x: [B, H, W, C]`, `weight: [O, C, 3, 3]`, `bias: [O]`.
///
/// # Panics
/// On a device for which [`supports`] is false.
pub fn conv3x3_same(x: Tensor<4>, weight: Tensor<4>, bias: Tensor<1>) -> Tensor<4> {
    Tensor::from_dispatch(<Dispatch as NhwcOps>::conv3x3_same(
        x.into_dispatch(),
        weight.into_dispatch(),
        bias.into_dispatch(),
    ))
}

/// [`NhwcOps::conv3x3_same_max_pool`] on tensors: `x: [B, H, W, C]`, `weight: [O, C, 3, 3]`,
/// `bias: [O]` → `[B, ⌈H/2⌉, ⌈W/2⌉, O]`.
///
/// # Panics
/// On a device for which [`supports`] is false.
pub fn conv3x3_same_max_pool(x: Tensor<4>, weight: Tensor<4>, bias: Tensor<1>) -> Tensor<4> {
    Tensor::from_dispatch(<Dispatch as NhwcOps>::conv3x3_same_max_pool(
        x.into_dispatch(),
        weight.into_dispatch(),
        bias.into_dispatch(),
    ))
}

/// Host access to a CPU backend's f32 tensors.
trait HostFloats: Backend {
    /// The tensor's values in row-major order (borrowed where the storage allows).
    fn host(tensor: &FloatTensor<Self>) -> Cow<'_, [f32]>;
    /// A tensor owning `values`.
    fn from_host(values: Vec<f32>, shape: Vec<usize>) -> FloatTensor<Self>;
}

#[cfg(feature = "flex")]
impl HostFloats for burn::backend::Flex {
    fn host(tensor: &FloatTensor<Self>) -> Cow<'_, [f32]> {
        assert_eq!(
            tensor.dtype(),
            DType::F32,
            "the NHWC kernels run on f32 tensors"
        );
        match tensor.as_slice::<f32>() {
            Some(values) => Cow::Borrowed(values),
            None => Cow::Owned(
                tensor
                    .to_contiguous()
                    .as_slice::<f32>()
                    .expect("contiguous")
                    .to_vec(),
            ),
        }
    }

    fn from_host(values: Vec<f32>, shape: Vec<usize>) -> FloatTensor<Self> {
        burn::backend::flex::FlexTensor::from_data(TensorData::new(values, shape))
    }
}

#[cfg(feature = "ndarray")]
impl HostFloats for burn::backend::NdArray {
    fn host(tensor: &FloatTensor<Self>) -> Cow<'_, [f32]> {
        use burn::backend::ndarray::NdArrayTensor;
        let NdArrayTensor::F32(storage) = tensor else {
            panic!(
                "the NHWC kernels run on f32 tensors, got {:?}",
                tensor.dtype()
            );
        };
        // Borrowed in standard layout; a strided view (a permuted input) is copied in order.
        let view = storage.view();
        match view.to_slice() {
            Some(values) => Cow::Borrowed(values),
            None => Cow::Owned(view.iter().copied().collect()),
        }
    }

    fn from_host(values: Vec<f32>, shape: Vec<usize>) -> FloatTensor<Self> {
        burn::backend::ndarray::NdArrayTensor::from_data(TensorData::new(values, shape))
    }
}

fn nhwc_of<B: Backend>(tensor: &FloatTensor<B>) -> Nhwc {
    let dims = tensor.shape().dims::<4>();
    Nhwc {
        batch: dims[0],
        height: dims[1],
        width: dims[2],
        channels: dims[3],
    }
}

/// A convolution's forward pass on host memory, with or without the pool after it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pool {
    /// [`nhwc_kernels::conv3x3_forward`].
    None,
    /// [`nhwc_kernels::conv3x3_pool_forward`].
    MaxPool3x3s2,
}

/// What the backward pass keeps of a forward convolution.
#[derive(Debug, Clone)]
struct ConvSaved<B: Backend> {
    /// The input `[B, H, W, C]`.
    x: FloatTensor<B>,
    /// The weight packed `[9·C, O]`.
    packed: Arc<Vec<f32>>,
    /// `[O, C]`.
    channels: [usize; 2],
    /// The pool's window positions, when pooled.
    pool_arg: Option<Arc<Vec<u8>>>,
}

/// Forward convolution on host memory: the output and what the backward pass needs.
fn conv_forward<B: HostFloats>(
    x: FloatTensor<B>,
    weight: &FloatTensor<B>,
    bias: &FloatTensor<B>,
    pool: Pool,
) -> (FloatTensor<B>, ConvSaved<B>) {
    let shape = nhwc_of::<B>(&x);
    let [c_out, c_in, kh, kw] = weight.shape().dims::<4>();
    assert_eq!(
        [c_in, kh, kw],
        [shape.channels, 3, 3],
        "conv3x3_same: weight [O, C, 3, 3]"
    );
    let packed = nhwc_kernels::pack_conv3x3_weight(&B::host(weight), c_in, c_out);
    let conv_shape = shape.with_channels(c_out);
    let (y, out, pool_arg) = match pool {
        Pool::None => {
            let y = nhwc_kernels::conv3x3_forward(&B::host(&x), shape, &packed, &B::host(bias));
            (y, conv_shape, None)
        }
        Pool::MaxPool3x3s2 => {
            let (y, arg) =
                nhwc_kernels::conv3x3_pool_forward(&B::host(&x), shape, &packed, &B::host(bias));
            (y, conv_shape.pooled(), Some(Arc::new(arg)))
        }
    };
    let dims = vec![out.batch, out.height, out.width, out.channels];
    let saved = ConvSaved {
        x,
        packed: Arc::new(packed),
        channels: [c_out, c_in],
        pool_arg,
    };
    (B::from_host(y, dims), saved)
}

macro_rules! host_nhwc_ops {
    ($backend:ty) => {
        impl NhwcOps for $backend {
            fn conv3x3_same(
                x: FloatTensor<Self>,
                weight: FloatTensor<Self>,
                bias: FloatTensor<Self>,
            ) -> FloatTensor<Self> {
                conv_forward::<Self>(x, &weight, &bias, Pool::None).0
            }

            fn conv3x3_same_max_pool(
                x: FloatTensor<Self>,
                weight: FloatTensor<Self>,
                bias: FloatTensor<Self>,
            ) -> FloatTensor<Self> {
                conv_forward::<Self>(x, &weight, &bias, Pool::MaxPool3x3s2).0
            }
        }
    };
}

#[cfg(feature = "flex")]
host_nhwc_ops!(burn::backend::Flex);
#[cfg(feature = "ndarray")]
host_nhwc_ops!(burn::backend::NdArray);

#[derive(Debug)]
struct Conv3x3Backward;

impl<B: HostFloats> Backward<B, 3> for Conv3x3Backward {
    type State = ConvSaved<B>;

    fn backward(self, ops: Ops<Self::State, 3>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [node_x, node_weight, node_bias] = ops.parents;
        let dy = grads.consume::<B>(&ops.node);
        let saved = ops.state;
        let [c_out, c_in] = saved.channels;
        let shape = nhwc_of::<B>(&saved.x);
        let dy_host = B::host(&dy);
        let output_grad = match &saved.pool_arg {
            None => ConvOutputGrad::Dense(&dy_host),
            Some(arg) => ConvOutputGrad::Pooled {
                grad: &dy_host,
                arg,
            },
        };
        let g = nhwc_kernels::conv3x3_backward(
            &B::host(&saved.x),
            shape,
            &saved.packed,
            output_grad,
            node_x.is_some(),
        );
        if let (Some(node), Some(dx)) = (node_x, g.x) {
            let dims = vec![shape.batch, shape.height, shape.width, c_in];
            grads.register::<B>(node.id, B::from_host(dx, dims));
        }
        if let Some(node) = node_weight {
            let oihw = nhwc_kernels::unpack_conv3x3_weight(&g.packed_weight, c_in, c_out);
            grads.register::<B>(node.id, B::from_host(oihw, vec![c_out, c_in, 3, 3]));
        }
        if let Some(node) = node_bias {
            grads.register::<B>(node.id, B::from_host(g.bias, vec![c_out]));
        }
    }
}

/// The autodiff form of both ops: forward on `B`, [`Conv3x3Backward`] registered when tracked.
fn tracked_conv<B: HostFloats + NhwcOps, C: CheckpointStrategy>(
    x: FloatTensor<Autodiff<B, C>>,
    weight: FloatTensor<Autodiff<B, C>>,
    bias: FloatTensor<Autodiff<B, C>>,
    pool: Pool,
) -> FloatTensor<Autodiff<B, C>> {
    match Conv3x3Backward
        .prepare::<C>([x.node(), weight.node(), bias.node()])
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => {
            let (y, saved) = conv_forward::<B>(
                x.into_primitive(),
                weight.primitive(),
                bias.primitive(),
                pool,
            );
            prep.finish(saved, y)
        }
        OpsKind::UnTracked(prep) => {
            let (x, weight, bias) = (
                x.into_primitive(),
                weight.into_primitive(),
                bias.into_primitive(),
            );
            prep.finish(match pool {
                Pool::None => B::conv3x3_same(x, weight, bias),
                Pool::MaxPool3x3s2 => B::conv3x3_same_max_pool(x, weight, bias),
            })
        }
    }
}

impl<B: HostFloats + NhwcOps, C: CheckpointStrategy> NhwcOps for Autodiff<B, C> {
    fn conv3x3_same(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
    ) -> FloatTensor<Self> {
        tracked_conv::<B, C>(x, weight, bias, Pool::None)
    }

    fn conv3x3_same_max_pool(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
    ) -> FloatTensor<Self> {
        tracked_conv::<B, C>(x, weight, bias, Pool::MaxPool3x3s2)
    }
}
