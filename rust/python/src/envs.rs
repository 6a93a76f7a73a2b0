//! `CurrentEnvs`: the PyO3 face of `pmsm_fcs_sim::envs::CurrentEnvs`, N current-control
//! environments on the held-speed plant (spec §7) stepped together in one call, for
//! `pmsm_fcs.envs` (the gymnasium `Env` and the native `VectorEnv`; their semantics are in
//! the spec's "Reinforcement-learning environments" section and the sim module's docs).
//! This file checks the arguments, converts the arrays and releases the GIL; the stepping
//! is the sim crate's.

use crate::errors::{parameter, ArrayShapeError};
use crate::plant::plant_motor;
use numpy::{IntoPyArray, PyArrayMethods};
use pmsm_fcs_core as core_;
use pmsm_fcs_sim as sim;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use sim::envs::{Action, EnvOptions, Task};

/// Drives from which a step releases the GIL: below it the release costs more than the
/// work it frees (about 20 ns a drive).
const DETACH_FROM: usize = 256;

/// N current-control environments at held speed (see the module docs of
/// ``pmsm_fcs.envs``, which wraps this class; its arguments are checked there too).
///
/// Parameters
/// ----------
/// motor : MotorParams
/// ts, w_m : float
///     Control period [s] and the held mechanical speed [rad/s].
/// i_d_ref, i_q_ref : float or None
///     The references [A]; None draws one per episode in ``[-ref_limit, ref_limit]``.
/// ref_limit : float
///     Bound of the drawn references and of the random start's currents [A].
/// random_start : bool
/// max_steps : int
/// cost : str
///     ``"l1"`` or ``"l2"``, the stage cost's error measure (spec §4).
/// lambda_sw : float
/// current_limit : float
///     An episode terminates when ``|i_d|`` or ``|i_q|`` passes it [A].
/// num_envs : int
/// action : str
///     ``"switching"`` (states 0..7) or ``"duty"`` (three leg duty cycles in [0, 1]).
/// task : str
///     ``"current"`` (the held-speed plant, ``w_m`` its speed) or ``"speed"`` (the free
///     plant from standstill, tracking ``w_ref``, None: drawn per episode in
///     ``[-w_ref_limit, w_ref_limit]``, against ``t_load`` [N m]; ``w_m`` unused).
#[pyclass(module = "pmsm_fcs._core", name = "CurrentEnvs")]
pub struct CurrentEnvs(sim::envs::CurrentEnvs);

fn finite(name: &str, v: f64, positive: bool) -> PyResult<f64> {
    if v.is_finite() && (!positive || v > 0.0) {
        Ok(v)
    } else if positive {
        Err(parameter(name, v, "a finite number > 0"))
    } else {
        Err(parameter(name, v, "a finite number"))
    }
}

impl CurrentEnvs {
    /// The observation arrays: `i_dq (N, 2)`, `theta_e (N, 1)`, `w_e (N, 1)`,
    /// `ref_dq (N, 2)`, `applied (N,)` (int64, the dtype of gymnasium's `Discrete`),
    /// `applied_duty (N, 3)`.
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        let n = self.0.len();
        let o = self.0.observe();
        let mut out = vec![
            o.i_dq.into_pyarray(py).reshape([n, 2])?.into_any(),
            o.theta_e.into_pyarray(py).reshape([n, 1])?.into_any(),
            o.w_e.into_pyarray(py).reshape([n, 1])?.into_any(),
            o.ref_dq.into_pyarray(py).reshape([n, 2])?.into_any(),
            o.applied.into_pyarray(py).into_any(),
            o.applied_duty.into_pyarray(py).reshape([n, 3])?.into_any(),
        ];
        // The speed task's fields follow: `w_m (N, 1)`, `w_ref (N, 1)`.
        if matches!(self.0.options().task, Task::Speed { .. }) {
            out.push(o.w_m.into_pyarray(py).reshape([n, 1])?.into_any());
            out.push(o.w_ref.into_pyarray(py).reshape([n, 1])?.into_any());
        }
        Ok(out)
    }
}

#[pymethods]
impl CurrentEnvs {
    #[new]
    #[pyo3(signature = (motor, ts, w_m, i_d_ref, i_q_ref, ref_limit, random_start, max_steps,
                        cost, lambda_sw, current_limit, num_envs, action="switching",
                        task="current", w_ref=None, w_ref_limit=1.0, t_load=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        #[pyo3(from_py_with = plant_motor)] motor: core_::MotorParams,
        ts: f64,
        w_m: f64,
        i_d_ref: Option<f64>,
        i_q_ref: Option<f64>,
        ref_limit: f64,
        random_start: bool,
        max_steps: u64,
        cost: &str,
        lambda_sw: f64,
        current_limit: f64,
        num_envs: usize,
        action: &str,
        task: &str,
        w_ref: Option<f64>,
        w_ref_limit: f64,
        t_load: f64,
    ) -> PyResult<Self> {
        let (plant, task) = match task {
            "current" => (sim::Plant::held_speed(motor, ts, w_m), Task::Current),
            "speed" => {
                if let Some(w) = w_ref {
                    finite("w_ref", w, false)?;
                }
                let task = Task::Speed {
                    w_ref,
                    w_ref_limit: finite("w_ref_limit", w_ref_limit, true)?,
                    t_load: finite("t_load", t_load, false)?,
                };
                (sim::Plant::free(motor, ts, sim::DEFAULT_SUBSTEPS), task)
            }
            _ => {
                return Err(parameter(
                    "task",
                    format!("{task:?}"),
                    "\"current\" or \"speed\"",
                ))
            }
        };
        let plant = plant.map_err(crate::errors::to_py)?;
        for (name, v) in [("i_d_ref", i_d_ref), ("i_q_ref", i_q_ref)] {
            if let Some(v) = v {
                finite(name, v, false)?;
            }
        }
        let l2 = match cost {
            "l1" => false,
            "l2" => true,
            _ => return Err(parameter("cost", format!("{cost:?}"), "\"l1\" or \"l2\"")),
        };
        if !(lambda_sw.is_finite() && lambda_sw >= 0.0) {
            return Err(parameter("lambda_sw", lambda_sw, "a finite number >= 0"));
        }
        let duty = match action {
            "switching" => false,
            "duty" => true,
            _ => {
                return Err(parameter(
                    "action",
                    format!("{action:?}"),
                    "\"switching\" or \"duty\"",
                ))
            }
        };
        if max_steps == 0 {
            return Err(parameter("max_steps", 0, "an integer >= 1"));
        }
        if num_envs == 0 {
            return Err(parameter("num_envs", 0, "an integer >= 1"));
        }
        let options = EnvOptions {
            reference: [i_d_ref, i_q_ref],
            ref_limit: finite("ref_limit", ref_limit, true)?,
            random_start,
            max_steps,
            l2,
            lambda_sw,
            current_limit: finite("current_limit", current_limit, true)?,
            duty,
            task,
        };
        let envs = sim::envs::CurrentEnvs::new(plant, options, num_envs).map_err(|_| {
            parameter(
                "num_envs",
                num_envs,
                "a number of drives that fits in memory",
            )
        })?;
        Ok(Self(envs))
    }

    /// The number of drives.
    #[getter]
    fn num_envs(&self) -> usize {
        self.0.len()
    }

    /// Starts new episodes and returns the observation arrays (see the class).
    ///
    /// ``seeds`` (N unsigned 64-bit integers, or None) reseeds the drives' generators first;
    /// ``mask`` (N bools, or None for all) selects the drives to reset.
    #[pyo3(signature = (seeds=None, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<u64>>,
        mask: Option<Vec<bool>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.0.len();
        for (name, len) in [
            ("seeds", seeds.as_ref().map(Vec::len)),
            ("mask", mask.as_ref().map(Vec::len)),
        ] {
            if let Some(len) = len.filter(|&len| len != n) {
                return Err(ArrayShapeError::new_err(format!(
                    "{name} has length {len}, not allowed: expected {n} (one per drive)"
                )));
            }
        }
        self.0.reset(seeds.as_deref(), mask.as_deref());
        PyTuple::new(py, self.observe(py)?)
    }

    /// Steps every drive with its action (an integer array of N states in 0..7, or with
    /// ``action="duty"`` a float64 array (N, 3) of leg duty cycles in [0, 1]):
    /// ``(i_dq, theta_e, w_e, ref_dq, applied, applied_duty, reward, terminated,
    /// truncated)``.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.0.len();
        let actions = if self.0.options().duty {
            duty_actions(actions, n)?
        } else {
            let states = crate::batch::state_array(actions, "actions")?;
            if states.len() != n {
                return Err(ArrayShapeError::new_err(format!(
                    "actions has length {}, not allowed: expected {n} (one per drive)",
                    states.len()
                )));
            }
            states.into_iter().map(Action::State).collect()
        };
        let envs = &mut self.0;
        let mut step = move || envs.step(&actions);
        let outcome = if n >= DETACH_FROM {
            py.detach(step)
        } else {
            step()
        }
        .map_err(|e| crate::sim::sim_err(e, None))?;
        let mut out = self.observe(py)?;
        out.push(outcome.reward.into_pyarray(py).into_any());
        out.push(outcome.terminated.into_pyarray(py).into_any());
        out.push(outcome.truncated.into_pyarray(py).into_any());
        PyTuple::new(py, out)
    }
}

/// The duty actions of `n` drives: a float64 array (n, 3) of finite duties in `[0, 1]`.
fn duty_actions(obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<Action>> {
    let array = obj
        .extract::<numpy::PyReadonlyArray2<'_, f64>>()
        .map_err(|_| {
            crate::errors::ArrayTypeError::new_err(format!(
                "actions must be a 2-D numpy array of float64 duty cycles, got {}",
                crate::batch::describe(obj)
            ))
        })?;
    let view = array.as_array();
    if view.dim() != (n, 3) {
        return Err(ArrayShapeError::new_err(format!(
            "actions has shape {:?}, not allowed: expected ({n}, 3) (three leg duty cycles \
             per drive)",
            view.dim()
        )));
    }
    let mut out = Vec::with_capacity(n);
    for (b, row) in view.outer_iter().enumerate() {
        let duty = [row[0], row[1], row[2]];
        if !duty.iter().all(|d| (0.0..=1.0).contains(d)) {
            return Err(parameter(
                &format!("actions[{b}]"),
                format!("{duty:?}"),
                "three duty cycles in [0, 1]",
            ));
        }
        out.push(Action::Duty(duty));
    }
    Ok(out)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<CurrentEnvs>()
}
