//! PI speed controller with anti-windup.

use super::saturate;
use crate::params::{non_negative, positive, Error, MotorParams};

/// `iq* = sat(kp e + I)`, `e = w* - w_m`, with conditional-integration anti-windup: the
/// integrator advances by `ki ts e` unless the output applied was limited and `e` pushes
/// further into that limit, and it is clamped to `+-i_max`, so the output leaves the
/// limit as soon as the error reverses.
///
/// Tuning rule ([`SpeedPi::from_bandwidth`]): the mechanical plant is
/// `w_m' = iq / k - T_L / J`, `k = 2 J / (3 p psi_f)`; `kp = 2 alpha k`, `ki = alpha^2 k`
/// put both closed-loop poles at `-alpha` [rad/s].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedPi {
    kp: f64,
    ki: f64,
    ts: f64,
    i_max: f64,
    integral: f64,
}

impl SpeedPi {
    /// `kp` [A s/rad], `ki` [A/rad], `ts` the speed-loop period [s], `i_max` [A].
    pub fn new(kp: f64, ki: f64, ts: f64, i_max: f64) -> Result<Self, Error> {
        non_negative("kp", kp)?;
        non_negative("ki", ki)?;
        positive("ts", ts)?;
        positive("i_max", i_max)?;
        Ok(Self {
            kp,
            ki,
            ts,
            i_max,
            integral: 0.0,
        })
    }

    /// Both closed-loop poles at `-alpha` for the nominal inertia of `motor`.
    pub fn from_bandwidth(motor: &MotorParams, ts: f64, alpha: f64) -> Result<Self, Error> {
        motor.validate()?;
        positive("alpha", alpha)?;
        let k = motor.k_inertia();
        Self::new(2.0 * alpha * k, alpha * alpha * k, ts, motor.i_max)
    }

    pub fn kp(&self) -> f64 {
        self.kp
    }
    pub fn ki(&self) -> f64 {
        self.ki
    }
    pub fn ts(&self) -> f64 {
        self.ts
    }
    pub fn i_max(&self) -> f64 {
        self.i_max
    }
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Sets the integrator state (for a bumpless start).
    pub fn set_integral(&mut self, integral: f64) -> Result<(), Error> {
        if !integral.is_finite() {
            return Err(Error::parameter("integral", integral, "a finite number"));
        }
        self.integral = saturate(integral, self.i_max);
        Ok(())
    }

    /// The saturated `iq*` for speed reference `w_ref` and measured `w_m` [rad/s].
    /// With a non-finite input the output is the (saturated) integrator alone.
    pub fn output(&self, w_ref: f64, w_m: f64) -> f64 {
        let e = w_ref - w_m;
        if !e.is_finite() {
            return saturate(self.integral, self.i_max);
        }
        saturate(self.kp * e + self.integral, self.i_max)
    }

    /// Advances the integrator with the `iq*` actually applied.
    pub fn update(&mut self, w_ref: f64, w_m: f64, i_q_ref: f64) {
        let e = w_ref - w_m;
        if !(e.is_finite() && i_q_ref.is_finite()) {
            return;
        }
        let u = self.kp * e + self.integral;
        // Limited from above (u > applied) and e > 0, or from below and e < 0: hold.
        let winds_up = (u > i_q_ref && e > 0.0) || (u < i_q_ref && e < 0.0);
        if winds_up {
            return;
        }
        let next = saturate(self.integral + self.ki * self.ts * e, self.i_max);
        if next.is_finite() {
            self.integral = next;
        }
    }
}
