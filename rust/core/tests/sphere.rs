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
        node_budget: u32::MAX,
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
                node_budget: u32::MAX,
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

/// The visiting order of the search, held to the straightforward decoder written out here
/// (the order and pruning rules of the module docstring, with a full insertion sort of each
/// node's children by `(cost, index)` and [`precedes`] on every key): for the same tree,
/// warm start and budget, the same evaluations at every level, the same budget flag, the
/// same sequence, state and cost bits. A change of which nodes are expanded, or in which
/// order (which moves the budget's cut), changes the counts or the flag.
mod visiting_order {
    use super::Rng;
    use nalgebra::Vector2;
    use pmsm_fcs_core::cost::{free_limit, may_overflow, CostTerms};
    use pmsm_fcs_core::math::sin_cos;
    use pmsm_fcs_core::model::PredictionModel;
    use pmsm_fcs_core::search::{finish, first_in_order, min8, precedes, Counts, Tree};
    use pmsm_fcs_core::switching::{transitions, N_STATES, TRANSITIONS};
    use pmsm_fcs_core::{
        Controller, ControllerConfig, Cost, Measurement, MotorParams, Outcome, Strategy,
        DEFAULT_NODE_BUDGET, MAX_HORIZON,
    };

    type Key = (f64, u32, usize);

    /// 0..8 in the order of `key` by [`precedes`], by insertion (every pair compared as
    /// the definition says).
    fn sorted(key: impl Fn(usize) -> Key) -> [usize; N_STATES] {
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

    /// The zero vector with more transitions from `parent`.
    fn redundant_zero(parent: usize) -> usize {
        if transitions(parent, 0) <= transitions(parent, 7) {
            7
        } else {
            0
        }
    }

    struct Plain<'t, 'a, const H: usize> {
        tree: &'t Tree<'a, H>,
        best: Key,
        best_seq: [u8; H],
        path: [u8; H],
        counts: Counts,
        evaluations: u32,
        budget: u32,
        hit: bool,
        dedup: bool,
    }

    impl<const H: usize> Plain<'_, '_, H> {
        fn node(
            &mut self,
            i: Vector2<f64>,
            state: usize,
            acc: f64,
            level: usize,
            root: (u32, usize),
        ) {
            if self.evaluations + 8 > self.budget {
                self.hit = true;
                return;
            }
            self.evaluations += 8;
            let c = self.tree.expand(i, state, level, &mut self.counts);
            if level == H {
                let sum = self.tree.cost.add(acc, min8(&c.g));
                if sum != f64::INFINITY && precedes((sum, root.0, root.1), self.best) {
                    self.best = (sum, root.0, root.1);
                    self.path[H - 1] = first_in_order(&c.g, state, 0) as u8;
                    self.best_seq = self.path;
                }
                return;
            }
            for k in sorted(|k| (c.g[k], 0, k)) {
                if self.dedup && k == redundant_zero(state) {
                    continue;
                }
                let sum = self.tree.cost.add(acc, c.g[k]);
                if sum == f64::INFINITY || !precedes((sum, root.0, root.1), self.best) {
                    break;
                }
                self.path[level - 1] = k as u8;
                self.node(Vector2::new(c.i_d[k], c.i_q[k]), k, sum, level + 1, root);
                if self.hit {
                    return;
                }
            }
        }
    }

    /// The straightforward decoder's outcome, on a tree built as the controller builds it.
    fn plain<const H: usize>(c: &Controller, m: &Measurement, previous: &[u8]) -> Outcome {
        let (motor, cfg) = (c.motor(), c.config());
        let model = PredictionModel::new(motor, cfg.ts);
        let speed = model.at_speed(m.w_e);
        let (sin_t, cos_t) = sin_cos(m.theta_e);
        let applied = m.applied as usize;
        let i1 = model.compensate_delay(&speed, Vector2::new(m.i_d, m.i_q), applied, cos_t, sin_t);
        let (inputs, finite) = model.horizon_inputs::<H>(m.w_e, cos_t, sin_t, cfg.angle_offset);
        let switching = TRANSITIONS.map(|row| row.map(|n| cfg.lambda_sw * n as f64));
        let reference = Vector2::new(m.i_d_ref, m.i_q_ref);
        let tree = Tree {
            model: &model,
            speed,
            inputs,
            cost: CostTerms {
                reference,
                i_max: motor.i_max,
                lambda_sw: cfg.lambda_sw,
                kind: cfg.cost,
                saturate: may_overflow(reference, motor.i_max, cfg.lambda_sw, cfg.cost, H),
                free_limit: if finite {
                    free_limit(motor.i_max, model.input_bound())
                } else {
                    Vector2::new(f64::NAN, f64::NAN)
                },
            },
            switching: (cfg.lambda_sw != 0.0).then_some(&switching),
        };
        let mut counts = Counts::default();
        let level1 = tree.expand(i1, applied, 1, &mut counts);
        let dedup = cfg.lambda_sw == 0.0;
        let mut s = Plain {
            tree: &tree,
            best: (f64::INFINITY, u32::MAX, usize::MAX),
            best_seq: [0; H],
            path: [0; H],
            counts,
            evaluations: 8,
            budget: cfg.node_budget,
            hit: false,
            dedup,
        };
        if previous.len() >= 2 {
            // The previous sequence shifted by one, its last state repeated, costed step by
            // step with the stage cost.
            let seq: [u8; H] = core::array::from_fn(|n| previous[(n + 1).min(previous.len() - 1)]);
            let first = seq[0] as usize;
            let (mut sum, mut i) = (
                level1.g[first],
                Vector2::new(level1.i_d[first], level1.i_q[first]),
            );
            for n in 1..H {
                if sum == f64::INFINITY {
                    break;
                }
                let u = seq[n] as usize;
                let f = model.free_response(&speed, i);
                i = Vector2::new(f.x + tree.inputs[n].d[u], f.y + tree.inputs[n].q[u]);
                sum = tree
                    .cost
                    .add(sum, tree.cost.stage(i, transitions(seq[n - 1] as usize, u)));
                s.counts.0[n] += 1;
                s.evaluations += 1;
            }
            if sum != f64::INFINITY {
                s.best = (sum, transitions(applied, first), first);
                s.best_seq = seq;
            }
        }
        let key1 = |j: usize| (level1.g[j], transitions(applied, j), j);
        for j in sorted(key1) {
            if dedup && j == redundant_zero(applied) {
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
                s.node(
                    Vector2::new(level1.i_d[j], level1.i_q[j]),
                    j,
                    key.0,
                    2,
                    (key.1, j),
                );
                if s.hit {
                    break;
                }
            }
        }
        let state = if s.best.2 < N_STATES { s.best.2 } else { 0 };
        let decision = finish(&level1, applied, state, s.best.0, s.counts, H);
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

    fn plain_at(c: &Controller, m: &Measurement, previous: &[u8]) -> Outcome {
        match c.config().horizon {
            8 => plain::<8>(c, m, previous),
            9 => plain::<9>(c, m, previous),
            10 => plain::<10>(c, m, previous),
            h => panic!("horizon {h} not covered here"),
        }
    }

    /// States where children tie exactly: at rest with the d axis on phase a and no q
    /// current or reference, the states mirrored about the d axis (V2 and V6, V3 and V5)
    /// cost the same at every step of a path that keeps `i_q = 0`; cold and warm, with
    /// budgets that cut the search early, late or not at all.
    #[test]
    fn ties_are_visited_in_the_order_of_the_straightforward_decoder() {
        let mut checked = 0;
        let mut differ = 0;
        for horizon in 8..=10 {
            for (n, &budget) in [9 * horizon as u32 + 16, 200, 600, DEFAULT_NODE_BUDGET]
                .iter()
                .enumerate()
            {
                for lambda_sw in [0.0, 0.2] {
                    let config = ControllerConfig {
                        strategy: Strategy::Sphere,
                        horizon,
                        cost: Cost::L2,
                        lambda_sw,
                        node_budget: budget,
                        ..ControllerConfig::paper_im()
                    };
                    let c = Controller::new(MotorParams::paper(), config).unwrap();
                    for applied in 0..8u8 {
                        let pairs = [-3.0, -1.0, 0.0, 0.5, 2.0].into_iter().flat_map(|i_d| {
                            [-4.0, -2.5, -1.0, 0.0, 1.0, 2.5, 4.0, 6.0].map(|r| (i_d, r))
                        });
                        for (i_d, i_d_ref) in pairs {
                            let m = Measurement {
                                i_d,
                                i_q: 0.0,
                                theta_e: 0.0,
                                w_e: 0.0,
                                i_d_ref,
                                i_q_ref: 0.0,
                                applied,
                            };
                            let cold = c.decide_with(&m, &[]).unwrap();
                            assert_eq!(cold, plain_at(&c, &m, &[]), "{m:?} {config:?}");
                            // Warm from a sequence through the mirrored pair.
                            let previous = [applied, 2, 6, 3, 5, 2, 6, 3, 5, 0];
                            let warm = c.decide_with(&m, &previous[..horizon]).unwrap();
                            assert_eq!(warm, plain_at(&c, &m, &previous[..horizon]), "{m:?}");
                            checked += 2;
                            differ += (n < 3 && cold.budget_hit) as u32;
                        }
                    }
                }
            }
        }
        assert!(
            differ > 20,
            "only {differ} of {checked} tie cases were cut by the budget"
        );
    }

    /// A drive's states: the paper's motor near its operating range (currents inside the
    /// limit, references up to it, speeds up to rated and beyond), each case a short run
    /// of consecutive decisions, the state drifting, the sequence fed back as the warm start
    /// as a drive does; budgets from the smallest allowed to the default, so the budget cuts
    /// the search at every depth.
    #[test]
    fn the_search_visits_the_nodes_of_the_straightforward_decoder() {
        let mut rng = Rng(0x0DE2_5EED);
        let (mut hits, mut decisions, mut total) = (0, 0, 0u64);
        for case in 0..240 {
            let horizon = 8 + case % 3;
            let budget = match case % 4 {
                0 | 1 => DEFAULT_NODE_BUDGET,
                2 => (8 * (horizon + 1)) as u32 + (rng.uniform() * 1000.0) as u32,
                _ => 3 * DEFAULT_NODE_BUDGET,
            };
            let motor = if case % 5 == 4 {
                MotorParams {
                    rs: rng.range(0.2, 2.0),
                    ld: rng.range(2e-3, 20e-3),
                    lq: rng.range(2e-3, 20e-3),
                    ..MotorParams::paper()
                }
            } else {
                MotorParams::paper()
            };
            let config = ControllerConfig {
                strategy: Strategy::Sphere,
                horizon,
                cost: if case % 7 == 6 { Cost::L1 } else { Cost::L2 },
                lambda_sw: if case % 6 == 5 {
                    rng.range(0.01, 1.0)
                } else {
                    0.0
                },
                angle_offset: if case % 8 == 7 { 0.5 } else { 0.0 },
                node_budget: budget,
                ..ControllerConfig::paper_im()
            };
            let c = Controller::new(motor, config).unwrap();
            let i_max = motor.i_max;
            let mut m = Measurement {
                i_d: rng.range(-0.8, 0.8) * i_max,
                i_q: rng.range(-0.8, 0.8) * i_max,
                theta_e: rng.range(0.0, 6.3),
                w_e: rng.range(-1.3, 1.3) * 4.0 * 157.0,
                i_d_ref: if rng.uniform() < 0.7 {
                    0.0
                } else {
                    rng.range(-3.0, 0.0)
                },
                i_q_ref: rng.range(-1.0, 1.0) * i_max,
                applied: rng.state(),
            };
            let mut previous: Vec<u8> = Vec::new();
            for step in 0..6 {
                let got = c.decide_with(&m, &previous).unwrap();
                let want = plain_at(&c, &m, &previous);
                assert_eq!(
                    got, want,
                    "case {case} step {step}: {m:?}, previous {previous:?}, {config:?}"
                );
                hits += got.budget_hit as u32;
                decisions += 1;
                total += got.decision.total_evaluations() as u64;
                // The next period: the state drifts, the decision is applied.
                previous = got.sequence().to_vec();
                m.applied = got.decision.state;
                m.theta_e += m.w_e * 30e-6;
                m.i_d += rng.range(-0.3, 0.3);
                m.i_q += rng.range(-0.3, 0.3);
            }
        }
        // The comparison covers cut searches and long ones, not only easy states.
        assert!(
            hits > 200 && hits < decisions - 200,
            "only {hits} budget hits in {decisions} decisions"
        );
        assert!(
            total / decisions as u64 > 300,
            "{total} evaluations in {decisions}"
        );
    }
}
