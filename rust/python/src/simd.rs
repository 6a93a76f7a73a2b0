//! Which vector instructions single step, full enumeration and IM use (`pmsm_fcs_core::simd`): read and cap
//! the process-wide level. Results never depend on it, only speed does.

use crate::args;
use crate::errors::parameter;
use pmsm_fcs_core::simd::{self, Level};
use pyo3::prelude::*;

/// The levels this CPU runs, in increasing order of width (``"baseline"`` first).
#[pyfunction]
pub fn simd_levels() -> Vec<&'static str> {
    Level::up_to(simd::available()).map(Level::name).collect()
}

/// The widest level that single step, full enumeration and IM may use now (each up to
/// its own widest: ``Controller.simd_levels``).
#[pyfunction]
pub fn simd_level() -> &'static str {
    simd::active().name()
}

/// Caps the level at ``level`` (one of :func:`simd_levels`; process-wide) and returns the
/// level that was active.
#[pyfunction]
pub fn set_simd_level(level: &Bound<'_, PyAny>) -> PyResult<&'static str> {
    let names = simd_levels();
    let allowed = format!("one of {} on this CPU", names.join(", "));
    let name = args::text(level, "level", &allowed)?;
    match Level::from_name(&name) {
        Some(l) if l <= simd::available() => Ok(simd::set_cap(l).name()),
        _ => Err(parameter("level", format!("'{name}'"), &allowed)),
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simd_levels, m)?)?;
    m.add_function(wrap_pyfunction!(simd_level, m)?)?;
    m.add_function(wrap_pyfunction!(set_simd_level, m)?)?;
    Ok(())
}
