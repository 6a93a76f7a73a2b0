"""Sphere decoding in the reference controller, operation by operation as
``rust/core/src/search/sphere.rs`` (which explains it): depth first, children in increasing
bound (partial distance plus the cost-to-go bound of :mod:`.bounds`, tightened by the
relaxed problem's cost-to-go of :mod:`.relaxed` with ``relaxed_bound``, l2 and
``lambda_sw > 0``), a node entered only while its bound precedes the incumbent's key, the
first radius from the previous sequence shifted by one step (its last state re-chosen among
the eight when the budget leaves room for the first dive), then the best of a beam
(:mod:`.beam`) when ``beam_width > 0``, one zero vector per node when ``lambda_sw = 0``, a
node budget in evaluations, and the least bound left unexplored when the budget stops the
search."""

from __future__ import annotations

from ..switching import transitions
from .beam import beam
from .bounds import tail_of
from .order import _add, _best_index, _precedes
from .params import INF
from .relaxed import relaxed_of
from .step import _Step


def _min(a: float, b: float) -> float:
    return b if b < a else a


def relative_gap(cost: float, lower_bound: float) -> float:
    """``(cost - lower_bound) / cost``; 0 when equal, ``inf`` when only the cost is."""
    if lower_bound >= cost:
        return 0.0
    if cost == INF:
        return INF
    return (cost - lower_bound) / cost


def _redundant_zero(parent: int) -> int:
    return 7 if transitions(parent, 0) <= transitions(parent, 7) else 0


class _Sphere:
    """The sphere decoder; it uses the controller's ``_expand``, ``_free`` and ``_stage``."""

    def _decide_sphere(self, st: _Step, level1, applied: int, counts: list[int], previous):
        """Returns (state, cost, sequence, budget hit, least unexplored bound)."""
        horizon, budget = self.horizon, self.node_budget
        dedup = self.lambda_sw == 0.0
        tail = tail_of(self, st)
        relaxed = relaxed_of(self, st) if self.relaxed_bound else None
        evals = 8
        hit = False
        lower = INF
        best = (INF, 1 << 32, 1 << 32)
        best_seq: tuple[int, ...] = ()
        path = [0] * horizon

        if previous is not None and len(previous) >= 2:
            seq = [previous[min(n + 1, len(previous) - 1)] for n in range(horizon)]
            rechoose = horizon >= 2 and evals + (horizon - 2) + 8 * horizon <= budget
            first = seq[0]
            total = level1[first][1]
            i, parent = level1[first][0], first
            for n in range(1, horizon):
                if total == INF:
                    break
                if rechoose and n == horizon - 1:
                    last = self._expand(st, i, parent, horizon, counts)
                    evals += 8
                    seq[n] = _best_index([(g, t, j) for j, (_, g, t) in enumerate(last)])
                    total = _add(total, min(g for _, g, _ in last))
                    break
                u = seq[n]
                fd, fq = self._free(st, *i)
                ud, uq = st.inputs[n][u]
                i = (fd + ud, fq + uq)
                total = _add(total, self._stage(st, i, transitions(parent, u)))
                counts[n] += 1
                evals += 1
                parent = u
            if total != INF:
                best, best_seq = (total, transitions(applied, first), first), tuple(seq)

        def skip_zero(state: int) -> int:
            return _redundant_zero(state) if dedup else 8

        width = self.beam_width
        if width > 0 and horizon >= 3 and evals + 8 * width * (horizon - 1) + 8 * horizon <= budget:
            found, made = beam(self, st, tail, level1, applied, width, best, skip_zero, counts)
            evals += made
            if found is not None:
                best, best_seq = found

        def descend(i, state: int, node: tuple[float, float], level: int, root) -> None:
            nonlocal evals, hit, best, best_seq, lower
            acc, bound = node
            if relaxed is not None:
                # The node's own relaxed bound, before it is expanded; only a raised bound
                # is tested again.
                b = relaxed.node(bound, acc, i, level - 1, state)
                if b != bound and not _precedes((b, root[0], root[1]), best):
                    return
                bound = b
            if evals + 8 > budget:
                hit = True
                lower = _min(lower, bound)
                return
            evals += 8
            children = self._expand(st, i, state, level, counts)
            if level == horizon:
                total = _add(acc, min(g for _, g, _ in children))
                key = (total, root[0], root[1])
                if total != INF and _precedes(key, best):
                    best = key
                    path[level - 1] = _best_index(
                        [(g, n, j) for j, (_, g, n) in enumerate(children)]
                    )
                    best_seq = tuple(path)
                return
            skip = _redundant_zero(state) if dedup else 8
            sums = [INF if j == skip else _add(acc, children[j][1]) for j in range(8)]
            beta = [tail.node(sums[j], level, j) for j in range(8)]
            least = min(beta)
            if least == INF or not _precedes((least, root[0], root[1]), best):
                return
            order = sorted(range(8), key=lambda k: (beta[k], k))
            for n, k in enumerate(order):
                b = beta[k]
                if n > 0 and (b == INF or not _precedes((b, root[0], root[1]), best)):
                    break
                path[level - 1] = k
                descend(children[k][0], k, (sums[k], b), level + 1, root)
                if hit:
                    if n + 1 < 8:
                        lower = _min(lower, beta[order[n + 1]])
                    return

        skip = skip_zero(applied)
        beta1 = [tail.node(g, 1, j) for j, (_, g, _) in enumerate(level1)]
        order = sorted((beta1[j], n, j) for j, (_, _, n) in enumerate(level1))
        for pos, key in enumerate(order):
            j = key[2]
            if j == skip:
                continue
            if key[0] == INF or not _precedes(key, best):
                break
            if horizon == 1:
                best, best_seq = key, (j,)
            else:
                path[0] = j
                descend(level1[j][0], j, (level1[j][1], key[0]), 2, (key[1], j))
                if hit:
                    rest = [k for k in order[pos + 1 :] if k[2] != skip]
                    if rest:
                        lower = _min(lower, rest[0][0])
                    break
        state = best[2] if best[2] < 8 else 0
        return state, best[0], best_seq, hit, lower
