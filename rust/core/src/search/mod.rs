//! The prediction tree and the strategies that search it (SPEC 4-5).
//!
//! Every strategy is built on one primitive, [`Tree::expand`]: predict the eight
//! children of a node and cost them, counting each evaluation as it is made.

mod full;
mod im;
mod single;

pub use full::decide_full;
pub use im::decide_im;
pub use single::decide_single;

use crate::cost::CostTerms;
use crate::model::{HorizonInputs, PredictionModel, SpeedTerms};
use crate::params::MAX_HORIZON;
use crate::switching::{transitions, N_STATES};
use nalgebra::Vector2;

/// One evaluated candidate: its predicted current, stage cost and leg transitions from
/// its parent's state.
#[derive(Clone, Copy, Debug)]
pub struct Child {
    pub i: Vector2<f64>,
    pub g: f64,
    pub transitions: u32,
}

/// The outcome of one decision (SPEC 5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// The state to apply from the next period on, 0..=7.
    pub state: u8,
    /// The objective the strategy minimised at the chosen state (single: stage cost;
    /// full: the best sequence's sum; im: the minimum found in the applied branch);
    /// `+inf` when `limited` or `fault`.
    pub cost: f64,
    /// Evaluations made at each level; entries past `horizon` are 0.
    pub evaluations: [u32; MAX_HORIZON],
    /// Number of levels (the horizon).
    pub horizon: u8,
    /// Every candidate broke the current limit: the level-1 state with the smallest
    /// predicted |i|^2 was applied instead (SPEC 4).
    pub limited: bool,
    /// A measurement or reference was not finite: nothing was evaluated and the zero
    /// vector with the fewest transitions from the applied state is returned.
    pub fault: bool,
}

impl Decision {
    /// Total evaluations over all levels.
    pub fn total_evaluations(&self) -> u32 {
        self.evaluations.iter().sum()
    }
}

/// Everything fixed during one decision: the model at the measured speed, the input
/// terms of each horizon step, and the cost terms.
pub struct Tree<'a> {
    pub model: &'a PredictionModel,
    pub speed: SpeedTerms,
    pub inputs: &'a HorizonInputs,
    pub cost: CostTerms,
}

/// Evaluation counts per level, incremented by the code that evaluates.
#[derive(Clone, Copy, Debug, Default)]
pub struct Counts(pub [u32; MAX_HORIZON]);

impl Tree<'_> {
    /// Predicts and costs the eight children of the node with current `i` and state
    /// `parent`, placed at horizon step `level` (1-based).
    #[inline(always)]
    pub fn expand(
        &self,
        i: Vector2<f64>,
        parent: usize,
        level: usize,
        counts: &mut Counts,
    ) -> [Child; N_STATES] {
        let free = self.model.free_response(&self.speed, i);
        let inputs = &self.inputs[level - 1];
        let mut out = [Child {
            i: free,
            g: 0.0,
            transitions: 0,
        }; N_STATES];
        for (j, child) in out.iter_mut().enumerate() {
            let n = transitions(parent, j);
            let i_next = free + inputs[j];
            *child = Child {
                i: i_next,
                g: self.cost.stage(i_next, n),
                transitions: n,
            };
            counts.0[level - 1] += 1;
        }
        out
    }
}

/// The candidate order of SPEC 4: lower cost, then fewer leg transitions from the
/// parent's state, then lower index. True when `a` comes before `b`.
#[inline(always)]
pub fn precedes(a: (f64, u32, usize), b: (f64, u32, usize)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && (a.1 < b.1 || (a.1 == b.1 && a.2 < b.2)))
}

/// The index of the first of `children` in the order of SPEC 4, ranked by `key`,
/// skipping the indices for which `skip` holds.
#[inline(always)]
pub fn best_index(
    children: &[Child; N_STATES],
    key: impl Fn(usize, &Child) -> f64,
    skip: impl Fn(usize) -> bool,
) -> usize {
    let mut best = usize::MAX;
    let mut best_key = (f64::INFINITY, u32::MAX, usize::MAX);
    for (j, c) in children.iter().enumerate() {
        if skip(j) {
            continue;
        }
        let k = (key(j, c), c.transitions, j);
        if best == usize::MAX || precedes(k, best_key) {
            best = j;
            best_key = k;
        }
    }
    best
}

/// The limit fallback (SPEC 4): the level-1 state with the smallest predicted
/// `id^2 + iq^2`, ties by the usual order. A NaN norm ranks as `+inf`.
pub fn fallback(level1: &[Child; N_STATES]) -> usize {
    best_index(
        level1,
        |_, c| {
            let n = c.i.x * c.i.x + c.i.y * c.i.y;
            if n.is_nan() {
                f64::INFINITY
            } else {
                n
            }
        },
        |_| false,
    )
}

/// Builds the decision, applying the limit fallback when the best objective is `+inf`.
pub fn finish(
    level1: &[Child; N_STATES],
    state: usize,
    cost: f64,
    counts: Counts,
    horizon: usize,
) -> Decision {
    let limited = cost == f64::INFINITY;
    Decision {
        state: if limited { fallback(level1) } else { state } as u8,
        cost,
        evaluations: counts.0,
        horizon: horizon as u8,
        limited,
        fault: false,
    }
}
