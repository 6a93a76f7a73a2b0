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

use super::{best_index, finish, Child, Counts, Decision, Tree};
use crate::params::ImCost;
use crate::switching::{same_voltage, N_STATES};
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

/// The best and the second best of `children` (SPEC 5).
#[inline(always)]
fn best_two(children: &[Child; N_STATES]) -> [usize; 2] {
    let first = best_index(children, |_, c| c.g, |_| false);
    let second = best_index(children, |_, c| c.g, |j| same_voltage(j, first));
    [first, second]
}

fn keep(parent: Option<&Node>, children: &[Child; N_STATES], k: usize, branch: usize) -> Node {
    let c = &children[k];
    let (acc, feasible) = match parent {
        None => (c.g, c.g != f64::INFINITY),
        Some(p) => (p.acc + c.g, p.feasible && c.g != f64::INFINITY),
    };
    Node {
        i: c.i,
        state: k,
        branch,
        acc,
        feasible,
    }
}

pub fn decide_im(
    tree: &Tree<'_>,
    i1: Vector2<f64>,
    applied: usize,
    horizon: usize,
    im_cost: ImCost,
) -> Decision {
    let mut counts = Counts::default();
    let level1 = tree.expand(i1, applied, 1, &mut counts);
    let kept = best_two(&level1);
    let mut nodes = [EMPTY; MAX_NODES];
    nodes[0] = keep(None, &level1, kept[0], 0);
    nodes[1] = keep(None, &level1, kept[1], 1);
    let mut n_nodes = 2;
    let mut branch_min = [f64::INFINITY; 2];
    for level in 2..=horizon {
        let mut next = [EMPTY; MAX_NODES];
        let mut n_next = 0;
        for node in &nodes[..n_nodes] {
            let children = tree.expand(node.i, node.state, level, &mut counts);
            if level == horizon {
                for c in &children {
                    let v = match im_cost {
                        ImCost::Terminal if node.feasible => c.g,
                        ImCost::Terminal => f64::INFINITY,
                        ImCost::Accumulated => node.acc + c.g,
                    };
                    if v < branch_min[node.branch] {
                        branch_min[node.branch] = v;
                    }
                }
            } else {
                for k in best_two(&children) {
                    next[n_next] = keep(Some(node), &children, k, node.branch);
                    n_next += 1;
                }
            }
        }
        nodes = next;
        n_nodes = n_next;
    }
    let (state, cost) = if branch_min[0] <= branch_min[1] {
        (kept[0], branch_min[0])
    } else {
        (kept[1], branch_min[1])
    };
    finish(&level1, state, cost, counts, horizon)
}
