//! The cost-to-go bounds of sphere decoding (`search::bounds`) are admissible: at every node
//! of every tree checked, by full enumeration below it, the node's bound is at most the
//! least rounded sum of its completions, and strictly below it unless it is the partial
//! sum itself (or both are the saturated `f64::MAX`), which is what the search's pruning
//! test needs to keep full enumeration's decision, ties included.

use pmsm_fcs_core::search::{Tail, Tree};
use pmsm_fcs_core::switching::N_STATES;
use pmsm_fcs_core::{Controller, ControllerConfig, Cost, MotorParams, Strategy};

mod common;
use common::{Rng, TreeParts};

use nalgebra::Vector2;

/// The least completion of the node (current `i`, `state`, sum `acc`) at step `level`,
/// checking the bound of every node below it on the way; counts the nodes with a bound
/// above the partial sum.
fn least_completion<const H: usize>(
    tree: &Tree<'_, H>,
    tail: &Tail,
    (i, state, acc): (Vector2<f64>, usize, f64),
    level: usize,
    tight: &mut u64,
) -> f64 {
    if level == H {
        return acc;
    }
    let mut counts = pmsm_fcs_core::search::Counts::default();
    let c = tree.expand(i, state, level + 1, &mut counts);
    let mut least = f64::INFINITY;
    for j in 0..N_STATES {
        let sum = tree.cost.add(acc, c.g[j]);
        if sum == f64::INFINITY {
            continue;
        }
        let node = (Vector2::new(c.i_d[j], c.i_q[j]), j, sum);
        let v = least_completion(tree, tail, node, level + 1, tight);
        least = least.min(v);
    }
    let b = tail.node(acc, level, state);
    assert!(b >= acc, "a bound below the partial sum");
    if b != acc {
        *tight += 1;
        assert!(
            b < least || (b == f64::MAX && least == f64::MAX),
            "level {level} of {H}: bound {b} against the least completion {least}"
        );
    }
    least
}

fn check<const H: usize>(rng: &mut Rng, cases: usize) -> u64 {
    let mut tight = 0;
    for case in 0..cases {
        let motor = if case % 2 == 0 {
            MotorParams::paper()
        } else {
            rng.motor()
        };
        let config = ControllerConfig {
            strategy: Strategy::Sphere,
            horizon: H,
            lambda_sw: [0.0, 0.073, 0.366, rng.range(0.0, 2.0)][case % 4],
            cost: if case % 3 == 2 { Cost::L1 } else { Cost::L2 },
            ts: [10e-6, 30e-6, 100e-6][case % 3],
            ..ControllerConfig::paper_im()
        };
        let c = Controller::new(motor, config).unwrap();
        // Near the operating point (references that can be held) and anywhere (the limit).
        let near = case % 2 == 0;
        let m = rng.measurement(motor.i_max, near);
        let parts = TreeParts::<H>::new(&c, &m);
        let tree = parts.tree();
        let tail = Tail::of(&tree);
        let mut counts = pmsm_fcs_core::search::Counts::default();
        let level1 = tree.expand(parts.i1, m.applied as usize, 1, &mut counts);
        for j in 0..N_STATES {
            if level1.g[j] != f64::INFINITY {
                let node = (Vector2::new(level1.i_d[j], level1.i_q[j]), j, level1.g[j]);
                least_completion(&tree, &tail, node, 1, &mut tight);
            }
        }
    }
    tight
}

#[test]
fn every_bound_is_below_every_completion_at_horizons_3_to_6() {
    let mut rng = Rng(0xAD_0155);
    let tight = check::<3>(&mut rng, 300)
        + check::<4>(&mut rng, 150)
        + check::<5>(&mut rng, 40)
        + check::<6>(&mut rng, 8);
    // The bound is more than the partial sum at many nodes (it is not vacuous).
    assert!(
        tight > 20_000,
        "only {tight} nodes with a bound above the partial sum"
    );
}
