//! The current references of a drive: the d-axis rule ([`DAxis`], MTPA) and the default
//! limit of the speed loop's `iq*`.

use pmsm_fcs_core::MotorParams;

/// How a drive's d-axis current reference follows from its q-axis one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DAxis {
    /// `id* = ` the given constant [A] (0 by default: the usual choice for a surface motor).
    Constant(f64),
    /// Maximum torque per ampere on the controller's model of the motor, [`mtpa_i_d`].
    Mtpa,
}

impl Default for DAxis {
    fn default() -> Self {
        DAxis::Constant(0.0)
    }
}

impl DAxis {
    /// `id*` for `iq*` on the controller's `motor`.
    #[inline]
    pub fn i_d_ref(self, motor: &MotorParams, i_q_ref: f64) -> f64 {
        match self {
            DAxis::Constant(v) => v,
            DAxis::Mtpa => mtpa_i_d(motor, i_q_ref),
        }
    }
}

/// The maximum-torque-per-ampere d-axis current for the q-axis current `i_q` [A].
///
/// `T_e ~ psi_f i_q + (Ld - Lq) i_d i_q` (eq. 3) at a fixed `|i|` is largest where its
/// derivative along the current circle vanishes: with `a = Lq - Ld`,
/// `psi_f i_d - a (i_d^2 - i_q^2) = 0`, whose root of the right sign is
/// `i_d = (psi_f - sqrt(psi_f^2 + 4 a^2 i_q^2)) / (2 a)` (Morimoto, Takeda, Hirasa,
/// Taniguchi, IEEE Trans. Ind. Appl. 26(5), 1990, eq. 5, which writes the same point as
/// `(psi_f - sqrt(psi_f^2 + 8 a^2 I^2)) / (4 a)` of the amplitude `I`). Computed as
/// `-2 a i_q^2 / (psi_f + sqrt(psi_f^2 + 4 a^2 i_q^2))`, the same value without the
/// cancellation, which gives 0 for a non-salient motor (`a = 0`): negative `i_d` for
/// `Lq > Ld`, positive for `Ld > Lq`.
#[inline]
pub fn mtpa_i_d(motor: &MotorParams, i_q: f64) -> f64 {
    let a = motor.lq - motor.ld;
    let psi = motor.psi_f;
    -2.0 * a * i_q * i_q / (psi + (psi * psi + 4.0 * a * a * i_q * i_q).sqrt())
}

/// The default limit of the speed loop's `iq*` [A] for the controller's `motor` and
/// period `ts`: `i_max` less the one-period ripple bound `2 vdc ts / (3 sqrt(3) L)`,
/// `L = min(Ld, Lq)`, and never below `i_max / 2`.
///
/// The cost removes every candidate whose predicted `|i_d|` or `|i_q|` exceeds `i_max`
/// (spec §4), so a reference at `i_max` loses every candidate whose ripple crosses it and
/// the mean current falls short (paper motor, `single`, 1000 rpm: mean `i_q` 9.72 A at
/// `iq* = 10 A`). In one period the eight states move the predicted current to the
/// centre and the six corners of a hexagon of radius `R = 2 vdc ts / (3 L)` (the largest
/// voltage vector, `2 vdc / 3`, over `ts` on the inductance); any reference inside it is
/// within `R / sqrt(3)` (the circumradius of the hexagon's triangles) of one of them, so
/// the candidate nearest the reference stays below `i_max` when the reference is
/// `R / sqrt(3)` below it. For the paper's motor at 30 us that is 0.42 A (limit 9.58 A;
/// the largest one-period step measured in closed loop is 0.43 A). The floor keeps a
/// usable reference for a motor whose step is as large as its limit.
pub fn default_i_q_limit(motor: &MotorParams, ts: f64) -> f64 {
    let margin = 2.0 * motor.vdc * ts / (3.0 * 3f64.sqrt() * motor.ld.min(motor.lq));
    (motor.i_max - margin).max(0.5 * motor.i_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mtpa_zeroes_the_torque_derivative_on_the_current_circle() {
        let m = MotorParams {
            ld: 5e-3,
            lq: 12e-3,
            ..MotorParams::paper()
        };
        let i_q: f64 = 7.0;
        let i_d = mtpa_i_d(&m, i_q);
        assert!(i_d < 0.0);
        // psi_f i_d - (Lq - Ld) (i_d^2 - i_q^2) = 0 (the condition of the docs).
        let a = m.lq - m.ld;
        assert!((m.psi_f * i_d - a * (i_d * i_d - i_q * i_q)).abs() < 1e-12);
        assert_eq!(mtpa_i_d(&MotorParams::paper(), i_q), 0.0);
        assert_eq!(DAxis::Constant(-1.5).i_d_ref(&m, i_q), -1.5);
        assert_eq!(DAxis::default().i_d_ref(&m, i_q), 0.0);
    }

    #[test]
    fn default_limit_is_the_ripple_bound_below_i_max() {
        let m = MotorParams::paper();
        let r = 2.0 * m.vdc * 30e-6 / (3.0 * m.ld);
        let got = default_i_q_limit(&m, 30e-6);
        assert!((got - (m.i_max - r / 3f64.sqrt())).abs() < 1e-12);
        assert!((9.57..9.58).contains(&got));
        let tiny = MotorParams { i_max: 0.1, ..m };
        assert_eq!(default_i_q_limit(&tiny, 30e-6), 0.05);
    }
}
