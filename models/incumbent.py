"""The incumbent of an exact run: the best validated route, where it came from, the
proved bound, the conflicts between the two, and the trace of both over time."""

from __future__ import annotations

import math
import time

from dcr_opt.errors import InvalidRouteError
from dcr_opt.instance import Instance
from dcr_opt.solution import Problem, evaluate

#: A bound or objective may be off by this much (relative, at least this absolute) and
#: still be read as agreeing: the solvers' feasibility tolerances, nothing more.
AGREE_TOL = 1e-6


def agree_tol(value: float) -> float:
    return AGREE_TOL * max(1.0, abs(value))


def int_bound(bound: float | None) -> float | None:
    """Integer objectives: a bound ``b`` can be tightened to ``floor(b + tol)``.

    ``tol`` stays below 1e-5: the solvers stop at an absolute gap of ``1 - 1e-4``, so a
    bound of ``obj + 0.9999`` must still round down to ``obj``.
    """
    if bound is None:
        return None
    return float(math.floor(bound + min(agree_tol(bound), 1e-5)))


class Incumbent:
    """The best validated route so far, where it came from, the bound, and the trace.

    ``restricted`` is set once reduced-cost fixing has removed variables: from then on
    the model holds only routes better than the incumbent, and ``max(bound, incumbent)``
    is the valid bound. Any other bound below a validated route is recorded in
    ``conflicts`` (the run then ends with status ``error``).
    """

    def __init__(self, instance: Instance, problem: Problem, budget: float, t0: float) -> None:
        self.instance, self.problem, self.budget, self.t0 = instance, problem, budget, t0
        self.route: list[int] | None = None
        self.objective: int | None = None
        self.source: str | None = None
        self.bound: float | None = None
        self.restricted = False
        self.conflicts: list[str] = []
        self.first_s: float | None = None
        self.best_s: float | None = None
        self.trace: list[tuple[float, float | None, float | None]] = []

    def now(self) -> float:
        return time.perf_counter() - self.t0

    def offer(self, route: list[int] | None, source: str) -> bool:
        """Validate ``route``; keep it if it is the best so far. True if kept."""
        if route is None:
            return False
        try:
            ev = evaluate(self.instance, self.problem, self.budget, self.instance.to_ids(route))
        except InvalidRouteError:
            return False
        if self.objective is not None and ev.objective <= self.objective:
            return False
        t = self.now()
        self.route, self.objective, self.source = list(route), ev.objective, source
        if self.bound is not None and ev.objective > self.bound:
            self.conflict(f"the {source} collects {ev.objective} packets, above the bound "
                          f"{self.bound:g} proved earlier")
        self.first_s = t if self.first_s is None else self.first_s
        self.best_s = t
        self.trace.append((t, float(ev.objective), self.bound))
        return True

    def tighten(self, bound: float | None, what: str) -> None:
        """Take ``bound`` (from ``what``) if it is smaller than the current one."""
        b = int_bound(bound)
        if b is None:
            return
        if self.objective is not None and b < self.objective:
            if not self.restricted:
                self.conflict(f"{what} gave the bound {bound:.10g}, below the validated "
                              f"{self.source} of {self.objective} packets")
                return
            b = float(self.objective)  # nothing better outside the fixed variables
        if self.bound is None or b < self.bound:
            self.bound = b
            self.trace.append((self.now(), None if self.objective is None
                               else float(self.objective), b))

    def conflict(self, text: str) -> None:
        self.conflicts.append(text)

    @property
    def closed(self) -> bool:
        return (self.objective is not None and self.bound is not None
                and self.objective >= self.bound - 1e-9)
