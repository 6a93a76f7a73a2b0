//! Single-step FCS-MPCC (paper eq. 6-9): the best of 8 candidates from `i(k+1)`.

use super::{finish, first_in_order, Counts, Decision, Tree};
use nalgebra::Vector2;

#[inline(always)]
pub fn decide_single<const H: usize>(
    tree: &Tree<'_, H>,
    i1: Vector2<f64>,
    applied: usize,
) -> Decision {
    let mut counts = Counts::default();
    let level1 = tree.expand(i1, applied, 1, &mut counts);
    let best = first_in_order(&level1.g, applied, 0);
    finish(&level1, applied, best, level1.g[best], counts, 1)
}
