//! Classical RK4 for the free-speed plant, for L drives in lock-step.
//!
//! The state is augmented with the dq voltage `(v_d, v_q)` of the alpha-beta vector held
//! over the period, which obeys `v_d' = w_e v_q`, `v_q' = -w_e v_d`: one cos/sin per
//! period instead of one per stage, as accurate as the rest of the step. (The oracle in
//! `tests/oracle/plant.py` repeats these expressions in this order.)
//!
//! Each lane is an independent drive with its own parameters; the lanes only share the
//! step size. Stepping several at once lets the CPU overlap their dependency chains (one
//! RK4 step of one drive is a long serial chain), and each lane still sees exactly the
//! operations of a lone drive.

use crate::state::PlantState;
use pmsm_fcs_core::MotorParams;

/// Constants of the right-hand side per lane, premultiplied once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Rk4<const L: usize> {
    rs: [f64; L],
    ld_p: [f64; L],
    lq_p: [f64; L],
    psi_p: [f64; L],
    p: [f64; L],
    b: [f64; L],
    inv_ld: [f64; L],
    inv_lq: [f64; L],
    inv_j: [f64; L],
    k_t: [f64; L],
    kd_t: [f64; L],
    pub(crate) substeps: u32,
}

impl Rk4<1> {
    pub(crate) fn new(m: &MotorParams, substeps: u32) -> Self {
        let p = m.p as f64;
        Self {
            rs: [m.rs],
            ld_p: [p * m.ld],
            lq_p: [p * m.lq],
            psi_p: [p * m.psi_f],
            p: [p],
            b: [m.b],
            inv_ld: [1.0 / m.ld],
            inv_lq: [1.0 / m.lq],
            inv_j: [1.0 / m.j],
            k_t: [1.5 * p * m.psi_f],
            kd_t: [1.5 * p * (m.ld - m.lq)],
            substeps,
        }
    }
}

impl Rk4<1> {
    /// `(i_d', i_q', w_m', theta_e')` at `x` with the dq voltage `(v_d, v_q)` and load
    /// `t_l`: the right-hand side the integrator evaluates.
    pub(crate) fn derivative(&self, x: &PlantState, v_d: f64, v_q: f64, t_l: f64) -> [f64; 4] {
        let k = self.rhs(&[[x.i_d], [x.i_q], [x.w_m], [v_d], [v_q]], &[t_l]);
        [k[0][0], k[1][0], k[2][0], k[3][0]]
    }
}

impl<const L: usize> Rk4<L> {
    /// The lanes of `one` side by side, or `None` if their substeps differ.
    pub(crate) fn gather(one: [&Rk4<1>; L]) -> Option<Self> {
        let substeps = one.first().map_or(1, |c| c.substeps);
        if one.iter().any(|c| c.substeps != substeps) {
            return None;
        }
        Some(Self {
            rs: one.map(|c| c.rs[0]),
            ld_p: one.map(|c| c.ld_p[0]),
            lq_p: one.map(|c| c.lq_p[0]),
            psi_p: one.map(|c| c.psi_p[0]),
            p: one.map(|c| c.p[0]),
            b: one.map(|c| c.b[0]),
            inv_ld: one.map(|c| c.inv_ld[0]),
            inv_lq: one.map(|c| c.inv_lq[0]),
            inv_j: one.map(|c| c.inv_j[0]),
            k_t: one.map(|c| c.k_t[0]),
            kd_t: one.map(|c| c.kd_t[0]),
            substeps,
        })
    }

    /// The derivative of `(i_d, i_q, w_m, theta_e, v_d, v_q)` in every lane.
    #[inline(always)]
    fn rhs(&self, z: &[[f64; L]; 5], t_l: &[f64; L]) -> [[f64; L]; 6] {
        let [i_d, i_q, w_m, vd, vq] = z;
        let mut out = [[0.0; L]; 6];
        for l in 0..L {
            let w_e = self.p[l] * w_m[l];
            out[0][l] =
                (vd[l] - self.rs[l] * i_d[l] + self.lq_p[l] * w_m[l] * i_q[l]) * self.inv_ld[l];
            out[1][l] =
                (vq[l] - self.rs[l] * i_q[l] - w_m[l] * (self.ld_p[l] * i_d[l] + self.psi_p[l]))
                    * self.inv_lq[l];
            out[2][l] =
                ((self.k_t[l] + self.kd_t[l] * i_d[l]) * i_q[l] - self.b[l] * w_m[l] - t_l[l])
                    * self.inv_j[l];
            out[3][l] = w_e;
            out[4][l] = w_e * vq[l];
            out[5][l] = -w_e * vd[l];
        }
        out
    }

    /// One period `ts` of `substeps` RK4 steps, from the dq voltages `v_d`, `v_q` at the
    /// period start, with the load `t_l` held. The angle is not wrapped here.
    #[inline(always)]
    pub(crate) fn step(
        &self,
        x: &mut [PlantState; L],
        v_d: [f64; L],
        v_q: [f64; L],
        ts: f64,
        t_l: &[f64; L],
    ) {
        // y = (i_d, i_q, w_m, v_d, v_q); theta is integrated alongside from w_e.
        let mut y = [
            x.map(|s| s.i_d),
            x.map(|s| s.i_q),
            x.map(|s| s.w_m),
            v_d,
            v_q,
        ];
        let mut th = x.map(|s| s.theta_e);
        let h = ts / self.substeps as f64;
        let (h2, h6) = (0.5 * h, h / 6.0);
        // The stage point y + c k, for the five integrated components of k.
        let stage = |y: &[[f64; L]; 5], k: &[[f64; L]; 6], c: f64| {
            let mut s = *y;
            for (j, sj) in s.iter_mut().enumerate() {
                let kj = &k[if j < 3 { j } else { j + 1 }];
                for l in 0..L {
                    sj[l] = y[j][l] + c * kj[l];
                }
            }
            s
        };
        for _ in 0..self.substeps {
            let k1 = self.rhs(&y, t_l);
            let k2 = self.rhs(&stage(&y, &k1, h2), t_l);
            let k3 = self.rhs(&stage(&y, &k2, h2), t_l);
            let k4 = self.rhs(&stage(&y, &k3, h), t_l);
            for l in 0..L {
                let inc = |j: usize| h6 * (k1[j][l] + 2.0 * (k2[j][l] + k3[j][l]) + k4[j][l]);
                y[0][l] += inc(0);
                y[1][l] += inc(1);
                y[2][l] += inc(2);
                th[l] += inc(3);
                y[3][l] += inc(4);
                y[4][l] += inc(5);
            }
        }
        for (l, s) in x.iter_mut().enumerate() {
            *s = PlantState {
                i_d: y[0][l],
                i_q: y[1][l],
                w_m: y[2][l],
                theta_e: th[l],
            };
        }
    }
}
