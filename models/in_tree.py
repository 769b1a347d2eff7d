"""The formulation's cuts, LP rounding and branching as a back end that separates in its
own tree calls them (:class:`.Separation`; ``scip``, ``gurobi``)."""

from __future__ import annotations

import time
from typing import Any

from . import exact_run
from .backend import Separation, ValueOf
from .exact_run import RunState, subtour_cut
from .settings import DEFAULT

#: The in-tree primal heuristic repairs each LP rounding once (the repair is
#: deterministic, so a rounding tried before gives no new route); it forgets them all
#: after this many.
PRIMAL_MEMORY = 10_000


def separation(run: RunState) -> Separation:
    """The formulation's cuts as an in-tree back end calls them (see :class:`.Separation`)."""
    form, m = run.form, run.model
    assert form.add_cut is not None and form.separate is not None

    def subtours(val: ValueOf) -> list[list[int]]:
        return form.route_from_values(m, val)[1]

    def rows(cuts: list[tuple[Any, ...]]) -> list[Any]:
        run.stats.cuts += len(cuts)
        return [form.add_cut(m, *cut) for cut in cuts]

    tried: set[tuple[int, ...]] = set()  # LP roundings already repaired (deterministic)
    settings = getattr(m, "dcr_settings", DEFAULT)
    clock = {"start": time.perf_counter(), "spent": 0.0, "searches": 0}

    def searched(route: list[int] | None) -> list[int] | None:
        """``route`` improved by ``settings.primal_search`` ils iterations, when the
        searches so far are within their share of the run's time."""
        now = time.perf_counter()
        if route is None or clock["spent"] > settings.primal_search_share * (
                now - clock["start"]):
            return route
        left = run.remaining()
        if left is not None and left <= 0:
            return route
        clock["searches"] += 1
        better = run.repair(run.instance, run.problem, run.budget, route,
                            search=settings.primal_search, seed=clock["searches"],
                            time_limit=left)
        clock["spent"] += time.perf_counter() - now
        return better

    def primal(val: ValueOf) -> bool:
        start = exact_run.lp_route(run, val)
        if start is None or tuple(start) in tried:
            return False
        if len(tried) >= PRIMAL_MEMORY:
            tried.clear()
        tried.add(tuple(start))
        route = run.repair(run.instance, run.problem, run.budget, start)
        source = "LP rounding, repaired"
        if settings.primal_search:
            route, source = searched(route), "LP rounding, repaired and searched"
        if not run.best.offer(route, source):
            return False
        try:
            form.set_start(m, route)
        except KeyError as exc:  # a better route is in the model (priced root), or a bug
            run.best.conflict(f"the repaired LP rounding beats the incumbent but uses an "
                              f"edge the model does not hold ({exc})")
            return False
        return True

    def branch(val: ValueOf) -> Any:
        return None if form.branch is None else form.branch(m, val)

    # only a back end that says it takes rows of the better solutions only (``scip``)
    improving = (form.separate_improving if settings.tree_improving_rows
                 and getattr(run.backend, "optimality_rows", False) else None)

    def fractional(val: ValueOf) -> list[Any]:
        cuts = form.separate(m, val)
        if improving is not None and run.best.objective is not None:
            leave = improving(m, val, run.best.objective)
            if leave:
                # rows of the routes better than the incumbent only: the model is now
                # restricted (a bound below the incumbent proves it)
                run.best.restricted = True
                run.stats.tree_leave_rows += len(leave)
                cuts = [*cuts, *leave]
        return rows(cuts)

    return Separation(fractional=fractional,
                      integral=lambda val: rows([subtour_cut(run, t) for t in subtours(val)]),
                      violated=lambda val: bool(subtours(val)), primal=primal,
                      branch=branch)
