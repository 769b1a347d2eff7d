"""The warm start of an exact run: a heuristic's route (run through the registry), a
given route, Solution or Result, or none."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from dcr_opt.errors import DcrError
from dcr_opt.instance import Instance
from dcr_opt.registry import MethodKind, get_method
from dcr_opt.solution import Problem, Result, Solution, evaluate

#: The warm start of every exact method unless the caller says otherwise (``"none"``): an
#: ILS run from Greedy 2's route with the ``ils`` method's own defaults (seed 0,
#: :data:`DEFAULT_WARM_ITERATIONS` iterations), given at most a tenth of the time limit; its
#: time counts in the run. So an exact run never returns less than ``ils`` alone with its
#: defaults whenever a tenth of the limit lets those iterations finish (a shorter start
#: left runs below ``ils`` alone: docs/benchmarks.md).
DEFAULT_WARM_START = "default"
DEFAULT_WARM_ITERATIONS = 2000  # = the registry's default count of ``ils``

#: From this many sensors up, a time-limited run's default warm start has no iteration cap:
#: the ILS runs for its whole tenth of the limit, because at that size the tree rarely
#: finds a better route than a longer ILS run does (docs/benchmarks.md).
DEFAULT_WARM_UNCAPPED_FROM = 200


def resolve_warm_start(instance: Instance, problem: Problem, budget: float, warm_start: Any,
                       time_limit: float | None = None, stall: float = 0.0
                       ) -> tuple[list[int] | None, str | None]:
    """A warm start given as a Solution, a route of ids, a Result, or a method name.

    ``None`` and ``"none"`` mean no warm start; ``"default"`` a short ILS run (see
    :data:`DEFAULT_WARM_START`; with a time limit and at least
    :data:`DEFAULT_WARM_UNCAPPED_FROM` sensors it runs for a tenth of the limit, and then
    with ``stall > 0`` it also stops once it settles: ``ils``'s ``stall``). A named
    heuristic that takes a time limit gets at most half of ``time_limit``.
    """
    if warm_start is None or warm_start == "none":
        return None, None
    if isinstance(warm_start, str):
        # Run through the registry, not dcr_opt.solve (the layer above): the method's
        # kernels were prepared off the clock, and its Result is validated already.
        if warm_start == DEFAULT_WARM_START:
            name, share = "ils", 0.1
            opts: dict[str, Any] = {"seed": 0, "iterations": DEFAULT_WARM_ITERATIONS}
            label = f"ils, {DEFAULT_WARM_ITERATIONS} iterations (default)"
            if time_limit is not None and instance.n_sensors >= DEFAULT_WARM_UNCAPPED_FROM:
                # no count: the time share is the limit, and the search's horizon (an
                # annealing search cools over its count when given one)
                opts["iterations"] = None
                label = (f"ils, a tenth of the time limit (default from "
                         f"{DEFAULT_WARM_UNCAPPED_FROM} sensors)")
                if stall > 0:  # never below the capped start's 2000 iterations
                    opts["stall"] = stall
                    label += f", or until it stalls ({stall:g})"
        else:
            if get_method(warm_start).kind is not MethodKind.HEURISTIC:
                raise DcrError(f"warm start {warm_start!r} must be a heuristic")
            name, share, opts, label = warm_start, 0.5, {"seed": 0}, warm_start
            spec = get_method(warm_start)
            if spec.until_limit is not None:  # its default count, not the whole share
                opts[spec.until_limit] = spec.default_count
        if time_limit is not None:
            opts["time_limit"] = share * time_limit
        spec = get_method(name)
        if spec.prepare is not None:
            spec.prepare(opts)  # done off the clock already when the run came from solve()
        res = spec.func(instance, problem, budget,
                        **{k: v for k, v in opts.items() if k in spec.options})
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
