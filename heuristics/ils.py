"""Iterated local search (ruin and recreate) for BC-TSP and BC-CSP; also ``--improve``."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from dcr_opt.compiled import compile_notice
from dcr_opt.instance import Instance
from dcr_opt.options import check_int, check_real, check_threads
from dcr_opt.registry import MethodKind, register_method, register_route_repair
from dcr_opt.solution import (
    Problem,
    Result,
    Status,
    budget_cap,
    evaluate,
)
from dcr_opt.stats import HeuristicStats

from . import kernels as gk
from .ils_search import (
    ACCEPT_STOPS,
    DEFAULT_ITERATIONS,
    STALL_FLOOR_S,
    TABU,
    THRESHOLD,
    search,
    search_threads,
)
from .kernel_data import kernel_data


def local_optimum(instance: Instance, problem: Problem, budget: float,
                  route: Sequence[int]) -> list[int]:
    """``route`` (indices, start to end) dropped to the budget, then locally optimal.

    Stops with the smallest loss / saving ratio go first; then 2-opt, Or-opt, exchanges
    and insertion run while the value grows (:func:`.kernels.moves.polish`).
    The exact cut loop uses it to repair a MIP solution's depot cycle.
    """
    arr = np.zeros(instance.size + 2, dtype=np.int64)
    arr[:len(route)] = route
    data = kernel_data(instance, problem)
    st = gk.new_state(data, int(route[0]), int(route[-1]))
    k = gk.polish(data, st, arr, len(route), budget_cap(budget))
    return [int(v) for v in arr[:k]]


@register_route_repair(prepare=lambda: warm_up())
def repair_route(instance: Instance, problem: Problem, budget: float,
                 route: Sequence[int] | None, *, search: int = 0, seed: int = 0,
                 time_limit: float | None = None) -> list[int] | None:
    """The exact methods' route repair: :func:`local_optimum`, None for None; with
    ``search``, that many :func:`ils_route` iterations from ``route`` (which must fit the
    budget), seeded ``seed``, within ``time_limit`` seconds."""
    if route is None:
        return None
    if search:
        return ils_route(instance, problem, budget, seed=seed, iterations=search,
                         time_limit=time_limit, start=route)
    return local_optimum(instance, problem, budget, route)


def ils_route(instance: Instance, problem: Problem, budget: float, *, seed: int = 0,
              iterations: int | None = None, time_limit: float | None = None,
              start: Sequence[int] | None = None, max_stale: int | None = None,
              threshold: float = THRESHOLD, accept_stops: float = ACCEPT_STOPS,
              tabu: float = TABU, recombine: bool = True, adaptive: bool = False,
              kick: bool = False, region: bool = False, mature: bool = False,
              swap: bool = False, anneal: bool = True) -> list[int]:
    """Best route (indices, start to end) found by the iterated local search.

    Starts from ``start`` (default: Greedy 2's route), polished. Each iteration ruins a
    copy of the current route (removes a random segment, random stops or the stops nearest
    a random stop, 10-50% of them; or inserts random nodes, or a node and its neighbours,
    and drops the worst loss / saving ratios back to the budget), recreates it by noisy
    ``gain / extra`` or ``gain**2 / extra`` insertion, and polishes it (2-opt, Or-opt,
    insertion into the freed budget, 1-1 exchanges). The copy becomes the current route
    when it is better, or by simulated annealing (``anneal``, the default: a loss of
    ``L`` packets is taken with probability ``exp(-L / T)``, ``T`` the best route's mean
    packets per stop times a temperature falling from 1 to 0.02 over the iterations, or
    over the time limit when no count is given); with ``anneal=False`` when within
    ``min(threshold, accept_stops / stops)`` of the best (about ``accept_stops`` stops'
    worth of packets). After ``max_stale`` iterations
    without a new best (default ``STALE_PER_NODE = 5`` per node) the search restarts from a
    new noisy construction, keeping the best; with ``recombine`` every second restart
    instead goes on from the best route recombined with the construction's best (the stops
    both visit, plus the best of the others within the budget). The ruins are drawn with
    equal probability, and the two recreates too; with ``adaptive`` their weights follow
    how often each led to a new best, a better or an accepted route (ALNS: every 100
    iterations, :data:`.kernels.layout.ADAPT_SEGMENT`). With ``kick`` each new best route's
    tour is shortened by local double bridges, each repaired by 2-opt and Or-opt and kept
    when shorter (:func:`.kernels.kick_tour`), and the freed budget filled. With
    ``region`` every other restart that is not a recombination starts from the best route
    without 15-40% of its consecutive stops, refilled elsewhere
    (:func:`.kernels.region_restart`), instead of from a new construction. With ``mature``
    a restart comes after ``max_stale`` iterations without a new best route *since the last
    restart*, not without a new overall best, so each restart's search settles before the
    next. With ``swap`` one ruin in six is a region swap: the stops around a random stop
    out (they may not return in that iteration), the non-stops around another node in, then
    dropped back to the budget (:func:`.kernels.region_swap`). The result is never worse
    than ``start``. Kernels: :mod:`.kernels` (numba).
    """
    return search(instance, problem, budget, seed, iterations, time_limit, start, max_stale,
                  threshold, accept_stops, tabu, recombine, adaptive, kick, region,
                  mature, swap=swap, anneal=anneal).route


def warm_up_instance() -> Instance:
    """Three sensors, range 1: the smallest case on which every kernel runs."""
    return Instance.from_points("warm-up", (0, 0), [(1, 1, 0, 3), (2, 0, 1, 4), (3, 1, 1, 2)],
                                transmission_range=1.0)


_warm = False


def warm_up(options: dict | None = None) -> None:
    """Compile (or load from the cache) every kernel of ``ils`` and ``local_optimum`` once
    per process, on a three-sensor case, so that no run's ``runtime_s`` includes it."""
    global _warm
    if _warm:
        return
    inst = warm_up_instance()
    with compile_notice("local search"):
        for problem in Problem:
            ils_route(inst, problem, 3.0, iterations=3)
            ils_route(inst, problem, 3.0, iterations=3, time_limit=1.0)
            local_optimum(inst, problem, 3.0, [0, 1, 2, 0])
    _warm = True


@register_method("ils", kind=MethodKind.HEURISTIC, randomized=True, prepare=warm_up,
                 options=("seed", "iterations", "time_limit", "threads", "stall", "runs",
                          "neighbours"),
                 until_limit="iterations",
                 default_count=DEFAULT_ITERATIONS,
                 summary="Iterated local search: ruin & recreate, 2-opt, Or-opt, insertion")
def ils(instance: Instance, problem: Problem, budget: float, *, seed: int = 0,
        iterations: int | None = None, time_limit: float | None = None,
        threads: int = 1, stall: float = 0.0, runs: int = 1,
        neighbours: int | None = None) -> Result:
    """Iterated local search for the orienteering problem and its covering variant.

    Parameters
    ----------
    instance, problem, budget
        The instance, ``Problem.TSP`` or ``Problem.CSP``, and the budget as a distance.
    seed
        Seed of the (numba) generator; the same seed gives the same route.
    iterations
        Ruin-and-recreate iterations. Default: with ``time_limit``, as many as fit in it
        (the run lasts the limit); without, 2000 (about a second at 100 sensors). The
        annealing temperature falls over the count when one is given, else over the limit:
        a count far beyond what the limit lets run leaves the search hot to its end.
    time_limit
        Optional cap in seconds on the whole run (wall clock, Greedy 2's start included),
        checked between chunks of iterations sized to about 0.05 s; with it the result
        can depend on the machine's speed (give both for a run that the seed alone decides
        whenever the iterations fit in the limit).
    threads
        Independent searches run side by side, thread ``k`` seeded ``seed + k`` (each
        runs ``iterations``, or until the limit), and the best route is returned; thread 0
        is the one-thread run of ``seed``.
    stall
        With ``stall > 0``, each search also stops once it has gone ``stall`` times as long
        without a new best route as it took to find the last one (at least 1 s): a run
        that ends when it stops improving rather than at its limit; such a search accepts
        routes by the record-to-record rule, not by annealing (see :func:`ils_route`),
        since annealing settles only at the end of its limit. 0 (default): off.
    runs
        Independent searches one after another in each thread, each given an equal share
        of what is left of the time limit and of the iterations, all from Greedy 2's
        route, run ``r`` of thread ``k`` seeded ``seed + k * runs + r``; the best route
        is returned. Unlike the restarts inside a search, which keep its best route and
        recombine it with each new construction, no run is drawn back into an earlier
        run's basin. 1 (default): one search per thread.
    neighbours
        How many nearest nodes each node's granular moves and spatial ruins consider
        (``K`` below). Default 40 (:data:`.kernel_data.NEIGHBOURS`); fewer make an
        iteration cheaper and the neighbourhood smaller (``docs/benchmarks.md`` has 20
        against 40 side by side), ``instance.size - 1`` or more makes them the full ones.

    Returns
    -------
    Result
        A validated route, starting from Greedy 2's.

    Notes
    -----
    The granular kernels (:mod:`.kernels`) try each move only against a node's ``K``
    nearest neighbours (``neighbours``), evaluate it in O(1) from stop positions, cache
    every candidate's cheapest insertion and re-examine only the nodes a ruin touched; a ruin
    removes at most 60 stops, so an iteration costs about :math:`O(r (n + K^2))` for
    ``r`` touched stops, and memory is the distance matrix plus :math:`O(n K)`. Compiled
    with numba (cached after the first call). Gains are what a stop adds now and losses
    what only it collects, so BC-CSP never counts a sensor twice. Half of the ruins forbid
    the removed nodes from coming back in the same iteration (a one-iteration tabu), which
    keeps the search from falling straight back into the route it ruined.

    References
    ----------
    G. Kobeaga, M. Merino and J. A. Lozano, *An efficient evolutionary algorithm for the
    orienteering problem*, Computers & Operations Research 90 (2018) 42-59 (the
    insertion / 2-opt operators and the drop rule); G. Schrimpf, J. Schneider,
    H. Stamm-Wilbrandt and G. Dueck, *Record breaking optimization results using the ruin
    and recreate principle*, Journal of Computational Physics 159 (2000) 139-171;
    H. R. Lourenco, O. Martin and T. Stutzle, *Iterated local search*, Handbook of
    Metaheuristics, 2003.

    Examples
    --------
    >>> from dcr_opt import generate
    >>> inst = generate(30, 1000, 1000, seed=1)
    >>> r = ils(inst, Problem.TSP, 2500.0, seed=1, iterations=20)
    >>> r.objective >= 0 and r.length <= 2500.0
    True
    """
    threads = check_threads(threads)
    stall = check_real("stall", stall, low=0.0)
    runs = check_int("runs", runs, low=1)
    if neighbours is not None:
        neighbours = check_int("neighbours", neighbours, low=1)
    route, done, stalled = search_threads(instance, problem, budget, seed, iterations,
                                          time_limit, threads, stall, runs,
                                          neighbours=neighbours)
    params = (("iterations", done), ("time_limit", time_limit),
              *((("threads", threads),) if threads > 1 else ()),
              *((("runs", runs),) if runs > 1 else ()),
              *((("stall", stall),) if stall > 0 else ()),
              *((("neighbours", neighbours),) if neighbours is not None else ()))
    if stalled:
        notes: tuple[str, ...] = (
            f"stopped after {done} iterations: stalled (no new best route for {stall:g} "
            f"x the time to the last one, at least {STALL_FLOOR_S:g} s)",)
    else:
        notes = () if iterations is not None or time_limit is None else (
            f"no iteration count: ran {done} iterations until the time limit",)
    return Result.from_route(instance, problem, budget, instance.to_ids(route), method="ils",
                             stats=HeuristicStats(seed, params), notes=notes)


def improve(instance: Instance, problem: Problem, budget: float, result: Result, *,
            seed: int = 0, iterations: int | None = None,
            time_limit: float | None = None) -> Result:
    """Run the ILS from ``result``'s route (``iterations``, or until ``time_limit`` when
    only that is given, else 2000 iterations); the returned route is never worse."""
    if result.route is None:
        return result
    start = instance.to_indices(result.route)
    route = ils_route(instance, problem, budget, seed=seed, iterations=iterations, start=start,
                      time_limit=time_limit)
    stats = dataclasses.replace(result.stats, improved_from=result.objective)
    ids = instance.to_ids(route)
    value = evaluate(instance, problem, budget, ids).objective
    if result.bound is not None and value > result.bound:
        # The bound was wrong: a validated route beats it. Say so; never report it as proved.
        return Result.without_route(
            instance, problem, budget, method=f"{result.method}+ils", status=Status.ERROR,
            solver=result.solver, stats=stats,
            notes=(*result.notes, f"inconsistent: local search found {value} packets, above "
                   f"the bound {result.bound:g} that {result.method} reported",
                   f"best route {' '.join(map(str, ids))} ({value} packets)"))
    return Result.from_route(instance, problem, budget, instance.to_ids(route),
                             method=f"{result.method}+ils", status=result.status,
                             bound=result.bound, solver=result.solver, stats=stats,
                             notes=result.notes)
