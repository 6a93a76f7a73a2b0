//! `fine_currents`: a logged run's current between its samples (`pmsm_fcs_sim::replay`),
//! for the continuous distortion figures of `Results.metrics`.

use crate::errors::{parameter, ArrayShapeError};
use crate::sim::{sim_err, PlantSpec};
use numpy::{PyArray1, PyReadonlyArray1};
use pmsm_fcs_sim as sim;
use pyo3::prelude::*;

/// The alpha-beta current [A] of a logged run at ``points`` instants per period,
/// ``t_k + j ts / points``, replayed period by period on the run's plant from its logged
/// state at ``t_k`` with its duty cycles and load (the exact pieces at held speed).
///
/// Parameters
/// ----------
/// plant : PlantConfig
///     The run's plant (``SimConfig.drive``).
/// ts : float
///     The control period [s].
/// i_d, i_q, w_m, theta_e, t_load, d_a, d_b, d_c : ndarray of float64, shape (K,)
///     The logged periods (``Results`` arrays, a window of them).
/// points : int
///     Instants per period (>= 1).
/// before : tuple of 8 floats, optional
///     The same quantities of the period before the first, replayed first so that the
///     legs (and a dead-time edge carried over) enter the first period as in the run.
///
/// Returns
/// -------
/// ndarray of float64, shape (K * points, 2)
#[pyfunction]
#[pyo3(signature = (plant, ts, i_d, i_q, w_m, theta_e, t_load, d_a, d_b, d_c, points, before=None))]
#[allow(clippy::too_many_arguments)]
pub fn fine_currents<'py>(
    py: Python<'py>,
    plant: PlantSpec,
    ts: f64,
    i_d: PyReadonlyArray1<'py, f64>,
    i_q: PyReadonlyArray1<'py, f64>,
    w_m: PyReadonlyArray1<'py, f64>,
    theta_e: PyReadonlyArray1<'py, f64>,
    t_load: PyReadonlyArray1<'py, f64>,
    d_a: PyReadonlyArray1<'py, f64>,
    d_b: PyReadonlyArray1<'py, f64>,
    d_c: PyReadonlyArray1<'py, f64>,
    points: usize,
    before: Option<[f64; 8]>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    if !(ts.is_finite() && ts > 0.0) {
        return Err(parameter("ts", ts, "a finite number > 0"));
    }
    if points == 0 || points > 4096 {
        return Err(parameter("points", points, "an integer from 1 to 4096"));
    }
    let plant = plant
        .plant(ts)
        .map_err(|e| sim_err(sim::SimError::Core(e), None))?;
    let cols = [&i_d, &i_q, &w_m, &theta_e, &t_load, &d_a, &d_b, &d_c];
    let names = [
        "i_d", "i_q", "w_m", "theta_e", "t_load", "d_a", "d_b", "d_c",
    ];
    let k = i_d.len()?;
    let mut slices = Vec::with_capacity(8);
    for (name, c) in names.iter().zip(cols) {
        let s = c.as_slice()?;
        if s.len() != k {
            return Err(ArrayShapeError::new_err(format!(
                "{name} has length {}, not allowed: expected {k} like i_d",
                s.len()
            )));
        }
        if let Some(i) = s.iter().position(|v| !v.is_finite()) {
            return Err(parameter(&format!("{name}[{i}]"), s[i], "a finite number"));
        }
        slices.push(s);
    }
    let logged = |v: [f64; 8]| sim::Logged {
        x: sim::PlantState {
            i_d: v[0],
            i_q: v[1],
            w_m: v[2],
            theta_e: v[3],
        },
        t_load: v[4],
        duty: [v[5], v[6], v[7]],
    };
    let periods: Vec<sim::Logged> = (0..k)
        .map(|j| logged(core::array::from_fn(|c| slices[c][j])))
        .collect();
    let mut out = vec![[0.0; 2]; k * points];
    py.detach(|| sim::replay(&plant, before.map(logged), &periods, &mut out))
        .map_err(|e| sim_err(e, None))?;
    Ok(PyArray1::from_vec(py, out.into_iter().flatten().collect()))
}
