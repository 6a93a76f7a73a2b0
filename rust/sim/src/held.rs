//! The exact current at held speed over an interval of any length `tau` (spec, "The
//! edges plant"): the i-rows of `exp(M tau)` for `z = (i_d, i_q, u_d, u_q, 1)` in closed
//! form, so that the pieces between switching edges, whose lengths change every period,
//! cost a few exponentials each instead of a matrix exponential.
//!
//! With `w_e` held, `i' = A i + B u + c` (paper eq. 1-2 in dq), `A = [[-Rs/Ld, w_e Lq/Ld],
//! [-w_e Ld/Lq, -Rs/Lq]]`, `B = diag(1/Ld, 1/Lq)`, `c = (0, -w_e psi_f / Lq)`, and the dq
//! voltage of an alpha-beta vector held over the piece obeys `u' = W u`, `W = [[0, w_e],
//! [-w_e, 0]]`. A particular solution is `P u(t) + i_c` with `P W - A P = B` (a Sylvester
//! equation, solvable since `Rs > 0` keeps the eigenvalues of `A` off the imaginary axis
//! where those of `W` lie) and `i_c = -A^-1 c`, so
//! ```text
//! i(tau) = Phi (i0 - P u0 - i_c) + P R(tau) u0 + i_c,   Phi = exp(A tau),
//! R(tau) = exp(W tau) = [[cos w_e tau, sin w_e tau], [-sin w_e tau, cos w_e tau]].
//! ```
//! `Phi` of the 2 x 2 `A`: with `m = tr A / 2`, `N = A - m I` and `N^2 = delta I`,
//! `Phi = exp(m tau) (C I + S N)`, `C = cosh(s tau)`, `S = sinh(s tau) / s`, `s = sqrt
//! delta` (cos and sin for `delta < 0`; `C = 1`, `S = tau` for `delta = 0`).

use crate::expm::Mat5;
use pmsm_fcs_core::MotorParams;

/// The held-speed system matrix `M` of `(i_d, i_q, u_d, u_q, 1)` (paper eq. 1-2, `w_e`
/// held; the dq voltage of a constant alpha-beta vector seen from a frame turning at
/// `w_e`), whose exponential the plant takes for a whole period.
pub(crate) fn system(motor: &MotorParams, w_e: f64) -> Mat5 {
    let (rs, ld, lq, psi_f) = (motor.rs, motor.ld, motor.lq, motor.psi_f);
    let mut a: Mat5 = [[0.0; 5]; 5];
    a[0][0] = -rs / ld;
    a[0][1] = w_e * lq / ld;
    a[0][2] = 1.0 / ld;
    a[1][0] = -w_e * ld / lq;
    a[1][1] = -rs / lq;
    a[1][3] = 1.0 / lq;
    a[1][4] = -w_e * psi_f / lq;
    a[2][3] = w_e;
    a[3][2] = -w_e;
    a
}

/// The held-speed current dynamics of one motor at one electrical speed, solved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Exact {
    w_e: f64,
    /// `A - m I = [[n11, a12], [a21, -n11]]`.
    m: f64,
    n11: f64,
    a12: f64,
    a21: f64,
    delta: f64,
    /// `P` row-major and `i_c`.
    p: [[f64; 2]; 2],
    i_c: [f64; 2],
}

impl Exact {
    /// The solution for `motor` (validated: `Rs, Ld, Lq > 0`) at the held `w_e` [rad/s].
    pub(crate) fn new(motor: &MotorParams, w_e: f64) -> Self {
        let (rs, ld, lq, psi) = (motor.rs, motor.ld, motor.lq, motor.psi_f);
        let (a11, a12, a21, a22) = (-rs / ld, w_e * lq / ld, -w_e * ld / lq, -rs / lq);
        let m = 0.5 * (a11 + a22);
        let n11 = 0.5 * (a11 - a22);
        // P W - A P = B, unknowns (p11, p12, p21, p22): the four entries of the equation.
        let sys = [
            [-a11, -w_e, -a12, 0.0, 1.0 / ld],
            [w_e, -a11, 0.0, -a12, 0.0],
            [-a21, 0.0, -a22, -w_e, 0.0],
            [0.0, -a21, w_e, -a22, 1.0 / lq],
        ];
        let [p11, p12, p21, p22] = solve4(sys);
        let c_q = -w_e * psi / lq;
        let det = a11 * a22 - a12 * a21;
        // i_c = -A^-1 (0, c_q).
        let i_c = [a12 * c_q / det, -a11 * c_q / det];
        Self {
            w_e,
            m,
            n11,
            a12,
            a21,
            delta: n11 * n11 + a12 * a21,
            p: [[p11, p12], [p21, p22]],
            i_c,
        }
    }

    /// `exp(A tau)`, row-major.
    fn phi(&self, tau: f64) -> [[f64; 2]; 2] {
        let (c, s) = if self.delta > 0.0 {
            let r = self.delta.sqrt();
            ((r * tau).cosh(), (r * tau).sinh() / r)
        } else if self.delta < 0.0 {
            let r = (-self.delta).sqrt();
            ((r * tau).cos(), (r * tau).sin() / r)
        } else {
            (1.0, tau)
        };
        let e = (self.m * tau).exp();
        [
            [e * (c + s * self.n11), e * s * self.a12],
            [e * s * self.a21, e * (c - s * self.n11)],
        ]
    }

    /// The i_d and i_q rows of `exp(M tau)` for `(i_d, i_q, u_d, u_q, 1)`.
    pub(crate) fn rows(&self, tau: f64) -> [[f64; 5]; 2] {
        let phi = self.phi(tau);
        let (sn, cs) = (self.w_e * tau).sin_cos();
        let rot = [[cs, sn], [-sn, cs]];
        let p = &self.p;
        let mut out = [[0.0; 5]; 2];
        for (i, row) in out.iter_mut().enumerate() {
            for j in 0..2 {
                row[j] = phi[i][j];
                // (P R - Phi P)_ij
                row[2 + j] = p[i][0] * rot[0][j] + p[i][1] * rot[1][j]
                    - (phi[i][0] * p[0][j] + phi[i][1] * p[1][j]);
            }
            // ((I - Phi) i_c)_i
            row[4] = self.i_c[i] - (phi[i][0] * self.i_c[0] + phi[i][1] * self.i_c[1]);
        }
        out
    }
}

/// `(i_d, i_q)` after `rows` from `(i_d, i_q)` with the dq voltage `(v_d, v_q)` at the start.
#[inline]
pub(crate) fn apply(rows: &[[f64; 5]; 2], i_d: f64, i_q: f64, v_d: f64, v_q: f64) -> (f64, f64) {
    let [r, s] = rows;
    (
        r[0] * i_d + r[1] * i_q + r[2] * v_d + r[3] * v_q + r[4],
        s[0] * i_d + s[1] * i_q + s[2] * v_d + s[3] * v_q + s[4],
    )
}

/// The solution of the 4 x 4 system `[A | b]` by Gaussian elimination with partial
/// pivoting (the Sylvester system above is regular for `Rs > 0`).
fn solve4(mut a: [[f64; 5]; 4]) -> [f64; 4] {
    for col in 0..4 {
        let pivot = (col..4)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, pivot);
        let top = a[col];
        for row in a.iter_mut().skip(col + 1) {
            let f = row[col] / top[col];
            for (r, t) in row.iter_mut().zip(top).skip(col) {
                *r -= f * t;
            }
        }
    }
    let mut x = [0.0; 4];
    for row in (0..4).rev() {
        let mut s = a[row][4];
        for k in row + 1..4 {
            s -= a[row][k] * x[k];
        }
        x[row] = s / a[row][row];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expm::expm;

    #[test]
    fn closed_form_rows_are_the_matrix_exponential() {
        // Surface and salient motors (delta < 0, > 0), standstill (delta = 0 for the
        // surface motor), short and long pieces.
        let paper = MotorParams::paper();
        let motors = [
            paper,
            MotorParams {
                ld: 5e-3,
                lq: 12e-3,
                ..paper
            },
            MotorParams {
                ld: 12e-3,
                lq: 5e-3,
                rs: 40.0,
                ..paper
            },
        ];
        for m in motors {
            for w_e in [0.0, 1e-3, 418.9, -2500.0, 2e4] {
                let exact = Exact::new(&m, w_e);
                for tau in [0.0, 1e-9, 3.7e-6, 30e-6, 1e-3] {
                    let want = expm(&system(&m, w_e).map(|row| row.map(|x| x * tau)));
                    let got = exact.rows(tau);
                    for i in 0..2 {
                        for j in 0..5 {
                            // Entries in 1, A/V and A: a current of 10 A and 300 V
                            // move by at most 1e-10 A through these differences (both
                            // sides round; the expm squares up to 7 times at 1 ms).
                            let scale = [10.0, 10.0, 300.0, 300.0, 1.0][j];
                            let err = (got[i][j] - want[i][j]).abs() * scale;
                            assert!(err < 1e-10, "{m:?} w_e {w_e} tau {tau} [{i}][{j}]: {err}");
                        }
                    }
                }
            }
        }
    }
}
