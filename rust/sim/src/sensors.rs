//! What the controller measures: the plant state, or the plant state seen through noisy,
//! offset sensors.
//!
//! The noise itself comes from the caller, one row per period (so Python's seeded
//! generator stays its source); this module only applies it: the true dq currents go to phase
//! currents (inverse Park with the true angle, inverse Clarke), each phase gets its
//! offset and noise, and the measured angle (true angle plus noise) takes them back to dq
//! (Clarke, Park, spec §1). The speed gets its own noise.
//!
//! A rig model ([`crate::rig`]) adds the measurement chain of a test bench: each phase
//! current (with its offset and noise) through the ADC, and the angle (with its noise)
//! through the encoder, whose count difference over the speed-loop period is the measured
//! speed (plus the speed noise). Without them the arithmetic is the one above, unchanged.

use crate::plant::PlantState;
use crate::rig::{Adc, Encoder, EncoderState};
use crate::transforms::{abc_to_ab, Rotation};

/// Columns of a noise row: phase a, b, c current [A], speed [rad/s], angle [rad].
pub const NOISE_COLUMNS: usize = 5;

/// Sensor errors of one drive over a run.
#[derive(Clone, Copy, Debug)]
pub struct Sensors<'a> {
    /// `K x 5` values, row-major (period k at `5 k .. 5 k + 5`), already scaled by
    /// their standard deviations.
    pub noise: &'a [f64],
    /// Offsets of the phase-a, b, c current sensors [A].
    pub current_offset: [f64; 3],
    /// The current ADC, if any.
    pub adc: Option<Adc>,
    /// The encoder, if any, and the plant's pole pairs.
    pub encoder: Option<(Encoder, f64)>,
}

/// `(i_d, i_q, theta_e, w_m)` as measured at period `k`; `phases` are the true phase
/// currents of `x` (inverse Park with the true angle, inverse Clarke). `speed_instant`
/// says whether `k` is a speed-loop instant, where an encoder updates its speed estimate
/// (`encoder` carries it between instants).
#[inline]
pub fn measure(
    x: &PlantState,
    phases: &[f64; 3],
    sensors: Option<&Sensors<'_>>,
    k: usize,
    speed_instant: bool,
    encoder: &mut EncoderState,
) -> [f64; 4] {
    let Some(s) = sensors else {
        return [x.i_d, x.i_q, x.theta_e, x.w_m];
    };
    let z = &s.noise[NOISE_COLUMNS * k..NOISE_COLUMNS * (k + 1)];
    let off = s.current_offset;
    let mut th = x.theta_e + z[4];
    let mut w_m = x.w_m;
    if let Some((enc, p)) = &s.encoder {
        let c = enc.count(th);
        th = enc.angle(c);
        w_m = if speed_instant {
            enc.speed(encoder, c, x.w_m, *p)
        } else {
            encoder.w_m
        };
    }
    // Each phase with its offset and noise (through the ADC, if any), back to
    // alpha-beta, and into dq with the measured angle.
    let [i_a, i_b, i_c] = *phases;
    let mut i = [
        i_a + off[0] + z[0],
        i_b + off[1] + z[1],
        i_c + off[2] + z[2],
    ];
    if let Some(adc) = &s.adc {
        i = i.map(|v| adc.convert(v));
    }
    let (i_al, i_be) = abc_to_ab(i[0], i[1], i[2]);
    let (m_id, m_iq) = Rotation::new(th).ab_to_dq(i_al, i_be);
    [m_id, m_iq, th, w_m + z[3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phases(x: &PlantState) -> [f64; 3] {
        Rotation::new(x.theta_e).dq_to_abc(x.i_d, x.i_q)
    }

    #[test]
    fn zero_noise_returns_the_state_up_to_rounding() {
        let x = PlantState {
            i_d: 1.5,
            i_q: -4.0,
            w_m: 50.0,
            theta_e: 2.0,
        };
        let noise = [0.0; 5];
        let s = Sensors {
            noise: &noise,
            current_offset: [0.0; 3],
            adc: None,
            encoder: None,
        };
        let m = measure(
            &x,
            &phases(&x),
            Some(&s),
            0,
            true,
            &mut EncoderState::default(),
        );
        assert!((m[0] - 1.5).abs() < 1e-14 && (m[1] + 4.0).abs() < 1e-14);
        assert_eq!((m[2], m[3]), (2.0, 50.0));
        assert_eq!(
            measure(&x, &phases(&x), None, 0, true, &mut EncoderState::default()),
            [1.5, -4.0, 2.0, 50.0]
        );
    }

    #[test]
    fn a_common_offset_is_invisible_and_a_phase_a_offset_is_not() {
        // A zero-sequence offset drops out of Clarke; an offset on phase a alone appears
        // in alpha as (2/3) of it.
        let x = PlantState::default();
        let noise = [0.0; 5];
        let common = Sensors {
            noise: &noise,
            current_offset: [0.3; 3],
            adc: None,
            encoder: None,
        };
        let m = measure(
            &x,
            &phases(&x),
            Some(&common),
            0,
            true,
            &mut EncoderState::default(),
        );
        assert!(m[0].abs() < 1e-15 && m[1].abs() < 1e-15);
        let phase_a = Sensors {
            noise: &noise,
            current_offset: [0.3, 0.0, 0.0],
            adc: None,
            encoder: None,
        };
        let m = measure(
            &x,
            &phases(&x),
            Some(&phase_a),
            0,
            true,
            &mut EncoderState::default(),
        );
        assert!((m[0] - 0.2).abs() < 1e-15 && m[1].abs() < 1e-15);
    }
}
