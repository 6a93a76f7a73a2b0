//! `CurrentEnvs`: N current-control environments on the held-speed plant of `pmsm-fcs-sim`
//! (spec §7), stepped together in one call, for `pmsm_fcs.envs` (the gymnasium `Env` and
//! the native `VectorEnv`; their semantics are documented there and in the spec's
//! "Reinforcement-learning environments" section).
//!
//! Per step of drive b, with `u(k)` the state its inverter holds during `[k, k+1)`:
//! integrate the period with `u(k)` (exact held-speed stepping), then the action becomes
//! `u(k+1)` (one period of computation delay, as the controller's delay compensation
//! assumes); the reward is minus the stage cost (spec §4) of the current at `k+1` with the
//! transitions from `u(k)` to the action; the episode terminates when `|i_d|` or `|i_q|`
//! passes `current_limit` and is truncated after `max_steps` steps. A finished drive is
//! reset by the next step (gymnasium's "next step" autoreset), which ignores its action.
//!
//! With duty actions (`action="duty"`) `u(k)` is three leg duty cycles in `[0, 1]`: the
//! period runs the centre-aligned gates of `pmsm_fcs_sim::centred` through the edges plant
//! (`Plant::step_gates`, the pieces between the leg edges integrated exactly), and the
//! switching term counts the leg edges the plant reports for that period, halved (a PWM
//! pulse has two edges per leg): `lambda_sw * edges / 2`.
//!
//! The random draws (references when not given, the start with `random_start`) come from
//! one SplitMix64 generator per drive, seeded from the Python side's seeded generator.

use crate::errors::{parameter, ArrayShapeError};
use crate::plant::plant_motor;
use numpy::{IntoPyArray, PyArray1, PyArrayMethods};
use pmsm_fcs_core as core_;
use pmsm_fcs_sim as sim;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// Drives from which a step releases the GIL: below it the release costs more than the
/// work it frees (about 20 ns a drive).
const DETACH_FROM: usize = 256;

/// SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators",
/// OOPSLA 2014): a 64-bit state, one multiply-xorshift chain per draw, every seed usable.
#[derive(Clone, Copy, Debug, Default)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`: the top 53 bits as a fraction of 2^53.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0);
        lo + (hi - lo) * u
    }
}

/// One drive between two steps.
#[derive(Clone, Copy, Debug, Default)]
struct Drive {
    x: sim::PlantState,
    /// `u(k)`: the state held during the coming period (with duty actions: the legs'
    /// gate levels at its start).
    applied: u8,
    /// `u(k)` as leg duty cycles (a state's legs are duties of 0 and 1).
    duty: [f64; 3],
    /// The legs' gate levels at the end of the last period (duty actions).
    legs: sim::Legs,
    /// `(id*, iq*)` of the episode [A].
    reference: [f64; 2],
    steps: u64,
    /// The episode ended at the last step: the next step resets the drive.
    done: bool,
    rng: SplitMix64,
}

/// What every drive shares.
#[derive(Clone, Copy, Debug)]
struct Setup {
    plant: sim::Plant,
    /// `Some(v)`: the reference [A]; `None`: drawn per episode in `[-ref_limit, ref_limit]`.
    reference: [Option<f64>; 2],
    ref_limit: f64,
    random_start: bool,
    max_steps: u64,
    l2: bool,
    lambda_sw: f64,
    current_limit: f64,
    /// Duty actions (through the edges plant) instead of switching states.
    duty: bool,
}

/// One drive's action: a switching state (0..=7) or three leg duty cycles in `[0, 1]`.
#[derive(Clone, Copy, Debug)]
enum Action {
    State(u8),
    Duty([f64; 3]),
}

/// The leg levels of a state as duty cycles of 0 and 1.
fn state_duty(state: u8) -> [f64; 3] {
    sim::Gates::state(state)
        .start
        .map(|g| f64::from(u8::from(g)))
}

impl Setup {
    /// A new episode: zero currents, `theta_e = 0`, `u(0) = V0` (as `pmsm_fcs.run` starts),
    /// or the angle in `[0, 2 pi)` and the currents in `[-ref_limit, ref_limit]` drawn.
    fn start(&self, d: &mut Drive) {
        let w_m = self.plant.held_w_m().unwrap_or(0.0);
        let l = self.ref_limit;
        for (r, given) in d.reference.iter_mut().zip(self.reference) {
            *r = given.unwrap_or_else(|| d.rng.uniform(-l, l));
        }
        d.x = sim::PlantState {
            w_m,
            ..Default::default()
        };
        if self.random_start {
            d.x.theta_e = d.rng.uniform(0.0, core::f64::consts::TAU);
            d.x.i_d = d.rng.uniform(-l, l);
            d.x.i_q = d.rng.uniform(-l, l);
        }
        d.applied = 0;
        d.duty = [0.0; 3];
        d.legs = sim::Legs::default();
        d.steps = 0;
        d.done = false;
    }

    /// One period of drive `d` with `action` chosen for the next: `(reward, terminated,
    /// truncated)`; a drive that ended at the last step is reset instead, `(0, false, false)`.
    fn step(&self, d: &mut Drive, action: Action) -> (f64, bool, bool) {
        if d.done {
            self.start(d);
            return (0.0, false, false);
        }
        let switched = match action {
            Action::State(a) => {
                self.plant.step(&mut d.x, d.applied, 0.0);
                let n = core_::switching::transitions(d.applied as usize, a as usize);
                (d.applied, d.duty) = (a, state_duty(a));
                f64::from(n)
            }
            Action::Duty(a) => {
                let ts = self.plant.ts();
                let gates = sim::centred(d.duty, ts);
                let period = self
                    .plant
                    .step_gates(&mut d.x, &mut d.legs, &gates, 0.0, &mut []);
                (d.applied, d.duty) = (sim::centred(a, ts).start_state(), a);
                0.5 * f64::from(period.edges)
            }
        };
        d.steps += 1;
        let (e_d, e_q) = (d.reference[0] - d.x.i_d, d.reference[1] - d.x.i_q);
        let error = if self.l2 {
            core_::cost::error::<true>(e_d, e_q)
        } else {
            core_::cost::error::<false>(e_d, e_q)
        };
        let reward = -(error + self.lambda_sw * switched);
        // Written so that a NaN current also ends the episode.
        let inside = d.x.i_d.abs() <= self.current_limit && d.x.i_q.abs() <= self.current_limit;
        let terminated = !inside;
        let truncated = !terminated && d.steps >= self.max_steps;
        d.done = terminated || truncated;
        (reward, terminated, truncated)
    }
}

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
#[pyclass(module = "pmsm_fcs._core", name = "CurrentEnvs")]
pub struct CurrentEnvs {
    setup: Setup,
    drives: Vec<Drive>,
}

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
        let n = self.drives.len();
        let w_e = self.setup.plant.motor().p as f64 * self.setup.plant.held_w_m().unwrap_or(0.0);
        let mut i_dq = Vec::with_capacity(2 * n);
        let mut r_dq = Vec::with_capacity(2 * n);
        let mut theta = Vec::with_capacity(n);
        let mut applied = Vec::with_capacity(n);
        let mut duty = Vec::with_capacity(3 * n);
        for d in &self.drives {
            duty.extend_from_slice(&d.duty);
            i_dq.extend_from_slice(&[d.x.i_d, d.x.i_q]);
            r_dq.extend_from_slice(&d.reference);
            theta.push(d.x.theta_e);
            applied.push(i64::from(d.applied));
        }
        Ok(vec![
            i_dq.into_pyarray(py).reshape([n, 2])?.into_any(),
            theta.into_pyarray(py).reshape([n, 1])?.into_any(),
            PyArray1::from_vec(py, vec![w_e; n])
                .reshape([n, 1])?
                .into_any(),
            r_dq.into_pyarray(py).reshape([n, 2])?.into_any(),
            applied.into_pyarray(py).into_any(),
            duty.into_pyarray(py).reshape([n, 3])?.into_any(),
        ])
    }
}

#[pymethods]
impl CurrentEnvs {
    #[new]
    #[pyo3(signature = (motor, ts, w_m, i_d_ref, i_q_ref, ref_limit, random_start, max_steps,
                        cost, lambda_sw, current_limit, num_envs, action="switching"))]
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
    ) -> PyResult<Self> {
        let plant = sim::Plant::held_speed(motor, ts, w_m).map_err(crate::errors::to_py)?;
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
        let setup = Setup {
            plant,
            reference: [i_d_ref, i_q_ref],
            ref_limit: finite("ref_limit", ref_limit, true)?,
            random_start,
            max_steps,
            l2,
            lambda_sw,
            current_limit: finite("current_limit", current_limit, true)?,
            duty,
        };
        let mut drives = Vec::new();
        drives.try_reserve_exact(num_envs).map_err(|_| {
            parameter(
                "num_envs",
                num_envs,
                "a number of drives that fits in memory",
            )
        })?;
        drives.resize(num_envs, Drive::default());
        for d in &mut drives {
            setup.start(d);
        }
        Ok(Self { setup, drives })
    }

    /// The number of drives.
    #[getter]
    fn num_envs(&self) -> usize {
        self.drives.len()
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
        let n = self.drives.len();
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
        for (b, d) in self.drives.iter_mut().enumerate() {
            if let Some(s) = &seeds {
                d.rng = SplitMix64(s[b]);
            }
            if mask.as_ref().is_none_or(|m| m[b]) {
                self.setup.start(d);
            }
        }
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
        let n = self.drives.len();
        let actions = if self.setup.duty {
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
        let mut reward = vec![0.0; n];
        let mut terminated = vec![false; n];
        let mut truncated = vec![false; n];
        let setup = self.setup;
        let drives = &mut self.drives;
        let mut work = || {
            for (b, d) in drives.iter_mut().enumerate() {
                (reward[b], terminated[b], truncated[b]) = setup.step(d, actions[b]);
            }
        };
        if n >= DETACH_FROM {
            py.detach(work);
        } else {
            work();
        }
        let mut out = self.observe(py)?;
        out.push(reward.into_pyarray(py).into_any());
        out.push(terminated.into_pyarray(py).into_any());
        out.push(truncated.into_pyarray(py).into_any());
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
