//! Single-step FCS-MPCC (paper eq. 6-9): the best of 8 candidates from `i(k+1)`.

use super::{best_index, finish, Counts, Decision, Tree};
use nalgebra::Vector2;

pub fn decide_single(tree: &Tree<'_>, i1: Vector2<f64>, applied: usize) -> Decision {
    let mut counts = Counts::default();
    let level1 = tree.expand(i1, applied, 1, &mut counts);
    let best = best_index(&level1, |_, c| c.g, |_| false);
    finish(&level1, best, level1[best].g, counts, 1)
}
