//! The C ABI of pmsm-fcs: the core's controller, speed PI and ESO, callable from C.
//!
//! Everything lives in memory the caller provides (a `PmsmFcsController` on the stack, in
//! a static or inside a PLECS/Simulink work vector); nothing here allocates. Every exported
//! function checks its pointers, returns a status code (`PMSM_FCS_OK` or a
//! `PMSM_FCS_ERR_*`), and cannot unwind into C: the core is panic-free, and with the `std`
//! feature (the default) each body also runs under `catch_unwind`, so a panic would come
//! back as `PMSM_FCS_ERR_INTERNAL`. `include/pmsm_fcs.h` is generated from these files by
//! cbindgen (`rust/capi/cbindgen.toml`); the test `tests/header.rs` fails when it is out of
//! date, and `PMSM_FCS_WRITE_HEADER=1 cargo test -p pmsm-fcs-capi --test header`
//! regenerates it.
//!
//! The decisions are the core's, unchanged: for the same inputs `pmsm_fcs_decide` gives the
//! same state, cost bits, counts and flags as `pmsm_fcs.Controller.decide` in Python
//! (`tests/c/test_capi.c` checks it on every strategy and horizon).
//!
//! One idea per module; a new surface is a new file, a `mod` line and a `pub use` line.
//! cbindgen reads the modules in the order of the `mod` lines (rustfmt keeps them sorted),
//! which is the order of the functions in the header.
#![cfg_attr(not(feature = "std"), no_std)]
// Every function takes raw pointers from C; each one says what it needs under "Safety".
#![allow(clippy::missing_safety_doc)]

mod abi;
mod config;
mod controller;
mod decision;
mod guards;
mod info;
mod message;
mod modulated;
mod speed;
mod types;

pub use abi::*;
pub use config::*;
pub use controller::*;
pub use decision::*;
pub(crate) use guards::*;
pub use info::*;
pub use modulated::*;
pub use speed::*;
pub use types::*;

use core::ffi::c_char;
use core::mem::{align_of, size_of};
use message::{write_message, Message, COST_ALLOWED, STRATEGY_ALLOWED};
use pmsm_fcs_core as core_;
use pmsm_fcs_core::{ControllerConfig, Cost, ImCost, Measurement, MotorParams, Strategy};

#[cfg(all(not(feature = "std"), feature = "panic-halt", not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
