//! N current-control environments on the held-speed plant (spec §7), stepped together:
//! the core of `pmsm_fcs.envs` (the gymnasium `Env` and the native `VectorEnv`, whose
//! semantics the spec's "Reinforcement-learning environments" section states; the PyO3
//! class `pmsm_fcs._core.CurrentEnvs` in `rust/python/src/envs.rs` only converts arrays).
//!
//! Per step of drive b, with `u(k)` the state its inverter holds during `[k, k+1)`:
//! integrate the period with `u(k)` (exact held-speed stepping), then the action becomes
//! `u(k+1)` (one period of computation delay, as the controller's delay compensation
//! assumes); the reward is minus the stage cost (spec §4) of the current at `k+1` with the
//! transitions from `u(k)` to the action; the episode terminates when `|i_d|` or `|i_q|`
//! passes `current_limit` and is truncated after `max_steps` steps. A finished drive is
//! reset by the next step (gymnasium's "next step" autoreset), which ignores its action.
//!
//! With duty actions `u(k)` is three leg duty cycles in `[0, 1]`: the period runs the
//! centre-aligned gates of [`centred`](crate::centred) through the edges plant
//! ([`Plant::step_gates`], the pieces between the leg edges integrated exactly), and the
//! switching term counts the leg edges the plant reports for that period, halved (a PWM
//! pulse has two edges per leg): `lambda_sw * edges / 2`.
//!
//! The random draws (references when not given, the start with `random_start`) come from
//! one SplitMix64 generator per drive, seeded by the caller (the Python side draws the
//! seeds from its seeded generator).

use crate::{centred, Gates, Legs, Plant, PlantState, SimError};
use pmsm_fcs_core as core_;
use std::collections::TryReserveError;

/// SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators",
/// OOPSLA 2014): a 64-bit state, one multiply-xorshift chain per draw, every seed usable.
#[derive(Clone, Copy, Debug, Default)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`: the top 53 bits as a fraction of 2^53.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0);
        lo + (hi - lo) * u
    }
}

/// One drive between two steps.
#[derive(Clone, Copy, Debug, Default)]
struct Drive {
    x: PlantState,
    /// `u(k)`: the state held during the coming period (with duty actions: the legs'
    /// gate levels at its start).
    applied: u8,
    /// `u(k)` as leg duty cycles (a state's legs are duties of 0 and 1).
    duty: [f64; 3],
    /// The legs' gate levels at the end of the last period (duty actions).
    legs: Legs,
    /// `(id*, iq*)` of the episode [A].
    reference: [f64; 2],
    /// The speed reference of the episode (speed task) [mechanical rad/s].
    w_ref: f64,
    steps: u64,
    /// The episode ended at the last step: the next step resets the drive.
    done: bool,
    rng: SplitMix64,
}

/// What the drives are rewarded for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Task {
    /// Track `(id*, iq*)` on a held-speed plant.
    Current,
    /// Track the mechanical speed `w_ref` [rad/s] (`None`: drawn per episode in
    /// `[-w_ref_limit, w_ref_limit]`) against the load torque `t_load` [N m] on a free plant
    /// (its mechanical loop, spec §7), from standstill. The reward's error is
    /// `w_ref - w_m`; the episode also terminates when `|w_m|` passes `2 w_ref_limit`.
    Speed {
        w_ref: Option<f64>,
        w_ref_limit: f64,
        t_load: f64,
    },
}

/// What every drive of a [`CurrentEnvs`] shares besides its plant (the binding checks the
/// values and names the argument of a bad one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvOptions {
    /// `Some(v)`: the reference `(id*, iq*)` [A]; `None`: drawn per episode in
    /// `[-ref_limit, ref_limit]`.
    pub reference: [Option<f64>; 2],
    /// Bound of the drawn references and of the random start's currents [A].
    pub ref_limit: f64,
    /// Draw the angle and the currents of an episode's start.
    pub random_start: bool,
    /// Truncation after this many steps.
    pub max_steps: u64,
    /// The stage cost's error measure: squared (`"l2"`) instead of absolute errors.
    pub l2: bool,
    pub lambda_sw: f64,
    /// An episode terminates when `|i_d|` or `|i_q|` passes it [A].
    pub current_limit: f64,
    /// Duty actions (through the edges plant) instead of switching states.
    pub duty: bool,
    pub task: Task,
}

/// One drive's action: a switching state (0..=7) or three leg duty cycles in `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    State(u8),
    Duty([f64; 3]),
}

/// The drives' observations, one row per drive: `i_dq (N, 2)`, `theta_e (N)`, `w_e (N)`,
/// `ref_dq (N, 2)`, `applied (N)` (int64, the dtype of gymnasium's `Discrete`),
/// `applied_duty (N, 3)`, `w_m (N)` and `w_ref (N)` [mechanical rad/s], row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Observation {
    pub i_dq: Vec<f64>,
    pub theta_e: Vec<f64>,
    pub w_e: Vec<f64>,
    pub ref_dq: Vec<f64>,
    pub applied: Vec<i64>,
    pub applied_duty: Vec<f64>,
    pub w_m: Vec<f64>,
    pub w_ref: Vec<f64>,
}

/// What one step gives each drive.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outcome {
    pub reward: Vec<f64>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
}

/// The leg levels of a state as duty cycles of 0 and 1.
fn state_duty(state: u8) -> [f64; 3] {
    Gates::state(state).start.map(|g| f64::from(u8::from(g)))
}

/// The plant and options every drive shares.
#[derive(Clone, Copy, Debug)]
struct Setup {
    plant: Plant,
    options: EnvOptions,
}

/// N current-control environments on one held-speed plant.
#[derive(Clone, Debug)]
pub struct CurrentEnvs {
    setup: Setup,
    drives: Vec<Drive>,
}

impl CurrentEnvs {
    /// `num_envs` drives at the start of an episode, their generators seeded with 0 until
    /// [`reset`](Self::reset) reseeds them. `plant` is a held-speed plant
    /// ([`Plant::held_speed`]) for [`Task::Current`], whose speed is the drives', and a
    /// free one ([`Plant::free`]) for [`Task::Speed`]. The only failure is a number of
    /// drives whose memory cannot be had.
    pub fn new(
        plant: Plant,
        options: EnvOptions,
        num_envs: usize,
    ) -> Result<Self, TryReserveError> {
        let mut drives = Vec::new();
        drives.try_reserve_exact(num_envs)?;
        drives.resize(num_envs, Drive::default());
        let mut envs = Self {
            setup: Setup { plant, options },
            drives,
        };
        envs.reset(None, None);
        Ok(envs)
    }

    /// The number of drives.
    pub fn len(&self) -> usize {
        self.drives.len()
    }

    pub fn is_empty(&self) -> bool {
        self.drives.is_empty()
    }

    pub fn options(&self) -> &EnvOptions {
        &self.setup.options
    }

    /// New episodes: drive b's generator is reseeded with `seeds[b]` first (when given),
    /// and the drive restarts when `mask` is None or `mask[b]` (a drive past the end of a
    /// shorter slice keeps its seed, or is not reset).
    pub fn reset(&mut self, seeds: Option<&[u64]>, mask: Option<&[bool]>) {
        for (b, d) in self.drives.iter_mut().enumerate() {
            if let Some(&s) = seeds.and_then(|s| s.get(b)) {
                d.rng = SplitMix64(s);
            }
            if mask.is_none_or(|m| m.get(b).copied().unwrap_or(false)) {
                self.setup.start(d);
            }
        }
    }

    /// One period of every drive, `actions[b]` chosen for drive b's next.
    pub fn step(&mut self, actions: &[Action]) -> Result<Outcome, SimError> {
        let n = self.drives.len();
        if actions.len() != n {
            return Err(SimError::Length {
                name: "actions",
                len: actions.len(),
                expected: n,
            });
        }
        let mut out = Outcome {
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
        };
        for (b, (d, &a)) in self.drives.iter_mut().zip(actions).enumerate() {
            (out.reward[b], out.terminated[b], out.truncated[b]) = self.setup.step(d, a);
        }
        Ok(out)
    }

    /// The observation of every drive.
    pub fn observe(&self) -> Observation {
        let n = self.drives.len();
        let plant = &self.setup.plant;
        let p = plant.motor().p as f64;
        let mut o = Observation {
            i_dq: Vec::with_capacity(2 * n),
            theta_e: Vec::with_capacity(n),
            w_e: Vec::with_capacity(n),
            ref_dq: Vec::with_capacity(2 * n),
            applied: Vec::with_capacity(n),
            applied_duty: Vec::with_capacity(3 * n),
            w_m: Vec::with_capacity(n),
            w_ref: Vec::with_capacity(n),
        };
        for d in &self.drives {
            o.w_e.push(p * plant.held_w_m().unwrap_or(d.x.w_m));
            o.w_m.push(d.x.w_m);
            o.w_ref.push(d.w_ref);
            o.applied_duty.extend_from_slice(&d.duty);
            o.i_dq.extend_from_slice(&[d.x.i_d, d.x.i_q]);
            o.ref_dq.extend_from_slice(&d.reference);
            o.theta_e.push(d.x.theta_e);
            o.applied.push(i64::from(d.applied));
        }
        o
    }
}

impl Setup {
    /// A new episode: zero currents, `theta_e = 0`, `u(0) = V0` (as `pmsm_fcs.run` starts),
    /// or the angle in `[0, 2 pi)` and the currents in `[-ref_limit, ref_limit]` drawn.
    fn start(&self, d: &mut Drive) {
        let w_m = self.plant.held_w_m().unwrap_or(0.0);
        let l = self.options.ref_limit;
        match self.options.task {
            Task::Current => {
                for (r, given) in d.reference.iter_mut().zip(self.options.reference) {
                    *r = given.unwrap_or_else(|| d.rng.uniform(-l, l));
                }
                d.w_ref = w_m;
            }
            Task::Speed {
                w_ref, w_ref_limit, ..
            } => {
                d.reference = [0.0; 2];
                d.w_ref = w_ref.unwrap_or_else(|| d.rng.uniform(-w_ref_limit, w_ref_limit));
            }
        }
        d.x = PlantState {
            w_m,
            ..Default::default()
        };
        if self.options.random_start {
            d.x.theta_e = d.rng.uniform(0.0, core::f64::consts::TAU);
            d.x.i_d = d.rng.uniform(-l, l);
            d.x.i_q = d.rng.uniform(-l, l);
        }
        d.applied = 0;
        d.duty = [0.0; 3];
        d.legs = Legs::default();
        d.steps = 0;
        d.done = false;
    }

    /// One period of drive `d` with `action` chosen for the next: `(reward, terminated,
    /// truncated)`; a drive that ended at the last step is reset instead, `(0, false, false)`.
    fn step(&self, d: &mut Drive, action: Action) -> (f64, bool, bool) {
        if d.done {
            self.start(d);
            return (0.0, false, false);
        }
        let o = &self.options;
        let (t_load, w_limit) = match o.task {
            Task::Current => (0.0, f64::INFINITY),
            Task::Speed {
                t_load,
                w_ref_limit,
                ..
            } => (t_load, 2.0 * w_ref_limit),
        };
        let switched = match action {
            Action::State(a) => {
                self.plant.step(&mut d.x, d.applied, t_load);
                let n = core_::switching::transitions(d.applied as usize, a as usize);
                (d.applied, d.duty) = (a, state_duty(a));
                f64::from(n)
            }
            Action::Duty(a) => {
                let ts = self.plant.ts();
                let gates = centred(d.duty, ts);
                let period = self
                    .plant
                    .step_gates(&mut d.x, &mut d.legs, &gates, t_load, &mut []);
                (d.applied, d.duty) = (centred(a, ts).start_state(), a);
                0.5 * f64::from(period.edges)
            }
        };
        d.steps += 1;
        let error = match o.task {
            Task::Current => {
                let (e_d, e_q) = (d.reference[0] - d.x.i_d, d.reference[1] - d.x.i_q);
                if o.l2 {
                    core_::cost::error::<true>(e_d, e_q)
                } else {
                    core_::cost::error::<false>(e_d, e_q)
                }
            }
            Task::Speed { .. } => {
                let e = d.w_ref - d.x.w_m;
                if o.l2 {
                    e * e
                } else {
                    e.abs()
                }
            }
        };
        let reward = -(error + o.lambda_sw * switched);
        // Written so that a NaN current (or speed) also ends the episode.
        let inside = d.x.i_d.abs() <= o.current_limit
            && d.x.i_q.abs() <= o.current_limit
            && d.x.w_m.abs() <= w_limit;
        let terminated = !inside;
        let truncated = !terminated && d.steps >= o.max_steps;
        d.done = terminated || truncated;
        (reward, terminated, truncated)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pmsm_fcs_core::MotorParams;

    fn options() -> EnvOptions {
        EnvOptions {
            reference: [Some(0.0), None],
            ref_limit: 5.0,
            random_start: true,
            max_steps: 3,
            l2: false,
            lambda_sw: 0.25,
            current_limit: 20.0,
            duty: false,
            task: Task::Current,
        }
    }

    #[test]
    fn a_drive_steps_the_held_plant_with_the_state_chosen_one_step_earlier() {
        let plant = Plant::held_speed(MotorParams::paper(), 30e-6, 100.0).unwrap();
        let mut envs = CurrentEnvs::new(plant, options(), 2).unwrap();
        envs.reset(Some(&[7, 7]), None);
        let first = envs.observe();
        assert_eq!(
            first.i_dq[..2],
            first.i_dq[2..],
            "equal seeds, equal starts"
        );
        let mut x = PlantState {
            i_d: first.i_dq[0],
            i_q: first.i_dq[1],
            theta_e: first.theta_e[0],
            w_m: 100.0,
        };
        let (mut held, i_q_ref) = (0u8, first.ref_dq[1]);
        for (k, a) in [3u8, 5, 5].into_iter().enumerate() {
            let out = envs.step(&[Action::State(a), Action::State(a)]).unwrap();
            plant.step(&mut x, held, 0.0);
            let n = core_::switching::transitions(held as usize, a as usize);
            let want = -((0.0 - x.i_d).abs() + (i_q_ref - x.i_q).abs() + 0.25 * f64::from(n));
            assert_eq!(out.reward, [want, want]);
            assert_eq!(out.truncated, [k == 2, k == 2]);
            held = a;
            let o = envs.observe();
            assert_eq!(o.i_dq[..2], [x.i_d, x.i_q]);
            assert_eq!(o.applied, [i64::from(a); 2]);
        }
        // The step after the truncation starts the next episode, ignoring its action.
        let out = envs.step(&[Action::State(1), Action::State(1)]).unwrap();
        assert_eq!(out.reward, [0.0, 0.0]);
        assert_eq!(envs.observe().applied, [0, 0]);
        assert!(matches!(
            envs.step(&[Action::State(1)]),
            Err(SimError::Length {
                name: "actions",
                len: 1,
                expected: 2
            })
        ));
    }
}
