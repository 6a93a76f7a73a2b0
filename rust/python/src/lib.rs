//! `pmsm_fcs._core`: the PyO3 face of `pmsm-fcs-core`. It converts types and errors and
//! releases the GIL around batches; every computation happens in the core crate.

mod args;
mod batch;
mod controller;
mod envs;
mod current;
mod errors;
mod fine;
mod modulated;
mod params;
mod plant;
mod signals;
mod sim;
mod sim_outputs;
mod simd;
mod speed;
mod timing;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MAX_HORIZON", pmsm_fcs_core::MAX_HORIZON)?;
    m.add_class::<params::MotorParams>()?;
    m.add_class::<controller::Decision>()?;
    m.add_class::<controller::Controller>()?;
    controller::register_tables(m)?;
    m.add_class::<speed::SpeedPi>()?;
    m.add_class::<speed::Eso>()?;
    sim::register(m)?;
    timing::register(m)?;
    simd::register(m)?;
    envs::register(m)?;
    modulated::register(m)?;
    Ok(())
}
