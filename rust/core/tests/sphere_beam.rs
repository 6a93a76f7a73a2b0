//! Sphere decoding with a beam for its first radius (`search::beam`): without a budget it
//! decides exactly as the search without the beam (state and cost bit for bit), and within
//! a budget its certificate holds against the exact search: `lower_bound <= optimum <=
//! cost`, every decision that is not optimal has `gap > 0`, and the work stays within the
//! budget.

use pmsm_fcs_core::{
    Controller, ControllerConfig, Cost, Measurement, MotorParams, Outcome, Strategy,
    MAX_BEAM_WIDTH, MAX_NODE_BUDGET,
};

mod common;
use common::Rng;

fn decide(motor: MotorParams, config: ControllerConfig, m: &Measurement, prev: &[u8]) -> Outcome {
    Controller::new(motor, config)
        .unwrap()
        .decide_with(m, prev)
        .unwrap()
}

/// Random cases at `horizon`: near the operating point (where the budget binds) half the
/// time, anywhere (the limit) otherwise. Returns how many budgeted decisions were not
/// optimal (so that the test is seen to exercise the certificate).
fn check(rng: &mut Rng, horizon: usize, cases: usize) -> usize {
    let mut suboptimal = 0;
    for case in 0..cases {
        // Random motors up to horizon 6 (beyond, some need more than MAX_NODE_BUDGET).
        let motor = if case % 2 == 0 || horizon > 6 {
            MotorParams::paper()
        } else {
            rng.motor()
        };
        let near = case % 4 < 2;
        let m = rng.measurement(motor.i_max, near);
        let exact = ControllerConfig {
            strategy: Strategy::Sphere,
            horizon,
            lambda_sw: [0.0, 0.073, 0.146, 0.366, rng.range(0.0, 2.0)][case % 5],
            cost: if case % 3 == 2 { Cost::L1 } else { Cost::L2 },
            node_budget: MAX_NODE_BUDGET,
            beam_width: 0,
            ..ControllerConfig::paper_im()
        };
        let len = (rng.uniform() * (horizon + 2) as f64) as usize;
        let prev: Vec<u8> = (0..len).map(|_| rng.state()).collect();
        let width = 1 + (rng.uniform() * MAX_BEAM_WIDTH as f64) as u32;
        let o = decide(motor, exact, &m, &prev).decision;
        assert!(o.gap == 0.0, "the exact search did not finish: {m:?}");
        // Unbudgeted: the same decision.
        let full = ControllerConfig {
            beam_width: width,
            ..exact
        };
        let b = decide(motor, full, &m, &prev).decision;
        assert_eq!(
            (b.state, b.cost.to_bits(), b.limited),
            (o.state, o.cost.to_bits(), o.limited),
            "width {width}, {m:?}"
        );
        // Budgeted: from the least that admits the beam to a few times its work.
        let most = 8 + horizon as u32 + 8 * width * (horizon as u32 - 1) + 8 * horizon as u32;
        let budget = most + (rng.uniform() * 3.0 * most as f64) as u32;
        let cfg = ControllerConfig {
            node_budget: budget,
            ..full
        };
        let d = decide(motor, cfg, &m, &prev).decision;
        assert!(
            d.total_evaluations() <= budget,
            "{} > {budget}",
            d.total_evaluations()
        );
        if o.limited {
            continue;
        }
        assert!(
            d.lower_bound <= o.cost && o.cost <= d.cost,
            "width {width}, budget {budget}: {} <= {} <= {} fails, {m:?}",
            d.lower_bound,
            o.cost,
            d.cost
        );
        if d.cost > o.cost {
            suboptimal += 1;
            assert!(d.gap > 0.0, "a suboptimal decision with gap 0: {m:?}");
        }
    }
    suboptimal
}

#[test]
fn the_beam_keeps_the_decision_and_the_certificate_at_horizons_3_to_10() {
    let mut rng = Rng(0xBEA_0003);
    let mut suboptimal = 0;
    for (h, cases) in [
        (3, 120),
        (4, 80),
        (5, 50),
        (6, 30),
        (8, 12),
        (9, 6),
        (10, 5),
    ] {
        suboptimal += check(&mut rng, h, cases);
    }
    assert!(
        suboptimal > 0,
        "no budgeted decision was suboptimal: the bound is not tested"
    );
}

#[test]
fn a_beam_width_past_its_maximum_is_refused() {
    let bad = ControllerConfig {
        strategy: Strategy::Sphere,
        horizon: 10,
        beam_width: MAX_BEAM_WIDTH as u32 + 1,
        ..ControllerConfig::paper_im()
    };
    let e = Controller::new(MotorParams::paper(), bad).unwrap_err();
    assert!(e.to_string().starts_with("beam_width = 65"), "{e}");
}
