//! Conventional N-step enumeration (paper eq. 10-13): all 8^N sequences, the cost summed
//! over the horizon, the first state of the best sequence applied.

use super::{best_index, finish, Child, Counts, Decision, Tree};
use crate::switching::N_STATES;
use nalgebra::Vector2;

/// The smallest summed cost over the continuations of a node whose sum so far is `acc`.
fn best_continuation(
    tree: &Tree<'_>,
    i: Vector2<f64>,
    state: usize,
    acc: f64,
    level: usize,
    horizon: usize,
    counts: &mut Counts,
) -> f64 {
    let children = tree.expand(i, state, level, counts);
    let mut best = f64::INFINITY;
    for (j, c) in children.iter().enumerate() {
        let sum = acc + c.g;
        let v = if level == horizon {
            sum
        } else {
            best_continuation(tree, c.i, j, sum, level + 1, horizon, counts)
        };
        if v < best {
            best = v;
        }
    }
    best
}

pub fn decide_full(tree: &Tree<'_>, i1: Vector2<f64>, applied: usize, horizon: usize) -> Decision {
    let mut counts = Counts::default();
    let level1 = tree.expand(i1, applied, 1, &mut counts);
    // A first-level candidate's cost is the minimum over its continuations (SPEC 4).
    let mut value = [0.0; N_STATES];
    for (j, c) in level1.iter().enumerate() {
        value[j] = if horizon == 1 {
            c.g
        } else {
            best_continuation(tree, c.i, j, c.g, 2, horizon, &mut counts)
        };
    }
    let best = best_index(&level1, |j, _: &Child| value[j], |_| false);
    finish(&level1, best, value[best], counts, horizon)
}
