//! Geyer and Quevedo's bound (`search::relaxed`): the relaxed cost-to-go of the Riccati
//! recursion equals the relaxed least-squares problem solved directly (over three real legs
//! per step, the formulation of Geyer and Quevedo), it is admissible at every node of
//! enumerated trees, and sphere decoding with it (`relaxed_bound`, off by default) decides as
//! a decoder without it.

use nalgebra::Vector2;
use pmsm_fcs_core::search::{Counts, Relaxed, Tail, Tree};
use pmsm_fcs_core::switching::{transitions, N_STATES, STATES};
use pmsm_fcs_core::{Controller, ControllerConfig, Cost, Measurement, MotorParams, Strategy};

mod common;
use common::{each_node_with_its_least_completion, Node, Rng, TreeParts};

fn controller(motor: MotorParams, horizon: usize, lambda_sw: f64, ts: f64) -> Controller {
    let config = ControllerConfig {
        strategy: Strategy::Sphere,
        horizon,
        lambda_sw,
        cost: Cost::L2,
        ts,
        node_budget: pmsm_fcs_core::MAX_NODE_BUDGET,
        relaxed_bound: true,
        ..ControllerConfig::paper_im()
    };
    Controller::new(motor, config).unwrap()
}

/// `min |b + Phi z|^2` by Householder QR of `[Phi | b]` (rows x cols, row-major): the
/// squared norm of what is left of `b` below the first `cols` rows.
#[allow(clippy::needless_range_loop)] // the textbook's indices, rows and columns
fn least_squares_residual(mut a: Vec<Vec<f64>>, cols: usize) -> f64 {
    let rows = a.len();
    for k in 0..cols {
        let norm = (k..rows).map(|r| a[r][k] * a[r][k]).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if a[k][k] > 0.0 { -norm } else { norm };
        let mut v: Vec<f64> = (k..rows).map(|r| a[r][k]).collect();
        v[0] -= alpha;
        let vv: f64 = v.iter().map(|x| x * x).sum();
        for c in k..=cols {
            let s: f64 = (k..rows).map(|r| v[r - k] * a[r][c]).sum::<f64>() * 2.0 / vv;
            for r in k..rows {
                a[r][c] -= s * v[r - k];
            }
        }
    }
    (cols..rows).map(|r| a[r][cols] * a[r][cols]).sum()
}

/// The relaxed cost-to-go from step `n` (error `e`, legs of `state`) by least squares over
/// the real legs `s_{n+1..H}` in `R^3`: errors `e_j = A e_{j-1} + w - V_j s_j` with
/// `V_j s = sum of the legs' input terms` (states 100, 010, 001), switching
/// `lambda |s_j - s_{j-1}|^2`.
fn direct<const H: usize>(tree: &Tree<'_, H>, n: usize, e: [f64; 2], state: usize) -> f64 {
    let (a, _) = tree.model.matrix(&tree.speed);
    let r = tree.cost.reference;
    let f = tree.model.free_response(&tree.speed, r);
    let w = [r.x - f.x, r.y - f.y];
    let lam = tree.cost.lambda_sw;
    let steps = H - n;
    let cols = 3 * steps;
    // Residual rows: 2 per error, 3 per switching; columns: the unknowns, then b.
    let mut rows: Vec<Vec<f64>> = Vec::new();
    // Error j as an affine function of the unknowns: e_j = E_j z + b_j.
    let mut ez = vec![vec![0.0; cols]; 2];
    let mut eb = e;
    let legs = [1usize, 3, 5];
    for j in 0..steps {
        let step = &tree.inputs[n + j];
        let mut nz = vec![vec![0.0; cols]; 2];
        for c in 0..cols {
            nz[0][c] = a[0] * ez[0][c] + a[1] * ez[1][c];
            nz[1][c] = a[2] * ez[0][c] + a[3] * ez[1][c];
        }
        for (l, &s) in legs.iter().enumerate() {
            nz[0][3 * j + l] -= step.d[s];
            nz[1][3 * j + l] -= step.q[s];
        }
        eb = [
            a[0] * eb[0] + a[1] * eb[1] + w[0],
            a[2] * eb[0] + a[3] * eb[1] + w[1],
        ];
        ez = nz;
        for ax in 0..2 {
            let mut row = ez[ax].clone();
            row.push(eb[ax]);
            rows.push(row);
        }
        let sq = lam.sqrt();
        for l in 0..3 {
            let mut row = vec![0.0; cols + 1];
            row[3 * j + l] = sq;
            if j == 0 {
                row[cols] = -sq * STATES[state][l] as f64;
            } else {
                row[3 * (j - 1) + l] = -sq;
            }
            rows.push(row);
        }
    }
    least_squares_residual(rows, cols)
}

fn check_riccati<const H: usize>(rng: &mut Rng, cases: usize) -> usize {
    let mut checked = 0;
    for case in 0..cases {
        let motor = if case % 2 == 0 {
            MotorParams::paper()
        } else {
            rng.motor()
        };
        let lam = [0.073, 0.366, 1.0, rng.range(0.05, 2.0)][case % 4];
        let c = controller(motor, H, lam, [10e-6, 30e-6, 100e-6][case % 3]);
        let m = rng.measurement(motor.i_max, case % 3 != 0);
        let parts = TreeParts::<H>::new(&c, &m);
        let tree = parts.tree();
        let Some(relaxed) = Relaxed::of(&tree) else {
            continue;
        };
        for n in 1..H {
            for _ in 0..4 {
                let u = rng.state() as usize;
                let i = Vector2::new(
                    rng.range(-1.0, 1.0) * motor.i_max,
                    rng.range(-1.0, 1.0) * motor.i_max,
                );
                let e = [m.i_d_ref - i.x, m.i_q_ref - i.y];
                let margin = relaxed.margin(n);
                let riccati = relaxed.cost_to_go(n, i, u) + margin;
                let ls = direct(&tree, n, e, u);
                // The recursion's error is within a sixteenth of the margin (the module
                // docstring's estimate, 2^-24 T_n against 2^-20 T_n).
                assert!(
                    (riccati - ls).abs() <= margin / 16.0,
                    "H {H}, step {n}, case {case}: Riccati {riccati}, least squares {ls}, \
                     margin {margin}"
                );
                assert!(
                    margin < 1e-3 * (1.0 + ls),
                    "a margin of {margin} against {ls}"
                );
                checked += 1;
            }
        }
    }
    checked
}

#[test]
fn the_riccati_cost_to_go_is_the_relaxed_least_squares_problem() {
    let mut rng = Rng(0x6E0_0E5);
    let checked = check_riccati::<2>(&mut rng, 40)
        + check_riccati::<3>(&mut rng, 40)
        + check_riccati::<6>(&mut rng, 40)
        + check_riccati::<10>(&mut rng, 40);
    assert!(checked > 1500, "only {checked} nodes checked");
}

#[test]
fn the_relaxed_bound_applies_only_to_l2_with_switching() {
    let motor = MotorParams::paper();
    let m = Measurement {
        i_d: 0.5,
        i_q: 3.0,
        theta_e: 0.3,
        w_e: 418.0,
        i_d_ref: 0.0,
        i_q_ref: 4.0,
        applied: 1,
    };
    let on = controller(motor, 6, 0.146, 30e-6);
    assert!(Relaxed::of(&TreeParts::<6>::new(&on, &m).tree()).is_some());
    let zero = controller(motor, 6, 0.0, 30e-6);
    assert!(Relaxed::of(&TreeParts::<6>::new(&zero, &m).tree()).is_none());
    let l1 = Controller::new(
        motor,
        ControllerConfig {
            cost: Cost::L1,
            ..*on.config()
        },
    )
    .unwrap();
    assert!(Relaxed::of(&TreeParts::<6>::new(&l1, &m).tree()).is_none());
}

fn check_admissible<const H: usize>(rng: &mut Rng, cases: usize) -> u64 {
    let mut tight = 0;
    for case in 0..cases {
        let motor = if case % 2 == 0 {
            MotorParams::paper()
        } else {
            rng.motor()
        };
        let lam = [0.073, 0.366, rng.range(0.0, 2.0)][case % 3];
        let c = controller(motor, H, lam, [10e-6, 30e-6, 100e-6][case % 3]);
        let m = rng.measurement(motor.i_max, case % 2 == 0);
        let parts = TreeParts::<H>::new(&c, &m);
        let tree = parts.tree();
        let tail = Tail::of(&tree);
        let Some(relaxed) = Relaxed::of(&tree) else {
            continue;
        };
        let mut check = |(i, state, acc): Node, level: usize, least: f64| {
            let beta = tail.node(acc, level, state);
            let b = relaxed.node(beta, acc, i, level, state);
            assert!(b >= beta);
            if b != beta {
                tight += 1;
                assert!(
                    b < least,
                    "level {level} of {H}: bound {b} against the least completion {least}"
                );
            }
        };
        each_node_with_its_least_completion(&tree, parts.i1, m.applied as usize, &mut check);
    }
    tight
}

#[test]
fn the_relaxed_bound_is_below_every_completion_at_horizons_2_to_6() {
    let mut rng = Rng(0x6E0_AD15);
    let tight = check_admissible::<2>(&mut rng, 300)
        + check_admissible::<3>(&mut rng, 200)
        + check_admissible::<4>(&mut rng, 100)
        + check_admissible::<5>(&mut rng, 30)
        + check_admissible::<6>(&mut rng, 8);
    // It is tighter than the hexagon bound at many nodes (it is not vacuous).
    assert!(tight > 20_000, "only {tight} nodes where it is tighter");
}

/// A decoder of the test's own: depth first, pruned by the partial sums and the hexagon
/// bound only (the search before the relaxed bound), exact; the key of spec §4.
fn exact_without_relaxed<const H: usize>(
    tree: &Tree<'_, H>,
    i1: Vector2<f64>,
    applied: usize,
) -> (f64, u32, usize) {
    let tail = Tail::of(tree);
    let mut best = (f64::INFINITY, u32::MAX, usize::MAX);
    fn precedes(a: (f64, u32, usize), b: (f64, u32, usize)) -> bool {
        a.0 < b.0 || (a.0 == b.0 && (a.1 < b.1 || (a.1 == b.1 && a.2 < b.2)))
    }
    #[allow(clippy::too_many_arguments)]
    fn go<const H: usize>(
        tree: &Tree<'_, H>,
        tail: &Tail,
        i: Vector2<f64>,
        state: usize,
        acc: f64,
        level: usize,
        root: (u32, usize),
        best: &mut (f64, u32, usize),
    ) {
        if level == H {
            let key = (acc, root.0, root.1);
            if precedes(key, *best) {
                *best = key;
            }
            return;
        }
        let mut counts = Counts::default();
        let c = tree.expand(i, state, level + 1, &mut counts);
        for j in 0..N_STATES {
            let sum = tree.cost.add(acc, c.g[j]);
            let b = if level + 1 == H {
                sum
            } else {
                tail.node(sum, level + 1, j)
            };
            if sum == f64::INFINITY || !precedes((b, root.0, root.1), *best) {
                continue;
            }
            let next = Vector2::new(c.i_d[j], c.i_q[j]);
            go(tree, tail, next, j, sum, level + 1, root, best);
        }
    }
    let mut counts = Counts::default();
    let level1 = tree.expand(i1, applied, 1, &mut counts);
    for j in 0..N_STATES {
        if level1.g[j] == f64::INFINITY {
            continue;
        }
        let root = (transitions(applied, j), j);
        let i = Vector2::new(level1.i_d[j], level1.i_q[j]);
        go(tree, &tail, i, j, level1.g[j], 1, root, &mut best);
    }
    best
}

fn check_decisions<const H: usize>(rng: &mut Rng, cases: usize) -> usize {
    let mut relaxed_on = 0;
    for case in 0..cases {
        let motor = MotorParams::paper();
        let lam = [0.073, 0.146, 0.22, 0.366, 0.585][case % 5];
        let c = controller(motor, H, lam, 30e-6);
        // Closed-loop-like: near the operating point, the reference reachable.
        let m = rng.measurement(motor.i_max, true);
        let parts = TreeParts::<H>::new(&c, &m);
        let tree = parts.tree();
        relaxed_on += Relaxed::of(&tree).is_some() as usize;
        let (cost, _, state) = exact_without_relaxed(&tree, parts.i1, m.applied as usize);
        let d = c.decide_with(&m, &[]).unwrap();
        assert!(!d.budget_hit);
        if cost == f64::INFINITY {
            assert!(d.decision.limited);
            continue;
        }
        assert_eq!(
            (d.decision.state as usize, d.decision.cost.to_bits()),
            (state, cost.to_bits()),
            "H {H}, case {case}: {m:?}"
        );
    }
    relaxed_on
}

#[test]
fn sphere_decoding_with_the_relaxed_bound_decides_as_without_it_up_to_horizon_10() {
    let mut rng = Rng(0x6E0_DEC1);
    let on = check_decisions::<7>(&mut rng, 40)
        + check_decisions::<8>(&mut rng, 30)
        + check_decisions::<10>(&mut rng, 20);
    assert!(on > 80, "the relaxed bound applied in only {on} decisions");
}

#[test]
fn the_relaxed_bound_is_off_by_default_and_saves_evaluations_when_asked_for() {
    let mut rng = Rng(0x0FF_DEF);
    let motor = MotorParams::paper();
    assert!(!ControllerConfig::paper_im().relaxed_bound);
    let on = controller(motor, 8, 0.366, 30e-6);
    let off = Controller::new(
        motor,
        ControllerConfig {
            relaxed_bound: false,
            ..*on.config()
        },
    )
    .unwrap();
    let (mut with, mut without) = (0u64, 0u64);
    for _ in 0..20 {
        let m = rng.measurement(motor.i_max, true);
        let (a, b) = (
            on.decide_with(&m, &[]).unwrap(),
            off.decide_with(&m, &[]).unwrap(),
        );
        assert_eq!(
            (a.decision.state, a.decision.cost.to_bits()),
            (b.decision.state, b.decision.cost.to_bits())
        );
        with += a
            .decision
            .evaluations
            .iter()
            .map(|&e| e as u64)
            .sum::<u64>();
        without += b
            .decision
            .evaluations
            .iter()
            .map(|&e| e as u64)
            .sum::<u64>();
    }
    assert!(with < without, "with the bound {with}, without {without}");
}
