//! Branch and bound against full enumeration, in the core alone (spec §4-5).
//!
//! `full` stops at horizon 4, so the oracle here is an independent enumeration of all 8^N
//! sequences written for this test from the public prediction model
//! ([`PredictionModel`]): the stage cost of spec §4 recomputed by hand, the sums formed as
//! eq. 12 writes them, `((g1 + g2) + g3) + ...`, each level-1 candidate valued by the
//! minimum over its continuations, the tie rule of spec §4, the limit fallback. It is
//! checked against the compiled `full` at horizons 1-4 and then stands in for it at 5
//! and 6.

use pmsm_fcs_core::math::sin_cos;
use pmsm_fcs_core::model::PredictionModel;
use pmsm_fcs_core::switching::transitions;
use pmsm_fcs_core::{Controller, ControllerConfig, Cost, Measurement, MotorParams, Strategy};

mod common;
use common::Rng;

/// What the oracle decides: state, cost, limited.
type Outcome = (u8, f64, bool);

/// Full enumeration of the 8^H sequences (see the module docstring).
fn enumerate(motor: &MotorParams, config: &ControllerConfig, m: &Measurement) -> Outcome {
    let model = PredictionModel::new(motor, config.ts);
    let speed = model.at_speed(m.w_e);
    let (s, c) = sin_cos(m.theta_e);
    let applied = m.applied as usize;
    let i1 = model.compensate_delay(&speed, nalgebra::Vector2::new(m.i_d, m.i_q), applied, c, s);
    let (inputs, _) = model.horizon_inputs::<10>(m.w_e, c, s, config.angle_offset);
    let h = config.horizon;
    let stage = |i: nalgebra::Vector2<f64>, n: u32| -> f64 {
        let g = if i.x.abs() <= motor.i_max && i.y.abs() <= motor.i_max {
            let (e_d, e_q) = (m.i_d_ref - i.x, m.i_q_ref - i.y);
            match config.cost {
                Cost::L1 => e_d.abs() + e_q.abs(),
                Cost::L2 => e_d * e_d + e_q * e_q,
            }
        } else {
            f64::INFINITY
        };
        if config.lambda_sw != 0.0 {
            g + config.lambda_sw * n as f64
        } else {
            g
        }
    };
    let child = |i: nalgebra::Vector2<f64>, level: usize, j: usize| {
        let f = model.free_response(&speed, i);
        nalgebra::Vector2::new(f.x + inputs[level - 1].d[j], f.y + inputs[level - 1].q[j])
    };
    // The smallest total over the continuations of a node at `level` (its sum `acc`).
    fn best(
        child: &dyn Fn(nalgebra::Vector2<f64>, usize, usize) -> nalgebra::Vector2<f64>,
        stage: &dyn Fn(nalgebra::Vector2<f64>, u32) -> f64,
        i: nalgebra::Vector2<f64>,
        state: usize,
        acc: f64,
        level: usize,
        h: usize,
    ) -> f64 {
        if level > h {
            return acc;
        }
        let mut b = f64::INFINITY;
        for j in 0..8 {
            let p = child(i, level, j);
            let v = best(
                child,
                stage,
                p,
                j,
                acc + stage(p, transitions(state, j)),
                level + 1,
                h,
            );
            if v < b {
                b = v;
            }
        }
        b
    }
    let mut pick: Option<(f64, u32, usize)> = None;
    let mut level1 = [nalgebra::Vector2::zeros(); 8];
    for (j, l1) in level1.iter_mut().enumerate() {
        let i = nalgebra::Vector2::new(i1.x, i1.y);
        let p = child(i, 1, j);
        *l1 = p;
        let g = stage(p, transitions(applied, j));
        let v = best(&child, &stage, p, j, g, 2, h);
        let key = (v, transitions(applied, j), j);
        if pick.is_none_or(|b| key < b) {
            pick = Some(key);
        }
    }
    let (cost, _, state) = pick.unwrap();
    if cost != f64::INFINITY {
        return (state as u8, cost, false);
    }
    // The limit fallback: the smallest predicted |i|^2 at level 1, same tie rule.
    let mut fb: Option<(f64, u32, usize)> = None;
    for (j, p) in level1.iter().enumerate() {
        let n = p.x * p.x + p.y * p.y;
        let key = (
            if n.is_nan() { f64::INFINITY } else { n },
            transitions(applied, j),
            j,
        );
        if fb.is_none_or(|b| key < b) {
            fb = Some(key);
        }
    }
    (fb.unwrap().2 as u8, cost, true)
}

fn config(
    strategy: Strategy,
    horizon: usize,
    lambda_sw: f64,
    angle_offset: f64,
    cost: Cost,
) -> ControllerConfig {
    ControllerConfig {
        strategy,
        horizon,
        lambda_sw,
        angle_offset,
        cost,
        ..ControllerConfig::paper_im()
    }
}

/// A random motor (or the paper's), controller weights and a measurement: currents inside
/// and beyond the limit, so that the limit prunes and the fallback happens.
fn sample(rng: &mut Rng) -> (MotorParams, f64, f64, Cost, Measurement) {
    let motor = if rng.uniform() < 0.5 {
        MotorParams::paper()
    } else {
        MotorParams {
            rs: rng.range(0.05, 5.0),
            ld: rng.range(1e-3, 30e-3),
            lq: rng.range(1e-3, 30e-3),
            psi_f: rng.range(0.02, 0.5),
            vdc: rng.range(24.0, 700.0),
            i_max: rng.range(1.0, 20.0),
            ..MotorParams::paper()
        }
    };
    let lambda_sw = if rng.uniform() < 0.5 {
        0.0
    } else {
        rng.range(0.0, 2.0)
    };
    let offset = if rng.uniform() < 0.7 {
        0.0
    } else {
        rng.uniform()
    };
    let m = Measurement {
        i_d: rng.range(-16.0, 16.0),
        i_q: rng.range(-16.0, 16.0),
        theta_e: rng.range(-50.0, 50.0),
        w_e: rng.range(-2200.0, 2200.0),
        i_d_ref: rng.range(-12.0, 12.0),
        i_q_ref: rng.range(-12.0, 12.0),
        applied: (rng.uniform() * 8.0) as u8,
    };
    let cost = if rng.uniform() < 0.5 {
        Cost::L1
    } else {
        Cost::L2
    };
    (motor, lambda_sw, offset, cost, m)
}

fn decide(motor: MotorParams, c: ControllerConfig, m: &Measurement) -> pmsm_fcs_core::Decision {
    Controller::new(motor, c).unwrap().decide(m).unwrap()
}

#[test]
fn the_oracle_is_the_compiled_full_enumeration() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for case in 0..300 {
        let (motor, lam, off, cost, m) = sample(&mut rng);
        let h = 1 + case % 4;
        let c = config(Strategy::Full, h, lam, off, cost);
        let full = decide(motor, c, &m);
        let oracle = enumerate(&motor, &c, &m);
        assert_eq!(
            (full.state, full.cost.to_bits(), full.limited),
            (oracle.0, oracle.1.to_bits(), oracle.2),
            "case {case}, horizon {h}: {m:?}"
        );
    }
}

/// The bnb decision equals the oracle's (state, cost bit for bit, limited) on `cases`
/// samples at horizon `h`, and its counts are those of a tree search: 8 at level 1, whole
/// nodes (multiples of 8) below, never more nodes at a level than the level above expanded
/// children, never more than full enumeration's 8^n, nothing past the horizon.
fn bnb_equals_enumeration(h: usize, cases: usize, seed: u64) {
    let mut rng = Rng(seed);
    let mut pruned = 0;
    for case in 0..cases {
        let (motor, lam, off, cost, m) = sample(&mut rng);
        let d = decide(motor, config(Strategy::Bnb, h, lam, off, cost), &m);
        let oracle = enumerate(&motor, &config(Strategy::Full, h, lam, off, cost), &m);
        assert_eq!(
            (d.state, d.cost.to_bits(), d.limited, d.fault),
            (oracle.0, oracle.1.to_bits(), oracle.2, false),
            "case {case}, horizon {h}: {m:?}"
        );
        let ev = &d.evaluations;
        assert_eq!(ev[0], 8);
        assert_eq!(d.horizon as usize, h);
        for n in 1..h {
            assert_eq!(ev[n] % 8, 0, "case {case}: {ev:?}");
            assert!(ev[n] <= 8 * ev[n - 1], "case {case}: {ev:?}");
            assert!(ev[n] <= 8u32.pow(n as u32 + 1), "case {case}: {ev:?}");
        }
        assert!(ev[h..].iter().all(|&e| e == 0), "case {case}: {ev:?}");
        let full_count: u32 = (1..=h as u32).map(|n| 8u32.pow(n)).sum();
        if d.total_evaluations() < full_count {
            pruned += 1;
        }
    }
    if h >= 2 {
        // The point of branch and bound: most decisions visit fewer nodes than full.
        assert!(
            pruned * 2 > cases,
            "only {pruned} of {cases} pruned at horizon {h}"
        );
    }
}

#[test]
fn bnb_equals_full_enumeration_at_horizons_1_to_4() {
    for h in 1..=4 {
        bnb_equals_enumeration(h, 400, 0x1234_5678 + h as u64);
    }
}

#[test]
fn bnb_equals_full_enumeration_at_horizon_5() {
    bnb_equals_enumeration(5, 200, 0xBEEF_0005);
}

#[test]
fn bnb_equals_full_enumeration_on_sampled_states_at_horizon_6() {
    bnb_equals_enumeration(6, 40, 0xBEEF_0006);
}

#[test]
fn bnb_counts_are_exactly_the_greedy_dive_when_it_is_optimal_at_once() {
    // At rest with a zero reference the zero vector is optimal at every step with cost 0
    // (the zero vector's prediction from i = 0, w = 0 is exactly 0); every other branch
    // costs more at its first step, so nothing after the first dive is entered: one node
    // expanded per level (the leaves' minimum is taken without expanding them further).
    for h in 1..=6 {
        let d = decide(
            MotorParams::paper(),
            config(Strategy::Bnb, h, 0.0, 0.0, Cost::L1),
            &Measurement {
                i_d: 0.0,
                i_q: 0.0,
                theta_e: 0.0,
                w_e: 0.0,
                i_d_ref: 0.0,
                i_q_ref: 0.0,
                applied: 0,
            },
        );
        assert_eq!(d.state, 0);
        assert_eq!(d.cost, 0.0);
        let mut expected = [0u32; pmsm_fcs_core::MAX_HORIZON];
        expected[..h].fill(8);
        assert_eq!(d.evaluations, expected, "horizon {h}");
    }
}
