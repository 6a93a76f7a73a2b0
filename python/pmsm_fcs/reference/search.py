"""The searches of the reference controller over its prediction tree: full enumeration,
branch and bound, the IM search and (from :mod:`.sphere`) sphere decoding (spec §5), as
methods that :class:`~pmsm_fcs.reference.Controller` inherits."""

from __future__ import annotations

from ..switching import same_voltage
from .order import _add, _best_index, _precedes
from .params import INF
from .sphere import _Sphere
from .step import _Step


class _Searches(_Sphere):
    """The strategies' tree searches; they use the controller's ``_expand`` and ``_stage``."""

    def _decide_full(self, st: _Step, level1, counts: list[int]) -> tuple[int, float]:
        """Eq. 10-13: all 8^N sequences; a level-1 value is the best over continuations."""

        def best_continuation(i, state: int, acc: float, level: int) -> float:
            best = INF
            for j, (p, g, _) in enumerate(self._expand(st, i, state, level, counts)):
                total = _add(acc, g)
                v = total if level == self.horizon else best_continuation(p, j, total, level + 1)
                if v < best:
                    best = v
            return best

        values = [
            g if self.horizon == 1 else best_continuation(p, j, g, 2)
            for j, (p, g, _) in enumerate(level1)
        ]
        keys = [(values[j], n, j) for j, (_, _, n) in enumerate(level1)]
        best = _best_index(keys)
        return best, values[best]

    def _decide_bnb(self, st: _Step, level1, counts: list[int]) -> tuple[int, float]:
        """Branch and bound: full enumeration's decision. A partial sequence is dropped as
        soon as its key (sum so far, transitions of its level-1 state, that state) no
        longer precedes the best complete one's; children are visited cheapest first."""
        best = [(INF, 1 << 32, 1 << 32)]

        def descend(i, state: int, acc: float, level: int, root: tuple[int, int]) -> None:
            children = self._expand(st, i, state, level, counts)
            for k in sorted(range(8), key=lambda k: (children[k][1], k)):
                total = _add(acc, children[k][1])
                key = (total, root[0], root[1])
                if total == INF or not _precedes(key, best[0]):
                    break
                if level == self.horizon:
                    best[0] = key
                else:
                    descend(children[k][0], k, total, level + 1, root)

        keys = sorted((g, n, j) for j, (_, g, n) in enumerate(level1))
        for key in keys:
            if key[0] == INF or not _precedes(key, best[0]):
                break
            if self.horizon == 1:
                best[0] = key
            else:
                descend(level1[key[2]][0], key[2], key[0], 2, (key[1], key[2]))
        state = best[0][2] if best[0][2] < 8 else 0
        return state, best[0][0]

    def _decide_im(self, st: _Step, level1, applied: int, counts: list[int]) -> tuple[int, float]:
        """Eq. 14-21: keep best and second best per node; decide on the last level."""

        def best_two(children) -> list[int]:
            keys = [(g, n, j) for j, (_, g, n) in enumerate(children)]
            first = _best_index(keys)
            second = _best_index(keys, skip=lambda j: same_voltage(j, first))
            return [first, second]

        kept = best_two(level1)
        # A node: (current, state, branch, accumulated cost, feasible so far).
        nodes = [
            (level1[k][0], k, b, level1[k][1], level1[k][1] != INF) for b, k in enumerate(kept)
        ]
        branch_min = [INF, INF]
        for level in range(2, self.horizon + 1):
            nxt = []
            for i, state, branch, acc, feasible in nodes:
                children = self._expand(st, i, state, level, counts)
                if level == self.horizon:
                    for _, g, _ in children:
                        if self.im_cost == "accumulated":
                            v = _add(acc, g)
                        else:
                            v = g if feasible else INF
                        if v < branch_min[branch]:
                            branch_min[branch] = v
                else:
                    for k in best_two(children):
                        g = children[k][1]
                        nxt.append((children[k][0], k, branch, _add(acc, g), feasible and g != INF))
            nodes = nxt
        if branch_min[0] <= branch_min[1]:
            return kept[0], branch_min[0]
        return kept[1], branch_min[1]
