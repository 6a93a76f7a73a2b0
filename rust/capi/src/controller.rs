//! A controller in caller storage: what the opaque bytes hold, its init, and the lookup
//! every call on it makes.

use crate::*;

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

pub(crate) unsafe fn controller_ref<'a>(
    ctrl: *const PmsmFcsController,
) -> Result<&'a core_::Controller, PmsmFcsStatus> {
    check_storage(ctrl, "ctrl").map_err(|f| f.0)?;
    // The marker first, as plain bytes: only storage an init filled is read as a controller.
    if ctrl.cast::<u64>().read() != CONTROLLER_MAGIC {
        return Err(PMSM_FCS_ERR_NOT_INITIALIZED);
    }
    Ok(&(*ctrl.cast::<ControllerSlot>()).inner)
}

/// Ends the controller's life in `ctrl`: clears its init marker (and every other byte), so
/// that a later call on this memory returns `PMSM_FCS_ERR_NOT_INITIALIZED` instead of
/// reading it as a controller. Call it before the storage is freed or reused for anything
/// else (a marker left in freed memory would pass the check when the memory is handed out
/// again). Clearing storage that holds no controller is allowed and does nothing more.
/// Returns `PMSM_FCS_ERR_NULL` or `PMSM_FCS_ERR_ALIGNMENT` for a bad pointer.
///
/// # Safety
/// `ctrl` is NULL or points to writable memory for a `PmsmFcsController` that no other
/// thread uses during the call or after it.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_controller_clear(ctrl: *mut PmsmFcsController) -> PmsmFcsStatus {
    guard(|| clear_storage(ctrl, "ctrl"))
}
