//! Modulated controllers and modulators against independent formulas (spec "Modulated
//! current controllers", "Modulators").

use pmsm_fcs_core::modulator::{edges, voltage_ab};
use pmsm_fcs_core::{
    Error, Measurement, ModulatedConfig, ModulatedController, ModulatedStrategy, Modulator,
    MotorParams, VoltageLimit,
};
use std::f64::consts::PI;

type C = (f64, f64);
fn cmul(a: C, b: C) -> C {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}
fn cdiv(a: C, b: C) -> C {
    let n = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / n, (a.1 * b.0 - a.0 * b.1) / n)
}
fn cexp(re: f64, im: f64) -> C {
    (re.exp() * im.cos(), re.exp() * im.sin())
}

/// One period of the surface PMSM under a constant alpha-beta voltage at held speed,
/// solved in the stationary frame (independently of the controller's dq model):
/// `i_s(t) = e^{-st} i_s0 + (1 - e^{-st}) u_s / R - j w psi / L e^{j th0}
/// (e^{jwt} - e^{-st}) / (s + jw)`, `s = R / L`. Returns the dq current at the end.
fn plant_period(m: &MotorParams, i_dq: C, theta: f64, w: f64, u_ab: C, ts: f64) -> C {
    let s = m.rs / m.ld;
    let i_s0 = cmul(i_dq, cexp(0.0, theta));
    let d = (-s * ts).exp();
    let emf = cmul((0.0, -w * m.psi_f / m.ld), cexp(0.0, theta));
    let shape = cdiv((cexp(0.0, w * ts).0 - d, cexp(0.0, w * ts).1), (s, w));
    let e = cmul(emf, shape);
    let g = (1.0 - d) / m.rs;
    let i_s = (d * i_s0.0 + g * u_ab.0 + e.0, d * i_s0.1 + g * u_ab.1 + e.1);
    cmul(i_s, cexp(0.0, -(theta + w * ts)))
}

struct Loop {
    motor: MotorParams,
    ctrl: ModulatedController,
    i: C,
    theta: f64,
    w: f64,
    /// The voltage applied during the coming period (decided one period before).
    u_ab: C,
    ts: f64,
}

impl Loop {
    fn new(strategy: ModulatedStrategy, ts: f64, w: f64, f_c: f64) -> Self {
        let motor = MotorParams::paper();
        let config = ModulatedConfig {
            current_bandwidth: f_c,
            ..ModulatedConfig::new(ts, strategy)
        };
        Self {
            motor,
            ctrl: ModulatedController::new(motor, config).unwrap(),
            i: (0.0, 0.0),
            theta: 0.3,
            w,
            u_ab: (0.0, 0.0),
            ts,
        }
    }

    /// Measure at t_k, decide u(k+1), apply u(k) over [k, k+1); returns i(k) and the step.
    fn period(&mut self, i_ref: C) -> (C, pmsm_fcs_core::ModulatedStep) {
        let meas = Measurement {
            i_d: self.i.0,
            i_q: self.i.1,
            theta_e: self.theta,
            w_e: self.w,
            i_d_ref: i_ref.0,
            i_q_ref: i_ref.1,
            applied: 0,
        };
        let out = self.ctrl.step(&meas).unwrap();
        let i_k = self.i;
        self.i = plant_period(&self.motor, self.i, self.theta, self.w, self.u_ab, self.ts);
        self.theta += self.w * self.ts;
        self.u_ab = (out.u_ab[0], out.u_ab[1]);
        (i_k, out)
    }
}

/// Pulse number 5 on the paper's motor at 1000 rpm: f_1 = 66.7 Hz, ts = 3 ms.
const W_1000: f64 = 1000.0 * 2.0 * PI / 60.0 * 4.0;
const TS_P5: f64 = 2.0 * PI / W_1000 / 5.0;

#[test]
fn foc_step_is_the_analytic_first_order_response_at_pulse_number_5() {
    for ratio in [0.05, 0.15, 0.3] {
        let f_c = ratio / TS_P5;
        let mut lp = Loop::new(ModulatedStrategy::Foc, TS_P5, W_1000, f_c);
        for _ in 0..400 {
            lp.period((0.0, 2.0));
        }
        assert!(
            (lp.i.0).abs() < 1e-9 && (lp.i.1 - 2.0).abs() < 1e-9,
            "{:?}",
            lp.i
        );
        let p = (-2.0 * PI * f_c * TS_P5).exp();
        // The step at k0 first acts on i(k0 + 2): i(k0 + 1 + n) = 4 - 2 p^n.
        let (_, first) = lp.period((0.0, 4.0));
        assert!(!first.limited);
        for n in 0..40 {
            let expected = 4.0 - 2.0 * p.powi(n);
            let (i, out) = lp.period((0.0, 4.0));
            assert!(!out.limited);
            assert!(
                (i.1 - expected).abs() < 1e-9,
                "n {n}: {} vs {expected}",
                i.1
            );
            assert!(i.0.abs() < 1e-9, "decoupling: i_d = {} at n {n}", i.0);
        }
    }
}

#[test]
fn deadbeat_reaches_the_reference_one_period_after_the_delay() {
    let mut lp = Loop::new(ModulatedStrategy::Deadbeat, TS_P5, W_1000, 1.0);
    for _ in 0..5 {
        lp.period((0.0, 2.0));
    }
    lp.period((1.0, 3.0));
    let (i, _) = lp.period((1.0, 3.0));
    assert!(
        (i.1 - 2.0).abs() < 1e-9,
        "still the old one at k0 + 1: {i:?}"
    );
    let (i, _) = lp.period((1.0, 3.0));
    assert!(
        (i.0 - 1.0).abs() < 1e-9 && (i.1 - 3.0).abs() < 1e-9,
        "{i:?}"
    );
}

#[test]
fn modulation_limit_holds_the_reference_without_feedback() {
    let mut lp = Loop::new(ModulatedStrategy::ModulationLimit, 30e-6, W_1000, 1.0);
    lp.i = (0.0, 4.76);
    lp.period((0.0, 4.76)); // the first period applies u(0) = 0
    lp.i = (0.0, 4.76);
    for _ in 0..100 {
        let (i, out) = lp.period((0.0, 4.76));
        assert!(i.0.abs() < 1e-9 && (i.1 - 4.76).abs() < 1e-9, "{i:?}");
        assert!(!out.limited);
    }
}

#[test]
fn the_integrators_hold_while_the_voltage_is_limited() {
    let mut lp = Loop::new(ModulatedStrategy::Foc, TS_P5, W_1000, 20.0);
    let mut held = None;
    for _ in 0..50 {
        let (_, out) = lp.period((0.0, 1000.0));
        if out.limited {
            let now = lp.ctrl.integral();
            if let Some(before) = held {
                assert_eq!(before, now);
            }
            held = Some(now);
            // On the hexagon: the largest and smallest duty are 1 and 0.
            let hi = out.duty.iter().cloned().fold(0.0, f64::max);
            let lo = out.duty.iter().cloned().fold(1.0, f64::min);
            assert!(
                (hi - 1.0).abs() < 1e-12 && lo.abs() < 1e-12,
                "{:?}",
                out.duty
            );
        }
    }
    assert!(held.is_some());
}

/// Textbook SVM (e.g. Holmes and Lipo, ch. 6): in sector n the active vectors V_n and
/// V_{n+1} for `T1 = sqrt3 ts |u| / vdc sin(n 60deg - th)`,
/// `T2 = sqrt3 ts |u| / vdc sin(th - (n-1) 60deg)`, the zero vectors shared equally, so
/// `d_x = (T1 leg_x(V_n) + T2 leg_x(V_{n+1}) + T0 / 2) / ts`.
fn textbook_svm(u: C, vdc: f64) -> [f64; 3] {
    const LEGS: [[f64; 3]; 6] = [
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 1.0, 1.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
    ];
    let th = u.1.atan2(u.0).rem_euclid(2.0 * PI);
    let n = ((th / (PI / 3.0)) as usize).min(5);
    let mag = (u.0 * u.0 + u.1 * u.1).sqrt();
    let t1 = 3f64.sqrt() * mag / vdc * ((n + 1) as f64 * PI / 3.0 - th).sin();
    let t2 = 3f64.sqrt() * mag / vdc * (th - n as f64 * PI / 3.0).sin();
    let t0 = 1.0 - t1 - t2;
    let (a, b) = (LEGS[n], LEGS[(n + 1) % 6]);
    [0, 1, 2].map(|x| t1 * a[x] + t2 * b[x] + 0.5 * t0)
}

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn svpwm_duties_are_the_textbook_formula() {
    let vdc = 311.0;
    let mut seed = 7;
    for _ in 0..20_000 {
        let th = 2.0 * PI * lcg(&mut seed);
        // Up to the hexagon's corner radius 2 vdc / 3, scaled into it.
        let r = 2.0 / 3.0 * vdc * lcg(&mut seed);
        let mut u = [r * th.cos(), r * th.sin()];
        let s = Modulator::Svpwm.limit_scale(u, vdc, false);
        u = u.map(|x| s * x);
        let d = Modulator::Svpwm.duty(u, vdc);
        let t = textbook_svm((u[0], u[1]), vdc);
        for x in 0..3 {
            assert!((d[x] - t[x]).abs() < 1e-12, "u {u:?}: {d:?} vs {t:?}");
        }
        let back = voltage_ab(d, vdc);
        assert!((back[0] - u[0]).abs() < 1e-9 && (back[1] - u[1]).abs() < 1e-9);
    }
}

#[test]
fn spwm_and_dpwm1_apply_the_reference_in_their_ranges() {
    let vdc = 311.0;
    let mut seed = 11;
    for _ in 0..5_000 {
        let th = 2.0 * PI * lcg(&mut seed);
        let r = 0.5 * vdc * lcg(&mut seed);
        let u = [r * th.cos(), r * th.sin()];
        let d = Modulator::Spwm.duty(u, vdc);
        assert!((d[0] - (0.5 + u[0] / vdc)).abs() < 1e-15);
        for m in [Modulator::Spwm, Modulator::Dpwm1] {
            let d = m.duty(u, vdc);
            let back = voltage_ab(d, vdc);
            assert!((back[0] - u[0]).abs() < 1e-9 && (back[1] - u[1]).abs() < 1e-9);
        }
        let d = Modulator::Dpwm1.duty(u, vdc);
        assert!(
            d.iter().any(|&x| x == 0.0 || x == 1.0),
            "DPWM1 clamps a leg: {d:?}"
        );
        // The circle option of SVPWM: radius vdc / sqrt 3.
        let big = [2.0 * vdc * th.cos(), 2.0 * vdc * th.sin()];
        let s = Modulator::Svpwm.limit_scale(big, vdc, true);
        assert!((s * 2.0 * vdc - vdc / 3f64.sqrt()).abs() < 1e-9);
    }
}

#[test]
fn edges_are_centre_aligned() {
    let e = edges([0.0, 0.25, 1.0], 1e-4);
    assert_eq!(e[0], [0.5e-4, 0.5e-4]);
    assert!((e[1][0] - 0.375e-4).abs() < 1e-18 && (e[1][1] - 0.625e-4).abs() < 1e-18);
    assert_eq!(e[2], [0.0, 1e-4]);
}

#[test]
fn bad_input_is_an_error_naming_it() {
    let motor = MotorParams::paper();
    let mut c = ModulatedController::new(motor, ModulatedConfig::new(1e-4, ModulatedStrategy::Foc))
        .unwrap();
    let m = Measurement {
        i_d: 0.0,
        i_q: f64::NAN,
        theta_e: 0.0,
        w_e: 0.0,
        i_d_ref: 0.0,
        i_q_ref: 0.0,
        applied: 0,
    };
    match c.step(&m) {
        Err(Error::Parameter { name: "i_q", .. }) => {}
        other => panic!("{other:?}"),
    }
    for (config, name) in [
        (
            ModulatedConfig {
                current_bandwidth: -1.0,
                ..ModulatedConfig::new(1e-4, ModulatedStrategy::Foc)
            },
            "current_bandwidth",
        ),
        (
            ModulatedConfig {
                gains: Some((1.0, f64::INFINITY)),
                voltage_limit: VoltageLimit::Circle,
                ..ModulatedConfig::new(1e-4, ModulatedStrategy::Foc)
            },
            "ki",
        ),
        (ModulatedConfig::new(0.0, ModulatedStrategy::Deadbeat), "ts"),
    ] {
        match ModulatedController::new(motor, config) {
            Err(Error::Parameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{other:?}"),
        }
    }
}

fn any_f64() -> impl proptest::strategy::Strategy<Value = f64> {
    use proptest::prelude::*;
    prop_oneof![
        proptest::num::f64::ANY,
        Just(f64::MAX),
        Just(f64::MIN),
        Just(5e-324),
        (-2000.0f64..2000.0),
    ]
}

fn positive() -> impl proptest::strategy::Strategy<Value = f64> {
    use proptest::prelude::*;
    prop_oneof![
        (-300.0f64..300.0).prop_map(|e| 10f64.powf(e)),
        1e-3f64..10.0
    ]
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(512)
    ))]
    /// Arbitrary measurements, motors and options never panic: a step is an error (a
    /// non-finite input, named) or duties in [0, 1] and a finite voltage.
    #[test]
    fn steps_are_total(
        xs in proptest::collection::vec(proptest::array::uniform6(any_f64()), 1..6),
        (rs, l, psi_f, vdc, ts, f_c) in (positive(), positive(), positive(), positive(),
                                          positive(), positive()),
        which in 0usize..3,
        modulator in 0usize..3,
        circle in proptest::bool::ANY,
    ) {
        let motor = MotorParams { rs, ld: l, lq: l, psi_f, vdc, ..MotorParams::paper() };
        let config = ModulatedConfig {
            modulator: Modulator::ALL[modulator],
            voltage_limit: if circle { VoltageLimit::Circle } else { VoltageLimit::Hexagon },
            current_bandwidth: f_c,
            ..ModulatedConfig::new(ts, ModulatedStrategy::ALL[which])
        };
        let Ok(mut c) = ModulatedController::new(motor, config) else { return Ok(()) };
        for x in xs {
            let m = Measurement {
                i_d: x[0], i_q: x[1], theta_e: x[2], w_e: x[3], i_d_ref: x[4], i_q_ref: x[5],
                applied: 0,
            };
            match c.step(&m) {
                Ok(s) => {
                    proptest::prop_assert!(s.duty.iter().all(|d| (0.0..=1.0).contains(d)));
                    proptest::prop_assert!(s.u_dq.iter().chain(s.u_ab.iter()).all(|u| u.is_finite()));
                }
                Err(_) => proptest::prop_assert!(x.iter().any(|v| !v.is_finite())),
            }
        }
    }
}
