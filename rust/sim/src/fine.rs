//! The current between the samples (spec, "Distortion of the real current"): a logged run
//! replayed period by period on its own plant, each period from its logged state at `t_k`
//! with its logged duty cycles and load, recording the alpha-beta current at `M` equally
//! spaced instants ([`Plant::step_gates`] with `fine`). At held speed the pieces are
//! exact, so the points are the plant's current itself; at free speed they are RK4's
//! (with steps no longer than the run's).

use crate::inverter::{Gates, Legs};
use crate::plant::{Plant, PlantState};
use crate::SimError;

/// The gates of centre-aligned PWM with the duty cycles `duty` (an FCS state's legs are
/// duties of 0 and 1): leg x high on `[ts (1 - d_x) / 2, ts (1 + d_x) / 2)`.
pub fn centred(duty: [f64; 3], ts: f64) -> Gates {
    Gates::pulses(
        duty.map(|d| [0.5 * ts * (1.0 - d), 0.5 * ts * (1.0 + d)]),
        ts,
    )
}

/// Period k of a logged run: the plant state at `t_k`, the duty cycles of `[t_k,
/// t_{k+1})` and the load held over it.
#[derive(Clone, Copy, Debug)]
pub struct Logged {
    pub x: PlantState,
    pub duty: [f64; 3],
    pub t_load: f64,
}

/// The alpha-beta current [A] at `t_k + j ts / M`, j = 0 .. M-1, of every period of
/// `periods` into `out` (`M = out.len() / periods.len()` points a period, period-major).
///
/// `before` is the period logged just before the first (if any): it is replayed first,
/// without output, so that the legs enter the first period as they did in the run
/// (its own legs start from its gates' levels at its start).
///
/// # Errors
/// [`SimError::Length`] unless `out` holds `M >= 1` points for each period.
pub fn replay(
    plant: &Plant,
    before: Option<Logged>,
    periods: &[Logged],
    out: &mut [[f64; 2]],
) -> Result<(), SimError> {
    let n = periods.len();
    if n == 0 || !out.len().is_multiple_of(n) || out.len() < n {
        return Err(SimError::Length {
            name: "fine",
            len: out.len(),
            expected: n.max(1) * out.len().div_ceil(n.max(1)).max(1),
        });
    }
    let m = out.len() / n;
    let ts = plant.ts();
    let mut legs = Legs::default();
    if let Some(b) = before {
        let g = centred(b.duty, ts);
        legs.gate = g.start;
        let mut x = b.x;
        plant.step_gates(&mut x, &mut legs, &g, b.t_load, &mut []);
    } else if let Some(first) = periods.first() {
        legs.gate = centred(first.duty, ts).start;
    }
    for (p, chunk) in periods.iter().zip(out.chunks_mut(m)) {
        let mut x = p.x;
        plant.step_gates(&mut x, &mut legs, &centred(p.duty, ts), p.t_load, chunk);
    }
    Ok(())
}
