//! The plain structs C fills and reads (the motor, the config, a measurement, a decision,
//! an error) and the opaque storage of a controller.

use crate::*;

/// Parameters of the motor and inverter, SI units (spec §1; paper Table 1). The
/// controller's model of the motor; fill with `pmsm_fcs_motor_paper` or by hand.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct PmsmFcsMotorParams {
    /// Stator resistance [ohm].
    pub rs: f64,
    /// d-axis inductance [H].
    pub ld: f64,
    /// q-axis inductance [H].
    pub lq: f64,
    /// Permanent-magnet flux linkage [Wb].
    pub psi_f: f64,
    /// Pole pairs, 1 to 10000.
    pub p: u32,
    /// Rotor inertia [kg m^2].
    pub j: f64,
    /// Viscous friction [N m s], >= 0.
    pub b: f64,
    /// DC-link voltage [V].
    pub vdc: f64,
    /// Limit on |i_d| and |i_q| [A] (paper eq. 9).
    pub i_max: f64,
}

/// How the controller searches. Always start from `pmsm_fcs_config_default` (it sets
/// `size` and a default for every field, including fields later versions add), then
/// change what you need.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct PmsmFcsConfig {
    /// `sizeof(PmsmFcsConfig)`, set by `pmsm_fcs_config_default`.
    pub size: u32,
    /// One of `PMSM_FCS_STRATEGY_*` (default IM).
    pub strategy: u32,
    /// Prediction horizon; 0 (the default) takes the strategy's default: single 1,
    /// full 2, im 2, bnb 3, sphere 5.
    pub horizon: u32,
    /// One of `PMSM_FCS_IM_COST_*` (default TERMINAL); used by IM only.
    pub im_cost: u32,
    /// One of `PMSM_FCS_COST_*` (default L1, the paper's).
    pub cost: u32,
    /// Sphere decoding's node budget in stage-cost evaluations per decision: past it the
    /// best sequence found is applied and the decision has `budget_hit`. 0 (the default)
    /// takes `PMSM_FCS_DEFAULT_NODE_BUDGET`; otherwise at least 9 x horizon. The other
    /// strategies ignore it: any value is accepted for them and changes nothing.
    pub node_budget: u32,
    /// Sphere decoding's beam: the nodes per level of a beam whose best sequence is the
    /// search's first radius, 0 (the default: no beam) to `PMSM_FCS_MAX_BEAM_WIDTH`; its
    /// evaluations count in `node_budget` (spec, "Sphere decoding: beam"). The other
    /// strategies ignore it: any value is accepted for them and changes nothing.
    pub beam_width: u32,
    /// Sphere decoding with Geyer and Quevedo's bound as well (the relaxed problem's
    /// cost-to-go; spec, "Sphere decoding: bounds and certificate"): 0 (the default: off)
    /// or 1 (on); it applies with `PMSM_FCS_COST_L2` and `lambda_sw > 0` and saves
    /// evaluations, not time (docs/sphere-decoding.md). The other strategies ignore it: any
    /// value is accepted for them and changes nothing.
    pub relaxed_bound: u32,
    /// Control period [s] (default 30e-6).
    pub ts: f64,
    /// Weight of the switching effort per leg transition, >= 0 (default 0, spec §4).
    pub lambda_sw: f64,
    /// Extra fraction of a period in the rotation angle of each horizon step, in [0, 1]
    /// (default 0, spec §3).
    pub angle_offset: f64,
}

/// What the controller gets at sample instant k.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct PmsmFcsMeasurement {
    /// Measured d- and q-axis currents at k [A].
    pub i_d: f64,
    pub i_q: f64,
    /// Electrical angle [rad] and speed [rad/s] at k.
    pub theta_e: f64,
    pub w_e: f64,
    /// Current references [A].
    pub i_d_ref: f64,
    pub i_q_ref: f64,
    /// `u(k)`: the state chosen at k-1, applied during [k, k+1); 0..7.
    pub applied: u32,
}

/// The outcome of one decision (spec §5).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct PmsmFcsDecision {
    /// The state to apply from the next period on, 0..7 (spec §2 order; see
    /// `pmsm_fcs_state_legs`).
    pub state: u32,
    /// Number of levels: the entries of `evaluations` in use.
    pub horizon: u32,
    /// The objective the strategy minimised at `state`; +inf when `limited` or `fault`.
    pub cost: f64,
    /// Predictions plus stage costs made at each level; entries past `horizon` are 0.
    pub evaluations: [u32; PMSM_FCS_MAX_HORIZON],
    /// The entries of `sequence` in use: `horizon` for sphere decoding (1 when `limited`
    /// or `fault`), else 1.
    pub sequence_len: u32,
    /// `sequence[0..sequence_len]`: the sequence whose first state is `state`. Sphere
    /// decoding gives its optimal sequence (feed it to the next period's
    /// `pmsm_fcs_decide_warm` as `previous`); the other strategies, and a `limited` or
    /// `fault` decision, give `state` alone. Entries past `sequence_len` are 0.
    pub sequence: [u8; PMSM_FCS_MAX_HORIZON],
    /// Every candidate broke the current limit: the level-1 state with the smallest
    /// predicted |i|^2 was chosen instead (spec §4).
    pub limited: bool,
    /// A measurement or reference was not finite (nothing evaluated; the zero vector with
    /// the fewest transitions from `applied`), or the call failed (then `state` is 0).
    pub fault: bool,
    /// Sphere decoding stopped at its node budget and applied the best sequence found,
    /// which may not be the optimum. Always false for the other strategies.
    pub budget_hit: bool,
    /// A lower bound on the optimum: `cost` when the search finished, else the least bound
    /// of the nodes it left unexplored; `lower_bound <= optimum <= cost`.
    pub lower_bound: f64,
    /// `(cost - lower_bound) / cost`: 0 when proven optimal, +inf when the budget stopped
    /// the search before any feasible sequence was found.
    pub gap: f64,
}

/// A detailed error: the code, and a NUL-terminated message naming the argument, its value
/// and what is allowed (for example `ld = -1.0 is not allowed: expected a finite number >
/// 0`). Functions that take a `PmsmFcsError *` accept NULL.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct PmsmFcsError {
    pub code: PmsmFcsStatus,
    pub message: [c_char; PMSM_FCS_MESSAGE_CAPACITY],
}

/// Storage for one current controller: declare it (stack, static, work vector) and pass
/// it to `pmsm_fcs_controller_init`. Its contents are private. Once initialised it is
/// read-only: one controller may serve any number of drives and threads.
///
/// Lifetime: `pmsm_fcs_controller_init` starts it (again: a re-init replaces it), then any
/// number of decisions; `pmsm_fcs_controller_clear` ends it and must come before the memory
/// is freed or reused, and after every thread's last decision. The library recognises an
/// initialised controller by a marker in the storage: it cannot tell a live controller from
/// a copy of one's bytes or from freed memory that still holds them, so a controller must
/// not be copied byte-wise to another place and used there, and memory that held one must be
/// cleared before it is given back.
#[repr(C)]
pub struct PmsmFcsController {
    pub opaque: [u64; 256],
}

const _: () = assert!(size_of::<PmsmFcsController>() == PMSM_FCS_CONTROLLER_SIZE);
const _: () = assert!(align_of::<PmsmFcsController>() == PMSM_FCS_ALIGN);
