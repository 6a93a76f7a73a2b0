//! The batch path: numpy arrays in, one Rust loop with the GIL released, arrays out.

use crate::errors::{to_py, ArrayShapeError, ArrayTypeError, StateIndexError};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pmsm_fcs_core as core_;
use pmsm_fcs_core::Measurement;
use pyo3::prelude::*;
use pyo3::types::PyDict;

const NAMES: [&str; 6] = ["i_d", "i_q", "theta_e", "w_e", "i_d_ref", "i_q_ref"];

/// A short description of what the caller passed, for error messages.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    let ty = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    match (obj.getattr("dtype"), obj.getattr("ndim")) {
        (Ok(dt), Ok(nd)) => format!("a {nd}-D {ty} of dtype {dt}"),
        _ => format!("a {ty}"),
    }
}

/// A 1-D C-contiguous float64 array, or a project error naming the argument.
pub fn f64_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<PyReadonlyArray1<'py, f64>> {
    let a = obj.extract::<PyReadonlyArray1<'py, f64>>().map_err(|_| {
        ArrayTypeError::new_err(format!(
            "{name} must be a 1-D numpy array of float64, got {}",
            describe(obj)
        ))
    })?;
    if !a.is_c_contiguous() {
        return Err(ArrayShapeError::new_err(format!(
            "{name} must be C-contiguous (use numpy.ascontiguousarray)"
        )));
    }
    Ok(a)
}

macro_rules! try_int {
    ($obj:expr, $name:expr, $($t:ty),*) => {
        $(
            if let Ok(a) = $obj.extract::<PyReadonlyArray1<'_, $t>>() {
                if !a.is_c_contiguous() {
                    return Err(ArrayShapeError::new_err(format!(
                        "{} must be C-contiguous (use numpy.ascontiguousarray)", $name
                    )));
                }
                let s = a.as_slice()?;
                let mut out = Vec::with_capacity(s.len());
                for (k, &v) in s.iter().enumerate() {
                    #[allow(unused_comparisons)]
                    let ok = v >= 0 && (v as u64) < 8;
                    if !ok {
                        return Err(StateIndexError::new_err(format!(
                            "{}[{k}] = {v} is not a switching state: expected an integer in 0..=7",
                            $name
                        )));
                    }
                    out.push(v as u8);
                }
                return Ok(out);
            }
        )*
    };
}

/// The states of an integer array, each checked to be in 0..=7.
pub fn state_array(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<u8>> {
    try_int!(obj, name, u8, i64, i32, u32, i16, u16, i8, u64);
    Err(ArrayTypeError::new_err(format!(
        "{name} must be a 1-D numpy array of integers, got {}",
        describe(obj)
    )))
}

/// Checks that all arrays have one, non-zero length.
pub fn common_length(lengths: &[(&str, usize)]) -> PyResult<usize> {
    let (first, n) = lengths[0];
    for &(name, len) in &lengths[1..] {
        if len != n {
            return Err(ArrayShapeError::new_err(format!(
                "{name} has length {len} but {first} has length {n}: all arrays must have one length"
            )));
        }
    }
    if n == 0 {
        return Err(ArrayShapeError::new_err(
            "the batch is empty: the arrays must have at least one element",
        ));
    }
    Ok(n)
}

/// The measurements of a batch: six float arrays (named as in [`NAMES`]) and the applied
/// states, each validated (dtype, 1-D, C-contiguous, one non-zero length, states in 0..=7).
pub fn measurements(
    floats: [&Bound<'_, PyAny>; 6],
    applied: &Bound<'_, PyAny>,
) -> PyResult<Vec<Measurement>> {
    let arrays = floats
        .iter()
        .zip(NAMES)
        .map(|(a, n)| f64_array(a, n))
        .collect::<PyResult<Vec<_>>>()?;
    let cols = arrays
        .iter()
        .map(|a| a.as_slice())
        .collect::<Result<Vec<_>, _>>()?;
    let states = state_array(applied, "applied")?;
    let mut lengths: Vec<(&str, usize)> = NAMES
        .iter()
        .copied()
        .zip(cols.iter().map(|c| c.len()))
        .collect();
    lengths.push(("applied", states.len()));
    let n = common_length(&lengths)?;
    Ok((0..n)
        .map(|k| Measurement {
            i_d: cols[0][k],
            i_q: cols[1][k],
            theta_e: cols[2][k],
            w_e: cols[3][k],
            i_d_ref: cols[4][k],
            i_q_ref: cols[5][k],
            applied: states[k],
        })
        .collect())
}

pub fn decide_batch<'py>(
    py: Python<'py>,
    ctrl: &core_::Controller,
    floats: [&Bound<'py, PyAny>; 6],
    applied: &Bound<'py, PyAny>,
    details: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let batch = measurements(floats, applied)?;
    let n = batch.len();
    let ctrl = *ctrl;
    let decisions: Result<Vec<core_::Decision>, core_::Error> =
        py.detach(|| batch.iter().map(|m| ctrl.decide(m)).collect());
    let decisions = decisions.map_err(to_py)?;
    let state: Vec<u8> = decisions.iter().map(|d| d.state).collect();
    let state = PyArray1::from_vec(py, state);
    if !details {
        return Ok(state.into_any());
    }
    let h = ctrl.config().horizon;
    let cost: Vec<f64> = decisions.iter().map(|d| d.cost).collect();
    let evals: Vec<u32> = decisions
        .iter()
        .flat_map(|d| d.evaluations[..h].iter().copied())
        .collect();
    let limited: Vec<bool> = decisions.iter().map(|d| d.limited).collect();
    let fault: Vec<bool> = decisions.iter().map(|d| d.fault).collect();
    let out = PyDict::new(py);
    out.set_item("state", state)?;
    out.set_item("cost", PyArray1::from_vec(py, cost))?;
    out.set_item(
        "evaluations",
        PyArray1::from_vec(py, evals).reshape([n, h])?,
    )?;
    out.set_item("limited", PyArray1::from_vec(py, limited))?;
    out.set_item("fault", PyArray1::from_vec(py, fault))?;
    Ok(out.into_any())
}
