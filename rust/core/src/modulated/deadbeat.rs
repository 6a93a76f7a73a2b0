//! `deadbeat`: the voltage that puts the predicted current on the reference one period
//! after the delay, `i(k+2) = i*` on the exact discrete model (spec "Modulated current
//! controllers"); the caller limits it to the modulator's range.

use super::model::{Cx, Period};

#[inline(always)]
pub(super) fn voltage(period: &Period, i_next: Cx, i_ref: Cx) -> Cx {
    period.voltage_for(i_next, i_ref)
}
