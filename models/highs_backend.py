"""The ``highs`` back end: one persistent ``highspy.Highs`` object per run.

The Pyomo model is compiled once into sparse matrices (:func:`.linear.compile_model`) and
passed to HiGHS column- and row-wise; rows added to the model later (cuts) are sent one by
one. The LP relaxation is HiGHS's ``solve_relaxation`` option (always switched back off:
HiGHS options persist); the MIP start is ``setSolution``; improving incumbents come from the
``cbMipImprovingSolution`` callback and ``stop_when`` acts through ``cbMipInterrupt``. With
``verbose``, the log goes to standard error through ``cbLogging``.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import Any

import highspy
import numpy as np
import pyomo.environ as pyo

from . import linear
from .backend import Incumbent, MipOutcome, MipStatus, SolverOptions, ValueOf
from .highs_runs import reset_scheduler, set_run_limit

#: HiGHS options set on every run beside threads, seed and gaps. HiGHS's MIP solver computes
#: the analytic centre of the LP (an interior-point solve, for its central rounding
#: heuristic) without checking its time limit, so on large models a MIP solve overran its
#: limit by more than the limit (``benchmarks/highs_settings.py --overrun``). A HiGHS
#: without one of these options refuses it (an error status, not an exception).
MIP_OPTIONS: dict[str, Any] = {"mip_find_analytic_centre": False}


def _load(h: Any, compiled: linear.CompiledModel) -> None:
    """Columns (bounds, costs, integrality), the objective's sense and offset, and rows."""
    n = len(compiled.columns)
    idx = np.arange(n, dtype=np.int32)
    h.addVars(n, compiled.lb, compiled.ub)
    if n:
        h.changeColsCost(n, idx, compiled.cost)
        kinds = np.where(compiled.integer, highspy.HighsVarType.kInteger,
                         highspy.HighsVarType.kContinuous)
        h.changeColsIntegrality(n, idx, kinds)
    h.changeObjectiveSense(highspy.ObjSense.kMaximize if compiled.maximise
                           else highspy.ObjSense.kMinimize)
    h.changeObjectiveOffset(compiled.offset)
    a = compiled.A
    if a.shape[0]:
        h.addRows(a.shape[0], compiled.row_lo, compiled.row_up, a.nnz,
                  a.indptr.astype(np.int32), a.indices.astype(np.int32),
                  a.data.astype(float))


class HighsBackend:
    """Persistent HiGHS through ``highspy``, on the compiled Pyomo model."""

    name = "highs"

    def __init__(self, model: pyo.ConcreteModel, options: SolverOptions) -> None:
        reset_scheduler()
        self._h = h = highspy.Highs()
        h.setOptionValue("output_flag", bool(options.verbose))
        h.setOptionValue("log_to_console", False)
        if options.verbose:
            h.cbLogging.subscribe(lambda e: sys.stderr.write(e.message))
        for key, val in {"threads": int(options.threads),
                         "random_seed": int(options.seed),
                         # Objectives are integer packet counts: any gap below 1 proves
                         # optimality.
                         "mip_abs_gap": 1.0 - 1e-4,
                         "mip_rel_gap": float(options.mip_gap), **MIP_OPTIONS}.items():
            h.setOptionValue(key, val)
        compiled = linear.compile_model(model)
        self._columns = linear.Columns()  # the Pyomo variable of each HiGHS column
        for v in compiled.columns:
            self._columns.add(v)
        _load(h, compiled)
        self._incumbents: list[Incumbent] = []
        self._reduced: ValueOf | None = None
        self._t0 = 0.0
        self._stop_when: Callable[[ValueOf], bool] | None = None
        self._min_time = 0.0
        self._interrupt = False
        self._after_lp = False
        h.cbMipImprovingSolution.subscribe(self._on_incumbent)
        h.cbMipInterrupt.subscribe(self._on_interrupt_check)

    def _column(self, v: Any) -> int:
        """The column of ``v``, added (with its bounds and type) if no row had it yet."""
        j = self._columns.get(v)
        if j is None:
            self._h.addVar(*linear.var_bounds(v))
            j = self._columns.add(v)
            if v.is_integer():
                self._h.changeColIntegrality(j, highspy.HighsVarType.kInteger)
        return j

    def add_rows(self, rows: list[Any]) -> None:
        """Send rows just added to the Pyomo model to the live HiGHS model."""
        for c in rows:
            terms, lo, up = linear.row_bounds(c)
            idx = np.array([self._column(v) for _, v in terms], dtype=np.int32)
            vals = np.array([coef for coef, _ in terms], dtype=float)
            self._h.addRow(-math.inf if lo is None else lo, math.inf if up is None else up,
                           len(idx), idx, vals)

    def _values(self, array: Any) -> ValueOf:
        """A ValueOf over a column array: a variable with no column is a fixed one (its
        value) or in no row (0)."""
        return self._columns.values(array)

    def _on_incumbent(self, event: Any) -> None:
        out = event.data_out
        primal = float(out.mip_primal_bound)
        dual = float(out.mip_dual_bound)
        inc = Incumbent(time.perf_counter() - self._t0, primal,
                        dual if math.isfinite(dual) and dual >= primal - 1e-6 else None,
                        self._values(out.mip_solution))
        self._incumbents.append(inc)
        if (self._stop_when is not None and inc.time_s >= self._min_time
                and self._stop_when(inc.value)):
            self._interrupt = True

    def _on_interrupt_check(self, event: Any) -> None:
        # Always written: HiGHS keeps user_interrupt set from one run to the next.
        event.data_in.user_interrupt = self._interrupt

    def _set_time_limit(self, time_limit: float | None) -> None:
        set_run_limit(self._h, time_limit)

    def solve_lp(self, time_limit: float | None = None
                 ) -> tuple[float | None, ValueOf | None]:
        """Solve the LP relaxation of the current model; (objective, values) or (None, None)."""
        h = self._h
        h.setOptionValue("solve_relaxation", True)
        self._set_time_limit(time_limit)
        self._after_lp = True
        try:
            h.run()
        finally:
            h.setOptionValue("solve_relaxation", False)
        sol = h.getSolution()
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal or not sol.value_valid:
            self._reduced = None
            return None, None
        self._reduced = self._values(sol.col_dual) if sol.dual_valid else None
        return float(h.getInfo().objective_function_value), self._values(sol.col_value)

    def reduced_costs(self) -> ValueOf | None:
        """Reduced costs of the last LP relaxation solved (None without one)."""
        return self._reduced

    def reset(self) -> None:
        """Drop HiGHS's solver state (basis, solution), keeping the model and its rows.

        A MIP solved right after an LP relaxation on the same HiGHS object has reported
        the optimal objective with the values of another solution (seen with highspy 1.16); a
        cleared solver does not.
        """
        self._h.clearSolver()
        self._after_lp = False

    def fix_to_zero(self, variables: list[Any]) -> None:
        """Set the upper bound of ``variables`` to 0 in the model and in HiGHS."""
        for v in variables:
            v.setub(0)
            j = self._columns.get(v)
            if j is not None:
                self._h.changeColBounds(j, linear.var_bounds(v)[0], 0.0)

    def _set_start(self) -> None:
        """The variables' current values as HiGHS's MIP start (unset ones left open)."""
        undefined = getattr(highspy, "kHighsUndefined", math.inf)
        vals = np.array([undefined if v.value is None else float(v.value)
                         for v in self._columns.variables], dtype=float)
        sol = highspy.HighsSolution()
        sol.col_value = vals
        sol.value_valid = True
        sol.dual_valid = False
        self._h.setSolution(sol)

    def _status_of(self, interrupted: bool) -> MipStatus:
        st, s = self._h.getModelStatus(), highspy.HighsModelStatus
        limits = {s.kTimeLimit, s.kIterationLimit, s.kObjectiveBound, s.kObjectiveTarget,
                  getattr(s, "kSolutionLimit", s.kTimeLimit)}
        status = (MipStatus.OPTIMAL if st == s.kOptimal else
                  MipStatus.LIMIT if st in limits else
                  MipStatus.INFEASIBLE if st == s.kInfeasible else MipStatus.ERROR)
        if interrupted and status is not MipStatus.OPTIMAL:
            status = MipStatus.INTERRUPTED
        return status

    def solve_mip(self, time_limit: float | None, warm_start: bool,
                  stop_when: Callable[[ValueOf], bool] | None = None,
                  min_time: float = 0.0) -> MipOutcome:
        """Solve the MIP; with ``stop_when``, interrupt once an improving incumbent found
        after ``min_time`` seconds satisfies it (the cut loop's lazy-constraint stand-in)."""
        h = self._h
        if self._after_lp:
            self.reset()
        self._set_time_limit(time_limit)
        if warm_start:
            self._set_start()
        self._incumbents = []
        self._stop_when, self._min_time, self._interrupt = stop_when, min_time, False
        self._t0 = time.perf_counter()
        try:
            h.run()
        finally:
            interrupted = self._interrupt
            self._stop_when, self._interrupt = None, False
        status = self._status_of(interrupted)
        info, sol = h.getInfo(), h.getSolution()
        has_sol = status is MipStatus.OPTIMAL or (status is MipStatus.LIMIT
                                                   and sol.value_valid)
        obj = float(info.objective_function_value) if has_sol else None
        # No branch-and-bound run (node count -1): the solution's value is the bound.
        bound = (obj if info.mip_node_count == -1 and obj is not None
                 else float(info.mip_dual_bound))
        bound = None if bound is None or not math.isfinite(bound) else bound
        if bound is not None and obj is not None and bound < obj - 1e-6 * max(1, abs(obj)):
            bound = -bound if -bound >= obj - 1e-6 else None  # a sign slip, never trusted
        nodes = int(info.mip_node_count) if info.mip_node_count >= 0 else None
        return MipOutcome(status, obj, bound, nodes,
                          self._values(sol.col_value) if has_sol else None,
                          list(self._incumbents), message=str(h.getModelStatus()))
