"""Iterated local search (ruin and recreate) for BC-TSP and BC-CSP; also ``--improve``."""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from dcr_opt.instance import Instance
from dcr_opt.registry import register_method
from dcr_opt.solution import Problem, Result

from .greedy import greedy2_route
from .local_search import greedy_insertion, polish, route_cost, route_value


def _better(val: int, length: float, ref_val: int, ref_len: float) -> bool:
    return val > ref_val or (val == ref_val and length < ref_len - 1e-9)


def ils_route(instance: Instance, problem: Problem, budget: float, *, seed: int = 0,
              iterations: int = 300, time_limit: float | None = None,
              start: Sequence[int] | None = None) -> list[int]:
    """Best route (indices, start to end) found by the iterated local search.

    Each iteration ruins the current route (removes a random segment or random stops,
    up to 30% of them), recreates it by noisy greedy insertion, and polishes it
    (2-opt, Or-opt, insertion into the freed budget). A candidate replaces the current
    route when it collects more, or as much on a shorter route, or with probability
    0.05; after 40 iterations without improvement the search restarts from the best.
    The best route is never worse than ``start``.
    """
    rng = np.random.Generator(np.random.PCG64(seed))
    dist = instance.dist
    if start is None:
        start = greedy2_route(instance, problem, budget) + [instance.end]
    best = list(start)
    best_val, best_len = route_value(instance, problem, best), route_cost(dist, best)
    cur = polish(instance, problem, budget, best)
    cur_val, cur_len = route_value(instance, problem, cur), route_cost(dist, cur)
    if _better(cur_val, cur_len, best_val, best_len):
        best, best_val, best_len = list(cur), cur_val, cur_len
    t_end = None if time_limit is None else time.perf_counter() + time_limit
    stale = 0
    for _ in range(iterations):
        if t_end is not None and time.perf_counter() > t_end:
            break
        inner = cur[1:-1]
        cand = list(cur)
        if inner:
            k = int(rng.integers(1, max(2, int(np.ceil(0.3 * len(inner)))) + 1))
            k = min(k, len(inner))
            if rng.random() < 0.5:
                pos = int(rng.integers(0, len(inner) - k + 1))
                kept = inner[:pos] + inner[pos + k:]
            else:
                drop = set(rng.choice(len(inner), size=k, replace=False).tolist())
                kept = [v for i, v in enumerate(inner) if i not in drop]
            cand = [cur[0], *kept, cur[-1]]
        cand = greedy_insertion(instance, problem, budget, cand, rng=rng, noise=0.3)
        cand = polish(instance, problem, budget, cand)
        val, length = route_value(instance, problem, cand), route_cost(dist, cand)
        if _better(val, length, cur_val, cur_len) or rng.random() < 0.05:
            cur, cur_val, cur_len = cand, val, length
        if _better(val, length, best_val, best_len):
            best, best_val, best_len = list(cand), val, length
            stale = 0
        else:
            stale += 1
        if stale >= 40:
            cur, cur_val, cur_len, stale = list(best), best_val, best_len, 0
    return best


@register_method("ils", kind="heuristic", randomized=True,
                 options=("seed", "iterations", "time_limit"),
                 summary="Iterated local search: ruin & recreate, 2-opt, Or-opt, insertion")
def ils(instance: Instance, problem: Problem, budget: float, *, seed: int = 0,
        iterations: int = 300, time_limit: float | None = None) -> Result:
    """Iterated local search for the orienteering problem and its covering variant.

    Parameters
    ----------
    instance, problem, budget
        The instance, ``Problem.TSP`` or ``Problem.CSP``, and the budget as a distance.
    seed
        Seed of the PCG64 generator; the same seed gives the same route.
    iterations
        Ruin-and-recreate iterations (default 300).
    time_limit
        Optional cap in seconds; with it the result can depend on the machine's speed.

    Returns
    -------
    Result
        A validated route, starting from Greedy 2's.

    Notes
    -----
    One iteration costs a few insertion and 2-opt passes, :math:`O(k n)` and
    :math:`O(k^2)` for ``k`` stops. Insertion gains are what a stop adds now, so BC-CSP
    never counts a sensor twice.

    References
    ----------
    G. Kobeaga, M. Merino and J. A. Lozano, *An efficient evolutionary algorithm for the
    orienteering problem*, Computers & Operations Research 90 (2018) 42-59 (the
    insertion / 2-opt operators); H. R. Lourenco, O. Martin and T. Stutzle, *Iterated
    local search*, Handbook of Metaheuristics, 2003.

    Examples
    --------
    >>> from dcr_opt import generate
    >>> inst = generate(30, 1000, 1000, seed=1)
    >>> r = ils(inst, Problem.TSP, 2500.0, seed=1, iterations=20)
    >>> r.objective >= 0 and r.length <= 2500.0
    True
    """
    route = ils_route(instance, problem, budget, seed=seed, iterations=iterations,
                      time_limit=time_limit)
    return Result.from_route(instance, problem, budget, instance.to_ids(route), method="ils",
                             stats={"seed": seed, "iterations": iterations})


def improve(instance: Instance, problem: Problem, budget: float, result: Result, *,
            seed: int = 0, iterations: int = 300) -> Result:
    """Run the ILS from ``result``'s route; the returned route is never worse."""
    if result.route is None:
        return result
    start = instance.to_indices(result.route)
    route = ils_route(instance, problem, budget, seed=seed, iterations=iterations, start=start)
    stats = dict(result.stats, improved_from=result.objective)
    return Result.from_route(instance, problem, budget, instance.to_ids(route),
                             method=f"{result.method}+ils", status=result.status,
                             bound=result.bound, solver=result.solver, stats=stats,
                             notes=result.notes)
