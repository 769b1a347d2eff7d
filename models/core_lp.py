"""The priced root's LP (:mod:`.priced_root`) in HiGHS: columns for the stops and the
core's edges, rows whose structure is kept, so that any usable edge's column, in the LP or
not, can be priced in closed form (degree rows, the budget row, each GSEC and each row of
:mod:`.improving` by its node set; a path row holds LP columns only), and the Lagrangian
bound of :mod:`.priced_root`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import highspy
import numpy as np
from scipy.sparse import csc_matrix

from .data import FormulationData
from .highs_runs import reset_scheduler, set_run_limit
from .improving import LeaveSet, leave_set, most_violated, nested_ranks
from .lazy import InfeasiblePath
from .separation import SupportGraph, cover_cuts_of, gsecs_of, path_cuts_of

INF = highspy.kHighsInf
#: A reduced cost below ``-PRICE_TOL`` prices an edge into the LP.
PRICE_TOL = 1e-9
#: Violation above which a logical row ``x_e <= y_v`` joins the LP.
LOGICAL_TOL = 1e-6


class CoreLP:
    """The LP in HiGHS (a minimisation of minus the packets), with its rows' structure
    kept so that any edge's column, in the LP or not, can be priced."""

    def __init__(self, data: FormulationData, k: int, route: Sequence[int] | None,
                 conflict_rows: bool, path_cuts: bool = False,
                 incumbent: int | None = None) -> None:
        self.data, self.conflict_rows, self.path_cuts = data, conflict_rows, path_cuts
        self.nodes = np.array(data.nodes, dtype=np.int64)
        self.n = len(self.nodes)
        self.pos = {int(v): i for i, v in enumerate(self.nodes)}
        self.ps, self.pt = self.pos[data.s], self.pos[data.t]
        self.ea, self.eb = data.edge_positions
        d = data.instance.dist
        self.cost = np.asarray(d[self.nodes[self.ea], self.nodes[self.eb]], dtype=float)
        depot = (self.ea == self.ps) | (self.eb == self.ps)
        self.ub = np.where(data.closed & depot, 2.0, 1.0)
        self.column = np.full(self.ea.size, -1, dtype=np.int64)  # LP column of each edge
        self.both_stops = ~np.isin(self.ea, [self.ps, self.pt]) & ~np.isin(
            self.eb, [self.ps, self.pt])
        reset_scheduler()
        self.h = h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("presolve", "off")
        h.setOptionValue("threads", 1)
        self.logical: set[tuple[int, int]] = set()
        self.ycol_at = np.full(self.n, -1, dtype=np.int64)  # y column by position
        # (row, node mask or None for a path row, inner form)
        self.secs: list[tuple[int, np.ndarray | None, bool]] = []
        self.keys: list[tuple[Any, ...]] = []
        self._base_columns()
        self._base_rows()
        self.add_edges(self._core(k, route))
        # the sets every route better than ``incumbent`` leaves (:mod:`.improving`)
        self.rank, self.last = (nested_ranks(data, incumbent) if incumbent is not None
                                else (np.zeros(self.n, dtype=np.int64), -1))
        self.leave_rows = 0

    # -- columns and rows -------------------------------------------------------------
    def _base_columns(self) -> None:
        data = self.data
        stops = list(data.stops)
        self.ycol = {v: i for i, v in enumerate(stops)}
        self.ycol_at[[self.pos[v] for v in stops]] = np.arange(len(stops))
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

    def edges_along(self, nodes: Sequence[int]) -> np.ndarray:
        """The index of the usable edge between each consecutive pair of ``nodes``
        (instance indices), -1 where there is none (a binary search on the edges' keys
        ``a * n + b``)."""
        if len(nodes) < 2 or self.ea.size == 0:
            return np.zeros(0, dtype=np.int64)
        pu = np.array([self.pos[int(v)] for v in nodes[:-1]])
        pv = np.array([self.pos[int(v)] for v in nodes[1:]])
        key = np.minimum(pu, pv) * self.n + np.maximum(pu, pv)
        have = self.ea * self.n + self.eb
        order = np.argsort(have)  # the start-end edge comes last, out of key order
        at = np.minimum(np.searchsorted(have[order], key), have.size - 1)
        return np.where(have[order[at]] == key, order[at], -1)

    def route_edges(self, route: Sequence[int] | None) -> np.ndarray:
        """The usable edges a route (instance indices) uses."""
        found = self.edges_along(route or [])
        return found[found >= 0]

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
        edges = self.edges_along(nodes)
        if np.any(edges < 0) or np.any(self.column[edges] < 0):
            return  # not LP edges after all: leave the cut out
        cols = self.column[edges].tolist()
        inner = [self.ycol[v] for v in nodes[1:-1]]
        row = self._add_row(-INF, 0, [*cols, *inner], [*([1.0] * len(cols)),
                                                      *([-1.0] * len(inner))])
        self.secs.append((row, None, False))
        self.keys.append(key)

    def _split(self, subset: frozenset[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(mask, cut, inner)``: the node mask of ``subset`` (instance indices) and the
        edges of the LP with one end in it and with both."""
        m = np.zeros(self.n, dtype=bool)
        m[[self.pos[v] for v in subset]] = True
        live = np.flatnonzero(self.column >= 0)
        ina, inb = m[self.ea[live]], m[self.eb[live]]
        return m, live[ina != inb], live[ina & inb]

    def add_cut(self, key: tuple[Any, ...]) -> None:
        subset, k = key[0], key[1]
        covered = len(key) > 2 and key[2]
        m, cut, inner = self._split(subset)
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

    def add_leave(self, key: LeaveSet) -> None:
        """The row ``x(delta(W)) >= 2`` of a :class:`.improving.LeaveSet`."""
        m, cut, _ = self._split(key.inside)
        row = self._add_row(2.0, INF, [*self.column[cut]], [1.0] * cut.size)
        self.secs.append((row, m, False))
        self.keys.append((key,))
        self.leave_rows += 1

    # -- solving, separating, pricing --------------------------------------------------
    def solve(self, seconds: float | None) -> bool:
        set_run_limit(self.h, seconds)
        self.h.run()
        return self.h.getModelStatus() == highspy.HighsModelStatus.kOptimal

    def separate(self, cuts: bool = True) -> int:
        """Add the violated logical rows and (with ``cuts``) GSECs and covering cuts, and the
        most violated row of a set every route better than the incumbent leaves
        (:mod:`.improving`, with an incumbent); when none of those is violated,
        infeasible-path rows (with ``path_cuts``)."""
        sol = self.h.getSolution()
        x = np.asarray(sol.col_value)
        live = np.flatnonzero(self.column >= 0)
        xe = x[self.column[live]]
        added = 0
        both = live[self.both_stops[live]]
        xb = x[self.column[both]]
        for ends in (self.ea, self.eb):
            yv = x[self.ycol_at[ends[both]]]
            for t in both[xb > yv + LOGICAL_TOL]:
                key = (int(t), int(ends[t]))
                if key not in self.logical:
                    self.logical.add(key)
                    self._add_row(-INF, 0, [int(self.column[t]), int(self.ycol_at[ends[t]])],
                                  [1.0, -1.0])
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
        # in every round, beside the GSECs: a row that waited for a round without a
        # violated GSEC came late (or never) where the GSEC rounds are many
        k = most_violated(self.rank, self.last, self.ea[live], self.eb[live], xe)
        if k is not None:
            self.add_leave(leave_set(data, self.rank, k))
            added += 1
        if keys or k is not None or not self.path_cuts:
            return added + len(keys)
        paths = path_cuts_of(SupportGraph(data.nodes, ends, xe, 1e-2), data, y)
        for key in paths:
            self.add_path(key)
        return added + len(paths)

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
