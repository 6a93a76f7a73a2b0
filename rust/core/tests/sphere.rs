//! Sphere decoding against full enumeration and branch and bound, in the core alone
//! (spec §4-5): the same decision (state, cost bit for bit, limited) whatever the warm
//! start, the sequence it reports is optimal, and the node budget's flag.

use pmsm_fcs_core::switching::transitions;
use pmsm_fcs_core::{
    Controller, ControllerConfig, Cost, Measurement, MotorParams, Outcome, Strategy,
};

mod common;
use common::Rng;

struct Case {
    motor: MotorParams,
    config: ControllerConfig,
    m: Measurement,
    previous: Vec<u8>,
}

fn sample(rng: &mut Rng, strategy: Strategy, horizon: usize) -> Case {
    let motor = if rng.uniform() < 0.5 {
        MotorParams::paper()
    } else {
        rng.motor()
    };
    let config = ControllerConfig {
        strategy,
        horizon,
        lambda_sw: if rng.uniform() < 0.5 {
            0.0
        } else {
            rng.range(0.0, 2.0)
        },
        cost: if rng.uniform() < 0.7 {
            Cost::L2
        } else {
            Cost::L1
        },
        angle_offset: if rng.uniform() < 0.7 {
            0.0
        } else {
            rng.uniform()
        },
        node_budget: pmsm_fcs_core::MAX_NODE_BUDGET,
        ..ControllerConfig::paper_im()
    };
    let m = Measurement {
        i_d: rng.range(-16.0, 16.0),
        i_q: rng.range(-16.0, 16.0),
        theta_e: rng.range(-50.0, 50.0),
        w_e: rng.range(-2200.0, 2200.0),
        i_d_ref: rng.range(-12.0, 12.0),
        i_q_ref: rng.range(-12.0, 12.0),
        applied: rng.state(),
    };
    let len = (rng.uniform() * (horizon + 2) as f64) as usize;
    let previous = (0..len).map(|_| rng.state()).collect();
    Case {
        motor,
        config,
        m,
        previous,
    }
}

fn outcome(motor: MotorParams, config: ControllerConfig, m: &Measurement, prev: &[u8]) -> Outcome {
    Controller::new(motor, config)
        .unwrap()
        .decide_with(m, prev)
        .unwrap()
}

/// Sphere decoding (with a random warm start) against `other` (with none) at `horizons`.
fn check_against(other: Strategy, horizons: core::ops::RangeInclusive<usize>, cases: usize) {
    let mut rng = Rng(0xD1CE_0000 + *horizons.start() as u64);
    for h in horizons {
        for case in 0..cases {
            let c = sample(&mut rng, Strategy::Sphere, h);
            let s = outcome(c.motor, c.config, &c.m, &c.previous);
            let o = outcome(
                c.motor,
                ControllerConfig {
                    strategy: other,
                    ..c.config
                },
                &c.m,
                &[],
            );
            let (a, b) = (s.decision, o.decision);
            assert_eq!(
                (a.state, a.cost.to_bits(), a.limited, a.fault),
                (b.state, b.cost.to_bits(), b.limited, b.fault),
                "horizon {h}, case {case}: {:?} {:?}",
                c.m,
                c.previous
            );
            assert!(!s.budget_hit);
            let seq = s.sequence();
            assert_eq!(seq[0], a.state);
            assert_eq!(seq.len(), if a.limited { 1 } else { h });
            assert_eq!(a.evaluations[0], 8);
            assert!(a.evaluations[h..].iter().all(|&e| e == 0));
            if !a.limited && h > 1 {
                // Feeding the optimal sequence back (shifted) as a warm start of the same
                // state costs no more than a cold start, and decides the same.
                let mut prev = vec![c.m.applied];
                prev.extend_from_slice(seq);
                let warm = outcome(c.motor, c.config, &c.m, &prev);
                assert_eq!(warm.decision.state, a.state);
                assert_eq!(warm.decision.cost.to_bits(), a.cost.to_bits());
                assert_eq!(warm.sequence(), seq, "the warm start is the optimum");
            }
        }
    }
}

#[test]
fn sphere_equals_full_enumeration_at_horizons_1_to_4() {
    check_against(Strategy::Full, 1..=4, 300);
}

#[test]
fn sphere_equals_branch_and_bound_at_horizons_5_and_6() {
    check_against(Strategy::Bnb, 5..=6, 60);
}

#[test]
fn sphere_runs_at_horizon_10_and_prunes() {
    let mut rng = Rng(0x5EED_0010);
    for _ in 0..40 {
        let mut c = sample(&mut rng, Strategy::Sphere, 10);
        c.config.node_budget = pmsm_fcs_core::DEFAULT_NODE_BUDGET;
        let s = outcome(c.motor, c.config, &c.m, &c.previous);
        let d = s.decision;
        assert!(d.state < 8 && !d.cost.is_nan());
        assert!(d.total_evaluations() <= c.config.node_budget);
        let full: u64 = (1..=10u32).map(|n| 8u64.pow(n)).sum();
        assert!((d.total_evaluations() as u64) < full / 1000);
    }
}

#[test]
fn a_budget_hit_applies_the_best_sequence_found_and_is_flagged() {
    // The smallest budget allowed: level 1, the warm start and the first dive only.
    let mut rng = Rng(0x00B0_D6E7);
    let mut hits = 0;
    for _ in 0..200 {
        let mut c = sample(&mut rng, Strategy::Sphere, 8);
        c.config.lambda_sw = 0.0;
        c.config.node_budget = 9 * 8;
        let s = outcome(c.motor, c.config, &c.m, &c.previous);
        let d = s.decision;
        assert!(d.total_evaluations() <= 72);
        if s.budget_hit {
            hits += 1;
            if !d.limited {
                // What was applied is the first state of a complete sequence with that cost.
                assert_eq!(s.sequence().len(), 8);
                assert_eq!(s.sequence()[0], d.state);
                assert!(d.cost.is_finite());
            }
        }
        let exact = outcome(
            c.motor,
            ControllerConfig {
                node_budget: pmsm_fcs_core::MAX_NODE_BUDGET,
                ..c.config
            },
            &c.m,
            &c.previous,
        );
        assert!(!exact.budget_hit);
        // The budget only ever stops the search early: never a better cost than exact.
        if !d.limited && !exact.decision.limited {
            assert!(exact.decision.cost <= d.cost);
        }
        if !s.budget_hit {
            assert_eq!(s.decision, exact.decision);
        }
    }
    assert!(hits > 50, "only {hits} budget hits");
    let bad = ControllerConfig {
        strategy: Strategy::Sphere,
        horizon: 8,
        node_budget: 71,
        ..ControllerConfig::paper_im()
    };
    let e = Controller::new(MotorParams::paper(), bad).unwrap_err();
    assert!(e.to_string().starts_with("node_budget = 71"), "{e}");
}

#[test]
fn with_no_switching_cost_only_one_zero_vector_is_entered() {
    // At rest with a zero reference every step's best is a zero vector (cost 0); with
    // lambda_sw = 0 the redundant twin is skipped, so the search is one dive of eight
    // evaluations per level, from either zero vector as u(k).
    for applied in [0u8, 7] {
        let config = ControllerConfig {
            strategy: Strategy::Sphere,
            horizon: 10,
            cost: Cost::L2,
            ..ControllerConfig::paper_im()
        };
        let m = Measurement {
            i_d: 0.0,
            i_q: 0.0,
            theta_e: 0.0,
            w_e: 0.0,
            i_d_ref: 0.0,
            i_q_ref: 0.0,
            applied: 0,
        };
        let m = Measurement { applied, ..m };
        let s = outcome(MotorParams::paper(), config, &m, &[]);
        let near = if transitions(applied as usize, 0) <= transitions(applied as usize, 7) {
            0
        } else {
            7
        };
        assert!(s.sequence().iter().all(|&u| u == near));
        assert_eq!(s.decision.cost, 0.0);
        assert_eq!(s.decision.state, near);
        assert_eq!(s.decision.evaluations, [8; 10]);
    }
}

#[test]
fn previous_with_a_bad_state_is_an_error_naming_it() {
    let config = ControllerConfig {
        strategy: Strategy::Sphere,
        horizon: 3,
        ..ControllerConfig::paper_im()
    };
    let c = Controller::new(MotorParams::paper(), config).unwrap();
    let m = Measurement {
        i_d: 0.0,
        i_q: 1.0,
        theta_e: 0.1,
        w_e: 100.0,
        i_d_ref: 0.0,
        i_q_ref: 2.0,
        applied: 1,
    };
    let e = c.decide_with(&m, &[1, 2, 9]).unwrap_err();
    assert!(e.to_string().starts_with("previous = 9"), "{e}");
}
