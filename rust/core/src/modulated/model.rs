//! The exact discrete-time model the modulated controllers are designed on (spec
//! "Modulated current controllers").
//!
//! In the rotor (dq) frame, as a complex vector `i = i_d + j i_q`, a surface PMSM is
//! `L di/dt = u - (R + j w_e L) i - j w_e psi_f` (docs/conventions.md). The inverter holds
//! an alpha-beta voltage over a period, which the rotor sees turning at `-w_e`; written with
//! `u_c`, its dq value at the period's middle, and `w_e` held, the exact solution is
//! ```text
//! i(k+1) = Phi i(k) + Gamma u_c(k) + E
//! Phi   = exp(-R Ts / L) exp(-j w_e Ts)
//! Gamma = (1 - exp(-R Ts / L)) / R  exp(-j w_e Ts / 2)
//! E     = -j w_e psi_f (1 - Phi) / (R + j w_e L)
//! ```
//! A salient motor is modelled with the mean inductance `L = (Ld + Lq) / 2`.

use crate::math::sin_cos;
use crate::params::MotorParams;

/// A complex number as `[re, im]`; the operations are written out so that
/// `pmsm_fcs.reference.modulated` repeats them bit for bit.
pub(crate) type Cx = [f64; 2];

#[inline(always)]
pub(crate) fn mul(a: Cx, b: Cx) -> Cx {
    [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]]
}

#[inline(always)]
pub(crate) fn div(a: Cx, b: Cx) -> Cx {
    let n = b[0] * b[0] + b[1] * b[1];
    [
        (a[0] * b[0] + a[1] * b[1]) / n,
        (a[1] * b[0] - a[0] * b[1]) / n,
    ]
}

/// `exp(j x)`.
#[inline(always)]
pub(crate) fn turn(x: f64) -> Cx {
    let (s, c) = sin_cos(x);
    [c, s]
}

/// The constants of the model for one motor and period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct DiscreteModel {
    pub ts: f64,
    pub rs: f64,
    pub l: f64,
    pub psi_f: f64,
    /// `exp(-R Ts / L)`, the decay of the current over a period.
    pub decay: f64,
    /// `(1 - decay) / R`: the current one period of a constant voltage adds, per volt.
    pub g: f64,
}

/// The speed-dependent terms at one `w_e`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Period {
    pub phi: Cx,
    pub gamma: Cx,
    pub e: Cx,
}

impl DiscreteModel {
    pub fn new(motor: &MotorParams, ts: f64) -> Self {
        let l = 0.5 * (motor.ld + motor.lq);
        let decay = exp(-(motor.rs * ts / l));
        Self {
            ts,
            rs: motor.rs,
            l,
            psi_f: motor.psi_f,
            decay,
            g: (1.0 - decay) / motor.rs,
        }
    }

    pub fn at(&self, w_e: f64) -> Period {
        let wt = w_e * self.ts;
        let r = turn(-wt);
        let phi = [self.decay * r[0], self.decay * r[1]];
        let h = turn(-(0.5 * wt));
        let gamma = [self.g * h[0], self.g * h[1]];
        let emf = mul([0.0, -(w_e * self.psi_f)], [1.0 - phi[0], -phi[1]]);
        let e = div(emf, [self.rs, w_e * self.l]);
        Period { phi, gamma, e }
    }
}

impl Period {
    /// `i(k+1)` from `i(k)` and the mid-period dq voltage `u_c(k)`.
    #[inline(always)]
    pub fn predict(&self, i: Cx, u_c: Cx) -> Cx {
        let a = mul(self.phi, i);
        let b = mul(self.gamma, u_c);
        [a[0] + b[0] + self.e[0], a[1] + b[1] + self.e[1]]
    }

    /// The mid-period dq voltage `u_c` that takes the current from `i` to `target` in one
    /// period: `(target - Phi i - E) / Gamma`.
    #[inline(always)]
    pub fn voltage_for(&self, i: Cx, target: Cx) -> Cx {
        let a = mul(self.phi, i);
        div(
            [target[0] - a[0] - self.e[0], target[1] - a[1] - self.e[1]],
            self.gamma,
        )
    }
}

#[cfg(feature = "std")]
pub(crate) fn exp(x: f64) -> f64 {
    x.exp()
}

#[cfg(not(feature = "std"))]
pub(crate) fn exp(x: f64) -> f64 {
    libm::exp(x)
}
