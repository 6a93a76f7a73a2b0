//! Latency of the core's decisions, timed inside Rust, for `pmsm-fcs bench`.
//!
//! Private to the package (`pmsm_fcs.bench` is the interface): `_time_decisions` runs the
//! core's `Controller::decide` over recorded measurements with the GIL released and
//! returns the raw numbers (per-call latencies, the clock's own overhead, a batch time,
//! the evaluation counts), `_null_decide` is a call with `decide`'s signature that does
//! nothing (the cost of crossing from Python into Rust), and `_build_info` says how the
//! module was compiled.

use crate::args::int_in;
use crate::batch::measurements;
use crate::controller::{measurement, Controller};
use crate::errors::try_vec;
use crate::modulated::ModulatedController;
use crate::signals::{Ticker, SLICE};
use numpy::PyArray1;
use pmsm_fcs_core::{Decision, Measurement, Strategy, MAX_HORIZON};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::hint::black_box;
use std::time::Instant;

/// Back-to-back clock reads sampled to measure the clock's own overhead.
const CLOCK_SAMPLES: usize = 200_000;
/// The batch pass is split into this many chunks, each timed on its own.
const CHUNKS: usize = 10;

/// Everything one timing run measured (the per-call latencies and evaluation counts go
/// into the caller's buffers, allocated before the run).
struct Timings {
    batch_ns: u64,
    chunk_ns: Vec<u64>,
    evaluations: [u64; MAX_HORIZON],
    evaluations_min: [u32; MAX_HORIZON],
    evaluations_max: [u32; MAX_HORIZON],
    limited: u64,
    fault: u64,
    budget_hits: u64,
    checksum: u64,
}

/// The buffers a run writes: one latency and one evaluation count per timed decision, and
/// the clock samples.
struct Buffers<'a> {
    per_call_ns: &'a mut [u64],
    totals: &'a mut [u32],
    clock_ns: &'a mut [u64],
}

/// Nanoseconds between two instants, saturating at `u64::MAX`.
#[inline(always)]
fn nanos(t0: Instant, t1: Instant) -> u64 {
    u64::try_from(t1.duration_since(t0).as_nanos()).unwrap_or(u64::MAX)
}

/// One timed decision: `decide`, or for sphere decoding `decide_with` warm-started from the
/// previous decision's sequence (the measurements are consecutive periods of one run, as
/// a drive would feed it). Returns the decision and whether the node budget was hit.
trait Step {
    fn step(&mut self, m: &Measurement) -> Option<(Decision, bool)>;
}

struct Plain<'a>(&'a pmsm_fcs_core::Controller);

impl Step for Plain<'_> {
    #[inline(always)]
    fn step(&mut self, m: &Measurement) -> Option<(Decision, bool)> {
        self.0.decide(m).ok().map(|d| (d, false))
    }
}

struct Warm<'a> {
    ctrl: &'a pmsm_fcs_core::Controller,
    previous: [u8; MAX_HORIZON],
    len: usize,
}

impl Step for Warm<'_> {
    #[inline(always)]
    fn step(&mut self, m: &Measurement) -> Option<(Decision, bool)> {
        let o = self.ctrl.decide_with(m, &self.previous[..self.len]).ok()?;
        self.len = o.sequence_len as usize;
        self.previous = o.sequence;
        Some((o.decision, o.budget_hit))
    }
}

/// A modulated controller's step as a timed decision: no candidates, so no evaluations
/// (horizon 0); `cost` carries `d_a` so that the result is used.
struct Modulated(pmsm_fcs_core::ModulatedController);

impl Step for Modulated {
    #[inline(always)]
    fn step(&mut self, m: &Measurement) -> Option<(Decision, bool)> {
        let s = self.0.step(m).ok()?;
        let d = Decision {
            state: 0,
            cost: s.duty[0],
            evaluations: [0; MAX_HORIZON],
            horizon: 0,
            limited: s.limited,
            fault: false,
        };
        Some((d, false))
    }
}

fn run_any(
    ctrl: &pmsm_fcs_core::Controller,
    states: &[Measurement],
    buffers: Buffers<'_>,
    warmup: usize,
) -> PyResult<Timings> {
    if ctrl.config().strategy == Strategy::Sphere {
        let warm = Warm {
            ctrl,
            previous: [0; MAX_HORIZON],
            len: 0,
        };
        run(warm, states, buffers, warmup)
    } else {
        run(Plain(ctrl), states, buffers, warmup)
    }
}

/// The passes of one timing run, with the GIL released; Python's signal handlers run about
/// every [`SLICE`] (a Ctrl-C stops the run with `KeyboardInterrupt`), outside the timed
/// stretches.
fn run(
    mut ctrl: impl Step,
    states: &[Measurement],
    buffers: Buffers<'_>,
    warmup: usize,
) -> PyResult<Timings> {
    let Buffers {
        per_call_ns,
        totals,
        clock_ns,
    } = buffers;
    let n = per_call_ns.len();
    let len = states.len();
    let mut k = 0;
    let mut next = || {
        let m = &states[k];
        k = if k + 1 == len { 0 } else { k + 1 };
        m
    };
    let mut ticker = Ticker::new();
    // Warm-up: caches, branch predictors and the CPU's clock settle; results discarded.
    let mut checksum = 0u64;
    for _ in 0..warmup {
        if let Some((d, _)) = ctrl.step(black_box(next())) {
            checksum = checksum.wrapping_add(d.state as u64);
        }
        ticker.tick()?;
    }
    // The clock's own overhead: two reads with nothing between them (a few milliseconds).
    for c in clock_ns.iter_mut() {
        let t0 = Instant::now();
        black_box(&t0);
        let t1 = Instant::now();
        *c = nanos(t0, t1);
    }
    // Per call: each decision between two clock reads (black_box keeps the decision from
    // moving outside them); the counts are read from the decisions themselves. The signal
    // check, when due, comes after the second read.
    let mut evaluations = [0u64; MAX_HORIZON];
    let mut evaluations_min = [u32::MAX; MAX_HORIZON];
    let mut evaluations_max = [0u32; MAX_HORIZON];
    let (mut limited, mut fault, mut budget_hits) = (0u64, 0u64, 0u64);
    let mut per_call_sum = 0u64;
    for (slot, total) in per_call_ns.iter_mut().zip(totals.iter_mut()) {
        let m = next();
        let t0 = Instant::now();
        let d = black_box(ctrl.step(black_box(m)));
        let t1 = Instant::now();
        *slot = nanos(t0, t1);
        per_call_sum = per_call_sum.saturating_add(*slot);
        if let Some((d, hit)) = d {
            budget_hits += hit as u64;
            *total = d.total_evaluations();
            for level in 0..MAX_HORIZON {
                let e = d.evaluations[level];
                evaluations[level] += e as u64;
                evaluations_min[level] = evaluations_min[level].min(e);
                evaluations_max[level] = evaluations_max[level].max(e);
            }
            limited += d.limited as u64;
            fault += d.fault as u64;
            checksum = checksum.wrapping_add(d.state as u64);
        }
        if ticker.due(t1) {
            ticker.check_now()?;
        }
    }
    // Batch: the same decisions back to back, one clock read per chunk. Each chunk runs in
    // stretches of about half a SLICE (from the per-call mean) with a signal check between
    // two, its time left out of the chunk's.
    let mean_ns = (per_call_sum / n as u64).max(1);
    let stretch = ((SLICE.as_nanos() as u64 / 2) / mean_ns).max(1) as usize;
    let chunk = n.div_ceil(CHUNKS);
    let mut chunk_ns = Vec::with_capacity(CHUNKS);
    let mut done = 0;
    while done < n {
        let size = chunk.min(n - done);
        let mut elapsed = 0u64;
        let mut left = size;
        while left > 0 {
            let part = stretch.min(left);
            let t0 = Instant::now();
            for _ in 0..part {
                if let Some((d, _)) = black_box(ctrl.step(black_box(next()))) {
                    checksum = checksum.wrapping_add(d.state as u64);
                }
            }
            elapsed = elapsed.saturating_add(nanos(t0, Instant::now()));
            left -= part;
            if left > 0 || done + size < n {
                ticker.check_now()?;
            }
        }
        chunk_ns.push(elapsed);
        done += size;
    }
    let batch_ns = chunk_ns.iter().fold(0u64, |a, &c| a.saturating_add(c));
    Ok(Timings {
        batch_ns,
        chunk_ns,
        evaluations,
        evaluations_min,
        evaluations_max,
        limited,
        fault,
        budget_hits,
        checksum,
    })
}

/// Times `ctrl.decide` on the recorded measurements (cycled), inside Rust; `ctrl` may also
/// be a `ModulatedController` (a copy of it steps, ``applied`` unread; no evaluations).
///
/// Returns a dict: ``per_call_ns`` (uint64 array of ``decisions`` latencies, clock
/// overhead included), ``clock_ns`` (back-to-back clock reads), ``batch_ns`` and
/// ``chunk_ns`` (the same number of decisions timed as a batch, no per-call clock),
/// ``evaluations``, ``evaluations_min``, ``evaluations_max`` (per level, over the
/// per-call pass), ``limited``, ``fault``, ``decisions``, ``warmup``, ``clock``.
#[pyfunction]
#[pyo3(name = "_time_decisions")]
#[pyo3(signature = (ctrl, i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref, applied, decisions, warmup))]
#[allow(clippy::too_many_arguments)]
pub fn time_decisions<'py>(
    py: Python<'py>,
    ctrl: &Bound<'py, PyAny>,
    i_d: &Bound<'py, PyAny>,
    i_q: &Bound<'py, PyAny>,
    theta_e: &Bound<'py, PyAny>,
    w_e: &Bound<'py, PyAny>,
    i_d_ref: &Bound<'py, PyAny>,
    i_q_ref: &Bound<'py, PyAny>,
    applied: &Bound<'py, PyAny>,
    decisions: &Bound<'py, PyAny>,
    warmup: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let decisions = int_in(decisions, "decisions", 1, i64::MAX, "an integer >= 1")?;
    let warmup = int_in(warmup, "warmup", 0, i64::MAX, "an integer >= 0")?;
    let measurements = measurements([i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref], applied)?;
    let (n, w) = (decisions as usize, warmup as usize);
    // Every buffer before the run: a count that does not fit fails at once, MemoryError.
    let mut per_call_ns = try_vec::<u64>(n, "decisions (per-call latencies)")?;
    let mut totals = try_vec::<u32>(n, "decisions (evaluation counts)")?;
    let mut clock_ns = try_vec::<u64>(CLOCK_SAMPLES, "clock samples")?;
    let buffers = Buffers {
        per_call_ns: &mut per_call_ns,
        totals: &mut totals,
        clock_ns: &mut clock_ns,
    };
    let (t, h) = if let Ok(m) = ctrl.cast::<ModulatedController>() {
        let step = Modulated(m.borrow().core());
        (py.detach(|| run(step, &measurements, buffers, w))?, 0)
    } else {
        let core = *ctrl.cast::<Controller>()?.get().core();
        let t = py.detach(|| run_any(&core, &measurements, buffers, w))?;
        (t, core.config().horizon)
    };
    let out = PyDict::new(py);
    out.set_item("per_call_ns", PyArray1::from_vec(py, per_call_ns))?;
    out.set_item("total_evaluations", PyArray1::from_vec(py, totals))?;
    out.set_item("clock_ns", PyArray1::from_vec(py, clock_ns))?;
    out.set_item("batch_ns", t.batch_ns)?;
    out.set_item("chunk_ns", t.chunk_ns)?;
    out.set_item("evaluations", t.evaluations[..h].to_vec())?;
    out.set_item("evaluations_min", t.evaluations_min[..h].to_vec())?;
    out.set_item("evaluations_max", t.evaluations_max[..h].to_vec())?;
    out.set_item("limited", t.limited)?;
    out.set_item("fault", t.fault)?;
    out.set_item("budget_hits", t.budget_hits)?;
    out.set_item("decisions", n)?;
    out.set_item("warmup", w)?;
    out.set_item("checksum", t.checksum)?;
    out.set_item("clock", "std::time::Instant (CLOCK_MONOTONIC)")?;
    Ok(out)
}

/// A call with `Controller.decide`'s arguments that converts them as `decide` does and
/// does nothing else: the cost of one call from Python into this module.
#[pyfunction]
#[pyo3(name = "_null_decide")]
#[allow(clippy::too_many_arguments)]
pub fn null_decide(
    i_d: &Bound<'_, PyAny>,
    i_q: &Bound<'_, PyAny>,
    theta_e: &Bound<'_, PyAny>,
    w_e: &Bound<'_, PyAny>,
    i_d_ref: &Bound<'_, PyAny>,
    i_q_ref: &Bound<'_, PyAny>,
    applied: &Bound<'_, PyAny>,
) -> PyResult<()> {
    black_box(measurement(
        [i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref],
        applied,
    )?);
    Ok(())
}

/// How this module was compiled: ``profile`` ("release" or "debug", from
/// ``debug_assertions``), ``target_arch`` and the SIMD ``target_features`` enabled at
/// compile time (a portable x86-64 build has SSE2 only; ``-C target-cpu=native`` adds more).
#[pyfunction]
#[pyo3(name = "_build_info")]
pub fn build_info(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    out.set_item(
        "profile",
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
    )?;
    out.set_item("target_arch", std::env::consts::ARCH)?;
    let mut features: Vec<&str> = Vec::new();
    macro_rules! feature {
        ($($f:literal),*) => { $( if cfg!(target_feature = $f) { features.push($f); } )* };
    }
    feature!("sse2", "sse4.1", "avx", "avx2", "fma", "avx512f", "neon");
    out.set_item("target_features", features)?;
    Ok(out)
}

/// Adds the functions above to the module (private to `pmsm_fcs.bench`; stubbed in
/// `_core.pyi`).
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(time_decisions, m)?)?;
    m.add_function(wrap_pyfunction!(null_decide, m)?)?;
    m.add_function(wrap_pyfunction!(build_info, m)?)?;
    Ok(())
}
