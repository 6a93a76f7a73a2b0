//! The edges plant (spec, "The edges plant"): pieces between leg edges integrated exactly
//! at held speed, to RK4's accuracy at free speed, one piece for an FCS state (the
//! period step itself), and dead time as an edge shift by the current's sign.

use pmsm_fcs_core::MotorParams;
use pmsm_fcs_sim::{voltages_ab, Gates, Legs, Plant, PlantState};

const TS: f64 = 100e-6;

/// The independent closed form of one piece: the complex-vector solution of a surface
/// motor (`Ld = Lq = L`) at held `w`, in the stator frame, `L di/dt = u - R i - j w psi
/// e^{j theta}`: `i(t) = e^{-t R/L} i0 + (1 - e^{-t R/L}) u / R - psi j w / (R + j w L)
/// e^{j theta0} (e^{j w t} - e^{-t R/L})`, complex numbers as (re, im).
fn piece(m: &MotorParams, w: f64, i0: [f64; 2], th0: f64, u: [f64; 2], t: f64) -> [f64; 2] {
    let decay = (-t * m.rs / m.ld).exp();
    // -psi j w / (R + j w L) = -psi w (w L + j R) / (R^2 + w^2 L^2)
    let den = m.rs * m.rs + w * w * m.ld * m.ld;
    let k = [-m.psi_f * w * w * m.ld / den, -m.psi_f * w * m.rs / den];
    let (s0, c0) = th0.sin_cos();
    let (s1, c1) = (th0 + w * t).sin_cos();
    // k (e^{j(th0 + w t)} - e^{j th0} decay)
    let z = [c1 - decay * c0, s1 - decay * s0];
    let kz = [k[0] * z[0] - k[1] * z[1], k[0] * z[1] + k[1] * z[0]];
    let g = (1.0 - decay) / m.rs;
    [
        decay * i0[0] + g * u[0] + kz[0],
        decay * i0[1] + g * u[1] + kz[1],
    ]
}

fn ab(x: &PlantState) -> [f64; 2] {
    let (s, c) = x.theta_e.sin_cos();
    [x.i_d * c - x.i_q * s, x.i_d * s + x.i_q * c]
}

/// The leg levels of `state` as a pole voltage index.
fn state_of(levels: [bool; 3]) -> usize {
    let table = pmsm_fcs_core::switching::STATES;
    table
        .iter()
        .position(|s| *s == levels.map(u8::from))
        .unwrap()
}

#[test]
fn seven_pieces_of_centre_aligned_pwm_match_the_closed_form() {
    let m = MotorParams::paper();
    let w_m = 104.7;
    let w_e = m.p as f64 * w_m;
    let plant = Plant::held_speed(m, TS, w_m).unwrap();
    let gates = Gates::pulses([[30e-6, 70e-6], [12e-6, 88e-6], [45e-6, 55e-6]], TS);
    let mut x = PlantState {
        i_d: 0.3,
        i_q: 4.0,
        w_m,
        theta_e: 0.9,
    };
    let (mut i, mut th) = (ab(&x), x.theta_e);
    let mut legs = Legs::default();
    let p = plant.step_gates(&mut x, &mut legs, &gates, 0.0, &mut []);
    // The pieces by hand: b rises at 12, a at 30, c at 45, c falls at 55, a at 70, b at 88.
    let v = voltages_ab(m.vdc);
    let levels = [
        (12e-6, [false, false, false]),
        (18e-6, [false, true, false]),
        (15e-6, [true, true, false]),
        (10e-6, [true, true, true]),
        (15e-6, [true, true, false]),
        (18e-6, [false, true, false]),
        (12e-6, [false, false, false]),
    ];
    let mut mean = [0.0; 2];
    for (tau, lv) in levels {
        let u = v[state_of(lv)];
        i = piece(&m, w_e, i, th, u, tau);
        th += w_e * tau;
        mean = [mean[0] + u[0] * tau / TS, mean[1] + u[1] * tau / TS];
    }
    let got = ab(&x);
    assert!(
        (got[0] - i[0]).abs() < 1e-9 && (got[1] - i[1]).abs() < 1e-9,
        "{got:?} against {i:?}"
    );
    assert_eq!(p.edges, 6);
    assert!((p.u_ab[0] - mean[0]).abs() < 1e-9 && (p.u_ab[1] - mean[1]).abs() < 1e-9);
    assert_eq!(legs, Legs::default(), "low at the end, nothing pending");
    // The current moved: the test is not about a state at rest.
    assert!((got[0] - 0.3).abs() + (got[1] - 4.0).abs() > 0.01);
}

#[test]
fn a_state_held_over_the_period_is_the_period_step_bit_for_bit() {
    let m = MotorParams::paper();
    for plant in [
        Plant::held_speed(m, TS, 80.0).unwrap(),
        Plant::free(m, TS, 4).unwrap(),
    ] {
        let x0 = PlantState {
            i_d: -0.2,
            i_q: 3.0,
            w_m: 80.0,
            theta_e: 2.0,
        };
        let (mut a, mut b) = (x0, x0);
        let mut legs = Legs::default();
        let p = plant.step_gates(&mut a, &mut legs, &Gates::state(3), 0.5, &mut []);
        plant.step(&mut b, 3, 0.5);
        assert_eq!(a, b);
        assert_eq!(p.u_ab, voltages_ab(m.vdc)[3]);
        assert_eq!(p.edges, 1, "V0 -> V3 = (0, 1, 0): leg b rises");
    }
}

#[test]
fn free_speed_pieces_agree_with_held_speed_when_inertia_is_huge() {
    // RK4 over the pieces, each in steps no longer than ts / substeps, against the exact
    // pieces: RK4's error, far below 1e-9 A per period at 16 substeps.
    let m = MotorParams {
        j: 1e12,
        ..MotorParams::paper()
    };
    let held = Plant::held_speed(m, TS, 100.0).unwrap();
    let free = Plant::free(m, TS, 16).unwrap();
    let x0 = PlantState {
        i_d: 0.5,
        i_q: 2.0,
        w_m: 100.0,
        theta_e: 0.1,
    };
    let (mut a, mut b) = (x0, x0);
    let (mut la, mut lb) = (Legs::default(), Legs::default());
    for k in 0..50 {
        let d = 0.5 + 0.3 * (k as f64 * 0.4).sin();
        let g = Gates::pulses(
            [
                [(1.0 - d) * TS / 2.0, (1.0 + d) * TS / 2.0],
                [0.4 * TS, 0.6 * TS],
                [0.1 * TS, 0.9 * TS],
            ],
            TS,
        );
        held.step_gates(&mut a, &mut la, &g, 0.0, &mut []);
        free.step_gates(&mut b, &mut lb, &g, 0.0, &mut []);
    }
    assert!(
        (a.i_d - b.i_d).abs() < 1e-8 && (a.i_q - b.i_q).abs() < 1e-8,
        "{a:?} {b:?}"
    );
    assert!((a.theta_e - b.theta_e).abs() < 1e-9);
}

#[test]
fn dead_time_shifts_the_edges_against_the_current_by_t_d() {
    // i_a > 0, i_b < 0, i_c < 0 throughout (a large d-current at theta = 0 and a short
    // period): leg a rises late (the lower diode holds it at 0 for t_d), falls on time;
    // legs b and c rise on time and fall late.
    let m = MotorParams::paper();
    let t_d = 3e-6;
    let ideal = Plant::held_speed(m, TS, 0.0).unwrap();
    let plant = ideal.with_dead_time(t_d).unwrap();
    let x0 = PlantState {
        i_d: 5.0,
        ..Default::default()
    };
    let pulses = [[20e-6, 60e-6], [30e-6, 70e-6], [40e-6, 50e-6]];
    let (mut a, mut b) = (x0, x0);
    let mut legs = Legs::default();
    let p = plant.step_gates(&mut a, &mut legs, &Gates::pulses(pulses, TS), 0.0, &mut []);
    // The same period without dead time, its edges moved by hand.
    let shifted = [
        [20e-6 + t_d, 60e-6],
        [30e-6, 70e-6 + t_d],
        [40e-6, 50e-6 + t_d],
    ];
    ideal.step_gates(
        &mut b,
        &mut Legs::default(),
        &Gates::pulses(shifted, TS),
        0.0,
        &mut [],
    );
    assert!((a.i_d - b.i_d).abs() < 1e-12 && (a.i_q - b.i_q).abs() < 1e-12);
    assert_eq!(p.edges, 6);
    // The average voltage: leg a lost t_d high, b and c gained t_d each.
    let err = [-t_d / TS, t_d / TS, t_d / TS].map(|e| e * m.vdc);
    let want = [
        (2.0 / 3.0) * (err[0] - 0.5 * (err[1] + err[2])),
        (err[1] - err[2]) / 3f64.sqrt(),
    ];
    // The ideal period's average from its own pieces.
    let mut c = x0;
    let q = ideal.step_gates(
        &mut c,
        &mut Legs::default(),
        &Gates::pulses(pulses, TS),
        0.0,
        &mut [],
    );
    assert!((p.u_ab[0] - q.u_ab[0] - want[0]).abs() < 1e-9);
    assert!((p.u_ab[1] - q.u_ab[1] - want[1]).abs() < 1e-9);
}

#[test]
fn a_fcs_switch_against_the_current_waits_t_d_and_a_late_edge_carries_over() {
    let m = MotorParams::paper();
    let t_d = 2e-6;
    let plant = Plant::held_speed(m, TS, 0.0)
        .unwrap()
        .with_dead_time(t_d)
        .unwrap();
    let x0 = PlantState {
        i_d: 5.0,
        ..Default::default()
    };
    // V0 -> V1 with i_a > 0: leg a rises t_d late: V0 for t_d, then V1.
    let mut a = x0;
    let mut legs = Legs::default();
    let phases = [5.0, -2.5, -2.5];
    assert_eq!(plant.single_state(&legs, &Gates::state(1), &phases), None);
    let p = plant.step_gates(&mut a, &mut legs, &Gates::state(1), 0.0, &mut []);
    let v = voltages_ab(m.vdc);
    assert!((p.u_ab[0] - v[1][0] * (1.0 - t_d / TS)).abs() < 1e-9 && p.u_ab[1].abs() < 1e-9);
    assert_eq!(p.edges, 1);
    // V1 -> V0 with i_a > 0: falls at once, a single piece (the period step itself).
    assert_eq!(
        plant.single_state(&legs, &Gates::state(0), &phases),
        Some(0)
    );
    // A pulse of leg b ending 1 us before the period's end with i_b < 0: its falling edge
    // completes t_d - 1 us into the next period.
    let mut b = x0;
    let mut legs = Legs::default();
    let g = Gates::pulses(
        [
            [0.5 * TS, 0.5 * TS],
            [10e-6, TS - 1e-6],
            [0.5 * TS, 0.5 * TS],
        ],
        TS,
    );
    let p = plant.step_gates(&mut b, &mut legs, &g, 0.0, &mut []);
    assert_eq!(p.edges, 1, "the rise; the fall is still to come");
    assert!((legs.lag[1] - (t_d - 1e-6)).abs() < 1e-15 && legs.lag[0] == 0.0);
    let p = plant.step_gates(&mut b, &mut legs, &Gates::state(0), 0.0, &mut []);
    assert_eq!(p.edges, 1);
    assert_eq!(legs, Legs::default());
    // A gap shorter than t_d against the current vanishes: leg b falls 1 us before the
    // end, late by t_d, and its gate is high again from the next period's start.
    let mut b = x0;
    let mut legs = Legs::default();
    let low = [0.5 * TS, 0.5 * TS];
    let g = Gates::pulses([low, [10e-6, TS - 1e-6], low], TS);
    assert_eq!(
        plant.step_gates(&mut b, &mut legs, &g, 0.0, &mut []).edges,
        1
    );
    let high = Gates::pulses([low, [0.0, TS], low], TS);
    assert_eq!(high.start, [false, true, false]);
    let p = plant.step_gates(&mut b, &mut legs, &high, 0.0, &mut []);
    assert_eq!(p.edges, 0, "the pole never left the upper rail");
    assert_eq!(legs.lag, [0.0; 3]);
    assert!((p.u_ab[0] - v[3][0]).abs() < 1e-9 && (p.u_ab[1] - v[3][1]).abs() < 1e-9);
}
