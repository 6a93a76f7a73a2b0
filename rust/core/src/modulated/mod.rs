//! Modulated current controllers: a voltage per period, turned into the duty cycles of
//! the three legs by a carrier modulator (spec "Modulated current controllers",
//! "Modulators"). The FCS strategies' conventions hold: the measurement at `t_k`, the
//! voltage decided at `k` applied during `[k+1, k+2)` (one period of computation delay,
//! docs/conventions.md "Timing"), the carrier period equal to `ts`.
//!
//! Each strategy finds `u_c(k+1)`, the dq voltage at the middle of the period in which it
//! is applied, on the exact discrete model of [`model`]; the inverter gets it rotated to
//! alpha-beta at `theta_e(k) + 1.5 w_e ts`, limited to the modulator's linear range.

mod deadbeat;
mod foc;
mod limit;
pub(crate) mod model;

use crate::controller::Measurement;
use crate::modulator::Modulator;
use crate::params::{non_negative, positive, Error, MotorParams};
use model::{mul, turn, Cx, DiscreteModel};

/// The modulated strategies. [`ModulatedStrategy::ALL`] and the names are the one table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModulatedStrategy {
    /// Synchronous-frame PI with exact discrete decoupling and delay compensation.
    Foc,
    /// Deadbeat: the predicted current on the reference one period after the delay.
    Deadbeat,
    /// The steady-state voltage of the references, no feedback: a reference bound.
    ModulationLimit,
}

impl ModulatedStrategy {
    pub const ALL: [ModulatedStrategy; 3] = [
        ModulatedStrategy::Foc,
        ModulatedStrategy::Deadbeat,
        ModulatedStrategy::ModulationLimit,
    ];

    pub const fn name(self) -> &'static str {
        match self {
            ModulatedStrategy::Foc => "foc",
            ModulatedStrategy::Deadbeat => "deadbeat",
            ModulatedStrategy::ModulationLimit => "modulation_limit",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        ModulatedStrategy::ALL
            .into_iter()
            .find(|s| s.name() == name)
    }
}

/// The region the voltage is limited to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VoltageLimit {
    /// The modulator's whole linear range (the hexagon for SVPWM and DPWM1).
    Hexagon,
    /// The circle inscribed in it.
    Circle,
}

impl VoltageLimit {
    pub const ALL: [VoltageLimit; 2] = [VoltageLimit::Hexagon, VoltageLimit::Circle];

    pub const fn name(self) -> &'static str {
        match self {
            VoltageLimit::Hexagon => "hexagon",
            VoltageLimit::Circle => "circle",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        VoltageLimit::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// The current-loop bandwidth used when none is given, as a fraction of the sampling
/// frequency `1 / ts`.
pub const DEFAULT_BANDWIDTH_RATIO: f64 = 0.05;

/// How a modulated controller runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModulatedConfig {
    /// Control and carrier period `ts` [s].
    pub ts: f64,
    pub strategy: ModulatedStrategy,
    pub modulator: Modulator,
    pub voltage_limit: VoltageLimit,
    /// Closed-loop current bandwidth `f_c` [Hz] of `Foc` (the others ignore it).
    pub current_bandwidth: f64,
    /// The PI gains `(kp [V/A], ki [V/(A s)])` of `Foc`; `None`: from the bandwidth.
    pub gains: Option<(f64, f64)>,
}

impl ModulatedConfig {
    /// `strategy` with SVPWM, the hexagon and the default bandwidth `0.05 / ts`.
    pub fn new(ts: f64, strategy: ModulatedStrategy) -> Self {
        Self {
            ts,
            strategy,
            modulator: Modulator::DEFAULT,
            voltage_limit: VoltageLimit::Hexagon,
            current_bandwidth: DEFAULT_BANDWIDTH_RATIO / ts,
            gains: None,
        }
    }

    pub fn validate(&self) -> Result<(), Error> {
        positive("ts", self.ts)?;
        positive("current_bandwidth", self.current_bandwidth)?;
        if let Some((kp, ki)) = self.gains {
            non_negative("kp", kp)?;
            non_negative("ki", ki)?;
        }
        Ok(())
    }
}

/// What one step decides: the duty cycles of legs a, b, c for `[k+1, k+2)`, and the
/// voltage they apply.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModulatedStep {
    /// `d_a, d_b, d_c` in [0, 1] (docs/conventions.md "Duty cycles").
    pub duty: [f64; 3],
    /// The dq voltage applied after limiting, at the middle of its period [V].
    pub u_dq: [f64; 2],
    /// The same voltage in alpha-beta, held over its period [V].
    pub u_ab: [f64; 2],
    /// The reference voltage was outside the limit and was scaled onto it.
    pub limited: bool,
}

/// A modulated current controller. It keeps the PI integrators and the voltage it
/// applies during the coming period, so it serves one drive; [`Self::reset`] restarts it.
#[derive(Clone, Copy, Debug)]
pub struct ModulatedController {
    motor: MotorParams,
    config: ModulatedConfig,
    model: DiscreteModel,
    kp: f64,
    ki: f64,
    /// The PI integrators (d, q) [V].
    integral: Cx,
    /// `u(k)`: the alpha-beta voltage decided at `k-1`, applied during `[k, k+1)` [V].
    applied_ab: Cx,
    /// The model's prediction of `i(k)` made at `k-1` (none after a reset).
    predicted: Option<Cx>,
}

impl ModulatedController {
    pub fn new(motor: MotorParams, config: ModulatedConfig) -> Result<Self, Error> {
        motor.validate()?;
        config.validate()?;
        let model = DiscreteModel::new(&motor, config.ts);
        let (kp, ki) = config
            .gains
            .unwrap_or_else(|| foc::gains(&model, config.current_bandwidth));
        Ok(Self {
            motor,
            config,
            model,
            kp,
            ki,
            integral: [0.0; 2],
            applied_ab: [0.0; 2],
            predicted: None,
        })
    }

    pub fn motor(&self) -> &MotorParams {
        &self.motor
    }
    pub fn config(&self) -> &ModulatedConfig {
        &self.config
    }
    /// The PI gains in use, `(kp, ki)`.
    pub fn gains(&self) -> (f64, f64) {
        (self.kp, self.ki)
    }
    /// The PI integrators `(d, q)` [V].
    pub fn integral(&self) -> [f64; 2] {
        self.integral
    }

    /// Zero integrators and a zero voltage applied during the coming period.
    pub fn reset(&mut self) {
        self.integral = [0.0; 2];
        self.applied_ab = [0.0; 2];
        self.predicted = None;
    }

    /// One control period. `m.applied` is not read: the controller keeps its own `u(k)`.
    /// A non-finite measurement is an error naming the field (the state is unchanged).
    pub fn step(&mut self, m: &Measurement) -> Result<ModulatedStep, Error> {
        check(m)?;
        let period = self.model.at(m.w_e);
        let wt = m.w_e * self.config.ts;
        let i_ref = [m.i_d_ref, m.i_q_ref];
        // The delay: i(k+1) from i(k) and u(k), seen in dq at the middle of [k, k+1), plus
        // the last prediction's error (a constant model bias, such as the PWM pulses' effect
        // within a period that the average model leaves out, is then integrated out).
        let i_model = period.predict(
            [m.i_d, m.i_q],
            mul(self.applied_ab, turn(-(m.theta_e + 0.5 * wt))),
        );
        let last = self.predicted.unwrap_or([m.i_d, m.i_q]);
        let i_next = [
            i_model[0] + (m.i_d - last[0]),
            i_model[1] + (m.i_q - last[1]),
        ];
        let (u_c, error) = match self.config.strategy {
            ModulatedStrategy::Foc => {
                foc::voltage(&period, &self.model, self.kp, self.integral, i_next, i_ref)
            }
            ModulatedStrategy::Deadbeat => (deadbeat::voltage(&period, i_next, i_ref), [0.0; 2]),
            ModulatedStrategy::ModulationLimit => (limit::voltage(&period, i_ref), [0.0; 2]),
        };
        let u_ab = mul(u_c, turn(m.theta_e + 1.5 * wt));
        let vdc = self.motor.vdc;
        // Extreme finite inputs can overflow the voltage: then none is applied (limited).
        let finite = u_ab.iter().chain(u_c.iter()).all(|x| x.is_finite());
        let scale = if finite {
            self.config.modulator.limit_scale(
                u_ab,
                vdc,
                self.config.voltage_limit == VoltageLimit::Circle,
            )
        } else {
            0.0
        };
        let limited = scale < 1.0;
        let (u_ab, u_dq) = if !finite {
            ([0.0; 2], [0.0; 2])
        } else if limited {
            (u_ab.map(|x| scale * x), u_c.map(|x| scale * x))
        } else {
            (u_ab, u_c)
        };
        if self.config.strategy == ModulatedStrategy::Foc && !limited {
            // Anti-windup: the integrators hold while the voltage is limited.
            let k = self.ki * self.config.ts;
            self.integral = [
                self.integral[0] + k * error[0],
                self.integral[1] + k * error[1],
            ];
        }
        self.applied_ab = u_ab;
        self.predicted = Some(i_model);
        Ok(ModulatedStep {
            duty: self.config.modulator.duty(u_ab, vdc),
            u_dq,
            u_ab,
            limited,
        })
    }
}

fn check(m: &Measurement) -> Result<(), Error> {
    for (name, value) in [
        ("i_d", m.i_d),
        ("i_q", m.i_q),
        ("theta_e", m.theta_e),
        ("w_e", m.w_e),
        ("i_d_ref", m.i_d_ref),
        ("i_q_ref", m.i_q_ref),
    ] {
        if !value.is_finite() {
            return Err(Error::parameter(name, value, "a finite number"));
        }
    }
    Ok(())
}
