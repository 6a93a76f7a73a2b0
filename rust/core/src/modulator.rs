//! Carrier modulators: pure functions from an alpha-beta voltage reference and `V_dc` to
//! the duty cycles of the three legs (spec "Modulators", docs/conventions.md "Duty cycles").
//!
//! `d_x` in [0, 1] is the fraction of the period during which leg x is at 1 (its upper
//! switch on, the pole at `+V_dc/2` against the DC-link midpoint), so the period-average
//! pole voltage is `(d_x - 1/2) V_dc`. Centre-aligned: leg x is on during
//! `[ts (1 - d_x) / 2, ts (1 + d_x) / 2]` of its period ([`edges`]), one update a period.
//! The order of every operation is fixed here and mirrored by
//! `pmsm_fcs.reference.modulated`, so both agree bit for bit.

use crate::math::abs;

/// `sqrt(3) / 2`, correctly rounded.
const SQRT3_2: f64 = 0.866_025_403_784_438_6;

/// The modulators. [`Modulator::ALL`] and the names are the one table the binding exports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Modulator {
    /// Space-vector PWM: sine-triangle with min-max zero-sequence injection.
    Svpwm,
    /// Sine-triangle PWM, no zero sequence.
    Spwm,
    /// Discontinuous PWM (DPWM1): the leg of largest magnitude clamped to its rail.
    Dpwm1,
}

impl Modulator {
    pub const ALL: [Modulator; 3] = [Modulator::Svpwm, Modulator::Spwm, Modulator::Dpwm1];
    pub const DEFAULT: Modulator = Modulator::Svpwm;

    pub const fn name(self) -> &'static str {
        match self {
            Modulator::Svpwm => "svpwm",
            Modulator::Spwm => "spwm",
            Modulator::Dpwm1 => "dpwm1",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Modulator::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The duty cycles of the legs for the alpha-beta voltage `u_ab` [V] at `vdc` [V],
    /// clamped to [0, 1] (a reference outside the linear range is clipped leg by leg;
    /// the controllers limit it first, [`limit_scale`]).
    #[inline]
    pub fn duty(self, u_ab: [f64; 2], vdc: f64) -> [f64; 3] {
        let u = phase_voltages(u_ab);
        let u_0 = match self {
            Modulator::Svpwm => -0.5 * (max3(u) + min3(u)),
            Modulator::Spwm => 0.0,
            Modulator::Dpwm1 => {
                let (hi, lo) = (max3(u), min3(u));
                if abs(hi) >= abs(lo) {
                    0.5 * vdc - hi
                } else {
                    -0.5 * vdc - lo
                }
            }
        };
        u.map(|u_x| clamp01(0.5 + (u_x + u_0) / vdc))
    }

    /// The largest factor `s` in (0, 1] such that `s u_ab` is inside this modulator's
    /// linear range at `vdc`: the hexagon `max - min <= vdc` of the phase voltages for
    /// SVPWM and DPWM1, the smaller hexagon `max |u_x| <= vdc / 2` for SPWM; with
    /// `circle`, the circle inscribed in that hexagon (radius `vdc / sqrt 3`, or
    /// `vdc / 2` for SPWM). 1 inside.
    #[inline]
    pub fn limit_scale(self, u_ab: [f64; 2], vdc: f64, circle: bool) -> f64 {
        let reach = if circle {
            let radius = match self {
                Modulator::Spwm => 0.5 * vdc,
                _ => vdc / (2.0 * SQRT3_2),
            };
            crate::math::sqrt(u_ab[0] * u_ab[0] + u_ab[1] * u_ab[1]) / radius
        } else {
            let u = phase_voltages(u_ab);
            match self {
                Modulator::Spwm => max3(u.map(abs)) / (0.5 * vdc),
                _ => (max3(u) - min3(u)) / vdc,
            }
        };
        if reach > 1.0 {
            1.0 / reach
        } else {
            1.0
        }
    }
}

/// The phase (pole against midpoint, zero sequence removed) voltages of `u_ab`: the
/// inverse Clarke transform (docs/conventions.md).
#[inline(always)]
pub fn phase_voltages(u_ab: [f64; 2]) -> [f64; 3] {
    let half_a = 0.5 * u_ab[0];
    let b = SQRT3_2 * u_ab[1];
    [u_ab[0], b - half_a, -half_a - b]
}

/// The alpha-beta voltage the duty cycles `duty` apply on average at `vdc` (the Clarke
/// transform of the pole voltages; the zero sequence drops out).
#[inline]
pub fn voltage_ab(duty: [f64; 3], vdc: f64) -> [f64; 2] {
    let [a, b, c] = duty;
    [
        (2.0 / 3.0) * vdc * (a - 0.5 * (b + c)),
        vdc * (b - c) / (2.0 * SQRT3_2),
    ]
}

/// The centre-aligned switching instants of each leg within a period of `ts`: leg x is on
/// (at 1) during `[on, off] = [ts (1 - d_x) / 2, ts (1 + d_x) / 2]` and off elsewhere.
/// `d_x = 0` gives `on = off = ts / 2` (an empty pulse), `d_x = 1` the whole period.
#[inline]
pub fn edges(duty: [f64; 3], ts: f64) -> [[f64; 2]; 3] {
    duty.map(|d| [0.5 * ts * (1.0 - d), 0.5 * ts * (1.0 + d)])
}

#[inline(always)]
fn max3(u: [f64; 3]) -> f64 {
    let m = if u[0] > u[1] { u[0] } else { u[1] };
    if m > u[2] {
        m
    } else {
        u[2]
    }
}

#[inline(always)]
fn min3(u: [f64; 3]) -> f64 {
    let m = if u[0] < u[1] { u[0] } else { u[1] };
    if m < u[2] {
        m
    } else {
        u[2]
    }
}

/// `d` clamped to [0, 1] (constant bounds: `clamp` cannot panic).
#[inline(always)]
fn clamp01(d: f64) -> f64 {
    d.clamp(0.0, 1.0)
}
