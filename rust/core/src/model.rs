//! The controller's prediction model and delay compensation (spec §3, paper eq. 4-7).
//!
//! Forward Euler with `G = Ts/Ld`, `H = Ts/Lq`:
//! ```text
//! id' = (1 - Rs G) id + Lq G w_e iq + G ud
//! iq' = -Ld H w_e id + (1 - Rs H) iq + H uq - psi_f H w_e
//! ```
//! split into a free response (the same for the eight children of a node) and an input
//! term (one per state and horizon step). The order of every operation is fixed here and
//! mirrored by `pmsm_fcs.reference`, so both agree bit for bit.

use crate::math::{sin_cos, sqrt};
use crate::params::MotorParams;
use crate::switching::{voltages_ab, N_STATES};
use nalgebra::Vector2;

/// The per-controller constants of eq. 4-5.
#[derive(Clone, Copy, Debug)]
pub struct PredictionModel {
    ts: f64,
    a_d: f64,
    a_q: f64,
    lq_g: f64,
    ld_h: f64,
    psi_h: f64,
    /// `G u_a`, `G u_b`, `H u_a`, `H u_b` of each state.
    g_ua: [f64; N_STATES],
    g_ub: [f64; N_STATES],
    h_ua: [f64; N_STATES],
    h_ub: [f64; N_STATES],
    /// Upper bounds of `|G ud_j|` and `|H uq_j|` over all states and angles.
    bound: Vector2<f64>,
}

/// The speed-dependent coefficients of eq. 4-5 at one electrical speed.
#[derive(Clone, Copy, Debug)]
pub struct SpeedTerms {
    b_d: f64,
    c_q: f64,
    f_q: f64,
}

/// Input terms `(G ud, H uq)` of the eight states at one horizon step, one array per
/// axis, so that the eight children of a node are computed lane by lane (SIMD).
#[derive(Clone, Copy, Debug)]
pub struct StepInputs {
    /// `G ud` of each state.
    pub d: [f64; N_STATES],
    /// `H uq` of each state.
    pub q: [f64; N_STATES],
}

/// Relative margin of [`PredictionModel::input_bound`] over the exact bound: it covers the
/// rounding of the rotation (a few ulps) and of the bound itself.
const BOUND_MARGIN: f64 = 1.0 / 1048576.0;
/// Absolute margin of the bound: eight of the smallest subnormals, for motors whose input
/// terms are so small (subnormal) that rounding errors are absolute, not relative
/// (each product and sum of an input term errs by at most half of the smallest one).
const BOUND_FLOOR: f64 = 8.0 * f64::from_bits(1);

impl PredictionModel {
    pub fn new(motor: &MotorParams, ts: f64) -> Self {
        let g = ts / motor.ld;
        let h = ts / motor.lq;
        let u = voltages_ab(motor.vdc);
        Self {
            ts,
            a_d: 1.0 - motor.rs * g,
            a_q: 1.0 - motor.rs * h,
            lq_g: motor.lq * g,
            ld_h: motor.ld * h,
            psi_h: motor.psi_f * h,
            bound: Vector2::new(
                g * max_norm(&u) * (1.0 + BOUND_MARGIN) + BOUND_FLOOR,
                h * max_norm(&u) * (1.0 + BOUND_MARGIN) + BOUND_FLOOR,
            ),
            g_ua: u.map(|v| g * v.x),
            g_ub: u.map(|v| g * v.y),
            h_ua: u.map(|v| h * v.x),
            h_ub: u.map(|v| h * v.y),
        }
    }

    /// Upper bounds of `|G ud_j|` and `|H uq_j|` of every state at every angle whose
    /// cosine and sine come from [`PredictionModel::horizon_inputs`] (finite inputs).
    ///
    /// `|fl(fl(a c) + fl(b s))| <= sqrt(a^2 + b^2) sqrt(c^2 + s^2) (1 + eps)^2`, and the
    /// successive rotations keep `c^2 + s^2` within a few ulps of 1, so `G |u_j|` with a
    /// relative margin of 2^-20 bounds every input term that the search adds.
    #[inline(always)]
    pub fn input_bound(&self) -> Vector2<f64> {
        self.bound
    }

    /// The coefficients that depend on `w_e`, held constant over the horizon.
    #[inline(always)]
    pub fn at_speed(&self, w_e: f64) -> SpeedTerms {
        SpeedTerms {
            b_d: self.lq_g * w_e,
            c_q: -(self.ld_h * w_e),
            f_q: self.psi_h * w_e,
        }
    }

    /// The free response as `A i + (0, -f_q)`: `([a11, a12, a21, a22], f_q)` at one speed
    /// (the bounds of sphere decoding, `search::bounds`).
    pub fn matrix(&self, s: &SpeedTerms) -> ([f64; 4], f64) {
        ([self.a_d, s.b_d, s.c_q, self.a_q], s.f_q)
    }

    /// The prediction with zero voltage: eq. 4-5 without the `G ud`, `H uq` terms.
    #[inline(always)]
    pub fn free_response(&self, s: &SpeedTerms, i: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(
            self.a_d * i.x + s.b_d * i.y,
            (s.c_q * i.x + self.a_q * i.y) - s.f_q,
        )
    }

    /// `(G ud, H uq)` of state `j` with the voltage rotated into dq at an angle of
    /// cosine `c` and sine `s` (Park: `ud = ua c + ub s`, `uq = ub c - ua s`).
    #[inline(always)]
    pub fn input_term(&self, j: usize, c: f64, s: f64) -> Vector2<f64> {
        Vector2::new(
            self.g_ua[j] * c + self.g_ub[j] * s,
            self.h_ub[j] * c - self.h_ua[j] * s,
        )
    }

    /// Delay compensation (spec §3): `i(k+1)` from `i(k)` under the state `applied`, which
    /// the inverter holds during [k, k+1), rotated with `theta_e(k)`.
    #[inline(always)]
    pub fn compensate_delay(
        &self,
        s: &SpeedTerms,
        i: Vector2<f64>,
        applied: usize,
        cos_theta: f64,
        sin_theta: f64,
    ) -> Vector2<f64> {
        self.free_response(s, i) + self.input_term(applied, cos_theta, sin_theta)
    }

    /// Input terms for steps n = 1..=H. Step n is rotated with
    /// `theta_e + (n + angle_offset) w_e Ts`; step 1 is reached from `theta_e` by one
    /// rotation of `(1 + angle_offset) w_e Ts` and each later step by one of `w_e Ts`, so
    /// a decision costs two or three sine-cosine pairs whatever the horizon.
    ///
    /// Also returns whether the terms are finite (they are not when `w_e Ts` overflows).
    #[inline(always)]
    pub fn horizon_inputs<const H: usize>(
        &self,
        w_e: f64,
        cos_theta: f64,
        sin_theta: f64,
        angle_offset: f64,
    ) -> ([StepInputs; H], bool) {
        let delta = w_e * self.ts;
        let (sd, cd) = sin_cos(delta);
        let (s1, c1) = if angle_offset == 0.0 {
            (sd, cd)
        } else {
            sin_cos((1.0 + angle_offset) * delta)
        };
        // Sines and cosines are within [-1, 1] or NaN, so the sum is finite unless one is NaN.
        let finite = (sd + cd + s1 + c1).is_finite();
        let mut c = cos_theta * c1 - sin_theta * s1;
        let mut s = sin_theta * c1 + cos_theta * s1;
        let mut out = [StepInputs {
            d: [0.0; N_STATES],
            q: [0.0; N_STATES],
        }; H];
        for (n, step) in out.iter_mut().enumerate() {
            if n > 0 {
                let c_next = c * cd - s * sd;
                s = s * cd + c * sd;
                c = c_next;
            }
            for j in 0..N_STATES {
                step.d[j] = self.g_ua[j] * c + self.g_ub[j] * s;
                step.q[j] = self.h_ub[j] * c - self.h_ua[j] * s;
            }
        }
        (out, finite)
    }
}

/// `max_j |u_j|` of the state voltages, scaled by the larger component so that the
/// squares neither underflow (a subnormal-scale `V_dc`) nor overflow (a huge one).
fn max_norm(u: &[Vector2<f64>; N_STATES]) -> f64 {
    u.iter()
        .map(|v| {
            let m = f64::max(v.x.abs(), v.y.abs());
            if m == 0.0 {
                0.0
            } else {
                let (a, b) = (v.x / m, v.y / m);
                m * sqrt(a * a + b * b)
            }
        })
        .fold(0.0, f64::max)
}
