"""``lazy``'s root LP on a sparse core of edges, priced over every edge, and the edges it
eliminates: the only ones a route better than the incumbent may use.

At 300-400 nodes the full model has 45,000-80,000 edge columns, and the root's LP and its
separation rounds are where a branch-and-cut spends its time. Here the LP starts on the
edges of a k-nearest-neighbour graph (and the incumbent route's), GSECs (and, in BC-CSP,
covering cuts) are separated by max-flow and logical rows ``x_e <= y_v`` added where
violated, and every other usable edge is priced against the duals: edges whose reduced
cost is improving join the LP, until no cut is violated and no edge prices out.

The bound is Lagrangian, so it is valid for the full edge set whatever the LP did: for
the minimisation ``min c x`` over ``L <= A x <= U``, ``l <= x <= u``, every row dual ``p``
(signs clipped where a row bound is infinite) gives, with ``d = c - A^T p`` for every
column including the ones never added (their column of ``A`` is known in closed form),

    ``c x >= sum_r min(p_r L_r, p_r U_r) + sum_j min(d_j l_j, d_j u_j)``

for every feasible ``x``. The same sum with ``x_j >= 1`` gains ``max(d_j, 0)``, so an edge or
stop whose ``max(d_j, 0)`` exceeds the gap between the bound and the incumbent plus one packet
(objectives are integers) is in no better route: the MIP is built on the edges that remain.

References
----------
M. Fischetti, J. J. Salazar-Gonzalez and P. Toth, *Solving the orienteering problem through
branch-and-cut*, INFORMS Journal on Computing 10 (1998) 133-148 (a core of nearest
neighbours, pricing, and fixing by reduced cost).
G. Kobeaga, J. Rojas-Delgado, M. Merino and J. A. Lozano, *A revisited branch-and-cut
algorithm for large-scale orienteering problems*, EJOR 313 (2024) 44-68.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import highspy
import numpy as np
from scipy.sparse import csc_matrix

from .data import FormulationData
from .lazy import InfeasiblePath
from .separation import SupportGraph, cover_cuts_of, gsecs_of, path_cuts_of

INF = highspy.kHighsInf
#: A reduced cost below ``-PRICE_TOL`` prices an edge into the LP.
PRICE_TOL = 1e-9
#: Violation above which a logical row ``x_e <= y_v`` joins the LP.
LOGICAL_TOL = 1e-6
#: Every this many LP solves, the slack cuts with zero duals leave the LP (:meth:`purge`).
PURGE_EVERY = 5


@dataclass(frozen=True)
class PricedRoot:
    """What the priced root LP proved.

    Attributes
    ----------
    bound
        An upper bound on the packets of every route (valid for the full edge set).
    lp_bound
        The LP relaxation's value on every edge before any cut (None if the time ran out
        first).
    kept
        The edges (instance indices, ``i < j`` in ``FormulationData.nodes`` order) a route
        better than the incumbent may use, with the incumbent route's own edges.
    cuts
        The GSEC keys (``(S, k)`` and, BC-CSP, ``(S, j, True)``) tight at the last LP.
    edges, columns
        Usable edges in all; edge columns of the last LP.
    eliminated_stops
        Stops no better route visits.
    rounds, cut_rounds, seconds, priced_out
        LP solves; those after which cuts or logical rows were added once the LP bound was
        known; time; whether the last LP had no improving edge left (its value is
        then the LP bound of the full graph with these cuts).
    """

    bound: float
    lp_bound: float | None
    kept: tuple[tuple[int, int], ...]
    cuts: tuple[tuple[Any, ...], ...]
    edges: int
    columns: int
    eliminated_stops: int
    rounds: int
    cut_rounds: int
    seconds: float
    priced_out: bool


class _CoreLP:
    """The LP in HiGHS (a minimisation of minus the packets), with its rows' structure
    kept so that any edge's column, in the LP or not, can be priced."""

    def __init__(self, data: FormulationData, k: int, route: Sequence[int] | None,
                 conflict_rows: bool, path_cuts: bool = False) -> None:
        self.data, self.conflict_rows, self.path_cuts = data, conflict_rows, path_cuts
        self.nodes = np.array(data.nodes, dtype=np.int64)
        self.n = len(self.nodes)
        self.pos = {int(v): i for i, v in enumerate(self.nodes)}
        self.ps, self.pt = self.pos[data.s], self.pos[data.t]
        mask = data.arc_mask
        a, b = np.nonzero(np.triu(mask | mask.T, 1))
        if not data.closed and not np.any((a == self.ps) & (b == self.pt)):
            a, b = np.append(a, self.ps), np.append(b, self.pt)
        self.ea, self.eb = a.astype(np.int64), b.astype(np.int64)
        d = data.instance.dist
        self.cost = np.asarray(d[self.nodes[a], self.nodes[b]], dtype=float)
        depot = (self.ea == self.ps) | (self.eb == self.ps)
        self.ub = np.where(data.closed & depot, 2.0, 1.0)
        self.column = np.full(a.size, -1, dtype=np.int64)  # LP column of each edge
        self.both_stops = ~np.isin(self.ea, [self.ps, self.pt]) & ~np.isin(
            self.eb, [self.ps, self.pt])
        self.h = h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("presolve", "off")
        h.setOptionValue("threads", 1)
        self.logical: set[tuple[int, int]] = set()
        self.secs: list[tuple[int, np.ndarray, bool]] = []  # (row, mask, inner form)
        self.keys: list[tuple[Any, ...]] = []
        self._base_columns()
        self._base_rows()
        self.add_edges(self._core(k, route))

    # -- columns and rows -------------------------------------------------------------
    def _base_columns(self) -> None:
        data = self.data
        stops = list(data.stops)
        self.ycol = {v: i for i, v in enumerate(stops)}
        cost = [0.0 if data.csp else -float(data.prize(v)) for v in stops]
        self.y0 = None
        if data.closed:
            self.y0 = len(cost)
            cost.append(0.0)
        self.zcol: dict[int, int] = {}
        for j in sorted(data.cover):
            self.zcol[j] = len(cost)
            cost.append(-float(data.prize(j)))
        nc = len(cost)
        self.h.addCols(nc, np.array(cost), np.zeros(nc), np.ones(nc), 0,
                       np.zeros(nc, dtype=np.int32), np.zeros(0, dtype=np.int32),
                       np.zeros(0))

    def _add_row(self, lo: float, hi: float, cols: Sequence[int], vals: Sequence[float]
                 ) -> int:
        row = self.h.getNumRow()
        self.h.addRow(lo, hi, len(cols), np.array(cols, dtype=np.int32),
                      np.array(vals, dtype=float))
        return row

    def _base_rows(self) -> None:
        data, n = self.data, self.n
        self.deg = np.zeros(n, dtype=np.int64)
        for p, v in enumerate(self.nodes):
            v = int(v)
            if v in self.ycol:
                self.deg[p] = self._add_row(0, 0, [self.ycol[v]], [-2.0])
            elif data.closed:
                self.deg[p] = self._add_row(0, 0, [self.y0], [-2.0])
            else:
                self.deg[p] = self._add_row(1, 1, [], [])
        self.budget = self._add_row(-INF, data.cap, [], [])
        if data.closed:
            for c in self.ycol.values():
                self._add_row(-INF, 0, [c, self.y0], [1.0, -1.0])
        for j, c in self.zcol.items():
            cover = data.cover[j]
            self._add_row(-INF, 0, [c, *(self.ycol[v] for v in cover)],
                          [1.0, *([-1.0] * len(cover))])
        for clique in (data.conflict_cliques if self.conflict_rows else ()):
            cols = [self.ycol[v] for v in clique]
            vals = [1.0] * len(cols)
            if data.closed:
                self._add_row(-INF, 0, [*cols, self.y0], [*vals, -1.0])
            else:
                self._add_row(-INF, 1, cols, vals)

    def _core(self, k: int, route: Sequence[int] | None) -> np.ndarray:
        """The edges among the ``k`` cheapest usable ones at either end, and the route's."""
        n, e = self.n, self.ea.size
        keep = np.zeros(e, dtype=bool)
        for ends in (self.ea, self.eb):  # the edges at each node, cheapest first
            order = np.lexsort((self.cost, ends))
            first = np.searchsorted(ends[order], np.arange(n))
            rank = np.arange(e) - first[ends[order]]
            keep[order[rank < k]] = True
        keep[self.route_edges(route)] = True
        return np.flatnonzero(keep)

    def route_edges(self, route: Sequence[int] | None) -> np.ndarray:
        """The usable edges a route (instance indices) uses."""
        if route is None or len(route) < 2 or self.ea.size == 0:
            return np.zeros(0, dtype=np.int64)
        pu = np.array([self.pos[int(v)] for v in route[:-1]])
        pv = np.array([self.pos[int(v)] for v in route[1:]])
        key = np.minimum(pu, pv) * self.n + np.maximum(pu, pv)
        have = self.ea * self.n + self.eb
        order = np.argsort(have)
        at = np.searchsorted(have[order], key)
        at = np.minimum(at, have.size - 1)
        hit = have[order[at]] == key
        return order[at[hit]]

    def _rows_of(self, edges: np.ndarray) -> list[tuple[list[int], list[float]]]:
        """The entries of each edge's column in the rows so far."""
        out = []
        for t in edges:
            a, b = self.ea[t], self.eb[t]
            rows = [int(self.deg[a]), int(self.deg[b]), self.budget]
            vals = [1.0, 1.0, float(self.cost[t])]
            for row, m, inner in self.secs:
                if m is not None and ((m[a] and m[b]) if inner else (m[a] != m[b])):
                    rows.append(row)
                    vals.append(1.0)
            out.append((rows, vals))
        return out

    def add_edges(self, edges: np.ndarray) -> None:
        edges = edges[self.column[edges] < 0]
        if edges.size == 0:
            return
        entries = self._rows_of(edges)
        starts = np.cumsum([0, *(len(r) for r, _ in entries)])[:-1].astype(np.int32)
        index = np.array([r for rows, _ in entries for r in rows], dtype=np.int32)
        value = np.array([v for _, vals in entries for v in vals], dtype=float)
        first = self.h.getNumCol()
        self.h.addCols(edges.size, np.zeros(edges.size), np.zeros(edges.size),
                       self.ub[edges], index.size, starts, index, value)
        self.column[edges] = first + np.arange(edges.size)

    def add_path(self, key: tuple[InfeasiblePath]) -> None:
        """The path inequality ``x(P) <= y(inner stops)`` of a support-graph path: its
        edges are LP columns, so no edge outside the LP has a term in it."""
        nodes = key[0].nodes
        index = {(int(self.nodes[a]), int(self.nodes[b])): t for t, (a, b) in
                 enumerate(zip(self.ea, self.eb, strict=True)) if self.column[t] >= 0}
        cols = []
        for u, v in zip(nodes[:-1], nodes[1:], strict=True):
            t = index.get((u, v), index.get((v, u)))
            if t is None:
                return  # not an LP edge after all: leave the cut out
            cols.append(int(self.column[t]))
        inner = [self.ycol[v] for v in nodes[1:-1]]
        row = self._add_row(-INF, 0, [*cols, *inner], [*([1.0] * len(cols)),
                                                      *([-1.0] * len(inner))])
        self.secs.append((row, None, False))
        self.keys.append(key)

    def add_cut(self, key: tuple[Any, ...]) -> None:
        subset, k = key[0], key[1]
        covered = len(key) > 2 and key[2]
        m = np.zeros(self.n, dtype=bool)
        m[[self.pos[v] for v in subset]] = True
        live = np.flatnonzero(self.column >= 0)
        ina, inb = m[self.ea[live]], m[self.eb[live]]
        cut, inner = live[ina != inb], live[ina & inb]
        need = self.zcol[k] if covered else self.ycol[k]
        use_inner = inner.size + len(subset) < cut.size
        if use_inner:  # x(E(S)) <= y(S) - y_k, or y(S) - z_j
            ys = [self.ycol[v] for v in sorted(subset) if covered or v != k]
            cols = [*self.column[inner], *ys, *([need] if covered else [])]
            vals = [*([1.0] * inner.size), *([-1.0] * len(ys)), *([1.0] if covered else [])]
            row = self._add_row(-INF, 0, cols, vals)
        else:  # x(delta(S)) >= 2 y_k (or 2 z_j)
            row = self._add_row(0, INF, [*self.column[cut], need],
                                [*([1.0] * cut.size), -2.0])
        self.secs.append((row, m, use_inner))
        self.keys.append(key)

    # -- solving, separating, pricing --------------------------------------------------
    def solve(self, seconds: float | None) -> bool:
        self.h.setOptionValue("time_limit", INF if seconds is None else max(seconds, 0.01))
        self.h.run()
        return self.h.getModelStatus() == highspy.HighsModelStatus.kOptimal

    def separate(self, cuts: bool = True) -> int:
        """Add the violated logical rows and (with ``cuts``) GSECs and covering cuts."""
        sol = self.h.getSolution()
        x = np.asarray(sol.col_value)
        live = np.flatnonzero(self.column >= 0)
        xe = x[self.column[live]]
        added = 0
        both = live[self.both_stops[live]]
        xb = x[self.column[both]]
        for ends in (self.ea, self.eb):
            yv = np.array([x[self.ycol[int(self.nodes[p])]] for p in ends[both]])
            for t in both[xb > yv + LOGICAL_TOL]:
                key = (int(t), int(ends[t]))
                if key not in self.logical:
                    self.logical.add(key)
                    self._add_row(-INF, 0, [int(self.column[t]),
                                            self.ycol[int(self.nodes[ends[t]])]], [1.0, -1.0])
                    added += 1
        if not cuts:
            return added
        data = self.data
        ends = np.stack([self.nodes[self.ea[live]], self.nodes[self.eb[live]]], axis=1)
        y = {v: float(x[c]) for v, c in self.ycol.items()}
        graph = SupportGraph(data.nodes, ends, xe)
        keys: list[tuple[Any, ...]] = [*gsecs_of(graph, data, y)]
        if data.csp:
            z = {j: float(x[c]) for j, c in self.zcol.items()}
            keys += cover_cuts_of(lambda: graph, data, y, z)
        for key in keys:
            self.add_cut(key)
        if not keys and self.path_cuts:
            paths = path_cuts_of(SupportGraph(data.nodes, ends, xe, 1e-2), data, y)
            for key in paths:
                self.add_path(key)
            return added + len(paths)
        return added + len(keys)

    def duals(self) -> np.ndarray:
        """The last LP's row duals, zero for rows added since, signs clipped where the row
        bound they would multiply is infinite."""
        lp = self.h.getLp()
        p = np.zeros(lp.num_row_)
        got = np.asarray(self.h.getSolution().row_dual)
        p[:got.size] = got[:lp.num_row_]
        lo, hi = np.asarray(lp.row_lower_), np.asarray(lp.row_upper_)
        p[(p > 0) & (lo <= -INF)] = 0.0
        p[(p < 0) & (hi >= INF)] = 0.0
        return p

    def reduced_costs(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(d of the LP's columns, d of every usable edge)`` for row duals ``p``."""
        lp = self.h.getLp()
        a = lp.a_matrix_
        mat = csc_matrix((np.asarray(a.value_), np.asarray(a.index_), np.asarray(a.start_)),
                         shape=(lp.num_row_, lp.num_col_))
        d_cols = np.asarray(lp.col_cost_) - mat.T @ p
        d_edges = -(p[self.deg[self.ea]] + p[self.deg[self.eb]] + p[self.budget] * self.cost)
        for row, m, inner in self.secs:
            if p[row] != 0.0 and m is not None:  # a path row holds LP columns only
                on = (m[self.ea] & m[self.eb]) if inner else (m[self.ea] != m[self.eb])
                d_edges -= p[row] * on
        live = self.column >= 0
        d_edges[live] = d_cols[self.column[live]]
        return d_cols, d_edges

    def lower_bound(self, p: np.ndarray, d_cols: np.ndarray, d_edges: np.ndarray) -> float:
        """The Lagrangian bound of the module docstring (on minus the packets)."""
        lp = self.h.getLp()
        lo, hi = np.asarray(lp.row_lower_), np.asarray(lp.row_upper_)
        rows = np.zeros_like(p)
        up, down = p > 0, p < 0  # the row at its lower bound, at its upper bound
        rows[up], rows[down] = p[up] * lo[up], p[down] * hi[down]
        cl, cu = np.asarray(lp.col_lower_), np.asarray(lp.col_upper_)
        cols = np.where(d_cols > 0, d_cols * cl, d_cols * cu)
        out = self.column < 0  # edges never added: l = 0, u = ub
        return float(rows.sum() + cols.sum() + (np.minimum(d_edges[out], 0) * self.ub[out]).sum())

    def purge(self) -> int:
        """Delete the cut rows the last LP left slack with a zero dual (a cut that is
        violated again is separated again): dense BC-CSP covering cuts otherwise grow the
        LP round after round. Returns the rows deleted."""
        sol = self.h.getSolution()
        act, dual = np.asarray(sol.row_value), np.asarray(sol.row_dual)
        lp = self.h.getLp()
        lo, hi = np.asarray(lp.row_lower_), np.asarray(lp.row_upper_)
        gone = [i for i, (row, _, _) in enumerate(self.secs)
                if abs(dual[row]) < 1e-12 and min(act[row] - lo[row], hi[row] - act[row]) > 1e-6]
        if not gone:
            return 0
        rows = np.array(sorted(self.secs[i][0] for i in gone), dtype=np.int32)
        self.h.deleteRows(rows.size, rows)
        drop = set(gone)
        shift = lambda r: r - int(np.searchsorted(rows, r))  # noqa: E731 - rows after it
        self.secs = [(shift(row), m, inner) for i, (row, m, inner) in enumerate(self.secs)
                     if i not in drop]
        self.keys = [k for i, k in enumerate(self.keys) if i not in drop]
        return int(rows.size)

    def price(self, d_edges: np.ndarray, most: int) -> int:
        cand = np.flatnonzero((self.column < 0) & (d_edges < -PRICE_TOL))
        if cand.size > most:
            cand = cand[np.argsort(d_edges[cand])[:most]]
        self.add_edges(cand)
        return int(cand.size)


def priced_root(data: FormulationData, incumbent: int, route: Sequence[int] | None, *,
                neighbours: int = 10, deadline: float | None = None,
                max_rounds: int = 500, conflict_rows: bool = True,
                path_cuts: bool = False) -> PricedRoot | None:
    """Solve ``lazy``'s root LP on a priced core and eliminate edges (module docstring).

    Parameters
    ----------
    data
        The case (symmetric distances).
    incumbent, route
        The best route's packets and the route (node indices, kept whole).
    neighbours
        The core's edges per node (its ``neighbours`` cheapest usable ones).
    deadline
        ``time.perf_counter()`` value at which to stop: the bound of the last LP solved is
        returned (valid, if weaker).
    max_rounds
        LP solves at most.
    conflict_rows
        ``lazy``'s conflict rows in the LP (:attr:`.settings.ExactSettings.conflict_rows`).
    path_cuts
        Infeasible-path inequalities when no GSEC is violated
        (:func:`.separation.path_cuts_of`).

    Returns
    -------
    PricedRoot or None
        None when no LP was solved to optimality (no bound to use).

    Notes
    -----
    Each round is one dual-simplex re-solve of an LP with :math:`O(kn)` columns plus the
    ones priced in, one separation (:func:`.separation.gsecs_of`, max-flows on the support
    graph) and, when no cut is violated, one pricing pass over all :math:`O(n^2)` edges,
    :math:`O(n^2)` per cut with a nonzero dual.
    """
    t0 = time.perf_counter()
    lp = _CoreLP(data, neighbours, route, conflict_rows, path_cuts)
    if lp.ea.size == 0:
        return None
    rounds, cut_rounds, priced_out, solved, lp_bound = 0, 0, False, None, None
    while rounds < max_rounds:
        left = None if deadline is None else deadline - time.perf_counter()
        if left is not None and left <= 0:
            break
        rounds += 1
        if not lp.solve(left):
            break
        if rounds % PURGE_EVERY == 0 and lp.purge() and not lp.solve(left):
            break  # the same point: the rows deleted were slack, with zero duals
        solved = lp.duals()
        if lp.separate(cuts=lp_bound is not None):
            cut_rounds += lp_bound is not None
            continue
        _, d_edges = lp.reduced_costs(solved)
        if lp.price(d_edges, max(2 * lp.n, 100)) > 0:
            continue
        if lp_bound is None:  # the LP relaxation of every edge, before any cut
            lp_bound = data.constant - lp.h.getInfo().objective_function_value
            continue
        priced_out = True
        break
    if solved is None:
        return None
    p = lp.duals() if priced_out else np.concatenate(
        [solved, np.zeros(lp.h.getNumRow() - solved.size)])
    d_cols, d_edges = lp.reduced_costs(p)
    bound = data.constant - lp.lower_bound(p, d_cols, d_edges)
    slack = bound - incumbent - 1 + 1e-6 * max(1.0, abs(bound))
    gone_stop = np.zeros(lp.n, dtype=bool)
    for v, c in lp.ycol.items():
        gone_stop[lp.pos[v]] = max(d_cols[c], 0.0) > slack
    on_route = np.zeros(lp.ea.size, dtype=bool)
    on_route[lp.route_edges(route)] = True
    if route is not None:
        gone_stop[[lp.pos[int(v)] for v in route]] = False
    keep = on_route | ((np.maximum(d_edges, 0.0) <= slack) & ~gone_stop[lp.ea]
                       & ~gone_stop[lp.eb])
    sol = lp.h.getSolution()
    act = np.asarray(sol.row_value)
    tight = []
    for (row, _, _), key in zip(lp.secs, lp.keys, strict=True):
        if row < act.size and abs(act[row]) < 1e-6:
            tight.append(key)
    kept = tuple((int(lp.nodes[a]), int(lp.nodes[b]))
                 for a, b in zip(lp.ea[keep], lp.eb[keep], strict=True))
    return PricedRoot(bound=bound, lp_bound=lp_bound, kept=kept, cuts=tuple(tight),
                      edges=int(lp.ea.size),
                      columns=int(np.count_nonzero(lp.column >= 0)),
                      eliminated_stops=int(gone_stop.sum()), rounds=rounds,
                      cut_rounds=cut_rounds,
                      seconds=time.perf_counter() - t0, priced_out=priced_out)
