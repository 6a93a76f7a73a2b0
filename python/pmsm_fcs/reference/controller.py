"""The reference controller: prediction model, delay compensation, stage cost and one
tree-expansion step, operation by operation as the core; the searches are in
:mod:`~pmsm_fcs.reference.search`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any, Optional

from .. import _core
from ..errors import ParameterError
from ..switching import nearest_zero_vector, transitions, voltages_ab
from .order import _best_index, _saturate_cost
from .params import (
    COSTS,
    DEFAULT_HORIZON,
    HORIZONS,
    IM_COSTS,
    INF,
    Decision,
    MotorParams,
    _check_state,
    _non_negative,
    _one_of,
    _positive,
)
from .search import _Searches
from .sincos import sin_cos
from .sphere import relative_gap
from .step import _Step


class Controller(_Searches):
    """FCS-MPC current controller in plain Python; see the compiled ``Controller``.

    Immutable after construction: :meth:`decide` keeps its intermediate values in local
    variables only, so one instance may be shared between threads like the compiled one.
    """

    def __init__(
        self,
        motor: Any,
        ts: float = 30e-6,
        strategy: str = _core.DEFAULT_STRATEGY,
        horizon: Optional[int] = None,
        lambda_sw: float = 0.0,
        im_cost: str = _core.DEFAULT_IM_COST,
        angle_offset: float = 0.0,
        cost: str = _core.DEFAULT_COST,
        node_budget: Optional[int] = None,
        beam_width: Optional[int] = None,
        relaxed_bound: bool = False,
    ) -> None:
        m = (
            motor
            if isinstance(motor, MotorParams)
            else MotorParams(
                **{
                    k: getattr(motor, k)
                    for k in ("rs", "ld", "lq", "psi_f", "p", "j", "b", "vdc", "i_max")
                }
            )
        )
        if strategy not in HORIZONS:
            raise ParameterError(
                f"strategy = {strategy!r} is not allowed: expected {_one_of(HORIZONS)}"
            )
        if im_cost not in IM_COSTS:
            raise ParameterError(
                f"im_cost = {im_cost!r} is not allowed: expected {_one_of(IM_COSTS)}"
            )
        if cost not in COSTS:
            raise ParameterError(f"cost = {cost!r} is not allowed: expected {_one_of(COSTS)}")
        lo, hi = HORIZONS[strategy]
        if horizon is None:
            horizon = DEFAULT_HORIZON[strategy]
        if not lo <= horizon <= hi:
            raise ParameterError(
                f"horizon = {horizon} is not allowed: expected {lo} to {hi} for strategy "
                f"'{strategy}'"
            )
        _positive("ts", ts)
        _non_negative("lambda_sw", lambda_sw)
        if not (0.0 <= angle_offset <= 1.0):
            raise ParameterError(
                f"angle_offset = {angle_offset!r} is not allowed: expected a finite fraction "
                "of a period in [0, 1]"
            )
        self.motor, self.ts, self.strategy, self.horizon = m, ts, strategy, horizon
        self.lambda_sw, self.im_cost, self.angle_offset = lambda_sw, im_cost, angle_offset
        if node_budget is None:
            node_budget = _core.DEFAULT_NODE_BUDGET
        if (
            isinstance(node_budget, bool)
            or not isinstance(node_budget, int)
            or not 9 * horizon <= node_budget <= _core.MAX_NODE_BUDGET
        ):
            raise ParameterError(
                f"node_budget = {node_budget!r} is not allowed: expected an integer of at "
                "least 9 x horizon (the warm start and the first dive) and at most 16777216 "
                "(MAX_NODE_BUDGET)"
            )
        self.cost, self.node_budget = cost, node_budget
        if beam_width is None:
            beam_width = _core.DEFAULT_BEAM_WIDTH
        if (
            isinstance(beam_width, bool)
            or not isinstance(beam_width, int)
            or not 0 <= beam_width <= _core.MAX_BEAM_WIDTH
        ):
            raise ParameterError(
                f"beam_width = {beam_width!r} is not allowed: expected an integer from 0 "
                "(no beam) to 64 (MAX_BEAM_WIDTH)"
            )
        self.beam_width = beam_width
        if not isinstance(relaxed_bound, bool):
            raise ParameterError(
                f"relaxed_bound = {relaxed_bound!r} is not allowed: expected True or False"
            )
        self.relaxed_bound = relaxed_bound
        self._l2 = cost == "l2"
        # Per-controller constants of eq. 4-5.
        g = ts / m.ld
        h = ts / m.lq
        self._a_d = 1.0 - m.rs * g
        self._a_q = 1.0 - m.rs * h
        self._lq_g = m.lq * g
        self._ld_h = m.ld * h
        self._psi_h = m.psi_f * h
        u = voltages_ab(m.vdc)
        self._g_u = [(g * ua, g * ub) for ua, ub in u]
        self._h_u = [(h * ua, h * ub) for ua, ub in u]

    # -- the model (spec §3) --------------------------------------------------------
    def _free(self, st: _Step, i_d: float, i_q: float) -> tuple[float, float]:
        """Eq. 4-5 with zero voltage at the decision's speed."""
        return (
            self._a_d * i_d + st.b_d * i_q,
            (st.c_q * i_d + self._a_q * i_q) - st.f_q,
        )

    def _input(self, j: int, c: float, s: float) -> tuple[float, float]:
        """``(G ud, H uq)`` of state j at an angle of cosine c, sine s (Park)."""
        gx, gy = self._g_u[j]
        hx, hy = self._h_u[j]
        return (gx * c + gy * s, hy * c - hx * s)

    def _expand(self, st: _Step, i, parent: int, level: int, counts: list[int]):
        """The eight children (current, stage cost, transitions) of one node."""
        fd, fq = self._free(st, *i)
        out = []
        for j in range(8):
            n = transitions(parent, j)
            ud, uq = st.inputs[level - 1][j]
            p = (fd + ud, fq + uq)
            out.append((p, self._stage(st, p, n), n))
            counts[level - 1] += 1
        return out

    def _stage(self, st: _Step, p: tuple[float, float], n: int) -> float:
        """Eq. 8-9 and 12-13, with absolute values in the limit test (spec §4); the error
        is ``|e_d| + |e_q|`` (l1) or ``e_d * e_d + e_q * e_q`` (l2)."""
        i_max = self.motor.i_max
        if abs(p[0]) <= i_max and abs(p[1]) <= i_max:
            e_d = st.ref[0] - p[0]
            e_q = st.ref[1] - p[1]
            g = _saturate_cost(e_d * e_d + e_q * e_q if self._l2 else abs(e_d) + abs(e_q))
        else:
            g = INF
        if self.lambda_sw != 0.0 and g != INF:
            g = _saturate_cost(g + self.lambda_sw * n)
        return g

    # -- one decision ---------------------------------------------------------------
    def decide(
        self,
        i_d: float,
        i_q: float,
        theta_e: float,
        w_e: float,
        i_d_ref: float,
        i_q_ref: float,
        applied: int,
        previous: Optional[Sequence[int]] = None,
    ) -> Decision:
        """One decision at sample instant k; see the compiled ``Controller.decide``
        (``previous``: sphere decoding's warm start, the previous decision's sequence)."""
        return self._decide(i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref, applied, previous)[0]

    def candidates(
        self,
        i_d: float,
        i_q: float,
        theta_e: float,
        w_e: float,
        i_d_ref: float,
        i_q_ref: float,
        applied: int,
    ) -> list[tuple[tuple[float, float], float, int]]:
        """The eight level-1 candidates of a decision: (predicted current, stage cost,
        leg transitions from ``applied``), in state order. For readers and tests."""
        level1 = self._decide(i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref, applied)[1]
        return level1 if level1 is not None else []

    def _decide(self, i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref, applied, previous=None):
        """The decision and its level-1 candidates (None for a fault)."""
        _check_state("applied", applied)
        if previous is not None:
            previous = list(previous)
            for k, u in enumerate(previous):
                _check_state(f"previous[{k}]", u)
        values = (i_d, i_q, theta_e, w_e, i_d_ref, i_q_ref)
        if not all(math.isfinite(v) for v in values):
            zero = nearest_zero_vector(applied)
            fault = Decision(zero, INF, (0,) * self.horizon, False, True, (zero,), False, INF, 0.0)
            return fault, None
        sin_t, cos_t = sin_cos(theta_e)
        # Step n rotated with theta_e + (n + offset) w_e Ts, by successive rotations.
        delta = w_e * self.ts
        sd, cd = sin_cos(delta)
        d1 = (1.0 + self.angle_offset) * delta
        s1, c1 = sin_cos(d1)
        c = cos_t * c1 - sin_t * s1
        s = sin_t * c1 + cos_t * s1
        inputs = []
        for n in range(self.horizon):
            if n > 0:
                c, s = c * cd - s * sd, s * cd + c * sd
            inputs.append([self._input(j, c, s) for j in range(8)])
        st = _Step(
            self._lq_g * w_e, -(self._ld_h * w_e), self._psi_h * w_e, (i_d_ref, i_q_ref), inputs
        )
        # Delay compensation: u(k) rotated with theta_e(k) (spec §3).
        fd, fq = self._free(st, i_d, i_q)
        ud, uq = self._input(applied, cos_t, sin_t)
        i1 = (fd + ud, fq + uq)
        counts = [0] * self.horizon
        level1 = self._expand(st, i1, applied, 1, counts)
        if self.strategy == "sphere":
            out = self._decide_sphere(st, level1, applied, counts, previous)
            state, cost, seq, hit, lower = out
            d = self._finish(level1, state, cost, counts)
            if not d.limited:
                d = replace(d, sequence=seq)
            if hit:
                lb = cost if not lower < cost else lower
                d = replace(d, lower_bound=lb, gap=relative_gap(cost, lb))
            return replace(d, budget_hit=hit), level1
        if self.strategy == "single":
            keys = [(g, n, j) for j, (_, g, n) in enumerate(level1)]
            best = _best_index(keys)
            state, cost = best, level1[best][1]
        elif self.strategy == "full":
            state, cost = self._decide_full(st, level1, counts)
        elif self.strategy == "bnb":
            state, cost = self._decide_bnb(st, level1, counts)
        else:
            state, cost = self._decide_im(st, level1, applied, counts)
        return self._finish(level1, state, cost, counts), level1

    @staticmethod
    def _finish(level1, state: int, cost: float, counts: list[int]) -> Decision:
        limited = cost == INF
        if limited:
            # The smallest |i|^2, each prediction scaled by one power of two first (no
            # underflow or overflow in the squares; see search::fallback in the core).
            big = max((abs(x) for p, _, _ in level1 for x in p if math.isfinite(x)), default=0.0)
            e = math.frexp(big)[1] if big > 0.0 else 0
            keys = []
            for j, (p, _, n) in enumerate(level1):
                if math.isfinite(p[0]) and math.isfinite(p[1]):
                    a, b = math.ldexp(p[0], -e), math.ldexp(p[1], -e)
                    norm = a * a + b * b
                else:
                    norm = INF
                keys.append((norm, n, j))
            state = _best_index(keys)
        return Decision(state, cost, tuple(counts), limited, False, (state,), False, cost, 0.0)
