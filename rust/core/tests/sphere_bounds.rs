//! The cost-to-go bounds of sphere decoding (`search::bounds`) are admissible: at every node
//! of every tree checked, by full enumeration below it, the node's bound is at most the
//! least rounded sum of its completions, and strictly below it unless it is the partial
//! sum itself (or both are the saturated `f64::MAX`), which is what the search's pruning
//! test needs to keep full enumeration's decision, ties included.

use pmsm_fcs_core::search::Tail;
use pmsm_fcs_core::{Controller, ControllerConfig, Cost, MotorParams, Strategy};

mod common;
use common::{each_node_with_its_least_completion, Node, Rng, TreeParts};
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
        let mut check = |(_, state, acc): Node, level: usize, least: f64| {
            let b = tail.node(acc, level, state);
            assert!(b >= acc, "a bound below the partial sum");
            if b != acc {
                tight += 1;
                assert!(
                    b < least || (b == f64::MAX && least == f64::MAX),
                    "level {level} of {H}: bound {b} against the least completion {least}"
                );
            }
        };
        each_node_with_its_least_completion(&tree, parts.i1, m.applied as usize, &mut check);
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
