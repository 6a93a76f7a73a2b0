//! Sphere decoding of the multistep problem: the decision of full enumeration (eq. 10-13,
//! same cost, same tie rule of spec §4) up to horizon 10, by a depth-first branch and bound
//! in the manner of Geyer and Quevedo ("Multistep finite control set model predictive
//! control for power electronics", IEEE TPEL 29(12), 2014), with a bound of its own and,
//! on request (`relaxed_bound`; l2, `lambda_sw > 0`), their relaxed bound.
//!
//! **What it is, and what of Geyer and Quevedo it uses.** The objective over a sequence
//! `U = (u_1, ..., u_N)` of switching states is `J(U) = sum_n g_n` (spec §4: the tracking
//! error, l1 or l2, plus `lambda_sw` per leg transition). The prediction (spec §3) is
//! causal: the stage cost of step n depends on `u_1..u_n` only, so the partial distance
//! `d_n = g_1 + ... + g_n`, computed node by node with the same operations as `full` (so
//! the same bits), never exceeds the cost of a completion; this is the triangular structure
//! that Geyer and Quevedo obtain by factoring the Hessian (their `H`, eq. 17). Taken from
//! them: the tree over the states of each step, depth first in Schnorr-Euchner order,
//! entering a node only while its bound is inside the sphere (the radius is the cost of
//! the best sequence so far), and the first radius from the previous optimum shifted by
//! one step (Section IV-C); and, when the configuration asks for it (`relaxed_bound`, off
//! by default: it saves evaluations but costs more time than they do, measured in
//! docs/sphere-decoding.md), for l2 with `lambda_sw > 0`, their change of variables
//! to the unconstrained solution, in an equivalent form ([`super::relaxed`]): in it a prefix
//! also pays for the *relaxed* error it forces on the later steps, and their partial
//! distance in the transformed space plus the unconstrained optimum equals `d_n + R_n`,
//! `R_n` the cost-to-go of the relaxed problem (legs real, no limit), which a Riccati
//! recursion per decision gives as a quadratic in the node's error and legs. It is tighter
//! than `d_n` only through the switching term (with `lambda_sw = 0` the unconstrained
//! problem has zero cost) and applies to l2 only. So every node's bound adds a lower
//! bound on its cost-to-go that holds for l1 and l2 and at every `lambda_sw`, also 0
//! ([`super::bounds`]): two consecutive errors cannot both vanish unless the input that
//! holds the reference is a vertex of the hexagon, and a dynamic programme over the eight
//! states adds the switching it forces. So a node at step n has the bound
//! `beta = max(d_n, (d_n + W_n(u_n)) (1 - 2^-45))`, and with the relaxed bound
//! `max(beta, (d_n + R_n - m_n) (1 - 2^-45))` (computed once for each node entered, before
//! it is expanded), below the rounded cost of each completion (strictly,
//! unless it is `d_n`; the margins are in `bounds` and `relaxed`).
//!
//! **Search.** Children in increasing bound (ties by index); a child is entered only while
//! its key `(beta, transitions of u_1 from u(k), u_1)` precedes the incumbent's (no
//! completion of a dropped node could). The first radius is the best of: the previous
//! decision's optimal sequence shifted by one step, its last state re-chosen among the
//! eight (when the budget leaves room for the first dive after it; else repeated),
//! evaluated along the tree exactly as the search would; and the first dive, which is
//! greedy in the order of the bounds. The current limit is a constraint: a node beyond it
//! has partial distance `+inf` and is never entered. The minimum over a last level's eight
//! leaves is taken without ordering them, and a node whose least child bound is already
//! outside the sphere (most nodes) is left before its children are ordered. The order of
//! the children is found by branches (an insertion sort), not computed as data: the search
//! is a chain of dependent nodes, and the next node's current is then known once the
//! branches are predicted, where a branch-free selection (measured: 10-25 % slower) makes
//! every node wait for the previous one's costs.
//!
//! **`lambda_sw = 0`.** V0 and V7 apply the same (zero) voltage, so with no switching cost
//! the two zero vectors have bit-identical subtrees (their input terms are both exactly 0):
//! the search enters only one of the two below each node, the one with fewer transitions
//! from the parent (the other's sequences have the same sums and, at level 1, more
//! transitions: they can never precede). With `lambda_sw > 0` both are searched.
//!
//! **Budget and certificate.** The worst case is bounded by a node budget in stage-cost
//! evaluations (eight per expanded node, one per step of the warm start, eight for its
//! re-chosen last state): before expanding a node the search checks that eight more fit;
//! when they do not, it stops, applies the best sequence found and flags the decision
//! (`Outcome::budget_hit`). A budget hit does not say the decision is suboptimal: the
//! certificate does. `Decision::lower_bound` is the least bound of the nodes left
//! unexplored (the node that did not fit and, at each level of the path, the next sibling
//! in order, which has the least bound of those not entered), or the cost if smaller, so
//! `lower_bound <= optimum <= cost`, and `gap = (cost - lower_bound) / cost` is 0 exactly
//! when the search finished or proved the incumbent optimal anyway. If no feasible
//! sequence was found by then the limit fallback applies and `limited` is set.

use super::beam::{beam, Key, Root};
use super::{finish, first_in_order, min, min8, precedes, Counts, Outcome, Relaxed, Tail, Tree};
use crate::params::{MAX_BEAM_WIDTH, MAX_HORIZON};
use crate::switching::{transitions, N_STATES};
use nalgebra::Vector2;

/// No sequence yet: after every key of spec §4.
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
    /// The cost-to-go bounds of this decision (`search::bounds`).
    tail: Tail,
    /// The relaxed problem's cost-to-go, where it applies (`search::relaxed`).
    relaxed: Option<Relaxed<H>>,
    best: Key,
    best_seq: [u8; H],
    path: [u8; H],
    counts: Counts,
    evaluations: u32,
    budget: u32,
    hit: bool,
    /// The least bound of the nodes left unexplored when the budget stopped the search.
    lower: f64,
    /// `lambda_sw = 0`: enter one zero vector per node only.
    dedup: bool,
}

impl<const H: usize> Search<'_, '_, H> {
    /// Explores the children (at step `level` >= 2) of a node in `state` below level-1
    /// state `root` (with `root.0` transitions from u(k)); `acc` is the node's partial
    /// distance and `bound` its bound.
    fn descend<const SAT: bool>(
        &mut self,
        i: Vector2<f64>,
        state: usize,
        (acc, bound): (f64, f64),
        level: usize,
        root: (u32, usize),
    ) {
        // The relaxed bound of the node itself (step level - 1), before it is expanded: one
        // quadratic per node entered rather than eight per node expanded. It only raises
        // the bound its parent tested, so only a raised bound is tested again.
        let bound = match &self.relaxed {
            Some(relaxed) => {
                let b = relaxed.node(bound, acc, i, level - 1, state);
                if b != bound && !precedes((b, root.0, root.1), self.best) {
                    return;
                }
                b
            }
            None => bound,
        };
        if self.evaluations + N_STATES as u32 > self.budget {
            self.hit = true;
            self.lower = min(self.lower, bound);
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
        let sum: [f64; N_STATES] = core::array::from_fn(|j| {
            if j == skip {
                f64::INFINITY
            } else {
                self.tree.cost.add_if::<SAT>(acc, children.g[j])
            }
        });
        let beta: [f64; N_STATES] = core::array::from_fn(|j| self.tail.node(sum[j], level, j));
        // The child of least bound first: when it is outside the sphere (the common case),
        // so are the rest, and the node is left before its children are ordered.
        let least = min8(&beta);
        if least == f64::INFINITY || !precedes((least, root.0, root.1), self.best) {
            return;
        }
        let order = sorted_by(|k| (beta[k], 0, k));
        for (n, &k) in order.iter().enumerate() {
            // Sorted by bound: once one child is outside the sphere, so are the rest. The
            // first one is inside (tested above).
            let b = beta[k];
            if n > 0 && (b == f64::INFINITY || !precedes((b, root.0, root.1), self.best)) {
                break;
            }
            self.path[level - 1] = k as u8;
            let next = Vector2::new(children.i_d[k], children.i_q[k]);
            self.descend::<SAT>(next, k, (sum[k], b), level + 1, root);
            if self.hit {
                // The siblings not entered: the next one has the least bound of them.
                if n + 1 < N_STATES {
                    self.lower = min(self.lower, beta[order[n + 1]]);
                }
                return;
            }
        }
    }

    /// The cost of `seq` (evaluated along the tree exactly as the search would, one
    /// evaluation per step after the first), its last state re-chosen among the eight
    /// (eight evaluations) when `rechoose`; `+inf` when it breaks the limit.
    fn evaluate(&mut self, level1: &super::Children, seq: &mut [u8; H], rechoose: bool) -> f64 {
        let tree = self.tree;
        let first = seq[0] as usize;
        let mut sum = level1.g[first];
        let mut i = Vector2::new(level1.i_d[first], level1.i_q[first]);
        let mut parent = first;
        #[allow(clippy::needless_range_loop)] // seq[n] is read, or re-chosen at the end
        for n in 1..H {
            if sum == f64::INFINITY {
                break;
            }
            if rechoose && n == H - 1 {
                let last = tree.expand(i, parent, H, &mut self.counts);
                self.evaluations += N_STATES as u32;
                seq[n] = first_in_order(&last.g, parent, 0) as u8;
                return tree.cost.add(sum, min8(&last.g));
            }
            let u = seq[n] as usize;
            let f = tree.model.free_response(&tree.speed, i);
            let step = &tree.inputs[n];
            i = Vector2::new(f.x + step.d[u], f.y + step.q[u]);
            sum = tree
                .cost
                .add(sum, tree.cost.stage(i, transitions(parent, u)));
            self.counts.0[n] += 1;
            self.evaluations += 1;
            parent = u;
        }
        sum
    }
}

/// The sphere decoder's decision at horizon H (1 to 10), warm-started from `previous`
/// (the previous decision's sequence; fewer than two states: no warm start), within
/// `budget` evaluations. `dedup`: `lambda_sw = 0` (see the module docstring). No beam:
/// [`decide_sphere_beam`] with width 0.
pub fn decide_sphere<const H: usize>(
    tree: &Tree<'_, H>,
    i1: Vector2<f64>,
    applied: usize,
    previous: &[u8],
    budget: u32,
    dedup: bool,
) -> Outcome {
    decide_sphere_beam(tree, i1, applied, previous, budget, 0, dedup)
}

/// [`decide_sphere`] whose first radius is also the best sequence of a beam of `width`
/// nodes per level ([`super::beam`]), run after the warm start when `width > 0`, `H >= 3`
/// and the budget leaves room for the beam's most work and the first dive after it.
/// Without the relaxed bound: [`decide_sphere_with`].
pub fn decide_sphere_beam<const H: usize>(
    tree: &Tree<'_, H>,
    i1: Vector2<f64>,
    applied: usize,
    previous: &[u8],
    budget: u32,
    width: u32,
    dedup: bool,
) -> Outcome {
    let options = SphereOptions {
        budget,
        beam_width: width,
        relaxed_bound: false,
    };
    decide_sphere_with(tree, i1, applied, previous, options, dedup)
}

/// What a sphere decoding may do besides its tree (the controller's configuration).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SphereOptions {
    /// The node budget in stage-cost evaluations.
    pub budget: u32,
    /// The beam's nodes per level (0: no beam).
    pub beam_width: u32,
    /// Geyer and Quevedo's bound beside the hexagon bound ([`super::relaxed`]), where it
    /// applies.
    pub relaxed_bound: bool,
}

/// [`decide_sphere_beam`] with all of [`SphereOptions`].
pub fn decide_sphere_with<const H: usize>(
    tree: &Tree<'_, H>,
    i1: Vector2<f64>,
    applied: usize,
    previous: &[u8],
    options: SphereOptions,
    dedup: bool,
) -> Outcome {
    let SphereOptions {
        budget,
        beam_width: width,
        relaxed_bound,
    } = options;
    let mut counts = Counts::default();
    let level1 = tree.expand(i1, applied, 1, &mut counts);
    let mut s = Search {
        tree,
        tail: Tail::of(tree),
        relaxed: if relaxed_bound {
            Relaxed::of(tree)
        } else {
            None
        },
        best: NONE,
        best_seq: [0; H],
        path: [0; H],
        counts,
        evaluations: N_STATES as u32,
        budget,
        hit: false,
        lower: f64::INFINITY,
        dedup,
    };
    if previous.len() >= 2 {
        // The previous optimum shifted by one step, its last state re-chosen when the
        // budget leaves room for the first dive after it (else repeated).
        let mut seq: [u8; H] = core::array::from_fn(|n| previous[(n + 1).min(previous.len() - 1)]);
        let dive = N_STATES as u32 * H as u32;
        let rechoose = H >= 2 && s.evaluations + (H as u32 - 2) + dive <= budget;
        let sum = s.evaluate(&level1, &mut seq, rechoose);
        if sum != f64::INFINITY {
            let first = seq[0] as usize;
            s.best = (sum, transitions(applied, first), first);
            s.best_seq = seq;
        }
    }
    let skip_zero = |state: usize| {
        if dedup {
            redundant_zero(state)
        } else {
            N_STATES
        }
    };
    let dive = N_STATES as u32 * H as u32;
    let most = N_STATES as u32 * width * (H as u32).saturating_sub(1);
    if width > 0 && H >= 3 && s.evaluations + most + dive <= budget {
        let width = (width as usize).min(MAX_BEAM_WIDTH);
        let root = |incumbent| Root {
            level1: &level1,
            applied,
            width,
            incumbent,
        };
        let found = if tree.cost.saturate {
            beam::<H, true>(tree, &s.tail, root(s.best), skip_zero, &mut s.counts)
        } else {
            beam::<H, false>(tree, &s.tail, root(s.best), skip_zero, &mut s.counts)
        };
        s.evaluations += found.evaluations;
        if let Some((key, seq)) = found.best {
            s.best = key;
            s.best_seq = seq;
        }
    }
    let skip = skip_zero(applied);
    let beta1: [f64; N_STATES] = core::array::from_fn(|j| s.tail.node(level1.g[j], 1, j));
    let key1 = |j: usize| (beta1[j], transitions(applied, j), j);
    let order = sorted_by(key1);
    for (n, &j) in order.iter().enumerate() {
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
            let node = (level1.g[j], key.0);
            // The saturation test is compiled in only where costs may overflow.
            if tree.cost.saturate {
                s.descend::<true>(i, j, node, 2, (key.1, j));
            } else {
                s.descend::<false>(i, j, node, 2, (key.1, j));
            }
            if s.hit {
                for &k in &order[n + 1..] {
                    if k != skip {
                        s.lower = min(s.lower, beta1[k]);
                        break;
                    }
                }
                break;
            }
        }
    }
    let state = if s.best.2 < N_STATES { s.best.2 } else { 0 };
    let mut decision = finish(&level1, applied, state, s.best.0, s.counts, H);
    if s.hit {
        decision = decision.bounded(s.lower);
    }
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
