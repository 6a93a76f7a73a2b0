//! B drives at once, in parallel over drives on `threads` OS threads.
//!
//! Each drive is an independent closed loop (its own plant, speed loop, inputs and trace)
//! sharing one controller, so drive b of a batch equals a lone [`simulate`] of drive b bit
//! for bit, whatever the number of threads. Consecutive drives of one length run in groups
//! of [`LANES`] in lock-step (their plants share one RK4 pass, see `rk4.rs`); the threads
//! take the next group from a shared queue, so no thread idles while work remains.
//!
//! [`simulate`]: crate::simulate

use crate::closed_loop::{check, run, Drive, Finish, Inputs, Trace};
use crate::SimError;
use pmsm_fcs_core::Controller;
use std::sync::Mutex;

/// Drives per lock-step group: enough independent RK4 chains to keep the floating-point
/// units busy; more lanes gain little, since the decisions run one at a time anyway.
pub const LANES: usize = 4;

/// A unit of work: the index of its first drive and the traces of its 1 or LANES drives.
type Item<'t, 'a> = (usize, Vec<&'t mut Trace<'a>>);

/// Runs `drives[b]` with `inputs[b]` into `traces[b]` for every b on up to `threads`
/// threads (at least one; never more than there are groups of drives).
///
/// # Errors
/// The error of the lowest-numbered drive with a bad input, with its index. Every drive
/// is checked before any starts, so on error nothing was simulated.
pub fn simulate_batch(
    ctrl: &Controller,
    speed_divider: usize,
    drives: &[Drive],
    inputs: &[Inputs<'_>],
    mut traces: Vec<Trace<'_>>,
    threads: usize,
) -> Result<Vec<Finish>, (usize, SimError)> {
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
    if speed_divider == 0 {
        let e = pmsm_fcs_core::Error::parameter("speed_divider", 0.0, "an integer >= 1");
        return Err((0, SimError::Core(e)));
    }
    let mut lengths = Vec::with_capacity(n);
    for b in 0..n {
        lengths.push(check(&drives[b], &inputs[b], &traces[b]).map_err(|e| (b, e))?);
    }
    let queue = Mutex::new(groups(&lengths, traces.iter_mut().collect()).into_iter());
    let work = || {
        let mut done = Vec::new();
        loop {
            // The lock is held only to take the next group, never while simulating.
            let next = queue.lock().map(|mut q| q.next());
            let Ok(Some((start, group))) = next else {
                return done;
            };
            let d = &drives[start..start + group.len()];
            let i = &inputs[start..start + group.len()];
            match <[&mut Trace<'_>; LANES]>::try_from(group) {
                Ok(t) => {
                    let finish = run::<LANES>(
                        ctrl,
                        speed_divider,
                        core::array::from_fn(|l| d[l]),
                        core::array::from_fn(|l| &i[l]),
                        t,
                    );
                    done.extend(finish.into_iter().enumerate().map(|(l, f)| (start + l, f)));
                }
                Err(group) => {
                    for (l, t) in group.into_iter().enumerate() {
                        let [f] = run::<1>(ctrl, speed_divider, [d[l]], [&i[l]], [t]);
                        done.push((start + l, f));
                    }
                }
            }
        }
    };
    let threads = threads.clamp(1, n.div_ceil(LANES));
    let mut results: Vec<(usize, Finish)> = if threads == 1 {
        work()
    } else {
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..threads).map(|_| s.spawn(work)).collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().unwrap_or_default())
                .collect()
        })
    };
    results.sort_by_key(|(b, _)| *b);
    if let Some(missing) = (0..n).find(|&b| results.get(b).map(|r| r.0) != Some(b)) {
        // Only a panicking worker loses drives.
        return Err((missing, SimError::WorkerFailed));
    }
    Ok(results.into_iter().map(|(_, f)| f).collect())
}

/// Splits the drives into work items: LANES consecutive drives of one length, or one.
fn groups<'t, 'a>(lengths: &[usize], traces: Vec<&'t mut Trace<'a>>) -> Vec<Item<'t, 'a>> {
    let mut items = Vec::new();
    let mut traces = traces.into_iter();
    let mut b = 0;
    while b < lengths.len() {
        let lockstep = lengths
            .get(b..b + LANES)
            .is_some_and(|g| g.iter().all(|&len| len == g[0]));
        let size = if lockstep { LANES } else { 1 };
        items.push((b, traces.by_ref().take(size).collect()));
        b += size;
    }
    items
}
