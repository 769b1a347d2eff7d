"""The formulation's cuts, LP rounding and branching as a back end that separates in its
own tree calls them (:class:`.Separation`; ``scip``, ``gurobi``)."""

from __future__ import annotations

from typing import Any

from . import exact_run
from .backend import Separation, ValueOf
from .exact_run import RunState, subtour_cut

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

    def primal(val: ValueOf) -> bool:
        start = exact_run.lp_route(run, val)
        if start is None or tuple(start) in tried:
            return False
        if len(tried) >= PRIMAL_MEMORY:
            tried.clear()
        tried.add(tuple(start))
        route = run.repair(run.instance, run.problem, run.budget, start)
        if not run.best.offer(route, "LP rounding, repaired"):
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

    return Separation(fractional=lambda val: rows(form.separate(m, val)),
                      integral=lambda val: rows([subtour_cut(run, t) for t in subtours(val)]),
                      violated=lambda val: bool(subtours(val)), primal=primal,
                      branch=branch)
