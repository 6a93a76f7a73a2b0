//! The measurement chain of a drive test bench (spec, "The rig model"): the current ADC
//! and the incremental encoder.
//!
//! - [`Adc`]: a bipolar converter of `bits` bits over `+-full_scale` [A]; mid-tread
//!   rounding to the nearest code (`round(i / lsb)`, `lsb = 2 full_scale / 2^bits`) and
//!   saturation at the codes `-2^(bits-1) .. 2^(bits-1) - 1`, as a two's-complement
//!   converter reads (the top code is one LSB below `+full_scale`).
//! - [`Encoder`]: `counts` per mechanical revolution (lines x 4 of a quadrature encoder).
//!   The measured electrical angle is the count's lower edge, `floor(theta_e n_e / 2 pi) 2 pi
//!   / n_e` with `n_e = counts / p` counts per electrical revolution (no half-count
//!   correction). The speed is the M-method estimate: the count difference over the
//!   speed-loop period, `w_m = dN 2 pi / (counts T_w)`, taken at every speed-loop instant
//!   and held until the next (dN wrapped to half an electrical revolution, so the speed must
//!   stay below `pi / (p T_w)` [rad/s]).

use crate::plant::py_mod;
use core::f64::consts::TAU;

/// A bipolar ADC of a current channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adc {
    /// One code [A]: `2 full_scale / 2^bits`.
    pub lsb: f64,
    /// `2^(bits - 1)`: the codes run from `-half` to `half - 1`.
    pub half: f64,
}

impl Adc {
    /// The converter of `bits` bits (1 to 24) over `+-full_scale` [A] (finite, > 0).
    pub fn new(bits: u32, full_scale: f64) -> Result<Self, pmsm_fcs_core::Error> {
        if !(1..=24).contains(&bits) {
            return Err(pmsm_fcs_core::Error::parameter(
                "adc_bits",
                bits as f64,
                "an integer from 1 to 24 (0 for no ADC)",
            ));
        }
        if !(full_scale.is_finite() && full_scale > 0.0) {
            return Err(pmsm_fcs_core::Error::parameter(
                "adc_full_scale",
                full_scale,
                "a finite number > 0 [A]",
            ));
        }
        let half = (1u32 << (bits - 1)) as f64;
        Ok(Adc {
            lsb: full_scale / half,
            half,
        })
    }

    /// The current `i` [A] as converted: rounded to the nearest code, saturated.
    #[inline]
    pub fn convert(&self, i: f64) -> f64 {
        (i / self.lsb).round().clamp(-self.half, self.half - 1.0) * self.lsb
    }
}

/// An incremental encoder and its speed estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Encoder {
    /// Counts per mechanical revolution.
    pub counts: u32,
    /// Counts per electrical revolution, `counts / p`.
    pub per_electrical: u32,
    /// The speed estimator's window, the speed-loop period [s].
    pub window: f64,
}

/// What the speed estimate carries from one speed-loop instant to the next.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EncoderState {
    /// The count (electrical revolution) at the last speed-loop instant; `None` before the
    /// first.
    pub last: Option<u32>,
    /// The speed estimate in force [rad/s, mechanical].
    pub w_m: f64,
}

impl Encoder {
    /// An encoder of `counts` per mechanical revolution on a motor of `p` pole pairs
    /// (`counts` a multiple of `p`), its speed estimated over `window` [s].
    pub fn new(counts: u32, p: u32, window: f64) -> Result<Self, pmsm_fcs_core::Error> {
        if counts == 0 || p == 0 || !counts.is_multiple_of(p) {
            return Err(pmsm_fcs_core::Error::parameter(
                "encoder_counts",
                counts as f64,
                "a positive multiple of the motor's pole pairs (0 for no encoder)",
            ));
        }
        if !(window.is_finite() && window > 0.0) {
            return Err(pmsm_fcs_core::Error::parameter(
                "window",
                window,
                "a finite number > 0 [s]",
            ));
        }
        Ok(Encoder {
            counts,
            per_electrical: counts / p,
            window,
        })
    }

    /// The count of the electrical angle `theta_e` [rad], in `0 .. per_electrical`.
    #[inline]
    pub fn count(&self, theta_e: f64) -> u32 {
        let n = self.per_electrical as f64;
        let c = (py_mod(theta_e, TAU) / TAU * n).floor();
        // py_mod returns values just below 2 pi as themselves; their product may round up
        // to n.
        (c as u32).min(self.per_electrical - 1)
    }

    /// The measured electrical angle of count `c` [rad]: its lower edge.
    #[inline]
    pub fn angle(&self, c: u32) -> f64 {
        c as f64 * TAU / self.per_electrical as f64
    }

    /// The speed estimate after a speed-loop instant at count `c` [rad/s]. Before the
    /// first instant the rig is taken to have turned at `w_m0` (the plant's speed at the
    /// first instant) over one window, so a run that starts at speed measures it at once.
    pub fn speed(&self, state: &mut EncoderState, c: u32, w_m0: f64, p: f64) -> f64 {
        let n = self.per_electrical as i64;
        let last = state.last.map_or_else(
            || self.count(self.angle(c) - p * w_m0 * self.window) as i64,
            |l| l as i64,
        );
        // The count difference wrapped into [-n/2, n/2): the shorter way round.
        let dn = (c as i64 - last + n / 2).rem_euclid(n) - n / 2;
        state.last = Some(c);
        state.w_m = dn as f64 * TAU / (self.counts as f64 * self.window);
        state.w_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adc_rounds_to_the_nearest_code_and_saturates() {
        // 12 bits over +-20 A: lsb = 40 / 4096 = 9.765625 mA (exact in binary).
        let adc = Adc::new(12, 20.0).unwrap();
        assert_eq!(adc.lsb, 0.009765625);
        assert_eq!(adc.convert(0.0), 0.0);
        assert_eq!(adc.convert(0.004), 0.0); // below half an LSB: mid-tread
        assert_eq!(adc.convert(0.005), 0.009765625);
        assert_eq!(adc.convert(1.0), 102.0 * 0.009765625); // 102.4 codes
        assert_eq!(adc.convert(-1.0), -102.0 * 0.009765625);
        assert_eq!(adc.convert(25.0), 2047.0 * 0.009765625); // top code
        assert_eq!(adc.convert(-25.0), -20.0);
        assert!(Adc::new(0, 20.0).is_err() && Adc::new(12, 0.0).is_err());
    }

    #[test]
    fn encoder_counts_angles_and_speed() {
        // 10000 counts, p = 4: 2500 counts per electrical revolution.
        let e = Encoder::new(10_000, 4, 300e-6).unwrap();
        assert_eq!(e.per_electrical, 2500);
        assert_eq!(e.count(0.0), 0);
        assert_eq!(e.count(1.0), 397); // 1 / 2 pi * 2500 = 397.887
        assert_eq!(e.count(-1e-12), 2499);
        assert_eq!(e.angle(397), 397.0 * TAU / 2500.0);
        let mut s = EncoderState::default();
        // First instant at count 100, 1000 rpm: the window before it spans
        // 4 * 104.72 * 300e-6 = 0.12566 rad = 50.0 counts.
        let w0 = 1000.0 * TAU / 60.0;
        let w = e.speed(&mut s, 100, w0, 4.0);
        assert_eq!(s.last, Some(100));
        let dn = (w * 10_000.0 * 300e-6 / TAU).round();
        assert!(dn == 50.0 || dn == 51.0, "{dn}");
        // Across the wrap: 2490 -> 10 is +20 counts: 20 * 2 pi / (10000 * 300 us).
        s.last = Some(2490);
        let w = e.speed(&mut s, 10, 0.0, 4.0);
        assert_eq!(w, 20.0 * TAU / (10_000.0 * 300e-6));
        // Backwards: 10 -> 2495 is -15 counts.
        let w = e.speed(&mut s, 2495, 0.0, 4.0);
        assert_eq!(w, -15.0 * TAU / (10_000.0 * 300e-6));
        assert!(Encoder::new(10_001, 4, 1e-3).is_err());
    }
}
