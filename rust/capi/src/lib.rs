//! The C ABI of pmsm-fcs: the core's controller, speed PI and ESO, callable from C.
//!
//! Everything lives in memory the caller provides (a `PmsmFcsController` on the stack, in
//! a static or inside a PLECS/Simulink work vector); nothing here allocates. Every exported
//! function checks its pointers, returns a status code (`PMSM_FCS_OK` or a
//! `PMSM_FCS_ERR_*`), and cannot unwind into C: the core is panic-free, and with the `std`
//! feature (the default) each body also runs under `catch_unwind`, so a panic would come
//! back as `PMSM_FCS_ERR_INTERNAL`. `include/pmsm_fcs.h` is generated from this file by
//! cbindgen (`rust/capi/cbindgen.toml`); the test `tests/header.rs` fails when it is out of
//! date, and `PMSM_FCS_WRITE_HEADER=1 cargo test -p pmsm-fcs-capi --test header`
//! regenerates it.
//!
//! The decisions are the core's, unchanged: for the same inputs `pmsm_fcs_decide` gives the
//! same state, cost bits, counts and flags as `pmsm_fcs.Controller.decide` in Python
//! (`tests/c/test_capi.c` checks it on every strategy and horizon).
#![cfg_attr(not(feature = "std"), no_std)]
// Every function takes raw pointers from C; each one says what it needs under "Safety".
#![allow(clippy::missing_safety_doc)]

mod message;
mod speed;
mod version;

pub use speed::*;
pub use version::*;

use core::ffi::c_char;
use core::mem::{align_of, size_of};
use message::{write_message, Message, COST_ALLOWED, STRATEGY_ALLOWED};
use pmsm_fcs_core as core_;
use pmsm_fcs_core::{ControllerConfig, Cost, ImCost, Measurement, MotorParams, Strategy};

// -- status codes ---------------------------------------------------------------------------

/// What every fallible function returns: `PMSM_FCS_OK` or one of `PMSM_FCS_ERR_*`.
pub type PmsmFcsStatus = i32;

/// Success.
pub const PMSM_FCS_OK: PmsmFcsStatus = 0;
/// A pointer argument was NULL.
pub const PMSM_FCS_ERR_NULL: PmsmFcsStatus = 1;
/// A pointer to caller memory is not aligned to `PMSM_FCS_ALIGN` bytes.
pub const PMSM_FCS_ERR_ALIGNMENT: PmsmFcsStatus = 2;
/// The controller (or PI, or ESO) was never initialised, or its last init failed.
pub const PMSM_FCS_ERR_NOT_INITIALIZED: PmsmFcsStatus = 3;
/// A real-valued parameter, or the pole pairs, outside its allowed range.
pub const PMSM_FCS_ERR_PARAMETER: PmsmFcsStatus = 4;
/// A horizon the strategy does not accept.
pub const PMSM_FCS_ERR_HORIZON: PmsmFcsStatus = 5;
/// A switching-state index outside 0..7 (`applied`, or an entry of a warm start's
/// `previous`).
pub const PMSM_FCS_ERR_STATE_INDEX: PmsmFcsStatus = 6;
/// `strategy` is not one of `PMSM_FCS_STRATEGY_*`.
pub const PMSM_FCS_ERR_STRATEGY: PmsmFcsStatus = 7;
/// `im_cost` is not one of `PMSM_FCS_IM_COST_*`.
pub const PMSM_FCS_ERR_IM_COST: PmsmFcsStatus = 8;
/// `cost` is not one of `PMSM_FCS_COST_*` this build supports.
pub const PMSM_FCS_ERR_COST: PmsmFcsStatus = 9;
/// `PmsmFcsConfig.size` is not `sizeof(PmsmFcsConfig)`: the struct was not filled by
/// `pmsm_fcs_config_default`, or the header and the library differ.
pub const PMSM_FCS_ERR_CONFIG_SIZE: PmsmFcsStatus = 10;
/// A panic was caught inside the library (a bug: please report it).
pub const PMSM_FCS_ERR_INTERNAL: PmsmFcsStatus = 99;

// -- options --------------------------------------------------------------------------------

/// One-step prediction of the 8 states (horizon 1).
pub const PMSM_FCS_STRATEGY_SINGLE: u32 = 0;
/// Exhaustive enumeration of the 8^N sequences (horizon 1 to 4).
pub const PMSM_FCS_STRATEGY_FULL: u32 = 1;
/// The paper's improved multi-step search (horizon 2 to 4).
pub const PMSM_FCS_STRATEGY_IM: u32 = 2;
/// Branch and bound: exactly the decision of FULL (horizon 1 to 6).
pub const PMSM_FCS_STRATEGY_BNB: u32 = 3;
/// Sphere decoding (Geyer and Quevedo 2014): the decision of FULL up to horizon 10 (1 to
/// 10), within `PmsmFcsConfig.node_budget`; warm-started by `pmsm_fcs_decide_warm`.
pub const PMSM_FCS_STRATEGY_SPHERE: u32 = 4;

/// IM compares the last level's stage cost only (paper eq. 19-21), the default.
pub const PMSM_FCS_IM_COST_TERMINAL: u32 = 0;
/// IM compares the stage costs summed along the path.
pub const PMSM_FCS_IM_COST_ACCUMULATED: u32 = 1;

/// The stage cost's error measure `|id* - id| + |iq* - iq|`, the paper's (eq. 8, 12; spec
/// §4), the default.
pub const PMSM_FCS_COST_L1: u32 = 0;
/// The squared error `(id* - id)^2 + (iq* - iq)^2` (Geyer and Quevedo 2014), sphere
/// decoding's natural cost. Either cost adds `lambda_sw` per leg transition and keeps the
/// current limit.
pub const PMSM_FCS_COST_L2: u32 = 1;

/// Longest horizon of any strategy (sphere decoding's): the length of
/// `PmsmFcsDecision.evaluations` and `.sequence`.
pub const PMSM_FCS_MAX_HORIZON: usize = 10;
/// Sphere decoding's node budget when `PmsmFcsConfig.node_budget` is 0: stage-cost
/// evaluations per decision (about 25 us at horizon 10 on the project's bench machine).
pub const PMSM_FCS_DEFAULT_NODE_BUDGET: u32 = 4000;
/// Version of this ABI; it changes whenever a struct's layout or a signature changes
/// (2: sphere decoding, the cost option L1/L2, `node_budget`, the decision's sequence).
pub const PMSM_FCS_ABI_VERSION: u32 = 2;
/// Capacity of `PmsmFcsError.message`, its terminating NUL included.
pub const PMSM_FCS_MESSAGE_CAPACITY: usize = 192;

/// Bytes of a `PmsmFcsController` (`sizeof`), with room for later versions of the core.
pub const PMSM_FCS_CONTROLLER_SIZE: usize = 2048;
/// Bytes of a `PmsmFcsSpeedPi`.
pub const PMSM_FCS_SPEED_PI_SIZE: usize = 96;
/// Bytes of a `PmsmFcsEso`.
pub const PMSM_FCS_ESO_SIZE: usize = 128;
/// Alignment every `PmsmFcsController`, `PmsmFcsSpeedPi` and `PmsmFcsEso` needs (a
/// declared object of the type has it; raw byte buffers must be aligned by hand).
pub const PMSM_FCS_ALIGN: usize = 8;

const _: () = assert!(PMSM_FCS_MAX_HORIZON == core_::MAX_HORIZON);
const _: () = assert!(PMSM_FCS_DEFAULT_NODE_BUDGET == core_::DEFAULT_NODE_BUDGET);

/// The C code of each strategy, in the core's order (`Strategy::ALL`).
pub(crate) const STRATEGY_CODES: [(u32, Strategy); 5] = [
    (PMSM_FCS_STRATEGY_SINGLE, Strategy::Single),
    (PMSM_FCS_STRATEGY_FULL, Strategy::Full),
    (PMSM_FCS_STRATEGY_IM, Strategy::Im),
    (PMSM_FCS_STRATEGY_BNB, Strategy::Bnb),
    (PMSM_FCS_STRATEGY_SPHERE, Strategy::Sphere),
];
/// The C code of each cost, in the core's order (`Cost::ALL`).
pub(crate) const COST_CODES: [(u32, Cost); 2] =
    [(PMSM_FCS_COST_L1, Cost::L1), (PMSM_FCS_COST_L2, Cost::L2)];

// -- plain structs ----------------------------------------------------------------------------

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
    /// strategies ignore it.
    pub node_budget: u32,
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
#[repr(C)]
pub struct PmsmFcsController {
    pub opaque: [u64; 256],
}

const _: () = assert!(size_of::<PmsmFcsController>() == PMSM_FCS_CONTROLLER_SIZE);
const _: () = assert!(align_of::<PmsmFcsController>() == PMSM_FCS_ALIGN);

// -- what the opaque storage holds --------------------------------------------------------------

/// Marks storage that an init filled; a failed init clears it.
pub(crate) const CONTROLLER_MAGIC: u64 = u64::from_le_bytes(*b"PMSMCTRL");

#[repr(C)]
struct ControllerSlot {
    magic: u64,
    inner: core_::Controller,
}

const _: () = assert!(size_of::<ControllerSlot>() <= PMSM_FCS_CONTROLLER_SIZE);
const _: () = assert!(align_of::<ControllerSlot>() <= PMSM_FCS_ALIGN);

// -- guards ---------------------------------------------------------------------------------

/// Runs `f`, turning a panic into `PMSM_FCS_ERR_INTERNAL` (with std; without std the core's
/// freedom from panics, tested by proptest, is what holds).
#[inline(always)]
pub(crate) fn guard(f: impl FnOnce() -> PmsmFcsStatus) -> PmsmFcsStatus {
    #[cfg(feature = "std")]
    {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or(PMSM_FCS_ERR_INTERNAL)
    }
    #[cfg(not(feature = "std"))]
    {
        f()
    }
}

/// Records `code` and `message` in `err` when it is not NULL; returns `code`.
pub(crate) unsafe fn fail(
    err: *mut PmsmFcsError,
    code: PmsmFcsStatus,
    message: Message,
) -> PmsmFcsStatus {
    if let Some(e) = err.as_mut() {
        e.code = code;
        write_message(&mut e.message, &message);
    }
    code
}

/// Records success in `err` when it is not NULL.
pub(crate) unsafe fn succeed(err: *mut PmsmFcsError) -> PmsmFcsStatus {
    if let Some(e) = err.as_mut() {
        e.code = PMSM_FCS_OK;
        e.message[0] = 0;
    }
    PMSM_FCS_OK
}

/// A status code and what to say about it.
pub(crate) type Failure = (PmsmFcsStatus, Message);

/// Checks that `ptr` may hold a `T` of ours: not NULL, aligned.
pub(crate) fn check_storage<T>(ptr: *const T, name: &'static str) -> Result<(), Failure> {
    if ptr.is_null() {
        return Err((PMSM_FCS_ERR_NULL, Message::Null(name)));
    }
    if !(ptr as usize).is_multiple_of(PMSM_FCS_ALIGN) {
        return Err((
            PMSM_FCS_ERR_ALIGNMENT,
            Message::Alignment(name, ptr as usize),
        ));
    }
    Ok(())
}

/// The core's error as a status code and message.
pub(crate) fn core_error(e: core_::Error) -> Failure {
    let code = match e {
        core_::Error::Parameter { .. } => PMSM_FCS_ERR_PARAMETER,
        core_::Error::Horizon { .. } => PMSM_FCS_ERR_HORIZON,
        core_::Error::StateIndex { .. } => PMSM_FCS_ERR_STATE_INDEX,
    };
    (code, Message::Core(e))
}

/// The motor parameters, validated as the Python surface validates them (pole pairs 1 to
/// 10000, then the core's checks).
pub(crate) unsafe fn read_motor(motor: *const PmsmFcsMotorParams) -> Result<MotorParams, Failure> {
    let Some(m) = motor.as_ref() else {
        return Err((PMSM_FCS_ERR_NULL, Message::Null("motor")));
    };
    if !(1..=10_000).contains(&m.p) {
        return Err((
            PMSM_FCS_ERR_PARAMETER,
            Message::Unsigned("p", m.p, "an integer from 1 to 10000"),
        ));
    }
    let params = MotorParams {
        rs: m.rs,
        ld: m.ld,
        lq: m.lq,
        psi_f: m.psi_f,
        p: m.p,
        j: m.j,
        b: m.b,
        vdc: m.vdc,
        i_max: m.i_max,
    };
    params.validate().map_err(core_error)?;
    Ok(params)
}

fn read_config(c: &PmsmFcsConfig) -> Result<ControllerConfig, Failure> {
    if c.size as usize != size_of::<PmsmFcsConfig>() {
        return Err((
            PMSM_FCS_ERR_CONFIG_SIZE,
            Message::ConfigSize(c.size, size_of::<PmsmFcsConfig>()),
        ));
    }
    let Some(&(_, strategy)) = STRATEGY_CODES.iter().find(|(code, _)| *code == c.strategy) else {
        return Err((
            PMSM_FCS_ERR_STRATEGY,
            Message::Unsigned("strategy", c.strategy, STRATEGY_ALLOWED),
        ));
    };
    let im_cost = match c.im_cost {
        PMSM_FCS_IM_COST_TERMINAL => ImCost::Terminal,
        PMSM_FCS_IM_COST_ACCUMULATED => ImCost::Accumulated,
        other => {
            return Err((
                PMSM_FCS_ERR_IM_COST,
                Message::Unsigned(
                    "im_cost",
                    other,
                    "PMSM_FCS_IM_COST_TERMINAL (0) or _ACCUMULATED (1)",
                ),
            ))
        }
    };
    let Some(&(_, cost)) = COST_CODES.iter().find(|(code, _)| *code == c.cost) else {
        return Err((
            PMSM_FCS_ERR_COST,
            Message::Unsigned("cost", c.cost, COST_ALLOWED),
        ));
    };
    let horizon = if c.horizon == 0 {
        strategy.default_horizon()
    } else {
        c.horizon as usize
    };
    let node_budget = match c.node_budget {
        0 => core_::DEFAULT_NODE_BUDGET,
        b => b,
    };
    Ok(ControllerConfig {
        ts: c.ts,
        strategy,
        horizon,
        lambda_sw: c.lambda_sw,
        im_cost,
        cost,
        angle_offset: c.angle_offset,
        node_budget,
    })
}

// -- defaults -------------------------------------------------------------------------------

/// Fills `motor` with the paper's motor (Table 1) with `b = 0` and `i_max = 10 A`.
///
/// # Safety
/// `motor` is NULL or points to writable memory for a `PmsmFcsMotorParams`.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_motor_paper(motor: *mut PmsmFcsMotorParams) -> PmsmFcsStatus {
    guard(|| {
        let Some(out) = motor.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        let m = MotorParams::paper();
        *out = PmsmFcsMotorParams {
            rs: m.rs,
            ld: m.ld,
            lq: m.lq,
            psi_f: m.psi_f,
            p: m.p,
            j: m.j,
            b: m.b,
            vdc: m.vdc,
            i_max: m.i_max,
        };
        PMSM_FCS_OK
    })
}

/// Fills `config` with the defaults (the Python `Controller`'s): IM, the strategy's default
/// horizon, `ts = 30 us`, `lambda_sw = 0`, terminal IM cost, the L1 cost (the paper's),
/// `angle_offset = 0`, the default node budget (0), and `size = sizeof(PmsmFcsConfig)`.
///
/// # Safety
/// `config` is NULL or points to writable memory for a `PmsmFcsConfig`.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_config_default(config: *mut PmsmFcsConfig) -> PmsmFcsStatus {
    guard(|| {
        let Some(out) = config.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        *out = PmsmFcsConfig {
            size: size_of::<PmsmFcsConfig>() as u32,
            strategy: PMSM_FCS_STRATEGY_IM,
            horizon: 0,
            im_cost: PMSM_FCS_IM_COST_TERMINAL,
            cost: PMSM_FCS_COST_L1,
            node_budget: 0,
            ts: 30e-6,
            lambda_sw: 0.0,
            angle_offset: 0.0,
        };
        PMSM_FCS_OK
    })
}

// -- the controller ---------------------------------------------------------------------------

/// Validates `motor` and `config` and builds the controller in `ctrl` (no allocation).
/// On failure `ctrl` is marked uninitialised (a later decide returns
/// `PMSM_FCS_ERR_NOT_INITIALIZED`) and `err`, if not NULL, names what was wrong.
///
/// # Safety
/// `ctrl` points to a writable `PmsmFcsController` (or is NULL); `motor` and `config` to
/// readable structs (or NULL); `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_controller_init(
    ctrl: *mut PmsmFcsController,
    motor: *const PmsmFcsMotorParams,
    config: *const PmsmFcsConfig,
    err: *mut PmsmFcsError,
) -> PmsmFcsStatus {
    guard(|| {
        if let Err((code, m)) = check_storage(ctrl, "ctrl") {
            return fail(err, code, m);
        }
        let slot = ctrl.cast::<ControllerSlot>();
        // Invalid until everything below succeeds.
        core::ptr::addr_of_mut!((*slot).magic).write(0);
        let built = (|| {
            let motor = read_motor(motor)?;
            let Some(config) = config.as_ref() else {
                return Err((PMSM_FCS_ERR_NULL, Message::Null("config")));
            };
            let config = read_config(config)?;
            core_::Controller::new(motor, config).map_err(|e| match e {
                // The core's bound, said in the C API's terms (0 takes the default, so a
                // rejected budget is the caller's own non-zero value).
                core_::Error::Parameter {
                    name: "node_budget",
                    ..
                } => (
                    PMSM_FCS_ERR_PARAMETER,
                    Message::NodeBudget(config.node_budget, 9 * config.horizon as u32),
                ),
                e => core_error(e),
            })
        })();
        match built {
            Ok(inner) => {
                slot.write(ControllerSlot {
                    magic: CONTROLLER_MAGIC,
                    inner,
                });
                succeed(err)
            }
            Err((code, message)) => fail(err, code, message),
        }
    })
}

unsafe fn controller<'a>(
    ctrl: *const PmsmFcsController,
) -> Result<&'a core_::Controller, PmsmFcsStatus> {
    check_storage(ctrl, "ctrl").map_err(|f| f.0)?;
    // The marker first, as plain bytes: only storage an init filled is read as a controller.
    if ctrl.cast::<u64>().read() != CONTROLLER_MAGIC {
        return Err(PMSM_FCS_ERR_NOT_INITIALIZED);
    }
    Ok(&(*ctrl.cast::<ControllerSlot>()).inner)
}

/// The decision written when a call fails: state 0 (a zero vector), flagged `fault`, so
/// that a caller that ignores the status still applies a harmless vector.
const FAILED: PmsmFcsDecision = PmsmFcsDecision {
    state: 0,
    horizon: 0,
    cost: f64::INFINITY,
    evaluations: [0; PMSM_FCS_MAX_HORIZON],
    sequence_len: 1,
    sequence: [0; PMSM_FCS_MAX_HORIZON],
    limited: false,
    fault: true,
    budget_hit: false,
};

/// The body of both decide calls: `previous` is the warm start (empty: none);
/// `previous_ok` is false when an entry of the caller's warm start past those in
/// `previous` is not a state (reported after `applied`, in the core's order).
unsafe fn decide_into(
    ctrl: *const PmsmFcsController,
    m: *const PmsmFcsMeasurement,
    previous: &[u8],
    previous_ok: bool,
    out: &mut PmsmFcsDecision,
) -> PmsmFcsStatus {
    *out = FAILED;
    let inner = match controller(ctrl) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let Some(m) = m.as_ref() else {
        return PMSM_FCS_ERR_NULL;
    };
    if m.applied >= 8 || !previous_ok {
        return PMSM_FCS_ERR_STATE_INDEX;
    }
    let measurement = Measurement {
        i_d: m.i_d,
        i_q: m.i_q,
        theta_e: m.theta_e,
        w_e: m.w_e,
        i_d_ref: m.i_d_ref,
        i_q_ref: m.i_q_ref,
        applied: m.applied as u8,
    };
    // decide_with with no warm start is decide (the Python binding calls it the same way).
    match inner.decide_with(&measurement, previous) {
        Ok(o) => {
            let d = o.decision;
            *out = PmsmFcsDecision {
                state: d.state as u32,
                horizon: d.horizon as u32,
                cost: d.cost,
                evaluations: d.evaluations,
                sequence_len: o.sequence_len as u32,
                sequence: o.sequence,
                limited: d.limited,
                fault: d.fault,
                budget_hit: o.budget_hit,
            };
            PMSM_FCS_OK
        }
        Err(e) => core_error(e).0,
    }
}

/// One decision at sample instant k: call it once per control period. Fails only for a
/// NULL or uninitialised argument or an `applied` outside 0..7; a non-finite measurement
/// gives `PMSM_FCS_OK` and a decision flagged `fault`. On failure `*out` (if `out` is not
/// NULL) holds state 0 flagged `fault`. Sphere decoding runs without a warm start here
/// (`pmsm_fcs_decide_warm`).
///
/// # Safety
/// `ctrl` points to a `PmsmFcsController` (or is NULL), `m` to a readable measurement (or
/// NULL), `out` to a writable decision (or NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_decide(
    ctrl: *const PmsmFcsController,
    m: *const PmsmFcsMeasurement,
    out: *mut PmsmFcsDecision,
) -> PmsmFcsStatus {
    guard(|| {
        let Some(out) = out.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        decide_into(ctrl, m, &[], true, out)
    })
}

/// One decision with sphere decoding's warm start: `previous[0..n_previous]` is the
/// `sequence` of the previous period's decision (its first state is `m->applied`); the
/// decoder shifts it by one step and repeats its last state, which sets the first search
/// radius (the decision is the same as without it unless the node budget is hit; the
/// counts differ). `previous = NULL, n_previous = 0`, or fewer than two states: no warm
/// start. The other strategies ignore `previous`. The controller keeps nothing between
/// calls: the caller holds the sequence, and may pass the last decision's own
/// (`pmsm_fcs_decide_warm(ctrl, &m, d.sequence, d.sequence_len, &d)`: `previous` is read
/// before `*out` is written). Fails as `pmsm_fcs_decide` does, and with
/// `PMSM_FCS_ERR_NULL` for `previous = NULL` with `n_previous > 0` and
/// `PMSM_FCS_ERR_STATE_INDEX` for an entry outside 0..7.
///
/// # Safety
/// As `pmsm_fcs_decide`; `previous` is NULL or points to `n_previous` readable bytes
/// (which may lie inside `*out`).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_decide_warm(
    ctrl: *const PmsmFcsController,
    m: *const PmsmFcsMeasurement,
    previous: *const u8,
    n_previous: usize,
    out: *mut PmsmFcsDecision,
) -> PmsmFcsStatus {
    guard(|| {
        // Copied before `out` is touched, since it may point into `*out`. Only the first
        // horizon + 1 entries can matter (the shift drops one), as in the Python binding;
        // every entry is checked.
        let mut copy = [0u8; PMSM_FCS_MAX_HORIZON + 1];
        let mut used = 0;
        let mut all_states = true;
        if n_previous > 0 && !previous.is_null() {
            for k in 0..n_previous {
                let u = previous.add(k).read();
                all_states &= u < 8;
                if k < copy.len() {
                    copy[k] = u;
                    used = k + 1;
                }
            }
        }
        let Some(out) = out.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        if n_previous > 0 && previous.is_null() {
            *out = FAILED;
            return PMSM_FCS_ERR_NULL;
        }
        decide_into(ctrl, m, &copy[..used], all_states, out)
    })
}

/// The horizon the controller was built with (the strategy's default when the config said
/// 0), in `*horizon`.
///
/// # Safety
/// `ctrl` points to a `PmsmFcsController` (or is NULL), `horizon` is writable (or NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_controller_horizon(
    ctrl: *const PmsmFcsController,
    horizon: *mut u32,
) -> PmsmFcsStatus {
    guard(|| {
        let inner = match controller(ctrl) {
            Ok(c) => c,
            Err(code) => return code,
        };
        let Some(out) = horizon.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        *out = inner.config().horizon as u32;
        PMSM_FCS_OK
    })
}

// -- small helpers ------------------------------------------------------------------------------

/// The legs of switching state `state` (spec §2) as bits: bit 0 phase a, bit 1 phase b,
/// bit 2 phase c (1: upper switch on). V0 000, V1 100, V2 110, V3 010, V4 011, V5 001,
/// V6 101, V7 111 in (a, b, c) order.
///
/// # Safety
/// `legs` is writable (or NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_state_legs(state: u32, legs: *mut u32) -> PmsmFcsStatus {
    guard(|| {
        let Some(out) = legs.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        let Some(s) = core_::switching::STATES.get(state as usize) else {
            return PMSM_FCS_ERR_STATE_INDEX;
        };
        *out = s[0] as u32 | (s[1] as u32) << 1 | (s[2] as u32) << 2;
        PMSM_FCS_OK
    })
}

/// A static, NUL-terminated description of a status code (never NULL; unknown codes get
/// "unknown status code"). For the argument and value that were wrong, pass a
/// `PmsmFcsError` to the init functions.
#[no_mangle]
pub extern "C" fn pmsm_fcs_error_message(code: PmsmFcsStatus) -> *const c_char {
    message::static_message(code).as_ptr()
}

/// `sizeof(PmsmFcsController)`, for callers that allocate raw storage (ctypes, tools).
#[no_mangle]
pub extern "C" fn pmsm_fcs_controller_size() -> usize {
    size_of::<PmsmFcsController>()
}

/// The alignment that storage for a controller, PI or ESO needs.
#[no_mangle]
pub extern "C" fn pmsm_fcs_align() -> usize {
    PMSM_FCS_ALIGN
}

/// `PMSM_FCS_ABI_VERSION` of the library actually linked (compare with the header's).
#[no_mangle]
pub extern "C" fn pmsm_fcs_abi_version() -> u32 {
    PMSM_FCS_ABI_VERSION
}

/// A NUL-terminated version string of the library ("0.2.0").
#[no_mangle]
pub extern "C" fn pmsm_fcs_version() -> *const c_char {
    const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");
    VERSION.as_ptr().cast()
}

#[cfg(all(not(feature = "std"), feature = "panic-halt", not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    #[test]
    fn a_panic_inside_a_guard_becomes_a_status_code() {
        // The core never panics; if it ever did, C would get a code, not an unwind.
        std::panic::set_hook(Box::new(|_| {}));
        let code = guard(|| panic!("deliberate"));
        let _ = std::panic::take_hook();
        assert_eq!(code, PMSM_FCS_ERR_INTERNAL);
        assert_eq!(guard(|| PMSM_FCS_OK), PMSM_FCS_OK);
    }
}
