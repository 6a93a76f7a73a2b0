//! `ModulatedController` and `ModulatedStep`: modulated current control, one voltage and
//! three duty cycles per period (spec "Modulated current controllers", "Modulators").

use crate::args;
use crate::controller::option;
use crate::errors::{parameter, to_py};
use crate::params::MotorParams;
use pmsm_fcs_core as core_;
use pmsm_fcs_core::{ModulatedConfig, ModulatedStrategy, Modulator, VoltageLimit};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// What one step decides, for the period after the next sample (docs/conventions.md
/// "Duty cycles and legs").
///
/// Attributes
/// ----------
/// duty : tuple of float
///     ``(d_a, d_b, d_c)`` in [0, 1]: the fraction of the period each leg is at 1,
///     centre-aligned.
/// u_dq : tuple of float
///     The dq voltage applied after limiting, at the middle of its period [V].
/// u_ab : tuple of float
///     The same voltage in alpha-beta, held over the period [V].
/// limited : bool
///     The reference voltage was outside the modulator's range and was scaled onto it
///     (the PI integrators were held).
#[pyclass(frozen, module = "pmsm_fcs")]
pub struct ModulatedStep {
    #[pyo3(get)]
    duty: (f64, f64, f64),
    #[pyo3(get)]
    u_dq: (f64, f64),
    #[pyo3(get)]
    u_ab: (f64, f64),
    #[pyo3(get)]
    limited: bool,
}

impl From<core_::ModulatedStep> for ModulatedStep {
    fn from(s: core_::ModulatedStep) -> Self {
        let [a, b, c] = s.duty;
        Self {
            duty: (a, b, c),
            u_dq: (s.u_dq[0], s.u_dq[1]),
            u_ab: (s.u_ab[0], s.u_ab[1]),
            limited: s.limited,
        }
    }
}

#[pymethods]
impl ModulatedStep {
    fn __repr__(&self) -> String {
        format!(
            "ModulatedStep(duty={:?}, u_dq={:?}, limited={})",
            self.duty,
            self.u_dq,
            if self.limited { "True" } else { "False" }
        )
    }
}

fn names<T: Copy>(all: &[T], name: fn(T) -> &'static str) -> Vec<&'static str> {
    all.iter().map(|&x| name(x)).collect()
}

fn strategy_arg(obj: &Bound<'_, PyAny>) -> PyResult<ModulatedStrategy> {
    let n = names(&ModulatedStrategy::ALL, ModulatedStrategy::name);
    option(obj, "strategy", &n, ModulatedStrategy::from_name)
}

fn modulator_arg(obj: &Bound<'_, PyAny>) -> PyResult<Modulator> {
    let n = names(&Modulator::ALL, Modulator::name);
    option(obj, "modulator", &n, Modulator::from_name)
}

fn voltage_limit_arg(obj: &Bound<'_, PyAny>) -> PyResult<VoltageLimit> {
    let n = names(&VoltageLimit::ALL, VoltageLimit::name);
    option(obj, "voltage_limit", &n, VoltageLimit::from_name)
}

/// Modulated current controller (field-oriented PI, deadbeat, or the modulation limit)
/// with a carrier modulator, implemented in Rust.
///
/// Units, frames and timing are those of docs/conventions.md: the step at ``t_k`` decides
/// the duty cycles of ``[k+1, k+2)``; the carrier period is ``ts``.
///
/// Parameters
/// ----------
/// motor : MotorParams
///     The controller's model of the motor.
/// ts : float
///     Control and carrier period [s] (default 30 us).
/// strategy : {"foc", "deadbeat", "modulation_limit"}
///     ``"foc"``: synchronous-frame PI with exact discrete decoupling, back-EMF
///     feedforward, anti-windup and delay compensation; ``"deadbeat"``: the predicted
///     current on the reference one period after the delay; ``"modulation_limit"``: the
///     steady-state voltage of the references, no feedback (a reference bound).
/// modulator : {"svpwm", "spwm", "dpwm1"}
///     Carrier modulator (default ``"svpwm"``, min-max zero-sequence injection).
/// current_bandwidth : float, optional
///     Closed-loop current bandwidth of ``"foc"`` [Hz] (default ``0.05 / ts``).
/// kp, ki : float, optional
///     PI gains [V/A], [V/(A s)], both or neither; default from the bandwidth
///     (``kp = R (1 - p) / (1 - exp(-R ts / L))``, ``ki = R (1 - p) / ts``,
///     ``p = exp(-2 pi f_c ts)``: ``w_c L`` and ``w_c R`` as ``ts -> 0``).
/// voltage_limit : {"hexagon", "circle"}
///     The modulator's whole linear range, or the circle inscribed in it.
///
/// The controller keeps the integrators and the voltage it applies next: one per drive.
///
/// References
/// ----------
/// spec "Modulated current controllers" and "Modulators".
#[pyclass(module = "pmsm_fcs")]
pub struct ModulatedController {
    inner: core_::ModulatedController,
}

impl ModulatedController {
    /// A copy of the core's controller (its state included).
    pub fn core(&self) -> core_::ModulatedController {
        self.inner
    }
}

#[pymethods]
impl ModulatedController {
    #[new]
    #[pyo3(
        signature = (motor, ts=30e-6, strategy=ModulatedStrategy::Foc, modulator=Modulator::Svpwm, current_bandwidth=None, kp=None, ki=None, voltage_limit=VoltageLimit::Hexagon),
        text_signature = "(motor, ts=30e-6, strategy=\"foc\", modulator=\"svpwm\", current_bandwidth=None, kp=None, ki=None, voltage_limit=\"hexagon\")"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        motor: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = args::ts)] ts: f64,
        #[pyo3(from_py_with = strategy_arg)] strategy: ModulatedStrategy,
        #[pyo3(from_py_with = modulator_arg)] modulator: Modulator,
        current_bandwidth: Option<&Bound<'_, PyAny>>,
        kp: Option<&Bound<'_, PyAny>>,
        ki: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = voltage_limit_arg)] voltage_limit: VoltageLimit,
    ) -> PyResult<Self> {
        let motor = MotorParams::from_any(motor)?;
        let mut config = ModulatedConfig {
            modulator,
            voltage_limit,
            ..ModulatedConfig::new(ts, strategy)
        };
        if let Some(f) = current_bandwidth {
            config.current_bandwidth = args::real(f, "current_bandwidth")?;
        }
        config.gains = match (kp, ki) {
            (None, None) => None,
            (Some(kp), Some(ki)) => Some((args::real(kp, "kp")?, args::real(ki, "ki")?)),
            (Some(_), None) => return Err(parameter("ki", "None", "a number when kp is given")),
            (None, Some(_)) => return Err(parameter("kp", "None", "a number when ki is given")),
        };
        let inner = core_::ModulatedController::new(motor, config).map_err(to_py)?;
        Ok(Self { inner })
    }

    /// One control period at sample instant k: the duty cycles for ``[k+1, k+2)``.
    ///
    /// Parameters
    /// ----------
    /// i_d, i_q : float
    ///     Measured dq currents at k [A].
    /// theta_e, w_e : float
    ///     Electrical angle [rad] and speed [rad/s] at k.
    /// i_d_ref, i_q_ref : float
    ///     Current references [A].
    ///
    /// Returns
    /// -------
    /// ModulatedStep
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        i_d: &Bound<'_, PyAny>,
        i_q: &Bound<'_, PyAny>,
        theta_e: &Bound<'_, PyAny>,
        w_e: &Bound<'_, PyAny>,
        i_d_ref: &Bound<'_, PyAny>,
        i_q_ref: &Bound<'_, PyAny>,
    ) -> PyResult<ModulatedStep> {
        let m = crate::controller::reals([i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref])?;
        Ok(self.inner.step(&m).map_err(to_py)?.into())
    }

    /// Zero integrators and a zero voltage for the coming period (a fresh start).
    fn reset(&mut self) {
        self.inner.reset();
    }

    #[getter]
    fn motor(&self) -> MotorParams {
        MotorParams {
            inner: *self.inner.motor(),
        }
    }
    #[getter]
    fn ts(&self) -> f64 {
        self.inner.config().ts
    }
    #[getter]
    fn strategy(&self) -> &'static str {
        self.inner.config().strategy.name()
    }
    #[getter]
    fn modulator(&self) -> &'static str {
        self.inner.config().modulator.name()
    }
    #[getter]
    fn voltage_limit(&self) -> &'static str {
        self.inner.config().voltage_limit.name()
    }
    #[getter]
    fn current_bandwidth(&self) -> f64 {
        self.inner.config().current_bandwidth
    }
    /// ``(kp, ki)`` in use.
    #[getter]
    fn gains(&self) -> (f64, f64) {
        self.inner.gains()
    }
    /// The PI integrators ``(d, q)`` [V].
    #[getter]
    fn integral(&self) -> (f64, f64) {
        let [d, q] = self.inner.integral();
        (d, q)
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "ModulatedController(strategy='{}', modulator='{}', ts={:?}, current_bandwidth={:?})",
            c.strategy.name(),
            c.modulator.name(),
            c.ts,
            c.current_bandwidth
        )
    }
}

/// The duty cycles ``(d_a, d_b, d_c)`` of ``modulator`` for the alpha-beta voltage
/// ``(u_alpha, u_beta)`` [V] at ``vdc`` [V], clamped to [0, 1] (spec "Modulators").
#[pyfunction]
#[pyo3(
    signature = (u_alpha, u_beta, vdc, modulator=Modulator::Svpwm),
    text_signature = "(u_alpha, u_beta, vdc, modulator=\"svpwm\")"
)]
fn modulate(
    u_alpha: &Bound<'_, PyAny>,
    u_beta: &Bound<'_, PyAny>,
    vdc: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = modulator_arg)] modulator: Modulator,
) -> PyResult<(f64, f64, f64)> {
    let vdc = args::real(vdc, "vdc")?;
    if !(vdc.is_finite() && vdc > 0.0) {
        return Err(parameter("vdc", vdc, "a finite number > 0"));
    }
    let u_alpha = args::real(u_alpha, "u_alpha")?;
    let u_beta = args::real(u_beta, "u_beta")?;
    for (name, v) in [("u_alpha", u_alpha), ("u_beta", u_beta)] {
        if !v.is_finite() {
            return Err(parameter(name, v, "a finite number"));
        }
    }
    let [a, b, c] = modulator.duty([u_alpha, u_beta], vdc);
    Ok((a, b, c))
}

/// Registers the classes, `modulate` and the option tables `MODULATED_STRATEGIES`,
/// `MODULATORS`, `VOLTAGE_LIMITS` (tuples of names, the default first).
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<ModulatedController>()?;
    m.add_class::<ModulatedStep>()?;
    m.add_function(wrap_pyfunction!(modulate, m)?)?;
    let strategies = names(&ModulatedStrategy::ALL, ModulatedStrategy::name);
    m.add("MODULATED_STRATEGIES", PyTuple::new(py, strategies)?)?;
    m.add(
        "MODULATORS",
        PyTuple::new(py, names(&Modulator::ALL, Modulator::name))?,
    )?;
    m.add(
        "VOLTAGE_LIMITS",
        PyTuple::new(py, names(&VoltageLimit::ALL, VoltageLimit::name))?,
    )?;
    Ok(())
}
