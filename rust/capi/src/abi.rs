//! The numbers of the ABI: status codes, the codes of the options, sizes and versions.

use crate::*;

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
/// The largest `PmsmFcsConfig.beam_width` (the core's `MAX_BEAM_WIDTH`).
pub const PMSM_FCS_MAX_BEAM_WIDTH: u32 = 64;
/// Version of this ABI; it changes whenever a struct's layout or a signature changes
/// (2: sphere decoding, the cost option L1/L2, `node_budget`, the decision's sequence;
/// 3: the decision's `lower_bound` and `gap`; 4: the config's `beam_width`; 5: the config's
/// `relaxed_bound`).
pub const PMSM_FCS_ABI_VERSION: u32 = 5;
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
const _: () = assert!(PMSM_FCS_MAX_BEAM_WIDTH as usize == core_::MAX_BEAM_WIDTH);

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
