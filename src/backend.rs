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
        "wgpu" => Ok(Device::wgpu(DeviceKind::DefaultDevice)),
        other => Err(format!(
            "backend: `{other}` is not compiled into this binary"
        )),
    }
}
