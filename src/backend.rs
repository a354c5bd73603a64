//! Backend chosen at run time from the config (burn.md §3.1: Burn 0.22 has no backend type
//! parameter; a backend is a `Device` value). Which names work depends on the cargo features the
//! binary was built with: `flex` and `ndarray` by default, `wgpu` with `--features wgpu`.

use burn::prelude::*;

/// Backend names this binary was built with.
pub fn compiled() -> Vec<&'static str> {
    let mut names = Vec::new();
    if cfg!(feature = "flex") {
        names.push("flex");
    }
    if cfg!(feature = "ndarray") {
        names.push("ndarray");
    }
    if cfg!(feature = "wgpu") {
        names.push("wgpu");
    }
    names
}

/// Checks that `name` is compiled in; the message names the field and the fix.
pub fn check(name: &str) -> Result<(), String> {
    if compiled().contains(&name) {
        Ok(())
    } else if ["flex", "ndarray", "wgpu"].contains(&name) {
        Err(format!(
            "backend: `{name}` is not compiled into this binary (compiled: {}); rebuild with `cargo build --release --features {name}`",
            compiled().join(", ")
        ))
    } else {
        Err(format!(
            "backend: unknown backend `{name}`; use \"flex\" (default CPU), \"ndarray\" or \"wgpu\""
        ))
    }
}

/// The plain (non-autodiff) device for `name`. Call [`check`] first.
///
/// # Errors
/// The [`check`] message if `name` is not compiled in.
pub fn device(name: &str) -> Result<Device, String> {
    check(name)?;
    match name {
        #[cfg(feature = "flex")]
        "flex" => Ok(Device::flex()),
        #[cfg(feature = "ndarray")]
        #[allow(deprecated)]
        // burn-ndarray is deprecated upstream (burn.md G8); users asked for it.
        "ndarray" => Ok(Device::ndarray()),
        #[cfg(feature = "wgpu")]
        "wgpu" => probe(Device::wgpu(DeviceKind::DefaultDevice)),
        other => Err(format!(
            "backend: `{other}` is not compiled into this binary"
        )),
    }
}

/// Runs one tiny op on `device` so that a missing adapter is a clear error before training, not a
/// panic deep inside the first forward pass (burn.md §8: "No adapter found", #792).
#[cfg(feature = "wgpu")]
fn probe(device: Device) -> Result<Device, String> {
    use std::sync::{Arc, Mutex};
    // CubeCL initialises the adapter on a worker thread; its panic carries the real reason, the
    // caller only sees a closed channel. Collect every panic message while probing.
    let messages = Arc::new(Mutex::new(Vec::<String>::new()));
    let hook = std::panic::take_hook();
    let sink = Arc::clone(&messages);
    std::panic::set_hook(Box::new(move |info| {
        let text = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("unknown panic");
        if let Ok(mut m) = sink.lock() {
            m.push(text.to_string());
        }
    }));
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let t = Tensor::<1>::from_data(TensorData::new(vec![1f32, 2.0], [2]), &device);
        t.sum().into_data().iter::<f32>().next()
    }));
    std::panic::set_hook(hook);
    match outcome {
        Ok(Some(3.0)) => Ok(device),
        Ok(other) => Err(format!(
            "backend: wgpu computed 1 + 2 = {other:?} on its default adapter; use backend=flex"
        )),
        Err(_) => {
            let seen = messages.lock().map(|m| m.join(" / ")).unwrap_or_default();
            // One line: Burn's and CubeCL's panics span several.
            let why: String = seen
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" ")
                .chars()
                .take(400)
                .collect();
            Err(format!(
                "backend: wgpu found no usable adapter ({why}); install a GPU driver, or on a \
                 machine without a GPU the software Vulkan driver (`apt-get install -y \
                 mesa-vulkan-drivers`), or use backend=flex"
            ))
        }
    }
}
