"""MTZ formulation of BC-TSP / BC-CSP (thesis chapter 3, eqs. 2-8), corrected.

Directed arcs ``x[i, j]``, visit variables ``y[k]`` and Miller-Tucker-Zemlin order
variables ``u[k]``. The thesis's model breaks when the route returns to its start (its
constraint (4) asks for an arc out of ``s`` and one into ``t = s`` while (3)-(8) never
close the tour); here the end is a copy of the depot (label :data:`END_COPY` offset),
and the objective counts each collected packet once through ``y`` (BC-TSP) or the
coverage variables ``z`` (BC-CSP).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import pyomo.environ as pyo

from dcr_opt.instance import Instance
from dcr_opt.solution import Problem

from .data import FormulationData
from .objective import add_objective, set_cover_start


def end_label(data: FormulationData) -> int:
    """Label of the end node in the model: the end itself, or a copy of a closed depot."""
    return data.instance.size if data.closed else data.t


def _arcs(data: FormulationData) -> list[tuple[int, int]]:
    s, end = data.s, end_label(data)
    stops = data.stops
    arcs = [(s, end)]  # the empty tour (closed) or the direct start-end path
    arcs += [(s, j) for j in stops]
    arcs += [(i, end) for i in stops]
    idx = {v: k + 1 for k, v in enumerate(stops)}  # positions of stops in data.nodes
    mask = data.arc_mask
    arcs += [(i, j) for i in stops for j in stops if i != j and mask[idx[i], idx[j]]]
    return arcs


def arc_length(data: FormulationData, i: int, j: int) -> float:
    d = data.instance.dist
    end = end_label(data)
    jj = data.t if j == end else j
    return 0.0 if (data.closed and i == data.s and j == end) else float(d[i, jj])


def build_model(instance: Instance, problem: Problem | str, budget: float, *,
                lifted: bool = False) -> pyo.ConcreteModel:
    """Build the MTZ model.

    Parameters
    ----------
    instance
        The problem data.
    problem
        ``"tsp"`` or ``"csp"``.
    budget
        Budget as a distance.
    lifted
        Replace the thesis's order rows (8) by the Desrochers-Laporte lifting
        ``u_i - u_j + n x_ij + (n - 2) x_ji <= n - 1`` and link the order to the visits
        (``y_k <= u_k <= n y_k``); method ``mtz-dl``. Same integer solutions, a
        stronger LP.

    Returns
    -------
    pyomo.environ.ConcreteModel
        With ``x`` (arcs), ``y`` (stops), ``u`` (order), ``z`` (BC-CSP coverage) and the
        objective ``packets``; ``m.dcr`` holds the :class:`FormulationData`.

    Notes
    -----
    Arcs that no route within the budget can use (``d(s,i) + d(i,j) + d(j,t) > B``) and
    unreachable sensors are left out. :math:`O(n^2)` arcs and MTZ rows.

    Examples
    --------
    >>> from dcr_opt import Instance
    >>> inst = Instance.from_points("toy", (0, 0), [(1, 3, 4, 10), (2, 6, 8, 5)])
    >>> m = build_model(inst, "tsp", 20.0)
    >>> sorted(m.y)
    [1, 2]
    """
    data = FormulationData(instance, Problem.parse(problem), float(budget))
    s, end = data.s, end_label(data)
    m = pyo.ConcreteModel(name=f"mtz[{instance.name}]")
    m.dcr = data
    m.V = pyo.Set(initialize=data.stops, ordered=True)
    m.A = pyo.Set(initialize=_arcs(data), dimen=2, ordered=True)
    m.x = pyo.Var(m.A, within=pyo.Binary)
    m.y = pyo.Var(m.V, within=pyo.Binary)
    n = max(1, len(data.stops))
    m.u = pyo.Var(m.V, bounds=(0 if lifted else 1, n))
    out_arcs: dict[int, list] = {}
    in_arcs: dict[int, list] = {}
    for i, j in m.A:
        out_arcs.setdefault(i, []).append((i, j))
        in_arcs.setdefault(j, []).append((i, j))

    m.leave_start = pyo.Constraint(expr=sum(m.x[a] for a in out_arcs.get(s, [])) == 1)
    m.reach_end = pyo.Constraint(expr=sum(m.x[a] for a in in_arcs.get(end, [])) == 1)

    def flow_in_rule(m, k):
        return sum(m.x[a] for a in in_arcs.get(k, [])) == m.y[k]

    def flow_out_rule(m, k):
        return sum(m.x[a] for a in out_arcs.get(k, [])) == m.y[k]

    m.flow_in = pyo.Constraint(m.V, rule=flow_in_rule)
    m.flow_out = pyo.Constraint(m.V, rule=flow_out_rule)
    m.budget = pyo.Constraint(
        expr=sum(arc_length(data, i, j) * m.x[i, j] for i, j in m.A) <= data.cap)

    sensor_arcs = [(i, j) for i, j in m.A if i in data.stops and j in data.stops]

    def mtz_rule(m, i, j):
        return m.u[i] - m.u[j] + 1 <= n * (1 - m.x[i, j])

    def lifted_rule(m, i, j):
        back = m.x[j, i] if (j, i) in m.A else 0
        return m.u[i] - m.u[j] + n * m.x[i, j] + (n - 2) * back <= n - 1

    m.SA = pyo.Set(initialize=sensor_arcs, dimen=2, ordered=True)
    m.mtz = pyo.Constraint(m.SA, rule=lifted_rule if lifted else mtz_rule)
    if lifted:
        m.order_low = pyo.Constraint(m.V, rule=lambda m, k: m.u[k] >= m.y[k])
        m.order_high = pyo.Constraint(m.V, rule=lambda m, k: m.u[k] <= n * m.y[k])
    add_objective(m, data)
    return m




def route_from_values(m: pyo.ConcreteModel, val: Callable[[pyo.Var], float]
                      ) -> tuple[list[int] | None, list[list[int]]]:
    """Follow the arcs from the start: (route as indices, subtours).

    MTZ solutions have no subtours; the list is returned for the common interface.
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


def set_start(m: pyo.ConcreteModel, route: Sequence[int]) -> None:
    """Set variable values to the route (instance indices from start to end).

    Bounds are not checked: the driver may have fixed some of the route's variables to 0
    (reduced-cost fixing) and then does not pass the values on as a MIP start.
    """
    data: FormulationData = m.dcr
    end = end_label(data)
    for v in m.x.values():
        v.set_value(0)
    for v in m.y.values():
        v.set_value(0)
    labels = [*route[:-1], end]
    for v in m.u.values():
        v.set_value(None)
    for pos, (i, j) in enumerate(zip(labels[:-1], labels[1:], strict=True)):
        if (i, j) not in m.x:
            raise KeyError(f"arc {i}->{j} is not in the model")
        m.x[i, j].set_value(1, skip_validation=True)
        if j != end:
            m.y[j].set_value(1, skip_validation=True)
            m.u[j].set_value(pos + 1)
    for k in m.V:
        if not m.y[k].value:
            m.u[k].set_value(m.u[k].lb)
    set_cover_start(m, data)

