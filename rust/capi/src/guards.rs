//! What every exported function runs under: the panic guard, the error record, the checks of
//! caller storage, and the core's errors as status codes.

use crate::*;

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

/// Clears `storage` (a controller, PI or ESO): every byte 0, so its init marker is gone and
/// every later call on it returns `PMSM_FCS_ERR_NOT_INITIALIZED` until the next init. The
/// marker's store is volatile: it must happen even when the caller frees the memory next.
pub(crate) unsafe fn clear_storage<S>(storage: *mut S, name: &'static str) -> PmsmFcsStatus {
    if let Err((code, _)) = check_storage(storage, name) {
        return code;
    }
    storage.cast::<u8>().write_bytes(0, size_of::<S>());
    storage.cast::<u64>().write_volatile(0);
    PMSM_FCS_OK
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
