//! Closed-loop simulation of FCS-MPC PMSM drives, fast enough to sweep.
//!
//! The project's only plant and only closed loop (measure, speed loop every
//! `speed_divider` periods, decide with the state the inverter holds, log, integrate with
//! that state held), using [`pmsm_fcs_core::Controller`], [`pmsm_fcs_core::SpeedPi`] and
//! [`pmsm_fcs_core::Eso`] directly, over the plant of spec §7 (paper eq. 1-3). This crate
//! defines the simulation's arithmetic; the plain-Python oracle under `tests/oracle`
//! follows it operation for operation, and the Python tests check the plant against an
//! independent high-accuracy solver and the energy balance.
//!
//! One drive: [`simulate`] writes per-period arrays into caller-owned slices ([`Trace`])
//! and allocates nothing per period. A batch: [`BatchRun`] (or [`simulate_batch`] in one
//! go) runs B drives on a few threads, [`LANES`] drives at a time in lock-step per thread
//! (their RK4 chains overlap in the CPU), in chunks of periods if wanted; each drive still
//! gets exactly the result of a lone run. The loop checks the state it computes and stops
//! with [`SimError::Diverged`] when it becomes non-finite.
//! No Python here: the bindings live in `rust/python/src/sim.rs` and `plant.rs`.

mod batch;
mod closed_loop;
mod control;
pub mod envs;
mod expm;
mod fine;
mod held;
mod inverter;
mod plant;
mod references;
mod rig;
mod rk4;
mod sensors;
mod speed_loop;
mod state;
pub mod transforms;

pub use batch::{simulate_batch, BatchRun, LANES};
pub use closed_loop::{check, simulate, Drive, DriveState, Finish, Inputs, Trace};
pub use control::Control;
pub use fine::{centred, replay, Logged};
pub use inverter::{Gates, Legs, Period, MAX_TOGGLES};
pub use plant::{py_mod, torque, voltages_ab, Plant, PlantState, DEFAULT_SUBSTEPS, MAX_SUBSTEPS};
pub use references::{default_i_q_limit, mtpa_i_d, DAxis};
pub use rig::{Adc, Encoder, EncoderState};
pub use sensors::{measure, Sensors, NOISE_COLUMNS};
pub use speed_loop::{
    EsoGains, SpeedLoop, SpeedLoopKind, DEFAULT_SPEED_DIVIDER, ESO_PRESETS, SPEED_LOOPS,
};

/// Upper bound of the periods of one run: 2^30, about 9 hours of drive time at 30 us.
/// The logged arrays take about 100 bytes a period, so a longer run would not fit in the
/// memory of a workstation anyway; this bound makes it a clear error up front.
pub const MAX_PERIODS: usize = 1 << 30;

use core::fmt;
use pmsm_fcs_core::Error;

/// Everything that can be wrong with a simulation's inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SimError {
    /// A parameter the core checks (motor, sample time, substeps, speed loop, ...).
    Core(Error),
    /// An array whose length is not the run's.
    Length {
        name: &'static str,
        len: usize,
        expected: usize,
    },
    /// A non-finite value in an input array.
    NonFinite {
        name: &'static str,
        index: usize,
        value: f64,
    },
    /// A run of zero periods, or a batch of zero drives.
    Empty,
    /// The plant state became non-finite in period `period`: the inputs drove it far
    /// outside any physical drive.
    Diverged {
        period: usize,
        /// The first non-finite quantity after the period (`i_d`, `i_q`, `w_m`,
        /// `theta_e`) and its value.
        quantity: &'static str,
        value: f64,
        /// The state at the start of the period and the inputs of the period.
        from: PlantState,
        applied: u8,
        t_load: f64,
        w_ref: f64,
        i_q_ref: f64,
    },
    /// A worker thread panicked (a bug, never an input's fault).
    WorkerFailed,
}

impl From<Error> for SimError {
    fn from(e: Error) -> Self {
        SimError::Core(e)
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SimError::Core(e) => e.fmt(f),
            SimError::Length {
                name,
                len,
                expected,
            } => write!(
                f,
                "{name} has length {len}, not allowed: expected {expected} (one per period)"
            ),
            SimError::NonFinite { name, index, value } => write!(
                f,
                "{name}[{index}] = {value:?} is not allowed: every value must be finite"
            ),
            SimError::Diverged {
                period,
                quantity,
                value,
                from,
                applied,
                t_load,
                w_ref,
                i_q_ref,
            } => write!(
                f,
                "t_load[{period}] = {t_load:?}, w_ref[{period}] = {w_ref:?} and iq* = \
                 {i_q_ref:?} with state {applied} applied, from i_d = {:?}, i_q = {:?}, \
                 w_m = {:?}, theta_e = {:?}, are not allowed: in period {period} they drive \
                 the plant state to {quantity} = {value:?}, far outside any physical drive \
                 (check the load, the references and the initial state); the run stops there",
                from.i_d, from.i_q, from.w_m, from.theta_e
            ),
            SimError::Empty => write!(
                f,
                "the run is empty: expected at least one period and one drive"
            ),
            SimError::WorkerFailed => {
                write!(f, "a simulation thread failed (a bug: please report it)")
            }
        }
    }
}

impl std::error::Error for SimError {}
