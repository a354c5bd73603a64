//! Which kind of device a tensor lives on: the one fact hra's CPU and GPU code paths branch on.
//!
//! On the CPU backends (flex, ndarray) a "device" is host memory: building a tensor from a host
//! buffer and reading it back cost a copy at most, and hra's own channels-last kernels
//! ([`nhwc_ops`](crate::nhwc_ops)) run there. On the others (wgpu, cuda) every upload is a
//! transfer and every read a synchronisation, so observations go up as packed bytes
//! ([`obs_to_tensor`](crate::obs_to_tensor)), actions are drawn on the device and minibatches
//! are selected there (hra-ppo).

use burn::backend::DispatchDevice;
use burn::prelude::*;

/// Whether `device` (with or without autodiff) is one of the CPU backends: flex or ndarray.
pub fn is_cpu(device: &Device) -> bool {
    match device.clone().inner().as_dispatch() {
        #[cfg(feature = "flex")]
        DispatchDevice::Flex(_) => true,
        #[cfg(feature = "ndarray")]
        DispatchDevice::NdArray(_) => true,
        _ => false,
    }
}
