//! The closed loop: a speed step is reached and held, batches equal lone runs bit for bit
//! (lock-step lanes and threads change nothing), and bad inputs are refused.

use pmsm_fcs_core::{
    Controller, ControllerConfig, Cost, Eso, ModulatedConfig, ModulatedController,
    ModulatedStrategy, MotorParams, SpeedPi, Strategy,
};
use pmsm_fcs_sim::{
    simulate, simulate_batch, Adc, BatchRun, Control, DAxis, Drive, Encoder, Inputs, Plant,
    PlantState, Sensors, SimError, SpeedLoop, Trace,
};

const TS: f64 = 30e-6;
const DIV: usize = 10;

/// Owned output arrays for one drive.
#[derive(Clone, Debug, PartialEq)]
struct Log {
    f: [Vec<f64>; 15],
    state: Vec<u8>,
    edges: Vec<u8>,
    evaluations: Vec<u32>,
    limited: Vec<bool>,
    fault: Vec<bool>,
}

impl Log {
    fn new(k: usize) -> Self {
        Self {
            // A sentinel that no run writes, comparable with ==.
            f: std::array::from_fn(|_| vec![-7.25; k]),
            state: vec![99; k],
            edges: vec![99; k],
            evaluations: vec![0; k],
            limited: vec![true; k],
            fault: vec![true; k],
        }
    }

    fn trace(&mut self) -> Trace<'_> {
        let [i_d, i_q, w_m, theta_e, i_a, i_b, i_c, t_e, i_d_ref, i_q_ref, u_alpha, u_beta, d_a, d_b, d_c] =
            &mut self.f;
        Trace {
            i_d,
            i_q,
            w_m,
            theta_e,
            i_a,
            i_b,
            i_c,
            t_e,
            i_d_ref,
            i_q_ref,
            state: &mut self.state,
            u_alpha,
            u_beta,
            d_a,
            d_b,
            d_c,
            edges: &mut self.edges,
            evaluations: &mut self.evaluations,
            limited: &mut self.limited,
            fault: &mut self.fault,
        }
    }

    fn bits(&self) -> Vec<Vec<u64>> {
        self.f
            .iter()
            .map(|v| v.iter().map(|x| x.to_bits()).collect())
            .collect()
    }
}

fn controller(strategy: Strategy, horizon: usize) -> Controller {
    let config = ControllerConfig {
        strategy,
        horizon,
        ..ControllerConfig::paper_im()
    };
    Controller::new(MotorParams::paper(), config).unwrap()
}

fn pi() -> SpeedLoop {
    let m = MotorParams::paper();
    SpeedLoop::Pi(
        SpeedPi::from_bandwidth(&m, DIV as f64 * TS, std::f64::consts::TAU * 20.0).unwrap(),
    )
}

fn eso() -> SpeedLoop {
    let m = MotorParams::paper();
    SpeedLoop::Eso(Eso::paper(&m, DIV as f64 * TS, std::f64::consts::TAU * 20.0).unwrap())
}

fn free_drive(motor: MotorParams, speed_loop: SpeedLoop) -> Drive {
    Drive {
        plant: Plant::free(motor, TS, 4).unwrap(),
        speed_loop,
        d_axis: DAxis::default(),
        x0: PlantState::default(),
    }
}

/// Drive `i` of a batch with dead time (even `i`) and a d-axis reference other than 0
/// (MTPA for `i % 3 == 1`, -0.5 A for `i % 3 == 2`).
fn with_options(mut drive: Drive, i: usize) -> Drive {
    if i.is_multiple_of(2) {
        drive.plant = drive.plant.with_dead_time(2e-6).unwrap();
    }
    drive.d_axis = match i % 3 {
        1 => DAxis::Mtpa,
        2 => DAxis::Constant(-0.5),
        _ => DAxis::default(),
    };
    drive
}

#[test]
fn pi_loop_reaches_and_holds_1000_rpm_inside_the_current_limit() {
    let k = 10_000; // 0.3 s
    let w = 1000.0 * std::f64::consts::TAU / 60.0;
    let (w_ref, t_load, iq) = (vec![w; k], vec![2.0; k], vec![0.0; k]);
    let inputs = Inputs {
        w_ref: &w_ref,
        t_load: &t_load,
        i_q_ref: &iq,
        sensors: None,
    };
    let mut log = Log::new(k);
    let ctrl = controller(Strategy::Im, 2);
    let drive = free_drive(MotorParams::paper(), pi());
    let end = simulate(&ctrl, DIV, drive, &inputs, &mut log.trace()).unwrap();
    let [i_d, i_q, w_m, ..] = &log.f;
    // Last 0.1 s: within 1 % of the reference.
    let tail = &w_m[k - k / 3..];
    let worst = tail.iter().map(|x| (x - w).abs()).fold(0.0, f64::max);
    assert!(worst < 0.01 * w, "speed error {worst} rad/s");
    // The sampled currents stay within i_max plus one period's ripple (~1 A here).
    let peak = i_d.iter().chain(i_q).map(|x| x.abs()).fold(0.0, f64::max);
    assert!(peak < 11.0, "peak current {peak} A");
    assert!(
        log.evaluations.iter().all(|&e| e == 24),
        "IM-2 evaluates 8 + 16"
    );
    assert!(!log.fault.iter().any(|&f| f));
    assert_eq!(log.state[0], 0, "u(0) = V0");
    // The finish state is the plant one period after the last logged sample.
    assert_ne!(end.state.w_m, w_m[k - 1]);
    assert!((end.state.w_m - w_m[k - 1]).abs() < 0.1);
}

#[test]
fn the_state_logged_is_the_decision_of_the_period_before() {
    // With lambda_sw = 0 and a constant reference, deciding again from the logged true
    // state, reference and u(k) reproduces u(k+1): the one-period delay.
    let k = 400;
    let (w_ref, t_load, iq) = (vec![100.0; k], vec![0.0; k], vec![0.0; k]);
    let inputs = Inputs {
        w_ref: &w_ref,
        t_load: &t_load,
        i_q_ref: &iq,
        sensors: None,
    };
    let ctrl = controller(Strategy::Single, 1);
    let mut log = Log::new(k);
    simulate(
        &ctrl,
        DIV,
        free_drive(MotorParams::paper(), pi()),
        &inputs,
        &mut log.trace(),
    )
    .unwrap();
    for j in 0..k - 1 {
        let d = ctrl
            .decide(&pmsm_fcs_core::Measurement {
                i_d: log.f[0][j],
                i_q: log.f[1][j],
                theta_e: log.f[3][j],
                w_e: 4.0 * log.f[2][j],
                i_d_ref: log.f[8][j],
                i_q_ref: log.f[9][j],
                applied: log.state[j],
            })
            .unwrap();
        assert_eq!(d.state, log.state[j + 1], "period {j}");
    }
}

#[test]
fn batch_lanes_and_threads_equal_lone_runs_bit_for_bit() {
    // Six drives (one lock-step group of four and two lone ones), different plants,
    // speed loops, references and noise; threads 1, 2 and 3.
    let k = 1500;
    let base = MotorParams::paper();
    let motors: Vec<MotorParams> = (0..6)
        .map(|i| MotorParams {
            rs: base.rs * (1.0 + 0.1 * i as f64),
            lq: base.lq * (1.0 + 0.05 * i as f64),
            j: base.j * (1.0 + 0.5 * i as f64),
            ..base
        })
        .collect();
    let loops = [pi(), eso(), pi(), SpeedLoop::Profile, eso(), pi()];
    let w_refs: Vec<Vec<f64>> = (0..6).map(|i| vec![50.0 + 20.0 * i as f64; k]).collect();
    let t_load: Vec<f64> = (0..k).map(|j| if j > k / 2 { 1.5 } else { 0.0 }).collect();
    let iq = vec![3.0; k];
    let noise: Vec<f64> = (0..5 * k)
        .map(|j| 1e-3 * ((j * 7919 % 101) as f64 - 50.0))
        .collect();
    let inputs: Vec<Inputs> = (0..6)
        .map(|i| Inputs {
            w_ref: &w_refs[i],
            t_load: &t_load,
            i_q_ref: &iq,
            sensors: (i % 3 == 1).then_some(Sensors {
                noise: &noise,
                current_offset: [0.01, 0.0, -0.02],
                // Lane 4 measures through a rig model (its encoder state travels with it).
                adc: (i == 4).then(|| Adc::new(12, 20.0).unwrap()),
                encoder: (i == 4).then(|| (Encoder::new(10_000, 4, 300e-6).unwrap(), 4.0)),
            }),
        })
        .collect();
    // Some with dead time (the previous state travels with each lane), some with other
    // d-axis references.
    let drives: Vec<Drive> = (0..6)
        .map(|i| with_options(free_drive(motors[i], loops[i]), i))
        .collect();
    let ctrl = controller(Strategy::Im, 2);
    let lone: Vec<Log> = (0..6)
        .map(|i| {
            let mut log = Log::new(k);
            simulate(&ctrl, DIV, drives[i], &inputs[i], &mut log.trace()).unwrap();
            log
        })
        .collect();
    for threads in [1, 2, 3] {
        let mut logs: Vec<Log> = (0..6).map(|_| Log::new(k)).collect();
        let traces = logs.iter_mut().map(|l| l.trace()).collect();
        let ends = simulate_batch(&ctrl, DIV, &drives, &inputs, traces, threads).unwrap();
        assert_eq!(ends.len(), 6);
        for (i, (a, b)) in lone.iter().zip(&logs).enumerate() {
            assert_eq!(a.bits(), b.bits(), "drive {i}, {threads} threads");
            assert_eq!(a.state, b.state);
            assert_eq!((&a.evaluations, &a.limited), (&b.evaluations, &b.limited));
        }
    }
    // The drives differ from each other (the comparison is not of six copies).
    assert_ne!(lone[0].state, lone[2].state);
}

#[test]
fn held_speed_keeps_the_speed_and_ignores_the_load() {
    let k = 300;
    let w = 80.0;
    let (w_ref, t_load, iq) = (vec![0.0; k], vec![5.0; k], vec![4.0; k]);
    let inputs = Inputs {
        w_ref: &w_ref,
        t_load: &t_load,
        i_q_ref: &iq,
        sensors: None,
    };
    let drive = Drive {
        plant: Plant::held_speed(MotorParams::paper(), TS, w).unwrap(),
        speed_loop: SpeedLoop::Profile,
        d_axis: DAxis::default(),
        x0: PlantState {
            w_m: 1234.0, // replaced by the imposed speed
            ..Default::default()
        },
    };
    let mut log = Log::new(k);
    simulate(
        &controller(Strategy::Full, 2),
        DIV,
        drive,
        &inputs,
        &mut log.trace(),
    )
    .unwrap();
    assert!(log.f[2].iter().all(|&x| x == w));
    assert!(log.f[9].iter().all(|&x| x == 4.0), "iq* from the profile");
    let tail_iq = &log.f[1][k / 2..];
    assert!(
        tail_iq.iter().all(|x| (x - 4.0).abs() < 1.0),
        "i_q tracks 4 A"
    );
}

#[test]
fn bad_inputs_are_refused_before_anything_runs() {
    let k = 50;
    let ok = vec![0.0; k];
    let short = vec![0.0; k - 1];
    let mut bad = vec![0.0; k];
    bad[7] = f64::NAN;
    let ctrl = controller(Strategy::Single, 1);
    let drive = free_drive(MotorParams::paper(), pi());
    let run = |w_ref: &[f64], t_load: &[f64], div: usize, log: &mut Log| {
        let inputs = Inputs {
            w_ref,
            t_load,
            i_q_ref: &ok,
            sensors: None,
        };
        simulate(&ctrl, div, drive, &inputs, &mut log.trace())
    };
    let mut log = Log::new(k);
    let e = run(&short, &ok, DIV, &mut log).unwrap_err();
    assert_eq!(
        e,
        SimError::Length {
            name: "w_ref",
            len: k - 1,
            expected: k
        }
    );
    let e = run(&ok, &bad, DIV, &mut log).unwrap_err();
    assert!(matches!(
        e,
        SimError::NonFinite {
            name: "t_load",
            index: 7,
            ..
        }
    ));
    assert!(e.to_string().contains("t_load[7] = NaN"));
    let e = run(&ok, &ok, 0, &mut log).unwrap_err();
    assert!(e.to_string().contains("speed_divider"));
    assert_eq!(log, Log::new(k), "nothing was written");
    let mut empty = Log::new(0);
    assert_eq!(run(&[], &[], DIV, &mut empty).unwrap_err(), SimError::Empty);

    // In a batch, the lowest-numbered bad drive is reported, and nothing runs.
    let inputs = [(&ok, &ok), (&ok, &bad), (&short, &ok)].map(|(w, t)| Inputs {
        w_ref: w,
        t_load: t,
        i_q_ref: &ok,
        sensors: None,
    });
    let mut logs: Vec<Log> = (0..3).map(|_| Log::new(k)).collect();
    let traces = logs.iter_mut().map(|l| l.trace()).collect();
    let e = simulate_batch(&ctrl, DIV, &[drive; 3], &inputs, traces, 2).unwrap_err();
    assert_eq!(e.0, 1);
    assert!(logs.iter().all(|l| *l == Log::new(k)));
}

#[test]
fn chunked_batch_runs_equal_one_go_bit_for_bit() {
    // Chunks of 37 periods (not a multiple of the speed divider) on 2 threads, five drives
    // of two lengths: exactly the arrays of a run in one go.
    chunked_equals_one_go(Control::Fcs(&controller(Strategy::Im, 2)));
    // A modulated controller: each drive's own integrators carry over the chunks.
    let m = MotorParams::paper();
    let foc = ModulatedController::new(m, ModulatedConfig::new(TS, ModulatedStrategy::Foc));
    let edges = chunked_equals_one_go(Control::Modulated(&foc.unwrap()));
    // Centre-aligned PWM: six leg edges a period (fewer only where a leg clamps).
    assert!(edges > 5.5 * 900.0, "{edges}");
}

/// The check of `chunked_batch_runs_equal_one_go_bit_for_bit` for `ctrl`; the leg edges of
/// drive 0 over its 900 periods.
fn chunked_equals_one_go(ctrl: Control<'_>) -> f64 {
    let w = vec![80.0; 900];
    let load: Vec<f64> = (0..900).map(|j| if j > 400 { 2.0 } else { 0.0 }).collect();
    let iq = vec![2.0; 900];
    let lens = [900, 900, 900, 900, 611];
    let inputs: Vec<Inputs> = lens
        .iter()
        .map(|&n| Inputs {
            w_ref: &w[..n],
            t_load: &load[..n],
            i_q_ref: &iq[..n],
            sensors: None,
        })
        .collect();
    let drives: Vec<Drive> = [pi(), eso(), SpeedLoop::Profile, pi(), eso()]
        .into_iter()
        .enumerate()
        .map(|(i, l)| with_options(free_drive(MotorParams::paper(), l), i))
        .collect();
    let mut whole: Vec<Log> = lens.iter().map(|&n| Log::new(n)).collect();
    let ends = simulate_batch(
        ctrl,
        DIV,
        &drives,
        &inputs,
        whole.iter_mut().map(|l| l.trace()).collect(),
        1,
    )
    .unwrap();
    let mut chunked: Vec<Log> = lens.iter().map(|&n| Log::new(n)).collect();
    let traces = chunked.iter_mut().map(|l| l.trace()).collect();
    let mut run = BatchRun::new(ctrl, DIV, &drives, &inputs, traces).unwrap();
    let mut calls = 0;
    while run.advance(37, 2).unwrap() > 0 {
        calls += 1;
        assert_eq!(run.next_period(), (37 * calls).min(900));
    }
    assert_eq!(calls, 900usize.div_ceil(37));
    let chunk_ends = run.finish();
    for (b, (a, c)) in whole.iter().zip(&chunked).enumerate() {
        assert_eq!(a.bits(), c.bits(), "drive {b}");
        assert_eq!((&a.state, &a.evaluations), (&c.state, &c.evaluations));
        assert_eq!(a.edges, c.edges);
        assert_eq!(ends[b].state, chunk_ends[b].state);
        assert_eq!(ends[b].applied, chunk_ends[b].applied);
    }
    whole[0].edges.iter().map(|&e| f64::from(e)).sum::<f64>()
}

#[test]
fn a_diverging_drive_stops_at_the_period_its_state_turns_non_finite() {
    // 1e300 N m of load: w_m overflows in the first period. Drive 1 of a batch is named,
    // and the periods before the divergence are logged.
    let k = 200;
    let ok = vec![0.0; k];
    let w = vec![100.0; k];
    let mut load = vec![0.0; k];
    for x in &mut load[50..] {
        *x = 1e300;
    }
    let ctrl = controller(Strategy::Single, 1);
    let drive = free_drive(MotorParams::paper(), pi());
    let inputs = [&ok, &load].map(|t| Inputs {
        w_ref: &w,
        t_load: t,
        i_q_ref: &ok,
        sensors: None,
    });
    let mut log = Log::new(k);
    let e = simulate(&ctrl, DIV, drive, &inputs[1], &mut log.trace()).unwrap_err();
    let SimError::Diverged {
        period,
        quantity,
        t_load,
        from,
        ..
    } = e
    else {
        panic!("{e:?}")
    };
    assert_eq!((period, t_load), (50, 1e300));
    assert!(["i_d", "i_q", "w_m", "theta_e"].contains(&quantity));
    assert!(from.w_m.is_finite() && from.w_m > 0.0);
    let msg = e.to_string();
    assert!(
        msg.starts_with("t_load[50] = 1e300, w_ref[50] = 100.0"),
        "{msg}"
    );
    assert!(
        msg.contains("in period 50 they drive the plant state to"),
        "{msg}"
    );
    assert!(log.f[2][..50].iter().all(|w| w.is_finite() && *w != -7.25));
    let mut logs: Vec<Log> = (0..2).map(|_| Log::new(k)).collect();
    let traces = logs.iter_mut().map(|l| l.trace()).collect();
    let (b, e) = simulate_batch(&ctrl, DIV, &[drive; 2], &inputs, traces, 2).unwrap_err();
    assert_eq!(b, 1);
    assert!(matches!(e, SimError::Diverged { period: 50, .. }));
}

fn l2_controller(strategy: Strategy, horizon: usize) -> Controller {
    let config = ControllerConfig {
        strategy,
        horizon,
        cost: Cost::L2,
        lambda_sw: 0.1,
        ..ControllerConfig::paper_im()
    };
    Controller::new(MotorParams::paper(), config).unwrap()
}

#[test]
fn warm_started_sphere_loop_equals_bnb_at_the_l2_cost() {
    // Sphere decoding is exact (spec §5): warm-started from the previous optimal sequence
    // in the loop, it applies bnb's sequence period by period (same l2 cost, horizon 4),
    // so the runs are equal bit for bit.
    let k = 1500;
    let w = 1000.0 * std::f64::consts::TAU / 60.0;
    let load: Vec<f64> = (0..k).map(|j| if j > 700 { 3.0 } else { 0.0 }).collect();
    let (w_ref, iq) = (vec![w; k], vec![0.0; k]);
    let inputs = Inputs {
        w_ref: &w_ref,
        t_load: &load,
        i_q_ref: &iq,
        sensors: None,
    };
    let run = |ctrl: &Controller| {
        let mut log = Log::new(k);
        let end = simulate(
            ctrl,
            DIV,
            free_drive(MotorParams::paper(), pi()),
            &inputs,
            &mut log.trace(),
        )
        .unwrap();
        (log, end)
    };
    let sphere = l2_controller(Strategy::Sphere, 4);
    let ((s, s_end), (b, _)) = (run(&sphere), run(&l2_controller(Strategy::Bnb, 4)));
    assert_eq!(s.state, b.state);
    assert_eq!(s.bits(), b.bits());
    assert_eq!(s_end.budget_hits, 0);
    let switched = s.state.windows(2).filter(|p| p[0] != p[1]).count();
    assert!(switched > k / 10, "the run switches ({switched} changes)");
    // Replayed from the logged states with the sequence of each decision fed to the
    // next, the controller gives the logged decisions and nodes visited: the loop warm-
    // starts (a cold start visits other counts; fewer or more, see the bench).
    let mut previous: Vec<u8> = Vec::new();
    let (mut warm, mut cold) = (0u64, 0u64);
    for j in 0..k {
        let m = pmsm_fcs_core::Measurement {
            i_d: s.f[0][j],
            i_q: s.f[1][j],
            theta_e: s.f[3][j],
            w_e: 4.0 * s.f[2][j],
            i_d_ref: s.f[8][j],
            i_q_ref: s.f[9][j],
            applied: s.state[j],
        };
        let o = sphere.decide_with(&m, &previous).unwrap();
        if j + 1 < k {
            assert_eq!(o.decision.state, s.state[j + 1], "period {j}");
        }
        assert_eq!(
            o.decision.total_evaluations(),
            s.evaluations[j],
            "period {j}"
        );
        assert!(!o.budget_hit);
        previous = o.sequence().to_vec();
        warm += u64::from(s.evaluations[j]);
        cold += u64::from(sphere.decide(&m).unwrap().total_evaluations());
    }
    assert_ne!(warm, cold, "a warm start changes the nodes visited");
}

#[test]
fn chunked_sphere_runs_carry_the_warm_start_bit_for_bit() {
    // The previous sequence is part of the drive's state between chunks: chunks of 37
    // periods give the nodes visited of a run in one go, not those of a cold restart.
    let ctrl = l2_controller(Strategy::Sphere, 5);
    let n = 600;
    let (w, iq) = (vec![80.0; n], vec![0.0; n]);
    let load: Vec<f64> = (0..n).map(|j| if j > 300 { 2.0 } else { 0.0 }).collect();
    let inputs = vec![
        Inputs {
            w_ref: &w,
            t_load: &load,
            i_q_ref: &iq,
            sensors: None,
        };
        3
    ];
    let drives = vec![free_drive(MotorParams::paper(), pi()); 3];
    let mut whole: Vec<Log> = (0..3).map(|_| Log::new(n)).collect();
    let ends = simulate_batch(
        &ctrl,
        DIV,
        &drives,
        &inputs,
        whole.iter_mut().map(|l| l.trace()).collect(),
        1,
    )
    .unwrap();
    let mut chunked: Vec<Log> = (0..3).map(|_| Log::new(n)).collect();
    let traces = chunked.iter_mut().map(|l| l.trace()).collect();
    let mut run = BatchRun::new(&ctrl, DIV, &drives, &inputs, traces).unwrap();
    while run.advance(37, 2).unwrap() > 0 {}
    let chunk_ends = run.finish();
    for (b, (a, c)) in whole.iter().zip(&chunked).enumerate() {
        assert_eq!(a.bits(), c.bits(), "drive {b}");
        assert_eq!((&a.state, &a.evaluations), (&c.state, &c.evaluations));
        assert_eq!(ends[b].budget_hits, chunk_ends[b].budget_hits);
    }
}
