//! `modulation_limit`: the exact periodic steady-state voltage of the references,
//! `u_c = ((1 - Phi) i* - E) / Gamma` (the current held at `i*` from sample to sample),
//! with no feedback from the measured current (spec "Modulated current controllers").
//! No PWM current controller at the same carrier distorts less, so it bounds the
//! modulated side of a comparison.

use super::model::{Cx, Period};

#[inline(always)]
pub(super) fn voltage(period: &Period, i_ref: Cx) -> Cx {
    period.voltage_for(i_ref, i_ref)
}
