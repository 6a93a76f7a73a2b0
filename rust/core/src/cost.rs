//! The stage cost (spec §4, paper eq. 8-9 and 12-13).

use crate::lanes;
use crate::math::abs;
use crate::model::StepInputs;
use crate::params::Cost;
use crate::switching::N_STATES;
use nalgebra::Vector2;

/// What the stage cost needs besides the prediction.
#[derive(Clone, Copy, Debug)]
pub struct CostTerms {
    /// Current reference `(id*, iq*)`.
    pub reference: Vector2<f64>,
    pub i_max: f64,
    pub lambda_sw: f64,
    /// The error measure: `|e_d| + |e_q|` or `e_d^2 + e_q^2`.
    pub kind: Cost,
    /// Feasible costs may overflow in this decision ([`may_overflow`]): they saturate at
    /// `f64::MAX` (see [`saturate`]). When false no feasible cost or sum can reach
    /// `+inf`, so the saturation is the identity and is skipped.
    pub saturate: bool,
    /// `(T_d, T_q)`: a node whose free response has `|f_d| <= T_d` and `|f_q| <= T_q` has
    /// no child beyond the limit ([`free_limit`]); NaN (no node passes) when the input
    /// terms of the decision are not finite.
    pub free_limit: Vector2<f64>,
}

/// The node-level limit test's thresholds `T = (i_max - U) - 2^-40 i_max`, where `U`
/// bounds every input term `|G ud_j|`, `|H uq_j|`
/// ([`crate::model::PredictionModel::input_bound`]).
///
/// Exact, not a heuristic: `T` is below `i_max - U` even after its own rounding, so
/// `|f| <= T` gives `|f + u_j| <= |f| + |u_j| <= i_max` in exact arithmetic, and then the
/// rounded `|fl(f + u_j)| <= i_max` because rounding is monotone and `i_max` is a double.
/// Such a node's children need no limit test: their costs are the same numbers. A
/// negative `T` (an input term alone can reach the limit) lets no node pass.
///
/// The margin is at least four of the smallest subnormals, which covers the rounding of
/// `i_max - U` also when `i_max` is itself subnormal (where `2^-40 i_max` is 0).
pub fn free_limit(i_max: f64, input_bound: Vector2<f64>) -> Vector2<f64> {
    let margin = f64::max(i_max * (1.0 / 1_099_511_627_776.0), 4.0 * f64::from_bits(1));
    Vector2::new(
        (i_max - input_bound.x) - margin,
        (i_max - input_bound.y) - margin,
    )
}

/// Predicted currents and stage costs of the eight children of one node, one array each,
/// indexed by the child's switching state.
#[derive(Clone, Copy, Debug)]
pub struct Children {
    pub i_d: [f64; N_STATES],
    pub i_q: [f64; N_STATES],
    pub g: [f64; N_STATES],
}

/// A feasible cost that overflowed, brought back to the largest finite double (spec §4):
/// `+inf` means only "beyond the current limit", so a finite cost that overflows is
/// `f64::MAX` instead, never taken for a limit violation. Monotone, so sums stay lower
/// bounds of their completions and minima are unchanged.
#[inline(always)]
pub fn saturate(x: f64) -> f64 {
    if x == f64::INFINITY {
        f64::MAX
    } else {
        x
    }
}

/// Whether a feasible stage cost or a sum of `horizon` of them can overflow for the
/// reference `r`, limit `i_max` and switching weight: a feasible prediction has
/// `|i| <= i_max` per axis, so `|r - i| <= |r| + i_max`, and rounding is monotone, so
/// every stage cost is at most the same expression of these bounds (plus `3 lambda_sw`),
/// every sum at most `horizon` times that (a relative margin of 2^-20 covers the rounding
/// of ten additions).
pub fn may_overflow(
    r: Vector2<f64>,
    i_max: f64,
    lambda_sw: f64,
    kind: Cost,
    horizon: usize,
) -> bool {
    let (e_d, e_q) = (abs(r.x) + i_max, abs(r.y) + i_max);
    let stage = match kind {
        Cost::L1 => e_d + e_q,
        Cost::L2 => e_d * e_d + e_q * e_q,
    } + 3.0 * lambda_sw;
    let total = stage * horizon as f64 * (1.0 + 1.0 / 1_048_576.0);
    total >= f64::MAX
}

/// The error term of the stage cost for the errors `e = reference - prediction`:
/// `|e_d| + |e_q|` (L1, eq. 8) or `e_d e_d + e_q e_q` (L2, squared error), each operation
/// in this order (the reference repeats it; no fused multiply-add).
#[inline(always)]
pub fn error<const L2: bool>(e_d: f64, e_q: f64) -> f64 {
    if L2 {
        e_d * e_d + e_q * e_q
    } else {
        abs(e_d) + abs(e_q)
    }
}

impl CostTerms {
    /// Whether no child of any of the `N` nodes with free responses `(free_d[n],
    /// free_q[n])` can be beyond the limit ([`free_limit`]).
    #[inline(always)]
    pub fn all_inside<const N: usize>(&self, free_d: &[f64; N], free_q: &[f64; N]) -> bool {
        let mut inside = true;
        for n in 0..N {
            inside &= self.inside(free_d[n], free_q[n]);
        }
        inside
    }

    /// Whether a node with free response `(f_d, f_q)` has no child beyond the limit.
    #[inline(always)]
    fn inside(&self, f_d: f64, f_q: f64) -> bool {
        (abs(f_d) <= self.free_limit.x) & (abs(f_q) <= self.free_limit.y)
    }

    /// `g = |id* - id| + |iq* - iq| (+ lambda_sw * transitions)` (or the squared errors
    /// with [`Cost::L2`]), and `+inf` when `|id| > i_max` or `|iq| > i_max` (eq. 9, with
    /// absolute values). The limit test is written so that a NaN prediction also counts as
    /// a violation: a cost is never NaN.
    #[inline(always)]
    pub fn stage(&self, i: Vector2<f64>, transitions: u32) -> f64 {
        let g = if abs(i.x) <= self.i_max && abs(i.y) <= self.i_max {
            let (e_d, e_q) = (self.reference.x - i.x, self.reference.y - i.y);
            saturate(match self.kind {
                Cost::L1 => error::<false>(e_d, e_q),
                Cost::L2 => error::<true>(e_d, e_q),
            })
        } else {
            f64::INFINITY
        };
        if self.lambda_sw != 0.0 && g != f64::INFINITY {
            saturate(g + self.lambda_sw * transitions as f64)
        } else {
            g
        }
    }

    /// `acc[j] + g[j]` for eight costs, [`CostTerms::add`] lane by lane when `SAT` (the
    /// caller has hoisted the test of [`CostTerms::saturate`] out of its loops, so that
    /// the common case is plain vector additions).
    #[inline(always)]
    pub fn add_each<const SAT: bool>(
        &self,
        acc: &[f64; N_STATES],
        g: &[f64; N_STATES],
    ) -> [f64; N_STATES] {
        if SAT {
            lanes::from_fn(|j| self.add(acc[j], g[j]))
        } else {
            lanes::from_fn(|j| acc[j] + g[j])
        }
    }

    /// [`CostTerms::add`] when `SAT`, else `a + b` (the caller has checked
    /// [`CostTerms::saturate`] once and compiled its search for the answer).
    #[inline(always)]
    pub fn add_if<const SAT: bool>(&self, a: f64, b: f64) -> f64 {
        if SAT {
            self.add(a, b)
        } else {
            a + b
        }
    }

    /// `a + b` of two costs: `+inf` (beyond the limit) if either is, else the sum,
    /// saturated at `f64::MAX` ([`saturate`]) when this decision's costs may overflow.
    #[inline(always)]
    pub fn add(&self, a: f64, b: f64) -> f64 {
        let s = a + b;
        if self.saturate && s == f64::INFINITY && a != f64::INFINITY && b != f64::INFINITY {
            f64::MAX
        } else {
            s
        }
    }

    /// The eight children `free + (G ud_j, H uq_j)` of a node and their stage costs: the
    /// same numbers as [`CostTerms::stage`] of each, computed lane by lane without branches.
    ///
    /// `switching[j]` is `lambda_sw * transitions(parent, j)` (`None` when `lambda_sw = 0`).
    /// When the node is far enough from the limit that no child can break it
    /// ([`free_limit`]), the children's limit test is skipped (exactly).
    #[inline(always)]
    pub fn children(
        &self,
        free: Vector2<f64>,
        step: &StepInputs,
        switching: Option<&[f64; N_STATES]>,
    ) -> Children {
        match (self.kind, self.saturate) {
            (Cost::L1, false) => self.children_of::<false, false>(free, step, switching),
            (Cost::L2, false) => self.children_of::<true, false>(free, step, switching),
            (Cost::L1, true) => self.children_of::<false, true>(free, step, switching),
            (Cost::L2, true) => self.children_of::<true, true>(free, step, switching),
        }
    }

    /// [`CostTerms::children`] for one error measure (`L2`), compiled once each.
    #[inline(always)]
    fn children_of<const L2: bool, const SAT: bool>(
        &self,
        free: Vector2<f64>,
        step: &StepInputs,
        switching: Option<&[f64; N_STATES]>,
    ) -> Children {
        let mut c = Children {
            i_d: [0.0; N_STATES],
            i_q: [0.0; N_STATES],
            g: [0.0; N_STATES],
        };
        for j in 0..N_STATES {
            c.i_d[j] = free.x + step.d[j];
            c.i_q[j] = free.y + step.q[j];
        }
        let (r_d, r_q, i_max) = (self.reference.x, self.reference.y, self.i_max);
        if self.inside(free.x, free.y) {
            for j in 0..N_STATES {
                c.g[j] = sat::<SAT>(error::<L2>(r_d - c.i_d[j], r_q - c.i_q[j]));
            }
        } else {
            for j in 0..N_STATES {
                let ok = (abs(c.i_d[j]) <= i_max) & (abs(c.i_q[j]) <= i_max);
                let g = sat::<SAT>(error::<L2>(r_d - c.i_d[j], r_q - c.i_q[j]));
                c.g[j] = if ok { g } else { f64::INFINITY };
            }
        }
        if let Some(sw) = switching {
            for (g, w) in c.g.iter_mut().zip(sw) {
                *g = add_switching::<SAT>(*g, *w);
            }
        }
        c
    }

    /// For `N` nodes with free responses `(free_d[n], free_q[n])` at one horizon step,
    /// the smallest stage cost among each node's eight children: `min_j g(free + u_j)`,
    /// the same numbers as [`CostTerms::children`] followed by a minimum, computed with the
    /// nodes side by side (lane n is node n) so that no minimum needs a horizontal
    /// reduction. `switching[n][j]` is node n's switching term towards state j. With
    /// `N <= 4` the working set fits in the sixteen SSE2 registers. `inside`: every node
    /// passed [`CostTerms::all_inside`] (so the children need no limit test).
    ///
    /// `TREE`: reduce the eight children as a tree (a dependency chain of three minima,
    /// for throughput when many nodes are in flight) rather than in order (fewer live
    /// registers); the same numbers either way, since costs are never NaN and never -0.
    #[inline(always)]
    pub fn min_child_costs<const N: usize, const TREE: bool>(
        &self,
        free_d: &[f64; N],
        free_q: &[f64; N],
        step: &StepInputs,
        switching: Option<&[[f64; N_STATES]; N]>,
        inside: bool,
    ) -> [f64; N] {
        let (d, q, sw) = (free_d, free_q, switching);
        match (self.kind, self.saturate) {
            (Cost::L1, false) => {
                self.min_child_costs_of::<N, TREE, false, false>(d, q, step, sw, inside)
            }
            (Cost::L2, false) => {
                self.min_child_costs_of::<N, TREE, true, false>(d, q, step, sw, inside)
            }
            (Cost::L1, true) => {
                self.min_child_costs_of::<N, TREE, false, true>(d, q, step, sw, inside)
            }
            (Cost::L2, true) => {
                self.min_child_costs_of::<N, TREE, true, true>(d, q, step, sw, inside)
            }
        }
    }

    /// [`CostTerms::min_child_costs`] for one error measure (`L2`), saturating or not.
    #[inline(always)]
    fn min_child_costs_of<const N: usize, const TREE: bool, const L2: bool, const SAT: bool>(
        &self,
        free_d: &[f64; N],
        free_q: &[f64; N],
        step: &StepInputs,
        switching: Option<&[[f64; N_STATES]; N]>,
        inside: bool,
    ) -> [f64; N] {
        let zero = [[0.0; N_STATES]; N];
        let (d, q) = (free_d, free_q);
        match (inside, switching) {
            (true, None) => self.min_lanes::<N, false, false, TREE, L2, SAT>(d, q, step, &zero),
            (false, None) => self.min_lanes::<N, true, false, TREE, L2, SAT>(d, q, step, &zero),
            (true, Some(sw)) => self.min_lanes::<N, false, true, TREE, L2, SAT>(d, q, step, sw),
            (false, Some(sw)) => self.min_lanes::<N, true, true, TREE, L2, SAT>(d, q, step, sw),
        }
    }

    /// Whether the input terms of states 0 and 7 at `step` are zero (`+0` or `-0`), as the
    /// zero vectors' are for finite angles: then [`CostTerms::min_leaves`] applies.
    #[inline(always)]
    pub fn zero_vectors_vanish(step: &StepInputs) -> bool {
        (step.d[0] == 0.0) & (step.q[0] == 0.0) & (step.d[7] == 0.0) & (step.q[7] == 0.0)
    }

    /// [`CostTerms::min_child_costs`] of `N` nodes without switching terms and without
    /// saturation (the caller has checked that `lambda_sw = 0` and that
    /// [`CostTerms::saturate`] is false), for a step whose zero-vector input terms vanish
    /// ([`CostTerms::zero_vectors_vanish`]). The same numbers with less work:
    ///
    /// - child 0's prediction is the free response itself: `f + (+-0)` is `f` except that
    ///   `-0 + +0` is `+0`, and the sign of a zero error disappears in `|e|` and in `e e`,
    ///   so its stage cost is `error(r - f)` bit for bit;
    /// - child 7 applies the same voltage with the same (zero) input term and no switching
    ///   term, so its stage cost is child 0's and cannot change the minimum: it is not
    ///   recomputed (the caller still counts it as evaluated).
    ///
    /// Six children remain per node, each `error(r - (f + u_j))` in the order of the
    /// reference, lane by lane (lane n is node n), the minimum taken in order (costs are
    /// never NaN and never `-0`, so the order of the minima does not change the result).
    /// The errors are formed as `(f + u_j) - r`: rounding to nearest is symmetric, so that
    /// is exactly `-(r - (f + u_j))`, and the sign goes in `|e|` and in `e e`; it saves
    /// SSE2 a register copy of `r` per subtraction.
    #[inline(always)]
    pub fn min_leaves<const N: usize>(
        &self,
        free_d: &[f64; N],
        free_q: &[f64; N],
        step: &StepInputs,
        inside: bool,
    ) -> [f64; N] {
        match (self.kind, inside) {
            (Cost::L1, true) => self.min_leaves_of::<N, false, false>(free_d, free_q, step),
            (Cost::L1, false) => self.min_leaves_of::<N, false, true>(free_d, free_q, step),
            (Cost::L2, true) => self.min_leaves_of::<N, true, false>(free_d, free_q, step),
            (Cost::L2, false) => self.min_leaves_of::<N, true, true>(free_d, free_q, step),
        }
    }

    /// The loop of [`CostTerms::min_leaves`] for one error measure (`L2`), with or without
    /// the children's limit test (`CHECK`).
    #[inline(always)]
    fn min_leaves_of<const N: usize, const L2: bool, const CHECK: bool>(
        &self,
        free_d: &[f64; N],
        free_q: &[f64; N],
        step: &StepInputs,
    ) -> [f64; N] {
        let (r_d, r_q, i_max) = (self.reference.x, self.reference.y, self.i_max);
        // Beyond the limit (or NaN) is `+inf`, as in `CostTerms::stage`.
        let limited = |i_d: f64, i_q: f64, e: f64| {
            if !CHECK || (abs(i_d) <= i_max) & (abs(i_q) <= i_max) {
                e
            } else {
                f64::INFINITY
            }
        };
        let mut best: [f64; N] = lanes::from_fn(|n| {
            let (i_d, i_q) = (free_d[n], free_q[n]);
            limited(i_d, i_q, error::<L2>(i_d - r_d, i_q - r_q))
        });
        for j in 1..N_STATES - 1 {
            let (u_d, u_q) = (step.d[j], step.q[j]);
            let g: [f64; N] = lanes::from_fn(|n| {
                let (i_d, i_q) = (free_d[n] + u_d, free_q[n] + u_q);
                limited(i_d, i_q, error::<L2>(i_d - r_d, i_q - r_q))
            });
            best = lane_min(best, g);
        }
        best
    }

    /// The loop of [`CostTerms::min_child_costs`], compiled once per case: with or without
    /// the limit test (`CHECK`), the switching term (`SW`) and the tree reduction (`TREE`).
    #[inline(always)]
    fn min_lanes<
        const N: usize,
        const CHECK: bool,
        const SW: bool,
        const TREE: bool,
        const L2: bool,
        const SAT: bool,
    >(
        &self,
        free_d: &[f64; N],
        free_q: &[f64; N],
        step: &StepInputs,
        switching: &[[f64; N_STATES]; N],
    ) -> [f64; N] {
        let (r_d, r_q, i_max) = (self.reference.x, self.reference.y, self.i_max);
        // The stage costs of child j of every node, lane by lane.
        let g = |j: usize| -> [f64; N] {
            let (u_d, u_q) = (step.d[j], step.q[j]);
            core::array::from_fn(|n| {
                let (i_d, i_q) = (free_d[n] + u_d, free_q[n] + u_q);
                let e = sat::<SAT>(error::<L2>(r_d - i_d, r_q - i_q));
                let g = if !CHECK || (abs(i_d) <= i_max) & (abs(i_q) <= i_max) {
                    e
                } else {
                    f64::INFINITY
                };
                if SW {
                    add_switching::<SAT>(g, switching[n][j])
                } else {
                    g
                }
            })
        };
        if !TREE {
            return (1..N_STATES).fold(g(0), |best, j| lane_min(best, g(j)));
        }
        let a0 = lane_min(g(0), g(4));
        let a1 = lane_min(g(1), g(5));
        let a2 = lane_min(g(2), g(6));
        let a3 = lane_min(g(3), g(7));
        lane_min(lane_min(a0, a2), lane_min(a1, a3))
    }
}

/// [`saturate`] when `SAT` (a decision whose costs may overflow), else the identity.
#[inline(always)]
fn sat<const SAT: bool>(x: f64) -> f64 {
    if SAT {
        saturate(x)
    } else {
        x
    }
}

/// A stage cost `g` plus its switching term `w`: `+inf` stays `+inf` (beyond the limit),
/// a feasible sum is saturated when `SAT`.
#[inline(always)]
fn add_switching<const SAT: bool>(g: f64, w: f64) -> f64 {
    if SAT {
        if g == f64::INFINITY {
            g
        } else {
            saturate(g + w)
        }
    } else {
        g + w
    }
}

/// The lane-wise minimum of two cost vectors (costs are never NaN).
#[inline(always)]
fn lane_min<const N: usize>(a: [f64; N], b: [f64; N]) -> [f64; N] {
    lanes::from_fn(|n| if b[n] < a[n] { b[n] } else { a[n] })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::PredictionModel;
    use crate::params::MotorParams;

    /// A deterministic stream of numbers in [0, 1).
    fn uniform(seed: &mut u64) -> f64 {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn a_node_that_passes_the_free_limit_has_no_child_beyond_the_limit() {
        // The claim that lets the search skip the children's limit test, tried where it is
        // tight: free responses just inside the thresholds, every angle and state, motors
        // and periods whose input terms are small or as large as the limit itself.
        let mut seed = 0x2545_F491_4F6C_DD1D_u64;
        let mut passed = 0;
        for case in 0..2_000 {
            let motor = MotorParams {
                vdc: 24.0 + 700.0 * uniform(&mut seed),
                ld: 1e-3 + 30e-3 * uniform(&mut seed),
                lq: 1e-3 + 30e-3 * uniform(&mut seed),
                i_max: 1.0 + 19.0 * uniform(&mut seed),
                ..MotorParams::paper()
            };
            let ts = [10e-6, 30e-6, 100e-6, 1e-3][case % 4];
            let model = PredictionModel::new(&motor, ts);
            let limit = free_limit(motor.i_max, model.input_bound());
            for _ in 0..50 {
                let theta = 100.0 * (uniform(&mut seed) - 0.5);
                let (s, c) = (libm::sin(theta), libm::cos(theta));
                let w_e = 4000.0 * (uniform(&mut seed) - 0.5);
                let (inputs, finite) = model.horizon_inputs::<4>(w_e, c, s, uniform(&mut seed));
                assert!(finite);
                // A free response at the threshold, or one ulp-scale step below it.
                let shrink = 1.0 - 1e-15 * (uniform(&mut seed) * 4.0).floor();
                let f = Vector2::new(
                    limit.x * shrink * if uniform(&mut seed) < 0.5 { -1.0 } else { 1.0 },
                    limit.y * shrink * if uniform(&mut seed) < 0.5 { -1.0 } else { 1.0 },
                );
                if !(abs(f.x) <= limit.x && abs(f.y) <= limit.y) {
                    continue;
                }
                passed += 1;
                for step in &inputs {
                    for j in 0..N_STATES {
                        assert!(
                            abs(f.x + step.d[j]) <= motor.i_max,
                            "case {case}: d, state {j}"
                        );
                        assert!(
                            abs(f.y + step.q[j]) <= motor.i_max,
                            "case {case}: q, state {j}"
                        );
                    }
                }
            }
        }
        assert!(passed > 10_000, "only {passed} nodes passed the test");
    }

    #[test]
    fn the_fast_and_the_checked_loops_agree_where_both_apply() {
        let motor = MotorParams::paper();
        let model = PredictionModel::new(&motor, 30e-6);
        let limit = free_limit(motor.i_max, model.input_bound());
        let terms = CostTerms {
            reference: Vector2::new(0.3, 4.0),
            i_max: motor.i_max,
            lambda_sw: 0.0,
            kind: Cost::L1,
            saturate: false,
            free_limit: limit,
        };
        let (inputs, _) = model.horizon_inputs::<1>(400.0, 0.6, 0.8, 0.0);
        let mut seed = 7_u64;
        for _ in 0..1_000 {
            let fd: [f64; 4] = core::array::from_fn(|_| limit.x * (2.0 * uniform(&mut seed) - 1.0));
            let fq: [f64; 4] = core::array::from_fn(|_| limit.y * (2.0 * uniform(&mut seed) - 1.0));
            assert!(terms.all_inside(&fd, &fq));
            let fast = terms.min_child_costs::<4, false>(&fd, &fq, &inputs[0], None, true);
            let checked = terms.min_child_costs::<4, false>(&fd, &fq, &inputs[0], None, false);
            assert_eq!(fast.map(f64::to_bits), checked.map(f64::to_bits));
            let tree = terms.min_child_costs::<4, true>(&fd, &fq, &inputs[0], None, false);
            assert_eq!(tree.map(f64::to_bits), checked.map(f64::to_bits));
        }
    }
}
