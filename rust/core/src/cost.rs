//! The stage cost (SPEC 4, paper eq. 8-9 and 12-13).

use crate::math::abs;
use nalgebra::Vector2;

/// What the stage cost needs besides the prediction.
#[derive(Clone, Copy, Debug)]
pub struct CostTerms {
    /// Current reference `(id*, iq*)`.
    pub reference: Vector2<f64>,
    pub i_max: f64,
    pub lambda_sw: f64,
}

impl CostTerms {
    /// `g = |id* - id| + |iq* - iq| (+ lambda_sw * transitions)`, and `+inf` when
    /// `|id| > i_max` or `|iq| > i_max` (eq. 9, with absolute values). The limit test is
    /// written so that a NaN prediction also counts as a violation: a cost is never NaN.
    #[inline(always)]
    pub fn stage(&self, i: Vector2<f64>, transitions: u32) -> f64 {
        let g = if abs(i.x) <= self.i_max && abs(i.y) <= self.i_max {
            abs(self.reference.x - i.x) + abs(self.reference.y - i.y)
        } else {
            f64::INFINITY
        };
        if self.lambda_sw != 0.0 {
            g + self.lambda_sw * transitions as f64
        } else {
            g
        }
    }
}
