//! Sphere decoding of the multistep problem (Geyer and Quevedo, "Multistep finite control
//! set model predictive control for power electronics", IEEE TPEL 29(12), 2014): the
//! decision of full enumeration (eq. 10-13, same cost, same tie rule of spec §4), up to
//! horizon 10.
//!
//! **Formulation.** With the squared error (`Cost::L2`) the objective over a sequence
//! `U = (u_1, ..., u_N)` of switching states is an integer least-squares problem. The
//! prediction (spec §3) is affine in the stacked dq input terms `v_n = B_n u_n`
//! (`B_n = diag(G, H) Park(theta_n) Clarke Vdc`, a 2x3 matrix on the leg states):
//! `e_n = (r - A^n i_1) - sum_{m <= n} A^{n-m} v_m`, so
//! `J(U) = ||Y - L V||^2 + lambda_sw ||Delta S||^2` with `L` block lower triangular
//! (block (n, m) = `A^{n-m}`) and `Delta S` the leg-state changes: for binary leg states a
//! transition count is exactly `||s_n - s_{n-1}||^2`, so the paper's switching term is the
//! `lambda ||Delta u||^2` of Geyer and Quevedo. `L` is already the triangular factor of
//! their method (`H` in their eq. 17): row block n depends on `u_1..u_n` only, and the
//! partial distance of the first n blocks, `d_n = sum_{m <= n} ||e_m||^2 (+ switching)`,
//! is exactly the sum of the first n stage costs, which the tree computes node by node
//! (same operations as `full`, so the same bits). The integer variables are the state
//! indices, one per step (the eight leg-state triples of spec §2); a node's children are
//! the eight states at the next step.
//!
//! **Search.** Depth first, children in increasing partial distance (Schnorr-Euchner
//! order, ties by index); a child is entered only while its key `(d_n, transitions of
//! u_1 from u(k), u_1)` precedes the incumbent's, the sphere of radius `d_N` of the best
//! sequence so far (partial distances never decrease along a path and rounding is
//! monotone, so no completion of a dropped node could precede). The initial radius is
//! the cost of the warm start: the previous decision's optimal sequence shifted by one
//! step, its last state repeated (Geyer and Quevedo, Section IV-C), evaluated along the
//! tree exactly as the search would. Without a warm start the first dive (greedy) sets it.
//! The current limit is a constraint: a node beyond it has partial distance `+inf` and
//! is never entered. The minimum over a last level's eight leaves is taken without
//! ordering them, and a node whose cheapest child is already outside the sphere (most
//! nodes) is left before its children are ordered. The order of the children is found by
//! branches (an insertion sort), not computed as data: the search is a chain of dependent
//! nodes, and the next node's current is then known once the branches are predicted,
//! where a branch-free selection (measured: 10-25 % slower) makes every node wait for
//! the previous one's costs.
//!
//! **`lambda_sw = 0`.** V0 and V7 apply the same (zero) voltage, so with no switching
//! cost the common-mode direction `(1, 1, 1)` of the leg states has no cost: the two zero
//! vectors have bit-identical subtrees (their input terms are both exactly 0), the
//! Hessian of the least-squares problem is singular along it, and a decoder over leg
//! states would see a zero pivot. Here the search enters only one of the two below each
//! node, the one with fewer transitions from the parent (the other's sequences have the
//! same sums and, at level 1, more transitions: they can never precede). With
//! `lambda_sw > 0` both are searched (their switching terms differ).
//!
//! **Budget.** The worst case is bounded by a node budget in stage-cost evaluations
//! (eight per expanded node, one per step of the warm start): before expanding a node the
//! search checks that eight more fit; when they do not, it stops, applies the best
//! sequence found (the warm start or a better one) and flags the decision
//! (`Outcome::budget_hit`). If no feasible sequence was found by then the limit fallback
//! applies and `limited` is set. Without a budget hit the decision is exact.

use super::{finish, first_in_order, min8, precedes, Counts, Outcome, Tree};
use crate::params::MAX_HORIZON;
use crate::switching::{transitions, N_STATES};
use nalgebra::Vector2;

/// A complete sequence's key in the order of spec §4; `(inf, MAX, MAX)` before any.
type Key = (f64, u32, usize);
const NONE: Key = (f64::INFINITY, u32::MAX, usize::MAX);

/// The indices 0..8 sorted by `key` (insertion sort: eight elements, no allocation).
#[inline(always)]
fn sorted_by(key: impl Fn(usize) -> Key) -> [usize; N_STATES] {
    let mut idx = [0, 1, 2, 3, 4, 5, 6, 7];
    for a in 1..N_STATES {
        let mut b = a;
        while b > 0 && precedes(key(idx[b]), key(idx[b - 1])) {
            idx.swap(b, b - 1);
            b -= 1;
        }
    }
    idx
}

/// The zero vector not to enter below a node in state `parent` when `lambda_sw = 0`: the
/// one with more leg transitions from it (an odd total, so never a tie).
#[inline(always)]
fn redundant_zero(parent: usize) -> usize {
    if transitions(parent, 0) <= transitions(parent, 7) {
        7
    } else {
        0
    }
}

struct Search<'t, 'a, const H: usize> {
    tree: &'t Tree<'a, H>,
    best: Key,
    best_seq: [u8; H],
    path: [u8; H],
    counts: Counts,
    evaluations: u32,
    budget: u32,
    hit: bool,
    /// `lambda_sw = 0`: enter one zero vector per node only.
    dedup: bool,
}

impl<const H: usize> Search<'_, '_, H> {
    /// Explores the children of a node at step `level` (>= 2) below level-1 state
    /// `root` (with `root_t` transitions from u(k)); `acc` is the node's partial distance.
    fn descend<const SAT: bool>(
        &mut self,
        i: Vector2<f64>,
        state: usize,
        acc: f64,
        level: usize,
        root: (u32, usize),
    ) {
        if self.evaluations + N_STATES as u32 > self.budget {
            self.hit = true;
            return;
        }
        self.evaluations += N_STATES as u32;
        let children = self.tree.expand(i, state, level, &mut self.counts);
        if level == H {
            let sum = self.tree.cost.add_if::<SAT>(acc, min8(&children.g));
            let key = (sum, root.0, root.1);
            if sum != f64::INFINITY && precedes(key, self.best) {
                self.best = key;
                self.path[level - 1] = first_in_order(&children.g, state, 0) as u8;
                self.best_seq = self.path;
            }
            return;
        }
        // The redundant zero vector as if beyond the limit: never entered. (Selected lane by
        // lane: a store into the copy would stall the vector loads that follow.)
        let skip = if self.dedup {
            redundant_zero(state)
        } else {
            N_STATES
        };
        let g: [f64; N_STATES] = core::array::from_fn(|j| {
            if j == skip {
                f64::INFINITY
            } else {
                children.g[j]
            }
        });
        // The cheapest child first: when it is outside the sphere (the common case), so are
        // the rest, and the node is left without ordering them.
        let sum = self.tree.cost.add_if::<SAT>(acc, min8(&g));
        if sum == f64::INFINITY || !precedes((sum, root.0, root.1), self.best) {
            return;
        }
        for (n, k) in sorted_by(|k| (g[k], 0, k)).into_iter().enumerate() {
            let sum = self.tree.cost.add_if::<SAT>(acc, g[k]);
            // Sorted ascending: once one child is outside the sphere, so are the rest. The
            // first one is inside (tested above).
            if n > 0 && (sum == f64::INFINITY || !precedes((sum, root.0, root.1), self.best)) {
                break;
            }
            self.path[level - 1] = k as u8;
            let next = Vector2::new(children.i_d[k], children.i_q[k]);
            self.descend::<SAT>(next, k, sum, level + 1, root);
            if self.hit {
                return;
            }
        }
    }
}

/// The sphere decoder's decision at horizon H (1 to 10), warm-started from `previous`
/// (the previous decision's sequence; fewer than two states: no warm start), within
/// `budget` evaluations. `dedup`: `lambda_sw = 0` (see the module docstring).
pub fn decide_sphere<const H: usize>(
    tree: &Tree<'_, H>,
    i1: Vector2<f64>,
    applied: usize,
    previous: &[u8],
    budget: u32,
    dedup: bool,
) -> Outcome {
    let mut counts = Counts::default();
    let level1 = tree.expand(i1, applied, 1, &mut counts);
    let mut s = Search {
        tree,
        best: NONE,
        best_seq: [0; H],
        path: [0; H],
        counts,
        evaluations: N_STATES as u32,
        budget,
        hit: false,
        dedup,
    };
    if previous.len() >= 2 {
        // The previous optimum shifted by one step, its last state repeated.
        let seq: [u8; H] = core::array::from_fn(|n| previous[(n + 1).min(previous.len() - 1)]);
        let first = seq[0] as usize;
        let mut sum = level1.g[first];
        let mut i = Vector2::new(level1.i_d[first], level1.i_q[first]);
        let mut parent = first;
        for (n, &u) in seq.iter().enumerate().skip(1) {
            if sum == f64::INFINITY {
                break;
            }
            let u = u as usize;
            let f = tree.model.free_response(&tree.speed, i);
            let step = &tree.inputs[n];
            i = Vector2::new(f.x + step.d[u], f.y + step.q[u]);
            sum = tree
                .cost
                .add(sum, tree.cost.stage(i, transitions(parent, u)));
            s.counts.0[n] += 1;
            s.evaluations += 1;
            parent = u;
        }
        if sum != f64::INFINITY {
            s.best = (sum, transitions(applied, first), first);
            s.best_seq = seq;
        }
    }
    let skip = if dedup {
        redundant_zero(applied)
    } else {
        N_STATES
    };
    let key1 = |j: usize| (level1.g[j], transitions(applied, j), j);
    for j in sorted_by(key1) {
        if j == skip {
            continue;
        }
        let key = key1(j);
        if key.0 == f64::INFINITY || !precedes(key, s.best) {
            break;
        }
        if H == 1 {
            s.best = key;
            s.best_seq[0] = j as u8;
        } else {
            s.path[0] = j as u8;
            let i = Vector2::new(level1.i_d[j], level1.i_q[j]);
            // The saturation test is compiled in only where costs may overflow.
            if tree.cost.saturate {
                s.descend::<true>(i, j, key.0, 2, (key.1, j));
            } else {
                s.descend::<false>(i, j, key.0, 2, (key.1, j));
            }
            if s.hit {
                break;
            }
        }
    }
    let state = if s.best.2 < N_STATES { s.best.2 } else { 0 };
    let decision = finish(&level1, applied, state, s.best.0, s.counts, H);
    let mut sequence = [0u8; MAX_HORIZON];
    let len = if decision.limited {
        sequence[0] = decision.state;
        1
    } else {
        sequence[..H].copy_from_slice(&s.best_seq);
        H
    };
    Outcome {
        decision,
        sequence,
        sequence_len: len as u8,
        budget_hit: s.hit,
    }
}
