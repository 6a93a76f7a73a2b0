//! `Controller` and `Decision`: one FCS-MPC decision per call (spec §3-5).

use crate::args;
use crate::batch;
use crate::errors::{parameter, to_py, ArgumentTypeError};
use crate::params::MotorParams;
use pmsm_fcs_core as core_;
use pmsm_fcs_core::{ControllerConfig, ImCost, Measurement, Strategy};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// The outcome of one decision (state numbering and timing: docs/conventions.md).
///
/// Attributes
/// ----------
/// state : int
///     The switching state to apply from the next period on (0..7, spec §2 order).
/// cost : float
///     The objective the strategy minimised at that state (``inf`` when ``limited`` or
///     ``fault``).
/// evaluations : tuple of int
///     Model predictions plus stage costs made at each level, counted as they were made.
/// limited : bool
///     Every candidate broke the current limit; the level-1 state with the smallest
///     predicted ``id**2 + iq**2`` was applied.
/// fault : bool
///     A measurement or reference was not finite; the nearest zero vector is returned and
///     nothing was evaluated.
/// sequence : tuple of int
///     The sequence whose first state is applied: sphere decoding's optimal sequence
///     (``horizon`` states; pass it as the next decision's ``previous`` for the warm
///     start), otherwise (and when ``limited`` or ``fault``) ``(state,)``.
/// budget_hit : bool
///     Sphere decoding stopped at its node budget and applied the best sequence found
///     (possibly not the optimum). Always False for the other strategies.
/// lower_bound : float
///     A lower bound on the optimum of the objective: ``cost`` when the search finished,
///     else the least bound of any node left unexplored when the budget stopped it; so
///     ``lower_bound <= optimum <= cost``.
/// gap : float
///     ``(cost - lower_bound) / cost``: 0 when the decision is proven optimal, ``inf`` when
///     the budget stopped the search before any feasible sequence was found.
#[pyclass(frozen, module = "pmsm_fcs")]
pub struct Decision {
    #[pyo3(get)]
    state: u8,
    #[pyo3(get)]
    cost: f64,
    evaluations: Vec<u32>,
    #[pyo3(get)]
    limited: bool,
    #[pyo3(get)]
    fault: bool,
    sequence: Vec<u8>,
    #[pyo3(get)]
    budget_hit: bool,
    #[pyo3(get)]
    lower_bound: f64,
    #[pyo3(get)]
    gap: f64,
}

impl From<core_::Outcome> for Decision {
    fn from(o: core_::Outcome) -> Self {
        let d = o.decision;
        Self {
            state: d.state,
            cost: d.cost,
            evaluations: d.evaluations[..d.horizon as usize].to_vec(),
            limited: d.limited,
            fault: d.fault,
            sequence: o.sequence().to_vec(),
            budget_hit: o.budget_hit,
            lower_bound: d.lower_bound,
            gap: d.gap,
        }
    }
}

#[pymethods]
impl Decision {
    #[getter]
    fn evaluations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.evaluations)
    }

    #[getter]
    fn sequence<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.sequence)
    }

    /// Leg states ``(a, b, c)`` of ``state`` (1: upper switch on), from the core's table
    /// (spec §2; docs/conventions.md).
    #[getter]
    fn legs(&self) -> (u8, u8, u8) {
        let [a, b, c] = core_::switching::STATES[self.state as usize];
        (a, b, c)
    }

    /// Evaluations summed over the levels.
    #[getter]
    fn total_evaluations(&self) -> u32 {
        self.evaluations.iter().sum()
    }

    fn __repr__(&self) -> String {
        let ev: Vec<String> = self.evaluations.iter().map(|e| e.to_string()).collect();
        let ev = if ev.len() == 1 {
            format!("({},)", ev[0])
        } else {
            format!("({})", ev.join(", "))
        };
        let py_bool = |b: bool| if b { "True" } else { "False" };
        let mut s = format!(
            "Decision(state={}, cost={:?}, evaluations={}, limited={}, fault={}",
            self.state,
            self.cost,
            ev,
            py_bool(self.limited),
            py_bool(self.fault),
        );
        if self.sequence.len() > 1 {
            let seq: Vec<String> = self.sequence.iter().map(|e| e.to_string()).collect();
            s.push_str(&format!(
                ", sequence=({}), budget_hit={}",
                seq.join(", "),
                py_bool(self.budget_hit)
            ));
        }
        s.push(')');
        s
    }
}

/// FCS-MPC current controller (single-step, full N-step enumeration, the paper's IM
/// search, branch and bound, or sphere decoding), implemented in Rust.
///
/// Units, frames, the state numbering and the timing (``u(k)`` applied during
/// ``[k, k+1)``, the delay compensation, ``w_e`` in electrical rad/s) are those of
/// docs/conventions.md; read it before wiring the controller to your own plant.
///
/// Parameters
/// ----------
/// motor : MotorParams
///     The controller's model of the motor (may differ from the simulated plant's).
/// ts : float
///     Control period [s] (default 30 us).
/// strategy : {"single", "full", "im", "bnb", "sphere"}
///     Search strategy (spec §5; "bnb": branch and bound, exactly the decision of "full"
///     with fewer evaluations; "sphere": sphere decoding, the same decision again up to
///     horizon 10, warm-started with ``previous``, within ``node_budget``). Default "im".
///     The names, horizon ranges and defaults are ``_core.STRATEGIES``.
/// horizon : int, optional
///     Prediction horizon, in the strategy's range of ``_core.STRATEGIES`` (single 1;
///     full 1 to 4; im 2 to 4; bnb 1 to 6; sphere 1 to 10); default from the same table.
/// lambda_sw : float
///     Weight of the switching effort per leg transition (default 0, the paper's cost).
/// im_cost : {"terminal", "accumulated"}
///     What the IM decision compares at the last level (default "terminal", eq. 19-21).
/// angle_offset : float
///     Extra fraction of a period in the rotation angle of each horizon step, in [0, 1].
/// node_budget : int, optional
///     Sphere decoding's node budget in stage-cost evaluations per decision (default
///     ``_core.DEFAULT_NODE_BUDGET``; at least ``9 * horizon``, at most
///     ``_core.MAX_NODE_BUDGET`` = 2**24): past it the best sequence found is applied and
///     the decision has ``budget_hit``, ``lower_bound`` and ``gap``. The others ignore it.
/// beam_width : int, optional
///     Sphere decoding's beam: the nodes kept per level by a beam search whose best
///     sequence is the search's first radius (0: no beam; default
///     ``_core.DEFAULT_BEAM_WIDTH``; at most ``_core.MAX_BEAM_WIDTH`` = 64). Its work,
///     at most ``8 * beam_width * (horizon - 1)`` evaluations, counts in ``node_budget``;
///     it is skipped when that and the first dive do not fit. The others ignore it.
/// relaxed_bound : bool
///     Sphere decoding with Geyer and Quevedo's bound as well (the relaxed problem's
///     cost-to-go, spec "Sphere decoding: bounds and certificate"), where it applies
///     (``cost="l2"``, ``lambda_sw > 0``). Default False: it saves evaluations, not time
///     (docs/sphere-decoding.md). The others ignore it.
/// cost : {"l1", "l2"}
///     The error measure of the stage cost (spec §4): ``"l1"``, the paper's
///     ``|id* - id| + |iq* - iq|`` (default), or ``"l2"``, the squared error
///     ``(id* - id)**2 + (iq* - iq)**2`` (Geyer and Quevedo); either plus ``lambda_sw`` per
///     leg transition, with the same current limit.
///
/// The controller holds no state between decisions, so it may be shared between threads.
///
/// References
/// ----------
/// Paper eq. 4-9 (model, delay compensation, cost), 10-13 (N-step), 14-21 (IM).
#[pyclass(frozen, module = "pmsm_fcs")]
pub struct Controller {
    inner: core_::Controller,
}

/// `'a', 'b' or 'c'`: the allowed names of an option, for error messages.
pub fn one_of(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        Some((last, _)) => last.clone(),
        None => String::new(),
    }
}

fn relaxed_bound_arg(obj: &Bound<'_, PyAny>) -> PyResult<bool> {
    args::flag(obj, "relaxed_bound")
}

fn strategy_names() -> Vec<&'static str> {
    Strategy::ALL.iter().map(|s| s.name()).collect()
}

fn cost_names() -> Vec<&'static str> {
    core_::Cost::ALL.iter().map(|c| c.name()).collect()
}

fn im_cost_names() -> Vec<&'static str> {
    ImCost::ALL.iter().map(|c| c.name()).collect()
}

/// An option given by name: a `str` among `names`, or an error naming `name`.
pub fn option<T>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    names: &[&str],
    from_name: impl Fn(&str) -> Option<T>,
) -> PyResult<T> {
    let allowed = one_of(names);
    let text = args::text(obj, name, &allowed)?;
    from_name(&text).ok_or_else(|| parameter(name, format!("{text:?}"), &allowed))
}

fn strategy_arg(obj: &Bound<'_, PyAny>) -> PyResult<Strategy> {
    option(obj, "strategy", &strategy_names(), Strategy::from_name)
}

fn im_cost_arg(obj: &Bound<'_, PyAny>) -> PyResult<ImCost> {
    option(obj, "im_cost", &im_cost_names(), ImCost::from_name)
}

fn cost_arg(obj: &Bound<'_, PyAny>) -> PyResult<core_::Cost> {
    option(obj, "cost", &cost_names(), core_::Cost::from_name)
}

/// Exports the core's strategy table (the one definition, `Strategy::ALL` and its
/// methods) and the cost options: `STRATEGIES` (a read-only mapping name -> (min horizon,
/// max horizon, default horizon), in the core's order), `COSTS`, `IM_COSTS` (tuples of
/// names, the default first), `DEFAULT_STRATEGY`, `DEFAULT_COST`, `DEFAULT_IM_COST`.
pub fn register_tables(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let table = pyo3::types::PyDict::new(py);
    for s in Strategy::ALL {
        let (lo, hi) = s.horizon_range();
        table.set_item(s.name(), (lo, hi, s.default_horizon()))?;
    }
    let proxy = py
        .import("types")?
        .getattr("MappingProxyType")?
        .call1((table,))?;
    m.add("STRATEGIES", proxy)?;
    m.add("COSTS", PyTuple::new(py, cost_names())?)?;
    m.add("IM_COSTS", PyTuple::new(py, im_cost_names())?)?;
    m.add("DEFAULT_STRATEGY", Strategy::DEFAULT.name())?;
    m.add("DEFAULT_COST", core_::Cost::DEFAULT.name())?;
    m.add("DEFAULT_IM_COST", ImCost::DEFAULT.name())?;
    m.add("DEFAULT_NODE_BUDGET", core_::DEFAULT_NODE_BUDGET)?;
    m.add("MAX_NODE_BUDGET", core_::MAX_NODE_BUDGET)?;
    m.add("DEFAULT_BEAM_WIDTH", core_::DEFAULT_BEAM_WIDTH)?;
    m.add("MAX_BEAM_WIDTH", core_::MAX_BEAM_WIDTH)?;
    Ok(())
}

/// The measurement of one decision from its seven Python arguments (the names of
/// `decide`), each checked: real numbers (not bools, not too large for a float64) and a
/// switching state.
pub fn measurement(
    floats: [&Bound<'_, PyAny>; 6],
    applied: &Bound<'_, PyAny>,
) -> PyResult<Measurement> {
    Ok(Measurement {
        applied: args::state(applied, "applied")?,
        ..reals(floats)?
    })
}

/// The six real numbers of a measurement (`i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref`,
/// checked and named as in `decide`), with `applied` = 0: what a modulated controller's
/// step reads.
pub fn reals(floats: [&Bound<'_, PyAny>; 6]) -> PyResult<Measurement> {
    let [i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref] = floats;
    Ok(Measurement {
        i_d: args::real(i_d, "i_d")?,
        i_q: args::real(i_q, "i_q")?,
        theta_e: args::real(theta_e, "theta_e")?,
        w_e: args::real(w_e, "w_e")?,
        i_d_ref: args::real(i_d_ref, "i_d_ref")?,
        i_q_ref: args::real(i_q_ref, "i_q_ref")?,
        applied: 0,
    })
}

impl Controller {
    pub fn core(&self) -> &core_::Controller {
        &self.inner
    }
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(
        signature = (motor, ts=30e-6, strategy=Strategy::Im, horizon=None, lambda_sw=0.0, im_cost=ImCost::Terminal, angle_offset=0.0, cost=core_::Cost::L1, node_budget=None, beam_width=None, relaxed_bound=false),
        text_signature = "(motor, ts=30e-6, strategy=\"im\", horizon=None, lambda_sw=0.0, im_cost=\"terminal\", angle_offset=0.0, cost=\"l1\", node_budget=None, beam_width=None, relaxed_bound=False)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        motor: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = args::ts)] ts: f64,
        #[pyo3(from_py_with = strategy_arg)] strategy: Strategy,
        horizon: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = args::lambda_sw)] lambda_sw: f64,
        #[pyo3(from_py_with = im_cost_arg)] im_cost: ImCost,
        #[pyo3(from_py_with = args::angle_offset)] angle_offset: f64,
        #[pyo3(from_py_with = cost_arg)] cost: core_::Cost,
        node_budget: Option<&Bound<'_, PyAny>>,
        beam_width: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = relaxed_bound_arg)] relaxed_bound: bool,
    ) -> PyResult<Self> {
        let motor = MotorParams::from_any(motor)?;
        let (min, max) = strategy.horizon_range();
        let horizon = args::int_in_or(
            horizon,
            strategy.default_horizon() as i64,
            "horizon",
            (min as i64, max as i64),
            &format!("{min} to {max} for strategy '{}'", strategy.name()),
        )? as usize;
        let node_budget = args::int_in_or(
            node_budget,
            core_::DEFAULT_NODE_BUDGET as i64,
            "node_budget",
            (0, core_::MAX_NODE_BUDGET as i64),
            "an integer of at least 9 x horizon, at most 2**24 (MAX_NODE_BUDGET)",
        )? as u32;
        let beam_width = args::int_in_or(
            beam_width,
            core_::DEFAULT_BEAM_WIDTH as i64,
            "beam_width",
            (0, core_::MAX_BEAM_WIDTH as i64),
            "an integer from 0 (no beam) to 64 (MAX_BEAM_WIDTH)",
        )? as u32;
        let config = ControllerConfig {
            ts,
            strategy,
            horizon,
            lambda_sw,
            im_cost,
            cost,
            angle_offset,
            node_budget,
            beam_width,
            relaxed_bound,
        };
        let inner = core_::Controller::new(motor, config).map_err(to_py)?;
        Ok(Self { inner })
    }

    /// One decision at sample instant k.
    ///
    /// Parameters
    /// ----------
    /// i_d, i_q : float
    ///     Measured dq currents at k [A].
    /// theta_e, w_e : float
    ///     Electrical angle [rad] and speed [rad/s] at k.
    /// i_d_ref, i_q_ref : float
    ///     Current references [A].
    /// applied : int
    ///     ``u(k)``, the state chosen at k-1 and applied during [k, k+1).
    /// previous : sequence of int, optional
    ///     Sphere decoding's warm start: the ``sequence`` of the previous decision (its
    ///     first state is ``u(k)``); the decoder shifts it by one step and repeats its
    ///     last state. The controller keeps nothing between calls: the caller feeds the
    ///     sequence back. Ignored by the other strategies; fewer than two states: no warm
    ///     start. The decision is the same with or without it (unless the budget is hit).
    ///
    /// Returns
    /// -------
    /// Decision
    #[pyo3(signature = (i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref, applied, previous=None))]
    #[allow(clippy::too_many_arguments)]
    fn decide(
        &self,
        i_d: &Bound<'_, PyAny>,
        i_q: &Bound<'_, PyAny>,
        theta_e: &Bound<'_, PyAny>,
        w_e: &Bound<'_, PyAny>,
        i_d_ref: &Bound<'_, PyAny>,
        i_q_ref: &Bound<'_, PyAny>,
        applied: &Bound<'_, PyAny>,
        previous: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Decision> {
        let m = measurement([i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref], applied)?;
        let mut prev = [0u8; core_::MAX_HORIZON + 1];
        let prev = match previous {
            None => &prev[..0],
            Some(p) => {
                let wrong = || {
                    ArgumentTypeError::new_err(format!(
                        "previous = {} is not allowed: expected a sequence of switching \
                         states (integers in 0..=7), or None",
                        args::shown(p)
                    ))
                };
                if p.is_instance_of::<pyo3::types::PyString>() {
                    return Err(wrong());
                }
                // Only the first horizon + 1 entries can matter (the shift drops one);
                // every entry is checked.
                let mut n = 0;
                for (k, v) in p.try_iter().map_err(|_| wrong())?.enumerate() {
                    let u = args::state(&v?, &format!("previous[{k}]"))?;
                    if k < prev.len() {
                        prev[k] = u;
                        n = k + 1;
                    }
                }
                &prev[..n]
            }
        };
        Ok(self.inner.decide_with(&m, prev).map_err(to_py)?.into())
    }

    /// Decisions for arrays of measurements, looped in Rust with the GIL released.
    ///
    /// All seven arguments are 1-D C-contiguous arrays of one length (float64; ``applied``
    /// of any integer dtype). Returns the states as a ``uint8`` array, or with
    /// ``details=True`` a dict of arrays ``state``, ``cost``, ``evaluations`` (batch x
    /// horizon), ``limited``, ``fault``, and for sphere decoding ``sequence`` (batch x
    /// horizon) and ``budget_hit``. ``previous``: sphere decoding's warm starts, a 2-D
    /// uint8 array with one row per decision (the previous ``sequence`` of each drive).
    ///
    /// The arrays are read in place (a misaligned view is an ``ArrayTypeError``: copy it
    /// with ``numpy.require(a, requirements='CA')``) and the outputs are allocated before
    /// the first decision: a batch that does not fit raises ``MemoryError`` at once. Signals
    /// are checked about every 50 ms: Ctrl-C raises ``KeyboardInterrupt`` and nothing is
    /// returned.
    #[pyo3(signature = (i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref, applied, details=false, previous=None))]
    #[allow(clippy::too_many_arguments)]
    fn decide_batch<'py>(
        &self,
        py: Python<'py>,
        i_d: &Bound<'py, PyAny>,
        i_q: &Bound<'py, PyAny>,
        theta_e: &Bound<'py, PyAny>,
        w_e: &Bound<'py, PyAny>,
        i_d_ref: &Bound<'py, PyAny>,
        i_q_ref: &Bound<'py, PyAny>,
        applied: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = args::details)] details: bool,
        previous: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let previous = previous.filter(|p| !p.is_none());
        batch::decide_batch(
            py,
            &self.inner,
            [i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref],
            applied,
            previous,
            details,
        )
    }

    #[getter]
    fn motor(&self) -> MotorParams {
        MotorParams {
            inner: *self.inner.motor(),
        }
    }
    #[getter]
    fn ts(&self) -> f64 {
        self.inner.config().ts
    }
    #[getter]
    fn strategy(&self) -> &'static str {
        self.inner.config().strategy.name()
    }
    #[getter]
    fn horizon(&self) -> usize {
        self.inner.config().horizon
    }
    #[getter]
    fn lambda_sw(&self) -> f64 {
        self.inner.config().lambda_sw
    }
    #[getter]
    fn im_cost(&self) -> &'static str {
        self.inner.config().im_cost.name()
    }
    /// The error measure of the stage cost: ``"l1"`` or ``"l2"``.
    #[getter]
    fn cost(&self) -> &'static str {
        self.inner.config().cost.name()
    }
    #[getter]
    fn node_budget(&self) -> u32 {
        self.inner.config().node_budget
    }
    /// Sphere decoding's beam width (0: no beam).
    #[getter]
    fn beam_width(&self) -> u32 {
        self.inner.config().beam_width
    }
    /// Whether sphere decoding also uses Geyer and Quevedo's bound (where it applies).
    #[getter]
    fn relaxed_bound(&self) -> bool {
        self.inner.config().relaxed_bound
    }
    #[getter]
    fn angle_offset(&self) -> f64 {
        self.inner.config().angle_offset
    }
    /// The vector level this controller's decisions use now (``pmsm_fcs.simd_level``,
    /// lowered to the widest its search is compiled for).
    #[getter]
    fn simd_level(&self) -> &'static str {
        self.inner.simd_level().name()
    }
    /// The levels this controller's search runs at on this CPU (``("baseline",)`` for
    /// searches compiled once: IM-3/4, bnb, sphere).
    #[getter]
    fn simd_levels(&self) -> Vec<&'static str> {
        let top = core_::simd::available().min(self.inner.simd_widest());
        core_::simd::Level::up_to(top).map(|l| l.name()).collect()
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        let mut s = format!(
            "Controller(strategy='{}', horizon={}, ts={:?}, lambda_sw={:?}",
            c.strategy.name(),
            c.horizon,
            c.ts,
            c.lambda_sw
        );
        if c.strategy == Strategy::Im {
            s.push_str(&format!(", im_cost='{}'", c.im_cost.name()));
        }
        if c.cost != core_::Cost::L1 {
            s.push_str(&format!(", cost='{}'", c.cost.name()));
        }
        if c.angle_offset != 0.0 {
            s.push_str(&format!(", angle_offset={:?}", c.angle_offset));
        }
        if c.relaxed_bound {
            s.push_str(", relaxed_bound=True");
        }
        s.push(')');
        s
    }
}
