"""MIP solver back ends behind one small interface, registered as ``highs`` and ``cbc``.

- ``highs``: Pyomo's persistent ``appsi_highs`` interface. Rows added to the model between
  solves are sent to the live HiGHS model; the LP relaxation is HiGHS's
  ``solve_relaxation`` option (always switched back off: HiGHS options persist); the MIP
  start is appsi's ``warmstart`` (HiGHS ``setSolution``). Improving incumbents are read
  with highspy's ``cbMipImprovingSolution`` callback on appsi's HiGHS object, the one
  place Pyomo cannot reach.
- ``cbc``: Pyomo's CBC interface (``SolverFactory('cbc', executable=...)``) with the CBC
  executable shipped in the ``pulp`` wheel (or ``$DCR_OPT_CBC``, or ``cbc`` on PATH).
  Each solve writes the model anew; ``warmstart=True`` passes the MIP start. CBC's bound
  is read back and checked against the objective's sense (Pyomo's plugin has reported it
  with the wrong sign for maximisation).
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import re
import shutil
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import pyomo.environ as pyo

from dcr_opt.errors import DcrError
from dcr_opt.registry import register_solver

ValueOf = Callable[[Any], float]


@dataclass
class Incumbent:
    """An improving solution seen during a MIP solve."""

    time_s: float  # since the back end's solve call started
    objective: float
    bound: float | None
    value: ValueOf


@dataclass
class MipOutcome:
    status: str  # "optimal" | "limit" | "interrupted" | "infeasible" | "error"
    objective: float | None
    bound: float | None
    nodes: int | None
    value: ValueOf | None  # values of the final solution, None without one
    incumbents: list[Incumbent] = field(default_factory=list)
    message: str = ""
    note: str = ""  # something the run's notes should say (a solution the solver lost)


@dataclass(frozen=True)
class SolverOptions:
    time_limit: float | None = None
    mip_gap: float = 0.0
    threads: int = 1
    seed: int = 0
    verbose: bool = False


def _var_value(v: Any) -> float:
    return 0.0 if v.value is None else float(v.value)


@contextlib.contextmanager
def _log_to_stderr(enabled: bool):
    """Send what Pyomo echoes of a solver log to standard error.

    Pyomo captures file descriptors 1 and 2 while HiGHS runs and copies the log to
    ``sys.stdout``; that copy goes to a duplicate of descriptor 2, not to ``sys.stderr``
    itself, which would write back into the captured pipe (and hang).
    """
    if not enabled:
        yield
        return
    sys.stderr.flush()
    with os.fdopen(os.dup(sys.stderr.fileno()), "w", buffering=1) as err, \
            contextlib.redirect_stdout(err):
        yield


# ----------------------------------------------------------------------------- HiGHS
def _highs_probe() -> str | None:
    try:
        from pyomo.contrib.appsi.solvers import Highs

        if not Highs().available():
            return "highspy is installed but appsi_highs reports it unavailable"
    except Exception as exc:  # pragma: no cover - depends on the machine
        return f"cannot load appsi_highs ({exc.__class__.__name__}: {exc})"
    return None


#: The thread count HiGHS's process-wide scheduler was started with (None: not yet).
_highs_threads: int | None = None


def _highs_scheduler(threads: int) -> None:
    """HiGHS starts one global thread scheduler per process, sized by the first solve's
    ``threads``; a later solve asking for another count fails (status unknown). Restart it
    when the count changes (runs in one process are sequential)."""
    global _highs_threads
    if _highs_threads is not None and _highs_threads != threads:
        import highspy

        highspy.Highs.resetGlobalScheduler(True)
    _highs_threads = threads


class HighsBackend:
    """Persistent HiGHS through ``pyomo.contrib.appsi.solvers.Highs``."""

    name = "highs"

    def __init__(self, model: pyo.ConcreteModel, options: SolverOptions) -> None:
        from pyomo.contrib.appsi.solvers import Highs

        _highs_scheduler(int(options.threads))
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
        with _log_to_stderr(options.verbose):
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
        self.opt._solver_model.cbMipImprovingSolution.subscribe(self._on_incumbent)
        self.opt._solver_model.cbMipInterrupt.subscribe(self._on_interrupt_check)

    def add_rows(self, rows: list[Any]) -> None:
        """Send rows just added to the Pyomo model to the live HiGHS model."""
        if rows:
            self.opt.add_constraints(rows)

    def _column_values(self, sol: Any) -> ValueOf:
        values = list(sol)
        colmap = self.opt._pyomo_var_to_solver_var_map

        def value(v: Any) -> float:
            return float(values[colmap[id(v)]])

        return value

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
            with _log_to_stderr(self.options.verbose):
                res = self.opt.solve(self.model)
        finally:
            self.opt.highs_options["solve_relaxation"] = False
        from pyomo.contrib.appsi.base import TerminationCondition as TC

        if res.best_feasible_objective is None or res.termination_condition != TC.optimal:
            self._reduced = None
            return None, None
        sol = self.opt._solver_model.getSolution()
        self._reduced = self._column_values(sol.col_dual)
        return float(res.best_feasible_objective), self._column_values(sol.col_value)

    def reduced_costs(self) -> ValueOf | None:
        """Reduced costs of the last LP relaxation solved (None without one)."""
        return self._reduced

    def reset(self) -> None:
        """Drop HiGHS's solver state (basis, solution), keeping the model and its rows.

        A MIP solved right after an LP relaxation on the same HiGHS object has reported
        the optimal objective with the values of another solution (highspy 1.16); a
        cleared solver does not.
        """
        self.opt._solver_model.clearSolver()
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
        from pyomo.contrib.appsi.base import TerminationCondition as TC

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
            with _log_to_stderr(self.options.verbose):
                res = self.opt.solve(self.model)
        finally:
            interrupted = self._interrupt
            self._stop_when, self._interrupt = None, False
            quiet.setLevel(level)
        h = self.opt._solver_model
        info = h.getInfo()
        tc = res.termination_condition
        status = {TC.optimal: "optimal", TC.maxTimeLimit: "limit", TC.infeasible: "infeasible",
                  TC.maxIterations: "limit", TC.objectiveLimit: "limit",
                  TC.interrupted: "limit"}.get(tc, "error")
        if interrupted and status != "optimal":
            status = "interrupted"
        has_sol = res.best_feasible_objective is not None
        value = self._column_values(h.getSolution().col_value) if has_sol else None
        bound = res.best_objective_bound
        if bound is None and status == "interrupted":
            bound = float(info.mip_dual_bound)
        bound = None if bound is None or not math.isfinite(bound) else float(bound)
        obj = float(res.best_feasible_objective) if has_sol else None
        if bound is not None and obj is not None and bound < obj - 1e-6 * max(1, abs(obj)):
            bound = -bound if -bound >= obj - 1e-6 else None  # a sign slip, never trusted
        nodes = int(info.mip_node_count) if info.mip_node_count >= 0 else None
        return MipOutcome(status, obj, bound, nodes, value, list(self._incumbents),
                          message=str(tc))


# ----------------------------------------------------------------------------- CBC
def cbc_executable() -> str | None:
    """Path of a CBC executable: ``$DCR_OPT_CBC``, the one in the ``pulp`` wheel, or PATH."""
    env = os.environ.get("DCR_OPT_CBC")
    if env:
        return env if os.access(env, os.X_OK) else None
    try:
        from pulp.apis import PULP_CBC_CMD

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            path = PULP_CBC_CMD().path
        if path and os.access(path, os.X_OK):
            return os.path.realpath(path)
    except Exception:  # pragma: no cover - pulp missing or broken
        pass
    return shutil.which("cbc")


def _cbc_probe() -> str | None:
    if cbc_executable() is None:
        return ("no CBC executable found (install the pulp package, put cbc on PATH, "
                "or set DCR_OPT_CBC)")
    return None


class CbcBackend:
    """CBC through Pyomo's ``SolverFactory('cbc')`` (a new CBC process per solve)."""

    name = "cbc"

    def __init__(self, model: pyo.ConcreteModel, options: SolverOptions) -> None:
        exe = cbc_executable()
        if exe is None:
            raise DcrError(_cbc_probe())
        self.model = model
        self.options = options
        self.exe = exe

    def add_rows(self, rows: list[Any]) -> None:
        """Nothing to do: every CBC solve writes the whole model."""

    def _run(self, opt: Any, warm_start: bool) -> tuple[Any, str]:
        with tempfile.TemporaryDirectory() as tmp:
            log = os.path.join(tmp, "cbc.log")
            with _log_to_stderr(self.options.verbose):
                res = opt.solve(self.model, warmstart=warm_start, tee=self.options.verbose,
                                load_solutions=False, logfile=log)
            with open(log, encoding="utf-8", errors="replace") as fh:
                return res, fh.read()

    def _load(self, res: Any, integer: bool) -> float | None:
        """Load CBC's solution file; None without one, or (``integer``) when it is not
        integral: after a time stop CBC 2.10 can write the LP relaxation there instead of
        its best integer solution."""
        if len(res.solution) == 0:
            return None
        quiet = logging.getLogger("pyomo.core")
        level = quiet.level
        quiet.setLevel(logging.ERROR)  # "aborted status, but containing a solution"
        try:
            self.model.solutions.load_from(res)
        finally:
            quiet.setLevel(level)
        if integer and not all(abs(v.value - round(v.value)) <= 1e-6 for v in self._integers
                               if v.value is not None):
            return None
        return float(pyo.value(self.model.packets))

    @property
    def _integers(self) -> list[Any]:
        return [v for v in self.model.component_data_objects(pyo.Var, active=True)
                if v.is_integer()]

    def reset(self) -> None:
        """Nothing to reset: every CBC solve is a new process."""

    def reduced_costs(self) -> ValueOf | None:
        """CBC's LP duals are not read back: no reduced-cost fixing with CBC."""
        return None

    def fix_to_zero(self, variables: list[Any]) -> None:
        for v in variables:  # each solve writes the model anew
            v.setub(0)

    def _factory(self, time_limit: float | None) -> Any:
        opt = pyo.SolverFactory("cbc", executable=self.exe)
        if time_limit is not None:
            # CBC's own limit on wall clock (its default counts CPU seconds); Pyomo's
            # ``timelimit`` would also kill the process on overrun.
            opt.options["sec"] = max(1, int(math.ceil(time_limit)))
            opt.options["timeMode"] = "elapsed"
        return opt

    def solve_lp(self, time_limit: float | None = None
                 ) -> tuple[float | None, ValueOf | None]:
        saved = [(v, v.domain, v.lb, v.ub) for v in self._integers]
        for v, _, lb, ub in saved:
            v.domain = pyo.Reals
            v.setlb(lb)
            v.setub(ub)
        try:
            res, _ = self._run(self._factory(time_limit), False)
        finally:
            for v, dom, lb, ub in saved:
                v.domain = dom
                v.setlb(lb)
                v.setub(ub)
        if str(res.solver.termination_condition) != "optimal":
            return None, None
        obj = self._load(res, integer=False)
        return (obj, _var_value) if obj is not None else (None, None)

    def solve_mip(self, time_limit: float | None, warm_start: bool,
                  stop_when: Callable[[ValueOf], bool] | None = None,
                  min_time: float = 0.0) -> MipOutcome:
        """Solve the MIP (CBC has no callbacks here: ``stop_when`` is ignored)."""
        del stop_when, min_time
        opt = self._factory(time_limit)
        opt.options["ratioGap"] = float(self.options.mip_gap)
        opt.options["allowableGap"] = 1.0 - 1e-4  # integer objective
        opt.options["randomCbcSeed"] = int(self.options.seed) + 1
        if self.options.threads and self.options.threads > 1:
            opt.options["threads"] = int(self.options.threads)
        res, log = self._run(opt, warm_start)
        tc = str(res.solver.termination_condition)
        obj = self._load(res, integer=True)
        status = ("optimal" if tc == "optimal" else "infeasible" if tc == "infeasible"
                  else "limit" if tc in ("maxTimeLimit", "maxIterations", "intermediateNonInteger",
                                         "maxEvaluations") else "error")
        note = ""
        logged = cbc_log_incumbent(log)
        if obj is None and logged is not None:
            note = (f"CBC logged an integer solution of {logged:g} but its solution file held "
                    f"no integer solution ({tc}); the best route seen is kept")
        if status == "optimal" and obj is None:
            status = "error"
        bound = cbc_log_bound(log, obj)
        if bound is None and status == "optimal" and obj is not None:
            bound = obj + 1.0 - 1e-4  # proved within CBC's allowable (absolute) gap
        m = re.search(r"Enumerated nodes:\s+(\d+)", log)
        nodes = int(m.group(1)) if m else None
        return MipOutcome(status, obj, bound, nodes, _var_value if obj is not None else None,
                          [], message=tc, note=note)


def cbc_log_incumbent(log: str) -> float | None:
    """The best integer objective CBC's log reports (``Integer solution of -V``), or None."""
    found = re.findall(r"Integer solution of\s+(\S+)", log)
    values = []
    for text in found:
        with contextlib.suppress(ValueError):
            values.append(abs(float(text)))
    return max(values) if values else None


def cbc_log_bound(log: str, objective: float | None) -> float | None:
    """The dual bound of a maximisation with a non-negative objective, from CBC's log.

    CBC minimises internally and prints the bound as ``Upper bound:`` or ``Lower bound:``
    with either sign depending on the path taken (Pyomo's plugin has passed it on with the
    wrong sign). Packets are never negative, so every valid bound is ``>= 0``: its
    magnitude is the bound, and it must not be below the incumbent. Anything else is not
    trusted (None).
    """
    found = re.findall(r"^(?:Upper|Lower) bound:\s+(\S+)", log, flags=re.M)
    for text in reversed(found):
        try:
            v = abs(float(text))
        except ValueError:
            continue
        if math.isfinite(v) and v < 1e40 and (objective is None or v >= objective - 1e-6):
            return v
    return None


register_solver("highs", probe=_highs_probe,
                summary="HiGHS via Pyomo appsi (persistent)")(HighsBackend)
register_solver("cbc", probe=_cbc_probe,
                summary="CBC via Pyomo, executable from the pulp wheel")(CbcBackend)
