"""The Pyomo model as one PySCIPOpt model (``scip`` back end): variables, rows, the
objective, and the rows of cuts and branching conditions added later."""

from __future__ import annotations

import math
from typing import Any

import pyomo.environ as pyo
from pyscipopt import SCIP_LPSOLSTAT, Model, quicksum

from . import linear
from .backend import Condition, ValueOf


class Translation:
    """One PySCIPOpt model of the Pyomo model: its variables, rows and objective, read at
    once by :func:`.linear.compile_model` (a fixed variable is a constant there, not a
    SCIP variable)."""

    def __init__(self, model: pyo.ConcreteModel, quiet: bool) -> None:
        self.scip = Model()
        if quiet:
            self.scip.hideOutput()
        else:  # through Python's sys.stdout, which log_to_stderr points at standard error
            self.scip.redirectOutput()
        compiled = linear.compile_model(model)
        self.vars = linear.Columns()  # the Pyomo variable of each SCIP column
        self.columns: list[Any] = []  # the SCIP columns, in vars' order
        self.types: list[str] = []
        self._lp_key: tuple[int, int, int] | None = None  # see lp_values
        self._lp_val: ValueOf | None = None
        for j, v in enumerate(compiled.columns):
            self.add_var(v, compiled.lb[j], compiled.ub[j])
        columns = self.columns
        self.offset, self.cost = compiled.offset, compiled.cost
        self.scip.setObjective(
            quicksum(float(c) * columns[j] for j, c in enumerate(self.cost) if c)
            + self.offset, "maximize" if compiled.maximise else "minimize")
        a = compiled.A
        lazy = linear.lazy_rows(model, compiled.rows)
        # SCIP's own names (x1.., c1..): Pyomo's names cost more than the rest of the
        # translation at 100 sensors
        for i in range(len(compiled.rows)):
            lo, hi = a.indptr[i], a.indptr[i + 1]
            expr = quicksum(float(k) * columns[j]
                            for j, k in zip(a.indices[lo:hi], a.data[lo:hi], strict=True))
            # a lazy row joins the LP when violated (SCIP still checks and enforces it)
            self.scip.addCons(_bounded(expr, compiled.row_lo[i], compiled.row_up[i]),
                              initial=not lazy[i], removable=bool(lazy[i]))
        for var, priority in linear.branch_priorities(model, self.var):
            self.scip.chgVarBranchPriority(var, priority)

    def add_var(self, v: Any, lb: float, ub: float) -> Any:
        """A SCIP column for the Pyomo variable ``v`` (infinite bounds as ``None``)."""
        vtype = linear.var_type(v)
        var = self.scip.addVar(vtype=vtype,
                               lb=lb if math.isfinite(lb) else None,
                               ub=ub if math.isfinite(ub) else None)
        self.vars.add(v)
        self.columns.append(var)
        self.types.append(vtype)
        return var

    def var(self, v: Any) -> Any | None:
        """The SCIP column of the Pyomo variable ``v``, or ``None`` if it has none."""
        j = self.vars.get(v)
        return None if j is None else self.columns[j]

    def column(self, v: Any) -> Any:
        """The SCIP column of ``v``, added for a cut's variable that no row had yet."""
        var = self.var(v)
        return self.add_var(v, *linear.var_bounds(v)) if var is None else var

    def row(self, c: Any) -> Any:
        """The SCIP expression constraint of a Pyomo row (a cut added after the build)."""
        terms, lo, up = linear.row_bounds(c)  # fixed variables already in the bounds
        return _bounded(quicksum(coef * self.column(v) for coef, v in terms),
                        -math.inf if lo is None else lo, math.inf if up is None else up)

    def add_row(self, c: Any, **flags: Any) -> None:
        self.scip.addCons(self.row(c), **flags)

    def cut_row(self, c: Any, row: tuple[list[tuple[float, Any]], float | None,
                                         float | None]) -> Any:
        """A global, removable SCIP LP row of the Pyomo row ``c``, read as ``row``
        (:func:`.linear.row_bounds`), for a cut added during the solve; the caller releases
        it."""
        terms, lo, up = row
        cols = [self.var(v) for _, v in terms]
        if any(var is None for var in cols):  # SCIP takes no new column during its solve
            raise ValueError(f"a cut names a variable with no SCIP column: {c.name}")
        s = self.scip
        cut = s.createEmptyRowUnspec(lhs=lo, rhs=up, local=False, modifiable=False,
                                     removable=True)
        s.cacheRowExtensions(cut)
        for (coef, _), var in zip(terms, cols, strict=True):
            s.addVarToRow(cut, var, coef)
        s.flushRowExtensions(cut)
        return cut

    def local_row(self, cond: Condition) -> Any | None:
        """A branching child's condition over SCIP's transformed variables (it is added
        during the solve), or ``None`` when no term has a column (a constant)."""
        const, terms = 0.0, []
        for coef, v in cond.terms:
            var = self.var(v)
            if var is None:
                const += coef * linear.without_column(v)
            else:
                terms.append((float(coef), self.scip.getTransformedVar(var)))
        if not terms:
            return None
        return _bounded(quicksum(c * t for c, t in terms),
                        -math.inf if cond.lo is None else cond.lo - const,
                        math.inf if cond.up is None else cond.up - const)

    def objective_at(self, val: ValueOf) -> float:
        """The model's objective at the values ``val``."""
        n = len(self.cost)  # columns added for cuts later have no cost
        return self.offset + sum(float(c) * val(v)
                                 for c, v in zip(self.cost, self.vars.variables[:n], strict=True)
                                 if c)

    def values(self, sol: Any = None) -> ValueOf:
        """A ValueOf of a SCIP solution (``None``: the current LP or pseudo solution); a
        variable with no column is a fixed one (its value) or in no row (0)."""
        get = self.scip.getSolVal
        # a separation round reads them all
        return self.vars.values([get(sol, var) for var in self.columns])

    def lp_values(self) -> ValueOf:
        """:meth:`values` of the current LP solution, for the callbacks that run on one
        (separation, LP enforcement, branching).

        Read by each variable's LP value (the numbers ``getSolVal`` gives there, without a
        solution object per variable), and kept for as long as SCIP has solved no other
        LP at this node: the branching rule reads the LP solution the last separation
        round read. SCIP's LP count only grows within a solve; :meth:`forget_lp` is called
        before each one. Any other LP state falls back to :meth:`values`.
        """
        s = self.scip
        if s.getLPSolstat() != SCIP_LPSOLSTAT.OPTIMAL:
            self.forget_lp()
            return self.values()
        key = (s.getCurrentNode().getNumber(), s.getNLPs(), s.getNLPIterations())
        if key != self._lp_key or self._lp_val is None:
            self._lp_val = self.vars.values([var.getLPSol() for var in self.columns])
            self._lp_key = key
        return self._lp_val

    def forget_lp(self) -> None:
        """Drop the LP solution :meth:`lp_values` keeps (a new solve counts LPs afresh)."""
        self._lp_key, self._lp_val = None, None


def _bounded(expr: Any, lo: float, up: float) -> Any:
    """``lo <= expr <= up`` as a SCIP constraint expression (an infinite side is left out;
    a row has at least one finite side)."""
    if math.isfinite(lo) and math.isfinite(up):
        return (expr == lo) if lo == up else (lo <= (expr <= up))
    if math.isfinite(lo):
        return expr >= lo
    return expr <= up
