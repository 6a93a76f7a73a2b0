//! The prediction tree and the strategies that search it (spec §4-5).
//!
//! Every strategy is built on one primitive, [`Tree::expand`]: predict the eight
//! children of a node and cost them, counting each evaluation as it is made.

mod beam;
mod bnb;
mod bounds;
mod full;
mod im;
mod relaxed;
mod single;
mod sphere;

pub use bnb::decide_bnb;
pub use bounds::Tail;
pub use full::{decide_full, decide_full_with};
pub use im::{decide_im, decide_im_inline};
pub use relaxed::{Relaxed, LEGS};
pub use single::decide_single;
pub use sphere::{decide_sphere, decide_sphere_beam, decide_sphere_with, SphereOptions};

pub use crate::cost::Children;

use crate::cost::CostTerms;
use crate::lanes;
use crate::math::abs;
use crate::model::{PredictionModel, SpeedTerms, StepInputs};
use crate::params::MAX_HORIZON;
use crate::switching::{is_zero_vector, N_STATES, TRANSITIONS};
use nalgebra::Vector2;

/// The outcome of one decision (spec §5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// The state to apply from the next period on, 0..=7.
    pub state: u8,
    /// The objective the strategy minimised at the chosen state (single: stage cost;
    /// full: the best sequence's sum; im: the minimum found in the applied branch);
    /// `+inf` when `limited` or `fault`.
    pub cost: f64,
    /// Evaluations made at each level; entries past `horizon` are 0.
    pub evaluations: [u32; MAX_HORIZON],
    /// Number of levels (the horizon).
    pub horizon: u8,
    /// Every candidate broke the current limit: the level-1 state with the smallest
    /// predicted |i|^2 was applied instead (spec §4).
    pub limited: bool,
    /// A measurement or reference was not finite: nothing was evaluated and the zero
    /// vector with the fewest transitions from the applied state is returned.
    pub fault: bool,
    /// A lower bound on the optimum of the minimised objective: `cost` when the search
    /// finished (every strategy but a sphere decoding that hit its budget), else the
    /// least bound of any node it left unexplored (or `cost`, if smaller). So
    /// `lower_bound <= optimum <= cost`.
    pub lower_bound: f64,
    /// The relative gap `(cost - lower_bound) / cost`: 0 when the decision is proven
    /// optimal, `+inf` when the budget stopped the search before any feasible sequence
    /// was found (`cost = +inf`, `lower_bound` finite).
    pub gap: f64,
}

/// A decision with what a search over whole sequences reports besides
/// ([`crate::Controller::decide_with`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub decision: Decision,
    /// `sequence[..sequence_len]`: the sequence whose first state is applied. Sphere
    /// decoding gives its optimal sequence (all `horizon` states; feed it back as the next
    /// decision's `previous`); the other strategies, and a `limited` or `fault` decision,
    /// give the applied state alone.
    pub sequence: [u8; MAX_HORIZON],
    pub sequence_len: u8,
    /// Sphere decoding stopped at its node budget: the best sequence found was applied,
    /// which may not be the optimum.
    pub budget_hit: bool,
}

impl Outcome {
    /// The outcome of a strategy that keeps no sequence.
    pub fn of(decision: Decision) -> Self {
        let mut sequence = [0u8; MAX_HORIZON];
        sequence[0] = decision.state;
        Self {
            decision,
            sequence,
            sequence_len: 1,
            budget_hit: false,
        }
    }

    pub fn sequence(&self) -> &[u8] {
        &self.sequence[..self.sequence_len as usize]
    }
}

impl Decision {
    /// The decision with `lower_bound` (clamped to `cost`) and the `gap` that follows.
    pub fn bounded(self, lower_bound: f64) -> Self {
        let lower_bound = min(lower_bound, self.cost);
        Self {
            lower_bound,
            gap: relative_gap(self.cost, lower_bound),
            ..self
        }
    }

    /// Total evaluations over all levels.
    pub fn total_evaluations(&self) -> u32 {
        self.evaluations.iter().sum()
    }
}

/// Everything fixed during one decision of horizon `H`: the model at the measured speed,
/// the input terms of each horizon step, and the cost terms.
pub struct Tree<'a, const H: usize> {
    pub model: &'a PredictionModel,
    pub speed: SpeedTerms,
    pub inputs: [StepInputs; H],
    pub cost: CostTerms,
    /// `lambda_sw * transitions(parent, j)` by parent and child; `None` when `lambda_sw = 0`.
    pub switching: Option<&'a [[f64; N_STATES]; N_STATES]>,
}

/// Evaluation counts per level, incremented by the code that evaluates.
#[derive(Clone, Copy, Debug, Default)]
pub struct Counts(pub [u32; MAX_HORIZON]);

impl<const H: usize> Tree<'_, H> {
    /// Predicts and costs the eight children of the node with current `i` and state
    /// `parent`, placed at horizon step `level` (1-based), and counts the eight evaluations.
    #[inline(always)]
    pub fn expand(
        &self,
        i: Vector2<f64>,
        parent: usize,
        level: usize,
        counts: &mut Counts,
    ) -> Children {
        let free = self.model.free_response(&self.speed, i);
        let children = self.cost.children(
            free,
            &self.inputs[level - 1],
            self.switching.map(|table| &table[parent]),
        );
        counts.0[level - 1] += N_STATES as u32;
        children
    }

    /// The free responses of `N` nodes with currents `(i_d[n], i_q[n])`, lane by lane.
    #[inline(always)]
    pub(super) fn free_lanes<const N: usize>(
        &self,
        i_d: &[f64; N],
        i_q: &[f64; N],
    ) -> ([f64; N], [f64; N]) {
        let mut free_d = [0.0; N];
        let mut free_q = [0.0; N];
        for n in 0..N {
            let f = self
                .model
                .free_response(&self.speed, Vector2::new(i_d[n], i_q[n]));
            free_d[n] = f.x;
            free_q[n] = f.y;
        }
        (free_d, free_q)
    }

    /// The switching terms of `N` nodes in states `parents[n]`, when `lambda_sw != 0`.
    #[inline(always)]
    fn switching_lanes<const N: usize>(
        &self,
        parents: &[usize; N],
    ) -> Option<[[f64; N_STATES]; N]> {
        self.switching
            .map(|table| lanes::from_fn(|n| table[parents[n]]))
    }

    /// For `N` nodes at horizon step `level - 1` (currents `i_d[n]`, `i_q[n]`, states
    /// `parents[n]`), the smallest stage cost among each node's eight children at step
    /// `level`, the last one (their currents are not needed); counts `8 N` evaluations.
    #[inline(always)]
    pub fn min_child_costs<const N: usize>(
        &self,
        i_d: &[f64; N],
        i_q: &[f64; N],
        parents: &[usize; N],
        level: usize,
        counts: &mut Counts,
    ) -> [f64; N] {
        let (free_d, free_q) = self.free_lanes(i_d, i_q);
        let inside = self.cost.all_inside(&free_d, &free_q);
        counts.0[level - 1] += (N * N_STATES) as u32;
        let step = &self.inputs[level - 1];
        if self.switching.is_none() && !self.cost.saturate && CostTerms::zero_vectors_vanish(step) {
            // The common case: six distinct children per node, the same minima
            // (CostTerms::min_leaves); IM-2 and IM-3's last level, 2 and 4 nodes.
            return self.cost.min_leaves::<N>(&free_d, &free_q, step, inside);
        }
        self.cost.min_child_costs::<N, false>(
            &free_d,
            &free_q,
            step,
            self.switching_lanes(parents).as_ref(),
            inside,
        )
    }

    /// [`Tree::min_child_costs`] of eight nodes: one limit test for all, then the minima in
    /// two groups of four (so that each group's working set stays in registers).
    #[inline(always)]
    pub fn min_child_costs_8(
        &self,
        i_d: &[f64; N_STATES],
        i_q: &[f64; N_STATES],
        parents: &[usize; N_STATES],
        level: usize,
        counts: &mut Counts,
    ) -> [f64; N_STATES] {
        let (free_d, free_q) = self.free_lanes(i_d, i_q);
        let inside = self.cost.all_inside(&free_d, &free_q);
        counts.0[level - 1] += (N_STATES * N_STATES) as u32;
        let step = &self.inputs[level - 1];
        let half = |a: &[f64; N_STATES], h: usize| -> [f64; 4] { lanes::from_fn(|n| a[4 * h + n]) };
        if self.switching.is_none() && !self.cost.saturate && CostTerms::zero_vectors_vanish(step) {
            // The common case: six distinct children per node (see CostTerms::min_leaves).
            let mut out = [0.0; N_STATES];
            for h in 0..2 {
                let m =
                    self.cost
                        .min_leaves::<4>(&half(&free_d, h), &half(&free_q, h), step, inside);
                out[4 * h..4 * h + 4].copy_from_slice(&m);
            }
            return out;
        }
        let mut out = [0.0; N_STATES];
        for h in 0..2 {
            let parents_h: [usize; 4] = lanes::from_fn(|n| parents[4 * h + n]);
            let m = self.cost.min_child_costs::<4, true>(
                &half(&free_d, h),
                &half(&free_q, h),
                step,
                self.switching_lanes(&parents_h).as_ref(),
                inside,
            );
            out[4 * h..4 * h + 4].copy_from_slice(&m);
        }
        out
    }

    /// The smallest stage cost among the eight children of a node (a last-level node,
    /// whose children's currents are not needed).
    #[inline(always)]
    pub fn min_child_cost(
        &self,
        i: Vector2<f64>,
        parent: usize,
        level: usize,
        counts: &mut Counts,
    ) -> f64 {
        min8(&self.expand(i, parent, level, counts).g)
    }
}

/// `(cost - lower_bound) / cost` for `0 <= lower_bound <= cost`: 0 when they are equal
/// (also both `+inf`), `+inf` when only the cost is infinite.
pub fn relative_gap(cost: f64, lower_bound: f64) -> f64 {
    if lower_bound >= cost {
        0.0
    } else if cost == f64::INFINITY {
        f64::INFINITY
    } else {
        (cost - lower_bound) / cost
    }
}

/// The smaller of two costs (costs are never NaN).
#[inline(always)]
pub fn min(a: f64, b: f64) -> f64 {
    if b < a {
        b
    } else {
        a
    }
}

/// The smallest of eight costs, reduced as a tree (short dependency chains, SIMD).
#[inline(always)]
pub fn min8(g: &[f64; N_STATES]) -> f64 {
    let a = [
        min(g[0], g[4]),
        min(g[1], g[5]),
        min(g[2], g[6]),
        min(g[3], g[7]),
    ];
    let b = [min(a[0], a[2]), min(a[1], a[3])];
    min(b[0], b[1])
}

/// The candidate order of spec §4: lower cost, then fewer leg transitions from the
/// parent's state, then lower index. True when `a` comes before `b`.
#[inline(always)]
pub fn precedes(a: (f64, u32, usize), b: (f64, u32, usize)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && (a.1 < b.1 || (a.1 == b.1 && a.2 < b.2)))
}

/// `FIRST[parent][mask]`: the state in `mask` (bit j = state j) with the fewest leg
/// transitions from `parent`, the lower index on a tie; 0 for an empty mask.
const FIRST: [[u8; 256]; N_STATES] = order_table();

/// The first state of each mask in the order of fewer transitions from the parent, then
/// lower index.
const fn order_table() -> [[u8; 256]; N_STATES] {
    let mut t = [[0u8; 256]; N_STATES];
    let mut parent = 0;
    while parent < N_STATES {
        let mut mask = 1;
        while mask < 256 {
            t[parent][mask] = first_of(parent, mask) as u8;
            mask += 1;
        }
        parent += 1;
    }
    t
}

const fn first_of(parent: usize, mask: usize) -> usize {
    let mut best = N_STATES;
    let mut j = 0;
    while j < N_STATES {
        if (mask >> j) & 1 == 1
            && (best == N_STATES || TRANSITIONS[parent][j] < TRANSITIONS[parent][best])
        {
            best = j;
        }
        j += 1;
    }
    best
}

/// The mask of the candidates whose key equals `m`.
#[inline(always)]
fn equal_mask(key: &[f64; N_STATES], m: f64) -> u8 {
    let mut mask = 0u8;
    for (j, &k) in key.iter().enumerate() {
        mask |= ((k == m) as u8) << j;
    }
    mask
}

/// `ORDER_KEY[parent][j] = 8 transitions(parent, j) + j`: the ties rule of spec §4 (fewer
/// leg transitions, then lower index) as one number per candidate, distinct within a row.
const ORDER_KEY: [[u8; N_STATES]; N_STATES] = order_keys();

const fn order_keys() -> [[u8; N_STATES]; N_STATES] {
    let mut t = [[0u8; N_STATES]; N_STATES];
    let mut parent = 0;
    while parent < N_STATES {
        let mut j = 0;
        while j < N_STATES {
            t[parent][j] = TRANSITIONS[parent][j] * N_STATES as u8 + j as u8;
            j += 1;
        }
        parent += 1;
    }
    t
}

/// The candidates' places in the order of spec §4 as integers: the key's bits, shifted above
/// [`ORDER_KEY`]. For keys that are `+0`, positive or `+inf` (never NaN or negative, as
/// costs and squared norms are) the bits rank like the values, and equal values have equal
/// bits, so comparing two of these integers is [`precedes`]; they are all distinct, and
/// the candidate is the low three bits.
#[inline(always)]
fn ranks(key: &[f64; N_STATES], parent: usize) -> [u128; N_STATES] {
    let tie = &ORDER_KEY[parent];
    lanes::from_fn(|j| ((key[j].to_bits() as u128) << 8) | tie[j] as u128)
}

/// The candidate of a rank from [`ranks`].
#[inline(always)]
fn candidate(rank: u128) -> usize {
    (rank & 7) as usize
}

/// The best and the second best of eight candidates with costs `g` (spec §5): the first
/// two in the order of spec §4, the second one restricted to a voltage other than the
/// first's. The same pair as [`first_in_order`] twice, the second call skipping
/// [`same_voltage_mask`] of the first, but computed without waiting for the first:
///
/// - if the best is a zero vector, the second best is the best active vector (1 to 6);
/// - otherwise it is the second of the whole order (the other zero vector shares no
///   voltage with an active one).
///
/// A knock-out over the distinct integer [`ranks`] (scalar compares and selects, shorter
/// than masks of vector compares): each match keeps the winner and the best it has beaten;
/// the runner-up of the whole is the better of the winner's runner-up and the other
/// side's winner.
#[inline(always)]
pub fn best_two(g: &[f64; N_STATES], parent: usize) -> [usize; 2] {
    let r = ranks(g, parent);
    let pair = |a: u128, b: u128| if a < b { (a, b) } else { (b, a) };
    let merge = |a: (u128, u128), b: (u128, u128)| {
        if a.0 < b.0 {
            (a.0, a.1.min(b.0))
        } else {
            (b.0, b.1.min(a.0))
        }
    };
    let (first, runner_up) = merge(
        merge(pair(r[0], r[4]), pair(r[2], r[6])),
        merge(pair(r[1], r[5]), pair(r[3], r[7])),
    );
    let best_active = (r[1].min(r[2]).min(r[3])).min(r[4].min(r[5]).min(r[6]));
    let first = candidate(first);
    let second = if is_zero_vector(first) {
        best_active
    } else {
        runner_up
    };
    [first, candidate(second)]
}

/// The first of the eight candidates in the order of spec §4 ([`precedes`]), ranked by
/// `key` and the leg transitions from `parent`, among those whose bit in `skip` is clear.
///
/// Without branches: the smallest open key `m`, the mask of the open candidates whose key
/// equals `m`, and the table [`FIRST`] for the fewest transitions, then the lower index.
/// That is the minimum of the (total) order of [`precedes`] because no key is NaN. At
/// least one bit of `skip` must be clear.
#[inline(always)]
pub fn first_in_order(key: &[f64; N_STATES], parent: usize, skip: u8) -> usize {
    let mut open_key = [0.0; N_STATES];
    for (j, o) in open_key.iter_mut().enumerate() {
        *o = if (skip >> j) & 1 == 0 {
            key[j]
        } else {
            f64::INFINITY
        };
    }
    let m = min8(&open_key);
    FIRST[parent][(equal_mask(key, m) & !skip) as usize] as usize
}

/// The states applying the same voltage as `j` (itself, or both zero vectors), as a mask.
#[inline(always)]
pub fn same_voltage_mask(j: usize) -> u8 {
    if is_zero_vector(j) {
        0b1000_0001
    } else {
        1 << j
    }
}

/// The limit fallback (spec §4): the level-1 state with the smallest predicted
/// `id^2 + iq^2`, ties by the usual order. A prediction with a component that is not
/// finite ranks as `+inf`.
///
/// The squares are formed after scaling every prediction by the same power of two,
/// `2^-e` with `2^(e-1) <= M < 2^e` for the largest finite component `M`, so that they
/// neither underflow to 0 (subnormal-scale currents, where every norm would tie) nor
/// overflow (huge currents). Scaling by a power of two is exact away from those ranges,
/// so there the norms rank exactly as the unscaled ones.
pub fn fallback(level1: &Children, applied: usize) -> usize {
    let mut big = 0.0f64;
    for j in 0..N_STATES {
        for x in [level1.i_d[j], level1.i_q[j]] {
            if x.is_finite() && abs(x) > big {
                big = abs(x);
            }
        }
    }
    let e = if big > 0.0 { libm::frexp(big).1 } else { 0 };
    let mut norm = [0.0; N_STATES];
    for (j, n) in norm.iter_mut().enumerate() {
        let (x, y) = (level1.i_d[j], level1.i_q[j]);
        *n = if x.is_finite() && y.is_finite() {
            let (a, b) = (libm::scalbn(x, -e), libm::scalbn(y, -e));
            a * a + b * b
        } else {
            f64::INFINITY
        };
    }
    first_in_order(&norm, applied, 0)
}

/// Builds the decision, applying the limit fallback when the best objective is `+inf`
/// (which means "every sequence breaks the limit": a feasible cost that overflows is
/// `f64::MAX`, see [`crate::cost::saturate`]).
pub fn finish(
    level1: &Children,
    applied: usize,
    state: usize,
    cost: f64,
    counts: Counts,
    horizon: usize,
) -> Decision {
    let limited = cost == f64::INFINITY;
    Decision {
        state: if limited {
            fallback(level1, applied)
        } else {
            state
        } as u8,
        cost,
        evaluations: counts.0,
        horizon: horizon as u8,
        limited,
        fault: false,
        lower_bound: cost,
        gap: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::switching::{same_voltage, transitions};

    /// The candidate order of spec §4 by a plain scan with [`precedes`] (the definition).
    fn first_by_scan(key: &[f64; N_STATES], parent: usize, skip: impl Fn(usize) -> bool) -> usize {
        let mut best: Option<usize> = None;
        for j in 0..N_STATES {
            if skip(j) {
                continue;
            }
            let k = (key[j], transitions(parent, j), j);
            if best.is_none_or(|b| precedes(k, (key[b], transitions(parent, b), b))) {
                best = Some(j);
            }
        }
        best.unwrap()
    }

    #[test]
    fn first_in_order_and_best_two_follow_the_definition() {
        // Keys from a small set, so that ties (also at +inf) are the rule, for every
        // parent: 8^8 combinations sampled deterministically.
        let values = [0.0, 1.0, 2.5, f64::INFINITY];
        let mut seed = 0x1234_5678_9ABC_DEF1_u64;
        for _ in 0..200_000 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let key: [f64; N_STATES] =
                core::array::from_fn(|j| values[((seed >> (4 * j)) & 3) as usize]);
            let parent = ((seed >> 40) & 7) as usize;
            let first = first_by_scan(&key, parent, |_| false);
            assert_eq!(
                first_in_order(&key, parent, 0),
                first,
                "{key:?} from {parent}"
            );
            let second = first_by_scan(&key, parent, |j| same_voltage(j, first));
            assert_eq!(
                best_two(&key, parent),
                [first, second],
                "{key:?} from {parent}"
            );
            let skip = same_voltage_mask(first);
            assert_eq!(first_in_order(&key, parent, skip), second);
        }
    }
}
