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
from .lazy import _edges
from .mtz import _arcs, arc_length, end_label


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


def mtz_lp_bound(instance: Instance, problem: Problem | str, budget: float,
                 lifted: bool = False) -> float:
    """LP relaxation of the MTZ model (``lifted`` for ``mtz-dl``)."""
    data = FormulationData(instance, Problem.parse(problem), float(budget))
    arcs = _arcs(data)
    stops = list(data.stops)
    pos = {v: k for k, v in enumerate(stops)}
    na, ns = len(arcs), len(stops)
    x = cp.Variable(na)
    y = cp.Variable(ns) if ns else None
    s, end = data.s, end_label(data)
    out_s = np.array([1.0 if i == s else 0.0 for i, _ in arcs])
    in_t = np.array([1.0 if j == end else 0.0 for _, j in arcs])
    lengths = np.array([arc_length(data, i, j) for i, j in arcs])
    cons = [x >= 0, x <= 1, out_s @ x == 1, in_t @ x == 1, lengths @ x <= data.cap]
    if ns == 0:
        return _solve(cp.Constant(data.constant), cons)
    n = max(1, ns)
    u = cp.Variable(ns)
    r_in, c_in, r_out, c_out = [], [], [], []
    for a, (i, j) in enumerate(arcs):
        if j in pos:
            r_in.append(pos[j])
            c_in.append(a)
        if i in pos:
            r_out.append(pos[i])
            c_out.append(a)
    inc_in = sp.csr_matrix((np.ones(len(r_in)), (r_in, c_in)), shape=(ns, na))
    inc_out = sp.csr_matrix((np.ones(len(r_out)), (r_out, c_out)), shape=(ns, na))
    cons += [y >= 0, y <= 1, inc_in @ x == y, inc_out @ x == y, u <= n]
    cons += [u >= y] if lifted else [u >= 1]
    if lifted:
        cons += [u <= n * y]
    sensor = [(a, i, j) for a, (i, j) in enumerate(arcs) if i in pos and j in pos]
    if sensor:
        index = {(i, j): a for a, i, j in sensor}
        k = len(sensor)
        ui = sp.csr_matrix((np.ones(k), (range(k), [pos[i] for _, i, _ in sensor])), (k, ns))
        uj = sp.csr_matrix((np.ones(k), (range(k), [pos[j] for _, _, j in sensor])), (k, ns))
        xa = sp.csr_matrix((np.ones(k), (range(k), [a for a, _, _ in sensor])), (k, na))
        if lifted:
            back = [(r, index[(j, i)]) for r, (_, i, j) in enumerate(sensor) if (j, i) in index]
            xb = sp.csr_matrix((np.ones(len(back)), ([b[0] for b in back],
                                                     [b[1] for b in back])), (k, na))
            cons += [ui @ u - uj @ u + n * (xa @ x) + (n - 2) * (xb @ x) <= n - 1]
        else:
            cons += [ui @ u - uj @ u + 1 <= n * (1 - xa @ x)]
    obj, extra = _objective(data, y, pos)
    return _solve(obj, cons + extra)


def lazy_lp_bound(instance: Instance, problem: Problem | str, budget: float) -> float:
    """LP relaxation of the undirected model without subtour cuts."""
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
    if data.closed:
        y0 = cp.Variable()
        cons += [y0 >= 0, y0 <= 1, at_s @ x == 2 * y0, y <= y0]
    else:
        at_t = np.array([1.0 if t in e else 0.0 for e in edges])
        cons += [at_s @ x == 1, at_t @ x == 1]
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
             "lazy": lazy_lp_bound}
