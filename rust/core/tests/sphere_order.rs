//! The visiting order of the search, held to the straightforward decoder written out here
//! (the order and pruning rules of the module docstring, with a full insertion sort of each
//! node's children by `(bound, index)` and [`precedes`] on every key): for the same tree,
//! warm start and budget, the same evaluations at every level, the same budget flag, the
//! same sequence, state and cost bits. A change of which nodes are expanded, or in which
//! order (which moves the budget's cut), changes the counts or the flag.
mod common;
use common::Rng;
use common::TreeParts;
use nalgebra::Vector2;
use pmsm_fcs_core::search::{finish, first_in_order, min8, precedes, Counts, Tail, Tree};
use pmsm_fcs_core::switching::{transitions, N_STATES};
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
    tail: Tail,
    lower: f64,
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
        (acc, bound): (f64, f64),
        level: usize,
        root: (u32, usize),
    ) {
        if self.evaluations + 8 > self.budget {
            self.hit = true;
            self.lower = self.lower.min(bound);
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
        // Children by bound (partial distance and cost-to-go bound), the redundant zero
        // vector left out.
        let open: [bool; N_STATES] =
            core::array::from_fn(|k| !(self.dedup && k == redundant_zero(state)));
        let sum: [f64; N_STATES] = core::array::from_fn(|k| self.tree.cost.add(acc, c.g[k]));
        let beta: [f64; N_STATES] = core::array::from_fn(|k| self.tail.node(sum[k], level, k));
        let order: Vec<usize> = sorted(|k| (beta[k], 0, k))
            .into_iter()
            .filter(|&k| open[k])
            .collect();
        for (n, &k) in order.iter().enumerate() {
            let b = beta[k];
            if b == f64::INFINITY || !precedes((b, root.0, root.1), self.best) {
                break;
            }
            self.path[level - 1] = k as u8;
            self.node(
                Vector2::new(c.i_d[k], c.i_q[k]),
                k,
                (sum[k], b),
                level + 1,
                root,
            );
            if self.hit {
                if let Some(&next) = order.get(n + 1) {
                    self.lower = self.lower.min(beta[next]);
                }
                return;
            }
        }
    }
}

/// The straightforward decoder's outcome, on a tree built as the controller builds it.
fn plain<const H: usize>(c: &Controller, m: &Measurement, previous: &[u8]) -> Outcome {
    plain_with::<H>(c, m, previous, true)
}

/// [`plain`], with the cost-to-go bounds or (`bounded = false`) the partial sums alone.
fn plain_with<const H: usize>(
    c: &Controller,
    m: &Measurement,
    previous: &[u8],
    bounded: bool,
) -> Outcome {
    let cfg = c.config();
    let parts = TreeParts::<H>::new(c, m);
    let tree = parts.tree();
    let (i1, applied) = (parts.i1, m.applied as usize);
    let mut counts = Counts::default();
    let level1 = tree.expand(i1, applied, 1, &mut counts);
    let dedup = cfg.lambda_sw == 0.0;
    let mut s = Plain {
        tree: &tree,
        tail: if bounded { Tail::of(&tree) } else { Tail::NONE },
        lower: f64::INFINITY,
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
        // The previous sequence shifted by one, costed step by step with the stage cost,
        // its last state the best of the eight when the first dive still fits after it.
        let mut seq: [u8; H] = core::array::from_fn(|n| previous[(n + 1).min(previous.len() - 1)]);
        let first = seq[0] as usize;
        let rechoose = H >= 2 && 8 + (H - 2) + 8 * H <= cfg.node_budget as usize;
        let (mut sum, mut i) = (
            level1.g[first],
            Vector2::new(level1.i_d[first], level1.i_q[first]),
        );
        for n in 1..H {
            if sum == f64::INFINITY {
                break;
            }
            if rechoose && n == H - 1 {
                let last = tree.expand(i, seq[n - 1] as usize, H, &mut s.counts);
                s.evaluations += 8;
                seq[n] = first_in_order(&last.g, seq[n - 1] as usize, 0) as u8;
                sum = tree.cost.add(sum, min8(&last.g));
                break;
            }
            let u = seq[n] as usize;
            let f = tree.model.free_response(&tree.speed, i);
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
    let tail = s.tail;
    let key1 = |j: usize| (tail.node(level1.g[j], 1, j), transitions(applied, j), j);
    let order: Vec<usize> = sorted(key1)
        .into_iter()
        .filter(|&j| !(dedup && j == redundant_zero(applied)))
        .collect();
    for (n, &j) in order.iter().enumerate() {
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
                (level1.g[j], key.0),
                2,
                (key.1, j),
            );
            if s.hit {
                if let Some(&next) = order.get(n + 1) {
                    s.lower = s.lower.min(key1(next).0);
                }
                break;
            }
        }
    }
    let state = if s.best.2 < N_STATES { s.best.2 } else { 0 };
    let mut decision = finish(&level1, applied, state, s.best.0, s.counts, H);
    if s.hit {
        decision = decision.bounded(s.lower);
    }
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

/// The bounds never prune the optimum at the long horizons: on a drive's states (as in the
/// test above), the search without a budget decides as the decoder with the partial sums
/// alone (which is branch and bound, exact), and with a budget its certificate holds:
/// `lower_bound <= optimum <= cost`, a gap of 0 only for the optimum.
#[test]
fn the_bounds_keep_the_optimum_and_the_certificate_holds_at_horizons_7_to_10() {
    let mut rng = Rng(0xB0_0D5);
    let (mut hits, mut flagged) = (0, 0);
    for case in 0..24 {
        let horizon = 7 + case % 4;
        let lambda_sw = [0.0, 0.073, 0.146, 0.366][(case / 4) % 4];
        let config = ControllerConfig {
            strategy: Strategy::Sphere,
            horizon,
            cost: if case % 5 == 4 { Cost::L1 } else { Cost::L2 },
            lambda_sw,
            node_budget: pmsm_fcs_core::MAX_NODE_BUDGET,
            ..ControllerConfig::paper_im()
        };
        let exact = Controller::new(MotorParams::paper(), config).unwrap();
        let budgets = [9 * horizon as u32 + 7, 300, 1000, DEFAULT_NODE_BUDGET];
        let i_max = MotorParams::paper().i_max;
        let m = Measurement {
            i_d: rng.range(-0.5, 0.5) * i_max,
            i_q: rng.range(-0.9, 0.9) * i_max,
            theta_e: rng.range(0.0, 6.3),
            w_e: rng.range(-1.0, 1.0) * 4.0 * 157.0,
            i_d_ref: 0.0,
            i_q_ref: rng.range(-1.0, 1.0) * i_max,
            applied: rng.state(),
        };
        let previous: Vec<u8> = (0..=horizon).map(|_| rng.state()).collect();
        let want = plain_unbounded(&exact, &m);
        let got = exact.decide_with(&m, &previous).unwrap();
        assert!(!got.budget_hit && !want.budget_hit, "case {case}");
        let (a, b) = (got.decision, want.decision);
        assert_eq!(
            (a.state, a.cost.to_bits()),
            (b.state, b.cost.to_bits()),
            "case {case}"
        );
        assert_eq!((a.lower_bound.to_bits(), a.gap), (a.cost.to_bits(), 0.0));
        for budget in budgets {
            let c = Controller::new(
                MotorParams::paper(),
                ControllerConfig {
                    node_budget: budget,
                    ..config
                },
            )
            .unwrap();
            let d = c.decide_with(&m, &previous).unwrap();
            let dd = d.decision;
            assert!(
                dd.lower_bound <= a.cost && a.cost <= dd.cost,
                "case {case} {budget}"
            );
            if dd.gap == 0.0 {
                assert_eq!(dd.cost.to_bits(), a.cost.to_bits(), "case {case} {budget}");
            }
            assert!(d.budget_hit || dd.gap == 0.0);
            hits += d.budget_hit as u32;
            flagged += (dd.gap > 0.0) as u32;
        }
    }
    assert!(
        hits > 20 && flagged > 10,
        "{hits} budget hits, {flagged} with a gap"
    );
}

/// [`plain_with`] without bounds, cold, at the controller's horizon.
fn plain_unbounded(c: &Controller, m: &Measurement) -> Outcome {
    match c.config().horizon {
        7 => plain_with::<7>(c, m, &[], false),
        8 => plain_with::<8>(c, m, &[], false),
        9 => plain_with::<9>(c, m, &[], false),
        10 => plain_with::<10>(c, m, &[], false),
        h => panic!("horizon {h} not covered here"),
    }
}
