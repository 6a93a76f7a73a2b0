//! `foc`: synchronous-frame PI current control designed in discrete time (spec
//! "Modulated current controllers").
//!
//! On the predicted current `i(k+1)` (which removes the computation delay from the loop),
//! the voltage `u_c = (decay i(k+1) + g v - Phi i(k+1) - E) / Gamma` makes the next period
//! `i(k+2) = decay i(k+1) + g v`: the cross-coupling and the back-EMF are fed forward
//! exactly (to first order in `ts`, `u_d = v_d - w_e L i_q`,
//! `u_q = v_q + w_e L i_d + w_e psi_f`), and each axis is a real first-order plant. The PI
//! `v = kp e + I`, `I += ki ts e`, with the zero on the plant's pole
//! (`kp = R (1 - p) / (1 - decay)`, `ki = R (1 - p) / ts`, `p = exp(-2 pi f_c ts)`),
//! gives the closed loop `i(k+2) - i* = p (i(k+1) - i*)` at any speed and pulse number.
//! As `ts -> 0` the gains become `w_c L` and `w_c R`, the continuous-time rule.

use super::model::{Cx, DiscreteModel, Period};

/// `(kp, ki)` for the closed-loop bandwidth `f_c` [Hz].
pub(super) fn gains(model: &DiscreteModel, f_c: f64) -> (f64, f64) {
    let p = super::model::exp(-(2.0 * core::f64::consts::PI * f_c * model.ts));
    let kp = model.rs * (1.0 - p) / (1.0 - model.decay);
    (kp, model.rs * (1.0 - p) / model.ts)
}

/// The mid-period voltage and the error `i* - i(k+1)` the integrators advance by.
#[inline(always)]
pub(super) fn voltage(
    period: &Period,
    model: &DiscreteModel,
    kp: f64,
    integral: Cx,
    i_next: Cx,
    i_ref: Cx,
) -> (Cx, Cx) {
    let e = [i_ref[0] - i_next[0], i_ref[1] - i_next[1]];
    let v = [kp * e[0] + integral[0], kp * e[1] + integral[1]];
    let target = [
        model.decay * i_next[0] + model.g * v[0],
        model.decay * i_next[1] + model.g * v[1],
    ];
    (period.voltage_for(i_next, target), e)
}
