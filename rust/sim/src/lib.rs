//! Closed-loop simulation of FCS-MPC PMSM drives, fast enough to sweep.
//!
//! The loop of `pmsm_fcs.simulation` (measure, speed loop every `speed_divider` periods,
//! decide with the state the inverter holds, log, integrate with that state held) in Rust,
//! using [`pmsm_fcs_core::Controller`], [`pmsm_fcs_core::SpeedPi`] and
//! [`pmsm_fcs_core::Eso`] directly, over the plant of SPEC 7 (paper eq. 1-3). The schemes
//! and the operation order follow the Python plant and loop, so that a run here and
//! `pmsm_fcs.simulation.run` give the same switching sequence and the same currents to
//! rounding (the Python tests in `tests/test_engine.py` hold them to that).
//!
//! One drive: [`simulate`] writes per-period arrays into caller-owned slices ([`Trace`])
//! and allocates nothing per period. A batch: [`simulate_batch`] runs B drives on a few
//! threads, [`LANES`] drives at a time in lock-step per thread (their RK4 chains overlap in
//! the CPU); each drive still gets exactly the result of a lone run.
//! No Python here: the bindings live in `rust/python/src/sim.rs`.

mod batch;
mod closed_loop;
mod expm;
mod plant;
mod rk4;
mod sensors;
pub mod transforms;

pub use batch::{simulate_batch, LANES};
pub use closed_loop::{simulate, Drive, Finish, Inputs, SpeedLoop, Trace};
pub use plant::{py_mod, Plant, PlantState};
pub use sensors::{measure, Sensors, NOISE_COLUMNS};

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
