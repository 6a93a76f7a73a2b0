//! Queries: a controller's horizon, a state's legs, status messages, sizes and versions.

use crate::*;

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
        let inner = match controller_ref(ctrl) {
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

/// A NUL-terminated version string of the library ("0.1.0").
#[no_mangle]
pub extern "C" fn pmsm_fcs_version() -> *const c_char {
    const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");
    VERSION.as_ptr().cast()
}
