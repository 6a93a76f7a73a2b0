//! What the core's integration tests share: a deterministic stream of random numbers.
#![allow(dead_code)] // each test binary uses its own part

/// A deterministic stream of numbers in [0, 1) (xorshift64).
pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A switching state 0..=7.
    pub fn state(&mut self) -> u8 {
        (self.uniform() * 8.0) as u8
    }

    /// A random motor (salient or not) around the paper's ranges.
    pub fn motor(&mut self) -> MotorParams {
        MotorParams {
            rs: self.range(0.05, 5.0),
            ld: self.range(1e-3, 30e-3),
            lq: self.range(1e-3, 30e-3),
            psi_f: self.range(0.02, 0.5),
            vdc: self.range(24.0, 700.0),
            i_max: self.range(1.0, 20.0),
            ..MotorParams::paper()
        }
    }

    /// A random measurement for a motor with limit `i_max`: near the operating point
    /// (references that can be held) when `near`, anywhere (the limit) otherwise.
    pub fn measurement(&mut self, i_max: f64, near: bool) -> Measurement {
        Measurement {
            i_d: self.range(-1.0, 1.0) * if near { 0.3 * i_max } else { 16.0 },
            i_q: self.range(-1.0, 1.0) * if near { 0.8 * i_max } else { 16.0 },
            theta_e: self.range(-50.0, 50.0),
            w_e: self.range(-2200.0, 2200.0),
            i_d_ref: self.range(-1.0, 1.0) * if near { 0.2 * i_max } else { 12.0 },
            i_q_ref: self.range(-1.0, 1.0) * if near { 0.8 * i_max } else { 12.0 },
            applied: self.state(),
        }
    }
}

use nalgebra::Vector2;
use pmsm_fcs_core::cost::{free_limit, may_overflow, CostTerms};
use pmsm_fcs_core::math::sin_cos;
use pmsm_fcs_core::model::{PredictionModel, SpeedTerms, StepInputs};
use pmsm_fcs_core::search::{Counts, Tree};
use pmsm_fcs_core::switching::{N_STATES, TRANSITIONS};
use pmsm_fcs_core::{Controller, Measurement, MotorParams};

/// What a decision's prediction tree borrows, built as the controller builds it (the sphere
/// tests search it with decoders of their own).
pub struct TreeParts<const H: usize> {
    pub model: PredictionModel,
    pub speed: SpeedTerms,
    pub inputs: [StepInputs; H],
    pub cost: CostTerms,
    pub switching: [[f64; N_STATES]; N_STATES],
    pub lambda_zero: bool,
    /// `i(k+1)`, the current after the delay compensation.
    pub i1: Vector2<f64>,
}

impl<const H: usize> TreeParts<H> {
    pub fn new(c: &Controller, m: &Measurement) -> Self {
        let (motor, cfg) = (c.motor(), c.config());
        let model = PredictionModel::new(motor, cfg.ts);
        let speed = model.at_speed(m.w_e);
        let (sin_t, cos_t) = sin_cos(m.theta_e);
        let applied = m.applied as usize;
        let i1 = model.compensate_delay(&speed, Vector2::new(m.i_d, m.i_q), applied, cos_t, sin_t);
        let (inputs, finite) = model.horizon_inputs::<H>(m.w_e, cos_t, sin_t, cfg.angle_offset);
        let reference = Vector2::new(m.i_d_ref, m.i_q_ref);
        Self {
            model,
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
            switching: TRANSITIONS.map(|row| row.map(|n| cfg.lambda_sw * n as f64)),
            lambda_zero: cfg.lambda_sw == 0.0,
            i1,
        }
    }

    pub fn tree(&self) -> Tree<'_, H> {
        Tree {
            model: &self.model,
            speed: self.speed,
            inputs: self.inputs,
            cost: self.cost,
            switching: (!self.lambda_zero).then_some(&self.switching),
        }
    }
}

/// A node of the prediction tree: the current after its step, its state, the partial sum of
/// the stage costs up to it.
pub type Node = (Vector2<f64>, usize, f64);

/// Full enumeration of `tree` from `i1` with `applied` in force: calls `check(node, level,
/// least)` at every feasible node above the leaves (levels 1 to `H - 1`) with the least
/// rounded sum of its completions (`+inf` when every completion breaks the limit), so that a
/// test can hold a node's bound to what is below it.
pub fn each_node_with_its_least_completion<const H: usize>(
    tree: &Tree<'_, H>,
    i1: Vector2<f64>,
    applied: usize,
    check: &mut impl FnMut(Node, usize, f64),
) {
    let mut counts = Counts::default();
    let level1 = tree.expand(i1, applied, 1, &mut counts);
    for j in 0..N_STATES {
        if level1.g[j] != f64::INFINITY {
            let node = (Vector2::new(level1.i_d[j], level1.i_q[j]), j, level1.g[j]);
            least_completion(tree, node, 1, check);
        }
    }
}

fn least_completion<const H: usize>(
    tree: &Tree<'_, H>,
    node: Node,
    level: usize,
    check: &mut impl FnMut(Node, usize, f64),
) -> f64 {
    let (i, state, acc) = node;
    if level == H {
        return acc;
    }
    let mut counts = Counts::default();
    let c = tree.expand(i, state, level + 1, &mut counts);
    let mut least = f64::INFINITY;
    for j in 0..N_STATES {
        let sum = tree.cost.add(acc, c.g[j]);
        if sum != f64::INFINITY {
            let child = (Vector2::new(c.i_d[j], c.i_q[j]), j, sum);
            least = least.min(least_completion(tree, child, level + 1, check));
        }
    }
    check(node, level, least);
    least
}
