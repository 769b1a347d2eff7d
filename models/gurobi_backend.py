"""The ``gurobi`` back end: Gurobi through gurobipy, cuts separated in its tree by callbacks.

Registered only where gurobipy imports (``models/solvers.py``); the pip wheel runs models
of up to 2,000 variables and rows without a licence file (a larger model ends the run with
Gurobi's "size-limited license" message as a solver failure). Like ``scip``, the Pyomo
model is compiled once into matrices (:func:`.linear.compile_model`), and with a
formulation that separates (``lazy``) the driver's :class:`.Separation` runs in Gurobi's
callback: at ``MIPSOL`` the subtours of the candidate become lazy constraints
(``cbLazy``); at ``MIPNODE`` fractional GSECs become user cuts (``cbCut``) and the
LP-rounding route is offered (``cbSetSolution``). Gurobi's ``TimeLimit`` is wall clock.
The model's ``branch_priority`` suffix becomes Gurobi's ``BranchPriority``.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator
from typing import Any

import gurobipy as gp
import numpy as np
import pyomo.environ as pyo
from gurobipy import GRB

from dcr_opt.errors import SolverUnavailableError

from . import linear
from .backend import (
    Incumbent,
    MipOutcome,
    MipStatus,
    Separation,
    SolverFailure,
    SolverOptions,
    ValueOf,
    log_to_stderr,
    model_value,
)

_VTYPE = {"B": GRB.BINARY, "I": GRB.INTEGER, "C": GRB.CONTINUOUS}


@contextlib.contextmanager
def _gurobi_errors() -> Iterator[None]:
    """A model beyond the licence is the user's to fix (one line, exit 2); any other
    Gurobi error is a solver failure (the run keeps its best route)."""
    try:
        yield
    except gp.GurobiError as exc:
        if "size-limited" in str(exc):
            raise SolverUnavailableError(f"solver 'gurobi': {exc}") from None
        raise SolverFailure(f"Gurobi failed ({exc})") from None


class GurobiBackend:
    """Gurobi through gurobipy with in-tree separation (see the module docstring)."""

    name = "gurobi"

    def __init__(self, model: pyo.ConcreteModel, options: SolverOptions) -> None:
        self.model, self.options = model, options
        try:
            self.env = gp.Env(empty=True)
            self.env.setParam("OutputFlag", 1 if options.verbose else 0)
            self.env.start()
        except gp.GurobiError as exc:
            raise SolverUnavailableError(f"solver 'gurobi' is not available: {exc}") from None
        self.gm = gp.Model(env=self.env)
        self.columns = linear.Columns()  # the Pyomo variable of each Gurobi column
        self.gvars: list[Any] = []  # the Gurobi columns, in columns' order
        self._load(linear.compile_model(model))
        for var, priority in linear.branch_priorities(model, self._column):
            var.BranchPriority = priority
        p = self.gm.Params
        p.MIPGapAbs, p.MIPGap = 1.0 - 1e-4, float(options.mip_gap)  # integer objectives
        p.Threads, p.Seed = int(options.threads), int(options.seed)
        self.separation: Separation | None = None
        self.incumbents: list[Incumbent] = []
        self.failure: BaseException | None = None
        self._reduced: ValueOf | None = None
        self.t0 = 0.0

    def _load(self, compiled: linear.CompiledModel) -> None:
        """Columns, objective and rows of the compiled model, as matrices."""
        n, gm = len(compiled.columns), self.gm
        binary = compiled.integer & (compiled.lb >= 0) & (compiled.ub <= 1)
        x = gm.addMVar(n, lb=compiled.lb, ub=compiled.ub,
                       vtype=np.where(binary, GRB.BINARY, np.where(
                           compiled.integer, GRB.INTEGER, GRB.CONTINUOUS)))
        for v, g in zip(compiled.columns, x.tolist(), strict=True):
            self.columns.add(v)
            self.gvars.append(g)
        gm.setObjective(compiled.cost @ x + compiled.offset,
                        GRB.MAXIMIZE if compiled.maximise else GRB.MINIMIZE)
        lo, up = compiled.row_lo, compiled.row_up
        eq = lo == up
        for rows, sense, rhs in ((eq, GRB.EQUAL, lo), (np.isfinite(lo) & ~eq, GRB.GREATER_EQUAL,
                                 lo), (np.isfinite(up) & ~eq, GRB.LESS_EQUAL, up)):
            if rows.any():
                gm.addMConstr(compiled.A[rows], x, sense, rhs[rows])

    def _column(self, v: Any) -> Any | None:
        """The Gurobi column of ``v``, or ``None`` if it has none."""
        j = self.columns.get(v)
        return None if j is None else self.gvars[j]

    def _var(self, v: Any) -> Any:
        """The Gurobi column of ``v``, added for a cut's variable that no row had yet."""
        g = self._column(v)
        if g is None:
            lb, ub = linear.var_bounds(v)
            g = self.gm.addVar(lb=lb, ub=ub, vtype=_VTYPE[linear.var_type(v)])
            self.columns.add(v)
            self.gvars.append(g)
        return g

    def _constraint(self, c: Any) -> list[Any]:
        """A Pyomo row as gurobipy temporary constraints (two for a ranged row)."""
        terms, lo, up = linear.row_bounds(c)  # fixed variables already in the bounds
        e = gp.LinExpr([coef for coef, _ in terms], [self._var(v) for _, v in terms])
        if lo is not None and up is not None and lo == up:
            return [e == lo]
        return [*([e >= lo] if lo is not None else []), *([e <= up] if up is not None else [])]

    def _add(self, c: Any) -> None:
        for con in self._constraint(c):
            self.gm.addConstr(con)

    def set_separation(self, separation: Separation) -> None:
        """Separate ``separation``'s cuts in Gurobi's tree (lazy constraints, user cuts)."""
        self.separation = separation
        self.gm.Params.LazyConstraints = 1
        self.gm.Params.PreCrush = 1  # user cuts refer to the original variables

    def add_rows(self, rows: list[Any]) -> None:
        for c in rows:
            self._add(c)

    def fix_to_zero(self, variables: list[Any]) -> None:
        for v in variables:
            v.setub(0)
            g = self._column(v)
            if g is not None:  # else a later cut's column takes the bound from v
                g.UB = 0.0

    def reset(self) -> None:
        self.gm.reset()

    def reduced_costs(self) -> ValueOf | None:
        return self._reduced

    def _values(self, xs: list[float]) -> ValueOf:
        return self.columns.values(xs)

    def solve_lp(self, time_limit: float | None = None
                 ) -> tuple[float | None, ValueOf | None]:
        """The LP relaxation (gurobipy's ``relax()`` of the current model), with its
        reduced costs."""
        self.gm.update()
        lp = self.gm.relax()
        lp.Params.TimeLimit = GRB.INFINITY if time_limit is None else max(0.01, time_limit)
        with log_to_stderr(self.options.verbose), _gurobi_errors():
            lp.optimize()
        if lp.Status == GRB.INTERRUPTED:
            raise KeyboardInterrupt
        if lp.Status != GRB.OPTIMAL:
            self._reduced = None
            return None, None
        by_name = lp.getVars()
        self._reduced = self._values([v.RC for v in by_name])
        return float(lp.ObjVal), self._values([v.X for v in by_name])

    def solve_mip(self, time_limit: float | None, warm_start: bool,
                  stop_when: Callable[[ValueOf], bool] | None = None,
                  min_time: float = 0.0) -> MipOutcome:
        """Branch-and-cut; ``stop_when`` is not needed (cuts are separated in the tree)."""
        del stop_when, min_time
        for v, g in zip(self.columns.variables, self.gvars, strict=True):
            g.Start = model_value(v) if warm_start else GRB.UNDEFINED
        self.gm.Params.TimeLimit = (GRB.INFINITY if time_limit is None
                                    else max(0.01, time_limit))
        self.incumbents, self.failure, self.t0 = [], None, time.perf_counter()
        with log_to_stderr(self.options.verbose), _gurobi_errors():
            self.gm.optimize(self._callback)
        if isinstance(self.failure, KeyboardInterrupt) or (
                self.gm.Status == GRB.INTERRUPTED and self.failure is None):
            raise KeyboardInterrupt
        if self.failure is not None:
            raise SolverFailure(f"a Gurobi callback failed ({self.failure.__class__.__name__}"
                                f": {self.failure})")
        return self._outcome()

    def _callback(self, gm: Any, where: int) -> None:
        if self.failure is not None or self.separation is None and where != GRB.Callback.MIPSOL:
            return
        try:
            if where == GRB.Callback.MIPSOL:
                self._on_solution(gm)
            elif (where == GRB.Callback.MIPNODE
                  and gm.cbGet(GRB.Callback.MIPNODE_STATUS) == GRB.OPTIMAL):
                self._on_node(gm)
        except BaseException as exc:  # noqa: BLE001 - KeyboardInterrupt included
            self.failure = exc
            gm.terminate()

    def _on_solution(self, gm: Any) -> None:
        val = self._values(gm.cbGetSolution(self.gvars))
        rows = [] if self.separation is None else self.separation.integral(val)
        for c in rows:
            for con in self._constraint(c):
                gm.cbLazy(con)
        if not rows:
            bound = gm.cbGet(GRB.Callback.MIPSOL_OBJBND)
            self.incumbents.append(Incumbent(time.perf_counter() - self.t0,
                                             gm.cbGet(GRB.Callback.MIPSOL_OBJ),
                                             bound if math.isfinite(bound) else None, val))

    def _on_node(self, gm: Any) -> None:
        val = self._values(gm.cbGetNodeRel(self.gvars))
        for c in self.separation.fractional(val):
            for con in self._constraint(c):
                gm.cbCut(con)
        if self.separation.primal(val):
            gm.cbSetSolution(self.gvars, [model_value(v) for v in self.columns.variables])

    def _outcome(self) -> MipOutcome:
        gm = self.gm
        status = {GRB.OPTIMAL: MipStatus.OPTIMAL, GRB.TIME_LIMIT: MipStatus.LIMIT,
                  GRB.NODE_LIMIT: MipStatus.LIMIT, GRB.INFEASIBLE: MipStatus.INFEASIBLE,
                  }.get(gm.Status, MipStatus.ERROR)
        has = gm.SolCount > 0
        value = self._values([v.X for v in gm.getVars()]) if has else None
        bound = float(gm.ObjBound) if gm.Status in (GRB.OPTIMAL, GRB.TIME_LIMIT) else None
        return MipOutcome(status, float(gm.ObjVal) if has else None,
                          bound if bound is not None and math.isfinite(bound) else None,
                          int(gm.NodeCount), value, list(self.incumbents),
                          message=f"Gurobi status {gm.Status}")
