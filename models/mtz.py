"""MTZ formulation of BC-TSP / BC-CSP (thesis chapter 3, eqs. 2-8), corrected.

Directed arcs ``x[i, j]``, visit variables ``y[k]`` (:mod:`.directed`) and
Miller-Tucker-Zemlin order variables ``u[k]``. The thesis's model breaks when the route
returns to its start (its
constraint (4) asks for an arc out of ``s`` and one into ``t = s`` while (3)-(8) never
close the tour); here the end is a copy of the depot (label :data:`END_COPY` offset),
and the objective counts each collected packet once through ``y`` (BC-TSP) or the
coverage variables ``z`` (BC-CSP).
"""

from __future__ import annotations

from collections.abc import Sequence

import pyomo.environ as pyo

from dcr_opt.instance import Instance
from dcr_opt.solution import Problem

from .data import FormulationData
from .directed import build_core, end_label, route_from_values, set_route
from .objective import add_objective, set_cover_start

__all__ = ["build_model", "route_from_values", "set_start"]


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
    m = build_core(instance, problem, budget, "mtz-dl" if lifted else "mtz")
    data: FormulationData = m.dcr
    n = max(1, len(data.stops))
    m.u = pyo.Var(m.V, bounds=(0 if lifted else 1, n))

    def mtz_rule(m, i, j):
        return m.u[i] - m.u[j] + 1 <= n * (1 - m.x[i, j])

    def lifted_rule(m, i, j):
        back = m.x[j, i] if (j, i) in m.A else 0
        return m.u[i] - m.u[j] + n * m.x[i, j] + (n - 2) * back <= n - 1

    m.mtz = pyo.Constraint(m.SA, rule=lifted_rule if lifted else mtz_rule)
    if lifted:
        m.order_low = pyo.Constraint(m.V, rule=lambda m, k: m.u[k] >= m.y[k])
        m.order_high = pyo.Constraint(m.V, rule=lambda m, k: m.u[k] <= n * m.y[k])
    add_objective(m, data)
    return m


def set_start(m: pyo.ConcreteModel, route: Sequence[int]) -> None:
    """Set variable values to the route (instance indices from start to end): arcs and
    visits (:func:`.directed.set_route`), the order ``u`` by position, coverage."""
    end = end_label(m.dcr)
    for v in m.u.values():
        v.set_value(None)
    for pos, (_, j) in enumerate(set_route(m, route)):
        if j != end:
            m.u[j].set_value(pos + 1)
    for k in m.V:
        if not m.y[k].value:
            m.u[k].set_value(m.u[k].lb)
    set_cover_start(m, m.dcr)
