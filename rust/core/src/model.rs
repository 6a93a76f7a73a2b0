//! The controller's prediction model and delay compensation (SPEC 3, paper eq. 4-7).
//!
//! Forward Euler with `G = Ts/Ld`, `H = Ts/Lq`:
//! ```text
//! id' = (1 - Rs G) id + Lq G w_e iq + G ud
//! iq' = -Ld H w_e id + (1 - Rs H) iq + H uq - psi_f H w_e
//! ```
//! split into a free response (the same for the eight children of a node) and an input
//! term (one per state and horizon step). The order of every operation is fixed here and
//! mirrored by `pmsm_fcs.reference`, so both agree bit for bit.

use crate::math::sin_cos;
use crate::params::{MotorParams, MAX_HORIZON};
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
    /// `(G u_a, G u_b)` of each state.
    g_u: [Vector2<f64>; N_STATES],
    /// `(H u_a, H u_b)` of each state.
    h_u: [Vector2<f64>; N_STATES],
}

/// The speed-dependent coefficients of eq. 4-5 at one electrical speed.
#[derive(Clone, Copy, Debug)]
pub struct SpeedTerms {
    b_d: f64,
    c_q: f64,
    f_q: f64,
}

/// Input terms `(G ud, H uq)` of every state at every horizon step of one decision.
pub type HorizonInputs = [[Vector2<f64>; N_STATES]; MAX_HORIZON];

impl PredictionModel {
    pub fn new(motor: &MotorParams, ts: f64) -> Self {
        let g = ts / motor.ld;
        let h = ts / motor.lq;
        let u = voltages_ab(motor.vdc);
        let mut g_u = [Vector2::zeros(); N_STATES];
        let mut h_u = [Vector2::zeros(); N_STATES];
        for j in 0..N_STATES {
            g_u[j] = Vector2::new(g * u[j].x, g * u[j].y);
            h_u[j] = Vector2::new(h * u[j].x, h * u[j].y);
        }
        Self {
            ts,
            a_d: 1.0 - motor.rs * g,
            a_q: 1.0 - motor.rs * h,
            lq_g: motor.lq * g,
            ld_h: motor.ld * h,
            psi_h: motor.psi_f * h,
            g_u,
            h_u,
        }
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
        let g = self.g_u[j];
        let h = self.h_u[j];
        Vector2::new(g.x * c + g.y * s, h.y * c - h.x * s)
    }

    /// Delay compensation (SPEC 3): `i(k+1)` from `i(k)` under the state `applied`, which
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

    /// Input terms for steps n = 1..=horizon. Step n is rotated with
    /// `theta_e + (n + angle_offset) w_e Ts`; step 1 is reached from `theta_e` by one
    /// rotation of `(1 + angle_offset) w_e Ts` and each later step by one of `w_e Ts`, so
    /// a decision costs two or three sine-cosine pairs whatever the horizon.
    #[inline(always)]
    pub fn horizon_inputs(
        &self,
        horizon: usize,
        w_e: f64,
        cos_theta: f64,
        sin_theta: f64,
        angle_offset: f64,
        out: &mut HorizonInputs,
    ) {
        let delta = w_e * self.ts;
        let (sd, cd) = sin_cos(delta);
        let (s1, c1) = if angle_offset == 0.0 {
            (sd, cd)
        } else {
            sin_cos((1.0 + angle_offset) * delta)
        };
        let mut c = cos_theta * c1 - sin_theta * s1;
        let mut s = sin_theta * c1 + cos_theta * s1;
        for (n, level) in out.iter_mut().enumerate().take(horizon) {
            if n > 0 {
                let c_next = c * cd - s * sd;
                s = s * cd + c * sd;
                c = c_next;
            }
            for (j, term) in level.iter_mut().enumerate() {
                *term = self.input_term(j, c, s);
            }
        }
    }
}
