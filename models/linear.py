"""Reading a built Pyomo model as linear data, for back ends that translate it themselves.

``scip`` and ``gurobi`` take the Pyomo model as the one statement of a formulation and
rebuild it in their own API: variables with types and bounds, linear rows, the objective.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import pyomo.environ as pyo
from pyomo.repn import generate_standard_repn

from .backend import ValueOf


def linear(expr: Any) -> tuple[float, list[tuple[float, Any]]]:
    """(constant, [(coefficient, Pyomo variable)]) of a linear expression."""
    repn = generate_standard_repn(expr, compute_values=True)
    if not repn.is_linear():
        raise ValueError("this back end takes linear models only")
    return float(repn.constant or 0.0), [(float(c), v) for c, v in
                                         zip(repn.linear_coefs, repn.linear_vars, strict=True)]


def row_bounds(c: Any) -> tuple[list[tuple[float, Any]], float | None, float | None]:
    """A Pyomo row as (terms, lower, upper), the body's constant moved to the sides."""
    const, terms = linear(c.body)
    lo = None if c.lower is None else pyo.value(c.lower) - const
    up = None if c.upper is None else pyo.value(c.upper) - const
    return terms, lo, up


def violation(c: Any, val: ValueOf) -> float:
    """How far the values ``val`` are outside the Pyomo row ``c`` (0 inside)."""
    terms, lo, up = row_bounds(c)
    act = sum(coef * val(v) for coef, v in terms)
    return max(0.0, (-math.inf if lo is None else lo) - act,
               act - (math.inf if up is None else up))


def variables(model: pyo.ConcreteModel) -> Iterator[tuple[Any, str, float | None, float | None]]:
    """(variable, ``"B"``/``"I"``/``"C"``, lower, upper) of every active variable; a fixed
    variable has both bounds at its value."""
    for v in model.component_data_objects(pyo.Var, active=True, descend_into=True):
        vtype = ("B" if v.is_binary() else "I") if v.is_integer() else "C"
        lb, ub = (v.value, v.value) if v.fixed else (v.lb, v.ub)
        yield v, vtype, lb, ub


def objective(model: pyo.ConcreteModel) -> tuple[float, list[tuple[float, Any]], bool]:
    """(constant, terms, maximise) of the model's active objective."""
    obj = next(model.component_data_objects(pyo.Objective, active=True))
    const, terms = linear(obj.expr)
    return const, terms, obj.sense == pyo.maximize
