//! The current controller `simulate_closed_loop` runs: a `pmsm_fcs.Controller` (FCS), or a
//! modulated one given by its configuration (a `pmsm_fcs.ModulatedController`, or any
//! object with its attributes), rebuilt here as a fresh core controller (integrators at
//! zero, `u(0)` zero voltage) that every drive copies.

use crate::controller::Controller;
use crate::errors::{parameter, to_py};
use crate::plant::plant_motor;
use pmsm_fcs_core as core_;
use pmsm_fcs_core::{ModulatedConfig, ModulatedStrategy, Modulator, VoltageLimit};
use pyo3::prelude::*;

/// A modulated controller's configuration, read by attribute.
#[derive(FromPyObject)]
struct ModulatedSpec {
    #[pyo3(attribute, from_py_with = plant_motor)]
    motor: core_::MotorParams,
    #[pyo3(attribute)]
    ts: f64,
    #[pyo3(attribute)]
    strategy: String,
    #[pyo3(attribute)]
    modulator: String,
    #[pyo3(attribute)]
    voltage_limit: String,
    #[pyo3(attribute)]
    gains: (f64, f64),
}

/// The one-of-a-table option `name` = `value`, or a ParameterError listing the table.
fn option<T: Copy>(
    name: &str,
    value: &str,
    all: &[T],
    label: fn(T) -> &'static str,
) -> PyResult<T> {
    all.iter()
        .copied()
        .find(|&t| label(t) == value)
        .ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|&t| label(t)).collect();
            parameter(name, format!("{value:?}"), &format!("one of {names:?}"))
        })
}

/// The controller of a run, owned (one per call: its size does not matter).
#[allow(clippy::large_enum_variant)]
pub enum Current {
    Fcs(core_::Controller),
    Modulated(core_::ModulatedController),
}

impl Current {
    /// `obj` as an FCS `Controller`, or as a modulated controller's configuration.
    pub fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(c) = obj.extract::<PyRef<'_, Controller>>() {
            return Ok(Current::Fcs(*c.core()));
        }
        let spec = obj.extract::<ModulatedSpec>().map_err(|_| {
            parameter(
                "controller",
                crate::plant::repr(obj),
                "a pmsm_fcs.Controller or a pmsm_fcs.ModulatedController",
            )
        })?;
        let config = ModulatedConfig {
            modulator: option(
                "modulator",
                &spec.modulator,
                &Modulator::ALL,
                Modulator::name,
            )?,
            voltage_limit: option(
                "voltage_limit",
                &spec.voltage_limit,
                &VoltageLimit::ALL,
                VoltageLimit::name,
            )?,
            gains: Some(spec.gains),
            ..ModulatedConfig::new(
                spec.ts,
                option(
                    "strategy",
                    &spec.strategy,
                    &ModulatedStrategy::ALL,
                    ModulatedStrategy::name,
                )?,
            )
        };
        let c = core_::ModulatedController::new(spec.motor, config).map_err(to_py)?;
        Ok(Current::Modulated(c))
    }

    /// The borrowed form the simulator takes.
    pub fn control(&self) -> pmsm_fcs_sim::Control<'_> {
        match self {
            Current::Fcs(c) => c.into(),
            Current::Modulated(c) => c.into(),
        }
    }
}
