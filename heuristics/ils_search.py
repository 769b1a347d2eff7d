"""The search behind ``ils``: one ruin-and-recreate search over the compiled kernels, and
several of them one after another (``runs``) or side by side (``threads``), the best
route kept. :mod:`.ils` wraps them as the ``ils`` method, ``--improve`` and the exact
methods' route repair."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from dcr_opt.instance import Instance
from dcr_opt.options import check_int, check_seed, check_time_limit
from dcr_opt.solution import Problem, budget_cap, route_length, route_value

from . import kernels as gk
from .common import CHUNK_S, UNLIMITED, resolve_count
from .greedy import greedy2_route
from .kernel_data import kernel_data
from .kernels.layout import SCHED_BASE, SCHED_STEP

#: Iterations of ``ils`` (and ``--improve``) when neither a count nor a time limit is given.
DEFAULT_ITERATIONS = 2000
#: Restart after this many iterations per node without a new best: short runs below 400
#: nodes converge and gain from restarts, while at 400-1002 nodes a fixed restart interval
#: cut the search short (docs/deviations.md has the runs).
STALE_PER_NODE = 5
#: The acceptance and tabu parameters of :func:`.ils.ils_route` (see there), which
#: ``ils`` and its threads run at.
THRESHOLD, ACCEPT_STOPS, TABU = 0.05, 1.5, 0.5
#: A search with a stall factor runs at least this long (seconds) without a new best.
STALL_FLOOR_S = 1.0
#: The annealing temperatures of ``ils`` at the start and at the end of a search, in
#: packets per mean stop of the best route: early on a route one stop's worth below the
#: current one is taken with probability 1/e, at the end with about e**-50.
ANNEAL_HOT, ANNEAL_COLD = 1.0, 0.02


class Searched(NamedTuple):
    """What one search (or the best of several threads) returns."""

    route: list[int]
    done: int  # iterations run (of all threads)
    stalled: bool  # ended by the stall stop (every thread), not by its count or limit


def search(instance: Instance, problem: Problem, budget: float, seed: int,
           iterations: int | None, time_limit: float | None, start: Sequence[int] | None,
           max_stale: int | None = None, threshold: float = THRESHOLD,
           accept_stops: float = ACCEPT_STOPS, tabu: float = TABU, recombine: bool = True,
           adaptive: bool = False, kick: bool = False, region: bool = False,
           mature: bool = False, stall: float = 0.0, ruin_max: int | None = None,
           swap: bool = False, anneal: bool = True, neighbours: int | None = None
           ) -> Searched:
    """:func:`.ils.ils_route`'s search: the best route, the iterations run, and whether the
    stall stop ended it.

    ``ruin_max`` caps the stops a ruin removes or adds (default the kernels'
    :data:`.kernels.layout.RUIN_MAX`); ``neighbours`` is how many nearest nodes the
    granular moves and the spatial ruins consider per node (default
    :data:`.kernel_data.NEIGHBOURS`; ``instance.size - 1`` or more: every node).

    With ``anneal`` a route no better than the current one replaces it by simulated
    annealing (:func:`.kernels.ils_loop.accepted`), the temperature falling from
    :data:`ANNEAL_HOT` to :data:`ANNEAL_COLD` with the search's progress: the share of
    ``iterations`` run when a count is given (or the default), else the share of the time
    limit spent since the search's first chunk (so a time-limited run cools by the clock).
    Without it, or with a stall stop (which ends a search once it settles, while annealing
    plans to settle only at the end of its horizon), the record-to-record rule of
    ``threshold`` and ``accept_stops``.

    With ``stall > 0`` the search also stops, between chunks, once it has gone ``stall``
    times as long without a new best route as it took to find the last one (and at least
    :data:`STALL_FLOOR_S`), timed from its first chunk.
    """
    time_limit = check_time_limit(time_limit)
    iterations = resolve_count("iterations", iterations, time_limit, DEFAULT_ITERATIONS)
    seed = check_seed(seed)
    if max_stale is None:
        max_stale = STALE_PER_NODE * instance.size
    max_stale = check_int("max_stale", max_stale, low=1)
    ruin_max = gk.RUIN_MAX if ruin_max is None else check_int("ruin_max", ruin_max, low=1)
    if neighbours is not None:
        neighbours = check_int("neighbours", neighbours, low=1)
    t_end = None if time_limit is None else time.perf_counter() + time_limit
    cap = budget_cap(budget)
    if start is None:
        start = greedy2_route(instance, problem, budget, deadline=t_end) + [instance.end]
    start = [int(v) for v in start]
    if t_end is not None and time.perf_counter() > t_end:
        return Searched(start, 0, False)  # the limit ran out building the start
    best = np.zeros(instance.size + 2, dtype=np.int64)
    best[:len(start)] = start
    best_k = len(start)
    gk.seed_rng(seed)
    cur = best.copy()
    data = kernel_data(instance, problem, neighbours)
    if t_end is not None and time.perf_counter() > t_end:
        return Searched(start, 0, False)
    st = gk.new_state(data, start[0], start[-1])
    cur_k = gk.polish(data, st, cur, best_k, cap)
    polished = list(cur[:cur_k])
    if (route_value(instance, problem, polished), -route_length(instance, polished)
            ) > (route_value(instance, problem, start), -route_length(instance, start)):
        best[:] = cur
        best_k = cur_k
    stale, done = 0, 0
    # the best route since the last restart: aux[0] its k, aux[1] the restarts, aux[2] the
    # iterations since it last improved
    run = best.copy()
    aux = np.array([best_k, 0, 0], dtype=np.int64)
    adapt = gk.new_adapt()  # the operator weights, carried from chunk to chunk
    anneal = anneal and stall == 0.0
    sched = gk.new_sched(ANNEAL_HOT, ANNEAL_COLD) if anneal else gk.new_sched()
    by_count = iterations < UNLIMITED or t_end is None
    # Chunks of about CHUNK_S seconds, with or without a limit: the limit is checked, and a
    # signal handled, between chunks. The chunks change nothing but when control returns
    # (a chunk starts from the current and best routes the last one left).
    chunk, per = 1, 0.0
    t_first = time.perf_counter()
    t_best = 0.0  # seconds from t_first to the last new best
    stalled = False
    while done < iterations:
        t = time.perf_counter()
        if t_end is not None and t > t_end:
            break
        if stall > 0.0 and t - t_first - t_best > stall * max(t_best, STALL_FLOOR_S):
            stalled = True
            break
        step = min(chunk, iterations - done)
        if by_count:  # iteration i of the chunk is done + i of iterations
            sched[SCHED_BASE], sched[SCHED_STEP] = done, 1.0 / iterations
        else:  # the share of the limit spent, at the last chunk's seconds per iteration
            span = max(t_end - t_first, 1e-9)
            sched[SCHED_STEP] = max(per, 1e-12) / span
            sched[SCHED_BASE] = (t - t_first) / span / sched[SCHED_STEP]
        cur_k, best_k, stale = gk.ils_chunk(data, st, cur, cur_k, best, best_k, step, stale,
                                            cap, max_stale, threshold, accept_stops, tabu,
                                            ruin_max, run, aux, np.bool_(recombine),
                                            adapt, np.bool_(adaptive), np.bool_(kick),
                                            np.bool_(region), np.bool_(mature),
                                            np.bool_(swap), sched)
        done += step
        if stale < step:  # a new best in this chunk (its stale count started again)
            t_best = time.perf_counter() - t_first
        per = (time.perf_counter() - t) / step
        chunk = max(1, min(1000, int(CHUNK_S / max(per, 1e-9))))
    return Searched([int(v) for v in best[:best_k]], done, stalled)


def best_found(instance: Instance, problem: Problem, found: Sequence[Searched]) -> Searched:
    """The best route of ``found`` (most packets, then shortest, ties to the first), the
    iterations of all, and whether the stall stop ended every one of them."""
    scored = [(route_value(instance, problem, r.route), -route_length(instance, r.route), -k)
              for k, r in enumerate(found)]
    best = max(range(len(found)), key=lambda k: scored[k])
    return Searched(found[best].route, sum(r.done for r in found),
                    all(r.stalled for r in found))


def search_runs(instance: Instance, problem: Problem, budget: float, seed: int,
                iterations: int | None, time_limit: float | None,
                start: Sequence[int] | None, runs: int, stall: float = 0.0,
                **options: float | bool) -> Searched:
    """``runs`` independent searches one after another from one start (default Greedy 2's),
    run ``r`` seeded ``seed + r``, each with an equal share of what is left of the limit
    and of the iterations (run ``r`` gets ``iterations // runs``, one more while
    the remainder lasts); the best route (ties to the first run).

    Nothing passes from one run to the next but the start: unlike a restart inside one
    search, which keeps the best route and recombines it with the new construction's, a
    run here cannot be pulled back into the basin of an earlier one. ``runs=1`` is
    :func:`search` itself; with an iteration count the first run is a prefix of the
    one-run search of ``seed``, so the seed decides the result.
    """
    runs = check_int("runs", runs, low=1)
    if runs == 1:
        return search(instance, problem, budget, seed, iterations, time_limit, start,
                      stall=stall, **options)
    time_limit = check_time_limit(time_limit)
    count = resolve_count("iterations", iterations, time_limit, DEFAULT_ITERATIONS)
    t_end = None if time_limit is None else time.perf_counter() + time_limit
    if start is None:
        start = greedy2_route(instance, problem, budget, deadline=t_end) + [instance.end]
    found: list[Searched] = []
    for r in range(runs):
        left = None if t_end is None else t_end - time.perf_counter()
        if left is not None and left <= 0.0:  # a share of nothing is no run
            found.append(Searched([int(v) for v in start], 0, False))
            break
        share = None if left is None else left / (runs - r)
        its = count // runs + (r < count % runs) if count < UNLIMITED else count
        found.append(search(instance, problem, budget, seed + r, its, share, start,
                            stall=stall, **options))
    return best_found(instance, problem, found)


def search_threads(instance: Instance, problem: Problem, budget: float, seed: int,
                   iterations: int | None, time_limit: float | None, threads: int,
                   stall: float = 0.0, runs: int = 1, **options: float | bool) -> Searched:
    """``threads`` independent searches, thread ``k`` seeded ``seed + k``, from one Greedy 2
    start; the best route (ties to the lowest ``k``), the iterations of all, and whether
    the stall stop ended every one of them. With ``runs > 1`` each thread runs that many
    searches one after another (:func:`search_runs`; thread ``k`` seeded ``seed + k *
    runs``, its run ``r`` ``seed + k * runs + r``, so no two share a seed).

    Thread 0 is the one-thread search of ``seed`` (with the same ``runs``), so with an
    iteration count (no limit) the result is never worse than ``threads=1`` and the seed
    decides it. The kernels release the GIL (:data:`dcr_opt.compiled.JIT_OPTIONS`), so
    the threads share the cores; each has its own route state and numba's per-thread generator.
    ``options`` go to each :func:`search` (e.g. ``neighbours``).
    """
    def run(k: int, limit: float | None, start: list[int] | None) -> Searched:
        return search_runs(instance, problem, budget, seed + k * runs, iterations, limit,
                           start, runs, stall=stall, **options)

    if threads == 1:
        return run(0, time_limit, None)
    from concurrent.futures import ThreadPoolExecutor

    time_limit = check_time_limit(time_limit)
    t0 = time.perf_counter()
    t_end = None if time_limit is None else t0 + time_limit
    start = greedy2_route(instance, problem, budget, deadline=t_end) + [instance.end]
    left = None if t_end is None else t_end - time.perf_counter()
    if left is not None and left <= 0.0:  # the limit ran out building the start
        return Searched(start, 0, False)
    with ThreadPoolExecutor(threads) as pool:
        found = list(pool.map(lambda k: run(k, left, start), range(threads)))
    return best_found(instance, problem, found)
