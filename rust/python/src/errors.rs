//! Core errors become the project's Python exceptions (defined in `pmsm_fcs.errors`, so
//! the pure-Python reference raises the very same classes).

use pmsm_fcs_core::Error;
use pyo3::prelude::*;

pyo3::import_exception!(pmsm_fcs.errors, ParameterError);
pyo3::import_exception!(pmsm_fcs.errors, StateIndexError);
pyo3::import_exception!(pmsm_fcs.errors, ArrayShapeError);
pyo3::import_exception!(pmsm_fcs.errors, ArrayTypeError);

/// Maps a core error to its Python exception, keeping the core's message.
pub fn to_py(e: Error) -> PyErr {
    match e {
        Error::StateIndex { .. } => StateIndexError::new_err(e.to_string()),
        _ => ParameterError::new_err(e.to_string()),
    }
}

/// An error for a bad value found at the Python surface.
pub fn parameter(name: &str, value: impl std::fmt::Display, allowed: &str) -> PyErr {
    ParameterError::new_err(format!(
        "{name} = {value} is not allowed: expected {allowed}"
    ))
}
