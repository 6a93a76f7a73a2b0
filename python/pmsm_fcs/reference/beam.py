"""The beam that gives sphere decoding a first radius, operation by operation as
``rust/core/src/search/beam.rs`` (which explains it): per level the ``width`` nodes of
least bound among the children of the nodes kept above (ties by the order the candidates
are made: parent in beam order, then state), each node's key compared with the incumbent's
before it is kept and before it is expanded, the last level completed by its least leaf."""

from __future__ import annotations

from ..switching import transitions
from .order import _add, _best_index, _precedes
from .params import INF


def beam(ctrl, st, tail, level1, applied: int, width: int, incumbent, skip_zero, counts):
    """Returns (key, sequence) of the best complete sequence if it precedes ``incumbent``
    (else None), and the evaluations made."""
    horizon = ctrl.horizon
    best, found, evals = incumbent, None, 0

    def inside(beta: float, root: int) -> bool:
        return beta != INF and _precedes((beta, transitions(applied, root), root), best)

    def keep(candidates):
        # A stable sort by bound: ties keep the order the candidates were made in.
        return sorted(candidates, key=lambda c: c[3])[:width]

    skip = skip_zero(applied)
    cur = []
    for j, (i, g, _) in enumerate(level1):
        beta = tail.node(g, 1, j)
        if j != skip and inside(beta, j):
            cur.append((i, j, g, beta, (j,)))
    cur = keep(cur)
    for level in range(2, horizon + 1):
        nxt = []
        for i, state, acc, beta, path in cur:
            root = path[0]
            if not inside(beta, root):
                continue
            children = ctrl._expand(st, i, state, level, counts)
            evals += 8
            if level == horizon:
                total = _add(acc, min(g for _, g, _ in children))
                key = (total, transitions(applied, root), root)
                if total != INF and _precedes(key, best):
                    last = _best_index([(g, n, k) for k, (_, g, n) in enumerate(children)])
                    best, found = key, path + (last,)
                continue
            skip = skip_zero(state)
            for k, (ik, g, _) in enumerate(children):
                s = _add(acc, g)
                b = tail.node(s, level, k)
                if k != skip and inside(b, root):
                    nxt.append((ik, k, s, b, path + (k,)))
        cur = keep(nxt)
    return (None if found is None else (best, found)), evals
