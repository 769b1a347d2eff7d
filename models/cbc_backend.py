"""The ``cbc`` back end: CBC through Pyomo's ``SolverFactory('cbc', executable=...)``.

The CBC executable is the one shipped in the ``pulp`` wheel (or ``$DCR_OPT_CBC``, or ``cbc``
on PATH). Each solve writes the model anew; ``warmstart=True`` passes the MIP start. CBC's
bound is read back from its log and checked against the objective's sense (Pyomo's plugin
has reported it with the wrong sign for maximisation); its time limit is wall clock
(``-timeMode elapsed``).
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import re
import shutil
import tempfile
import warnings
from collections.abc import Callable
from typing import Any

import pyomo.environ as pyo
from pyomo.common.errors import ApplicationError

from dcr_opt.errors import SolverUnavailableError

from .backend import (
    MipOutcome,
    MipStatus,
    SolverFailure,
    SolverOptions,
    ValueOf,
    log_to_stderr,
    model_value,
)
from .solvers import cbc_probe

#: What writing the model file and starting a CBC process take, kept out of CBC's limit.
CBC_START_S = 0.3
#: Less time than this left, no CBC process starts: CBC takes whole seconds (at least 1),
#: so a solve started with less left would run past the run's limit.
CBC_MIN_S = 1.0 + CBC_START_S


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


class CbcBackend:
    """CBC through Pyomo's ``SolverFactory('cbc')`` (a new CBC process per solve)."""

    name = "cbc"

    def __init__(self, model: pyo.ConcreteModel, options: SolverOptions) -> None:
        exe = cbc_executable()
        if exe is None:
            raise SolverUnavailableError(f"solver 'cbc' is not available: {cbc_probe()}")
        self.model = model
        self.options = options
        self.exe = exe

    def add_rows(self, rows: list[Any]) -> None:
        """Nothing to do: every CBC solve writes the whole model."""

    def _run(self, opt: Any, warm_start: bool) -> tuple[Any, str]:
        with tempfile.TemporaryDirectory() as tmp:
            log = os.path.join(tmp, "cbc.log")
            try:
                with log_to_stderr(self.options.verbose):
                    res = opt.solve(self.model, warmstart=warm_start, tee=self.options.verbose,
                                    load_solutions=False, logfile=log)
            except ApplicationError as exc:
                raise SolverFailure(f"CBC exited abnormally ({exc})") from None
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
            # Whole seconds: CBC 2.10.3 exits abnormally now and then given fractional ones;
            # writing the model and starting CBC take part of the limit.
            opt.options["sec"] = max(1, int(time_limit - CBC_START_S))
            opt.options["timeMode"] = "elapsed"
        return opt

    def solve_lp(self, time_limit: float | None = None
                 ) -> tuple[float | None, ValueOf | None]:
        if time_limit is not None and time_limit < CBC_MIN_S:
            return None, None  # no time for a CBC process (CBC_MIN_S)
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
        return (obj, model_value) if obj is not None else (None, None)

    def solve_mip(self, time_limit: float | None, warm_start: bool,
                  stop_when: Callable[[ValueOf], bool] | None = None,
                  min_time: float = 0.0) -> MipOutcome:
        """Solve the MIP (CBC has no callbacks here: ``stop_when`` is ignored)."""
        del stop_when, min_time
        if time_limit is not None and time_limit < CBC_MIN_S:
            return MipOutcome(MipStatus.LIMIT, None, None, 0, None, [],
                              message=f"less than {CBC_MIN_S:g} s left: CBC not started")
        opt = self._factory(time_limit)
        opt.options["ratioGap"] = float(self.options.mip_gap)
        opt.options["allowableGap"] = 1.0 - 1e-4  # integer objective
        opt.options["randomCbcSeed"] = int(self.options.seed) + 1
        if self.options.threads and self.options.threads > 1:
            opt.options["threads"] = int(self.options.threads)
        res, log = self._run(opt, warm_start)
        tc = str(res.solver.termination_condition)
        obj = self._load(res, integer=True)
        status = (MipStatus.OPTIMAL if tc == "optimal" else
                  MipStatus.INFEASIBLE if tc == "infeasible" else
                  MipStatus.LIMIT if tc in ("maxTimeLimit", "maxIterations",
                                            "intermediateNonInteger", "maxEvaluations")
                  else MipStatus.ERROR)
        note = ""
        logged = cbc_log_incumbent(log)
        if obj is None and logged is not None:
            note = (f"CBC logged an integer solution of {logged:g} but its solution file held "
                    f"no integer solution ({tc}); the best route seen is kept")
        if status is MipStatus.OPTIMAL and obj is None:
            status = MipStatus.ERROR
        bound = cbc_log_bound(log, obj)
        if bound is None and status is MipStatus.OPTIMAL and obj is not None:
            bound = obj + 1.0 - 1e-4  # proved within CBC's allowable (absolute) gap
        m = re.search(r"Enumerated nodes:\s+(\d+)", log)
        nodes = int(m.group(1)) if m else None
        return MipOutcome(status, obj, bound, nodes, model_value if obj is not None else None,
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
