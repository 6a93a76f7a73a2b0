//! Criterion benchmarks of one decision per strategy.
//!
//! The measurements are recorded from a closed-loop run of the paper's drive (IM-2
//! controller, speed PI, start from rest to 1000 rpm, a 5 N m load step), so the searches
//! see the currents, angles and references a drive really produces: transients at the
//! current limit as well as steady state. Criterion's estimate is the batch mean per
//! decision. `pmsm-fcs bench` reports the latency distribution; this is the cargo view.
//!
//! Run: `cargo bench -p pmsm-fcs-core --bench decide` (add `-- im-2` or `-- sphere` to
//! filter).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use pmsm_fcs_core::{
    Controller, ControllerConfig, Cost, ImCost, Measurement, MotorParams, SpeedPi, Strategy,
    MAX_HORIZON,
};
use std::time::Duration;

const TS: f64 = 30e-6;
const SPEED_DIVIDER: usize = 10;
const SUBSTEPS: usize = 8;

/// Derivative of `(id, iq, w_e, theta_e)` of the dq plant (paper eq. 1-3) with the
/// voltage `(ua, ub)` held in alpha-beta.
fn rhs(m: &MotorParams, x: [f64; 4], u: (f64, f64), t_load: f64) -> [f64; 4] {
    let [id, iq, we, th] = x;
    let (s, c) = th.sin_cos();
    let ud = u.0 * c + u.1 * s;
    let uq = -u.0 * s + u.1 * c;
    let p = m.p as f64;
    let torque = 1.5 * p * (m.psi_f * iq + (m.ld - m.lq) * id * iq);
    [
        (ud - m.rs * id + we * m.lq * iq) / m.ld,
        (uq - m.rs * iq - we * (m.ld * id + m.psi_f)) / m.lq,
        p * (torque - t_load - m.b * we / p) / m.j,
        we,
    ]
}

/// One classical RK4 step of length `h`.
fn rk4(m: &MotorParams, x: [f64; 4], u: (f64, f64), t_load: f64, h: f64) -> [f64; 4] {
    let f = |x: [f64; 4]| rhs(m, x, u, t_load);
    let add = |x: [f64; 4], d: [f64; 4], s: f64| [0, 1, 2, 3].map(|i| x[i] + s * d[i]);
    let k1 = f(x);
    let k2 = f(add(x, k1, h / 2.0));
    let k3 = f(add(x, k2, h / 2.0));
    let k4 = f(add(x, k3, h));
    [0, 1, 2, 3].map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// Measurements of `n` periods of a closed-loop run (RK4 plant, `SUBSTEPS` per period).
fn record_states(n: usize) -> Vec<Measurement> {
    let m = MotorParams::paper();
    let ctrl = Controller::new(m, ControllerConfig::paper_im()).expect("valid controller");
    let mut pi = SpeedPi::from_bandwidth(&m, TS * SPEED_DIVIDER as f64, 60.0).expect("valid PI");
    let w_ref = 1000.0 * core::f64::consts::PI / 30.0;
    let u_ab = pmsm_fcs_core::switching::voltages_ab(m.vdc);
    let (mut x, mut applied, mut iq_ref) = ([0.0f64; 4], 0u8, 0.0);
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let w_m = x[2] / m.p as f64;
        if k % SPEED_DIVIDER == 0 {
            iq_ref = pi.output(w_ref, w_m);
            pi.update(w_ref, w_m, iq_ref);
        }
        let meas = Measurement {
            i_d: x[0],
            i_q: x[1],
            theta_e: x[3].rem_euclid(2.0 * core::f64::consts::PI),
            w_e: x[2],
            i_d_ref: 0.0,
            i_q_ref: iq_ref,
            applied,
        };
        out.push(meas);
        let next = ctrl.decide(&meas).expect("valid state").state;
        let t_load = if 2 * k > n { 5.0 } else { 0.0 };
        let u = (u_ab[applied as usize].x, u_ab[applied as usize].y);
        for _ in 0..SUBSTEPS {
            x = rk4(&m, x, u, t_load, TS / SUBSTEPS as f64);
        }
        applied = next;
    }
    out
}

fn bench_decide(c: &mut Criterion) {
    let states = record_states(8000);
    let specs = [
        (Strategy::Single, 1),
        (Strategy::Im, 2),
        (Strategy::Im, 3),
        (Strategy::Full, 2),
        (Strategy::Full, 3),
        (Strategy::Full, 4),
    ];
    let mut group = c.benchmark_group("decide");
    group
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for (strategy, horizon) in specs {
        let cfg = ControllerConfig {
            ts: TS,
            strategy,
            horizon,
            lambda_sw: 0.0,
            im_cost: ImCost::Terminal,
            cost: Cost::L1,
            angle_offset: 0.0,
            ..ControllerConfig::paper_im()
        };
        let ctrl = Controller::new(MotorParams::paper(), cfg).expect("valid controller");
        let name = match strategy {
            Strategy::Single => "single".to_string(),
            _ => format!("{}-{horizon}", strategy.name()),
        };
        let mut k = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                let m = &states[k];
                k = if k + 1 == states.len() { 0 } else { k + 1 };
                ctrl.decide(black_box(m)).expect("valid state")
            })
        });
    }
    // Sphere decoding as a drive runs it: each decision warm-started from the previous
    // decision's sequence (the recorded periods are consecutive), squared error, the default
    // node budget. The mean hides the budget-capped decisions that set the tail latency
    // (`pmsm-fcs bench` reports those).
    for horizon in [5, 8, 10] {
        let cfg = ControllerConfig {
            ts: TS,
            strategy: Strategy::Sphere,
            horizon,
            lambda_sw: 0.0,
            cost: Cost::L2,
            angle_offset: 0.0,
            ..ControllerConfig::paper_im()
        };
        let ctrl = Controller::new(MotorParams::paper(), cfg).expect("valid controller");
        let (mut k, mut previous, mut len) = (0, [0u8; MAX_HORIZON], 0);
        group.bench_function(format!("sphere-{horizon}-l2"), |b| {
            b.iter(|| {
                let m = &states[k];
                k = if k + 1 == states.len() { 0 } else { k + 1 };
                let o = ctrl
                    .decide_with(black_box(m), &previous[..len])
                    .expect("valid state");
                previous = o.sequence;
                len = o.sequence_len as usize;
                o.decision
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_decide);
criterion_main!(benches);
