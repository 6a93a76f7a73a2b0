//! The plant's state (spec §7), a type of its own so that the plant (`plant.rs`) and its
//! integrator (`rk4.rs`) both use it without using each other: the plant uses the
//! integrator, the integrator only the state.

/// The plant's state at a sample instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState {
    /// dq currents [A].
    pub i_d: f64,
    pub i_q: f64,
    /// Mechanical speed [rad/s].
    pub w_m: f64,
    /// Electrical angle [rad].
    pub theta_e: f64,
}
