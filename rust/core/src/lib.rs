//! Finite-control-set model predictive current control (FCS-MPCC) for PMSM drives.
//!
//! The controllers of Yang, Liu, Wang and Yang, "Improved Multi-step FCS-MPCC with
//! Disturbance Compensation for PMSM Drives": single-step MPCC, conventional N-step
//! enumeration (eq. 10-13), the improved multi-step "IM" search (eq. 14-21) and the
//! extended state observer with disturbance compensation (eq. 22-24).
//!
//! The crate has no Python in it, allocates nothing while deciding, and builds without
//! `std` (`--no-default-features`), so the controller that the Python tests check is the
//! controller that could be flashed. The project's spec fixes every detail (state order,
//! timing, cost, ties, evaluation counting); its sections are cited as `spec §n`.
#![cfg_attr(not(feature = "std"), no_std)]
// `unsafe` only in `simd`, to call code compiled for CPU features the CPU has.
#![deny(unsafe_code)]

pub mod controller;
pub mod cost;
mod lanes;
pub mod math;
pub mod model;
pub mod modulated;
pub mod modulator;
pub mod params;
pub mod search;
#[allow(unsafe_code)]
pub mod simd;
pub mod speed;
pub mod switching;

pub use controller::{Controller, Measurement};
pub use modulated::{
    ModulatedConfig, ModulatedController, ModulatedStep, ModulatedStrategy, VoltageLimit,
};
pub use modulator::Modulator;
pub use params::{
    ControllerConfig, Cost, Error, ImCost, MotorParams, Strategy, DEFAULT_NODE_BUDGET, MAX_HORIZON,
    MAX_NODE_BUDGET,
};
pub use params::{DEFAULT_BEAM_WIDTH, MAX_BEAM_WIDTH};
pub use search::{Decision, Outcome};
pub use speed::{Eso, SpeedPi};
