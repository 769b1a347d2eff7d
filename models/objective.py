"""The objective both formulations share: packets collected, each counted once."""

from __future__ import annotations

import pyomo.environ as pyo

from .data import FormulationData


def add_objective(m: pyo.ConcreteModel, data: FormulationData) -> None:
    """Add ``m.packets`` (and, for BC-CSP, coverage ``z[j] <= sum of y[i] covering j``).

    ``m.y`` must be indexed by the stops. BC-CSP's ``z`` are continuous in [0, 1]: with
    integer ``y`` an optimal ``z`` is integral, so they need no integrality.
    """
    if data.csp:
        m.J = pyo.Set(initialize=sorted(data.cover), ordered=True)
        m.z = pyo.Var(m.J, bounds=(0, 1))

        def cover_rule(m, j):
            return m.z[j] <= sum(m.y[i] for i in data.cover[j])

        m.coverage = pyo.Constraint(m.J, rule=cover_rule)
        expr = sum(data.prize(j) * m.z[j] for j in m.J)
    else:
        expr = sum(data.prize(v) * m.y[v] for v in m.y)
    m.packets = pyo.Objective(expr=data.constant + expr, sense=pyo.maximize)


def set_cover_start(m: pyo.ConcreteModel, data: FormulationData) -> None:
    """Coverage values implied by the current ``y`` values (for MIP starts)."""
    if data.csp:
        for j in m.J:
            m.z[j].set_value(1 if any((m.y[i].value or 0) > 0.5 for i in data.cover[j]) else 0)
