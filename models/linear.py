"""Reading a built Pyomo model as linear data, for back ends that translate it themselves.

``highs``, ``scip`` and ``gurobi`` take the Pyomo model as the one statement of a
formulation and rebuild it in their own API: variables with types and bounds, linear rows,
the objective. :func:`compile_model` reads the whole model at once as sparse matrices
(Pyomo's standard-form compiler: faster than reading it row by row, which is what a time
limit at 100+ sensors needs); the row functions serve the cuts added later.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyomo.environ as pyo
from pyomo.core.expr.numeric_expr import LinearExpression, MonomialTermExpression
from pyomo.repn import generate_standard_repn

from .backend import ValueOf


@dataclass(frozen=True)
class CompiledModel:
    """A built Pyomo model as arrays: ``row_lo <= A x <= row_up``, ``lb <= x <= ub``.

    ``columns[j]`` is the Pyomo variable of column ``j``, ``rows[i]`` the Pyomo row of row
    ``i``; ``integer[j]`` says whether column ``j`` is integer. Fixed variables are
    constants of the rows, not columns (``value`` of a variable with no column is its fixed
    value, or 0). ``A`` is a ``scipy.sparse`` CSR matrix.
    """

    columns: list[Any]
    lb: np.ndarray
    ub: np.ndarray
    integer: np.ndarray
    cost: np.ndarray
    offset: float
    maximise: bool
    A: Any
    row_lo: np.ndarray
    row_up: np.ndarray
    rows: list[Any]


#: How many lists of variables :meth:`Columns.positions` keeps the positions of.
_KEPT_LISTS = 8


class Columns:
    """A solver's columns as Pyomo variables: position ``j`` is the variable of column
    ``j``, in the order the back end added them.

    A back end keeps one and reads a solution as :meth:`values` of its column array. The
    positions of a list of variables read at once (a separation round reads every edge's
    ``x``) are computed once and kept while no column is added; such a list must not
    change while it is read.
    """

    def __init__(self) -> None:
        self.variables: list[Any] = []
        self._position: dict[int, int] = {}  # id of a Pyomo variable -> its column
        self._lists: dict[int, tuple[Sequence[Any], int, np.ndarray, np.ndarray]] = {}

    def add(self, v: Any) -> int:
        """The new column of the Pyomo variable ``v``."""
        j = self._position[id(v)] = len(self.variables)
        self.variables.append(v)
        return j

    def get(self, v: Any) -> int | None:
        """The column of ``v``, or ``None`` if it has none."""
        return self._position.get(id(v))

    def positions(self, variables: Sequence[Any]) -> tuple[np.ndarray, np.ndarray]:
        """``(columns, constants)`` of ``variables``: each one's column (-1 if none) and,
        for one without a column, its value (:func:`without_column`)."""
        kept = self._lists.get(id(variables))
        if kept is not None and kept[0] is variables and kept[1] == len(self.variables):
            return kept[2], kept[3]
        cols = np.array([-1 if (j := self._position.get(id(v))) is None else j
                         for v in variables], dtype=np.int64).reshape(-1)
        consts = np.array([0.0 if j >= 0 else without_column(v)
                           for v, j in zip(variables, cols, strict=True)], dtype=float)
        if len(self._lists) >= _KEPT_LISTS:  # a caller that builds a new list every time
            self._lists.pop(next(iter(self._lists)))
        self._lists[id(variables)] = (variables, len(self.variables), cols, consts)
        return cols, consts

    def values(self, array: Any) -> ColumnValues:
        """The :data:`ValueOf` of one solution, ``array`` holding its column values."""
        return ColumnValues(np.asarray(array, dtype=float).reshape(-1), self)


class ColumnValues:
    """A :data:`ValueOf` over one solution's column values (:meth:`Columns.values`):
    ``val(v)`` is one variable's value, ``val.array(vs)`` the values of a list of them at
    once, as an array. A variable with no column (then) is a fixed one (its value) or in
    no row (0)."""

    __slots__ = ("columns", "x")

    def __init__(self, x: np.ndarray, columns: Columns) -> None:
        self.x = x
        self.columns = columns

    def __call__(self, v: Any) -> float:
        j = self.columns.get(v)
        # a column added after this solution was read had no column in it
        return without_column(v) if j is None or j >= len(self.x) else float(self.x[j])

    def array(self, variables: Sequence[Any]) -> np.ndarray:
        cols, consts = self.columns.positions(variables)
        has = (cols >= 0) & (cols < len(self.x))
        if has.all():
            return self.x[cols]
        out = consts.copy()
        out[has] = self.x[cols[has]]
        return out


def values_of(val: ValueOf, variables: Sequence[Any]) -> np.ndarray:
    """``val`` of each of ``variables``, as an array (at once for :class:`ColumnValues`)."""
    array = getattr(val, "array", None)
    if array is not None:
        return array(variables)
    return np.fromiter((val(v) for v in variables), dtype=float, count=len(variables))


def compile_model(model: pyo.ConcreteModel) -> CompiledModel:
    """Compile the model's active rows, variables and objective into a :class:`CompiledModel`."""
    from pyomo.repn.plugins.standard_form import LinearStandardFormCompiler

    try:  # Pyomo >= 6.11 names the row format; older releases take ``mixed_form``
        from pyomo.repn.plugins.standard_form import StandardFormFormat

        fmt: dict[str, Any] = {"format": StandardFormFormat.MIXED_STANDARD_FORM}
    except ImportError:  # pragma: no cover - depends on the installed Pyomo
        fmt = {"mixed_form": True}
    info = LinearStandardFormCompiler().write(model, set_sense=None, **fmt)
    if len(info.objectives) != 1:
        raise ValueError(f"a model needs one active objective, it has {len(info.objectives)}")
    cols = list(info.columns)
    bounds = np.array([var_bounds(v) for v in cols], dtype=float).reshape(-1, 2)
    lb, ub = np.ascontiguousarray(bounds[:, 0]), np.ascontiguousarray(bounds[:, 1])
    sense = np.array([int(kind) for _, kind in info.rows], dtype=int)
    rhs = np.asarray(info.rhs, dtype=float)
    # BoundType: -1 lower (>=), 0 equality, 1 upper (<=)
    row_lo = np.where(sense <= 0, rhs, -math.inf)
    row_up = np.where(sense >= 0, rhs, math.inf)
    cost = np.asarray(info.c.toarray(), dtype=float).reshape(-1) if cols else np.zeros(0)
    return CompiledModel(cols, lb, ub, np.array([v.is_integer() for v in cols], dtype=bool),
                         cost, float(np.asarray(info.c_offset).reshape(-1)[0]),
                         info.objectives[0].sense == pyo.maximize, info.A.tocsr(),
                         row_lo, row_up, [c for c, _ in info.rows])


def without_column(v: Any) -> float:
    """The value of a variable a compiled model has no column for: a fixed variable's value,
    else 0 (it is in no row or objective)."""
    return float(v.value) if v.fixed and v.value is not None else 0.0


def var_type(v: Any) -> str:
    """``"B"`` (binary), ``"I"`` (integer) or ``"C"`` (continuous) of a Pyomo variable."""
    return ("B" if v.is_binary() else "I") if v.is_integer() else "C"


def var_bounds(v: Any) -> tuple[float, float]:
    """(lower, upper) of a Pyomo variable, a missing bound as an infinity."""
    return (-math.inf if v.lb is None else float(v.lb),
            math.inf if v.ub is None else float(v.ub))


def branch_priorities(model: pyo.ConcreteModel, column: Callable[[Any], Any | None]
                      ) -> list[tuple[Any, int]]:
    """(solver column, priority) of the model's local suffix ``branch_priority``, if any.

    A formulation's hint for the solvers that take one (``scip``, ``gurobi``): branch on a
    variable of higher priority first. ``column(v)`` is the solver's column of the Pyomo
    variable ``v``, or ``None``; a variable with no column (a fixed one) is left out, and
    variables not in the suffix have priority 0.
    """
    suffix = model.component("branch_priority")
    if suffix is None:
        return []
    found = ((column(v), int(p)) for v, p in suffix.items() if p)
    return [(var, p) for var, p in found if var is not None]


def lazy_rows(model: pyo.ConcreteModel, rows: list[Any]) -> np.ndarray:
    """Which of ``rows`` the model's local suffix ``lazy_row`` marks (a boolean mask).

    A formulation's hint for the solvers that take one (``scip``): such a row may stay out
    of the first LP and join it when an LP solution violates it. It is still a row of the
    model: every solution a back end accepts must satisfy it.
    """
    suffix = model.component("lazy_row")
    if suffix is None:
        return np.zeros(len(rows), dtype=bool)
    return np.array([bool(suffix.get(c)) for c in rows], dtype=bool)


def linear(expr: Any) -> tuple[float, list[tuple[float, Any]]]:
    """(constant, [(coefficient, Pyomo variable)]) of a linear expression."""
    repn = generate_standard_repn(expr, compute_values=True)
    if not repn.is_linear():
        raise ValueError("this back end takes linear models only")
    return float(repn.constant or 0.0), [(float(c), v) for c, v in
                                         zip(repn.linear_coefs, repn.linear_vars, strict=True)]


def row_bounds(c: Any) -> tuple[list[tuple[float, Any]], float | None, float | None]:
    """A Pyomo row as (terms, lower, upper), the body's constant moved to the sides (a fixed
    variable is part of that constant, not a term)."""
    body = c.body
    read = _plain_linear(body) if type(body) is LinearExpression else None
    const, terms = linear(body) if read is None else read
    lo = None if c.lower is None else pyo.value(c.lower) - const
    up = None if c.upper is None else pyo.value(c.upper) - const
    return terms, lo, up


def _plain_linear(expr: Any) -> tuple[float, list[tuple[float, Any]]] | None:
    """:func:`linear` of a ``LinearExpression`` of distinct, unfixed variables with
    nonzero numeric coefficients (the rows the formulations' cuts build), read off its
    terms in their order; ``None`` for any other, which Pyomo's repn then reads."""
    terms, seen = [], set()
    for arg in expr.args:
        if type(arg) is MonomialTermExpression:
            coef, v = arg.args
        else:
            coef, v = 1, arg
        is_var = getattr(v, "is_variable_type", None)
        if (type(coef) not in (int, float) or not coef or is_var is None or not is_var()
                or v.fixed or id(v) in seen):
            return None
        seen.add(id(v))
        terms.append((float(coef), v))
    return 0.0, terms


def violation(c: Any, val: ValueOf) -> float:
    """How far the values ``val`` are outside the Pyomo row ``c`` (0 inside)."""
    return terms_violation(*row_bounds(c), val)


def terms_violation(terms: list[tuple[float, Any]], lo: float | None, up: float | None,
                    val: ValueOf) -> float:
    """:func:`violation` of a row already read by :func:`row_bounds`."""
    act = sum(coef * val(v) for coef, v in terms)
    return max(0.0, (-math.inf if lo is None else lo) - act,
               act - (math.inf if up is None else up))


def stop_values(m: pyo.ConcreteModel, val: ValueOf) -> tuple[list[Any], np.ndarray]:
    """``(stops, y)``: the model's stops ``m.V`` and ``val`` of each one's ``y[v]``, the list
    and its variables kept on the model (every separation round and LP rounding reads
    them all, and Pyomo's indexing costs more than the values)."""
    kept = getattr(m, "stop_vars", None)
    if kept is None:
        m.stop_list = list(m.V)
        kept = m.stop_vars = [m.y[v] for v in m.stop_list]
    return m.stop_list, values_of(val, kept)


def stop_value_map(m: pyo.ConcreteModel, val: ValueOf) -> dict[Any, float]:
    """:func:`stop_values` as ``{stop: y}``."""
    stops, y = stop_values(m, val)
    return dict(zip(stops, y.tolist(), strict=True))
