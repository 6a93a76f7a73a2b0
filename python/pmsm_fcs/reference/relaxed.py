"""Geyer and Quevedo's bound for sphere decoding, operation by operation as
``rust/core/src/search/relaxed.rs`` (which derives it): the cost-to-go of the relaxed problem
(real leg states, no limit) after each step, a quadratic in the node's error and legs from a
backward Riccati recursion over 2 x 2 blocks, less a margin; for ``cost="l2"`` with
``lambda_sw > 0``.

References
----------
T. Geyer and D. E. Quevedo, "Multistep finite control set model predictive control for
power electronics", IEEE TPEL 29(12), 2014, Section IV (eq. 17-21).
"""

from __future__ import annotations

import math
from typing import Optional

from .bounds import scale_of
from .params import MAX
from .step import _Step

#: The Clarke coordinates ``(k, m)`` of each state's legs.
LEGS = ((0.0, 0.0), (1.0, 0.0), (0.5, 1.0), (-0.5, 1.0), (-1.0, 0.0), (-0.5, -1.0),
        (0.5, -1.0), (0.0, 0.0))  # fmt: skip
#: ``2^-20``, ``2^-40``, ``1 - 2^-45``, ``2^16``, ``2^10``: the margins and gates of the core.
REL = 1.0 / 1048576.0
PERTURB = 1.0 / 1099511627776.0
NODE = 1.0 - 1.0 / 35184372088832.0
COND = 65536.0
KAPPA = 1024.0


def _mul(a, b):
    return (
        (a[0][0] * b[0][0] + a[0][1] * b[1][0], a[0][0] * b[0][1] + a[0][1] * b[1][1]),
        (a[1][0] * b[0][0] + a[1][1] * b[1][0], a[1][0] * b[0][1] + a[1][1] * b[1][1]),
    )


def _tmul(a, b):
    return (
        (a[0][0] * b[0][0] + a[1][0] * b[1][0], a[0][0] * b[0][1] + a[1][0] * b[1][1]),
        (a[0][1] * b[0][0] + a[1][1] * b[1][0], a[0][1] * b[0][1] + a[1][1] * b[1][1]),
    )


def _mv(a, v):
    return (a[0][0] * v[0] + a[0][1] * v[1], a[1][0] * v[0] + a[1][1] * v[1])


def _tmv(a, v):
    return (a[0][0] * v[0] + a[1][0] * v[1], a[0][1] * v[0] + a[1][1] * v[1])


def _dot(u, v) -> float:
    return u[0] * v[0] + u[1] * v[1]


def _larger(a: float, b: float) -> float:
    return b if b > a else a


def _may_overflow(r, i_max: float, lam: float, horizon: int) -> bool:
    """``cost::may_overflow`` of the core for l2."""
    e_d, e_q = abs(r[0]) + i_max, abs(r[1]) + i_max
    stage = (e_d * e_d + e_q * e_q) + 3.0 * lam
    return stage * float(horizon) * (1.0 + 1.0 / 1048576.0) >= MAX


_ZERO = (((0.0, 0.0), (0.0, 0.0)),) * 3 + ((0.0, 0.0),) * 2 + (0.0, 0.0)


def _back(v, a, m, w, w1: float, w2: float, growth: float):
    """``Quad::back``: V_{j-1} from V_j = v through step j, or None (the gate)."""
    pee, pey, pyy, qe, qy, c, c_abs = v
    q = ((pee[0][0] + 1.0, pee[0][1]), (pee[1][0], pee[1][1] + 1.0))
    mq = _tmul(m, q)
    mqm = _mul(mq, m)
    mpey = _tmul(m, pey)
    z00 = ((mqm[0][0] - (mpey[0][0] + mpey[0][0])) + pyy[0][0]) + w1
    z01 = (mqm[0][1] - (mpey[0][1] + mpey[1][0])) + pyy[0][1]
    z11 = ((mqm[1][1] - (mpey[1][1] + mpey[1][1])) + pyy[1][1]) + w2
    det = z00 * z11 - z01 * z01
    if not det > 0.0 or not (z00 + z11) * growth <= COND * w2:
        return None
    inv = 1.0 / det
    zi = ((z11 * inv, -(z01 * inv)), (-(z01 * inv), z00 * inv))
    ll = (
        (pey[0][0] - mq[0][0], pey[1][0] - mq[0][1]),
        (pey[0][1] - mq[1][0], pey[1][1] - mq[1][1]),
    )
    mqe = _tmv(m, qe)
    lw = _mv(ll, w)
    kap = (lw[0] + (qy[0] - mqe[0]), lw[1] + (qy[1] - mqe[1]))
    la = _mul(ll, a)
    zla = _mul(zi, la)
    ziw = ((zi[0][0] * w1, zi[0][1] * w2), (zi[1][0] * w1, zi[1][1] * w2))
    zik = _mv(zi, kap)
    aqa = _tmul(a, _mul(q, a))
    lzl = _tmul(la, zla)
    qw = _mv(q, w)
    aq = _tmv(a, (qw[0] + qe[0], qw[1] + qe[1]))
    lzk = _tmv(la, zik)
    wqw, wqe, kzk = _dot(w, qw), _dot(w, qe), _dot(kap, zik)
    return (
        (
            (aqa[0][0] - lzl[0][0], aqa[0][1] - lzl[0][1]),
            (aqa[1][0] - lzl[1][0], aqa[1][1] - lzl[1][1]),
        ),
        _tmul(la, ziw),
        ((w1 - w1 * ziw[0][0], -(w1 * ziw[0][1])), (-(w2 * ziw[1][0]), w2 - w2 * ziw[1][1])),
        (aq[0] - lzk[0], aq[1] - lzk[1]),
        (w1 * zik[0], w2 * zik[1]),
        ((wqw + 2.0 * wqe) + c) - kzk,
        ((abs(wqw) + 2.0 * abs(wqe)) + c_abs) + abs(kzk),
    )


def _level(v, e_d: float, e_q: float, fixed: float):
    """``Level::of``: (p, 2 g_d, 2 g_q, c - margin) of V_n = v, or None if not finite."""
    pee, pey, pyy, qe, qy, c, c_abs = v
    p = (pee[0][0], pee[0][1] + pee[1][0], pee[1][1])
    py = pyy[0][1] + pyy[1][0]
    ga_d = (abs(pey[0][0]) + abs(pey[0][1])) + abs(qe[0])
    ga_q = (abs(pey[1][0]) + abs(pey[1][1])) + abs(qe[1])
    ca = (((abs(pyy[0][0]) + abs(py)) + abs(pyy[1][1])) + 2.0 * (abs(qy[0]) + abs(qy[1]))) + c_abs
    terms = (
        (((abs(p[0]) * e_d) * e_d + (abs(p[1]) * e_d) * e_q) + (abs(p[2]) * e_q) * e_q)
        + 2.0 * (ga_d * e_d + ga_q * e_q)
    ) + ca
    margin = REL * terms + fixed
    g_d, g_q, cc = [], [], []
    for k, m in LEGS:
        g_d.append(2.0 * ((pey[0][0] * k + pey[0][1] * m) + qe[0]))
        g_q.append(2.0 * ((pey[1][0] * k + pey[1][1] * m) + qe[1]))
        quad = ((pyy[0][0] * k) * k + (py * k) * m) + (pyy[1][1] * m) * m
        cc.append(((quad + 2.0 * (qy[0] * k + qy[1] * m)) + c) - margin)
    s = p[0] + p[1] + p[2]
    for u in range(8):
        s += g_d[u] + g_q[u] + cc[u]
    return (p, g_d, g_q, cc) if math.isfinite(s) else None


class Relaxed:
    """``levels[n - 1]``: the bound's coefficients at step n (``Relaxed`` in the core)."""

    __slots__ = ("ref", "levels")

    def __init__(self, ref, levels) -> None:
        self.ref, self.levels = ref, levels

    def node(self, beta: float, total: float, i, level: int, u: int) -> float:
        """``max(beta, (total + R_n - m_n) (1 - 2^-45))``, at most the largest double."""
        p, g_d, g_q, c = self.levels[level - 1]
        e_d = self.ref[0] - i[0]
        e_q = self.ref[1] - i[1]
        quad = ((p[0] * e_d) * e_d + (p[1] * e_d) * e_q) + (p[2] * e_q) * e_q
        b = (total + ((quad + (g_d[u] * e_d + g_q[u] * e_q)) + c[u])) * NODE
        if b > beta:
            return b if b < MAX else MAX
        return beta


def relaxed_of(ctrl, st: _Step) -> Optional[Relaxed]:
    """The bounds of one decision (``Relaxed::of`` in the core), or None."""
    horizon, lam = ctrl.horizon, ctrl.lambda_sw
    r = st.ref
    if horizon < 2 or not ctrl._l2 or lam == 0.0:
        return None
    if _may_overflow(r, ctrl.motor.i_max, lam, horizon):
        return None
    scale = scale_of(ctrl, st)
    a = ((ctrl._a_d, st.b_d), (st.c_q, ctrl._a_q))
    col = _larger(abs(a[0][0]) + abs(a[1][0]), abs(a[0][1]) + abs(a[1][1]))
    row = _larger(abs(a[0][0]) + abs(a[0][1]), abs(a[1][0]) + abs(a[1][1]))
    norm = _larger(1.0, math.sqrt(col * row))
    power = 1.0
    for _ in range(1, horizon):
        power *= norm
    n = float(horizon)
    kappa = (n * math.sqrt(n)) * power
    fixed = PERTURB * (kappa * (scale * scale))
    if not kappa <= KAPPA or not math.isfinite(fixed):
        return None
    f = ctrl._free(st, r[0], r[1])
    w = (r[0] - f[0], r[1] - f[1])
    w1, w2 = (lam * 2.0) / 3.0, lam * 0.5
    e_d, e_q = abs(r[0]) + ctrl.motor.i_max, abs(r[1]) + ctrl.motor.i_max
    levels: list = [None] * horizon
    v = _ZERO
    for n_ in range(horizon - 1, 0, -1):
        step = st.inputs[n_]
        m = (
            (step[1][0], (step[3][0] - step[5][0]) * 0.5),
            (step[1][1], (step[3][1] - step[5][1]) * 0.5),
        )
        v = _back(v, a, m, w, w1, w2, power * power)
        if v is None:
            return None
        level = _level(v, e_d, e_q, fixed)
        if level is None:
            return None
        levels[n_ - 1] = level
    return Relaxed(r, levels)
