//! B drives at once, in parallel over drives on `threads` OS threads, in chunks of
//! periods if the caller wants them (for progress reports and interruptions).
//!
//! Each drive is an independent closed loop (its own plant, speed loop, inputs and trace)
//! sharing one controller, so drive b of a batch equals a lone [`simulate`] of drive b bit
//! for bit, whatever the number of threads and however the periods are chunked.
//! Consecutive drives of one length run in groups of [`LANES`] in lock-step (their plants
//! share one RK4 pass, see `rk4.rs`); the threads take the next group from a shared
//! queue, so no thread idles while work remains.
//!
//! [`simulate`]: crate::simulate

use crate::closed_loop::{check, check_divider, run, Drive, DriveState, Finish, Inputs, Trace};
use crate::control::Control;
use crate::SimError;
use std::sync::Mutex;

/// Drives per lock-step group: enough independent RK4 chains to keep the floating-point
/// units busy; more lanes gain little, since the decisions run one at a time anyway.
pub const LANES: usize = 4;

/// A unit of work: the index of its first drive, its traces and its states (1 or LANES).
type Item<'t, 'a> = (usize, Vec<&'t mut Trace<'a>>, Vec<&'t mut DriveState>);

/// A batch run in progress: checked inputs, the drives' states between periods, and the
/// next period to simulate.
pub struct BatchRun<'a> {
    ctrl: Control<'a>,
    speed_divider: usize,
    drives: &'a [Drive],
    inputs: &'a [Inputs<'a>],
    traces: Vec<Trace<'a>>,
    states: Vec<DriveState>,
    lengths: Vec<usize>,
    next: usize,
    failed: Option<(usize, SimError)>,
}

impl<'a> BatchRun<'a> {
    /// Checks every drive (lengths, finiteness, initial state) before anything runs.
    ///
    /// # Errors
    /// The error of the lowest-numbered drive with a bad input, with its index.
    pub fn new(
        ctrl: impl Into<Control<'a>>,
        speed_divider: usize,
        drives: &'a [Drive],
        inputs: &'a [Inputs<'a>],
        traces: Vec<Trace<'a>>,
    ) -> Result<Self, (usize, SimError)> {
        let ctrl = ctrl.into();
        let n = drives.len();
        for (name, len) in [("inputs", inputs.len()), ("traces", traces.len())] {
            if len != n {
                let e = SimError::Length {
                    name,
                    len,
                    expected: n,
                };
                return Err((0, e));
            }
        }
        if n == 0 {
            return Err((0, SimError::Empty));
        }
        check_divider(speed_divider).map_err(|e| (0, e))?;
        let mut lengths = Vec::with_capacity(n);
        for b in 0..n {
            lengths.push(check(&drives[b], &inputs[b], &traces[b]).map_err(|e| (b, e))?);
        }
        Ok(Self {
            ctrl,
            speed_divider,
            drives,
            inputs,
            traces,
            states: drives.iter().map(|d| d.start_with(ctrl)).collect(),
            lengths,
            next: 0,
            failed: None,
        })
    }

    /// The number of periods of the longest drive.
    pub fn periods(&self) -> usize {
        self.lengths.iter().copied().max().unwrap_or(0)
    }

    /// The next period to simulate (every drive has run the periods before it).
    pub fn next_period(&self) -> usize {
        self.next
    }

    /// Simulates up to `periods` more periods of every drive (each to its own length) on
    /// up to `threads` threads; returns the number of periods advanced (0 once done).
    ///
    /// # Errors
    /// `(drive, SimError::Diverged)` for the lowest-numbered drive whose state became
    /// non-finite in this chunk; the run is over then (later calls return the same error).
    pub fn advance(&mut self, periods: usize, threads: usize) -> Result<usize, (usize, SimError)> {
        if let Some(e) = self.failed {
            return Err(e);
        }
        let start = self.next;
        let end = start.saturating_add(periods).min(self.periods());
        if end <= start {
            return Ok(0);
        }
        let items = groups(
            &self.lengths,
            self.traces.iter_mut().collect(),
            self.states.iter_mut().collect(),
        );
        let n_items = items.len();
        let queue = Mutex::new(items.into_iter());
        let (ctrl, div, drives, inputs) = (self.ctrl, self.speed_divider, self.drives, self.inputs);
        let lengths = &self.lengths;
        let work = || {
            let mut errors = Vec::new();
            loop {
                // The lock is held only to take the next group, never while simulating.
                let next = queue.lock().map(|mut q| q.next());
                let Ok(Some((first, traces, states))) = next else {
                    return errors;
                };
                let range = start..end.min(lengths[first]);
                if range.is_empty() {
                    continue;
                }
                let size = traces.len();
                let d = &drives[first..first + size];
                let i = &inputs[first..first + size];
                let outcome = match (
                    <[&mut Trace<'_>; LANES]>::try_from(traces),
                    <[&mut DriveState; LANES]>::try_from(states),
                ) {
                    (Ok(t), Ok(s)) => run::<LANES>(
                        ctrl,
                        div,
                        core::array::from_fn(|l| d[l].plant),
                        s,
                        core::array::from_fn(|l| &i[l]),
                        t,
                        range,
                    ),
                    (t, s) => {
                        // A group of one drive (either conversion fails only for those).
                        let mut t = t.map_or_else(|v| v, Vec::from);
                        let mut s = s.map_or_else(|v| v, Vec::from);
                        match (t.pop(), s.pop()) {
                            (Some(t), Some(s)) => {
                                run::<1>(ctrl, div, [d[0].plant], [s], [&i[0]], [t], range)
                            }
                            _ => Ok(()),
                        }
                    }
                };
                if let Err((lane, e)) = outcome {
                    errors.push((first + lane, e));
                }
            }
        };
        let threads = threads.clamp(1, n_items.max(1));
        let errors: Vec<(usize, SimError)> = if threads == 1 {
            work()
        } else {
            std::thread::scope(|s| {
                let handles: Vec<_> = (0..threads).map(|_| s.spawn(work)).collect();
                handles
                    .into_iter()
                    .flat_map(|h| {
                        h.join()
                            .unwrap_or_else(|_| vec![(0, SimError::WorkerFailed)])
                    })
                    .collect()
            })
        };
        if let Some(&first) = errors.iter().min_by_key(|(b, _)| *b) {
            self.failed = Some(first);
            return Err(first);
        }
        self.next = end;
        Ok(end - start)
    }

    /// Where every drive ended: the plant one period after its last logged sample, the
    /// speed loop's state and the last decision.
    pub fn finish(self) -> Vec<Finish> {
        self.states.into_iter().map(Finish::from).collect()
    }
}

/// Runs `drives[b]` with `inputs[b]` into `traces[b]` for every b on up to `threads`
/// threads (at least one; never more than there are groups of drives).
///
/// # Errors
/// The error of the lowest-numbered drive with a bad input, with its index; every drive
/// is checked before any starts, so on such an error nothing was simulated. A drive that
/// diverges stops the batch with [`SimError::Diverged`].
pub fn simulate_batch<'a>(
    ctrl: impl Into<Control<'a>>,
    speed_divider: usize,
    drives: &'a [Drive],
    inputs: &'a [Inputs<'a>],
    traces: Vec<Trace<'a>>,
    threads: usize,
) -> Result<Vec<Finish>, (usize, SimError)> {
    let mut run = BatchRun::new(ctrl, speed_divider, drives, inputs, traces)?;
    run.advance(usize::MAX, threads)?;
    Ok(run.finish())
}

/// Splits the drives into work items: LANES consecutive drives of one length, or one.
fn groups<'t, 'a>(
    lengths: &[usize],
    traces: Vec<&'t mut Trace<'a>>,
    states: Vec<&'t mut DriveState>,
) -> Vec<Item<'t, 'a>> {
    let mut items = Vec::new();
    let mut traces = traces.into_iter();
    let mut states = states.into_iter();
    let mut b = 0;
    while b < lengths.len() {
        let lockstep = lengths
            .get(b..b + LANES)
            .is_some_and(|g| g.iter().all(|&len| len == g[0]));
        let size = if lockstep { LANES } else { 1 };
        items.push((
            b,
            traces.by_ref().take(size).collect(),
            states.by_ref().take(size).collect(),
        ));
        b += size;
    }
    items
}
