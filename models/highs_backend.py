"""The ``highs`` back end: persistent HiGHS through Pyomo's ``appsi_highs`` interface.

Rows added to the model between solves are sent to the live HiGHS model; the LP relaxation
is HiGHS's ``solve_relaxation`` option (always switched back off: HiGHS options persist);
the MIP start is appsi's ``warmstart`` (HiGHS ``setSolution``). Improving incumbents are
read with highspy's ``cbMipImprovingSolution`` callback on appsi's HiGHS object.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from typing import Any

import pyomo.environ as pyo
from pyomo.contrib.appsi.base import TerminationCondition as TC
from pyomo.contrib.appsi.solvers import Highs

from dcr_opt.errors import SolverUnavailableError

from .backend import Incumbent, MipOutcome, MipStatus, SolverOptions, ValueOf, log_to_stderr


def _highs_scheduler() -> None:
    """HiGHS starts one global thread scheduler per process, sized by the first solve's
    ``threads``; a later solve asking for another count fails (status unknown). The first
    solve may not be ours: cvxpy's HiGHS (the LP cross-checks of ``lp_bounds``) starts it
    with its own count, and the next run here ended with status ``error``. So every back
    end restarts it (runs in one process are sequential)."""
    import highspy

    highspy.Highs.resetGlobalScheduler(True)


class HighsBackend:
    """Persistent HiGHS through ``pyomo.contrib.appsi.solvers.Highs``."""

    name = "highs"

    def __init__(self, model: pyo.ConcreteModel, options: SolverOptions) -> None:
        if not Highs().available():
            raise SolverUnavailableError("solver 'highs' is not available: highspy is "
                                         "installed but appsi_highs reports it unavailable")
        _highs_scheduler()
        self.model = model
        self.options = options
        self.opt = Highs()
        self.opt.config.load_solution = False
        self.opt.config.stream_solver = options.verbose
        self.opt.highs_options.update({
            "threads": int(options.threads),
            "random_seed": int(options.seed),
            # Objectives are integer packet counts: any gap below 1 proves optimality.
            "mip_abs_gap": 1.0 - 1e-4,
            "mip_rel_gap": float(options.mip_gap),
            "solve_relaxation": False,
        })
        with log_to_stderr(options.verbose):
            self.opt.set_instance(model)
        # The driver tells the back end about every new row (add_rows): no model scans.
        uc = self.opt.update_config
        for flag in ("check_for_new_or_removed_constraints", "check_for_new_or_removed_vars",
                     "check_for_new_or_removed_params", "check_for_new_objective",
                     "update_constraints", "update_vars", "update_params",
                     "update_named_expressions", "update_objective"):
            setattr(uc, flag, False)
        self._incumbents: list[Incumbent] = []
        self._reduced: ValueOf | None = None
        self._t0 = 0.0
        self._stop_when: Callable[[ValueOf], bool] | None = None
        self._min_time = 0.0
        self._interrupt = False
        self._after_lp = False
        self._highs.cbMipImprovingSolution.subscribe(self._on_incumbent)
        self._highs.cbMipInterrupt.subscribe(self._on_interrupt_check)

    @property
    def _highs(self) -> Any:
        # The one private reach into appsi: it has no public handle on its highspy object,
        # and the callbacks (incumbents, interrupt), clearSolver and getInfo (node count,
        # dual bound of an interrupted solve) exist only there.
        return self.opt._solver_model

    def add_rows(self, rows: list[Any]) -> None:
        """Send rows just added to the Pyomo model to the live HiGHS model."""
        if rows:
            self.opt.add_constraints(rows)

    def _column_values(self, sol: Any) -> ValueOf:
        """Values of a raw HiGHS column array (an incumbent in a callback, where appsi's
        getters cannot reach; appsi's column map is private for the same reason)."""
        values = list(sol)
        colmap = self.opt._pyomo_var_to_solver_var_map

        def value(v: Any) -> float:
            return float(values[colmap[id(v)]])

        return value

    @staticmethod
    def _mapped(values: Any) -> ValueOf:
        """A ValueOf over one of appsi's ComponentMaps (0 for a variable in no row)."""
        return lambda v: float(values.get(v, 0.0))

    def _on_incumbent(self, event: Any) -> None:
        out = event.data_out
        primal = float(out.mip_primal_bound)
        dual = float(out.mip_dual_bound)
        inc = Incumbent(time.perf_counter() - self._t0, primal,
                        dual if math.isfinite(dual) and dual >= primal - 1e-6 else None,
                        self._column_values(out.mip_solution))
        self._incumbents.append(inc)
        if (self._stop_when is not None and inc.time_s >= self._min_time
                and self._stop_when(inc.value)):
            self._interrupt = True

    def _on_interrupt_check(self, event: Any) -> None:
        # Always written: HiGHS keeps user_interrupt set from one run to the next.
        event.data_in.user_interrupt = self._interrupt

    def solve_lp(self, time_limit: float | None = None
                 ) -> tuple[float | None, ValueOf | None]:
        """Solve the LP relaxation of the current model; (objective, values) or (None, None)."""
        self.opt.highs_options["solve_relaxation"] = True
        self.opt.config.warmstart = False
        self.opt.config.time_limit = None if time_limit is None else max(0.01, time_limit)
        self._after_lp = True
        try:
            with log_to_stderr(self.options.verbose):
                res = self.opt.solve(self.model)
        finally:
            self.opt.highs_options["solve_relaxation"] = False
        if res.best_feasible_objective is None or res.termination_condition != TC.optimal:
            self._reduced = None
            return None, None
        self._reduced = self._mapped(self.opt.get_reduced_costs())
        return float(res.best_feasible_objective), self._mapped(self.opt.get_primals())

    def reduced_costs(self) -> ValueOf | None:
        """Reduced costs of the last LP relaxation solved (None without one)."""
        return self._reduced

    def reset(self) -> None:
        """Drop HiGHS's solver state (basis, solution), keeping the model and its rows.

        A MIP solved right after an LP relaxation on the same HiGHS object has reported
        the optimal objective with the values of another solution (seen with highspy 1.16); a
        cleared solver does not.
        """
        self._highs.clearSolver()
        self._after_lp = False

    def fix_to_zero(self, variables: list[Any]) -> None:
        """Set the upper bound of ``variables`` to 0 in the model and in HiGHS."""
        for v in variables:
            v.setub(0)
        if variables:
            self.opt.update_variables(variables)

    def solve_mip(self, time_limit: float | None, warm_start: bool,
                  stop_when: Callable[[ValueOf], bool] | None = None,
                  min_time: float = 0.0) -> MipOutcome:
        """Solve the MIP; with ``stop_when``, interrupt once an improving incumbent found
        after ``min_time`` seconds satisfies it (the cut loop's lazy-constraint stand-in)."""
        if self._after_lp:
            self.reset()
        self.opt.highs_options["solve_relaxation"] = False
        self.opt.config.warmstart = warm_start
        self.opt.config.time_limit = None if time_limit is None else max(0.01, time_limit)
        self._incumbents = []
        self._stop_when, self._min_time, self._interrupt = stop_when, min_time, False
        self._t0 = time.perf_counter()
        quiet = logging.getLogger("pyomo.contrib.appsi.solvers.highs")
        level = quiet.level
        quiet.setLevel(logging.ERROR)  # appsi warns on HiGHS's kInterrupt status
        try:
            with log_to_stderr(self.options.verbose):
                res = self.opt.solve(self.model)
        finally:
            interrupted = self._interrupt
            self._stop_when, self._interrupt = None, False
            quiet.setLevel(level)
        info = self._highs.getInfo()
        tc = res.termination_condition
        status = {TC.optimal: MipStatus.OPTIMAL, TC.maxTimeLimit: MipStatus.LIMIT,
                  TC.infeasible: MipStatus.INFEASIBLE, TC.maxIterations: MipStatus.LIMIT,
                  TC.objectiveLimit: MipStatus.LIMIT,
                  TC.interrupted: MipStatus.LIMIT}.get(tc, MipStatus.ERROR)
        if interrupted and status is not MipStatus.OPTIMAL:
            status = MipStatus.INTERRUPTED
        has_sol = res.best_feasible_objective is not None
        value = self._mapped(self.opt.get_primals()) if has_sol else None
        bound = res.best_objective_bound
        if bound is None and status is MipStatus.INTERRUPTED:
            bound = float(info.mip_dual_bound)
        bound = None if bound is None or not math.isfinite(bound) else float(bound)
        obj = float(res.best_feasible_objective) if has_sol else None
        if bound is not None and obj is not None and bound < obj - 1e-6 * max(1, abs(obj)):
            bound = -bound if -bound >= obj - 1e-6 else None  # a sign slip, never trusted
        nodes = int(info.mip_node_count) if info.mip_node_count >= 0 else None
        return MipOutcome(status, obj, bound, nodes, value, list(self._incumbents),
                          message=str(tc))
