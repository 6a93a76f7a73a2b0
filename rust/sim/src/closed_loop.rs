//! One drive in closed loop: measure, speed loop, decide, log, integrate.
//!
//! The semantics are those of `pmsm_fcs.simulation` (its module docstring), at every
//! sample instant `t_k = k ts`, k = 0 .. K-1, in this order:
//! 1. measure `i_d, i_q, theta_e, w_m` at `t_k` (through the sensors, if any);
//! 2. when `k % speed_divider == 0`, the speed loop: `iq* = output(..)`, then `update(..)`
//!    with that (saturated) `iq*`; `id* = 0`; both held until the next speed instant (the
//!    ESO starts at `z1 = ` the measured speed, `z2 = 0`, at k = 0);
//! 3. decide with `u(k)`, the state the inverter holds during `[t_k, t_{k+1})` (the
//!    decision of k-1; `u(0) = V0`), `w_e = p w_m` with the controller's `p`;
//! 4. log the true state at `t_k`, `u(k)`, the references and the decision's evaluation
//!    count and flags;
//! 5. integrate the plant over the period with `u(k)` and `T_L(t_k)` held; the decision
//!    becomes `u(k+1)` (one period of computation delay, paper Section 3).

use crate::plant::{py_mod, Lanes, Plant, PlantState};
use crate::sensors::{measure, Sensors, NOISE_COLUMNS};
use crate::transforms::Rotation;
use crate::SimError;
use core::f64::consts::TAU;
use pmsm_fcs_core::{Controller, Decision, Eso, Measurement, SpeedPi, MAX_HORIZON};

/// Where `iq*` comes from.
#[derive(Clone, Copy, Debug)]
pub enum SpeedLoop {
    /// PI on the measured speed (SPEC 6).
    Pi(SpeedPi),
    /// ESO with disturbance compensation (paper eq. 22-24).
    Eso(Eso),
    /// No speed loop: `iq*` is the given per-period profile (e.g. with held speed).
    Profile,
}

impl SpeedLoop {
    /// One speed-loop instant: output with the current state, then update with it.
    fn step(&mut self, k: usize, w_ref: f64, w_m: f64, profile: f64) -> Result<f64, SimError> {
        Ok(match self {
            SpeedLoop::Profile => profile,
            SpeedLoop::Pi(pi) => {
                let i_q_ref = pi.output(w_ref, w_m);
                pi.update(w_ref, w_m, i_q_ref);
                i_q_ref
            }
            SpeedLoop::Eso(eso) => {
                if k == 0 {
                    eso.reset(w_m, 0.0)?;
                }
                let i_q_ref = eso.output(w_ref);
                eso.update(w_m, i_q_ref);
                i_q_ref
            }
        })
    }
}

/// The per-period inputs of one drive, each of length K (the run's number of periods).
#[derive(Clone, Copy, Debug)]
pub struct Inputs<'a> {
    /// Speed reference `w*(t_k)` [rad/s, mechanical].
    pub w_ref: &'a [f64],
    /// Load torque held over period k [N m].
    pub t_load: &'a [f64],
    /// `iq*` profile [A], used by [`SpeedLoop::Profile`] only.
    pub i_q_ref: &'a [f64],
    /// Measurement noise and offsets; `None` measures the plant state itself.
    pub sensors: Option<Sensors<'a>>,
}

/// The logged arrays of one drive, each of length K, written period by period.
#[derive(Debug)]
pub struct Trace<'a> {
    /// True plant state at `t_k`.
    pub i_d: &'a mut [f64],
    pub i_q: &'a mut [f64],
    pub w_m: &'a mut [f64],
    pub theta_e: &'a mut [f64],
    /// True phase currents at `t_k` (inverse Park/Clarke, SPEC 7).
    pub i_a: &'a mut [f64],
    pub i_b: &'a mut [f64],
    pub i_c: &'a mut [f64],
    /// Electromagnetic torque at `t_k` (eq. 3, plant parameters).
    pub t_e: &'a mut [f64],
    /// References in force at `t_k`.
    pub i_d_ref: &'a mut [f64],
    pub i_q_ref: &'a mut [f64],
    /// `u(k)`, the state applied during `[t_k, t_{k+1})`.
    pub state: &'a mut [u8],
    /// Evaluations of the decision made at `t_k`, summed over the levels, and its flags.
    pub evaluations: &'a mut [u32],
    pub limited: &'a mut [bool],
    pub fault: &'a mut [bool],
}

impl Trace<'_> {
    /// The common length of the arrays, or an error naming the first that differs.
    fn len(&self) -> Result<usize, SimError> {
        let n = self.i_d.len();
        let lengths = [
            ("i_q", self.i_q.len()),
            ("w_m", self.w_m.len()),
            ("theta_e", self.theta_e.len()),
            ("i_a", self.i_a.len()),
            ("i_b", self.i_b.len()),
            ("i_c", self.i_c.len()),
            ("t_e", self.t_e.len()),
            ("i_d_ref", self.i_d_ref.len()),
            ("i_q_ref", self.i_q_ref.len()),
            ("state", self.state.len()),
            ("evaluations", self.evaluations.len()),
            ("limited", self.limited.len()),
            ("fault", self.fault.len()),
        ];
        for (name, len) in lengths {
            check_len(name, len, n)?;
        }
        Ok(n)
    }
}

/// One drive: its plant, its speed loop and its initial state.
#[derive(Clone, Copy, Debug)]
pub struct Drive {
    pub plant: Plant,
    pub speed_loop: SpeedLoop,
    /// The plant state at `t_0`; the angle is wrapped into `[0, 2 pi)` first, and a
    /// held-speed plant starts (and stays) at its imposed speed.
    pub x0: PlantState,
}

/// Where a run ended: the plant at `t_K`, the speed loop's state, and `u(K)`.
#[derive(Clone, Copy, Debug)]
pub struct Finish {
    pub state: PlantState,
    pub speed_loop: SpeedLoop,
    pub applied: u8,
}

fn check_len(name: &'static str, len: usize, expected: usize) -> Result<(), SimError> {
    if len == expected {
        Ok(())
    } else {
        Err(SimError::Length {
            name,
            len,
            expected,
        })
    }
}

fn check_finite(name: &'static str, values: &[f64]) -> Result<(), SimError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(SimError::NonFinite {
            name,
            index,
            value: values[index],
        }),
    }
}

/// Checks lengths and finiteness of the inputs against a trace of `n` periods.
pub(crate) fn check_inputs(inputs: &Inputs<'_>, n: usize) -> Result<(), SimError> {
    if n == 0 {
        return Err(SimError::Empty);
    }
    check_len("w_ref", inputs.w_ref.len(), n)?;
    check_len("t_load", inputs.t_load.len(), n)?;
    check_len("i_q_ref", inputs.i_q_ref.len(), n)?;
    check_finite("w_ref", inputs.w_ref)?;
    check_finite("t_load", inputs.t_load)?;
    check_finite("i_q_ref", inputs.i_q_ref)?;
    if let Some(s) = &inputs.sensors {
        check_len("noise", s.noise.len(), NOISE_COLUMNS * n)?;
        check_finite("noise", s.noise)?;
        check_finite("current_offset", &s.current_offset)?;
    }
    Ok(())
}

fn check_state(x: &PlantState) -> Result<(), SimError> {
    check_finite("x0", &[x.i_d, x.i_q, x.w_m, x.theta_e])
}

/// Runs one drive for `K = trace.i_d.len()` periods, writing every period into `trace`
/// (nothing is allocated).
///
/// `ctrl` is the current controller (with its own model of the motor), `speed_divider`
/// the number of control periods per speed-loop period. The plant's period
/// (`drive.plant.ts()`) is the control period.
///
/// # Errors
/// [`SimError`] for inputs of the wrong length, non-finite inputs or initial state, or a
/// zero `speed_divider`; all are found before the first period.
pub fn simulate(
    ctrl: &Controller,
    speed_divider: usize,
    drive: Drive,
    inputs: &Inputs<'_>,
    trace: &mut Trace<'_>,
) -> Result<Finish, SimError> {
    if speed_divider == 0 {
        return Err(SimError::Core(pmsm_fcs_core::Error::parameter(
            "speed_divider",
            0.0,
            "an integer >= 1",
        )));
    }
    check(&drive, inputs, trace)?;
    let [finish] = run(ctrl, speed_divider, [drive], [inputs], [trace]);
    Ok(finish)
}

/// Checks one drive's trace, inputs and initial state; the number of periods.
pub(crate) fn check(
    drive: &Drive,
    inputs: &Inputs<'_>,
    trace: &Trace<'_>,
) -> Result<usize, SimError> {
    let n = trace.len()?;
    check_inputs(inputs, n)?;
    check_state(&drive.x0)?;
    Ok(n)
}

/// The loop itself for L drives in lock-step, on checked inputs of one length: lane l
/// gives exactly what a lone run of drive l gives (the lanes only share the plant's RK4
/// pass, see [`Lanes`]).
pub(crate) fn run<const L: usize>(
    ctrl: &Controller,
    speed_divider: usize,
    drives: [Drive; L],
    inputs: [&Inputs<'_>; L],
    traces: [&mut Trace<'_>; L],
) -> [Finish; L] {
    let plants = Lanes::new(drives.map(|d| d.plant));
    let mut loops = drives.map(|d| d.speed_loop);
    let mut x = drives.map(|d| {
        let mut x = d.x0;
        x.theta_e = py_mod(x.theta_e, TAU);
        if let Some(w_m) = d.plant.held_w_m() {
            x.w_m = w_m;
        }
        x
    });
    let n = traces.first().map_or(0, |t| t.i_d.len());
    let p_ctrl = ctrl.motor().p as f64;
    let mut applied = [0u8; L]; // u(0) = V0
    let mut next = [0u8; L];
    let mut t_l = [0.0; L];
    let i_d_ref = 0.0;
    let mut i_q_ref = [0.0; L];
    let mut rot = [Rotation { sin: 0.0, cos: 1.0 }; L];
    for k in 0..n {
        for l in 0..L {
            let (inp, tr) = (inputs[l], &mut *traces[l]);
            // 1. Measure at t_k. The rotor angle's sin and cos serve the phase currents, the
            // sensors and the plant's voltage alike.
            rot[l] = Rotation::new(x[l].theta_e);
            let phases = rot[l].dq_to_abc(x[l].i_d, x[l].i_q);
            let [m_id, m_iq, m_th, m_wm] = measure(&x[l], &phases, inp.sensors.as_ref(), k);
            // 2. Speed loop every `speed_divider` periods. The inputs are finite, so its
            // only error (an ESO reset to a non-finite speed) cannot happen.
            if k % speed_divider == 0 {
                i_q_ref[l] = loops[l]
                    .step(k, inp.w_ref[k], m_wm, inp.i_q_ref[k])
                    .unwrap_or(i_q_ref[l]);
            }
            // 3. Decide with u(k); `applied` is always a valid state, so `decide` cannot
            // fail (the fallback is a fault decision keeping the state).
            let d = ctrl
                .decide(&Measurement {
                    i_d: m_id,
                    i_q: m_iq,
                    theta_e: m_th,
                    w_e: p_ctrl * m_wm,
                    i_d_ref,
                    i_q_ref: i_q_ref[l],
                    applied: applied[l],
                })
                .unwrap_or(Decision {
                    state: applied[l],
                    cost: f64::INFINITY,
                    evaluations: [0; MAX_HORIZON],
                    horizon: 0,
                    limited: false,
                    fault: true,
                });
            // 4. Log the true state at t_k.
            let xl = &x[l];
            tr.i_d[k] = xl.i_d;
            tr.i_q[k] = xl.i_q;
            tr.w_m[k] = xl.w_m;
            tr.theta_e[k] = xl.theta_e;
            [tr.i_a[k], tr.i_b[k], tr.i_c[k]] = phases;
            tr.t_e[k] = plants.plant(l).torque(xl);
            tr.i_d_ref[k] = i_d_ref;
            tr.i_q_ref[k] = i_q_ref[l];
            tr.state[k] = applied[l];
            tr.evaluations[k] = d.evaluations.iter().sum();
            tr.limited[k] = d.limited;
            tr.fault[k] = d.fault;
            next[l] = d.state;
            t_l[l] = inp.t_load[k];
        }
        // 5. Integrate over the period with u(k) held; the decision becomes u(k+1).
        plants.step(&mut x, &rot, &applied, &t_l);
        applied = next;
    }
    core::array::from_fn(|l| Finish {
        state: x[l],
        speed_loop: loops[l],
        applied: applied[l],
    })
}
