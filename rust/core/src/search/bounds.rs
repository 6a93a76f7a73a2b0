//! A lower bound on the cost-to-go of sphere decoding, precomputed once per decision from
//! the hexagon of voltages (spec, "Sphere decoding: bounds and certificate").
//!
//! **Error dynamics.** With the speed held over the horizon the prediction is affine,
//! `i_k = A i_{k-1} + c + v_k(u_k)` (spec §3; `A`, `c` of the free response, `v_k(u)` the
//! input term of state u at step k), and the reference is constant, so the errors
//! `e_k = r - i_k` obey `e_k = A e_{k-1} + w - v_k(u_k)` with `w = r - (A r + c)`, the
//! input term that would hold the reference. A state's input term is one of seven points
//! (the hexagon and its centre), so unless `w` is one of them every pair of steps pays.
//!
//! **Pair bound.** Whatever `e_{k-1}`:
//! - l2: `|e_{k-1}|^2 + |e_k|^2 >= min_e |e|^2 + |A e - b|^2 = b' (I + A A')^-1 b`
//!   with `b = v_k(u_k) - w` (the residual of a ridge regression);
//! - l1: `|e|_1 >= |e|_2`, and `|e| + |A e - b| >= |b| / max(1, s)` for any `s >= ||A||_2`
//!   (triangle inequality); `s = sqrt(||A||_1 ||A||_inf)`.
//!
//! Call it `q_k(u)`. Splitting each error of the steps `m+1..N` in two halves and pairing
//! the halves of neighbours, `sum_{k=m+1}^N |e_k| >= sum_{k=m+2}^N q_k(u_k) / 2`.
//!
//! **Switching.** The switching term couples the states; a dynamic programme over the
//! eight states adds it exactly: `V_N(u) = 0`,
//! `V_k(u) = min_u' lambda T(u, u') + q_{k+1}(u') / 2 + V_{k+1}(u')`, and the bound below a
//! node in state `u` at step m is `W_m(u) = min_u' lambda T(u, u') + V_{m+1}(u')`
//! (`W_N = W_{N-1} = 0`). It holds at every `lambda_sw` (with `lambda_sw = 0` the
//! programme is a sum of per-step minima) and for both error measures; the current limit
//! only raises costs (`+inf`), so it stays a lower bound.
//!
//! **Rounding.** The search compares rounded sums, so the bound carries margins: the
//! computed errors obey the pair relation up to a perturbation of norm below `2^-40 S`
//! (`S` bounds every current, reference, free response and input term involved; a few
//! roundings of `eps S` each), which costs `q` at most `2^-40 (q + S^2)` (l2, as
//! `2 sqrt(q) d <= d (q / S + S)`) or `2^-40 S` (l1); a relative `2^-20` covers the
//! rounding of the bound and of
//! the stage costs, and [`Tail::node`] keeps a relative `2^-45` below the rounded sum of
//! any completion (ten additions err by less than `2^-49`).
//!
//! Decisions whose scale `S^2` is not finite get no bound (0); a pair bound that is not
//! finite is 0.

use super::{min, Tree};
use crate::math::{abs, sqrt};
use crate::params::{Cost, MAX_HORIZON};
use crate::switching::N_STATES;
use nalgebra::Vector2;

/// `1 - 2^-20`: the relative margin of every pair bound.
const REL: f64 = 1.0 - 1.0 / 1_048_576.0;
/// `2^-40`: the perturbation of the error dynamics, relative to the scale `S`.
const PERTURB: f64 = 1.0 / 1_099_511_627_776.0;
/// `1 - 2^-45`: the margin of a node's bound below any completion's rounded sum.
const NODE: f64 = 1.0 - 1.0 / 35_184_372_088_832.0;

/// `W_m(u)` of one decision: `w[m - 1][u]` for the steps m = 1..=N (0 past the horizon).
#[derive(Clone, Copy, Debug)]
pub struct Tail {
    pub w: [[f64; N_STATES]; MAX_HORIZON],
}

impl Tail {
    /// No bound (every `W` is 0): the partial sums alone.
    pub const NONE: Tail = Tail {
        w: [[0.0; N_STATES]; MAX_HORIZON],
    };

    /// The bound of a node at step `level` in state `u` whose partial sum is `acc`:
    /// `max(acc, (acc + W) (1 - 2^-45))`, below the rounded sum of each completion, and
    /// exactly `acc` when `W = 0`. At most `f64::MAX` unless `acc` is `+inf`: a feasible
    /// cost that overflows saturates there ([`crate::cost::saturate`]), so a bound beyond
    /// it is brought back to it (where it ties with the saturated completions exactly).
    #[inline(always)]
    pub fn node(&self, acc: f64, level: usize, u: usize) -> f64 {
        let b = (acc + self.w[level - 1][u]) * NODE;
        if b > acc {
            min(b, f64::MAX)
        } else {
            acc
        }
    }

    /// The bound of decision `tree` (see the module docstring).
    pub fn of<const H: usize>(tree: &Tree<'_, H>) -> Tail {
        let cost = &tree.cost;
        let (a, _) = tree.model.matrix(&tree.speed);
        let r = cost.reference;
        let f = tree.model.free_response(&tree.speed, r);
        let w = Vector2::new(r.x - f.x, r.y - f.y);
        let scale = scale(tree);
        if !(scale * scale).is_finite() || H < 3 {
            return Self::NONE;
        }
        let pair = PairBound::new(a, cost.kind, scale);
        // half[k - 1][u] = q_k(u) / 2.
        let mut half = [[0.0; N_STATES]; MAX_HORIZON];
        for (row, step) in half.iter_mut().zip(&tree.inputs) {
            for (u, h) in row.iter_mut().enumerate() {
                *h = 0.5 * pair.at(Vector2::new(step.d[u] - w.x, step.q[u] - w.y));
            }
        }
        let mut tail = Self::NONE;
        // v = V_{k}, from V_N = 0 down; W_m = min_u' lambda T(u, u') + V_{m+1}(u').
        let mut v = [0.0; N_STATES];
        for m in (1..H).rev() {
            // Here v is V_{m+1}.
            tail.w[m - 1] = through(tree, &v, &[0.0; N_STATES]);
            // V_m(u) = min_u' lambda T(u, u') + q_{m+1}(u') / 2 + V_{m+1}(u').
            v = through(tree, &v, &half[m]);
        }
        tail
    }
}

/// The scale `S` of the rounding margins: it bounds every current of a feasible node (within
/// `i_max` per axis), the reference, their free responses (`A` times them, plus `f_q`) and
/// every input term of the decision (also used by [`super::relaxed`]).
pub(super) fn scale<const H: usize>(tree: &Tree<'_, H>) -> f64 {
    let (a, f_q) = tree.model.matrix(&tree.speed);
    let r = tree.cost.reference;
    let mut big: f64 = 0.0;
    for step in &tree.inputs {
        for j in 0..N_STATES {
            big = big.max(abs(step.d[j])).max(abs(step.q[j]));
        }
    }
    let norm_a = abs(a[0]) + abs(a[1]) + abs(a[2]) + abs(a[3]);
    (1.0 + norm_a) * (tree.cost.i_max + abs(r.x) + abs(r.y)) + abs(f_q) + big
}

/// `min_u' lambda T(u, u') + add(u') + next(u')` for each u (the sum formed in this order).
fn through<const H: usize>(
    tree: &Tree<'_, H>,
    next: &[f64; N_STATES],
    add: &[f64; N_STATES],
) -> [f64; N_STATES] {
    let mut out = [0.0; N_STATES];
    for (u, o) in out.iter_mut().enumerate() {
        let mut best = f64::INFINITY;
        for j in 0..N_STATES {
            let sw = match tree.switching {
                Some(table) => table[u][j],
                None => 0.0,
            };
            best = min(best, (sw + add[j]) + next[j]);
        }
        *o = best;
    }
    out
}

/// The pair bound `q(b)` of one decision, with its margins.
struct PairBound {
    kind: Cost,
    /// l2: `I + A A'` as `(s11, s12, s22)` and the inverse of its determinant.
    s: [f64; 3],
    inv_det: f64,
    /// l1: `1 / max(1, sqrt(||A||_1 ||A||_inf))`.
    inv_norm: f64,
    scale: f64,
}

impl PairBound {
    /// `a = [a11, a12, a21, a22]`.
    fn new(a: [f64; 4], kind: Cost, scale: f64) -> Self {
        let [a11, a12, a21, a22] = a;
        let s11 = 1.0 + (a11 * a11 + a12 * a12);
        let s12 = a11 * a21 + a12 * a22;
        let s22 = 1.0 + (a21 * a21 + a22 * a22);
        let col = f64::max(abs(a11) + abs(a21), abs(a12) + abs(a22));
        let row = f64::max(abs(a11) + abs(a12), abs(a21) + abs(a22));
        Self {
            kind,
            s: [s11, s12, s22],
            inv_det: 1.0 / (s11 * s22 - s12 * s12),
            inv_norm: 1.0 / f64::max(1.0, sqrt(col * row)),
            scale,
        }
    }

    /// `q(b)` less its margins, never negative (0 when not finite).
    fn at(&self, b: Vector2<f64>) -> f64 {
        let q = match self.kind {
            Cost::L2 => {
                let [s11, s12, s22] = self.s;
                let quad = (s22 * (b.x * b.x) - 2.0 * (s12 * (b.x * b.y))) + s11 * (b.y * b.y);
                let q = quad * self.inv_det;
                q * REL - PERTURB * (q + self.scale * self.scale)
            }
            Cost::L1 => {
                let norm = sqrt(b.x * b.x + b.y * b.y);
                ((norm - PERTURB * self.scale) * self.inv_norm) * REL
            }
        };
        if q > 0.0 && q.is_finite() {
            q
        } else {
            0.0
        }
    }
}
