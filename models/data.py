"""What every formulation needs from an instance: reachable nodes, pruned arcs, coverage.

Pure functions of ``(instance, problem, budget)``: no solver, no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.sparse.csgraph import csgraph_from_dense, floyd_warshall

from dcr_opt.instance import Instance
from dcr_opt.solution import Problem, budget_cap, within_budget


@dataclass(frozen=True, eq=False)
class FormulationData:
    """Reduced data of one case.

    ``stops`` are the sensors a route can reach (``d(s, v) + d(v, t) <= B`` with
    shortest-path distances); the others are left out of every formulation (they can
    still be *covered* in BC-CSP). ``constant`` is what every route collects: the
    start's and end's packets and, in BC-CSP, every sensor they cover. ``cover[j]``
    lists the stops that cover sensor ``j``.
    """

    instance: Instance
    problem: Problem
    budget: float

    @property
    def s(self) -> int:
        return self.instance.start

    @property
    def t(self) -> int:
        return self.instance.end

    @property
    def closed(self) -> bool:
        """True when the route returns to its start (start = end)."""
        return not self.instance.end_is_distinct

    @property
    def csp(self) -> bool:
        return self.problem is Problem.CSP

    @cached_property
    def cap(self) -> float:
        return budget_cap(self.budget)

    @cached_property
    def sp(self) -> np.ndarray:
        """Shortest-path distances: lower bounds on travel even where TSPLIB rounding
        breaks the triangle inequality, so pruning with them never cuts a feasible route."""
        d = self.instance.dist
        if d.shape[0] > 3000:
            return d
        # A dense matrix given to scipy reads 0 as "no edge"; co-located points have
        # distance 0, so the graph is built with only infinities as missing entries.
        graph = csgraph_from_dense(np.asarray(d, dtype=float), null_value=np.inf)
        return floyd_warshall(graph, directed=True)

    @cached_property
    def stops(self) -> tuple[int, ...]:
        d = self.sp
        sens = self.instance.sensors
        ok = d[self.s, sens] + d[sens, self.t] <= self.cap
        return tuple(int(v) for v in sens[ok])

    @cached_property
    def _fixed_collected(self) -> np.ndarray:
        inst = self.instance
        mask = np.zeros(inst.size, dtype=bool)
        mask[[self.s, self.t]] = True
        if self.csp:
            mask |= inst.covers[self.s] | inst.covers[self.t]
        return mask

    @cached_property
    def constant(self) -> int:
        return int(self.instance.packets[self._fixed_collected].sum())

    @cached_property
    def cover(self) -> dict[int, tuple[int, ...]]:
        """BC-CSP: sensor -> stops covering it (sensors with packets, not already collected)."""
        if not self.csp:
            return {}
        inst = self.instance
        stops = np.array(self.stops, dtype=int)
        out: dict[int, tuple[int, ...]] = {}
        if stops.size == 0:
            return out
        cov = inst.covers[stops]  # (|stops|, N)
        for j in inst.sensors:
            if self._fixed_collected[j] or inst.packets[j] == 0:
                continue
            who = stops[cov[:, j]]
            if who.size:
                out[int(j)] = tuple(int(i) for i in who)
        return out

    @cached_property
    def reach_bound(self) -> int:
        """An upper bound with no LP: every packet some route within the budget could collect.

        A sensor counts when a route through it fits the budget by the validator's own rule
        (shortest-path distances, so never too few) or, in BC-CSP, when such a sensor or the
        start or end covers it. Valid for every route the validator accepts; every exact run
        starts with it as its bound (the only one when a time limit ends the run before a
        relaxation is solved).
        """
        inst, d = self.instance, self.sp
        via = d[self.s, :] + d[:, self.t]
        ok = np.array([within_budget(float(x), self.budget) for x in via])
        ok[[self.s, self.t]] = True
        if self.csp:
            ok = inst.covers[ok].any(axis=0) | self._fixed_collected
        return int(inst.packets[ok].sum())

    def prize(self, v: int) -> int:
        return int(self.instance.packets[v])

    @cached_property
    def symmetric(self) -> bool:
        d = self.instance.dist
        return bool(np.allclose(d, d.T, rtol=0, atol=1e-9))

    @cached_property
    def arc_mask(self) -> np.ndarray:
        """``mask[a, b]`` over ``nodes = (s, *stops[, t])``: arc usable within the budget."""
        nodes = np.array(self.nodes, dtype=int)
        d, sp = self.instance.dist, self.sp
        via = sp[self.s, nodes][:, None] + d[np.ix_(nodes, nodes)] + sp[nodes, self.t][None, :]
        mask = via <= self.cap
        np.fill_diagonal(mask, False)
        return mask

    @cached_property
    def edge_positions(self) -> tuple[np.ndarray, np.ndarray]:
        """``(a, b)``, ``a < b``: the usable undirected edges over positions in
        :attr:`nodes` (an arc either way within the budget), in row-major order, and the
        start-end edge when they differ (the empty route) even if it is not usable."""
        mask = self.arc_mask
        a, b = np.nonzero(np.triu(mask | mask.T, 1))
        if not self.closed:
            s, t = 0, len(self.nodes) - 1
            if not np.any((a == s) & (b == t)):
                a, b = np.append(a, s), np.append(b, t)
        return a.astype(np.int64), b.astype(np.int64)

    @cached_property
    def nodes(self) -> tuple[int, ...]:
        """Start, reachable stops and (if distinct) end, as instance indices."""
        return (self.s, *self.stops) + (() if self.closed else (self.t,))

    @cached_property
    def conflict_cliques(self) -> tuple[tuple[int, ...], ...]:
        """Sets of stops of which no route within the budget visits two.

        Stops ``i`` and ``j`` conflict when ``d(s, i) + d(i, j) + d(j, t)`` exceeds the
        budget (:attr:`cap`) in both orders, with shortest-path distances: every route
        through both is at least that long. The conflict pairs are covered greedily by
        maximal cliques (an uncovered pair grows by the common neighbour that covers most
        uncovered pairs), so "at most one stop of each clique" states every pair, and on a
        clique of three or more also cuts ``y = 1/2``, which no pair row does.
        Deterministic; :math:`O(n^2)` for the pairs of ``n`` stops, then :math:`O(c^2 n)`
        for each clique of ``c`` stops.
        """
        st = np.array(self.stops, dtype=int)
        if st.size < 2:
            return ()
        sp = self.sp
        one_way = sp[self.s, st][:, None] + sp[np.ix_(st, st)] + sp[st, self.t][None, :]
        conf = np.minimum(one_way, one_way.T) > self.cap
        np.fill_diagonal(conf, False)
        left = conf.copy()  # pairs no clique covers yet
        out = []
        for i in range(st.size):
            while left[i].any():
                members = [i, int(np.flatnonzero(left[i])[0])]
                cand = conf[members[0]] & conf[members[1]]
                while cand.any():
                    pool = np.flatnonzero(cand)
                    gain = left[np.ix_(pool, members)].sum(axis=1)
                    members.append(int(pool[np.argmax(gain)]))
                    cand &= conf[members[-1]]
                left[np.ix_(members, members)] = False
                out.append(tuple(sorted(int(st[p]) for p in members)))
        return tuple(out)
