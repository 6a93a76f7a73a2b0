//! The inverter's legs inside a period (spec, "The edges plant"): gate signals in, the
//! pole voltages that result (with dead time) applied to the plant piece by piece.
//!
//! A period's command is a [`Gates`]: each leg's gate level from `t_k` on and the instants
//! inside the period where it toggles (none for an FCS state, two for a centre-aligned PWM
//! pulse). The pole voltage of a leg follows its gate, except that with a dead time `t_d`
//! both switches are open for `t_d` after each gate edge and the current flows through a
//! diode: a rising edge (0 -> 1) with the phase current `i_x > 0` keeps the pole at the
//! lower rail for `t_d`, a falling edge with `i_x < 0` keeps it at the upper rail; the other
//! edges commutate at once. So dead time shifts an edge by `t_d` or by nothing, by the sign
//! of the current at the gate edge; a pulse (or gap) shorter than `t_d` that would be
//! delayed past its own end vanishes, and an edge delayed past the period's end completes
//! in the next period ([`Legs::lag`]). Between pole edges the alpha-beta voltage is
//! constant, and [`Plant::step_gates`] integrates each such piece (exactly at held speed).

use crate::plant::{Plant, PlantState};
use crate::transforms::Rotation;
use pmsm_fcs_core::switching::STATES;

/// Toggles of one leg's gate inside a period, at most (a centre-aligned pulse has two).
pub const MAX_TOGGLES: usize = 2;

/// The gate signals of the three legs over one period `[t_k, t_k + ts)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gates {
    /// Each leg's gate level just after `t_k` (true: upper switch on).
    pub start: [bool; 3],
    /// `toggles[x][..count[x]]`: the instants after `t_k` [s], increasing and inside
    /// `(0, ts)`, where leg x's gate toggles.
    pub toggles: [[f64; MAX_TOGGLES]; 3],
    pub count: [u8; 3],
}

impl Gates {
    /// The switching state `state` (0..=7, taken mod 8) held over the period (FCS).
    pub fn state(state: u8) -> Self {
        let s = STATES[(state & 7) as usize];
        Self {
            start: [s[0] == 1, s[1] == 1, s[2] == 1],
            toggles: [[0.0; MAX_TOGGLES]; 3],
            count: [0; 3],
        }
    }

    /// The switching state of the levels at the period's start.
    pub fn start_state(&self) -> u8 {
        index(self.start)
    }

    /// One pulse per leg: leg x's gate is high on `[on_x, off_x)` of the period (as
    /// `pmsm_fcs_core::modulator::edges` gives them for centre-aligned PWM) and low
    /// elsewhere; `on <= 0` starts the period high, `off >= ts` ends it high, `on >= off`
    /// (or a NaN) is no pulse.
    pub fn pulses(pulses: [[f64; 2]; 3], ts: f64) -> Self {
        let mut g = Self::state(0);
        for (x, &[on, off]) in pulses.iter().enumerate() {
            let pulse = on < off; // false for a NaN too
            if !pulse || off <= 0.0 || on >= ts {
                continue;
            }
            g.start[x] = on <= 0.0;
            let inside = [on, off].into_iter().filter(|&t| t > 0.0 && t < ts);
            for (i, t) in inside.enumerate() {
                g.toggles[x][i] = t;
                g.count[x] += 1;
            }
        }
        g
    }
}

/// The legs between two periods: the gate levels at the end of the last period and, per
/// leg, the delayed pole edge still to come (dead time carried over a period's end).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Legs {
    pub gate: [bool; 3],
    /// `lag[x] > 0`: leg x's pole still holds the level opposite to `gate[x]` until `lag[x]`
    /// [s] after the period's start; 0: the pole is at `gate[x]`.
    pub lag: [f64; 3],
}

/// What a period did: its alpha-beta voltage averaged over the period [V] and the number
/// of pole edges (leg transitions) in it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Period {
    pub u_ab: [f64; 2],
    pub edges: u32,
}

/// The state index of a set of leg levels (0 for all low, 7 for all high).
fn index(levels: [bool; 3]) -> u8 {
    let want = levels.map(u8::from);
    STATES.iter().position(|s| *s == want).unwrap_or(0) as u8
}

/// Whether dead time delays a gate edge of leg x to `level` with the phase current `i_x`.
#[inline]
fn delayed(level: bool, i_x: f64) -> bool {
    (level && i_x > 0.0) || (!level && i_x < 0.0)
}

// The legs' arrays (gate, pole, pending, phases) are indexed by leg side by side.
#[allow(clippy::needless_range_loop)]
impl Plant {
    /// The switching state the poles hold over the whole period, when nothing happens
    /// after `t_k`: no toggles, no pending edge, no edge at `t_k` delayed by dead time
    /// (with the phase currents `phases` at `t_k`). Then [`Plant::step_gates`] is one
    /// piece of that state's voltage, which [`Plant::step`] integrates the same way.
    pub fn single_state(&self, legs: &Legs, gates: &Gates, phases: &[f64; 3]) -> Option<u8> {
        if gates.count.iter().any(|&c| c > 0) || legs.lag.iter().any(|&l| l > 0.0) {
            return None;
        }
        let dead = self.dead_time() > 0.0;
        for x in 0..3 {
            if dead && gates.start[x] != legs.gate[x] && delayed(gates.start[x], phases[x]) {
                return None;
            }
        }
        Some(index(gates.start))
    }

    /// The legs after a period of [`Plant::single_state`] `gates`, and the edges it has.
    pub fn single_legs(legs: &mut Legs, gates: &Gates) -> u32 {
        let edges = (0..3).filter(|&x| legs.gate[x] != gates.start[x]).count() as u32;
        *legs = Legs {
            gate: gates.start,
            lag: [0.0; 3],
        };
        edges
    }

    /// Advances `x` over one period of `gates`, the legs starting as `legs` (left as they
    /// end), the load `t_l` [N m] held: the pole edges of the module docs, each piece
    /// between them integrated with its alpha-beta voltage held (exactly at held speed,
    /// by RK4 with the plant's step length or shorter otherwise).
    ///
    /// With `fine` not empty it also records the alpha-beta current [A] at the `M =
    /// fine.len()` instants `t_k + j ts / M`, j = 0 .. M-1 (splitting the pieces there;
    /// that changes the end state's rounding, so the closed loop does not ask for it).
    pub fn step_gates(
        &self,
        x: &mut PlantState,
        legs: &mut Legs,
        gates: &Gates,
        t_l: f64,
        fine: &mut [[f64; 2]],
    ) -> Period {
        const NONE: f64 = f64::INFINITY;
        let ts = self.ts();
        let t_d = self.dead_time();
        let mut pole = [false; 3];
        let mut pending = [NONE; 3];
        for leg in 0..3 {
            let lagging = legs.lag[leg] > 0.0;
            pole[leg] = legs.gate[leg] != lagging;
            if lagging {
                pending[leg] = legs.lag[leg];
            }
        }
        let mut gate = legs.gate;
        // Gate edges in time order: the one at t_k where the level changes, then the toggles.
        let mut next = [0usize; 3];
        let edge_at = |leg: usize, i: usize| -> f64 {
            let at_start = usize::from(gates.start[leg] != legs.gate[leg]);
            if i < at_start {
                0.0
            } else if i - at_start < gates.count[leg] as usize {
                gates.toggles[leg][i - at_start]
            } else {
                NONE
            }
        };
        let level_after = |leg: usize, i: usize| -> bool {
            // The gate edge i of leg `leg` goes to the level after i + 1 toggles from the
            // level before the period.
            legs.gate[leg] != i.is_multiple_of(2)
        };
        let m = fine.len();
        let mut grid = 0usize;
        let mut out = Period::default();
        let mut sum = [0.0; 2];
        let mut t = 0.0;
        let mut single = false;
        loop {
            let gate_next = (0..3).map(|l| edge_at(l, next[l])).fold(NONE, f64::min);
            let pole_next = pending.iter().copied().fold(NONE, f64::min);
            let grid_next = if grid < m {
                grid as f64 * ts / m as f64
            } else {
                NONE
            };
            let when = gate_next.min(pole_next).min(grid_next).min(ts);
            if when > t {
                let u = self.voltages()[index(pole) as usize];
                if t == 0.0 && when == ts {
                    out.u_ab = u;
                    self.step_voltage(x, u[0], u[1], t_l);
                    single = true;
                } else {
                    self.piece(x, u, when - t, t_l);
                    for (s, v) in sum.iter_mut().zip(u) {
                        *s += v * (when - t);
                    }
                }
                t = when;
            }
            if t >= ts {
                break;
            }
            for leg in 0..3 {
                if pending[leg] <= t {
                    pole[leg] = gate[leg];
                    pending[leg] = NONE;
                    out.edges += 1;
                }
            }
            let mut phases = None;
            for leg in 0..3 {
                if edge_at(leg, next[leg]) > t {
                    continue;
                }
                let level = level_after(leg, next[leg]);
                next[leg] += 1;
                gate[leg] = level;
                if pending[leg] != NONE {
                    // Back before the delayed edge came: the pulse (or gap) vanishes.
                    pending[leg] = NONE;
                    continue;
                }
                if t_d > 0.0 {
                    let i = *phases
                        .get_or_insert_with(|| Rotation::new(x.theta_e).dq_to_abc(x.i_d, x.i_q));
                    if delayed(level, i[leg]) {
                        pending[leg] = t + t_d;
                        continue;
                    }
                }
                pole[leg] = level;
                out.edges += 1;
            }
            if grid < m && grid_next <= t {
                let (i_a, i_b) = Rotation::new(x.theta_e).dq_to_ab(x.i_d, x.i_q);
                fine[grid] = [i_a, i_b];
                grid += 1;
            }
        }
        if !single {
            self.wrap(x);
            out.u_ab = sum.map(|s| s / ts);
        }
        for leg in 0..3 {
            // A delayed edge at or after the period's end completes in the next one.
            if pending[leg] <= ts {
                out.edges += 1;
                legs.lag[leg] = 0.0;
            } else if pending[leg] != NONE {
                legs.lag[leg] = pending[leg] - ts;
            } else {
                legs.lag[leg] = 0.0;
            }
        }
        legs.gate = gate;
        out
    }
}
