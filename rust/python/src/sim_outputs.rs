//! The logged arrays of `simulate_closed_loop`: B drives x K periods, allocated once per
//! call, lent to the simulator as one trace per drive, handed to Python as numpy arrays.

use numpy::{PyArray1, PyArrayMethods};
use pmsm_fcs_sim as sim;
use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A zeroed vector of `n` items, or `MemoryError` (never an abort) when it cannot be had.
fn zeroed<T: Clone + Default>(n: usize, what: &str) -> PyResult<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        PyMemoryError::new_err(format!(
            "{what}: {n} values do not fit in memory (fewer periods or drives would)"
        ))
    })?;
    v.resize(n, T::default());
    Ok(v)
}

/// Output arrays of B drives x K periods, drive-major, allocated once per call.
pub(crate) struct Outputs {
    k: usize,
    f: [Vec<f64>; 15],
    state: Vec<u8>,
    edges: Vec<u8>,
    evaluations: Vec<u32>,
    limited: Vec<bool>,
    fault: Vec<bool>,
}

const FLOAT_NAMES: [&str; 15] = [
    "i_d", "i_q", "w_m", "theta_e", "i_a", "i_b", "i_c", "T_e", "i_d_ref", "i_q_ref", "u_alpha",
    "u_beta", "d_a", "d_b", "d_c",
];

impl Outputs {
    pub(crate) fn new(b: usize, k: usize) -> PyResult<Self> {
        let what = "the logged arrays";
        let n = b.checked_mul(k).ok_or_else(|| {
            PyMemoryError::new_err(format!("{what}: {b} drives x {k} periods do not fit"))
        })?;
        let mut f: [Vec<f64>; 15] = Default::default();
        for v in &mut f {
            *v = zeroed(n, what)?;
        }
        Ok(Self {
            k,
            f,
            state: zeroed(n, what)?,
            edges: zeroed(n, what)?,
            evaluations: zeroed(n, what)?,
            limited: zeroed(n, what)?,
            fault: zeroed(n, what)?,
        })
    }

    /// One trace per drive, borrowing consecutive rows of every array (`k >= 1`).
    pub(crate) fn traces(&mut self) -> Vec<sim::Trace<'_>> {
        let k = self.k;
        let b = self.state.len() / k;
        let [i_d, i_q, w_m, th, i_a, i_b, i_c, t_e, idr, iqr, u_al, u_be, d_a, d_b, d_c] =
            &mut self.f;
        let (mut i_d, mut i_q, mut w_m, mut th) = (
            i_d.chunks_mut(k),
            i_q.chunks_mut(k),
            w_m.chunks_mut(k),
            th.chunks_mut(k),
        );
        let (mut i_a, mut i_b, mut i_c) = (i_a.chunks_mut(k), i_b.chunks_mut(k), i_c.chunks_mut(k));
        let (mut t_e, mut idr, mut iqr) = (t_e.chunks_mut(k), idr.chunks_mut(k), iqr.chunks_mut(k));
        let (mut u_al, mut u_be) = (u_al.chunks_mut(k), u_be.chunks_mut(k));
        let (mut d_a, mut d_b, mut d_c) = (d_a.chunks_mut(k), d_b.chunks_mut(k), d_c.chunks_mut(k));
        let mut edges = self.edges.chunks_mut(k);
        let mut state = self.state.chunks_mut(k);
        let mut evals = self.evaluations.chunks_mut(k);
        let mut limited = self.limited.chunks_mut(k);
        let mut fault = self.fault.chunks_mut(k);
        // Every array holds b rows, so `next` never runs dry (an empty row would be caught
        // by the simulation's length check, not read out of bounds).
        (0..b)
            .map(|_| sim::Trace {
                i_d: i_d.next().unwrap_or_default(),
                i_q: i_q.next().unwrap_or_default(),
                w_m: w_m.next().unwrap_or_default(),
                theta_e: th.next().unwrap_or_default(),
                i_a: i_a.next().unwrap_or_default(),
                i_b: i_b.next().unwrap_or_default(),
                i_c: i_c.next().unwrap_or_default(),
                t_e: t_e.next().unwrap_or_default(),
                i_d_ref: idr.next().unwrap_or_default(),
                i_q_ref: iqr.next().unwrap_or_default(),
                state: state.next().unwrap_or_default(),
                u_alpha: u_al.next().unwrap_or_default(),
                u_beta: u_be.next().unwrap_or_default(),
                d_a: d_a.next().unwrap_or_default(),
                d_b: d_b.next().unwrap_or_default(),
                d_c: d_c.next().unwrap_or_default(),
                edges: edges.next().unwrap_or_default(),
                evaluations: evals.next().unwrap_or_default(),
                limited: limited.next().unwrap_or_default(),
                fault: fault.next().unwrap_or_default(),
            })
            .collect()
    }

    /// The arrays as a dict, shape (K,) for one drive or (B, K) for a batch.
    pub(crate) fn into_dict(
        self,
        py: Python<'_>,
        batch: Option<usize>,
    ) -> PyResult<Bound<'_, PyDict>> {
        let out = PyDict::new(py);
        let k = self.k;
        macro_rules! put {
            ($name:expr, $v:expr) => {{
                let a = PyArray1::from_vec(py, $v);
                match batch {
                    None => out.set_item($name, a)?,
                    Some(b) => out.set_item($name, a.reshape([b, k])?)?,
                }
            }};
        }
        for (name, v) in FLOAT_NAMES.into_iter().zip(self.f) {
            put!(name, v);
        }
        put!("state", self.state);
        put!("edges", self.edges);
        put!("evaluations", self.evaluations);
        put!("limited", self.limited);
        put!("fault", self.fault);
        Ok(out)
    }
}
