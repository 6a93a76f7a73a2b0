//! The batch path: numpy arrays in, the core's decisions written straight into freshly
//! allocated numpy arrays with the GIL released, arrays out.
//!
//! Memory: the inputs are read in place (no copy of the float columns, no intermediate
//! vector of measurements or outcomes); the only extra is the applied states as bytes
//! (one byte per decision). Every output is allocated before the first decision, by numpy
//! (its `MemoryError` when it does not fit), so a batch that cannot fit fails at once and
//! never aborts the interpreter. Signals are checked every [`signals::SLICE`]: Ctrl-C
//! stops a long batch with `KeyboardInterrupt`, and its outputs, never returned, are
//! dropped whole.

use crate::errors::{to_py, try_vec, ArrayShapeError, ArrayTypeError, StateIndexError};
use crate::signals::Ticker;
use numpy::{
    Element, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArrayDyn,
    PyUntypedArrayMethods,
};
use pmsm_fcs_core as core_;
use pmsm_fcs_core::Measurement;
use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

const NAMES: [&str; 6] = ["i_d", "i_q", "theta_e", "w_e", "i_d_ref", "i_q_ref"];

/// A short description of what the caller passed, for error messages.
pub(crate) fn describe(obj: &Bound<'_, PyAny>) -> String {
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

/// The contiguity and alignment every array is read with (the core reads it as a slice).
fn check_layout(name: &str, c_contiguous: bool, aligned: bool) -> PyResult<()> {
    if !c_contiguous {
        return Err(ArrayShapeError::new_err(format!(
            "{name} must be C-contiguous (use numpy.ascontiguousarray)"
        )));
    }
    if !aligned {
        // A view at an odd byte offset (of a byte buffer, a packed record): refused rather
        // than copied, so that a batch never silently doubles its memory.
        return Err(ArrayTypeError::new_err(format!(
            "{name} = a misaligned array (its data at an address that is not a multiple of \
             its item size) is not allowed: expected an aligned array (numpy.require({name}, \
             requirements='CA') makes an aligned copy)"
        )));
    }
    Ok(())
}

/// A 1-D C-contiguous aligned float64 array, or a project error naming the argument.
pub fn f64_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<PyReadonlyArray1<'py, f64>> {
    let a = obj.extract::<PyReadonlyArray1<'py, f64>>().map_err(|_| {
        ArrayTypeError::new_err(format!(
            "{name} must be a 1-D numpy array of float64, got {}",
            describe(obj)
        ))
    })?;
    check_layout(name, a.is_c_contiguous(), a.is_aligned())?;
    Ok(a)
}

macro_rules! try_int {
    ($obj:expr, $name:expr, $($t:ty),*) => {
        $(
            if let Ok(a) = $obj.extract::<PyReadonlyArray1<'_, $t>>() {
                check_layout($name, a.is_c_contiguous(), a.is_aligned())?;
                let s = a.as_slice()?;
                let mut out = try_vec::<u8>(s.len(), $name)?;
                for (k, (&v, o)) in s.iter().zip(out.iter_mut()).enumerate() {
                    #[allow(unused_comparisons)]
                    let ok = v >= 0 && (v as u64) < 8;
                    if !ok {
                        return Err(StateIndexError::new_err(format!(
                            "{}[{k}] = {v} is not a switching state: expected an integer in 0..=7",
                            $name
                        )));
                    }
                    *o = v as u8;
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

/// The validated inputs of a batch: the six float arrays (named as in [`NAMES`]), borrowed
/// from numpy, and the applied states.
pub struct Inputs<'py> {
    floats: Vec<PyReadonlyArray1<'py, f64>>,
    states: Vec<u8>,
}

/// The rows of a batch, read in place.
#[derive(Clone, Copy)]
pub struct Rows<'a> {
    cols: [&'a [f64]; 6],
    states: &'a [u8],
}

impl Rows<'_> {
    pub fn len(&self) -> usize {
        self.states.len()
    }

    #[inline(always)]
    pub fn get(&self, k: usize) -> Measurement {
        Measurement {
            i_d: self.cols[0][k],
            i_q: self.cols[1][k],
            theta_e: self.cols[2][k],
            w_e: self.cols[3][k],
            i_d_ref: self.cols[4][k],
            i_q_ref: self.cols[5][k],
            applied: self.states[k],
        }
    }
}

impl<'py> Inputs<'py> {
    /// Validates the arrays (dtype, 1-D, C-contiguous, aligned, one non-zero length,
    /// states in 0..=7).
    pub fn new(floats: [&Bound<'py, PyAny>; 6], applied: &Bound<'py, PyAny>) -> PyResult<Self> {
        let floats = floats
            .iter()
            .zip(NAMES)
            .map(|(a, n)| f64_array(a, n))
            .collect::<PyResult<Vec<_>>>()?;
        let states = state_array(applied, "applied")?;
        let mut lengths: Vec<(&str, usize)> = NAMES
            .iter()
            .copied()
            .zip(floats.iter().map(|c| c.len()))
            .collect();
        lengths.push(("applied", states.len()));
        common_length(&lengths)?;
        Ok(Self { floats, states })
    }

    pub fn rows(&self) -> PyResult<Rows<'_>> {
        let mut cols: [&[f64]; 6] = [&[]; 6];
        for (c, a) in cols.iter_mut().zip(&self.floats) {
            *c = a.as_slice()?;
        }
        Ok(Rows {
            cols,
            states: &self.states,
        })
    }
}

/// The measurements of a batch as one vector (for the timing helpers, which cycle through
/// a recorded run), reserved fallibly.
pub fn measurements(
    floats: [&Bound<'_, PyAny>; 6],
    applied: &Bound<'_, PyAny>,
) -> PyResult<Vec<Measurement>> {
    let inputs = Inputs::new(floats, applied)?;
    let rows = inputs.rows()?;
    let mut out = Vec::new();
    out.try_reserve_exact(rows.len()).map_err(|_| {
        PyMemoryError::new_err(format!(
            "the {} measurements do not fit in memory",
            rows.len()
        ))
    })?;
    out.extend((0..rows.len()).map(|k| rows.get(k)));
    Ok(out)
}

/// The warm starts of a batch: a 2-D C-contiguous uint8 array with one row per
/// measurement (states in 0..=7), borrowed in place.
fn previous_rows<'py>(obj: &Bound<'py, PyAny>, n: usize) -> PyResult<PyReadonlyArray2<'py, u8>> {
    let a = obj.extract::<PyReadonlyArray2<'py, u8>>().map_err(|_| {
        ArrayTypeError::new_err(format!(
            "previous must be a 2-D numpy array of uint8 (one row per decision), got {}",
            describe(obj)
        ))
    })?;
    check_layout("previous", a.is_c_contiguous(), a.is_aligned())?;
    let shape = a.shape();
    if shape[0] != n {
        return Err(ArrayShapeError::new_err(format!(
            "previous has {} rows but i_d has length {n}: one row per decision",
            shape[0]
        )));
    }
    let s = a.as_slice()?;
    if let Some((k, &v)) = s.iter().enumerate().find(|(_, &v)| v >= 8) {
        let (r, c) = (k / shape[1].max(1), k % shape[1].max(1));
        return Err(StateIndexError::new_err(format!(
            "previous[{r}, {c}] = {v} is not a switching state: expected an integer in 0..=7"
        )));
    }
    Ok(a)
}

/// A new uninitialised numpy array (every element is written before it is returned),
/// allocated by numpy: `MemoryError` when it does not fit.
fn empty<'py, T: Element>(
    py: Python<'py>,
    shape: &[usize],
    what: &str,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let a = py
        .import("numpy")?
        .call_method1("empty", (PyTuple::new(py, shape)?, numpy::dtype::<T>(py)))
        .map_err(|e| {
            if e.is_instance_of::<PyMemoryError>(py) {
                let err = PyMemoryError::new_err(format!(
                    "decide_batch: the output {what} ({}) does not fit in memory (a \
                     smaller batch would): {e}",
                    shape
                        .iter()
                        .map(|s| s.to_string())
                        .collect::<Vec<_>>()
                        .join(" x ")
                ));
                err.set_cause(py, Some(e));
                err
            } else {
                e
            }
        })?;
    Ok(a.cast_into::<PyArrayDyn<T>>()?)
}

/// The arrays of `details=True`, written row by row.
struct Details<'a> {
    h: usize,
    cost: &'a mut [f64],
    evaluations: &'a mut [u32],
    limited: &'a mut [bool],
    fault: &'a mut [bool],
    /// Sphere decoding's `sequence` and `budget_hit`.
    sphere: Option<(&'a mut [u8], &'a mut [bool])>,
}

impl Details<'_> {
    #[inline(always)]
    fn write(&mut self, k: usize, o: &core_::Outcome) {
        let (h, d) = (self.h, &o.decision);
        self.cost[k] = d.cost;
        self.evaluations[k * h..(k + 1) * h].copy_from_slice(&d.evaluations[..h]);
        self.limited[k] = d.limited;
        self.fault[k] = d.fault;
        if let Some((seq, hit)) = self.sphere.as_mut() {
            // Each row: the decision's sequence, a shorter one (limited, fault) padded
            // with its last state.
            let s = o.sequence();
            for (j, x) in seq[k * h..(k + 1) * h].iter_mut().enumerate() {
                *x = s[j.min(s.len() - 1)];
            }
            hit[k] = o.budget_hit;
        }
    }
}

fn slice_mut<'a, T: Element>(a: &'a mut PyReadwriteArrayDyn<'_, T>) -> PyResult<&'a mut [T]> {
    Ok(a.as_slice_mut()?)
}

#[allow(clippy::too_many_arguments)]
pub fn decide_batch<'py>(
    py: Python<'py>,
    ctrl: &core_::Controller,
    floats: [&Bound<'py, PyAny>; 6],
    applied: &Bound<'py, PyAny>,
    previous: Option<&Bound<'py, PyAny>>,
    details: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let inputs = Inputs::new(floats, applied)?;
    let rows = inputs.rows()?;
    let n = rows.len();
    let prev = previous.map(|p| previous_rows(p, n)).transpose()?;
    let (prev, width) = match &prev {
        Some(a) => (a.as_slice()?, a.shape()[1]),
        None => (&[][..], 0),
    };
    let ctrl = *ctrl;
    let h = ctrl.config().horizon;
    let sphere = ctrl.config().strategy == core_::Strategy::Sphere;

    // Every output first: a batch that does not fit fails before any work.
    let state = empty::<u8>(py, &[n], "state")?;
    let more = if details {
        let cost = empty::<f64>(py, &[n], "cost")?;
        let evaluations = empty::<u32>(py, &[n, h], "evaluations")?;
        let limited = empty::<bool>(py, &[n], "limited")?;
        let fault = empty::<bool>(py, &[n], "fault")?;
        let seq = if sphere {
            Some((
                empty::<u8>(py, &[n, h], "sequence")?,
                empty::<bool>(py, &[n], "budget_hit")?,
            ))
        } else {
            None
        };
        Some((cost, evaluations, limited, fault, seq))
    } else {
        None
    };

    {
        let mut state_rw = state.readwrite();
        let state_out = slice_mut(&mut state_rw)?;
        // Borrow guards of the detail arrays, alive while the slices are written.
        let mut guards = more.as_ref().map(|(c, e, l, f, s)| {
            (
                c.readwrite(),
                e.readwrite(),
                l.readwrite(),
                f.readwrite(),
                s.as_ref().map(|(q, b)| (q.readwrite(), b.readwrite())),
            )
        });
        let mut sink = match guards.as_mut() {
            None => None,
            Some((c, e, l, f, s)) => Some(Details {
                h,
                cost: slice_mut(c)?,
                evaluations: slice_mut(e)?,
                limited: slice_mut(l)?,
                fault: slice_mut(f)?,
                sphere: match s.as_mut() {
                    None => None,
                    Some((q, b)) => Some((slice_mut(q)?, slice_mut(b)?)),
                },
            }),
        };
        let mut ticker = Ticker::new();
        py.detach(|| -> PyResult<()> {
            for k in 0..n {
                let m = rows.get(k);
                let warm = if width == 0 {
                    &[][..]
                } else {
                    &prev[k * width..(k + 1) * width]
                };
                let o = ctrl.decide_with(&m, warm).map_err(to_py)?;
                state_out[k] = o.decision.state;
                if let Some(d) = sink.as_mut() {
                    d.write(k, &o);
                }
                ticker.tick()?;
            }
            Ok(())
        })?;
    }

    let Some((cost, evaluations, limited, fault, seq)) = more else {
        return Ok(state.into_any());
    };
    let out = PyDict::new(py);
    out.set_item("state", state)?;
    out.set_item("cost", cost)?;
    out.set_item("evaluations", evaluations)?;
    out.set_item("limited", limited)?;
    out.set_item("fault", fault)?;
    if let Some((sequence, budget_hit)) = seq {
        out.set_item("sequence", sequence)?;
        out.set_item("budget_hit", budget_hit)?;
    }
    Ok(out.into_any())
}
