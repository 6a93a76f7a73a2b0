//! The paper's improved multi-step search (eq. 14-21, SPEC 5).
//!
//! Level 1 keeps the best and the second best of the 8 candidates (the second best is
//! the best whose voltage differs, so never the other zero vector); every kept node is
//! expanded with all 8 candidates and, below the last level, again keeps its best and
//! second best. The decision takes the minimum over the last level and applies its
//! level-1 ancestor; on a tie the branch of the best wins.
//!
//! Decided here where the paper is silent: a path through a node that breaks the current
//! limit is infeasible, so its last-level values are `+inf` also under the terminal cost
//! (otherwise a state that breaks the limit at k+1 could be applied).

use super::{finish, first_in_order, min, same_voltage_mask, Children, Counts, Decision, Tree};
use crate::params::ImCost;
use nalgebra::Vector2;

/// A kept node of the IM tree.
#[derive(Clone, Copy, Debug)]
struct Node {
    i: Vector2<f64>,
    state: usize,
    /// 0: below the level-1 best, 1: below the level-1 second best.
    branch: usize,
    /// Stage costs summed from level 1 down to this node.
    acc: f64,
    /// No stage cost on the path so far broke the limit.
    feasible: bool,
}

const EMPTY: Node = Node {
    i: Vector2::new(0.0, 0.0),
    state: 0,
    branch: 0,
    acc: 0.0,
    feasible: false,
};

/// Most nodes kept at one level: 2^(N-2) at level N-1 for N <= 5.
const MAX_NODES: usize = 8;

/// The best and the second best of `children` of a node in state `parent` (SPEC 5).
#[inline(always)]
fn best_two(children: &Children, parent: usize) -> [usize; 2] {
    let first = first_in_order(&children.g, parent, 0);
    let second = first_in_order(&children.g, parent, same_voltage_mask(first));
    [first, second]
}

#[inline(always)]
fn keep(parent: Option<&Node>, children: &Children, k: usize, branch: usize) -> Node {
    let g = children.g[k];
    let (acc, feasible) = match parent {
        None => (g, g != f64::INFINITY),
        Some(p) => (p.acc + g, p.feasible && g != f64::INFINITY),
    };
    Node {
        i: Vector2::new(children.i_d[k], children.i_q[k]),
        state: k,
        branch,
        acc,
        feasible,
    }
}

/// The IM decision at horizon `H` (2 or more).
///
/// At the last level a node's contribution `min_j v_j` is formed without a per-child
/// sum: under the terminal cost `v_j = g_j` (or `+inf` on an infeasible path), and under
/// the accumulated cost `min_j (acc + g_j) = acc + min_j g_j` exactly (rounding is
/// monotone).
pub fn decide_im<const H: usize>(
    tree: &Tree<'_, H>,
    i1: Vector2<f64>,
    applied: usize,
    im_cost: ImCost,
) -> Decision {
    let mut counts = Counts::default();
    let level1 = tree.expand(i1, applied, 1, &mut counts);
    let kept = best_two(&level1, applied);
    let mut nodes = [EMPTY; MAX_NODES];
    nodes[0] = keep(None, &level1, kept[0], 0);
    nodes[1] = keep(None, &level1, kept[1], 1);
    let mut n_nodes = 2;
    let mut branch_min = [f64::INFINITY; 2];
    for level in 2..=H {
        if level == H {
            for node in &nodes[..n_nodes] {
                let m = tree.min_child_cost(node.i, node.state, level, &mut counts);
                let v = match im_cost {
                    ImCost::Terminal if node.feasible => m,
                    ImCost::Terminal => f64::INFINITY,
                    ImCost::Accumulated => node.acc + m,
                };
                branch_min[node.branch] = min(branch_min[node.branch], v);
            }
        } else {
            let mut next = [EMPTY; MAX_NODES];
            let mut n_next = 0;
            for node in &nodes[..n_nodes] {
                let children = tree.expand(node.i, node.state, level, &mut counts);
                for k in best_two(&children, node.state) {
                    next[n_next] = keep(Some(node), &children, k, node.branch);
                    n_next += 1;
                }
            }
            nodes = next;
            n_nodes = n_next;
        }
    }
    let (state, cost) = if branch_min[0] <= branch_min[1] {
        (kept[0], branch_min[0])
    } else {
        (kept[1], branch_min[1])
    };
    finish(&level1, applied, state, cost, counts, H)
}
