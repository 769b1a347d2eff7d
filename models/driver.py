"""The exact-solve driver shared by the formulations: warm start, root cuts, cut loop, Result.

``mtz`` is one MIP solve. ``lazy`` is a cut loop on a persistent model, because HiGHS's
lazy-constraint callback does not fire today (``../shared/notes/solver-facts.md``):

1. LP relaxation without subtour cuts: ``root_lp_bound``.
2. Root cutting planes: GSECs separated from fractional LP solutions by minimum
   ``s``-``k`` cuts (max-flow), LP re-solved, until none is violated (``root_bound``).
   Every 10 rounds and before each MIP, reduced-cost fixing: an ``x`` or ``y`` at 0 in the
   last LP whose reduced cost shows that using it cannot beat the best route by one packet
   is fixed to 0 (then the MIP holds only better routes; a start that uses a fixed
   variable is not passed).
3. Re-solve loop: each MIP is a relaxation of the problem, so its dual bound is a valid
   upper bound (the smallest is kept). Subtours of its solution and of every improving
   incumbent seen by the callback become GSECs; the depot's cycle of an infeasible
   solution, repaired by 2-opt / Or-opt and insertion, is validated and becomes the next
   MIP start when it is the best route so far. It stops when a MIP solution has no
   subtour (then it is optimal), when the best route reaches the bound, or at the time limit.

Objectives are integer packet counts, so a bound ``b`` is reported as ``floor(b + 1e-6)``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import pyomo.environ as pyo

from dcr_opt.errors import DcrError, InvalidRouteError
from dcr_opt.instance import Instance
from dcr_opt.registry import get_solver, register_method
from dcr_opt.solution import Problem, Result, Solution, Status, evaluate

from .backends import MipOutcome, SolverOptions, ValueOf

EXACT_OPTIONS = ("solver", "time_limit", "mip_gap", "threads", "seed", "verbose", "warm_start",
                 "root_rounds")


@dataclass(frozen=True)
class Formulation:
    """How the driver talks to one formulation module."""

    name: str
    build_model: Callable[[Instance, Problem, float], pyo.ConcreteModel]
    set_start: Callable[[pyo.ConcreteModel, Sequence[int]], None]
    route_from_values: Callable[[pyo.ConcreteModel, ValueOf],
                                tuple[list[int] | None, list[list[int]]]]
    add_cut: Callable[[pyo.ConcreteModel, frozenset[int], int], Any] | None = None
    separate: Callable[[pyo.ConcreteModel, ValueOf], list[tuple[frozenset[int], int]]] | None = None


def int_bound(bound: float | None) -> float | None:
    """Integer objectives: a bound ``b`` can be tightened to ``floor(b + 1e-6)``."""
    return None if bound is None else float(math.floor(bound + 1e-6))


def resolve_warm_start(instance: Instance, problem: Problem, budget: float,
                       warm_start: Any) -> tuple[list[int] | None, str | None]:
    """A warm start given as a Solution, a route of ids, a Result, or a method name."""
    if warm_start is None or warm_start == "none":
        return None, None
    if isinstance(warm_start, str):
        from dcr_opt.registry import get_method
        from dcr_opt.solve import solve

        spec = get_method(warm_start)
        if spec.kind != "heuristic":
            raise DcrError(f"warm start {warm_start!r} must be a heuristic")
        res = solve(instance, problem, budget, warm_start,
                    **({"seed": 0} if "seed" in spec.options else {}))
        if res.route is None:
            return None, warm_start
        return instance.to_indices(res.route), warm_start
    if isinstance(warm_start, Result):
        route = warm_start.route
        label = warm_start.method
    else:
        route = warm_start.route if isinstance(warm_start, Solution) else tuple(warm_start)
        label = "given route"
    if route is None:
        return None, label
    evaluate(instance, problem, budget, route)  # raises on an invalid start
    return instance.to_indices(route), label


class _Best:
    """The best validated route so far and the primal/dual trace."""

    def __init__(self, instance: Instance, problem: Problem, budget: float, t0: float) -> None:
        self.instance, self.problem, self.budget, self.t0 = instance, problem, budget, t0
        self.route: list[int] | None = None
        self.objective: int | None = None
        self.bound: float | None = None
        self.first_s: float | None = None
        self.best_s: float | None = None
        self.trace: list[tuple[float, float | None, float | None]] = []

    def now(self) -> float:
        return time.perf_counter() - self.t0

    def offer(self, route: list[int] | None) -> bool:
        if route is None:
            return False
        try:
            ev = evaluate(self.instance, self.problem, self.budget, self.instance.to_ids(route))
        except InvalidRouteError:
            return False
        if self.objective is not None and ev.objective <= self.objective:
            return False
        t = self.now()
        self.route, self.objective = list(route), ev.objective
        if self.bound is not None and self.bound < ev.objective:
            self.bound = float(ev.objective)  # a valid bound can only be off by tolerance
        self.first_s = t if self.first_s is None else self.first_s
        self.best_s = t
        self.trace.append((t, float(ev.objective), self.bound))
        return True

    def tighten(self, bound: float | None) -> None:
        b = int_bound(bound)
        if b is not None and self.objective is not None and b < self.objective:
            b = float(self.objective)  # below a validated route only by solver tolerance
        if b is not None and (self.bound is None or b < self.bound):
            self.bound = b
            self.trace.append((self.now(), None if self.objective is None
                               else float(self.objective), b))

    @property
    def closed(self) -> bool:
        return (self.objective is not None and self.bound is not None
                and self.objective >= self.bound - 1e-9)


def _repair(instance: Instance, problem: Problem, budget: float,
            route: list[int] | None) -> list[int] | None:
    from dcr_opt.heuristics.ils import local_optimum

    if route is None:
        return None
    return local_optimum(instance, problem, budget, route)


def solve_exact(form: Formulation, instance: Instance, problem: Problem, budget: float, *,
                solver: str = "highs", time_limit: float | None = None, mip_gap: float = 0.0,
                threads: int = 1, seed: int = 0, verbose: bool = False, warm_start: Any = None,
                root_rounds: int = 1000) -> Result:
    """Solve one case exactly with ``form`` on ``solver``; see the module docstring."""
    if time_limit is not None and not (time_limit > 0):
        raise DcrError(f"time limit must be > 0 seconds, got {time_limit}")
    if not (0 <= mip_gap < 1):
        raise DcrError(f"mip gap must be in [0, 1), got {mip_gap}")
    spec = get_solver(solver)
    spec.require()
    t0 = time.perf_counter()
    best = _Best(instance, problem, budget, t0)
    deadline = None if time_limit is None else t0 + time_limit
    stats: dict[str, Any] = {"formulation": form.name, "cuts": 0, "rounds": 0, "mip_solves": 0,
                             "nodes": 0}
    notes: list[str] = []

    warm, warm_label = resolve_warm_start(instance, problem, budget, warm_start)
    if warm_label:
        stats["warm_start"] = warm_label
        if best.offer(warm):
            stats["warm_start_objective"] = best.objective

    tb = time.perf_counter()
    m = form.build_model(instance, problem, budget)
    stats["build_s"] = time.perf_counter() - tb
    stats["variables"] = m.nvariables()
    stats["constraints"] = m.nconstraints()
    opts = SolverOptions(time_limit, mip_gap, threads, seed, verbose)
    backend = spec.factory(m, opts)

    fixed: list[Any] = []
    fixed_ids: set[int] = set()

    def fix_by_reduced_cost(bound: float | None, vals: ValueOf | None,
                            reduced: ValueOf | None) -> None:
        """Fix to 0 every x and y at 0 in an LP relaxation (value ``bound``) whose reduced
        cost shows that a route using it collects at most the best route's packets."""
        if bound is None or vals is None or reduced is None or best.objective is None:
            return
        slack = bound - best.objective - 1 + 1e-3
        new = [v for comp in (m.x, m.y) for v in comp.values()
               if id(v) not in fixed_ids and v.ub is not None and v.ub > 0
               and vals(v) < 1e-9 and abs(reduced(v)) > slack]
        backend.fix_to_zero(new)
        fixed.extend(new)
        fixed_ids.update(id(v) for v in new)
        stats["fixed_by_reduced_cost"] = len(fixed)

    lp, values = backend.solve_lp()
    stats["root_lp_bound"] = lp
    root = lp
    last_lp = (lp, values, backend.reduced_costs())
    if form.separate is not None and values is not None:
        for _ in range(root_rounds):
            if deadline is not None and time.perf_counter() > t0 + 0.5 * time_limit:
                notes.append("root cutting planes stopped at half the time limit")
                break
            if stats["rounds"] % 10 == 0:
                fix_by_reduced_cost(*last_lp)
            cuts = form.separate(m, values)
            if not cuts:
                break
            backend.add_rows([form.add_cut(m, subset, k) for subset, k in cuts])
            stats["cuts"] += len(cuts)
            stats["rounds"] += 1
            lp, values = backend.solve_lp()
            if values is None:
                break
            root = lp
            last_lp = (lp, values, backend.reduced_costs())
    # With fixings the LP only holds routes better than the best one: max() keeps it valid.
    stats["root_bound"] = root if best.objective is None or root is None else max(
        root, float(best.objective))
    best.tighten(root)

    def absorb(val: ValueOf, cuts: set[tuple[frozenset[int], int]]) -> bool:
        """Offer a MIP solution; True if it has no subtour (then it is a real route)."""
        route, subtours = form.route_from_values(m, val)
        if not subtours:
            best.offer(route)
            return route is not None
        for tour in subtours:
            cuts.add((frozenset(tour), max(tour, key=lambda v: (instance.packets[v], -v))))
        best.offer(_repair(instance, problem, budget, route))
        return False

    def has_subtour(val: ValueOf) -> bool:
        return bool(form.add_cut is not None and form.route_from_values(m, val)[1])

    patience = 0.5
    while not best.closed:
        remaining = None if deadline is None else deadline - time.perf_counter()
        if remaining is not None and remaining <= 0.05:
            break
        fix_by_reduced_cost(*last_lp)
        start = best.route is not None
        if start:
            form.set_start(m, best.route)
            # A start that uses a fixed variable is not feasible for the restricted MIP.
            start = not any((v.value or 0) > 0.5 for v in fixed)
        # Interrupt a MIP whose incumbent has a subtour once it ran min_time (doubling).
        out: MipOutcome = backend.solve_mip(remaining, start, stop_when=has_subtour,
                                            min_time=patience)
        patience = min(2 * patience, 30.0)
        stats["mip_solves"] += 1
        stats["nodes"] += out.nodes or 0
        if out.status == "error":
            notes.append(f"solver ended with {out.message}")
        if out.status == "infeasible":
            if fixed and best.objective is not None:
                best.tighten(best.objective)  # nothing better outside the fixed variables
            else:
                notes.append("the MIP is infeasible")
            break
        new_cuts: set[tuple[frozenset[int], int]] = set()
        for inc in out.incumbents:
            absorb(inc.value, new_cuts)
        final_is_route = out.value is not None and absorb(out.value, new_cuts)
        # The dual bound, not the objective: the solvers stop at an absolute gap below 1.
        best.tighten(out.bound)
        if out.status == "optimal" and final_is_route:
            break  # optimal for a relaxation and feasible: proved (within the gap)
        if form.add_cut is None or not new_cuts:
            break
        ordered = sorted(new_cuts, key=lambda c: (len(c[0]), sorted(c[0])))
        backend.add_rows([form.add_cut(m, subset, k) for subset, k in ordered])
        stats["cuts"] += len(new_cuts)

    elapsed = time.perf_counter() - t0
    stats.update(time_to_first_s=best.first_s, time_to_best_s=best.best_s,
                 trace=best.trace + [(elapsed, None if best.objective is None
                                      else float(best.objective), best.bound)])
    if best.route is None:
        return Result.without_route(instance, problem, budget, method=form.name,
                                    status=Status.TIME_LIMIT_NO_SOLUTION, bound=best.bound,
                                    solver=solver, stats=stats, notes=tuple(notes))
    gap_ok = (best.bound is not None and best.objective is not None and
              (best.closed or (mip_gap > 0 and best.bound - best.objective
                               <= mip_gap * max(abs(best.bound), abs(best.objective)))))
    status = Status.OPTIMAL if gap_ok else Status.TIME_LIMIT
    if gap_ok and not best.closed:
        notes.append(f"optimal within the requested mip gap {mip_gap:g}")
    return Result.from_route(instance, problem, budget, instance.to_ids(best.route),
                             method=form.name, status=status, bound=best.bound, solver=solver,
                             stats=stats, notes=tuple(notes))


def register_formulation(form: Formulation, summary: str) -> None:
    """Register ``form`` as an exact method under its name."""

    def run(instance: Instance, problem: Problem, budget: float, **options: Any) -> Result:
        return solve_exact(form, instance, problem, budget, **options)

    run.__name__ = f"solve_{form.name}"
    run.__doc__ = f"Exact method {form.name!r}: see :func:`solve_exact`."
    register_method(form.name, kind="exact", summary=summary, options=EXACT_OPTIONS)(run)
