"""The library entry point: ``solve(instance, problem, budget, method, **options)``."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from .energy import DEFAULT_ROBOT, Budget, RobotModel, budget_distance
from .errors import BudgetError, DcrError
from .instance import Instance
from .options import check_common
from .registry import MethodKind, MethodSpec, get_method
from .solution import Problem, Result, Status, start_end_shortfall, within_budget


def resolve_budget(instance: Instance, budget: Budget | str | float | None,
                   robot: RobotModel = DEFAULT_ROBOT) -> float:
    """The budget as a distance in the instance's units (the instance's default if None)."""
    if budget is None:
        budget = instance.budget
    if budget is None:
        raise BudgetError(f"no budget given and instance {instance.name!r} has no default budget")
    return budget_distance(budget, instance.unit, robot)


def solve(instance: Instance, problem: Problem | str = "tsp",
          budget: Budget | str | float | None = None, method: str = "greedy2", *,
          robot: RobotModel = DEFAULT_ROBOT, **options) -> Result:
    """Run a registered method and return its validated :class:`Result`.

    Parameters
    ----------
    instance
        The problem data.
    problem
        ``"tsp"`` (BC-TSP) or ``"csp"`` (BC-CSP).
    budget
        A quantity (``"80Wh"``, ``"12km"``), a bare number in distance units, or
        ``None`` for the instance's default budget.
    method
        A registered method name (see ``dcr-opt methods``).
    robot
        The robot model that turns an energy budget into distance.
    **options
        Method options (``seed``, ``time_limit``, ``solver`` ...); unknown ones are refused.
        ``improve=True`` runs the iterated local search from the method's route (method
        name ``"<method>+ils"``); it never returns a worse route.

    Examples
    --------
    >>> from dcr_opt import Instance, solve
    >>> inst = Instance.from_points("toy", (0, 0), [(1, 3, 4, 10), (2, 6, 8, 5)])
    >>> solve(inst, "tsp", 20, "greedy2").route
    (0, 1, 2, 0)
    """
    if not isinstance(instance, Instance):
        raise DcrError(f"instance must be an Instance (see read_instance), got "
                       f"{type(instance).__name__}")
    if not isinstance(method, str):
        raise DcrError(f"method must be a method's name, got {type(method).__name__}")
    if not isinstance(robot, RobotModel):
        raise DcrError(f"robot must be a robot model such as FlatRate(), got {robot!r}")
    problem = Problem.parse(problem)
    dist_budget = resolve_budget(instance, budget, robot)
    spec = get_method(method)
    improve = bool(options.pop("improve", False))
    check_common(options)
    improve_seed = int(options.get("seed", 0) or 0)
    limit = options.get("time_limit")  # checked by check_common
    options = _method_options(spec, options)
    # The clock starts here: the distance matrix (computed on first use, a 438 MB array at
    # 7397 nodes), the method and the validation count against the limit and in runtime_s.
    t0 = time.perf_counter()
    instance.dist  # noqa: B018  (computed here, on the clock, before the method's share)
    shortfall = start_end_shortfall(instance, dist_budget)
    if shortfall is not None:
        return Result.without_route(instance, problem, dist_budget, method=method,
                                    status=Status.INFEASIBLE, notes=(shortfall,))
    t_prepare = time.perf_counter()
    if spec.prepare is not None:
        spec.prepare(options)  # imports, compiles kernels: off the clock
    if improve:
        get_method("ils").prepare({})
    t0 += time.perf_counter() - t_prepare
    if options.get("time_limit") is not None:
        options["time_limit"] = remaining(limit, t0)
    result = spec.func(instance, problem, dist_budget, **options)
    if improve:
        from .heuristics.ils import improve as ils_improve

        result = ils_improve(instance, problem, dist_budget, result, seed=improve_seed,
                             time_limit=None if limit is None else remaining(limit, t0))
    result.revalidate(instance)
    elapsed = time.perf_counter() - t0
    notes = result.notes
    if result.route is not None and len(result.route) == 2:
        if instance.n_sensors == 0:
            notes = notes + ("the instance has no sensors: empty tour",)
        elif not any_sensor_reachable(instance, dist_budget):
            notes = notes + ("budget too small to visit any sensor: empty tour",)
    return dataclasses.replace(result, runtime_s=elapsed, notes=notes)


def _method_options(spec: MethodSpec, options: dict[str, Any]) -> dict[str, Any]:
    """``options`` as ``spec``'s method takes them; an option it does not take is refused,
    except a seed or a time limit that would change nothing."""
    options = dict(options)
    if "seed" in options and "seed" not in spec.options:
        options.pop("seed")  # deterministic: the seed changes nothing (or goes to --improve)
    if options.get("time_limit") is not None and "time_limit" not in spec.options and (
            spec.kind is MethodKind.HEURISTIC):
        # A constructive heuristic is one pass (milliseconds at the thesis's sizes): nothing
        # to cut short, so one command line can give every method the same limit.
        options.pop("time_limit")
    unknown = sorted(set(options) - spec.options)
    if unknown:
        accepted = ", ".join(sorted(spec.options)) or "none"
        raise DcrError(f"method {spec.name!r} does not take option(s) {', '.join(unknown)} "
                       f"(accepted: {accepted})")
    return options


#: What is left of a time limit is never less than this (a method's limit must be > 0); a
#: method given it returns its first route at once.
MIN_REMAINING_S = 1e-3


def remaining(limit: float, t0: float) -> float:
    """Seconds left of ``limit`` counted from ``t0`` (``time.perf_counter``), at least
    :data:`MIN_REMAINING_S`."""
    return max(float(limit) - (time.perf_counter() - t0), MIN_REMAINING_S)


def any_sensor_reachable(instance: Instance, budget: float) -> bool:
    """Whether some sensor ``v`` has ``d(start, v) + d(v, end)`` within the budget."""
    sens = instance.sensors
    if len(sens) == 0:
        return False
    via = instance.dist[instance.start, sens] + instance.dist[sens, instance.end]
    return bool(np.any([within_budget(float(v), budget) for v in via]))
