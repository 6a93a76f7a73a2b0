//! Modulated current control from C (spec "Modulated current controllers", "Modulators"):
//! a controller with state (the PI integrators and the voltage it applies next) in
//! caller storage, one step a period giving the duty cycles of the three legs.

use crate::speed::{init, slot_mut, Slot};
use crate::*;
use pmsm_fcs_core::{
    ModulatedConfig, ModulatedController, ModulatedStrategy, Modulator, VoltageLimit,
};

/// `PmsmFcsModulatedConfig.strategy`: synchronous-frame PI (the default).
pub const PMSM_FCS_MODULATED_FOC: u32 = 0;
/// Deadbeat: the predicted current on the reference one period after the delay.
pub const PMSM_FCS_MODULATED_DEADBEAT: u32 = 1;
/// The steady-state voltage of the references, no feedback (a reference bound).
pub const PMSM_FCS_MODULATED_MODULATION_LIMIT: u32 = 2;
/// `PmsmFcsModulatedConfig.modulator`: SVPWM (min-max injection, the default).
pub const PMSM_FCS_MODULATOR_SVPWM: u32 = 0;
/// Sine-triangle PWM.
pub const PMSM_FCS_MODULATOR_SPWM: u32 = 1;
/// Discontinuous PWM (DPWM1).
pub const PMSM_FCS_MODULATOR_DPWM1: u32 = 2;
/// `PmsmFcsModulatedConfig.voltage_limit`: the modulator's linear range (the default).
pub const PMSM_FCS_VOLTAGE_LIMIT_HEXAGON: u32 = 0;
/// The circle inscribed in it.
pub const PMSM_FCS_VOLTAGE_LIMIT_CIRCLE: u32 = 1;
/// Bytes of a `PmsmFcsModulatedController`.
pub const PMSM_FCS_MODULATED_SIZE: usize = 384;

/// The C codes, in the core's order (`ALL`).
const STRATEGIES: [(u32, ModulatedStrategy); 3] = [
    (PMSM_FCS_MODULATED_FOC, ModulatedStrategy::Foc),
    (PMSM_FCS_MODULATED_DEADBEAT, ModulatedStrategy::Deadbeat),
    (
        PMSM_FCS_MODULATED_MODULATION_LIMIT,
        ModulatedStrategy::ModulationLimit,
    ),
];
const MODULATORS: [(u32, Modulator); 3] = [
    (PMSM_FCS_MODULATOR_SVPWM, Modulator::Svpwm),
    (PMSM_FCS_MODULATOR_SPWM, Modulator::Spwm),
    (PMSM_FCS_MODULATOR_DPWM1, Modulator::Dpwm1),
];
const LIMITS: [(u32, VoltageLimit); 2] = [
    (PMSM_FCS_VOLTAGE_LIMIT_HEXAGON, VoltageLimit::Hexagon),
    (PMSM_FCS_VOLTAGE_LIMIT_CIRCLE, VoltageLimit::Circle),
];

/// Storage for one modulated controller (private contents). It carries state: one per
/// drive, used from one thread at a time.
#[repr(C)]
pub struct PmsmFcsModulatedController {
    pub opaque: [u64; 48],
}

const _: () = assert!(size_of::<PmsmFcsModulatedController>() == PMSM_FCS_MODULATED_SIZE);
const _: () = assert!(size_of::<Slot<ModulatedController>>() <= PMSM_FCS_MODULATED_SIZE);
const _: () = assert!(align_of::<Slot<ModulatedController>>() <= PMSM_FCS_ALIGN);

/// How a modulated controller runs. Start from `pmsm_fcs_modulated_config_default`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct PmsmFcsModulatedConfig {
    /// `sizeof(PmsmFcsModulatedConfig)`, set by `pmsm_fcs_modulated_config_default`.
    pub size: u32,
    /// One of `PMSM_FCS_MODULATED_*` (default FOC).
    pub strategy: u32,
    /// One of `PMSM_FCS_MODULATOR_*` (default SVPWM).
    pub modulator: u32,
    /// One of `PMSM_FCS_VOLTAGE_LIMIT_*` (default HEXAGON).
    pub voltage_limit: u32,
    /// Control and carrier period [s] (default 30e-6).
    pub ts: f64,
    /// Closed-loop current bandwidth of FOC [Hz]; 0 (the default) takes `0.05 / ts`.
    pub current_bandwidth: f64,
    /// 0 (the default): the PI gains from the bandwidth; 1: `kp` and `ki` below.
    pub gains_given: u32,
    /// PI gains [V/A] and [V/(A s)], >= 0, read when `gains_given` is 1.
    pub kp: f64,
    pub ki: f64,
}

/// The duty cycles of one step, for the period after the next sample.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct PmsmFcsModulatedStep {
    /// `d_a, d_b, d_c` in [0, 1], centre-aligned (docs/conventions.md).
    pub duty: [f64; 3],
    /// The dq voltage applied after limiting, at the middle of its period [V].
    pub u_dq: [f64; 2],
    /// The same voltage in alpha-beta [V].
    pub u_ab: [f64; 2],
    /// 1 when the reference voltage was scaled onto the limit.
    pub limited: u32,
}

/// Fills `config` with the defaults (FOC, SVPWM, hexagon, 30 us, bandwidth `0.05 / ts`).
///
/// # Safety
/// `config` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_modulated_config_default(
    config: *mut PmsmFcsModulatedConfig,
) -> PmsmFcsStatus {
    guard(|| {
        let Some(c) = config.as_mut() else {
            return PMSM_FCS_ERR_NULL;
        };
        *c = PmsmFcsModulatedConfig {
            size: size_of::<PmsmFcsModulatedConfig>() as u32,
            strategy: PMSM_FCS_MODULATED_FOC,
            modulator: PMSM_FCS_MODULATOR_SVPWM,
            voltage_limit: PMSM_FCS_VOLTAGE_LIMIT_HEXAGON,
            ts: 30e-6,
            current_bandwidth: 0.0,
            gains_given: 0,
            kp: 0.0,
            ki: 0.0,
        };
        PMSM_FCS_OK
    })
}

fn code<T: Copy>(table: &[(u32, T)], name: &'static str, value: u32) -> Result<T, Failure> {
    match table.iter().find(|(c, _)| *c == value) {
        Some(&(_, t)) => Ok(t),
        None => Err((
            PMSM_FCS_ERR_PARAMETER,
            Message::Unsigned(name, value, "one of the PMSM_FCS_* codes of this field"),
        )),
    }
}

fn read_modulated(c: &PmsmFcsModulatedConfig) -> Result<ModulatedConfig, Failure> {
    if c.size as usize != size_of::<PmsmFcsModulatedConfig>() {
        return Err((
            PMSM_FCS_ERR_CONFIG_SIZE,
            Message::ConfigSize(c.size, size_of::<PmsmFcsModulatedConfig>()),
        ));
    }
    let mut config = ModulatedConfig::new(c.ts, code(&STRATEGIES, "strategy", c.strategy)?);
    config.modulator = code(&MODULATORS, "modulator", c.modulator)?;
    config.voltage_limit = code(&LIMITS, "voltage_limit", c.voltage_limit)?;
    if c.current_bandwidth != 0.0 {
        config.current_bandwidth = c.current_bandwidth;
    }
    config.gains = match c.gains_given {
        0 => None,
        1 => Some((c.kp, c.ki)),
        other => {
            return Err((
                PMSM_FCS_ERR_PARAMETER,
                Message::Unsigned("gains_given", other, "0 or 1"),
            ))
        }
    };
    Ok(config)
}

/// Validates `motor` and `config` and builds the controller in `ctrl` (no allocation),
/// integrators at 0. On failure `ctrl` is marked uninitialised and `err` names the cause.
///
/// # Safety
/// `ctrl` points to writable storage (or is NULL); `motor`, `config` are readable (or
/// NULL); `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_modulated_init(
    ctrl: *mut PmsmFcsModulatedController,
    motor: *const PmsmFcsMotorParams,
    config: *const PmsmFcsModulatedConfig,
    err: *mut PmsmFcsError,
) -> PmsmFcsStatus {
    guard(|| {
        init(ctrl, "ctrl", err, MODULATED_MAGIC, || {
            let motor = read_motor(motor)?;
            let Some(config) = config.as_ref() else {
                return Err((PMSM_FCS_ERR_NULL, Message::Null("config")));
            };
            ModulatedController::new(motor, read_modulated(config)?).map_err(core_error)
        })
    })
}

const MODULATED_MAGIC: u64 = u64::from_le_bytes(*b"PMSMMODC");

/// One period: the duty cycles for `[k+1, k+2)` from the measurement at `k`
/// (`m->applied` is not read). A non-finite measurement is `PMSM_FCS_ERR_PARAMETER`
/// naming the field, the state unchanged.
///
/// # Safety
/// `ctrl` points to an initialised controller (or is NULL); `m` is readable and `out`
/// writable (or NULL); `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_modulated_step(
    ctrl: *mut PmsmFcsModulatedController,
    m: *const PmsmFcsMeasurement,
    out: *mut PmsmFcsModulatedStep,
    err: *mut PmsmFcsError,
) -> PmsmFcsStatus {
    guard(|| {
        let inner = match slot_mut::<_, ModulatedController>(ctrl, "ctrl", MODULATED_MAGIC) {
            Ok(inner) => inner,
            Err((code, message)) => return fail(err, code, message),
        };
        let Some(m) = m.as_ref() else {
            return fail(err, PMSM_FCS_ERR_NULL, Message::Null("m"));
        };
        let Some(out) = out.as_mut() else {
            return fail(err, PMSM_FCS_ERR_NULL, Message::Null("out"));
        };
        let meas = measurement(m);
        match inner.step(&meas) {
            Ok(s) => {
                *out = PmsmFcsModulatedStep {
                    duty: s.duty,
                    u_dq: s.u_dq,
                    u_ab: s.u_ab,
                    limited: s.limited as u32,
                };
                succeed(err)
            }
            Err(e) => {
                let (code, message) = core_error(e);
                fail(err, code, message)
            }
        }
    })
}

/// The core's measurement (`applied` is not read by a modulated controller).
fn measurement(m: &PmsmFcsMeasurement) -> Measurement {
    Measurement {
        i_d: m.i_d,
        i_q: m.i_q,
        theta_e: m.theta_e,
        w_e: m.w_e,
        i_d_ref: m.i_d_ref,
        i_q_ref: m.i_q_ref,
        applied: 0,
    }
}

/// Zero integrators and a zero voltage for the coming period.
///
/// # Safety
/// `ctrl` points to an initialised controller (or is NULL).
#[no_mangle]
pub unsafe extern "C" fn pmsm_fcs_modulated_reset(
    ctrl: *mut PmsmFcsModulatedController,
) -> PmsmFcsStatus {
    guard(
        || match slot_mut::<_, ModulatedController>(ctrl, "ctrl", MODULATED_MAGIC) {
            Ok(inner) => {
                inner.reset();
                PMSM_FCS_OK
            }
            Err((code, _)) => code,
        },
    )
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    #[test]
    fn a_step_from_c_is_the_cores() {
        let mut ctrl = PmsmFcsModulatedController { opaque: [0; 48] };
        let motor = MotorParams::paper();
        let cm = PmsmFcsMotorParams {
            rs: motor.rs,
            ld: motor.ld,
            lq: motor.lq,
            psi_f: motor.psi_f,
            p: motor.p,
            j: motor.j,
            b: motor.b,
            vdc: motor.vdc,
            i_max: motor.i_max,
        };
        let mut config = core::mem::MaybeUninit::uninit();
        unsafe {
            assert_eq!(pmsm_fcs_modulated_config_default(config.as_mut_ptr()), 0);
            let mut config = config.assume_init();
            config.strategy = PMSM_FCS_MODULATED_DEADBEAT;
            let null = core::ptr::null_mut();
            assert_eq!(pmsm_fcs_modulated_init(&mut ctrl, &cm, &config, null), 0);
            let m = PmsmFcsMeasurement {
                i_d: 0.1,
                i_q: 2.0,
                theta_e: 0.4,
                w_e: 300.0,
                i_d_ref: 0.0,
                i_q_ref: 3.0,
                applied: 0,
            };
            let mut out = core::mem::zeroed::<PmsmFcsModulatedStep>();
            assert_eq!(pmsm_fcs_modulated_step(&mut ctrl, &m, &mut out, null), 0);
            let mut core_ctrl = ModulatedController::new(
                motor,
                ModulatedConfig::new(30e-6, ModulatedStrategy::Deadbeat),
            )
            .unwrap();
            let s = core_ctrl.step(&measurement(&m)).unwrap();
            assert_eq!(out.duty, s.duty);
            assert_eq!(out.u_dq, s.u_dq);
            config.modulator = 9;
            assert_eq!(
                pmsm_fcs_modulated_init(&mut ctrl, &cm, &config, null),
                PMSM_FCS_ERR_PARAMETER
            );
            assert_eq!(
                pmsm_fcs_modulated_step(&mut ctrl, &m, &mut out, null),
                PMSM_FCS_ERR_NOT_INITIALIZED
            );
        }
    }
}
