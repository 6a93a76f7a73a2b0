//! `simulate_closed_loop` and `simulate_closed_loop_batch`: the closed loop of
//! `pmsm-fcs-sim`, numpy arrays in and out, the GIL released while it runs.

use crate::batch::f64_array;
use crate::controller::Controller;
use crate::errors::{
    parameter, to_py, ArrayShapeError, ArrayTypeError, ParameterError, StateIndexError,
};
use crate::params::MotorParams;
use numpy::{
    PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
    PyUntypedArrayMethods,
};
use pmsm_fcs_core as core_;
use pmsm_fcs_sim as sim;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};

fn sim_err(e: sim::SimError, drive: Option<usize>) -> PyErr {
    let msg = match drive {
        Some(b) => format!("drive {b}: {e}"),
        None => e.to_string(),
    };
    match e {
        sim::SimError::Core(core_::Error::StateIndex { .. }) => StateIndexError::new_err(msg),
        sim::SimError::Core(_) | sim::SimError::NonFinite { .. } => ParameterError::new_err(msg),
        sim::SimError::Length { .. } | sim::SimError::Empty => ArrayShapeError::new_err(msg),
        sim::SimError::WorkerFailed => PyRuntimeError::new_err(msg),
    }
}

/// An integer argument in `1..=max`, `default` when absent (bool is refused).
fn positive_int(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    default: usize,
    max: usize,
) -> PyResult<usize> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(default);
    };
    let value = if obj.is_instance_of::<PyBool>() {
        None
    } else {
        obj.extract::<i64>().ok()
    };
    match value {
        Some(v) if v >= 1 && v as u64 <= max as u64 => Ok(v as usize),
        _ => Err(parameter(
            name,
            obj.repr().map_or("?".into(), |r| r.to_string()),
            &format!("an integer from 1 to {max}"),
        )),
    }
}

/// The speed loop from a `SpeedPi`, an `Eso` or `None`, copied with its current state
/// (the Python object is not advanced by the simulation).
fn to_speed_loop(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<sim::SpeedLoop> {
    let f = |attr: &str| -> PyResult<f64> { obj.getattr(attr)?.extract() };
    if obj.is_none() {
        Ok(sim::SpeedLoop::Profile)
    } else if obj.is_instance_of::<crate::speed::SpeedPi>() {
        let mut pi =
            core_::SpeedPi::new(f("kp")?, f("ki")?, f("ts")?, f("i_max")?).map_err(to_py)?;
        pi.set_integral(f("integral")?).map_err(to_py)?;
        Ok(sim::SpeedLoop::Pi(pi))
    } else if obj.is_instance_of::<crate::speed::Eso>() {
        let mut eso = core_::Eso::new(f("k")?, f("kp")?, f("b1")?, f("b2")?, f("ts")?, f("i_max")?)
            .map_err(to_py)?;
        eso.reset(f("z1")?, f("z2")?).map_err(to_py)?;
        Ok(sim::SpeedLoop::Eso(eso))
    } else {
        Err(ArrayTypeError::new_err(format!(
            "{name} = {} is not allowed: expected a SpeedPi, an Eso or None",
            obj.repr().map_or("?".into(), |r| r.to_string())
        )))
    }
}

/// Upper bound of `substeps`: more than enough for any accuracy, and a typo of a huge
/// number fails at once instead of running for hours.
const MAX_SUBSTEPS: usize = 1000;

fn plant(
    motor: core_::MotorParams,
    ts: f64,
    substeps: usize,
    held_speed: bool,
    w_m0: f64,
) -> Result<sim::Plant, sim::SimError> {
    Ok(if held_speed {
        sim::Plant::held_speed(motor, ts, w_m0)?
    } else {
        sim::Plant::free(motor, ts, substeps as u32)?
    })
}

/// A C-contiguous float64 array of `ndim` dimensions, as its flat data and shape.
macro_rules! f64_nd {
    ($obj:expr, $name:expr, $ty:ty, $ndim:expr) => {{
        let a = $obj.extract::<$ty>().map_err(|_| {
            ArrayTypeError::new_err(format!(
                "{} must be a {}-D numpy array of float64",
                $name, $ndim
            ))
        })?;
        if !a.is_c_contiguous() {
            return Err(ArrayShapeError::new_err(format!(
                "{} must be C-contiguous (use numpy.ascontiguousarray)",
                $name
            )));
        }
        a
    }};
}

fn check_shape(name: &str, shape: &[usize], expected: &[usize]) -> PyResult<()> {
    if shape == expected {
        Ok(())
    } else {
        Err(ArrayShapeError::new_err(format!(
            "{name} has shape {shape:?}, not allowed: expected {expected:?}"
        )))
    }
}

/// Output arrays of B drives x K periods, drive-major, allocated once per call.
struct Outputs {
    k: usize,
    f: [Vec<f64>; 10],
    state: Vec<u8>,
    evaluations: Vec<u32>,
    limited: Vec<bool>,
    fault: Vec<bool>,
}

const FLOAT_NAMES: [&str; 10] = [
    "i_d", "i_q", "w_m", "theta_e", "i_a", "i_b", "i_c", "T_e", "i_d_ref", "i_q_ref",
];

impl Outputs {
    fn new(b: usize, k: usize) -> Self {
        let n = b * k;
        Self {
            k,
            f: std::array::from_fn(|_| vec![0.0; n]),
            state: vec![0; n],
            evaluations: vec![0; n],
            limited: vec![false; n],
            fault: vec![false; n],
        }
    }

    /// One trace per drive, borrowing consecutive rows of every array (`k >= 1`).
    fn traces(&mut self) -> Vec<sim::Trace<'_>> {
        let k = self.k;
        let b = self.state.len() / k;
        let [i_d, i_q, w_m, th, i_a, i_b, i_c, t_e, idr, iqr] = &mut self.f;
        let (mut i_d, mut i_q, mut w_m, mut th) = (
            i_d.chunks_mut(k),
            i_q.chunks_mut(k),
            w_m.chunks_mut(k),
            th.chunks_mut(k),
        );
        let (mut i_a, mut i_b, mut i_c) = (i_a.chunks_mut(k), i_b.chunks_mut(k), i_c.chunks_mut(k));
        let (mut t_e, mut idr, mut iqr) = (t_e.chunks_mut(k), idr.chunks_mut(k), iqr.chunks_mut(k));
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
                evaluations: evals.next().unwrap_or_default(),
                limited: limited.next().unwrap_or_default(),
                fault: fault.next().unwrap_or_default(),
            })
            .collect()
    }

    /// The arrays as a dict, shape (K,) for one drive or (B, K) for a batch.
    fn into_dict(self, py: Python<'_>, batch: Option<usize>) -> PyResult<Bound<'_, PyDict>> {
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
        put!("evaluations", self.evaluations);
        put!("limited", self.limited);
        put!("fault", self.fault);
        Ok(out)
    }
}

fn controller_ts(ctrl: &core_::Controller, ts: Option<f64>) -> f64 {
    ts.unwrap_or(ctrl.config().ts)
}

/// Simulates one drive in closed loop for K periods (the loop of
/// ``pmsm_fcs.simulation``: measure, speed loop every ``speed_divider`` periods, decide
/// with the state the inverter holds, log, integrate with it held; ``u(0) = V0``).
///
/// Parameters
/// ----------
/// controller : Controller
///     The current controller (its own model of the motor).
/// motor : MotorParams
///     The simulated plant.
/// speed_loop : SpeedPi, Eso or None
///     Copied with its state (the object itself is not advanced); ``None`` takes ``iq*``
///     from ``i_q_ref``. An ``Eso`` is reset to ``z1 =`` the measured speed at k = 0.
/// w_ref, t_load, i_q_ref : ndarray of float64, shape (K,)
///     Per period: speed reference [rad/s, mechanical], load torque [N m], and the ``iq*``
///     profile [A] (used only without a speed loop).
/// ts : float, optional
///     Plant period [s]; default the controller's.
/// speed_divider, substeps : int
///     Control periods per speed-loop period; RK4 steps per period (free speed).
/// held_speed : bool
///     Impose the speed ``x0[2]`` (exact current stepping; the load is ignored).
/// x0 : (float, float, float, float)
///     Initial ``(i_d, i_q, w_m, theta_e)``.
/// noise : ndarray of float64, shape (K, 5), optional
///     Measurement noise per period (phase a, b, c current, speed, angle), already scaled;
///     with it the currents are measured through the phase sensors (with
///     ``current_offset``), without it the measurement is the plant state.
/// current_offset : (float, float, float)
///     Phase-a, b, c current-sensor offsets [A] (used with ``noise``).
///
/// Returns
/// -------
/// dict of ndarray, shape (K,)
///     ``i_d, i_q, w_m, theta_e, i_a, i_b, i_c, T_e, i_d_ref, i_q_ref`` (float64),
///     ``state`` (uint8),
///     ``evaluations`` (uint32), ``limited``, ``fault`` (bool), as in
///     ``pmsm_fcs.simulation.Results``.
#[pyfunction]
#[pyo3(signature = (controller, motor, speed_loop, w_ref, t_load, i_q_ref, *, ts=None,
    speed_divider=None, substeps=None, held_speed=false, x0=(0.0, 0.0, 0.0, 0.0), noise=None,
    current_offset=(0.0, 0.0, 0.0)))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_closed_loop<'py>(
    py: Python<'py>,
    controller: PyRef<'py, Controller>,
    motor: &Bound<'py, PyAny>,
    speed_loop: &Bound<'py, PyAny>,
    w_ref: &Bound<'py, PyAny>,
    t_load: &Bound<'py, PyAny>,
    i_q_ref: &Bound<'py, PyAny>,
    ts: Option<f64>,
    speed_divider: Option<&Bound<'py, PyAny>>,
    substeps: Option<&Bound<'py, PyAny>>,
    held_speed: bool,
    x0: (f64, f64, f64, f64),
    noise: Option<&Bound<'py, PyAny>>,
    current_offset: (f64, f64, f64),
) -> PyResult<Bound<'py, PyDict>> {
    let ctrl = *controller.core();
    let divider = positive_int(speed_divider, "speed_divider", 10, usize::MAX >> 1)?;
    let substeps = positive_int(substeps, "substeps", 4, MAX_SUBSTEPS)?;
    let x0 = sim::PlantState {
        i_d: x0.0,
        i_q: x0.1,
        w_m: x0.2,
        theta_e: x0.3,
    };
    let drive = sim::Drive {
        plant: plant(
            MotorParams::from_any(motor)?,
            controller_ts(&ctrl, ts),
            substeps,
            held_speed,
            x0.w_m,
        )
        .map_err(|e| sim_err(e, None))?,
        speed_loop: to_speed_loop(speed_loop, "speed_loop")?,
        x0,
    };
    let arrays = [(w_ref, "w_ref"), (t_load, "t_load"), (i_q_ref, "i_q_ref")]
        .map(|(a, name)| f64_array(a, name));
    let [w_ref, t_load, i_q_ref]: [PyReadonlyArray1<'py, f64>; 3] = {
        let [a, b, c] = arrays;
        [a?, b?, c?]
    };
    let k = w_ref.len();
    if k == 0 {
        return Err(ArrayShapeError::new_err(
            "w_ref has length 0, not allowed: expected at least one period",
        ));
    }
    let noise = match noise {
        None => None,
        Some(n) if n.is_none() => None,
        Some(n) => {
            let a = f64_nd!(n, "noise", PyReadonlyArray2<'py, f64>, 2);
            check_shape("noise", a.shape(), &[k, sim::NOISE_COLUMNS])?;
            Some(a)
        }
    };
    let offset = [current_offset.0, current_offset.1, current_offset.2];
    let inputs = sim::Inputs {
        w_ref: w_ref.as_slice()?,
        t_load: t_load.as_slice()?,
        i_q_ref: i_q_ref.as_slice()?,
        sensors: match &noise {
            None => None,
            Some(a) => Some(sim::Sensors {
                noise: a.as_slice()?,
                current_offset: offset,
            }),
        },
    };
    let mut out = Outputs::new(1, k);
    py.detach(|| match out.traces().first_mut() {
        Some(trace) => sim::simulate(&ctrl, divider, drive, &inputs, trace).map(|_| ()),
        None => Err(sim::SimError::Empty),
    })
    .map_err(|e| sim_err(e, None))?;
    out.into_dict(py, None)
}

/// Simulates B drives in closed loop for K periods each, in parallel over drives with
/// the GIL released. Drive b equals ``simulate_closed_loop`` with row b of every argument
/// bit for bit, whatever ``threads``.
///
/// Parameters
/// ----------
/// controller : Controller
///     One current controller shared by every drive.
/// motors : sequence of B MotorParams
///     The simulated plants.
/// speed_loops : sequence of B (SpeedPi, Eso or None)
/// w_ref, t_load, i_q_ref : ndarray of float64, shape (B, K)
/// ts, speed_divider, substeps, held_speed
///     As in ``simulate_closed_loop``, shared by the batch.
/// x0 : ndarray of float64, shape (B, 4), optional
///     Initial ``(i_d, i_q, w_m, theta_e)`` per drive; default zeros.
/// noise : ndarray of float64, shape (B, K, 5), optional
/// noisy : ndarray of bool, shape (B,), optional
///     Which drives are measured through ``noise`` (default: all, when ``noise`` is given).
/// current_offset : ndarray of float64, shape (B, 3), optional
/// threads : int, optional
///     Worker threads; default the number of CPUs.
///
/// Returns
/// -------
/// dict of ndarray, shape (B, K)
///     The arrays of ``simulate_closed_loop``, one row per drive.
#[pyfunction]
#[pyo3(signature = (controller, motors, speed_loops, w_ref, t_load, i_q_ref, *, ts=None,
    speed_divider=None, substeps=None, held_speed=false, x0=None, noise=None, noisy=None,
    current_offset=None, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_closed_loop_batch<'py>(
    py: Python<'py>,
    controller: PyRef<'py, Controller>,
    motors: &Bound<'py, PyAny>,
    speed_loops: &Bound<'py, PyAny>,
    w_ref: &Bound<'py, PyAny>,
    t_load: &Bound<'py, PyAny>,
    i_q_ref: &Bound<'py, PyAny>,
    ts: Option<f64>,
    speed_divider: Option<&Bound<'py, PyAny>>,
    substeps: Option<&Bound<'py, PyAny>>,
    held_speed: bool,
    x0: Option<&Bound<'py, PyAny>>,
    noise: Option<&Bound<'py, PyAny>>,
    noisy: Option<&Bound<'py, PyAny>>,
    current_offset: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let ctrl = *controller.core();
    let divider = positive_int(speed_divider, "speed_divider", 10, usize::MAX >> 1)?;
    let substeps = positive_int(substeps, "substeps", 4, MAX_SUBSTEPS)?;
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = positive_int(threads, "threads", cpus, 1024)?;
    let w_ref = f64_nd!(w_ref, "w_ref", PyReadonlyArray2<'py, f64>, 2);
    let (b, k) = (w_ref.shape()[0], w_ref.shape()[1]);
    if b == 0 || k == 0 {
        return Err(ArrayShapeError::new_err(format!(
            "w_ref has shape {:?}, not allowed: expected at least one drive and one period",
            w_ref.shape()
        )));
    }
    let t_load = f64_nd!(t_load, "t_load", PyReadonlyArray2<'py, f64>, 2);
    check_shape("t_load", t_load.shape(), &[b, k])?;
    let i_q_ref = f64_nd!(i_q_ref, "i_q_ref", PyReadonlyArray2<'py, f64>, 2);
    check_shape("i_q_ref", i_q_ref.shape(), &[b, k])?;
    let motors = sequence(motors, "motors", b)?
        .iter()
        .map(MotorParams::from_any)
        .collect::<PyResult<Vec<_>>>()?;
    let loops = sequence(speed_loops, "speed_loops", b)?
        .iter()
        .map(|s| to_speed_loop(s, "speed_loops[i]"))
        .collect::<PyResult<Vec<_>>>()?;
    let x0 = match x0 {
        Some(x) if !x.is_none() => {
            let a = f64_nd!(x, "x0", PyReadonlyArray2<'py, f64>, 2);
            check_shape("x0", a.shape(), &[b, 4])?;
            a.as_slice()?.to_vec()
        }
        _ => vec![0.0; 4 * b],
    };
    let offsets = match current_offset {
        Some(x) if !x.is_none() => {
            let a = f64_nd!(x, "current_offset", PyReadonlyArray2<'py, f64>, 2);
            check_shape("current_offset", a.shape(), &[b, 3])?;
            a.as_slice()?.to_vec()
        }
        _ => vec![0.0; 3 * b],
    };
    let noise = match noise {
        Some(n) if !n.is_none() => {
            let a = f64_nd!(n, "noise", PyReadonlyArray3<'py, f64>, 3);
            check_shape("noise", a.shape(), &[b, k, sim::NOISE_COLUMNS])?;
            Some(a)
        }
        _ => None,
    };
    let noisy: Vec<bool> = match noisy {
        Some(m) if !m.is_none() => {
            let a = m
                .extract::<PyReadonlyArray1<'py, bool>>()
                .map_err(|_| ArrayTypeError::new_err("noisy must be a 1-D numpy array of bool"))?;
            check_shape("noisy", a.shape(), &[b])?;
            a.as_array().to_vec()
        }
        _ => vec![noise.is_some(); b],
    };
    if noise.is_none() && noisy.iter().any(|&n| n) {
        return Err(parameter(
            "noisy",
            "a mask with True entries",
            "all False (or None) when noise is None",
        ));
    }
    let ts = controller_ts(&ctrl, ts);
    let mut drives = Vec::with_capacity(b);
    for (i, (m, l)) in motors.into_iter().zip(loops).enumerate() {
        let x = &x0[4 * i..4 * i + 4];
        let x0 = sim::PlantState {
            i_d: x[0],
            i_q: x[1],
            w_m: x[2],
            theta_e: x[3],
        };
        drives.push(sim::Drive {
            plant: plant(m, ts, substeps, held_speed, x0.w_m).map_err(|e| sim_err(e, Some(i)))?,
            speed_loop: l,
            x0,
        });
    }
    let (w, t, q) = (w_ref.as_slice()?, t_load.as_slice()?, i_q_ref.as_slice()?);
    let z = match &noise {
        Some(a) => Some(a.as_slice()?),
        None => None,
    };
    let inputs: Vec<sim::Inputs<'_>> = (0..b)
        .map(|i| sim::Inputs {
            w_ref: &w[i * k..(i + 1) * k],
            t_load: &t[i * k..(i + 1) * k],
            i_q_ref: &q[i * k..(i + 1) * k],
            sensors: match (z, noisy[i]) {
                (Some(z), true) => Some(sim::Sensors {
                    noise: &z[i * k * 5..(i + 1) * k * 5],
                    current_offset: [offsets[3 * i], offsets[3 * i + 1], offsets[3 * i + 2]],
                }),
                _ => None,
            },
        })
        .collect();
    let mut out = Outputs::new(b, k);
    py.detach(|| {
        let traces = out.traces();
        sim::simulate_batch(&ctrl, divider, &drives, &inputs, traces, threads).map(|_| ())
    })
    .map_err(|(i, e)| sim_err(e, Some(i)))?;
    out.into_dict(py, Some(b))
}

/// The items of a Python sequence of exactly `n` elements.
fn sequence<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    n: usize,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let items: Vec<Bound<'py, PyAny>> = obj
        .try_iter()
        .map_err(|_| ArrayTypeError::new_err(format!("{name} must be a sequence of {n} items")))?
        .collect::<PyResult<_>>()?;
    if items.len() != n {
        return Err(ArrayShapeError::new_err(format!(
            "{name} has {} items, not allowed: expected {n} (one per drive, as w_ref has rows)",
            items.len()
        )));
    }
    Ok(items)
}
