//! Every vector-instruction level the CPU has gives the baseline's decisions bit for bit
//! (`pmsm_fcs_core::simd`): state, cost bits, evaluation counts, the limit flag.
//!
//! One test in its own binary: the level is process-wide, and no other test here changes
//! it while this one compares.

use pmsm_fcs_core::simd::{self, Level};
use pmsm_fcs_core::{
    Controller, ControllerConfig, Cost, ImCost, Measurement, MotorParams, Strategy,
};

mod common;
use common::Rng;

/// Measurements that reach every path of the searches: inside and beyond the current
/// limit, references at and past the limit, costs that overflow, input terms that are not
/// finite (huge speeds), every applied state.
fn measurements(rng: &mut Rng, i_max: f64, n: usize) -> Vec<Measurement> {
    (0..n)
        .map(|k| {
            let reach = [0.5, 1.0, 1.2][k % 3] * i_max;
            let reference = match k % 7 {
                0 => 1e154,
                1 => i_max,
                _ => rng.range(-1.2, 1.2) * i_max,
            };
            Measurement {
                i_d: rng.range(-reach, reach),
                i_q: rng.range(-reach, reach),
                theta_e: rng.range(-10.0, 10.0),
                w_e: if k % 97 == 0 {
                    1e300
                } else {
                    rng.range(-3000.0, 3000.0)
                },
                i_d_ref: rng.range(-0.3, 0.3) * i_max,
                i_q_ref: reference,
                applied: (k % 8) as u8,
            }
        })
        .collect()
}

/// The fields of a decision, with the cost as bits.
type Bits = (u8, u64, [u32; 10], bool, bool);

fn decide_all(ctrl: &Controller, states: &[Measurement]) -> Vec<Bits> {
    states
        .iter()
        .map(|m| {
            let d = ctrl.decide(m).expect("valid measurement");
            (d.state, d.cost.to_bits(), d.evaluations, d.limited, d.fault)
        })
        .collect()
}

#[test]
fn every_available_level_decides_as_the_baseline() {
    let available = simd::available();
    #[cfg(all(target_arch = "x86_64", feature = "std"))]
    {
        // The detection is the CPU's own report.
        let expected = if std::is_x86_feature_detected!("avx512f") {
            Level::Avx512
        } else if std::is_x86_feature_detected!("avx2") {
            Level::Avx2
        } else {
            Level::Baseline
        };
        assert_eq!(available, expected);
    }
    let motor = MotorParams::paper();
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let states = measurements(&mut rng, motor.i_max, 2_000);
    let mut compared = 0;
    // The searches compiled per level (Controller::simd_widest above the baseline).
    let searches = [
        (Strategy::Single, 1, ImCost::Terminal),
        (Strategy::Full, 1, ImCost::Terminal),
        (Strategy::Full, 2, ImCost::Terminal),
        (Strategy::Full, 3, ImCost::Terminal),
        (Strategy::Full, 4, ImCost::Terminal),
        (Strategy::Im, 2, ImCost::Terminal),
        (Strategy::Im, 2, ImCost::Accumulated),
        (Strategy::Im, 3, ImCost::Terminal),
        (Strategy::Im, 4, ImCost::Accumulated),
    ];
    for (strategy, horizon, im_cost) in searches {
        for cost in [Cost::L1, Cost::L2] {
            for lambda_sw in [0.0, 0.05] {
                for ts in [30e-6, 100e-6] {
                    let config = ControllerConfig {
                        strategy,
                        horizon,
                        cost,
                        lambda_sw,
                        ts,
                        im_cost,
                        ..ControllerConfig::paper_im()
                    };
                    let ctrl = Controller::new(motor, config).expect("valid controller");
                    assert!(ctrl.simd_widest() > Level::Baseline);
                    simd::set_cap(Level::Baseline);
                    assert_eq!(simd::active(), Level::Baseline);
                    // Fewer states at horizon 4 (4,680 evaluations each; unoptimised
                    // test builds).
                    let states = &states[..if horizon == 4 { 300 } else { states.len() }];
                    let baseline = decide_all(&ctrl, states);
                    for level in Level::up_to(available) {
                        simd::set_cap(level);
                        assert_eq!(simd::active(), level, "the cap selects the level");
                        let got = decide_all(&ctrl, states);
                        for (k, (a, b)) in baseline.iter().zip(&got).enumerate() {
                            assert_eq!(
                                a,
                                b,
                                "{} at {strategy:?}-{horizon} {cost:?} lambda_sw {lambda_sw} \
                                     ts {ts}, state {k}: {:?}",
                                level.name(),
                                states[k]
                            );
                        }
                        compared += got.len();
                    }
                }
            }
        }
    }
    assert!(compared >= 8 * 2 * 2 * 2 * states.len());
    // A cap above what the CPU has leaves what it has.
    simd::set_cap(Level::Avx512);
    assert_eq!(simd::active(), available);
}

#[test]
fn level_names_round_trip() {
    for level in Level::ALL {
        assert_eq!(Level::from_name(level.name()), Some(level));
    }
    assert_eq!(Level::from_name("sse9"), None);
}
