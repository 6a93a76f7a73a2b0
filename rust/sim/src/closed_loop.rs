//! One drive in closed loop: measure, speed loop, decide, log, integrate.
//!
//! The semantics (documented for Python users in `pmsm_fcs.simulation`), at every
//! sample instant `t_k = k ts`, k = 0 .. K-1, in this order:
//! 1. measure `i_d, i_q, theta_e, w_m` at `t_k` (through the sensors, if any);
//! 2. when `k % speed_divider == 0`, the speed loop: `iq* = output(..)`, then `update(..)`
//!    with that (saturated at the reference limit) `iq*`; `id*` from the drive's
//!    [`DAxis`] rule (a constant, or MTPA of `iq*` on the controller's model); both held
//!    until the next speed instant (the ESO starts at `z1 = ` the measured speed,
//!    `z2 = 0`, at k = 0);
//! 3. decide with `u(k)`, the state the inverter holds during `[t_k, t_{k+1})` (the
//!    decision of k-1; `u(0) = V0`), `w_e = p w_m` with the controller's `p`; sphere
//!    decoding is warm-started from the optimal sequence of the decision of k-1 (none at
//!    k = 0), which changes how many nodes it visits, not the decision (it is exact, spec
//!    §5) unless its node budget is hit;
//! 4. log the true state at `t_k`, `u(k)`, the references and the decision's evaluation
//!    count and flags;
//! 5. integrate the plant over the period with the gates of `u(k)` and `T_L(t_k)` held
//!    ([`Plant::step_gates`]: the pole voltages piece by piece, dead time shifting the
//!    edges of the legs that switch against their current), and log the period's average
//!    alpha-beta voltage and its leg edges; the decision becomes `u(k+1)` (one period of
//!    computation delay, paper Section 3).

use crate::control::{Command, Control};
use crate::inverter::{Gates, Legs};
use crate::plant::{py_mod, Lanes, Plant, PlantState};
use crate::references::DAxis;
use crate::rig::EncoderState;
use crate::sensors::{measure, Sensors, NOISE_COLUMNS};
use crate::speed_loop::SpeedLoop;
use crate::transforms::Rotation;
use crate::SimError;
use core::f64::consts::TAU;
use pmsm_fcs_core::{Measurement, ModulatedController, MAX_HORIZON};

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
    /// True phase currents at `t_k` (inverse Park/Clarke, spec §7).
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
    /// The alpha-beta voltage applied over `[t_k, t_{k+1})`, period average [V]
    /// (`u(k)`'s, with the dead-time error: [`Plant::step_gates`]).
    pub u_alpha: &'a mut [f64],
    pub u_beta: &'a mut [f64],
    /// The duty cycles of legs a, b, c commanded for `[t_k, t_{k+1})` (an FCS state's
    /// legs, 0 or 1).
    pub d_a: &'a mut [f64],
    pub d_b: &'a mut [f64],
    pub d_c: &'a mut [f64],
    /// Pole edges (leg transitions) inside `[t_k, t_{k+1})`, dead time included.
    pub edges: &'a mut [u8],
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
            ("u_alpha", self.u_alpha.len()),
            ("u_beta", self.u_beta.len()),
            ("d_a", self.d_a.len()),
            ("d_b", self.d_b.len()),
            ("d_c", self.d_c.len()),
            ("edges", self.edges.len()),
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

/// One drive: its plant, its speed loop, its d-axis reference rule and its initial state.
#[derive(Clone, Copy, Debug)]
pub struct Drive {
    pub plant: Plant,
    pub speed_loop: SpeedLoop,
    pub d_axis: DAxis,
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
    /// Decisions of the run at which sphere decoding stopped at its node budget.
    pub budget_hits: u64,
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

/// Where a drive is between two periods: everything the loop carries from period k to
/// k+1. A run may stop after any period and resume from here with the same result as
/// a run in one go (the bindings run long simulations in chunks this way).
#[derive(Clone, Copy, Debug)]
pub struct DriveState {
    /// The plant at `t_k`.
    pub x: PlantState,
    /// The speed loop's state.
    pub speed_loop: SpeedLoop,
    /// `u(k)`, the state the inverter holds during `[t_k, t_{k+1})`.
    pub applied: u8,
    /// The inverter's legs at `t_k`: the gate levels of `u(k-1)` and any edge that dead
    /// time carries into period k.
    pub legs: Legs,
    /// The `id*` and `iq*` in force, held between speed-loop instants [A].
    pub i_d_ref: f64,
    pub i_q_ref: f64,
    /// The drive's d-axis reference rule.
    pub d_axis: DAxis,
    /// `sequence[..sequence_len]`: the sequence of the last decision
    /// ([`Outcome::sequence`]), sphere decoding's warm start for the next one.
    pub sequence: [u8; MAX_HORIZON],
    pub sequence_len: u8,
    /// Decisions so far at which sphere decoding stopped at its node budget.
    pub budget_hits: u64,
    /// The duty cycles of `u(k)` (an FCS state's legs: 0 or 1).
    pub duty: [f64; 3],
    /// The drive's own modulated controller, its integrators as at `t_k` (None for FCS).
    pub modulated: Option<ModulatedController>,
    /// The encoder's speed estimate and last count (unused without an encoder).
    pub encoder: EncoderState,
}

impl Drive {
    /// The drive at `t_0` under an FCS controller: the initial angle wrapped into `[0, 2
    /// pi)`, a held-speed plant at its imposed speed, `u(0) = V0`.
    pub fn start(&self) -> DriveState {
        let mut x = self.x0;
        x.theta_e = py_mod(x.theta_e, TAU);
        if let Some(w_m) = self.plant.held_w_m() {
            x.w_m = w_m;
        }
        DriveState {
            x,
            speed_loop: self.speed_loop,
            applied: 0,
            legs: Legs::default(),
            i_d_ref: 0.0, // set at k = 0, a speed-loop instant
            i_q_ref: 0.0,
            d_axis: self.d_axis,
            sequence: [0; MAX_HORIZON],
            sequence_len: 0,
            budget_hits: 0,
            duty: [0.0; 3],
            modulated: None,
            encoder: EncoderState::default(),
        }
    }

    /// The drive at `t_0` under `ctrl`: as [`Drive::start`], and for a modulated
    /// controller its own copy of it with `u(0)` the duty cycles of zero voltage.
    pub fn start_with<'a>(&self, ctrl: impl Into<Control<'a>>) -> DriveState {
        let ctrl = ctrl.into();
        let u = ctrl.initial();
        DriveState {
            applied: u.state,
            duty: u.duty,
            modulated: match ctrl {
                Control::Modulated(c) => Some(*c),
                Control::Fcs(_) => None,
            },
            ..self.start()
        }
    }
}

impl From<DriveState> for Finish {
    fn from(s: DriveState) -> Self {
        Finish {
            state: s.x,
            speed_loop: s.speed_loop,
            applied: s.applied,
            budget_hits: s.budget_hits,
        }
    }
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
/// zero `speed_divider`, all found before the first period; [`SimError::Diverged`] when
/// the plant state becomes non-finite (the trace then holds the periods before it).
pub fn simulate<'a>(
    ctrl: impl Into<Control<'a>>,
    speed_divider: usize,
    drive: Drive,
    inputs: &Inputs<'_>,
    trace: &mut Trace<'_>,
) -> Result<Finish, SimError> {
    check_divider(speed_divider)?;
    let n = check(&drive, inputs, trace)?;
    let ctrl = ctrl.into();
    let mut state = drive.start_with(ctrl);
    run::<1>(
        ctrl,
        speed_divider,
        [drive.plant],
        [&mut state],
        [inputs],
        [trace],
        0..n,
    )
    .map_err(|(_, e)| e)?;
    Ok(state.into())
}

pub(crate) fn check_divider(speed_divider: usize) -> Result<(), SimError> {
    if speed_divider == 0 {
        return Err(SimError::Core(pmsm_fcs_core::Error::parameter(
            "speed_divider",
            0.0,
            "an integer >= 1",
        )));
    }
    Ok(())
}

/// Checks one drive's trace, inputs and initial state; the number of periods.
pub fn check(drive: &Drive, inputs: &Inputs<'_>, trace: &Trace<'_>) -> Result<usize, SimError> {
    let n = trace.len()?;
    check_inputs(inputs, n)?;
    check_state(&drive.x0)?;
    Ok(n)
}

/// The first non-finite quantity of `x`, by name, if any.
fn non_finite(x: &PlantState) -> Option<(&'static str, f64)> {
    [
        ("i_d", x.i_d),
        ("i_q", x.i_q),
        ("w_m", x.w_m),
        ("theta_e", x.theta_e),
    ]
    .into_iter()
    .find(|(_, v)| !v.is_finite())
}

/// The loop itself for L drives in lock-step over `periods` (within every lane's
/// length), on checked inputs: lane l gives exactly what a lone run of drive l gives (the
/// lanes only share the plant's RK4 pass, see [`Lanes`]). `states` carry the drives from
/// `periods.start` and are left at `periods.end`.
///
/// # Errors
/// `(lane, SimError::Diverged)` for the first lane whose plant state becomes non-finite
/// (the run cannot go on; the states are then not meant to be resumed).
pub(crate) fn run<const L: usize>(
    ctrl: Control<'_>,
    speed_divider: usize,
    plants: [Plant; L],
    states: [&mut DriveState; L],
    inputs: [&Inputs<'_>; L],
    traces: [&mut Trace<'_>; L],
    periods: core::ops::Range<usize>,
) -> Result<(), (usize, SimError)> {
    let plants = Lanes::new(plants);
    let mut loops = core::array::from_fn::<_, L, _>(|l| states[l].speed_loop);
    let mut x = core::array::from_fn::<_, L, _>(|l| states[l].x);
    let mut applied = core::array::from_fn::<_, L, _>(|l| Command {
        state: states[l].applied,
        duty: states[l].duty,
        ..ctrl.initial()
    });
    let mut modulated = core::array::from_fn::<_, L, _>(|l| states[l].modulated);
    let mut encoder = core::array::from_fn::<_, L, _>(|l| states[l].encoder);
    let mut legs = core::array::from_fn::<_, L, _>(|l| states[l].legs);
    let mut i_d_ref = core::array::from_fn::<_, L, _>(|l| states[l].i_d_ref);
    let mut i_q_ref = core::array::from_fn::<_, L, _>(|l| states[l].i_q_ref);
    let d_axis = core::array::from_fn::<_, L, _>(|l| states[l].d_axis);
    let ctrl_motor = *ctrl.motor();
    let p_ctrl = ctrl_motor.p as f64;
    let mut sequence =
        core::array::from_fn::<_, L, _>(|l| (states[l].sequence, states[l].sequence_len));
    let mut budget_hits = core::array::from_fn::<_, L, _>(|l| states[l].budget_hits);
    let mut next = [ctrl.initial(); L];
    let ts = ctrl.ts();
    let mut t_l = [0.0; L];
    let mut u = [[0.0; 2]; L];
    let mut gates = [Gates::state(0); L];
    let mut single = [Some(0u8); L];
    let mut rot = [Rotation { sin: 0.0, cos: 1.0 }; L];
    let mut result = Ok(());
    'periods: for k in periods {
        for l in 0..L {
            let (inp, tr) = (inputs[l], &mut *traces[l]);
            // 1. Measure at t_k. The rotor angle's sin and cos serve the phase currents, the
            // sensors and the plant's voltage alike.
            rot[l] = Rotation::new(x[l].theta_e);
            let phases = rot[l].dq_to_abc(x[l].i_d, x[l].i_q);
            let speed_instant = k % speed_divider == 0;
            let [m_id, m_iq, m_th, m_wm] = measure(
                &x[l],
                &phases,
                inp.sensors.as_ref(),
                k,
                speed_instant,
                &mut encoder[l],
            );
            // 2. Speed loop every `speed_divider` periods. The inputs are finite, so its
            // only error (an ESO reset to a non-finite speed) cannot happen.
            if speed_instant {
                i_q_ref[l] = loops[l]
                    .step(k, inp.w_ref[k], m_wm, inp.i_q_ref[k])
                    .unwrap_or(i_q_ref[l]);
                i_d_ref[l] = d_axis[l].i_d_ref(&ctrl_motor, i_q_ref[l]);
            }
            // 3. Decide with u(k) (and, for sphere decoding, the previous decision's
            // sequence as the warm start).
            let m = Measurement {
                i_d: m_id,
                i_q: m_iq,
                theta_e: m_th,
                w_e: p_ctrl * m_wm,
                i_d_ref: i_d_ref[l],
                i_q_ref: i_q_ref[l],
                applied: applied[l].state,
            };
            let d = ctrl.decide(
                &m,
                &applied[l],
                &mut sequence[l],
                &mut budget_hits[l],
                &mut modulated[l],
            );
            // 4. Log the true state at t_k.
            let xl = &x[l];
            tr.i_d[k] = xl.i_d;
            tr.i_q[k] = xl.i_q;
            tr.w_m[k] = xl.w_m;
            tr.theta_e[k] = xl.theta_e;
            [tr.i_a[k], tr.i_b[k], tr.i_c[k]] = phases;
            tr.t_e[k] = plants.plant(l).torque(xl);
            tr.i_d_ref[k] = i_d_ref[l];
            tr.i_q_ref[k] = i_q_ref[l];
            tr.state[k] = applied[l].state;
            gates[l] = ctrl.gates(&applied[l], ts);
            [tr.d_a[k], tr.d_b[k], tr.d_c[k]] = applied[l].duty;
            single[l] = plants.plant(l).single_state(&legs[l], &gates[l], &phases);
            tr.evaluations[k] = d.evaluations;
            tr.limited[k] = d.limited;
            tr.fault[k] = d.fault;
            next[l] = d;
            t_l[l] = inp.t_load[k];
        }
        // 5. Integrate over the period with u(k)'s gates; the decision becomes u(k+1).
        // When every lane holds one state over the whole period (FCS, no edge delayed by
        // dead time), the lanes share one RK4 pass.
        let before = x;
        if single.iter().all(Option::is_some) {
            for l in 0..L {
                let s = single[l].unwrap_or(0);
                u[l] = plants.plant(l).voltages()[s as usize];
                let edges = Plant::single_legs(&mut legs[l], &gates[l]);
                let tr = &mut *traces[l];
                [tr.u_alpha[k], tr.u_beta[k]] = u[l];
                tr.edges[k] = edges as u8;
            }
            plants.step(&mut x, &rot, &u, &t_l);
        } else {
            for l in 0..L {
                let p =
                    plants
                        .plant(l)
                        .step_gates(&mut x[l], &mut legs[l], &gates[l], t_l[l], &mut []);
                let tr = &mut *traces[l];
                [tr.u_alpha[k], tr.u_beta[k]] = p.u_ab;
                tr.edges[k] = p.edges.min(255) as u8;
            }
        }
        // The state the loop computed must stay finite: absurd but finite inputs (a load of
        // 1e6 N m, a start at 1e300 rad/s) overflow it, and a NaN would otherwise run on.
        for l in 0..L {
            if let Some((quantity, value)) = non_finite(&x[l]) {
                let e = SimError::Diverged {
                    period: k,
                    quantity,
                    value,
                    from: before[l],
                    applied: applied[l].state,
                    t_load: t_l[l],
                    w_ref: inputs[l].w_ref[k],
                    i_q_ref: i_q_ref[l],
                };
                x = before;
                result = Err((l, e));
                break 'periods;
            }
        }
        applied = next;
    }
    for (l, s) in states.into_iter().enumerate() {
        *s = DriveState {
            x: x[l],
            speed_loop: loops[l],
            applied: applied[l].state,
            duty: applied[l].duty,
            modulated: modulated[l],
            encoder: encoder[l],
            legs: legs[l],
            i_d_ref: i_d_ref[l],
            i_q_ref: i_q_ref[l],
            d_axis: d_axis[l],
            sequence: sequence[l].0,
            sequence_len: sequence[l].1,
            budget_hits: budget_hits[l],
        };
    }
    result
}
