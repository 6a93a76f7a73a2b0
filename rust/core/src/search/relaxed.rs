//! Geyer and Quevedo's bound for sphere decoding: the cost-to-go of the relaxed problem
//! (spec, "Sphere decoding: bounds and certificate"), for `cost = l2` with `lambda_sw > 0`.
//!
//! **The transformed problem.** Geyer and Quevedo ("Multistep finite control set model
//! predictive control for power electronics", IEEE TPEL 29(12), 2014, Section IV, eq. 17-21)
//! write the l2 objective as `J(U) = (U - U_unc)' H' H (U - U_unc) + const`, with `U_unc` the
//! unconstrained (real-valued) minimiser and `H` the lower triangular factor of the Hessian,
//! and prune a prefix `u_1..u_n` by the partial distance of `H U - H U_unc` over its first
//! `n` blocks (triangular: they depend on `u_1..u_n` only). Minimising `J` over real tails
//! `u_{n+1..N}` sets the remaining blocks to zero (`H` is invertible), so in exact
//! arithmetic `const + partial distance = min over real tails of J = d_n + R_n(x_n)`: the
//! partial sum of stage costs plus the optimal cost-to-go `R_n` of the **relaxed** problem
//! (leg states real, no current limit) from the state `x_n` after step n. Pruning by one is
//! pruning by the other; this module computes the second form, which needs no factor of a
//! `3N x 3N` Hessian, only a backward Riccati recursion over `2 x 2` blocks.
//!
//! **Relaxed problem.** Write a state by its Clarke coordinates `y = (k, m)`,
//! `k = S_a - (S_b + S_c) / 2`, `m = S_b - S_c` (each in {0, ±1/2, ±1}, [`LEGS`]); its input
//! term at step j is `v_j(u) = M_j y(u)` (spec §3: `G u_d`, `H u_q` are linear in the
//! alpha-beta voltage, which is `(2/3 V_dc k, V_dc / sqrt 3 m)`). For binary legs
//! `T(u, u') = |s - s'|^2 = (2/3) dk^2 + (1/2) dm^2 + (sum of ds)^2 / 3`, so the switching
//! term is at least `dy' W dy` with `W = lambda_sw diag(2/3, 1/2)`; with real legs the
//! common mode (the last term) is free and costs nothing, so the relaxation over `R^3` of
//! Geyer and Quevedo has the same optimum as this one over `R^2`. With the speed held the
//! errors obey `e_j = A e_{j-1} + w - M_j y_j` (`search::bounds`), so
//! `R_n(e, y) = min over real y_{n+1..N} of sum_{j>n} |e_j|^2 + (y_j - y_{j-1})' W (y_j - y_{j-1})`
//! with `e_n = e`, `y_n = y`. It is a quadratic `x' P_n x + 2 x' q_n + c_n` of
//! `x = (e, y)`: `V_N = 0` and, with `Q = I + P_ee`, `a = A e + w`,
//! `V_{j-1}(x) = min_z |a - M_j z|^2 + (z - y)' W (z - y) + V_j(a - M_j z, z)`, a convex
//! quadratic in `z` with Hessian `Z = M'QM - M'P_ey - P_ye M + P_yy + W` (at least `W`) and
//! gradient `2 (L a - W y + l)`, `L = P_ye - M'Q`, `l = q_y - M' q_e`. With
//! `K = [L A, -W]`, `kappa = L w + l`:
//! `P' = [[A'QA, 0], [0, W]] - K' Z^-1 K`, `q'_e = A'(Q w + q_e) - (LA)' Z^-1 kappa`,
//! `q'_y = W Z^-1 kappa`, `c' = w'Qw + 2 w'q_e + c - kappa' Z^-1 kappa`.
//! A node at step n in state u with error `e` then has
//! `R_n = e' P_ee e + 2 e' g_{n,u} + c_{n,u}`, `g = P_ey y_u + q_e`,
//! `c = y_u' P_yy y_u + 2 y_u' q_y + c_n`, precomputed per decision (`N - 1` steps of the
//! recursion, `8 (N - 1)` pairs `g, c`). The binary, limited problem costs at least the
//! relaxed one, so `d_n + R_n` is below every completion's cost; the node's bound is
//! `max(beta, (d_n + R_n - m_n) (1 - 2^-45))` with `beta` of `search::bounds`.
//!
//! **When.** `l2` only (the l1 objective is not quadratic) and `lambda_sw > 0` (with
//! `lambda_sw = 0` the relaxed tail tracks the reference exactly: `R_n = 0`), `N >= 2`.
//!
//! **Rounding.** The completion's stage costs are computed from rounded currents. Their
//! errors obey the dynamics above up to a perturbation `delta_j`, `|delta_j| <= 2^-40 S` per
//! step (`S` of `search::bounds`: the subtractions `r - i`, the free response, the input
//! terms against `M_j y`, and `w`, a few roundings of `eps S` each). The relaxed cost is the
//! squared distance of an affine function of the perturbations to a subspace, so its square
//! root moves by at most `|Psi delta|`, `|Psi| <= N a^(N-1)`, `a = max(1, sqrt(|A|_1 |A|_inf))`
//! (a bound of `|A|_2`); with `kappa = N^1.5 a^(N-1)` and `2 sqrt(R) t <= t (R / S + S)` the
//! perturbed cost is at least `R (1 - 2^-40 kappa) - 2^-40 kappa S^2`. The recursion and the
//! node's evaluation err by a first-order estimate of `2^-24 T_n` under the gate below,
//! where `T_n` bounds the absolute terms of the quadratic at any feasible node
//! (`|e_d| <= |r_d| + i_max`, `|k|, |m| <= 1`; `c` carries its own sum of absolute terms):
//! each of the at most nine steps is a few dozen roundings relative to those terms, the
//! `2 x 2` inverse multiplies them by at most `cond(Z)`, and an error carried from one step
//! to the next grows by at most `a^2`. So `m_n = 2^-20 T_n + 2^-40 kappa S^2` (folded into
//! `c_{n,u}`) covers them with a factor 16 to spare, plus the relative `2^-29` of the other
//! terms; the stage costs' own rounding is below `2^-50`, and `(1 - 2^-45)` covers the final
//! additions as in `search::bounds`. The bound is strictly below the rounded cost of every
//! completion unless it is `beta`; it is capped at `f64::MAX` like `beta`.
//!
//! **Gate** (else the bound of `search::bounds` alone, as before): the decision's costs
//! cannot overflow ([`crate::cost::may_overflow`]), `S^2` is finite, `kappa <= 2^10`, every
//! `Z` has a positive determinant and `trace(Z) a^(2(N-1)) <= 2^16 lambda_sw / 2` (its
//! condition, as `Z >= W`), and every coefficient is finite.

use super::{min, Tree};
use crate::cost::may_overflow;
use crate::math::{abs, sqrt};
use crate::params::Cost;
use crate::switching::N_STATES;
use nalgebra::Vector2;

/// The Clarke coordinates `(k, m)` of each state's legs (spec §2 order).
pub const LEGS: [[f64; 2]; N_STATES] = [
    [0.0, 0.0],
    [1.0, 0.0],
    [0.5, 1.0],
    [-0.5, 1.0],
    [-1.0, 0.0],
    [-0.5, -1.0],
    [0.5, -1.0],
    [0.0, 0.0],
];

/// `2^-20`: the margin relative to the absolute terms `T_n`.
const REL: f64 = 1.0 / 1_048_576.0;
/// `2^-40`: the perturbation of the error dynamics per step, relative to the scale `S`.
const PERTURB: f64 = 1.0 / 1_099_511_627_776.0;
/// `1 - 2^-45`: the margin of a node's bound below any completion's rounded sum.
const NODE: f64 = 1.0 - 1.0 / 35_184_372_088_832.0;
/// `2^16`: the largest condition (times the growth `a^(2(N-1))`) of a step's `Z`.
const COND: f64 = 65_536.0;
/// `2^10`: the largest `kappa = N^1.5 a^(N-1)`.
const KAPPA: f64 = 1_024.0;

type M2 = [[f64; 2]; 2];
type V2 = [f64; 2];

/// `a b`.
fn mul(a: &M2, b: &M2) -> M2 {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

/// `a' b`.
fn tmul(a: &M2, b: &M2) -> M2 {
    [
        [
            a[0][0] * b[0][0] + a[1][0] * b[1][0],
            a[0][0] * b[0][1] + a[1][0] * b[1][1],
        ],
        [
            a[0][1] * b[0][0] + a[1][1] * b[1][0],
            a[0][1] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

/// `a v`.
fn mv(a: &M2, v: &V2) -> V2 {
    [
        a[0][0] * v[0] + a[0][1] * v[1],
        a[1][0] * v[0] + a[1][1] * v[1],
    ]
}

/// `a' v`.
fn tmv(a: &M2, v: &V2) -> V2 {
    [
        a[0][0] * v[0] + a[1][0] * v[1],
        a[0][1] * v[0] + a[1][1] * v[1],
    ]
}

fn dot(u: &V2, v: &V2) -> f64 {
    u[0] * v[0] + u[1] * v[1]
}

fn larger(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// `V_j(e, y) = e' pee e + 2 e' pey y + y' pyy y + 2 (e' qe + y' qy) + c`, and the sum of
/// the absolute terms that made `c`.
#[derive(Clone, Copy, Debug)]
struct Quad {
    pee: M2,
    pey: M2,
    pyy: M2,
    qe: V2,
    qy: V2,
    c: f64,
    c_abs: f64,
}

impl Quad {
    const ZERO: Quad = Quad {
        pee: [[0.0; 2]; 2],
        pey: [[0.0; 2]; 2],
        pyy: [[0.0; 2]; 2],
        qe: [0.0; 2],
        qy: [0.0; 2],
        c: 0.0,
        c_abs: 0.0,
    };

    /// `V_{j-1}` from `V_j = self` through step j (input matrix `m`; module docstring), or
    /// `None` when `Z` fails the gate.
    fn back(&self, a: &M2, m: &M2, w: &V2, (w1, w2): (f64, f64), growth: f64) -> Option<Quad> {
        let q: M2 = [
            [self.pee[0][0] + 1.0, self.pee[0][1]],
            [self.pee[1][0], self.pee[1][1] + 1.0],
        ];
        let mq = tmul(m, &q);
        let mqm = mul(&mq, m);
        let mpey = tmul(m, &self.pey);
        let z00 = ((mqm[0][0] - (mpey[0][0] + mpey[0][0])) + self.pyy[0][0]) + w1;
        let z01 = (mqm[0][1] - (mpey[0][1] + mpey[1][0])) + self.pyy[0][1];
        let z11 = ((mqm[1][1] - (mpey[1][1] + mpey[1][1])) + self.pyy[1][1]) + w2;
        let det = z00 * z11 - z01 * z01;
        // Z >= W: its least eigenvalue is at least lambda_sw / 2 = w2.
        let conditioned = det > 0.0 && (z00 + z11) * growth <= COND * w2;
        if !conditioned {
            return None;
        }
        let inv = 1.0 / det;
        let zi: M2 = [[z11 * inv, -(z01 * inv)], [-(z01 * inv), z00 * inv]];
        // L = P_ye - M'Q, l = q_y - M' q_e, kappa = L w + l.
        let l: M2 = [
            [self.pey[0][0] - mq[0][0], self.pey[1][0] - mq[0][1]],
            [self.pey[0][1] - mq[1][0], self.pey[1][1] - mq[1][1]],
        ];
        let mqe = tmv(m, &self.qe);
        let lw = mv(&l, w);
        let kap = [lw[0] + (self.qy[0] - mqe[0]), lw[1] + (self.qy[1] - mqe[1])];
        let la = mul(&l, a);
        let zla = mul(&zi, &la);
        let ziw: M2 = [
            [zi[0][0] * w1, zi[0][1] * w2],
            [zi[1][0] * w1, zi[1][1] * w2],
        ];
        let zik = mv(&zi, &kap);
        let aqa = tmul(a, &mul(&q, a));
        let lzl = tmul(&la, &zla);
        let qw = mv(&q, w);
        let aq = tmv(a, &[qw[0] + self.qe[0], qw[1] + self.qe[1]]);
        let lzk = tmv(&la, &zik);
        let (wqw, wqe, kzk) = (dot(w, &qw), dot(w, &self.qe), dot(&kap, &zik));
        Some(Quad {
            pee: [
                [aqa[0][0] - lzl[0][0], aqa[0][1] - lzl[0][1]],
                [aqa[1][0] - lzl[1][0], aqa[1][1] - lzl[1][1]],
            ],
            pey: tmul(&la, &ziw),
            pyy: [
                [w1 - w1 * ziw[0][0], -(w1 * ziw[0][1])],
                [-(w2 * ziw[1][0]), w2 - w2 * ziw[1][1]],
            ],
            qe: [aq[0] - lzk[0], aq[1] - lzk[1]],
            qy: [w1 * zik[0], w2 * zik[1]],
            c: ((wqw + 2.0 * wqe) + self.c) - kzk,
            c_abs: ((abs(wqw) + 2.0 * abs(wqe)) + self.c_abs) + abs(kzk),
        })
    }
}

/// One step's node bound: `R = e' P e + 2 e' g_u + c_u - m_n` as
/// `p = (P_11, P_12 + P_21, P_22)`, `g2 = 2 g_u` per axis and `c = c_u - m_n`.
#[derive(Clone, Copy, Debug)]
struct Level {
    p: [f64; 3],
    g2_d: [f64; N_STATES],
    g2_q: [f64; N_STATES],
    c: [f64; N_STATES],
    margin: f64,
}

impl Level {
    const ZERO: Level = Level {
        p: [0.0; 3],
        g2_d: [0.0; N_STATES],
        g2_q: [0.0; N_STATES],
        c: [0.0; N_STATES],
        margin: 0.0,
    };

    /// The level of `V_n = v`, its margin from the error bounds `(e_d, e_q)` and `fixed`
    /// (`2^-40 kappa S^2`).
    fn of(v: &Quad, (e_d, e_q): (f64, f64), fixed: f64) -> Level {
        let p = [v.pee[0][0], v.pee[0][1] + v.pee[1][0], v.pee[1][1]];
        let py = v.pyy[0][1] + v.pyy[1][0];
        // T_n: every absolute term of R at a feasible node (|k|, |m| <= 1).
        let ga_d = (abs(v.pey[0][0]) + abs(v.pey[0][1])) + abs(v.qe[0]);
        let ga_q = (abs(v.pey[1][0]) + abs(v.pey[1][1])) + abs(v.qe[1]);
        let ca = (((abs(v.pyy[0][0]) + abs(py)) + abs(v.pyy[1][1]))
            + 2.0 * (abs(v.qy[0]) + abs(v.qy[1])))
            + v.c_abs;
        let terms = ((((abs(p[0]) * e_d) * e_d + (abs(p[1]) * e_d) * e_q)
            + (abs(p[2]) * e_q) * e_q)
            + 2.0 * (ga_d * e_d + ga_q * e_q))
            + ca;
        let margin = REL * terms + fixed;
        let mut level = Level {
            p,
            margin,
            ..Level::ZERO
        };
        for (u, [k, m]) in LEGS.iter().copied().enumerate() {
            level.g2_d[u] = 2.0 * ((v.pey[0][0] * k + v.pey[0][1] * m) + v.qe[0]);
            level.g2_q[u] = 2.0 * ((v.pey[1][0] * k + v.pey[1][1] * m) + v.qe[1]);
            let quad = ((v.pyy[0][0] * k) * k + (py * k) * m) + (v.pyy[1][1] * m) * m;
            level.c[u] = ((quad + 2.0 * (v.qy[0] * k + v.qy[1] * m)) + v.c) - margin;
        }
        level
    }

    fn finite(&self) -> bool {
        let mut s = self.p[0] + self.p[1] + self.p[2];
        for u in 0..N_STATES {
            s += self.g2_d[u] + self.g2_q[u] + self.c[u];
        }
        s.is_finite()
    }
}

/// The relaxed cost-to-go bounds of one decision of horizon `H`: `levels[n - 1]` for the
/// nodes at step n = 1..H-1.
#[derive(Clone, Copy, Debug)]
pub struct Relaxed<const H: usize> {
    reference: Vector2<f64>,
    levels: [Level; H],
}

impl<const H: usize> Relaxed<H> {
    /// The bounds of decision `tree`, or `None` where they do not apply or fail the gate
    /// (module docstring).
    pub fn of(tree: &Tree<'_, H>) -> Option<Self> {
        let cost = &tree.cost;
        let lambda = cost.lambda_sw;
        if H < 2
            || cost.kind != Cost::L2
            || lambda == 0.0
            || may_overflow(cost.reference, cost.i_max, lambda, cost.kind, H)
        {
            return None;
        }
        let scale = super::bounds::scale(tree);
        let (a4, _) = tree.model.matrix(&tree.speed);
        let a: M2 = [[a4[0], a4[1]], [a4[2], a4[3]]];
        let col = larger(abs(a[0][0]) + abs(a[1][0]), abs(a[0][1]) + abs(a[1][1]));
        let row = larger(abs(a[0][0]) + abs(a[0][1]), abs(a[1][0]) + abs(a[1][1]));
        let norm = larger(1.0, sqrt(col * row));
        let mut power = 1.0;
        for _ in 1..H {
            power *= norm;
        }
        let steps = H as f64;
        let kappa = (steps * sqrt(steps)) * power;
        let fixed = PERTURB * (kappa * (scale * scale));
        let small = kappa <= KAPPA && fixed.is_finite();
        if !small {
            return None;
        }
        let r = cost.reference;
        let f = tree.model.free_response(&tree.speed, r);
        let w: V2 = [r.x - f.x, r.y - f.y];
        let weights = ((lambda * 2.0) / 3.0, lambda * 0.5);
        let errors = (abs(r.x) + cost.i_max, abs(r.y) + cost.i_max);
        let mut out = Self {
            reference: r,
            levels: [Level::ZERO; H],
        };
        let mut v = Quad::ZERO;
        for n in (1..H).rev() {
            // V_n from V_{n+1} through step n + 1: M's columns are the input terms of
            // y = (1, 0) (state 1) and y = (0, 1) (half of state 3 less state 5).
            let step = &tree.inputs[n];
            let m: M2 = [
                [step.d[1], (step.d[3] - step.d[5]) * 0.5],
                [step.q[1], (step.q[3] - step.q[5]) * 0.5],
            ];
            v = v.back(&a, &m, &w, weights, power * power)?;
            let level = Level::of(&v, errors, fixed);
            if !level.finite() {
                return None;
            }
            out.levels[n - 1] = level;
        }
        Some(out)
    }

    /// The relaxed cost-to-go less its margin, `R_n - m_n`, of a node at step `level` in
    /// state `u` with current `i`.
    #[inline(always)]
    pub fn cost_to_go(&self, level: usize, i: Vector2<f64>, u: usize) -> f64 {
        let l = &self.levels[level - 1];
        let e_d = self.reference.x - i.x;
        let e_q = self.reference.y - i.y;
        let quad = ((l.p[0] * e_d) * e_d + (l.p[1] * e_d) * e_q) + (l.p[2] * e_q) * e_q;
        (quad + (l.g2_d[u] * e_d + l.g2_q[u] * e_q)) + l.c[u]
    }

    /// The margin `m_n` subtracted at step `level`.
    pub fn margin(&self, level: usize) -> f64 {
        self.levels[level - 1].margin
    }

    /// The node's bound: `max(beta, (sum + R_n - m_n) (1 - 2^-45))`, at most `f64::MAX`
    /// unless `beta` is more; `beta` when the sum is `+inf` (a child beyond the limit).
    #[inline(always)]
    pub fn node(&self, beta: f64, sum: f64, i: Vector2<f64>, level: usize, u: usize) -> f64 {
        let b = (sum + self.cost_to_go(level, i, u)) * NODE;
        if b > beta {
            min(b, f64::MAX)
        } else {
            beta
        }
    }
}
