"""LP relaxation bounds computed with cvxpy, independently of the Pyomo models.

The same relaxations as the Pyomo formulations before any cut (``root_lp_bound``), stated
again in matrix form from :class:`FormulationData`, so the two implementations check
each other. cvxpy cannot take MIP starts or add rows to a live model, so it serves only
for these bounds.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from dcr_opt.errors import DcrError
from dcr_opt.instance import Instance
from dcr_opt.solution import Problem

from .data import FormulationData
from .directed import arc_length, arcs, end_label
from .lazy import _edges


def _objective(data: FormulationData, y: cp.Variable, stop_pos: dict[int, int]
               ) -> tuple[cp.Expression, list]:
    cons = []
    if data.csp:
        js = sorted(data.cover)
        if not js:
            return cp.Constant(data.constant), cons
        z = cp.Variable(len(js))
        rows, cols = [], []
        for r, j in enumerate(js):
            for i in data.cover[j]:
                rows.append(r)
                cols.append(stop_pos[i])
        cov = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(js), y.shape[0]))
        cons += [z >= 0, z <= 1, z <= cov @ y]
        prizes = np.array([data.prize(j) for j in js], dtype=float)
        return data.constant + prizes @ z, cons
    prizes = np.array([data.prize(v) for v in data.stops], dtype=float)
    return data.constant + prizes @ y, cons


def _solve(objective: cp.Expression, cons: list) -> float:
    prob = cp.Problem(cp.Maximize(objective), cons)
    prob.solve(solver=cp.HIGHS)
    if prob.status not in ("optimal", "optimal_inaccurate"):
        raise DcrError(f"cvxpy LP relaxation ended with status {prob.status}")
    return float(prob.value)


class _Directed:
    """The directed core in matrix form: ``x`` over ``arcs``, ``y`` over the stops, the
    degree, start, end and budget rows (``cons``)."""

    def __init__(self, data: FormulationData) -> None:
        self.data = data
        self.arcs = arcs(data)
        self.stops = list(data.stops)
        self.pos = {v: k for k, v in enumerate(self.stops)}
        na, ns = len(self.arcs), len(self.stops)
        self.x = cp.Variable(na)
        self.y = cp.Variable(ns) if ns else None
        s, end = data.s, end_label(data)
        self.end = end
        out_s = np.array([1.0 if i == s else 0.0 for i, _ in self.arcs])
        in_t = np.array([1.0 if j == end else 0.0 for _, j in self.arcs])
        lengths = np.array([arc_length(data, i, j) for i, j in self.arcs])
        x = self.x
        self.cons = [x >= 0, x <= 1, out_s @ x == 1, in_t @ x == 1, lengths @ x <= data.cap]
        if ns:
            self.cons += [self.y >= 0, self.y <= 1,
                          self.incidence(1) @ x == self.y, self.incidence(0) @ x == self.y]

    def incidence(self, end: int, arcs_: list[tuple[int, int]] | None = None) -> sp.csr_matrix:
        """Stops x arcs: 1 where the stop is the arc's tail (``end=0``) or head (1)."""
        arcs_ = self.arcs if arcs_ is None else arcs_
        rows, cols = [], []
        for a, arc in enumerate(arcs_):
            if arc[end] in self.pos:
                rows.append(self.pos[arc[end]])
                cols.append(a)
        return sp.csr_matrix((np.ones(len(rows)), (rows, cols)),
                             shape=(len(self.stops), len(arcs_)))

    def solve(self, extra: list) -> float:
        if not self.stops:
            return _solve(cp.Constant(self.data.constant), self.cons)
        obj, cover = _objective(self.data, self.y, self.pos)
        return _solve(obj, self.cons + cover + extra)


def _select(rows: list[int], cols: list[int], shape: tuple[int, int]) -> sp.csr_matrix:
    return sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=shape)


def mtz_lp_bound(instance: Instance, problem: Problem | str, budget: float,
                 lifted: bool = False) -> float:
    """LP relaxation of the MTZ model (``lifted`` for ``mtz-dl``)."""
    core = _Directed(FormulationData(instance, Problem.parse(problem), float(budget)))
    pos, ns, na = core.pos, len(core.stops), len(core.arcs)
    if ns == 0:
        return core.solve([])
    n, x, y = max(1, ns), core.x, core.y
    u = cp.Variable(ns)
    cons = [u <= n, u >= y] if lifted else [u <= n, u >= 1]
    if lifted:
        cons += [u <= n * y]
    sensor = [(a, i, j) for a, (i, j) in enumerate(core.arcs) if i in pos and j in pos]
    if sensor:
        index = {(i, j): a for a, i, j in sensor}
        k = len(sensor)
        ui = _select(list(range(k)), [pos[i] for _, i, _ in sensor], (k, ns))
        uj = _select(list(range(k)), [pos[j] for _, _, j in sensor], (k, ns))
        xa = _select(list(range(k)), [a for a, _, _ in sensor], (k, na))
        if lifted:
            back = [(r, index[(j, i)]) for r, (_, i, j) in enumerate(sensor) if (j, i) in index]
            xb = _select([b[0] for b in back], [b[1] for b in back], (k, na))
            cons += [ui @ u - uj @ u + n * (xa @ x) + (n - 2) * (xb @ x) <= n - 1]
        else:
            cons += [ui @ u - uj @ u + 1 <= n * (1 - xa @ x)]
    return core.solve(cons)


def scf_lp_bound(instance: Instance, problem: Problem | str, budget: float) -> float:
    """LP relaxation of the single-commodity flow model (``scf``)."""
    core = _Directed(FormulationData(instance, Problem.parse(problem), float(budget)))
    ns = len(core.stops)
    if ns == 0:
        return core.solve([])
    s = core.data.s
    fa = [(a, arc) for a, arc in enumerate(core.arcs) if arc[1] != core.end]
    f = cp.Variable(len(fa))
    flow_arcs = [arc for _, arc in fa]
    xa = _select(list(range(len(fa))), [a for a, _ in fa], (len(fa), len(core.arcs)))
    cap = np.array([ns if i == s else ns - 1 for i, _ in flow_arcs], dtype=float)
    from_s = np.array([1.0 if i == s else 0.0 for i, _ in flow_arcs])
    net = core.incidence(1, flow_arcs) - core.incidence(0, flow_arcs)
    return core.solve([f >= 0, f <= cp.multiply(cap, xa @ core.x), from_s @ f == cp.sum(core.y),
                       net @ f == core.y])


def mcf_lp_bound(instance: Instance, problem: Problem | str, budget: float) -> float:
    """LP relaxation of the multi-commodity flow model (``mcf``): one flow per stop."""
    core = _Directed(FormulationData(instance, Problem.parse(problem), float(budget)))
    if not core.stops:
        return core.solve([])
    s, cons = core.data.s, []
    for k in core.stops:
        fa = [(a, arc) for a, arc in enumerate(core.arcs) if arc[1] != core.end and arc[0] != k]
        g = cp.Variable(len(fa))
        flow_arcs = [arc for _, arc in fa]
        xa = _select(list(range(len(fa))), [a for a, _ in fa], (len(fa), len(core.arcs)))
        from_s = np.array([1.0 if i == s else 0.0 for i, _ in flow_arcs])
        net = (core.incidence(1, flow_arcs) - core.incidence(0, flow_arcs)) @ g
        yk = core.y[core.pos[k]]
        others = [p for v, p in core.pos.items() if v != k]
        cons += [g >= 0, g <= xa @ core.x, from_s @ g == yk, net[core.pos[k]] == yk]
        if others:
            cons += [net[others] == 0]
    return core.solve(cons)


def lazy_lp_bound(instance: Instance, problem: Problem | str, budget: float,
                  conflict_rows: bool = True) -> float:
    """LP relaxation of the undirected model without subtour cuts (with its conflict rows
    unless ``conflict_rows`` is false, as ``ExactSettings.conflict_rows``)."""
    data = FormulationData(instance, Problem.parse(problem), float(budget))
    edges = _edges(data)
    stops = list(data.stops)
    pos = {v: k for k, v in enumerate(stops)}
    ne, ns = len(edges), len(stops)
    s, t = data.s, data.t
    x = cp.Variable(ne)
    d = instance.dist
    ub = np.array([2.0 if data.closed and s in e else 1.0 for e in edges])
    lengths = np.array([float(d[i, j]) for i, j in edges])
    cons = [x >= 0, x <= ub, lengths @ x <= data.cap]
    at_s = np.array([1.0 if s in e else 0.0 for e in edges])
    if ns == 0:
        cons += [at_s @ x == (0 if data.closed else 1)]
        return _solve(cp.Constant(data.constant), cons)
    y = cp.Variable(ns)
    rows, cols = [], []
    for a, (i, j) in enumerate(edges):
        for v in (i, j):
            if v in pos:
                rows.append(pos[v])
                cols.append(a)
    inc = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(ns, ne))
    cons += [y >= 0, y <= 1, inc @ x == 2 * y]
    top: cp.Expression = cp.Constant(1.0)
    if data.closed:
        top = y0 = cp.Variable()
        cons += [y0 >= 0, y0 <= 1, at_s @ x == 2 * y0, y <= y0]
    else:
        at_t = np.array([1.0 if t in e else 0.0 for e in edges])
        cons += [at_s @ x == 1, at_t @ x == 1]
    if conflict_rows:
        cons += [sum(y[pos[v]] for v in c) <= top for c in data.conflict_cliques]
    sensor = [(a, i, j) for a, (i, j) in enumerate(edges) if i in pos and j in pos]
    if sensor:
        k = len(sensor)
        xa = sp.csr_matrix((np.ones(k), (range(k), [a for a, _, _ in sensor])), (k, ne))
        yi = sp.csr_matrix((np.ones(k), (range(k), [pos[i] for _, i, _ in sensor])), (k, ns))
        yj = sp.csr_matrix((np.ones(k), (range(k), [pos[j] for _, _, j in sensor])), (k, ns))
        cons += [xa @ x <= yi @ y, xa @ x <= yj @ y]
    obj, extra = _objective(data, y, pos)
    return _solve(obj, cons + extra)


LP_BOUNDS = {"mtz": mtz_lp_bound, "mtz-dl": lambda i, p, b: mtz_lp_bound(i, p, b, lifted=True),
             "lazy": lazy_lp_bound, "scf": scf_lp_bound, "mcf": mcf_lp_bound}
