"""Sphere decoding's lower bound on the cost-to-go from the hexagon of voltages, operation
by operation as ``rust/core/src/search/bounds.rs`` (which derives it): the pair bound
``q_k(u)`` of two consecutive errors, half of it per step, and a dynamic programme over the
eight states that adds the switching term."""

from __future__ import annotations

import math

from ..switching import transitions
from .params import INF, MAX
from .step import _Step

#: ``1 - 2^-20``, ``2^-40``, ``1 - 2^-45``: the margins of the core (bounds.rs).
REL = 1.0 - 1.0 / 1048576.0
PERTURB = 1.0 / 1099511627776.0
NODE = 1.0 - 1.0 / 35184372088832.0
MAX_HORIZON = 10


def _min(a: float, b: float) -> float:
    return b if b < a else a


def _max(a: float, b: float) -> float:
    """``f64::max``: the other operand when one is NaN."""
    if a != a:
        return b
    if b != b:
        return a
    return b if b > a else a


class Tail:
    """``w[m - 1][u]``: the bound ``W_m(u)`` below a node in state u at step m."""

    __slots__ = ("w",)

    def __init__(self, w: list[list[float]]) -> None:
        self.w = w

    def node(self, acc: float, level: int, u: int) -> float:
        """``max(acc, (acc + W) (1 - 2^-45))``, at most the largest double unless ``acc``
        is ``inf``."""
        b = (acc + self.w[level - 1][u]) * NODE
        return _min(b, MAX) if b > acc else acc


def _none() -> Tail:
    return Tail([[0.0] * 8 for _ in range(MAX_HORIZON)])


def scale_of(ctrl, st: _Step) -> float:
    """The scale ``S`` of the rounding margins (``bounds::scale`` in the core)."""
    a11, a12, a21, a22 = ctrl._a_d, st.b_d, st.c_q, ctrl._a_q
    r = st.ref
    big = 0.0
    for step in st.inputs:
        for d, q in step:
            big = _max(_max(big, abs(d)), abs(q))
    norm_a = abs(a11) + abs(a12) + abs(a21) + abs(a22)
    return (1.0 + norm_a) * (ctrl.motor.i_max + abs(r[0]) + abs(r[1])) + abs(st.f_q) + big


def tail_of(ctrl, st: _Step) -> Tail:
    """The bound of one decision (``Tail::of`` in the core)."""
    horizon = ctrl.horizon
    a11, a12, a21, a22 = ctrl._a_d, st.b_d, st.c_q, ctrl._a_q
    r = st.ref
    f = ctrl._free(st, r[0], r[1])
    w = (r[0] - f[0], r[1] - f[1])
    scale = scale_of(ctrl, st)
    if not math.isfinite(scale * scale) or horizon < 3:
        return _none()
    pair = _pair_bound(a11, a12, a21, a22, ctrl._l2, scale)
    half = [[0.5 * pair(d - w[0], q - w[1]) for d, q in step] for step in st.inputs]
    lam = ctrl.lambda_sw

    def through(nxt: list[float], add: list[float]) -> list[float]:
        out = []
        for u in range(8):
            best = INF
            for j in range(8):
                sw = lam * transitions(u, j) if lam != 0.0 else 0.0
                best = _min(best, (sw + add[j]) + nxt[j])
            out.append(best)
        return out

    tail = _none()
    v = [0.0] * 8
    for m in range(horizon - 1, 0, -1):
        tail.w[m - 1] = through(v, [0.0] * 8)
        v = through(v, half[m])
    return tail


def _pair_bound(a11, a12, a21, a22, l2: bool, scale: float):
    """``q(b)`` less its margins (``PairBound`` in the core)."""
    s11 = 1.0 + (a11 * a11 + a12 * a12)
    s12 = a11 * a21 + a12 * a22
    s22 = 1.0 + (a21 * a21 + a22 * a22)
    col = _max(abs(a11) + abs(a21), abs(a12) + abs(a22))
    row = _max(abs(a11) + abs(a12), abs(a21) + abs(a22))
    det = s11 * s22 - s12 * s12
    inv_det = 1.0 / det if det != 0.0 else INF
    inv_norm = 1.0 / _max(1.0, math.sqrt(col * row))

    def at(bx: float, by: float) -> float:
        if l2:
            quad = (s22 * (bx * bx) - 2.0 * (s12 * (bx * by))) + s11 * (by * by)
            q = quad * inv_det
            q = q * REL - PERTURB * (q + scale * scale)
        else:
            norm = math.sqrt(bx * bx + by * by)
            q = ((norm - PERTURB * scale) * inv_norm) * REL
        return q if q > 0.0 and math.isfinite(q) else 0.0

    return at
