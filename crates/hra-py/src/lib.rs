//! `hra_envs._native`: the Rust half of the Python package `hra_envs` (issue 27).
//!
//! [`compute_advantages`]: `hra_core::cases`, the JSON case schema of `hra advantages`, so
//! Python gets the same math and the same one-line errors.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Computes one case (or a `{"cases": [...]}` batch) given as JSON text in the schema of
/// `hra advantages` and returns the output JSON that command prints.
///
/// # Errors
/// `ValueError` with `hra_core::cases::CaseError`'s one-line message, which names the field.
#[pyfunction]
fn compute_advantages(py: Python<'_>, case_json: &str) -> PyResult<String> {
    let case_json = case_json.to_owned();
    py.detach(move || hra_core::cases::compute_json(&case_json))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The module `hra_envs._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(compute_advantages, m)?)?;
    Ok(())
}
