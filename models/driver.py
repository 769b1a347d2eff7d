"""The exact-solve driver shared by the formulations: warm start, root cuts, cut loop, Result.

``mtz``, ``mtz-dl``, ``scf`` and ``mcf`` are one MIP solve each. ``lazy`` on a back end that
separates in its own tree (:class:`.SeparatingBackend`: ``scip``, ``gurobi``) is one
branch-and-cut solve: the driver hands it the formulation's :class:`.Separation`, skips the
root cutting planes (step 3), and step 4 ends after its one MIP (no subtour is left). On
``highs`` and ``cbc`` it is a cut loop on a persistent model, because HiGHS's
lazy-constraint callback does not fire today (``../shared/notes/solver-facts.md``) and
Pyomo gives CBC none:

1. Warm start: a heuristic's route (by default a short ILS run; ``"none"`` for none),
   validated; its time counts in the run. The packets within reach of the budget
   (:attr:`.FormulationData.reach_bound`) bound the run before any LP; a time limit that
   runs out while the model is built or loaded ends the run there (no solve is started).
2. LP relaxation without subtour cuts: ``root_lp_bound``.
3. Root cutting planes: GSECs separated from fractional LP solutions by minimum
   ``s``-``k`` cuts (max-flow), LP re-solved, until none is violated (``root_bound``).
   Every 10 rounds and before each MIP, reduced-cost fixing: an ``x`` or ``y`` at 0 in the
   last LP whose reduced cost shows that using it cannot beat the best route by one packet
   is fixed to 0 (then the MIP holds only better routes; a start that uses a fixed
   variable is not passed).
4. Re-solve loop: each MIP is a relaxation of the problem, so its dual bound is a valid
   upper bound (the smallest is kept). Subtours of its solution and of every improving
   incumbent seen by the callback become GSECs; the depot's cycle of every incumbent,
   repaired by 2-opt / Or-opt and insertion, is validated and becomes the next MIP start
   when it is the best route so far. It stops when a MIP solution has no subtour (then it
   is optimal), when the best route reaches the bound, or at the time limit.

Objectives are integer packet counts, so a bound ``b`` is reported as ``floor(b + tol)``.
Nothing is papered over: every MIP solution's objective is recomputed from its values
(a mismatch is solved again on a cleared solver, then reported), and a bound below a
validated route is an error (status ``error``, both numbers in the notes), never raised
to the route's value. The one exception is proved, not assumed: once variables are fixed
by reduced cost, the restricted model holds only routes better than the incumbent, so
``max(bound, incumbent)`` is the valid bound.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import pyomo.environ as pyo
from pyomo.repn import generate_standard_repn

from dcr_opt.errors import DcrError, InvalidRouteError
from dcr_opt.instance import Instance
from dcr_opt.options import check_int, check_seed, check_time_limit
from dcr_opt.registry import MethodKind, get_solver
from dcr_opt.solution import Problem, Result, Solution, Status, evaluate
from dcr_opt.stats import ExactStats

from .backend import (
    Backend,
    MipOutcome,
    MipStatus,
    SeparatingBackend,
    Separation,
    SolverFailure,
    SolverOptions,
    ValueOf,
)
from .data import FormulationData

#: The warm start of every exact method unless the caller says otherwise (``"none"``): an
#: ILS run from Greedy 2's route with the ``ils`` method's own defaults (seed 0,
#: :data:`DEFAULT_WARM_ITERATIONS` iterations), given at most a tenth of the time limit; its
#: time counts in the run. So an exact run never returns less than ``ils`` alone with its
#: defaults whenever a tenth of the limit lets those iterations finish (0.6-0.7 s at 107-152
#: sensors). With 200 iterations, as before, ``highs`` ended pr107-gen3 at 180 s with the
#: warm start's 1756 (benchmarks/results/exact_scale.md) where ``ils`` alone finds 1877.
DEFAULT_WARM_START = "default"
DEFAULT_WARM_ITERATIONS = 2000  # = the ``iterations`` default of heuristics.ils.ils

#: From this many sensors up, a time-limited run's default warm start has no iteration cap:
#: the ILS runs for its whole tenth of the limit. On rd400 and pcb442 (Gen1-3, 600 s,
#: benchmarks/results/large-200-iterations/) SCIP's tree got no further than 2 nodes, and
#: every run's route (from 200 iterations or the LP rounding) was below what ILS alone
#: found in 60 s; with the whole tenth (benchmarks/results/large/) all six are above EA4OP.
DEFAULT_WARM_UNCAPPED_FROM = 200

#: The in-tree primal heuristic repairs each LP rounding once (the repair is
#: deterministic, so a rounding tried before gives no new route); it forgets them all
#: after this many.
PRIMAL_MEMORY = 10_000

#: A bound or objective may be off by this much (relative, at least this absolute) and
#: still be read as agreeing: the solvers' feasibility tolerances, nothing more.
AGREE_TOL = 1e-6


def agree_tol(value: float) -> float:
    return AGREE_TOL * max(1.0, abs(value))


@dataclass(frozen=True)
class Formulation:
    """How the driver talks to one formulation module."""

    name: str
    build_model: Callable[[Instance, Problem, float], pyo.ConcreteModel]
    set_start: Callable[[pyo.ConcreteModel, Sequence[int]], None]
    route_from_values: Callable[[pyo.ConcreteModel, ValueOf],
                                tuple[list[int] | None, list[list[int]]]]
    #: ``add_cut(model, *key)`` adds the cut a key names (``(S, k)`` for the subtour cut
    #: of a subtour ``S``; ``separate`` may return keys with more fields) and returns it.
    add_cut: Callable[..., Any] | None = None
    separate: Callable[[pyo.ConcreteModel, ValueOf], list[tuple[Any, ...]]] | None = None
    #: ``branch(model, values)``: a branching disjunction for a back end that branches
    #: itself (:attr:`.Separation.branch`), or ``None``.
    branch: Callable[[pyo.ConcreteModel, ValueOf], Any] | None = None


def int_bound(bound: float | None) -> float | None:
    """Integer objectives: a bound ``b`` can be tightened to ``floor(b + tol)``.

    ``tol`` stays below 1e-5: the solvers stop at an absolute gap of ``1 - 1e-4``, so a
    bound of ``obj + 0.9999`` must still round down to ``obj``.
    """
    if bound is None:
        return None
    return float(math.floor(bound + min(agree_tol(bound), 1e-5)))


def resolve_warm_start(instance: Instance, problem: Problem, budget: float, warm_start: Any,
                       time_limit: float | None = None) -> tuple[list[int] | None, str | None]:
    """A warm start given as a Solution, a route of ids, a Result, or a method name.

    ``None`` and ``"none"`` mean no warm start; ``"default"`` a short ILS run (see
    :data:`DEFAULT_WARM_START`; with a time limit and at least
    :data:`DEFAULT_WARM_UNCAPPED_FROM` sensors it runs for a tenth of the limit). A named
    heuristic that takes a time limit gets at most half of ``time_limit``.
    """
    if warm_start is None or warm_start == "none":
        return None, None
    if isinstance(warm_start, str):
        from dcr_opt.registry import get_method
        from dcr_opt.solve import solve

        # Every heuristic takes a seed and a time limit (solve() drops what it ignores).
        if warm_start == DEFAULT_WARM_START:
            name, share = "ils", 0.1
            opts: dict[str, Any] = {"seed": 0, "iterations": DEFAULT_WARM_ITERATIONS}
            label = f"ils, {DEFAULT_WARM_ITERATIONS} iterations (default)"
            if time_limit is not None and instance.n_sensors >= DEFAULT_WARM_UNCAPPED_FROM:
                opts["iterations"] = 10**9  # the time share is the limit
                label = (f"ils, a tenth of the time limit (default from "
                         f"{DEFAULT_WARM_UNCAPPED_FROM} sensors)")
        else:
            if get_method(warm_start).kind is not MethodKind.HEURISTIC:
                raise DcrError(f"warm start {warm_start!r} must be a heuristic")
            name, share, opts, label = warm_start, 0.5, {"seed": 0}, warm_start
            spec = get_method(warm_start)
            if spec.until_limit is not None:  # its default count, not the whole share
                opts[spec.until_limit] = spec.default_count
        if time_limit is not None:
            opts["time_limit"] = share * time_limit
        res = solve(instance, problem, budget, name, **opts)
        return (None if res.route is None else instance.to_indices(res.route)), label
    if isinstance(warm_start, Result):
        route = warm_start.route
        label = warm_start.method
    elif isinstance(warm_start, Solution | Sequence) and not isinstance(warm_start, bytes):
        route = warm_start.route if isinstance(warm_start, Solution) else tuple(warm_start)
        label = "given route"
    else:
        raise DcrError(f"warm start must be a heuristic's name, a route, a Solution or a "
                       f"Result, got {type(warm_start).__name__}")
    if route is None:
        return None, label
    evaluate(instance, problem, budget, route)  # raises on an invalid start
    return instance.to_indices(route), label


class _Best:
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


@dataclass
class _Loop:
    """What one exact run carries from step to step."""

    form: Formulation
    instance: Instance
    problem: Problem
    budget: float
    model: pyo.ConcreteModel
    loaded: Backend | None  # None until the model is loaded into the solver
    best: _Best
    deadline: float | None
    stats: ExactStats
    notes: list[str] = field(default_factory=list)
    fixed: list[Any] = field(default_factory=list)
    fixed_ids: set[int] = field(default_factory=set)
    last_lp: tuple[float | None, ValueOf | None, ValueOf | None] = (None, None, None)
    hit_limit: bool = False
    _objective: Any = None

    @property
    def backend(self) -> Backend:
        if self.loaded is None:
            raise AssertionError("the solver is used before the model is loaded")
        return self.loaded

    def remaining(self) -> float | None:
        return None if self.deadline is None else self.deadline - time.perf_counter()

    def objective_at(self, val: ValueOf) -> float:
        """The model's objective recomputed from a solution's values."""
        if self._objective is None:
            repn = generate_standard_repn(self.model.packets.expr, compute_values=True)
            self._objective = (float(repn.constant or 0.0),
                               list(zip(repn.linear_coefs, repn.linear_vars, strict=True)))
        const, terms = self._objective
        return const + sum(float(c) * val(v) for c, v in terms)


def _repair(instance: Instance, problem: Problem, budget: float,
            route: list[int] | None) -> list[int] | None:
    from dcr_opt.heuristics.ils import local_optimum

    if route is None:
        return None
    return local_optimum(instance, problem, budget, route)


def _fix_by_reduced_cost(run: _Loop) -> None:
    """Fix to 0 every x and y at 0 in the last LP relaxation whose reduced cost shows that
    a route using it collects at most the best route's packets."""
    bound, vals, reduced = run.last_lp
    best = run.best
    if bound is None or vals is None or reduced is None or best.objective is None:
        return
    slack = bound - best.objective - 1 + 1e-3
    m = run.model
    new = [v for comp in (m.x, m.y) for v in comp.values()
           if id(v) not in run.fixed_ids and v.ub is not None and v.ub > 0
           and vals(v) < 1e-9 and abs(reduced(v)) > slack]
    if not new:
        return
    run.backend.fix_to_zero(new)
    run.fixed.extend(new)
    run.fixed_ids.update(id(v) for v in new)
    best.restricted = True
    run.stats.fixed_by_reduced_cost = len(run.fixed)


def _solve_lp(run: _Loop) -> tuple[float | None, ValueOf | None]:
    limit, began = run.remaining(), time.perf_counter()
    try:
        lp, values = run.backend.solve_lp(limit)
    except SolverFailure as exc:
        run.notes.append(f"LP relaxation failed: {exc}")
        return None, None
    _note_overrun(run, f"an LP relaxation on {run.backend.name}", time.perf_counter() - began,
                  limit)
    if values is not None and lp is not None:
        check = run.objective_at(values)
        if abs(check - lp) > agree_tol(lp):
            run.notes.append(f"the LP relaxation reported {lp:g} but its values give "
                             f"{check:g}; its bound is not used")
            return None, None
        run.last_lp = (lp, values, run.backend.reduced_costs())
    return lp, values


def _root_cutting_planes(run: _Loop, root_rounds: int, time_limit: float | None) -> None:
    """LP relaxation, then separation rounds until no cut is violated (step 2)."""
    t0 = run.best.t0
    lp, values = _solve_lp(run)
    run.stats.root_lp_bound = lp
    root = lp
    form = run.form
    if form.separate is not None and values is not None:
        for _ in range(root_rounds):
            if time_limit is not None and time.perf_counter() > t0 + 0.5 * time_limit:
                run.notes.append("root cutting planes stopped at half the time limit")
                break
            if run.stats.rounds % 10 == 0:
                _fix_by_reduced_cost(run)
            cuts = form.separate(run.model, values)
            if not cuts:
                break
            run.backend.add_rows([form.add_cut(run.model, *cut) for cut in cuts])
            run.stats.cuts += len(cuts)
            run.stats.rounds += 1
            lp, values = _solve_lp(run)
            if values is None:
                break
            root = lp
    best = run.best
    # With fixings the LP only holds routes better than the best one: max() keeps it valid.
    run.stats.root_bound = root if best.objective is None or root is None else (
        max(root, float(best.objective)) if best.restricted else root)
    best.tighten(root, "the root LP relaxation")


def _subtour_cut(run: _Loop, tour: list[int]) -> tuple[frozenset[int], int]:
    """The GSEC of a subtour: its node set and, as ``k``, its node with the most packets."""
    packets = run.instance.packets
    return frozenset(tour), max(tour, key=lambda v: (packets[v], -v))


def _separation(run: _Loop) -> Separation:
    """The formulation's cuts as an in-tree back end calls them (see :class:`.Separation`)."""
    form, m = run.form, run.model
    assert form.add_cut is not None and form.separate is not None

    def subtours(val: ValueOf) -> list[list[int]]:
        return form.route_from_values(m, val)[1]

    def rows(cuts: list[tuple[Any, ...]]) -> list[Any]:
        run.stats.cuts += len(cuts)
        return [form.add_cut(m, *cut) for cut in cuts]

    tried: set[tuple[int, ...]] = set()  # LP roundings already repaired (deterministic)

    def primal(val: ValueOf) -> bool:
        start = _lp_route(run, val)
        if start is None or tuple(start) in tried:
            return False
        if len(tried) >= PRIMAL_MEMORY:
            tried.clear()
        tried.add(tuple(start))
        route = _repair(run.instance, run.problem, run.budget, start)
        if not run.best.offer(route, "LP rounding, repaired"):
            return False
        form.set_start(m, route)
        return True

    def branch(val: ValueOf) -> Any:
        return None if form.branch is None else form.branch(m, val)

    return Separation(fractional=lambda val: rows(form.separate(m, val)),
                      integral=lambda val: rows([_subtour_cut(run, t) for t in subtours(val)]),
                      violated=lambda val: bool(subtours(val)), primal=primal,
                      branch=branch)


def _lp_route(run: _Loop, val: ValueOf) -> list[int] | None:
    """The stops with ``y >= 1/2`` in an LP solution, in nearest-neighbour order from the
    start (the repair then drops stops to the budget and reorders by 2-opt and Or-opt)."""
    m = run.model
    left = {v for v in m.V if val(m.y[v]) >= 0.5}
    if not left:
        return None
    d = run.instance.dist
    s, t = m.dcr.s, m.dcr.t
    route, here = [s], s
    while left:
        here = min(left, key=lambda v: (d[here, v], v))
        left.discard(here)
        route.append(here)
    return [*route, t]


def _absorb(run: _Loop, val: ValueOf, cuts: set[tuple[frozenset[int], int]],
            source: str) -> bool:
    """Offer a MIP solution; True if it has no subtour (then it is a real route)."""
    route, subtours = run.form.route_from_values(run.model, val)
    if not subtours:
        run.best.offer(route, source)
        return route is not None
    for tour in subtours:
        cuts.add(_subtour_cut(run, tour))
    run.best.offer(_repair(run.instance, run.problem, run.budget, route),
                   f"repaired {source}")
    return False


def _checked_mip(run: _Loop, start: bool, patience: float) -> MipOutcome:
    """One MIP solve whose reported objective agrees with its solution's values.

    A disagreement (HiGHS has reported 211 with a solution worth 92 after an LP solve on
    the same object) is solved once more on a cleared solver; a second one is a conflict.
    """
    form = run.form

    def has_subtour(val: ValueOf) -> bool:
        return bool(form.add_cut is not None and form.route_from_values(run.model, val)[1])

    for attempt in (1, 2):
        # Interrupt a MIP whose incumbent has a subtour once it ran min_time (doubling).
        limit, began = run.remaining(), time.perf_counter()
        try:
            out: MipOutcome = run.backend.solve_mip(limit, start,
                                                    stop_when=has_subtour, min_time=patience)
        except SolverFailure as exc:
            return MipOutcome(MipStatus.ERROR, None, None, None, None, [], message=str(exc))
        _note_overrun(run, f"the {run.backend.name} MIP", time.perf_counter() - began, limit)
        run.stats.mip_solves += 1
        run.stats.nodes += out.nodes or 0
        if out.value is None or out.objective is None:
            return out
        check = run.objective_at(out.value)
        if abs(check - out.objective) <= agree_tol(out.objective):
            return out
        text = (f"the {run.backend.name} MIP reported objective {out.objective:g} but its "
                f"solution's values give {check:g}")
        if attempt == 2:
            run.best.conflict(text + " (twice, the second time on a cleared solver)")
            return MipOutcome(MipStatus.ERROR, None, None, out.nodes, None, [], message=text)
        run.notes.append(text + "; solved again on a cleared solver")
        run.backend.reset()
    raise AssertionError("unreachable")


#: A step that runs past the time limit it was given by more than this (seconds, or this
#: fraction of the limit if larger) is named in the run's notes.
OVERRUN_NOTE_S, OVERRUN_NOTE_FRACTION = 1.0, 0.02


def _note_overrun(run: _Loop, step: str, took: float, limit: float | None) -> None:
    """Say so in the notes when ``step`` took longer than its time limit: a solver that does
    not check its limit in every phase overruns it (HiGHS's analytic centre did, on 80,000
    columns, until the ``highs`` back end switched it off; see docs/models.md), and the
    run's time is then not what was asked for."""
    if limit is None:
        return
    over = took - max(limit, 0.0)
    if over > max(OVERRUN_NOTE_S, OVERRUN_NOTE_FRACTION * max(limit, 0.0)):
        run.notes.append(f"{step} ran {took:.1f} s against a time limit of "
                         f"{max(limit, 0.0):.1f} s ({over:.1f} s over): it did not stop at "
                         "its limit")


def _resolve_loop(run: _Loop) -> None:
    """MIP, cuts from its subtours, repaired starts, until proved or out of time (step 3)."""
    best, form, m = run.best, run.form, run.model
    patience = 0.5
    while not best.closed and not best.conflicts:
        remaining = run.remaining()
        if remaining is not None and remaining <= 0.05:
            run.hit_limit = True
            break
        _fix_by_reduced_cost(run)
        start = best.route is not None
        if start:
            form.set_start(m, best.route)
            # A start that uses a fixed variable is not feasible for the restricted MIP.
            start = not any((v.value or 0) > 0.5 for v in run.fixed)
        out = _checked_mip(run, start, patience)
        patience = min(2 * patience, 30.0)
        if out.root_bound is not None and run.stats.mip_solves == 1:
            run.stats.root_bound = out.root_bound  # in-tree: after the solver's root cuts
        if out.note:
            run.notes.append(out.note)
        if out.status is MipStatus.ERROR:
            run.notes.append(f"solver ended with {out.message}")
            break
        if out.status is MipStatus.INFEASIBLE:
            if best.restricted and best.objective is not None:
                best.tighten(best.objective, "an infeasible restricted MIP")
            else:
                best.conflict("the MIP is infeasible, but the empty route is always "
                              "feasible when the start-end distance fits the budget")
            break
        new_cuts: set[tuple[frozenset[int], int]] = set()
        for inc in out.incumbents:
            left = run.remaining()
            if left is not None and left <= 0:
                break  # out of time: the final solution below is the one that matters
            _absorb(run, inc.value, new_cuts, "solver incumbent")
        final_is_route = out.value is not None and _absorb(run, out.value, new_cuts,
                                                           "solver solution")
        # The dual bound, not the objective: the solvers stop at an absolute gap below 1.
        best.tighten(out.bound, f"the {run.backend.name} MIP")
        left = run.remaining()
        if out.status is MipStatus.LIMIT or (left is not None and left <= 0.05):
            run.hit_limit = True  # however the MIP ended, the run is out of time
            break
        if out.status is MipStatus.OPTIMAL and final_is_route:
            break  # optimal for a relaxation and feasible: proved (within the gap)
        if form.add_cut is None or not new_cuts:
            break
        ordered = sorted(new_cuts, key=lambda c: (len(c[0]), sorted(c[0])))
        run.backend.add_rows([form.add_cut(m, *cut) for cut in ordered])
        run.stats.cuts += len(new_cuts)


def _finish(run: _Loop, mip_gap: float, solver: str) -> Result:
    """The Result: error on a conflict, else optimal, time limit or feasible (step 4)."""
    best, stats, notes = run.best, run.stats, run.notes
    elapsed = best.now()
    stats.time_to_first_s, stats.time_to_best_s = best.first_s, best.best_s
    stats.route_source = best.source
    stats.trace = (*best.trace, (elapsed, None if best.objective is None
                                 else float(best.objective), best.bound))
    common = dict(method=run.form.name, solver=solver, stats=stats)
    if best.conflicts:
        found = ("no route" if best.route is None else
                 f"best route {' '.join(map(str, run.instance.to_ids(best.route)))} "
                 f"({best.objective} packets, {best.source})")
        return Result.without_route(
            run.instance, run.problem, run.budget, status=Status.ERROR,
            notes=(*notes, *(f"inconsistent: {c}" for c in best.conflicts), found), **common)
    if best.route is None:
        status = Status.TIME_LIMIT_NO_SOLUTION if run.hit_limit else Status.ERROR
        return Result.without_route(run.instance, run.problem, run.budget, status=status,
                                    bound=best.bound, notes=tuple(notes), **common)
    gap_ok = (best.bound is not None and
              (best.closed or (mip_gap > 0 and best.bound - best.objective
                               <= mip_gap * max(abs(best.bound), abs(best.objective)))))
    if gap_ok:
        status = Status.OPTIMAL
        if not best.closed:
            notes.append(f"optimal within the requested mip gap {mip_gap:g}")
    elif run.hit_limit:
        status = Status.TIME_LIMIT
    else:
        status = Status.FEASIBLE
        notes.append("stopped without a proof before the time limit (see the notes above)")
    notes.append(f"route from the {best.source}")
    return Result.from_route(run.instance, run.problem, run.budget,
                             run.instance.to_ids(best.route), status=status, bound=best.bound,
                             notes=tuple(notes), **common)


def check_exact_options(time_limit: Any, mip_gap: Any, threads: Any, seed: Any,
                        root_rounds: Any) -> None:
    """One-line errors for exact-method options of the wrong type or range."""
    check_time_limit(time_limit)
    if isinstance(mip_gap, bool) or not isinstance(mip_gap, int | float) or not (
            0 <= mip_gap < 1):
        raise DcrError(f"mip gap must be a number in [0, 1), got {mip_gap!r}")
    check_int("threads", threads, low=1)
    check_seed(seed)
    check_int("root_rounds", root_rounds, low=0)


def solve_exact(form: Formulation, instance: Instance, problem: Problem, budget: float, *,
                solver: str = "highs", time_limit: float | None = None, mip_gap: float = 0.0,
                threads: int = 1, seed: int = 0, verbose: bool = False,
                warm_start: Any = DEFAULT_WARM_START, root_rounds: int = 1000) -> Result:
    """Solve one case exactly with ``form`` on ``solver``; see the module docstring."""
    check_exact_options(time_limit, mip_gap, threads, seed, root_rounds)
    spec = get_solver(solver)
    spec.require()
    t0 = time.perf_counter()
    best = _Best(instance, problem, budget, t0)
    stats = ExactStats(form.name)
    warm, warm_label = resolve_warm_start(instance, problem, budget, warm_start, time_limit)
    if warm_label:
        stats.warm_start = warm_label
        if best.offer(warm, f"warm start ({warm_label})"):
            stats.warm_start_objective = best.objective

    tb = time.perf_counter()
    m = form.build_model(instance, problem, budget)
    stats.build_s = time.perf_counter() - tb
    stats.variables = m.nvariables()
    stats.constraints = m.nconstraints()
    data = getattr(m, "dcr", None)
    if not isinstance(data, FormulationData):
        data = FormulationData(instance, problem, budget)
    best.tighten(data.reach_bound, "the packets within reach of the budget")
    deadline = None if time_limit is None else t0 + time_limit
    run = _Loop(form, instance, problem, budget, m, None, best, deadline, stats)
    if _out_of_time(run, "building the model") or best.closed:
        return _finish(run, mip_gap, solver)
    run.loaded = spec.factory(m, SolverOptions(time_limit, mip_gap, threads, seed, verbose))
    if _out_of_time(run, f"loading the model into {solver}"):
        return _finish(run, mip_gap, solver)
    if form.separate is not None:
        if isinstance(run.backend, SeparatingBackend):
            run.backend.set_separation(_separation(run))
            root_rounds = 0  # the solver separates at the root and in the tree
            stats.separation = "in the tree"
        else:
            stats.separation = "re-solve loop"
    _root_cutting_planes(run, root_rounds, time_limit)
    _resolve_loop(run)
    return _finish(run, mip_gap, solver)


def _out_of_time(run: _Loop, step: str) -> bool:
    """True (and noted) when the time limit ran out during ``step``: no solve is started."""
    left = run.remaining()
    if left is None or left > 0.05:
        return False
    run.hit_limit = True
    run.notes.append(f"the time limit ran out while {step} ({run.best.now():.2f} s); "
                     f"the bound counts the packets within reach of the budget")
    return True


def register_formulation(form: Formulation, summary: str) -> None:
    """Register ``form`` as an exact method under its name."""
    from .formulations import register_exact

    register_exact(form.name, lambda: form, summary)
