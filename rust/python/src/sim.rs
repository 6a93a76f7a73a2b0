//! `simulate_closed_loop`: the closed loop of `pmsm-fcs-sim` for B drives sharing one
//! controller, configured by the typed parts of `pmsm_fcs.simulation.SimConfig` (read by
//! attribute into the structs below), numpy arrays in and out, the GIL released while it
//! runs, in chunks of periods between which progress is reported and signals are checked.
//!
//! A new option of a part is one field in its Python dataclass and one field here.

use crate::errors::{parameter, ArrayShapeError, ArrayTypeError, ParameterError, StateIndexError};
use crate::plant::{plant_motor, repr};
use crate::sim_outputs::Outputs;
use numpy::{PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pmsm_fcs_core as core_;
use pmsm_fcs_sim as sim;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};

pub(crate) fn sim_err(e: sim::SimError, drive: Option<usize>) -> PyErr {
    let msg = match drive {
        Some(b) => format!("drive {b}: {e}"),
        None => e.to_string(),
    };
    match e {
        sim::SimError::Core(core_::Error::StateIndex { .. }) => StateIndexError::new_err(msg),
        sim::SimError::Core(_)
        | sim::SimError::NonFinite { .. }
        | sim::SimError::Diverged { .. } => ParameterError::new_err(msg),
        sim::SimError::Length { .. } | sim::SimError::Empty => ArrayShapeError::new_err(msg),
        sim::SimError::WorkerFailed => PyRuntimeError::new_err(msg),
    }
}

/// The plant and drive part (`pmsm_fcs.simulation.PlantConfig`).
#[derive(FromPyObject)]
pub struct PlantSpec {
    #[pyo3(attribute, from_py_with = plant_motor)]
    motor: core_::MotorParams,
    #[pyo3(attribute)]
    substeps: u32,
    #[pyo3(attribute)]
    held_speed: bool,
    #[pyo3(attribute)]
    w_m0: f64,
    #[pyo3(attribute)]
    i_d0: f64,
    #[pyo3(attribute)]
    i_q0: f64,
    #[pyo3(attribute)]
    theta_e0: f64,
    #[pyo3(attribute)]
    dead_time: f64,
}

/// The speed-loop part (`pmsm_fcs.simulation.SpeedLoopConfig`).
#[derive(FromPyObject)]
pub struct SpeedSpec {
    #[pyo3(attribute)]
    speed_loop: String,
    #[pyo3(attribute)]
    eso: String,
    #[pyo3(attribute)]
    eso_w0: f64,
    #[pyo3(attribute)]
    alpha: f64,
    #[pyo3(attribute)]
    speed_divider: usize,
    #[pyo3(attribute, from_py_with = d_axis)]
    i_d_ref: sim::DAxis,
    #[pyo3(attribute)]
    i_q_limit: Option<f64>,
}

impl PlantSpec {
    /// The plant this part describes for the control period `ts`.
    pub(crate) fn plant(&self, ts: f64) -> Result<sim::Plant, core_::Error> {
        if self.held_speed {
            sim::Plant::held_speed(self.motor, ts, self.w_m0)
        } else {
            sim::Plant::free(self.motor, ts, self.substeps)
        }
        .and_then(|p0| p0.with_dead_time(self.dead_time))
    }
}

/// `i_d_ref`: a finite number [A] or `"mtpa"`.
fn d_axis(obj: &Bound<'_, PyAny>) -> PyResult<sim::DAxis> {
    if let Ok(name) = obj.extract::<String>() {
        if name == "mtpa" {
            return Ok(sim::DAxis::Mtpa);
        }
    } else if !obj.is_instance_of::<PyBool>() {
        if let Ok(v) = obj.extract::<f64>() {
            if v.is_finite() {
                return Ok(sim::DAxis::Constant(v));
            }
        }
    }
    Err(parameter(
        "i_d_ref",
        repr(obj),
        "a finite number [A] or \"mtpa\"",
    ))
}

/// The sensor part (`pmsm_fcs.simulation.SensorConfig`); its noise arrives as an array.
#[derive(FromPyObject)]
pub struct SensorSpec {
    #[pyo3(attribute)]
    current_offset: (f64, f64, f64),
    #[pyo3(attribute)]
    noisy: bool,
    #[pyo3(attribute)]
    adc_bits: u32,
    #[pyo3(attribute)]
    adc_full_scale: Option<f64>,
    #[pyo3(attribute)]
    encoder_counts: u32,
}

/// A drive's rig measurement chain (spec, "The rig model").
type Rig = (Option<sim::Adc>, Option<(sim::Encoder, f64)>);

impl SensorSpec {
    /// The ADC (full scale by default `2 i_max` of the simulated `motor`) and the encoder
    /// (its speed window `window`, the speed-loop period), each if configured.
    fn rig(&self, motor: &core_::MotorParams, window: f64) -> Result<Rig, core_::Error> {
        let adc = match self.adc_bits {
            0 => None,
            bits => Some(sim::Adc::new(
                bits,
                self.adc_full_scale.unwrap_or(2.0 * motor.i_max),
            )?),
        };
        let encoder = match self.encoder_counts {
            0 => None,
            c => Some((sim::Encoder::new(c, motor.p, window)?, motor.p as f64)),
        };
        Ok((adc, encoder))
    }
}

impl SpeedSpec {
    fn kind(&self) -> PyResult<sim::SpeedLoopKind> {
        if !sim::ESO_PRESETS.contains(&self.eso.as_str()) {
            return Err(parameter(
                "eso",
                format!("{:?}", self.eso),
                &format!("one of {:?}", sim::ESO_PRESETS),
            ));
        }
        sim::SpeedLoopKind::from_names(&self.speed_loop, &self.eso, self.eso_w0).ok_or_else(|| {
            parameter(
                "speed_loop",
                format!("{:?}", self.speed_loop),
                &format!("one of {:?}", sim::SPEED_LOOPS),
            )
        })
    }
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

/// A C-contiguous float64 array of `ndim` dimensions.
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
            repr(obj),
            &format!("an integer from 1 to {max}"),
        )),
    }
}

/// The items of a list of configuration parts, each read by attribute into `T`; a
/// wrong item is named (a bad value inside a right one keeps its own error).
fn parts<'py, T>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    class: &str,
    read: impl Fn(&Bound<'py, PyAny>) -> PyResult<T>,
) -> PyResult<Vec<T>> {
    let wrong = |what: String| {
        ArrayTypeError::new_err(format!(
            "{what} is not allowed: expected a list of pmsm_fcs.simulation.{class}, one per drive"
        ))
    };
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(wrong(format!("{name} = {}", repr(obj))));
    }
    let items = obj
        .try_iter()
        .map_err(|_| wrong(format!("{name} = {}", repr(obj))))?;
    let mut out = Vec::new();
    for (i, item) in items.enumerate() {
        let item = item?;
        out.push(read(&item).map_err(|e| {
            // A bad value inside a field (a motor's ld) is the field's own error, the cause
            // of PyO3's "failed to extract field".
            let py = item.py();
            let mut cause = Some(e.clone_ref(py));
            while let Some(c) = cause {
                if c.is_instance_of::<ParameterError>(py) {
                    return c;
                }
                cause = c.cause(py);
            }
            wrong(format!("{name}[{i}] = {} ({e})", repr(&item)))
        })?);
    }
    Ok(out)
}

/// Periods per chunk between two progress reports and signal checks: at most 2048, and as
/// many as take about [`CHUNK_SECONDS`] (adapted after every chunk), so that Ctrl-C is seen
/// within 100 ms whatever the strategy and the batch (a bnb-6 or sphere-10 decision costs
/// a hundred times an IM-2 one).
const CHUNK_PERIODS: usize = 2048;
const FIRST_CHUNK: usize = 16;
const CHUNK_SECONDS: f64 = 0.04;

/// Simulates B drives in closed loop for K periods each (the loop of ``rust/sim``:
/// measure, speed loop every ``speed_divider`` periods, decide with the state the inverter
/// holds, log, integrate with it held; ``u(0) = V0``), in parallel over drives with the GIL
/// released. Drive b equals a lone run of drive b bit for bit, whatever ``threads``.
///
/// Parameters
/// ----------
/// controller : Controller or ModulatedController
///     The current controller of every drive (a modulated one: each drive runs a fresh
///     copy of its configuration); its motor model tunes the speed loops and its period is
///     the control (and carrier) period.
/// plants : list of B PlantConfig
///     Each drive's plant (``motor, substeps, held_speed, w_m0, i_d0, i_q0, theta_e0,
///     dead_time``).
/// speed_loops : list of B SpeedLoopConfig
///     Each drive's speed loop and references (``speed_loop, eso, eso_w0, alpha,
///     speed_divider, i_d_ref, i_q_limit``; the divider must be common; ``i_q_limit`` None
///     is the default limit of the controller's motor).
/// sensors : list of B SensorConfig
///     Each drive's sensors (``current_offset``, ``noisy``).
/// w_ref, t_load, i_q_ref : ndarray of float64, shape (B, K)
///     Per period: speed reference [rad/s, mechanical], load torque [N m], and the ``iq*``
///     profile [A] (used only without a speed loop).
/// noise : ndarray of float64, shape (B, K, 5), optional
///     Scaled measurement noise (phase a, b, c current, speed, angle) of the noisy drives.
/// progress : callable, optional
///     Called after every chunk of periods with the number of periods advanced.
/// threads : int, optional
///     Worker threads; default the number of CPUs.
///
/// Returns
/// -------
/// dict of ndarray, shape (B, K)
///     ``i_d, i_q, w_m, theta_e, i_a, i_b, i_c, T_e, i_d_ref, i_q_ref, u_alpha, u_beta,
///     d_a, d_b, d_c`` (float64), ``state``, ``edges`` (uint8), ``evaluations`` (uint32),
///     ``limited``, ``fault`` (bool).
///
/// Raises
/// ------
/// ParameterError
///     For bad inputs (before anything runs), and when a drive's state becomes non-finite
///     (which period, which quantity, the inputs of that period).
#[pyfunction]
#[pyo3(signature = (controller, plants, speed_loops, sensors, w_ref, t_load, i_q_ref, *,
    noise=None, progress=None, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_closed_loop<'py>(
    py: Python<'py>,
    controller: &Bound<'py, PyAny>,
    plants: &Bound<'py, PyAny>,
    speed_loops: &Bound<'py, PyAny>,
    sensors: &Bound<'py, PyAny>,
    w_ref: &Bound<'py, PyAny>,
    t_load: &Bound<'py, PyAny>,
    i_q_ref: &Bound<'py, PyAny>,
    noise: Option<&Bound<'py, PyAny>>,
    progress: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let current = crate::current::Current::from_py(controller)?;
    let ctrl = current.control();
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = positive_int(threads, "threads", cpus, 1024)?;
    let plants = parts(plants, "plants", "PlantConfig", |o| {
        o.extract::<PlantSpec>()
    })?;
    let speed_loops = parts(speed_loops, "speed_loops", "SpeedLoopConfig", |o| {
        o.extract::<SpeedSpec>()
    })?;
    let sensors = parts(sensors, "sensors", "SensorConfig", |o| {
        o.extract::<SensorSpec>()
    })?;
    let b = plants.len();
    if b == 0 {
        return Err(ArrayShapeError::new_err(
            "plants = [] is not allowed: expected at least one drive",
        ));
    }
    for (name, len) in [
        ("speed_loops", speed_loops.len()),
        ("sensors", sensors.len()),
    ] {
        if len != b {
            return Err(ArrayShapeError::new_err(format!(
                "{name} has {len} items, not allowed: expected {b} (one per drive, as plants)"
            )));
        }
    }
    let divider = speed_loops[0].speed_divider;
    if divider == 0 {
        return Err(parameter("speed_divider", 0, "an integer >= 1"));
    }
    if let Some(i) = speed_loops.iter().position(|s| s.speed_divider != divider) {
        return Err(parameter(
            &format!("speed_loops[{i}].speed_divider"),
            speed_loops[i].speed_divider,
            &format!("the batch's common {divider}"),
        ));
    }
    let w_ref = f64_nd!(w_ref, "w_ref", PyReadonlyArray2<'py, f64>, 2);
    let k = w_ref.shape()[1];
    check_shape("w_ref", w_ref.shape(), &[b, k])?;
    if k == 0 || k > sim::MAX_PERIODS {
        return Err(parameter(
            "w_ref",
            format!("an array of {k} periods"),
            &format!("1 to {} periods", sim::MAX_PERIODS),
        ));
    }
    let t_load = f64_nd!(t_load, "t_load", PyReadonlyArray2<'py, f64>, 2);
    check_shape("t_load", t_load.shape(), &[b, k])?;
    let i_q_ref = f64_nd!(i_q_ref, "i_q_ref", PyReadonlyArray2<'py, f64>, 2);
    check_shape("i_q_ref", i_q_ref.shape(), &[b, k])?;
    let noise = match noise {
        Some(n) if !n.is_none() => {
            let a = f64_nd!(n, "noise", PyReadonlyArray3<'py, f64>, 3);
            check_shape("noise", a.shape(), &[b, k, sim::NOISE_COLUMNS])?;
            Some(a)
        }
        _ => None,
    };
    if noise.is_none() && sensors.iter().any(|s| s.noisy) {
        return Err(parameter(
            "noise",
            "None",
            "an array of shape (B, K, 5) when a drive's sensors are noisy",
        ));
    }
    let ts = ctrl.ts();
    let ts_speed = divider as f64 * ts;
    let ctrl_motor = *ctrl.motor();
    let mut drives = Vec::with_capacity(b);
    let mut rigs = Vec::with_capacity(b);
    for (i, (p, s)) in plants.iter().zip(&speed_loops).enumerate() {
        let err = |e| sim_err(sim::SimError::Core(e), (b > 1).then_some(i));
        let plant = p.plant(ts).map_err(err)?;
        rigs.push(sensors[i].rig(&p.motor, ts_speed).map_err(err)?);
        // The speed loop saturates its output (and its anti-windup) at the reference limit:
        // tuned on the controller's model with that limit in place of i_max.
        let limit = s
            .i_q_limit
            .unwrap_or_else(|| sim::default_i_q_limit(&ctrl_motor, ts));
        if !(limit.is_finite() && limit > 0.0) {
            return Err(parameter("i_q_limit", limit, "a finite number > 0 [A]"));
        }
        let tuning = core_::MotorParams {
            i_max: limit,
            ..ctrl_motor
        };
        let speed_loop =
            sim::SpeedLoop::tuned(s.kind()?, &tuning, ts_speed, s.alpha).map_err(err)?;
        drives.push(sim::Drive {
            plant,
            speed_loop,
            d_axis: s.i_d_ref,
            x0: sim::PlantState {
                i_d: p.i_d0,
                i_q: p.i_q0,
                w_m: p.w_m0,
                theta_e: p.theta_e0,
            },
        });
    }
    let (w, t, q) = (w_ref.as_slice()?, t_load.as_slice()?, i_q_ref.as_slice()?);
    let z = match &noise {
        Some(a) => Some(a.as_slice()?),
        None => None,
    };
    let nc = sim::NOISE_COLUMNS;
    let inputs: Vec<sim::Inputs<'_>> = (0..b)
        .map(|i| sim::Inputs {
            w_ref: &w[i * k..(i + 1) * k],
            t_load: &t[i * k..(i + 1) * k],
            i_q_ref: &q[i * k..(i + 1) * k],
            sensors: match (z, sensors[i].noisy) {
                (Some(z), true) => Some(sim::Sensors {
                    noise: &z[i * k * nc..(i + 1) * k * nc],
                    current_offset: {
                        let (a, bb, c) = sensors[i].current_offset;
                        [a, bb, c]
                    },
                    adc: rigs[i].0,
                    encoder: rigs[i].1,
                }),
                _ => None,
            },
        })
        .collect();
    let mut out = Outputs::new(b, k)?;
    let lone = (b == 1).then_some(0);
    {
        let mut run = sim::BatchRun::new(ctrl, divider, &drives, &inputs, out.traces())
            .map_err(|(i, e)| sim_err(e, if lone.is_some() { None } else { Some(i) }))?;
        let mut chunk = FIRST_CHUNK;
        loop {
            let start = std::time::Instant::now();
            let done = py
                .detach(|| run.advance(chunk, threads))
                .map_err(|(i, e)| sim_err(e, if lone.is_some() { None } else { Some(i) }))?;
            if done == 0 {
                break;
            }
            // The next chunk aims at CHUNK_SECONDS of work, growing or shrinking at most 2x.
            let took = start.elapsed().as_secs_f64();
            let scale = if took > 0.0 {
                CHUNK_SECONDS / took
            } else {
                2.0
            };
            chunk = ((chunk as f64 * scale.clamp(0.5, 2.0)) as usize).clamp(1, CHUNK_PERIODS);
            if let Some(cb) = progress.filter(|c| !c.is_none()) {
                cb.call1((done,))?;
            }
            py.check_signals()?;
        }
    }
    out.into_dict(py, Some(b))
}

/// The default limit of the speed loop's ``iq*`` [A] for the controller's ``motor`` and
/// control period ``ts`` [s]: ``i_max - 2 vdc ts / (3 sqrt(3) min(Ld, Lq))``, at
/// least ``i_max / 2`` (the one-period ripple bound below the limit the cost enforces;
/// docs/conventions.md, "Reference limit").
#[pyfunction]
fn default_i_q_limit(
    #[pyo3(from_py_with = plant_motor)] motor: core_::MotorParams,
    ts: f64,
) -> PyResult<f64> {
    if !(ts.is_finite() && ts > 0.0) {
        return Err(parameter("ts", ts, "a finite number > 0"));
    }
    Ok(sim::default_i_q_limit(&motor, ts))
}

/// The maximum-torque-per-ampere ``i_d`` [A] of ``motor`` for the q-axis current
/// ``i_q`` [A] (0 for a non-salient motor; negative for ``Lq > Ld``).
#[pyfunction]
fn mtpa_i_d(#[pyo3(from_py_with = plant_motor)] motor: core_::MotorParams, i_q: f64) -> f64 {
    sim::mtpa_i_d(&motor, i_q)
}

/// The names and defaults the configuration takes from the simulator, for `_core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SPEED_LOOPS", sim::SPEED_LOOPS.to_vec())?;
    m.add("ESO_PRESETS", sim::ESO_PRESETS.to_vec())?;
    m.add("DEFAULT_SPEED_DIVIDER", sim::DEFAULT_SPEED_DIVIDER)?;
    m.add("DEFAULT_SUBSTEPS", sim::DEFAULT_SUBSTEPS)?;
    m.add("MAX_SUBSTEPS", sim::MAX_SUBSTEPS)?;
    m.add("MAX_PERIODS", sim::MAX_PERIODS)?;
    m.add_function(wrap_pyfunction!(default_i_q_limit, m)?)?;
    m.add_function(wrap_pyfunction!(mtpa_i_d, m)?)?;
    m.add_class::<crate::plant::Plant>()?;
    m.add_function(wrap_pyfunction!(simulate_closed_loop, m)?)?;
    Ok(())
}
