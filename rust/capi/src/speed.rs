//! The speed loop from C (spec §6): the PI and the ESO, each in caller-provided storage,
//! with `output` (reads the state) and `update` (advances it with the `iq*` applied).

use crate::*;
use pmsm_fcs_core::{Eso, SpeedPi};

/// Storage for one speed PI (private contents). It carries state: one per drive, used
/// from one thread at a time.
#[repr(C)]
pub struct PmsmFcsSpeedPi {
    pub opaque: [u64; 12],
}

/// Storage for one ESO with disturbance compensation (private contents). It carries
/// state: one per drive, used from one thread at a time.
#[repr(C)]
pub struct PmsmFcsEso {
    pub opaque: [u64; 16],
}

const PI_MAGIC: u64 = u64::from_le_bytes(*b"PMSMSPPI");
const ESO_MAGIC: u64 = u64::from_le_bytes(*b"PMSMSESO");

const _: () = assert!(size_of::<PmsmFcsSpeedPi>() == PMSM_FCS_SPEED_PI_SIZE);
const _: () = assert!(size_of::<PmsmFcsEso>() == PMSM_FCS_ESO_SIZE);
const _: () = assert!(size_of::<Slot<SpeedPi>>() <= PMSM_FCS_SPEED_PI_SIZE);
const _: () = assert!(size_of::<Slot<Eso>>() <= PMSM_FCS_ESO_SIZE);
const _: () = assert!(align_of::<PmsmFcsSpeedPi>() == PMSM_FCS_ALIGN);
const _: () = assert!(align_of::<PmsmFcsEso>() == PMSM_FCS_ALIGN);
const _: () = assert!(align_of::<Slot<SpeedPi>>() <= PMSM_FCS_ALIGN);
const _: () = assert!(align_of::<Slot<Eso>>() <= PMSM_FCS_ALIGN);

/// Marks `storage` uninitialised, builds with `build`, and stores the result with `magic`.
pub(crate) unsafe fn init<S, T>(
    storage: *mut S,
    name: &'static str,
    err: *mut PmsmFcsError,
    magic: u64,
    build: impl FnOnce() -> Result<T, Failure>,
) -> PmsmFcsStatus {
    if let Err((code, m)) = check_storage(storage, name) {
        return fail(err, code, m);
    }
    let slot = storage.cast::<Slot<T>>();
    core::ptr::addr_of_mut!((*slot).magic).write(0);
    match build() {
        Ok(inner) => {
            slot.write(Slot { magic, inner });
            succeed(err)
        }
        Err((code, m)) => fail(err, code, m),
    }
}

/// What the opaque storage holds: a marker that an init succeeded, then the core's block.
#[repr(C)]
pub(crate) struct Slot<T> {
    magic: u64,
    inner: T,
}

/// The initialised block in `storage`, for reading.
pub(crate) unsafe fn slot_ref<'a, S, T>(
    storage: *const S,
    name: &'static str,
    magic: u64,
) -> Result<&'a T, Failure> {
    check_storage(storage, name)?;
    // The marker first, as plain bytes: only storage an init filled is read as a block.
    if storage.cast::<u64>().read() != magic {
        return Err((PMSM_FCS_ERR_NOT_INITIALIZED, Message::NotInitialized(name)));
    }
    Ok(&(*storage.cast::<Slot<T>>()).inner)
}

/// The initialised block in `storage`, for updating.
pub(crate) unsafe fn slot_mut<'a, S, T>(
    storage: *mut S,
    name: &'static str,
    magic: u64,
) -> Result<&'a mut T, Failure> {
    check_storage(storage, name)?;
    if storage.cast::<u64>().read() != magic {
        return Err((PMSM_FCS_ERR_NOT_INITIALIZED, Message::NotInitialized(name)));
    }
    Ok(&mut (*storage.cast::<Slot<T>>()).inner)
}

/// Runs `$body` with the block in `$storage` (`ref` to read, `mut` to update), guarded.
macro_rules! with {
    ($how:ident, $storage:expr, $name:literal, $magic:expr, |$inner:ident: $t:ty| $body:block) => {
        guard(|| match with!(@get $how, $t, $storage, $name, $magic) {
            Ok($inner) => $body,
            Err((code, _)) => code,
        })
    };
    (@get ref, $t:ty, $s:expr, $n:literal, $m:expr) => { slot_ref::<_, $t>($s, $n, $m) };
    (@get mut, $t:ty, $s:expr, $n:literal, $m:expr) => { slot_mut::<_, $t>($s, $n, $m) };
}

// -- PI ---------------------------------------------------------------------------------------

/// A PI with gains `kp` [A s/rad] and `ki` [A/rad], speed-loop period `ts` [s] and output
/// limit `i_max` [A], integrator at 0.
///
/// # Safety
/// `pi` points to writable storage (or is NULL); `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_speed_pi_init(
    pi: *mut PmsmFcsSpeedPi,
    kp: f64,
    ki: f64,
    ts: f64,
    i_max: f64,
    err: *mut PmsmFcsError,
) -> PmsmFcsStatus {
    guard(|| {
        init(pi, "pi", err, PI_MAGIC, || {
            SpeedPi::new(kp, ki, ts, i_max).map_err(core_error)
        })
    })
}

/// The PI tuned for both closed-loop poles at `-alpha` [rad/s] on the nominal inertia of
/// `motor` (`kp = 2 alpha k`, `ki = alpha^2 k`, `k = 2 J / (3 p psi_f)`), limit `motor.i_max`.
///
/// # Safety
/// `pi` points to writable storage (or is NULL); `motor` is readable (or NULL); `err` is
/// NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_speed_pi_init_bandwidth(
    pi: *mut PmsmFcsSpeedPi,
    motor: *const PmsmFcsMotorParams,
    ts: f64,
    alpha: f64,
    err: *mut PmsmFcsError,
) -> PmsmFcsStatus {
    guard(|| {
        init(pi, "pi", err, PI_MAGIC, || {
            let motor = read_motor(motor)?;
            SpeedPi::from_bandwidth(&motor, ts, alpha).map_err(core_error)
        })
    })
}

/// `*i_q_ref` = the saturated `iq*` for speed reference `w_ref` and measured `w_m`
/// [mechanical rad/s]; a non-finite input gives the integrator alone.
///
/// # Safety
/// `pi` points to an initialised PI (or is NULL); `i_q_ref` is writable (or NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_speed_pi_output(
    pi: *const PmsmFcsSpeedPi,
    w_ref: f64,
    w_m: f64,
    i_q_ref: *mut f64,
) -> PmsmFcsStatus {
    with!(ref, pi, "pi", PI_MAGIC, |inner: SpeedPi| {
        let Some(out) = i_q_ref.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        *out = inner.output(w_ref, w_m);
        PMSM_FCS_OK
    })
}

/// Advances the integrator with the `i_q_ref` actually applied (anti-windup); a
/// non-finite input leaves the state as it was.
///
/// # Safety
/// `pi` points to an initialised PI (or is NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_speed_pi_update(
    pi: *mut PmsmFcsSpeedPi,
    w_ref: f64,
    w_m: f64,
    i_q_ref: f64,
) -> PmsmFcsStatus {
    with!(mut, pi, "pi", PI_MAGIC, |inner: SpeedPi| {
        inner.update(w_ref, w_m, i_q_ref);
        PMSM_FCS_OK
    })
}

/// Sets the integrator (for a bumpless start), saturated at `+-i_max`.
///
/// # Safety
/// `pi` points to an initialised PI (or is NULL); `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_speed_pi_set_integral(
    pi: *mut PmsmFcsSpeedPi,
    integral: f64,
    err: *mut PmsmFcsError,
) -> PmsmFcsStatus {
    guard(|| match slot_mut::<_, SpeedPi>(pi, "pi", PI_MAGIC) {
        Ok(inner) => match inner.set_integral(integral) {
            Ok(()) => succeed(err),
            Err(e) => {
                let (code, m) = core_error(e);
                fail(err, code, m)
            }
        },
        Err((code, m)) => fail(err, code, m),
    })
}

/// `*integral` = the integrator state [A].
///
/// # Safety
/// `pi` points to an initialised PI (or is NULL); `integral` is writable (or NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_speed_pi_integral(
    pi: *const PmsmFcsSpeedPi,
    integral: *mut f64,
) -> PmsmFcsStatus {
    with!(ref, pi, "pi", PI_MAGIC, |inner: SpeedPi| {
        let Some(out) = integral.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        *out = inner.integral();
        PMSM_FCS_OK
    })
}

/// Clears the PI in `pi` (every byte, its init marker too): later calls return
/// `PMSM_FCS_ERR_NOT_INITIALIZED` until the next init. Call it before the storage is freed
/// or reused, as `pmsm_fcs_controller_clear`.
///
/// # Safety
/// `pi` is NULL or points to writable memory for a `PmsmFcsSpeedPi`.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_speed_pi_clear(pi: *mut PmsmFcsSpeedPi) -> PmsmFcsStatus {
    guard(|| clear_storage(pi, "pi"))
}

// -- ESO --------------------------------------------------------------------------------------

/// An ESO (paper eq. 23, forward Euler at `ts`) with control law eq. 24: `k` [A s/rad],
/// feedback gain `kp` [A s/rad], observer gains `b1` [1/s], `b2` [1/s^2], limit `i_max`;
/// state `z1 = z2 = 0`.
///
/// # Safety
/// `eso` points to writable storage (or is NULL); `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_eso_init(
    eso: *mut PmsmFcsEso,
    k: f64,
    kp: f64,
    b1: f64,
    b2: f64,
    ts: f64,
    i_max: f64,
    err: *mut PmsmFcsError,
) -> PmsmFcsStatus {
    guard(|| {
        init(eso, "eso", err, ESO_MAGIC, || {
            Eso::new(k, kp, b1, b2, ts, i_max).map_err(core_error)
        })
    })
}

/// The paper's observer gains (`b1 = 1200`, `b2 = 4000`) and `kp = k alpha`.
///
/// # Safety
/// As `pmsm_fcs_eso_init`; `motor` is readable (or NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_eso_init_paper(
    eso: *mut PmsmFcsEso,
    motor: *const PmsmFcsMotorParams,
    ts: f64,
    alpha: f64,
    err: *mut PmsmFcsError,
) -> PmsmFcsStatus {
    guard(|| {
        init(eso, "eso", err, ESO_MAGIC, || {
            let motor = read_motor(motor)?;
            Eso::paper(&motor, ts, alpha).map_err(core_error)
        })
    })
}

/// Both observer poles at `-w0` (`b1 = 2 w0`, `b2 = w0^2`) and `kp = k alpha`.
///
/// # Safety
/// As `pmsm_fcs_eso_init`; `motor` is readable (or NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_eso_init_bandwidth(
    eso: *mut PmsmFcsEso,
    motor: *const PmsmFcsMotorParams,
    ts: f64,
    w0: f64,
    alpha: f64,
    err: *mut PmsmFcsError,
) -> PmsmFcsStatus {
    guard(|| {
        init(eso, "eso", err, ESO_MAGIC, || {
            let motor = read_motor(motor)?;
            Eso::from_bandwidth(&motor, ts, w0, alpha).map_err(core_error)
        })
    })
}

/// `*i_q_ref = sat(kp (w_ref - z1) - k z2)` (eq. 24), `w_ref` in mechanical rad/s.
///
/// # Safety
/// `eso` points to an initialised ESO (or is NULL); `i_q_ref` is writable (or NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_eso_output(
    eso: *const PmsmFcsEso,
    w_ref: f64,
    i_q_ref: *mut f64,
) -> PmsmFcsStatus {
    with!(ref, eso, "eso", ESO_MAGIC, |inner: Eso| {
        let Some(out) = i_q_ref.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        *out = inner.output(w_ref);
        PMSM_FCS_OK
    })
}

/// One observer step (eq. 23) with the measured speed `w_m` and the `i_q_ref` applied; a
/// non-finite input leaves the state as it was.
///
/// # Safety
/// `eso` points to an initialised ESO (or is NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_eso_update(
    eso: *mut PmsmFcsEso,
    w_m: f64,
    i_q_ref: f64,
) -> PmsmFcsStatus {
    with!(mut, eso, "eso", ESO_MAGIC, |inner: Eso| {
        inner.update(w_m, i_q_ref);
        PMSM_FCS_OK
    })
}

/// Sets the observer state (for example `z1` to the measured speed at start).
///
/// # Safety
/// `eso` points to an initialised ESO (or is NULL); `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_eso_reset(
    eso: *mut PmsmFcsEso,
    z1: f64,
    z2: f64,
    err: *mut PmsmFcsError,
) -> PmsmFcsStatus {
    guard(|| match slot_mut::<_, Eso>(eso, "eso", ESO_MAGIC) {
        Ok(inner) => match inner.reset(z1, z2) {
            Ok(()) => succeed(err),
            Err(e) => {
                let (code, m) = core_error(e);
                fail(err, code, m)
            }
        },
        Err((code, m)) => fail(err, code, m),
    })
}

/// `*z1` = the speed estimate [rad/s], `*z2` = the disturbance estimate [rad/s^2]; either
/// pointer may be NULL.
///
/// # Safety
/// `eso` points to an initialised ESO (or is NULL); `z1`, `z2` are writable or NULL.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_eso_state(
    eso: *const PmsmFcsEso,
    z1: *mut f64,
    z2: *mut f64,
) -> PmsmFcsStatus {
    with!(ref, eso, "eso", ESO_MAGIC, |inner: Eso| {
        if let Some(out) = z1.as_mut() {
            *out = inner.z1();
        }
        if let Some(out) = z2.as_mut() {
            *out = inner.z2();
        }
        PMSM_FCS_OK
    })
}

/// Clears the ESO in `eso` (every byte, its init marker too): later calls return
/// `PMSM_FCS_ERR_NOT_INITIALIZED` until the next init. Call it before the storage is freed
/// or reused, as `pmsm_fcs_controller_clear`.
///
/// # Safety
/// `eso` is NULL or points to writable memory for a `PmsmFcsEso`.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_eso_clear(eso: *mut PmsmFcsEso) -> PmsmFcsStatus {
    guard(|| clear_storage(eso, "eso"))
}
