//! The current controller of a closed loop: an FCS [`Controller`] (a switching state a
//! period) or a [`ModulatedController`] (duty cycles a period, centre-aligned PWM with the
//! carrier period equal to the control period `ts`).

use crate::fine::centred;
use crate::inverter::Gates;
use pmsm_fcs_core::{
    Controller, Decision, Measurement, ModulatedController, MotorParams, Outcome, MAX_HORIZON,
};

/// The current controller every drive of a run uses. A modulated controller keeps
/// integrators, so each drive steps its own copy of it (from the state given here).
#[derive(Clone, Copy, Debug)]
pub enum Control<'a> {
    Fcs(&'a Controller),
    Modulated(&'a ModulatedController),
}

impl<'a> From<&'a Controller> for Control<'a> {
    fn from(c: &'a Controller) -> Self {
        Control::Fcs(c)
    }
}

impl<'a> From<&'a ModulatedController> for Control<'a> {
    fn from(c: &'a ModulatedController) -> Self {
        Control::Modulated(c)
    }
}

/// What the controller decided at `t_k` for `[t_{k+1}, t_{k+2})`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Command {
    /// The switching state (FCS), or the gate state at the period's start (modulated).
    pub state: u8,
    /// The duty cycles of legs a, b, c (an FCS state's legs: 0 or 1).
    pub duty: [f64; 3],
    pub evaluations: u32,
    pub limited: bool,
    pub fault: bool,
}

/// The levels of an FCS state's legs as duty cycles.
fn legs(state: u8) -> [f64; 3] {
    Gates::state(state).start.map(|g| f64::from(u8::from(g)))
}

impl Control<'_> {
    /// The controller's model of the motor.
    pub fn motor(&self) -> &MotorParams {
        match self {
            Control::Fcs(c) => c.motor(),
            Control::Modulated(c) => c.motor(),
        }
    }

    /// The control period [s].
    pub fn ts(&self) -> f64 {
        match self {
            Control::Fcs(c) => c.config().ts,
            Control::Modulated(c) => c.config().ts,
        }
    }

    /// `u(0)`: V0 for FCS, the modulator's duty cycles of zero voltage otherwise (the
    /// voltage a reset modulated controller takes as applied).
    pub(crate) fn initial(&self) -> Command {
        let duty = match self {
            Control::Fcs(_) => legs(0),
            Control::Modulated(c) => c.config().modulator.duty([0.0; 2], c.motor().vdc),
        };
        Command {
            state: 0,
            duty,
            evaluations: 0,
            limited: false,
            fault: false,
        }
    }

    /// The gates of the command `u` over a period of `ts`.
    pub(crate) fn gates(&self, u: &Command, ts: f64) -> Gates {
        match self {
            Control::Fcs(_) => Gates::state(u.state),
            Control::Modulated(_) => centred(u.duty, ts),
        }
    }

    /// One decision from the measurement `m` (with `m.applied = u(k)`'s state). FCS uses
    /// and renews the warm start `sequence` and counts node-budget hits; a modulated
    /// controller steps `modulated`, the drive's own copy. Neither can fail on a finite
    /// measurement of a valid state; the fallback is a fault decision keeping `u(k)`.
    pub(crate) fn decide(
        &self,
        m: &Measurement,
        applied: &Command,
        sequence: &mut ([u8; MAX_HORIZON], u8),
        budget_hits: &mut u64,
        modulated: &mut Option<ModulatedController>,
    ) -> Command {
        let fault = Command {
            fault: true,
            ..*applied
        };
        match (self, modulated.as_mut()) {
            (Control::Modulated(_), Some(c)) => match c.step(m) {
                Ok(s) => Command {
                    state: centred(s.duty, c.config().ts).start_state(),
                    duty: s.duty,
                    evaluations: 0,
                    limited: s.limited,
                    fault: false,
                },
                Err(_) => fault,
            },
            (Control::Fcs(c), _) => {
                let o = c
                    .decide_with(m, &sequence.0[..sequence.1 as usize])
                    .unwrap_or(Outcome::of(Decision {
                        state: applied.state,
                        cost: f64::INFINITY,
                        evaluations: [0; MAX_HORIZON],
                        horizon: 0,
                        limited: false,
                        fault: true,
                    }));
                *sequence = (o.sequence, o.sequence_len);
                *budget_hits += u64::from(o.budget_hit);
                let d = o.decision;
                Command {
                    state: d.state,
                    duty: legs(d.state),
                    evaluations: d.evaluations.iter().sum(),
                    limited: d.limited,
                    fault: d.fault,
                }
            }
            (Control::Modulated(_), None) => fault,
        }
    }
}
