"""The directed arc model that MTZ, MTZ-DL, SCF and MCF share: arcs, visits, degree, budget.

Directed arcs ``x[i, j]`` and visit variables ``y[k]``. When the route returns to its start
the end is a copy of the depot (label :func:`end_label`), so every route is a path from
``s`` to the end; the arc ``(s, end)`` is the empty tour (closed) or the direct start-end
path. One arc leaves the start, one reaches the end, and a stop has one arc in and one out
when visited. What forbids subtours is each formulation's own (order variables, flows).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import pyomo.environ as pyo

from dcr_opt.instance import Instance
from dcr_opt.solution import Problem

from .data import FormulationData


def end_label(data: FormulationData) -> int:
    """Label of the end node in the model: the end itself, or a copy of a closed depot."""
    return data.instance.size if data.closed else data.t


def arcs(data: FormulationData) -> list[tuple[int, int]]:
    """The arcs a route within the budget can use (pruned with shortest paths)."""
    s, end = data.s, end_label(data)
    stops = data.stops
    out = [(s, end)]  # the empty tour (closed) or the direct start-end path
    out += [(s, j) for j in stops]
    out += [(i, end) for i in stops]
    idx = {v: k + 1 for k, v in enumerate(stops)}  # positions of stops in data.nodes
    mask = data.arc_mask
    out += [(i, j) for i in stops for j in stops if i != j and mask[idx[i], idx[j]]]
    return out


def arc_length(data: FormulationData, i: int, j: int) -> float:
    d = data.instance.dist
    end = end_label(data)
    jj = data.t if j == end else j
    return 0.0 if (data.closed and i == data.s and j == end) else float(d[i, jj])


def build_core(instance: Instance, problem: Problem | str, budget: float,
               name: str) -> pyo.ConcreteModel:
    """The shared model: ``x`` (arcs ``A``), ``y`` (stops ``V``), degree and budget rows.

    Also sets ``m.SA`` (arcs between two stops), ``m.out_arcs`` / ``m.in_arcs`` (arcs by
    tail / head) and ``m.dcr`` (the :class:`FormulationData`). The objective is added by
    the formulation (:func:`.objective.add_objective`) after its own rows.
    """
    data = FormulationData(instance, Problem.parse(problem), float(budget))
    s, end = data.s, end_label(data)
    m = pyo.ConcreteModel(name=f"{name}[{instance.name}]")
    m.dcr = data
    m.V = pyo.Set(initialize=data.stops, ordered=True)
    m.A = pyo.Set(initialize=arcs(data), dimen=2, ordered=True)
    m.x = pyo.Var(m.A, within=pyo.Binary)
    m.y = pyo.Var(m.V, within=pyo.Binary)
    m.out_arcs, m.in_arcs = {}, {}
    for i, j in m.A:
        m.out_arcs.setdefault(i, []).append((i, j))
        m.in_arcs.setdefault(j, []).append((i, j))
    m.leave_start = pyo.Constraint(expr=sum(m.x[a] for a in m.out_arcs.get(s, [])) == 1)
    m.reach_end = pyo.Constraint(expr=sum(m.x[a] for a in m.in_arcs.get(end, [])) == 1)
    m.flow_in = pyo.Constraint(
        m.V, rule=lambda m, k: sum(m.x[a] for a in m.in_arcs.get(k, [])) == m.y[k])
    m.flow_out = pyo.Constraint(
        m.V, rule=lambda m, k: sum(m.x[a] for a in m.out_arcs.get(k, [])) == m.y[k])
    m.budget = pyo.Constraint(
        expr=sum(arc_length(data, i, j) * m.x[i, j] for i, j in m.A) <= data.cap)
    stops = set(data.stops)
    m.SA = pyo.Set(initialize=[(i, j) for i, j in m.A if i in stops and j in stops],
                   dimen=2, ordered=True)
    return m


def route_from_values(m: pyo.ConcreteModel, val: Callable[[pyo.Var], float]
                      ) -> tuple[list[int] | None, list[list[int]]]:
    """Follow the arcs from the start: (route as indices, subtours).

    The directed formulations have no subtours; the list is returned for the common
    interface.
    """
    data: FormulationData = m.dcr
    succ = {i: j for (i, j) in m.A if val(m.x[i, j]) > 0.5}
    end = end_label(data)
    route, here, seen = [data.s], data.s, set()
    while here != end:
        if here in seen or here not in succ:
            return None, []
        seen.add(here)
        here = succ[here]
        route.append(here)
    route[-1] = data.t
    return route, []


def set_route(m: pyo.ConcreteModel, route: Sequence[int]) -> list[tuple[int, int]]:
    """Set ``x`` and ``y`` to a route (instance indices); return its arcs (model labels).

    Bounds are not checked: the driver may have fixed some of the route's variables to 0
    (reduced-cost fixing) and then does not pass the values on as a MIP start.
    """
    end = end_label(m.dcr)
    for v in m.x.values():
        v.set_value(0)
    for v in m.y.values():
        v.set_value(0)
    labels = [*route[:-1], end]
    used = list(zip(labels[:-1], labels[1:], strict=True))
    for i, j in used:
        if (i, j) not in m.x:
            raise KeyError(f"arc {i}->{j} is not in the model")
        m.x[i, j].set_value(1, skip_validation=True)
        if j != end:
            m.y[j].set_value(1, skip_validation=True)
    return used
