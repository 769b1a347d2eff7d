"""Flow formulations of BC-TSP / BC-CSP: single-commodity (``scf``) and multi-commodity (``mcf``).

Both sit on the directed arc model of :mod:`.directed` (arcs ``x``, visits ``y``, degree and
budget rows) and forbid subtours with flows from the start that the visited stops consume:

- ``scf`` (Gavish & Graves 1978): one commodity, ``f[i, j] >= 0``; the start sends
  ``sum(y)`` units, each visited stop keeps one, and ``f[i, j] <= (|V| - 1) x[i, j]``
  (``|V|`` on arcs out of the start). :math:`O(n^2)` variables and rows.
- ``mcf`` (Wong 1980; the disaggregated flow): one commodity per stop ``k``,
  ``g[k, i, j] in [0, 1]``; ``y[k]`` units go from the start to ``k`` over arcs with
  ``g[k, i, j] <= x[i, j]``. By max-flow/min-cut its LP is the directed subtour
  relaxation. :math:`O(n^3)` variables and rows: meant for small fields (about 40 stops).

No flow enters the end: the last stop keeps the last unit. Commodity ``k`` never leaves
``k``, so aggregating the ``g`` of an ``mcf`` solution gives an ``scf`` solution: the ``mcf``
LP bound is never above the ``scf`` one (a theorem; see ``docs/models.md``).

References
----------
B. Gavish and S. C. Graves, *The travelling salesman problem and related problems*,
Working Paper OR-078-78, MIT Operations Research Center (1978).
R. T. Wong, *Integer programming formulations of the traveling salesman problem*,
Proceedings of the IEEE International Conference of Circuits and Computers (1980) 149-152.
"""

from __future__ import annotations

from collections.abc import Sequence

import pyomo.environ as pyo

from dcr_opt.instance import Instance
from dcr_opt.solution import Problem

from .directed import build_core, end_label, route_from_values, set_route
from .objective import add_objective, set_cover_start

__all__ = ["build_scf", "build_mcf", "route_from_values", "set_scf_start", "set_mcf_start"]


def _flow_arcs(m: pyo.ConcreteModel) -> list[tuple[int, int]]:
    """Arcs that can carry flow: all but those into the end."""
    end = end_label(m.dcr)
    return [(i, j) for i, j in m.A if j != end]


def build_scf(instance: Instance, problem: Problem | str, budget: float) -> pyo.ConcreteModel:
    """Build the single-commodity flow model (method ``scf``).

    Returns
    -------
    pyomo.environ.ConcreteModel
        The directed core (``x``, ``y``), the flow ``f`` on ``FA``, the rows ``supply``,
        ``consume`` and ``capacity``, and the objective ``packets``.

    Examples
    --------
    >>> from dcr_opt import Instance
    >>> inst = Instance.from_points("toy", (0, 0), [(1, 3, 4, 10), (2, 6, 8, 5)])
    >>> m = build_scf(inst, "tsp", 20.0)
    >>> sorted(m.FA)
    [(0, 1), (0, 2), (1, 2), (2, 1)]
    """
    m = build_core(instance, problem, budget, "scf")
    s, nv = m.dcr.s, max(1, len(m.V))
    m.FA = pyo.Set(initialize=_flow_arcs(m), dimen=2, ordered=True)
    m.f = pyo.Var(m.FA, bounds=(0, nv))
    out_f: dict[int, list] = {}
    in_f: dict[int, list] = {}
    for i, j in m.FA:
        out_f.setdefault(i, []).append((i, j))
        in_f.setdefault(j, []).append((i, j))
    m.supply = pyo.Constraint(rule=lambda m: sum(m.f[a] for a in out_f.get(s, []))
                              == sum(m.y[k] for k in m.V) if len(m.V) else pyo.Constraint.Skip)

    def consume_rule(m, k):
        return (sum(m.f[a] for a in in_f.get(k, [])) - sum(m.f[a] for a in out_f.get(k, []))
                == m.y[k])

    m.consume = pyo.Constraint(m.V, rule=consume_rule)
    m.capacity = pyo.Constraint(
        m.FA, rule=lambda m, i, j: m.f[i, j] <= (nv if i == s else nv - 1) * m.x[i, j])
    add_objective(m, m.dcr)
    return m


def build_mcf(instance: Instance, problem: Problem | str, budget: float) -> pyo.ConcreteModel:
    """Build the multi-commodity flow model (method ``mcf``).

    Returns
    -------
    pyomo.environ.ConcreteModel
        The directed core (``x``, ``y``), the flows ``g[k, i, j]`` on ``CA``, the rows
        ``source``, ``sink``, ``conserve`` and ``capacity``, and the objective ``packets``.

    Examples
    --------
    >>> from dcr_opt import Instance
    >>> inst = Instance.from_points("toy", (0, 0), [(1, 3, 4, 10), (2, 6, 8, 5)])
    >>> m = build_mcf(inst, "tsp", 20.0)
    >>> sorted(m.CA)
    [(1, 0, 1), (1, 0, 2), (1, 2, 1), (2, 0, 1), (2, 0, 2), (2, 1, 2)]
    """
    m = build_core(instance, problem, budget, "mcf")
    s = m.dcr.s
    flow_arcs = _flow_arcs(m)
    m.CA = pyo.Set(initialize=[(k, i, j) for k in m.V for i, j in flow_arcs if i != k],
                   dimen=3, ordered=True)
    m.g = pyo.Var(m.CA, bounds=(0, 1))
    out_g: dict[tuple[int, int], list] = {}
    in_g: dict[tuple[int, int], list] = {}
    for k, i, j in m.CA:
        out_g.setdefault((k, i), []).append((k, i, j))
        in_g.setdefault((k, j), []).append((k, i, j))
    m.source = pyo.Constraint(
        m.V, rule=lambda m, k: sum(m.g[c] for c in out_g.get((k, s), [])) == m.y[k])
    m.sink = pyo.Constraint(
        m.V, rule=lambda m, k: sum(m.g[c] for c in in_g.get((k, k), [])) == m.y[k])
    m.KV = pyo.Set(initialize=[(k, i) for k in m.V for i in m.V if i != k], dimen=2,
                   ordered=True)
    m.conserve = pyo.Constraint(
        m.KV, rule=lambda m, k, i: sum(m.g[c] for c in in_g.get((k, i), []))
        == sum(m.g[c] for c in out_g.get((k, i), [])))
    m.capacity = pyo.Constraint(m.CA, rule=lambda m, k, i, j: m.g[k, i, j] <= m.x[i, j])
    add_objective(m, m.dcr)
    return m


def set_scf_start(m: pyo.ConcreteModel, route: Sequence[int]) -> None:
    """Arcs, visits, flows (the stops still to visit) and coverage of a route."""
    for v in m.f.values():
        v.set_value(0)
    used = [a for a in set_route(m, route) if a in m.f]
    for pos, a in enumerate(used):
        m.f[a].set_value(len(used) - pos, skip_validation=True)
    set_cover_start(m, m.dcr)


def set_mcf_start(m: pyo.ConcreteModel, route: Sequence[int]) -> None:
    """Arcs, visits, each stop's commodity along the route up to it, and coverage."""
    for v in m.g.values():
        v.set_value(0)
    used = [a for a in set_route(m, route) if a[1] != end_label(m.dcr)]
    for pos, (_, k) in enumerate(used):
        for i, j in used[:pos + 1]:
            m.g[k, i, j].set_value(1, skip_validation=True)
    set_cover_start(m, m.dcr)
