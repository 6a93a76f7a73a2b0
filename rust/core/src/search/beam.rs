//! A beam over the levels of the sphere decoder's tree: a first radius of bounded work
//! (spec, "Sphere decoding: beam"; in the manner of the K-best decoders, Zafra et al.,
//! TIE 2022).
//!
//! **What it does.** Level by level it keeps the `K` nodes of least bound (the bound of
//! [`super::bounds::Tail::node`], ties by the order in which the candidates were made:
//! parent in beam order, then state index) among the children of the nodes it kept at the
//! level above, dropping every node whose key `(beta, transitions of u_1 from u(k), u_1)`
//! does not precede the incumbent's; at the last level it completes each kept node by the
//! least of its eight leaves. It expands at most `K` nodes per level below the first, so it
//! costs at most `8 K (N - 1)` evaluations (counted as made, by [`super::Tree::expand`]).
//!
//! **Why only a radius.** The beam's best sequence is a complete sequence whose key is
//! computed with the same operations as the depth-first search's (so the same bits); the
//! search then starts from it as its incumbent and is otherwise unchanged. So the decision
//! is the exact one whenever the search finishes, and when the budget stops it the
//! certificate is the search's own (the least bound of every node left unexplored):
//! dropping nodes in the beam proves nothing and is not used as a proof. What the beam
//! buys is a radius that is often the optimum itself, found at a work that does not grow
//! with the tree: the depth-first search then spends its budget proving it (or finding
//! better), where on its own it spends much of it on a first dive that hugs the greedy path.

use super::{first_in_order, min8, precedes, Counts, Tail, Tree};
use crate::params::{MAX_BEAM_WIDTH, MAX_HORIZON};
use crate::switching::{transitions, N_STATES};
use nalgebra::Vector2;

/// A complete sequence's key in the order of spec §4 (cost, transitions of `u_1`, `u_1`).
pub type Key = (f64, u32, usize);

/// A kept node: its current, state, partial distance, bound and the states that lead to it.
#[derive(Clone, Copy)]
struct Node {
    i: Vector2<f64>,
    state: u8,
    acc: f64,
    beta: f64,
    path: [u8; MAX_HORIZON],
}

const EMPTY: Node = Node {
    i: Vector2::new(0.0, 0.0),
    state: 0,
    acc: 0.0,
    beta: f64::INFINITY,
    path: [0; MAX_HORIZON],
};

/// Up to `width` nodes in increasing bound (ties: the one offered first).
struct Level {
    nodes: [Node; MAX_BEAM_WIDTH],
    len: usize,
}

impl Level {
    const fn new() -> Self {
        Self {
            nodes: [EMPTY; MAX_BEAM_WIDTH],
            len: 0,
        }
    }

    /// The bound a node must be below to be kept: `+inf` until the level is full.
    #[inline(always)]
    fn cut(&self, width: usize) -> f64 {
        if self.len == width {
            self.nodes[width - 1].beta
        } else {
            f64::INFINITY
        }
    }

    /// Keeps `node` if it is among the `width` least bounds offered so far.
    #[inline(always)]
    fn offer(&mut self, width: usize, node: Node) {
        if self.len == width && node.beta >= self.nodes[width - 1].beta {
            return;
        }
        let mut p = if self.len < width {
            self.len += 1;
            self.len - 1
        } else {
            width - 1
        };
        while p > 0 && node.beta < self.nodes[p - 1].beta {
            self.nodes[p] = self.nodes[p - 1];
            p -= 1;
        }
        self.nodes[p] = node;
    }
}

/// The node of child `k` (of `children`, at step `level`) below the path `path`, with its
/// partial distance and bound.
#[inline(always)]
fn child(
    path: &[u8; MAX_HORIZON],
    level: usize,
    k: usize,
    children: &super::Children,
    (acc, beta): (f64, f64),
) -> Node {
    let mut path = *path;
    path[level - 1] = k as u8;
    let i = Vector2::new(children.i_d[k], children.i_q[k]);
    Node {
        i,
        state: k as u8,
        acc,
        beta,
        path,
    }
}

/// Where the beam starts: the level-1 children of `applied`, the width (1 to
/// [`MAX_BEAM_WIDTH`]) and the incumbent's key.
pub struct Root<'c> {
    pub level1: &'c super::Children,
    pub applied: usize,
    pub width: usize,
    pub incumbent: Key,
}

/// The beam's incumbent, and the work it made.
pub struct Found<const H: usize> {
    /// The best complete sequence's key if it precedes the incumbent given, and the sequence.
    pub best: Option<(Key, [u8; H])>,
    pub evaluations: u32,
}

/// The beam from `root`, pruned against its incumbent; `skip_zero(state)` is the zero vector
/// not to enter below a node in `state` ([`N_STATES`]: none).
pub fn beam<const H: usize, const SAT: bool>(
    tree: &Tree<'_, H>,
    tail: &Tail,
    root: Root<'_>,
    skip_zero: impl Fn(usize) -> usize,
    counts: &mut Counts,
) -> Found<H> {
    let Root {
        level1,
        applied,
        width,
        incumbent,
    } = root;
    let mut best = incumbent;
    let mut found: Option<[u8; H]> = None;
    let mut evaluations = 0u32;
    let inside = |beta: f64, root: usize, best: Key| {
        beta != f64::INFINITY && precedes((beta, transitions(applied, root), root), best)
    };
    // Two levels, filled in turn (made once: a level is a few kilobytes).
    let (mut a, mut b) = (Level::new(), Level::new());
    let (mut cur, mut next) = (&mut a, &mut b);
    let skip = skip_zero(applied);
    for j in 0..N_STATES {
        let beta = tail.node(level1.g[j], 1, j);
        if j != skip && inside(beta, j, best) {
            cur.offer(
                width,
                child(&[0; MAX_HORIZON], 1, j, level1, (level1.g[j], beta)),
            );
        }
    }
    for level in 2..=H {
        next.len = 0;
        for node in &cur.nodes[..cur.len] {
            let root = node.path[0] as usize;
            if !inside(node.beta, root, best) {
                continue;
            }
            let state = node.state as usize;
            let children = tree.expand(node.i, state, level, counts);
            evaluations += N_STATES as u32;
            if level == H {
                let sum = tree.cost.add_if::<SAT>(node.acc, min8(&children.g));
                let key = (sum, transitions(applied, root), root);
                if sum != f64::INFINITY && precedes(key, best) {
                    best = key;
                    let mut seq: [u8; H] = core::array::from_fn(|n| node.path[n]);
                    seq[H - 1] = first_in_order(&children.g, state, 0) as u8;
                    found = Some(seq);
                }
                continue;
            }
            // The children's bounds lane by lane; one test for those that cannot be kept.
            let skip = skip_zero(state);
            let acc: [f64; N_STATES] = core::array::from_fn(|k| {
                if k == skip {
                    f64::INFINITY
                } else {
                    tree.cost.add_if::<SAT>(node.acc, children.g[k])
                }
            });
            let beta: [f64; N_STATES] = core::array::from_fn(|k| tail.node(acc[k], level, k));
            let cut = next.cut(width);
            if min8(&beta) >= cut {
                continue;
            }
            for k in 0..N_STATES {
                if beta[k] < cut && inside(beta[k], root, best) {
                    next.offer(
                        width,
                        child(&node.path, level, k, &children, (acc[k], beta[k])),
                    );
                }
            }
        }
        core::mem::swap(&mut cur, &mut next);
    }
    Found {
        best: found.map(|seq| (best, seq)),
        evaluations,
    }
}
