//! Motor and controller parameters (spec §1), their validation, and the error type.

use core::fmt;

/// Longest prediction horizon any strategy accepts (sphere decoding's; the others stop
/// earlier, see [`Strategy::horizon_range`]).
pub const MAX_HORIZON: usize = 10;

/// The default node budget of sphere decoding, in stage-cost evaluations per decision
/// ([`ControllerConfig::node_budget`]). Measured with `pmsm-fcs bench` on this project's
/// closed-loop states (portable SSE2 build): about 6 ns per evaluation at horizon 10
/// (sorting and descending included), so 4000 evaluations bound a decision at about
/// 25 us, inside the 30 us period.
pub const DEFAULT_NODE_BUDGET: u32 = 4_000;

/// The largest node budget a controller accepts, `2^24` evaluations: a bounded worst case
/// for any configuration (about 0.1 s per decision at horizon 10), so that a batch call
/// cannot hold a caller (or Ctrl-C) for seconds per decision. Enough for the exact search
/// on every closed-loop state measured (`pmsm-fcs bench --sphere-table`).
pub const MAX_NODE_BUDGET: u32 = 1 << 24;

/// The default beam width of sphere decoding ([`ControllerConfig::beam_width`]): no beam
/// (measured in docs/sphere-decoding.md, "The beam").
pub const DEFAULT_BEAM_WIDTH: u32 = 0;

/// The largest beam width a controller accepts ([`ControllerConfig::beam_width`]).
pub const MAX_BEAM_WIDTH: usize = 64;

/// Parameters of a PMSM and its inverter, SI units (paper eq. 1-3, Table 1).
///
/// The controller gets its own copy (its model of the motor), separate from the plant's,
/// so that parameter mismatch can be studied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorParams {
    /// Stator resistance `R_s` [ohm].
    pub rs: f64,
    /// d-axis inductance `L_d` [H].
    pub ld: f64,
    /// q-axis inductance `L_q` [H].
    pub lq: f64,
    /// Permanent-magnet flux linkage `psi_f` [Wb].
    pub psi_f: f64,
    /// Pole pairs `p`.
    pub p: u32,
    /// Rotor inertia `J` [kg m^2].
    pub j: f64,
    /// Viscous friction `B` [N m s].
    pub b: f64,
    /// DC-link voltage `V_dc` [V].
    pub vdc: f64,
    /// Current limit `i_max` on |i_d| and |i_q| [A] (paper eq. 9).
    pub i_max: f64,
}

impl MotorParams {
    /// The paper's motor (Table 1) with our defaults `B = 0`, `i_max = 10 A`.
    pub const fn paper() -> Self {
        Self {
            rs: 1.3,
            ld: 8.5e-3,
            lq: 8.5e-3,
            psi_f: 0.175,
            p: 4,
            j: 0.008,
            b: 0.0,
            vdc: 311.0,
            i_max: 10.0,
        }
    }

    /// Checks that every parameter is finite and physical.
    pub fn validate(&self) -> Result<(), Error> {
        positive("rs", self.rs)?;
        positive("ld", self.ld)?;
        positive("lq", self.lq)?;
        positive("psi_f", self.psi_f)?;
        if self.p == 0 {
            return Err(Error::parameter("p", 0.0, "a positive integer"));
        }
        positive("j", self.j)?;
        non_negative("b", self.b)?;
        positive("vdc", self.vdc)?;
        positive("i_max", self.i_max)?;
        Ok(())
    }

    /// `k = 2 J / (3 p psi_f)`: the current per unit of mechanical acceleration
    /// (paper eq. 22, 24).
    pub fn k_inertia(&self) -> f64 {
        2.0 * self.j / (3.0 * self.p as f64 * self.psi_f)
    }
}

/// The search strategies of spec §5.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    /// One-step prediction of the 8 states (paper eq. 6-9).
    Single,
    /// Exhaustive enumeration of the 8^N sequences (paper eq. 10-13).
    Full,
    /// The paper's improved multi-step search (eq. 14-21).
    Im,
    /// Branch and bound: exactly the decision of `Full`, for horizons up to 6.
    Bnb,
    /// Sphere decoding (Geyer and Quevedo 2014): the decision of `Full` (exact for either
    /// cost, meant for `Cost::L2`), warm-started from the previous optimal sequence, up to
    /// horizon 10, within a node budget (see `search::sphere`).
    Sphere,
}

impl Strategy {
    /// Every strategy, in the order the tables list them (spec §5). This and the methods
    /// below are the one definition of the strategy table: names, horizon ranges and
    /// default horizons; the binding exports it (`_core.STRATEGIES`) and the Python
    /// reference, the bench, the CLI and the tests read it from there.
    pub const ALL: [Strategy; 5] = [
        Strategy::Single,
        Strategy::Full,
        Strategy::Im,
        Strategy::Bnb,
        Strategy::Sphere,
    ];

    /// The strategy used when none is given: the paper's IM search.
    pub const DEFAULT: Strategy = Strategy::Im;

    /// The name used at the Python surface.
    pub const fn name(self) -> &'static str {
        match self {
            Strategy::Single => "single",
            Strategy::Full => "full",
            Strategy::Im => "im",
            Strategy::Bnb => "bnb",
            Strategy::Sphere => "sphere",
        }
    }

    /// Parses a name as given at the Python surface.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "single" => Some(Strategy::Single),
            "full" => Some(Strategy::Full),
            "im" => Some(Strategy::Im),
            "bnb" => Some(Strategy::Bnb),
            "sphere" => Some(Strategy::Sphere),
            _ => None,
        }
    }

    /// The horizons this strategy accepts, inclusive.
    pub const fn horizon_range(self) -> (usize, usize) {
        match self {
            Strategy::Single => (1, 1),
            Strategy::Full => (1, 4),
            Strategy::Im => (2, 4),
            Strategy::Bnb => (1, 6),
            Strategy::Sphere => (1, MAX_HORIZON),
        }
    }

    /// The horizon used when none is given.
    pub const fn default_horizon(self) -> usize {
        match self {
            Strategy::Single => 1,
            Strategy::Full | Strategy::Im => 2,
            Strategy::Bnb => 3,
            Strategy::Sphere => 5,
        }
    }
}

/// What the IM decision compares at the last level (spec §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImCost {
    /// The last level's stage cost only (paper eq. 19-21), the default.
    Terminal,
    /// The stage costs summed along the path from level 1.
    Accumulated,
}

impl ImCost {
    /// Both options, the default first.
    pub const ALL: [ImCost; 2] = [ImCost::Terminal, ImCost::Accumulated];
    pub const DEFAULT: ImCost = ImCost::Terminal;

    pub const fn name(self) -> &'static str {
        match self {
            ImCost::Terminal => "terminal",
            ImCost::Accumulated => "accumulated",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "terminal" => Some(ImCost::Terminal),
            "accumulated" => Some(ImCost::Accumulated),
            _ => None,
        }
    }
}

/// The error measure of the stage cost (spec §4), plus `lambda_sw` times the leg
/// transitions and the current limit either way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cost {
    /// `|id* - id| + |iq* - iq|`, the paper's (eq. 8, 12), the default.
    L1,
    /// `(id* - id)^2 + (iq* - iq)^2`, the squared error of Geyer and Quevedo (2014).
    L2,
}

impl Cost {
    /// Both options, the default first.
    pub const ALL: [Cost; 2] = [Cost::L1, Cost::L2];
    pub const DEFAULT: Cost = Cost::L1;

    pub const fn name(self) -> &'static str {
        match self {
            Cost::L1 => "l1",
            Cost::L2 => "l2",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "l1" => Some(Cost::L1),
            "l2" => Some(Cost::L2),
            _ => None,
        }
    }
}

/// How the controller searches, and its sample time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Sample (control) period `T_s` [s].
    pub ts: f64,
    pub strategy: Strategy,
    /// Prediction horizon N.
    pub horizon: usize,
    /// Weight of the switching effort (legs that change state), default 0 (spec §4).
    pub lambda_sw: f64,
    pub im_cost: ImCost,
    /// The error measure of the stage cost (spec §4), default [`Cost::L1`].
    pub cost: Cost,
    /// Extra fraction of a period added to the rotation angle of each horizon step
    /// (spec §3), in [0, 1]; default 0.
    pub angle_offset: f64,
    /// Sphere decoding's node budget: the stage-cost evaluations one decision may make
    /// before it stops and applies the best sequence found (flagged); at least
    /// `9 * horizon`, so that the warm start and the first dive always fit, and at most
    /// [`MAX_NODE_BUDGET`]. Only `Sphere` reads it; default [`DEFAULT_NODE_BUDGET`].
    pub node_budget: u32,
    /// Sphere decoding's beam: the nodes per level of the beam whose best sequence is a
    /// first radius of the search (spec, "Sphere decoding: beam"); 0 (no beam) to
    /// [`MAX_BEAM_WIDTH`]. It runs only when the budget leaves room for its
    /// most work, `8 beam_width (horizon - 1)`, and the first dive. Only `Sphere` reads it;
    /// default [`DEFAULT_BEAM_WIDTH`].
    pub beam_width: u32,
    /// Sphere decoding with Geyer and Quevedo's bound as well (spec, "Sphere decoding:
    /// bounds and certificate": the relaxed problem's cost-to-go), where it applies
    /// (`cost = l2`, `lambda_sw > 0`, its gate); elsewhere it changes nothing. It lowers the
    /// evaluations, not the time per decision (docs/sphere-decoding.md), so it is off by
    /// default. Only `Sphere` reads it.
    pub relaxed_bound: bool,
}

impl ControllerConfig {
    /// The paper's IM MPCC at horizon 2 with a 30 us period.
    pub const fn paper_im() -> Self {
        Self {
            ts: 30e-6,
            strategy: Strategy::Im,
            horizon: 2,
            lambda_sw: 0.0,
            im_cost: ImCost::Terminal,
            cost: Cost::L1,
            angle_offset: 0.0,
            node_budget: DEFAULT_NODE_BUDGET,
            beam_width: DEFAULT_BEAM_WIDTH,
            relaxed_bound: false,
        }
    }

    pub fn validate(&self) -> Result<(), Error> {
        positive("ts", self.ts)?;
        let (min, max) = self.strategy.horizon_range();
        if self.horizon < min || self.horizon > max {
            return Err(Error::Horizon {
                strategy: self.strategy,
                horizon: self.horizon,
                min,
                max,
            });
        }
        non_negative("lambda_sw", self.lambda_sw)?;
        if (self.node_budget as usize) < 9 * self.horizon || self.node_budget > MAX_NODE_BUDGET {
            return Err(Error::parameter(
                "node_budget",
                self.node_budget as f64,
                "an integer of at least 9 x horizon (the warm start and the first dive) and \
                 at most 16777216 (MAX_NODE_BUDGET)",
            ));
        }
        if self.beam_width as usize > MAX_BEAM_WIDTH {
            return Err(Error::parameter(
                "beam_width",
                self.beam_width as f64,
                "an integer from 0 (no beam) to 64 (MAX_BEAM_WIDTH)",
            ));
        }
        if !(self.angle_offset >= 0.0 && self.angle_offset <= 1.0) {
            return Err(Error::parameter(
                "angle_offset",
                self.angle_offset,
                "a finite fraction of a period in [0, 1]",
            ));
        }
        Ok(())
    }
}

/// Everything that can be wrong with what a caller passes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// A real-valued parameter outside its allowed range.
    Parameter {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// A horizon the strategy does not accept.
    Horizon {
        strategy: Strategy,
        horizon: usize,
        min: usize,
        max: usize,
    },
    /// A switching-state index outside 0..=7.
    StateIndex { name: &'static str, value: i64 },
}

impl Error {
    pub const fn parameter(name: &'static str, value: f64, allowed: &'static str) -> Self {
        Error::Parameter {
            name,
            value,
            allowed,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Parameter {
                name,
                value,
                allowed,
            } => write!(f, "{name} = {value:?} is not allowed: expected {allowed}"),
            Error::Horizon {
                strategy,
                horizon,
                min,
                max,
            } => write!(
                f,
                "horizon = {horizon} is not allowed for strategy '{}': expected {min} to {max}",
                strategy.name()
            ),
            Error::StateIndex { name, value } => write!(
                f,
                "{name} = {value} is not a switching state: expected an integer in 0..=7"
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Error {}

pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), Error> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::parameter(name, value, "a finite number > 0"))
    }
}

pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<(), Error> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::parameter(name, value, "a finite number >= 0"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tables_are_consistent() {
        for s in Strategy::ALL {
            assert_eq!(Strategy::from_name(s.name()), Some(s));
            let (lo, hi) = s.horizon_range();
            assert!(1 <= lo && lo <= s.default_horizon() && s.default_horizon() <= hi);
            assert!(hi <= MAX_HORIZON);
        }
        for c in Cost::ALL {
            assert_eq!(Cost::from_name(c.name()), Some(c));
        }
        for c in ImCost::ALL {
            assert_eq!(ImCost::from_name(c.name()), Some(c));
        }
        assert_eq!(Strategy::from_name("mpc"), None);
    }
}
