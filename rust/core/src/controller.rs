//! The controller: one decision per sample instant (spec §3-5).

use crate::cost::{free_limit, may_overflow, CostTerms};
use crate::math::sin_cos;
use crate::model::PredictionModel;
use crate::params::{ControllerConfig, Error, MotorParams, Strategy, MAX_HORIZON};
use crate::search::{
    decide_bnb, decide_full, decide_full_with, decide_im, decide_im_inline, decide_single,
    decide_sphere_with, Decision, Outcome, SphereOptions, Tree,
};
use crate::simd::{self, Kernel};
use crate::switching::{nearest_zero_vector, N_STATES, TRANSITIONS};
use nalgebra::Vector2;

/// What the controller gets at sample instant k.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Measured `id(k)`, `iq(k)` [A].
    pub i_d: f64,
    pub i_q: f64,
    /// Electrical angle `theta_e(k)` [rad].
    pub theta_e: f64,
    /// Electrical speed `w_e(k)` [rad/s], held over the horizon.
    pub w_e: f64,
    /// References `id*`, `iq*` [A].
    pub i_d_ref: f64,
    pub i_q_ref: f64,
    /// `u(k)`: the state chosen at k-1, applied during [k, k+1).
    pub applied: u8,
}

impl Measurement {
    fn is_finite(&self) -> bool {
        self.i_d.is_finite()
            && self.i_q.is_finite()
            && self.theta_e.is_finite()
            && self.w_e.is_finite()
            && self.i_d_ref.is_finite()
            && self.i_q_ref.is_finite()
    }
}

/// An FCS-MPC current controller. It holds no state between decisions (the previous
/// state arrives in the measurement), so one controller may serve many drives and threads.
#[derive(Clone, Copy, Debug)]
pub struct Controller {
    motor: MotorParams,
    config: ControllerConfig,
    model: PredictionModel,
    /// `lambda_sw * transitions(a, b)`, the switching term of the stage cost (spec §4).
    switching: [[f64; N_STATES]; N_STATES],
    /// The node-level limit test's thresholds ([`crate::cost::free_limit`]).
    free_limit: Vector2<f64>,
}

impl Controller {
    /// Validates the parameters and precomputes the model's constants.
    pub fn new(motor: MotorParams, config: ControllerConfig) -> Result<Self, Error> {
        motor.validate()?;
        config.validate()?;
        let switching = TRANSITIONS.map(|row| row.map(|n| config.lambda_sw * n as f64));
        let model = PredictionModel::new(&motor, config.ts);
        Ok(Self {
            motor,
            config,
            model,
            switching,
            free_limit: free_limit(motor.i_max, model.input_bound()),
        })
    }

    pub fn motor(&self) -> &MotorParams {
        &self.motor
    }

    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// One decision. Fails only for an `applied` outside 0..=7; a non-finite
    /// measurement gives a `fault` decision (the nearest zero vector, nothing evaluated).
    /// Sphere decoding runs without a warm start here ([`Controller::decide_with`]).
    pub fn decide(&self, m: &Measurement) -> Result<Decision, Error> {
        let applied = Self::check(m)?;
        if !m.is_finite() {
            return Ok(self.fault(applied));
        }
        Ok(match (self.config.strategy, self.config.horizon) {
            (Strategy::Sphere, _) => self.sphere(m, applied, &[]).decision,
            (Strategy::Single, _) | (_, 1) => self.search::<1>(m, applied),
            (_, 2) => self.search::<2>(m, applied),
            (_, 3) => self.search::<3>(m, applied),
            (_, 4) => self.search::<4>(m, applied),
            // Only branch and bound goes past 4 (ControllerConfig::validate).
            (_, 5) => self.search::<5>(m, applied),
            _ => self.search::<6>(m, applied),
        })
    }

    /// One decision with what sequence searches report besides: the sequence found and
    /// the budget flag. `previous` is the sequence of the previous decision
    /// ([`Outcome::sequence`]) for sphere decoding's warm start (fewer than two states:
    /// none; the other strategies ignore it); an entry outside 0..=7 is an error.
    pub fn decide_with(&self, m: &Measurement, previous: &[u8]) -> Result<Outcome, Error> {
        let applied = Self::check(m)?;
        if let Some(&bad) = previous.iter().find(|&&u| u as usize >= N_STATES) {
            return Err(Error::StateIndex {
                name: "previous",
                value: bad as i64,
            });
        }
        if !m.is_finite() {
            return Ok(Outcome::of(self.fault(applied)));
        }
        if self.config.strategy == Strategy::Sphere {
            return Ok(self.sphere(m, applied, previous));
        }
        self.decide(m).map(Outcome::of)
    }

    /// The vector level this controller's decisions use now: the widest that
    /// [`simd::active`] allows for its search, `Baseline` for searches compiled once.
    pub fn simd_level(&self) -> simd::Level {
        simd::active().min(self.simd_widest())
    }

    /// The widest vector level this controller's search is compiled for (`Baseline` for
    /// searches compiled once; the CPU may have less: [`simd::available`]).
    pub fn simd_widest(&self) -> simd::Level {
        self.vector_widest().unwrap_or(simd::Level::Baseline)
    }

    /// The widest vector level this configuration's search is compiled for (`None`: the
    /// search is compiled once, at the baseline). Single step, full enumeration and IM
    /// gain from wider vectors (`crate::simd`); the recursive searches (bnb, sphere)
    /// cannot be compiled per level this way. AVX-512 only for full-3, whose leaf pass
    /// holds eight nodes per register; for the other trees it measured slower than AVX2 on
    /// this project's machine (`pmsm-fcs bench --simd-compare`, batch means: single 55
    /// against 39 ns, full-2 93 against 85, full-4 2,613 against 2,075, IM-3 183 against
    /// 151, IM-4 341 against 267; full-3 208 against 385).
    fn vector_widest(&self) -> Option<simd::Level> {
        match (self.config.strategy, self.config.horizon) {
            (Strategy::Full, 3) => Some(simd::Level::Avx512),
            (Strategy::Single, _) | (Strategy::Full, 1..=4) | (Strategy::Im, 2..=4) => {
                Some(simd::Level::Avx2)
            }
            _ => None,
        }
    }

    fn check(m: &Measurement) -> Result<usize, Error> {
        if m.applied as usize >= N_STATES {
            return Err(Error::StateIndex {
                name: "applied",
                value: m.applied as i64,
            });
        }
        Ok(m.applied as usize)
    }

    /// The decision for a measurement that is not finite.
    fn fault(&self, applied: usize) -> Decision {
        Decision {
            state: nearest_zero_vector(applied) as u8,
            cost: f64::INFINITY,
            evaluations: [0; MAX_HORIZON],
            horizon: self.config.horizon as u8,
            limited: false,
            fault: true,
            lower_bound: f64::INFINITY,
            gap: 0.0,
        }
    }

    /// Sphere decoding at the configured horizon (1 to 10).
    fn sphere(&self, m: &Measurement, applied: usize, previous: &[u8]) -> Outcome {
        match self.config.horizon {
            1 => self.sphere_at::<1>(m, applied, previous),
            2 => self.sphere_at::<2>(m, applied, previous),
            3 => self.sphere_at::<3>(m, applied, previous),
            4 => self.sphere_at::<4>(m, applied, previous),
            5 => self.sphere_at::<5>(m, applied, previous),
            6 => self.sphere_at::<6>(m, applied, previous),
            7 => self.sphere_at::<7>(m, applied, previous),
            8 => self.sphere_at::<8>(m, applied, previous),
            9 => self.sphere_at::<9>(m, applied, previous),
            _ => self.sphere_at::<10>(m, applied, previous),
        }
    }

    fn sphere_at<const H: usize>(
        &self,
        m: &Measurement,
        applied: usize,
        previous: &[u8],
    ) -> Outcome {
        let (tree, i1) = self.tree::<H>(m, applied);
        let options = SphereOptions {
            budget: self.config.node_budget,
            beam_width: self.config.beam_width,
            relaxed_bound: self.config.relaxed_bound,
        };
        decide_sphere_with(
            &tree,
            i1,
            applied,
            previous,
            options,
            self.config.lambda_sw == 0.0,
        )
    }

    /// The tree of a valid, finite measurement at horizon `H`, and `i(k+1)`.
    #[inline(always)]
    fn tree<const H: usize>(&self, m: &Measurement, applied: usize) -> (Tree<'_, H>, Vector2<f64>) {
        let speed = self.model.at_speed(m.w_e);
        let (sin_t, cos_t) = sin_cos(m.theta_e);
        let i1 =
            self.model
                .compensate_delay(&speed, Vector2::new(m.i_d, m.i_q), applied, cos_t, sin_t);
        let (inputs, finite) =
            self.model
                .horizon_inputs::<H>(m.w_e, cos_t, sin_t, self.config.angle_offset);
        let tree = Tree {
            model: &self.model,
            speed,
            inputs,
            cost: CostTerms {
                reference: Vector2::new(m.i_d_ref, m.i_q_ref),
                i_max: self.motor.i_max,
                lambda_sw: self.config.lambda_sw,
                kind: self.config.cost,
                saturate: may_overflow(
                    Vector2::new(m.i_d_ref, m.i_q_ref),
                    self.motor.i_max,
                    self.config.lambda_sw,
                    self.config.cost,
                    H,
                ),
                free_limit: if finite {
                    self.free_limit
                } else {
                    Vector2::new(f64::NAN, f64::NAN)
                },
            },
            switching: (self.config.lambda_sw != 0.0).then_some(&self.switching),
        };
        (tree, i1)
    }

    /// The decision for a valid, finite measurement at horizon `H` (the configured one;
    /// a const parameter so that each search is compiled for its tree's shape).
    #[inline(always)]
    fn search<const H: usize>(&self, m: &Measurement, applied: usize) -> Decision {
        if let (true, Some(widest)) = (H <= 4, self.vector_widest()) {
            let kernel = Enumeration::<H> {
                ctrl: self,
                m,
                applied,
            };
            return simd::run(kernel, widest);
        }
        let (tree, i1) = self.tree::<H>(m, applied);
        match self.config.strategy {
            // Single, full and IM do not reach here (compiled per level above); kept out
            // of line: inlined, their trees would bloat this function.
            Strategy::Single => decide_single(&tree, i1, applied),
            Strategy::Full => decide_full(&tree, i1, applied),
            Strategy::Im => decide_im(&tree, i1, applied, self.config.im_cost),
            Strategy::Bnb => decide_bnb(&tree, i1, applied),
            Strategy::Sphere => self.sphere_at::<H>(m, applied, &[]).decision,
        }
    }
}

/// One decision of a search compiled per vector level ([`Controller::vector_widest`]),
/// for [`simd::run`].
struct Enumeration<'c, 'm, const H: usize> {
    ctrl: &'c Controller,
    m: &'m Measurement,
    applied: usize,
}

impl<const H: usize> Kernel for Enumeration<'_, '_, H> {
    type Output = Decision;

    /// Everything from the measurement to the decision, inlined (see [`Kernel`]).
    #[inline(always)]
    fn run<const L: usize>(self) -> Decision {
        let (tree, i1) = self.ctrl.tree::<H>(self.m, self.applied);
        // IM inlined: only inlined code is compiled for the level (crate::simd::Kernel);
        // so compiled at AVX2, IM-3 and -4 beat the baseline's out-of-line search.
        if self.ctrl.config.strategy == Strategy::Im {
            decide_im_inline(&tree, i1, self.applied, self.ctrl.config.im_cost)
        } else if self.ctrl.config.strategy == Strategy::Single {
            decide_single(&tree, i1, self.applied)
        } else {
            decide_full_with::<H, L>(&tree, i1, self.applied)
        }
    }
}
