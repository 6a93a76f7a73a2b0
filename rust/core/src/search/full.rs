//! Conventional N-step enumeration (paper eq. 10-13): all 8^N sequences, the cost summed
//! over the horizon, the first state of the best sequence applied.
//!
//! The tree is walked level by level with the sums formed as eq. 12 writes them,
//! `((g1 + g2) + g3) + ...`. The last level is evaluated eight nodes at a time
//! ([`Tree::min_child_costs_8`]): for the eight children of one node, the smallest stage
//! cost among each one's own eight children. A node's best continuation at the last step,
//! `min_k (s + g_k)`, is computed as `s + min_k g_k`: the same number, because rounding is
//! monotone, so the smallest `g_k` gives the smallest sum.

use super::{finish, first_in_order, min8, Children, Counts, Decision, Tree};
use crate::cost::CostTerms;
use crate::lanes;
use crate::switching::N_STATES;
use nalgebra::Vector2;

/// The eight states, as the parents of the eight children of one node.
const STATES: [usize; N_STATES] = [0, 1, 2, 3, 4, 5, 6, 7];

/// For the eight children `nodes` of one node, at horizon step H - 1, with the sums
/// `acc[j]` from step 1 down to child j: the smallest total over each child's eight
/// continuations to step H.
#[inline(always)]
fn last_step<const H: usize, const SAT: bool>(
    tree: &Tree<'_, H>,
    nodes: &Children,
    acc: &[f64; N_STATES],
    counts: &mut Counts,
) -> [f64; N_STATES] {
    let m = tree.min_child_costs_8(&nodes.i_d, &nodes.i_q, &STATES, H, counts);
    tree.cost.add_each::<SAT>(acc, &m)
}

/// The children of child `j` of `nodes` at horizon step `level`, with their sums.
#[inline(always)]
fn expand_child<const H: usize, const SAT: bool>(
    tree: &Tree<'_, H>,
    nodes: &Children,
    acc: &[f64; N_STATES],
    j: usize,
    level: usize,
    counts: &mut Counts,
) -> (Children, [f64; N_STATES]) {
    let i = Vector2::new(nodes.i_d[j], nodes.i_q[j]);
    let children = tree.expand(i, j, level, counts);
    let sums = tree.cost.add_each::<SAT>(&[acc[j]; N_STATES], &children.g);
    (children, sums)
}

/// For the eight children of the root (step 1) with their costs: the smallest total
/// over each one's continuations to step H (H = 2, 3 or 4: explicit loops, no recursion).
/// `SAT`: the decision's costs may overflow ([`crate::cost::CostTerms::saturate`]); a
/// const parameter so that the sums are plain vector additions otherwise.
#[inline(always)]
fn values<const H: usize, const SAT: bool>(
    tree: &Tree<'_, H>,
    level1: &Children,
    counts: &mut Counts,
) -> [f64; N_STATES] {
    let acc1 = &level1.g;
    if H == 2 {
        return last_step::<H, SAT>(tree, level1, acc1, counts);
    }
    let mut out = [0.0; N_STATES];
    for (j, v) in out.iter_mut().enumerate() {
        let (level2, acc2) = expand_child::<H, SAT>(tree, level1, acc1, j, 2, counts);
        *v = if H == 3 {
            min8(&last_step::<H, SAT>(tree, &level2, &acc2, counts))
        } else {
            let mut best = [0.0; N_STATES];
            for (k, b) in best.iter_mut().enumerate() {
                let (level3, acc3) = expand_child::<H, SAT>(tree, &level2, &acc2, k, 3, counts);
                *b = min8(&last_step::<H, SAT>(tree, &level3, &acc3, counts));
            }
            min8(&best)
        };
    }
    out
}

/// The children of one level-1 node: their sums from step 1, their free responses
/// (d, q), and whether none of their own children can be beyond the limit.
type Level2 = ([f64; N_STATES], [f64; N_STATES], [f64; N_STATES], bool);

/// [`values`] at horizon 3 in the common case (no switching term, no saturation, the
/// zero vectors' input terms zero at step 3: [`crate::cost::CostTerms::min_leaves`]), in
/// three flat passes instead of a walk: the 64 level-2 nodes with their sums and free
/// responses, then the 64 minima over their leaves, two nodes per SSE2 register (the
/// limit test only under a level-1 node whose children need it), then
/// `min_k (s_jk + m_jk)` per level-1 node.
/// The same numbers as [`values`]: the sums are `g1 + g2` and then `+ m`, left to right
/// (eq. 12), and `min_l (s + g_l) = s + min_l g_l` because rounding is monotone.
///
/// `L`: nodes per leaf group (2 fills an SSE2 register, 8 an AVX-512 one; with SSE2 or
/// AVX2, 4 measured slower than 2).
#[inline(always)]
fn values_3<const H: usize, const L: usize>(
    tree: &Tree<'_, H>,
    level1: &Children,
    counts: &mut Counts,
) -> [f64; N_STATES] {
    // Level 2, per level-1 node j: the sums to its children, their free responses, and
    // whether none of their leaves can be beyond the limit. (Loops, not closures: a
    // closure this large stays out of line, compiled without crate::simd's features.)
    let mut level2: [Level2; N_STATES] =
        [([0.0; N_STATES], [0.0; N_STATES], [0.0; N_STATES], false); N_STATES];
    for (j, node) in level2.iter_mut().enumerate() {
        let i = Vector2::new(level1.i_d[j], level1.i_q[j]);
        let c = tree.expand(i, j, 2, counts);
        let (d, q) = tree.free_lanes(&c.i_d, &c.i_q);
        let acc = tree.cost.add_each::<false>(&[level1.g[j]; N_STATES], &c.g);
        *node = (acc, d, q, tree.cost.all_inside(&d, &q));
    }
    counts.0[2] += (N_STATES * N_STATES * N_STATES) as u32;
    let step = &tree.inputs[H - 1];
    let mut value = [0.0; N_STATES];
    for (v, (acc, d, q, inside)) in value.iter_mut().zip(&level2) {
        let mut m = [0.0; N_STATES];
        for p in 0..N_STATES / L {
            let group = |a: &[f64; N_STATES]| -> [f64; L] { lanes::from_fn(|n| a[L * p + n]) };
            let g = tree
                .cost
                .min_leaves::<L>(&group(d), &group(q), step, *inside);
            m[L * p..L * p + L].copy_from_slice(&g);
        }
        *v = min8(&lanes::from_fn(|k| acc[k] + m[k]));
    }
    value
}

/// The decision of the full enumeration at horizon H (1 to 4).
pub fn decide_full<const H: usize>(
    tree: &Tree<'_, H>,
    i1: Vector2<f64>,
    applied: usize,
) -> Decision {
    decide_full_with::<H, 2>(tree, i1, applied)
}

/// [`decide_full`] with `L` nodes per leaf group at horizon 3 (the width of
/// [`crate::simd::Kernel`]: the same numbers for every `L`, only the instructions differ).
#[inline(always)]
pub fn decide_full_with<const H: usize, const L: usize>(
    tree: &Tree<'_, H>,
    i1: Vector2<f64>,
    applied: usize,
) -> Decision {
    let mut counts = Counts::default();
    let level1 = tree.expand(i1, applied, 1, &mut counts);
    // A first-level candidate's cost is the minimum over its continuations (spec §4).
    let fast3 = H == 3
        && tree.switching.is_none()
        && !tree.cost.saturate
        && CostTerms::zero_vectors_vanish(&tree.inputs[H - 1]);
    let value = if fast3 {
        values_3::<H, L>(tree, &level1, &mut counts)
    } else if H > 1 && tree.cost.saturate {
        values::<H, true>(tree, &level1, &mut counts)
    } else if H > 1 {
        values::<H, false>(tree, &level1, &mut counts)
    } else {
        level1.g
    };
    let best = first_in_order(&value, applied, 0);
    finish(&level1, applied, best, value[best], counts, H)
}
