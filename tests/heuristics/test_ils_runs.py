"""``ils``'s ``runs``: independent searches one after another, sharing the limit or the
iterations, the best kept; and a limit used up by the start."""

import os
import time

import pytest

from dcr_opt import Problem, generate, solve
from dcr_opt.errors import DcrError
from dcr_opt.heuristics.greedy import greedy2_route
from dcr_opt.heuristics.ils_search import search
from dcr_opt.solution import route_length, route_value


def _best_of(inst, problem, budget, seeds, iterations):
    """The best of one search per seed, each from Greedy 2's route (most packets, then
    shortest)."""
    start = greedy2_route(inst, problem, budget) + [inst.end]
    routes = [search(inst, problem, budget, s, iterations, None, start).route for s in seeds]
    return max((route_value(inst, problem, r), -route_length(inst, r)) for r in routes)


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
def test_runs_split_the_iterations_and_return_the_best_of_their_seeds(problem):
    """Two runs of 150 iterations each (300 in all), seeded 3 and 4 from one start: the
    result is the better of those two searches, and a second call gives the same route."""
    inst = generate(80, 2000, 2000, seed=11, transmission_range=120)
    r = solve(inst, problem.value, 5000.0, "ils", seed=3, iterations=300, runs=2)
    again = solve(inst, problem.value, 5000.0, "ils", seed=3, iterations=300, runs=2)
    assert r.route == again.route
    assert (r.objective, -r.length) == pytest.approx(
        _best_of(inst, problem, 5000.0, (3, 4), 150))
    assert r.stats.to_dict()["iterations"] == 300
    assert r.stats.to_dict()["runs"] == 2


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="two threads need two cores")
def test_runs_in_two_threads_use_four_distinct_seeds_and_thread_0_is_one_thread():
    """Thread ``k``'s run ``r`` is seeded ``seed + 2 k + r``: with seed 5, the seeds 5, 6
    (thread 0, the one-thread search with the same runs) and 7, 8 (thread 1), 100
    iterations each; so two threads never collect less than one."""
    inst = generate(80, 2000, 2000, seed=12)
    r = solve(inst, "tsp", 5000.0, "ils", seed=5, iterations=200, runs=2, threads=2)
    assert (r.objective, -r.length) == pytest.approx(
        _best_of(inst, Problem.TSP, 5000.0, (5, 6, 7, 8), 100))
    assert r.stats.to_dict()["iterations"] == 400
    one = solve(inst, "tsp", 5000.0, "ils", seed=5, iterations=200, runs=2)
    assert (one.objective, -one.length) == pytest.approx(
        _best_of(inst, Problem.TSP, 5000.0, (5, 6), 100))
    assert (r.objective, -r.length) >= (one.objective, -one.length)


def test_runs_keep_the_time_limit():
    inst = generate(150, 3000, 3000, seed=2)
    t = time.perf_counter()
    r = solve(inst, "tsp", 6000.0, "ils", runs=3, time_limit=1.0)
    assert time.perf_counter() - t < 1.6 and r.validated
    assert r.stats.to_dict()["iterations"] > 0


@pytest.mark.parametrize("threads,runs", [(1, 2), (min(2, os.cpu_count() or 1), 1)])
def test_a_limit_spent_on_the_start_returns_the_start_not_an_error(threads, runs):
    """Greedy 2 on 1500 sensors takes longer than 0.1 ms: the threads (and the runs) then
    have no time left, and the run returns Greedy 2's route, validated. Two threads raised
    "time limit must be > 0, got 0.0" here, naming a limit the user never gave."""
    inst = generate(1500, 10_000, 10_000, seed=1)
    r = solve(inst, "tsp", 20_000.0, "ils", threads=threads, runs=runs, time_limit=1e-4)
    assert r.validated and r.route is not None
    assert r.stats.to_dict()["iterations"] == 0


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_a_bad_runs_is_a_one_line_error(bad):
    inst = generate(10, 1000, 1000, seed=0)
    with pytest.raises(DcrError, match="runs"):
        solve(inst, "tsp", 2000.0, "ils", iterations=10, runs=bad)


def test_ruin_max_reaches_the_ruins_and_defaults_to_the_kernels_cap():
    """``ruin_max`` (``ils_switches.py --switch ruin_max=N``) is the cap the kernels' ruins
    obey: left out it is ``RUIN_MAX``; at 1 (one stop removed or added per ruin) the same
    seed searches differently; below 1 it is refused."""
    from dcr_opt.heuristics.kernels import RUIN_MAX

    inst = generate(120, 2000, 2000, seed=4)
    start = greedy2_route(inst, Problem.TSP, 5000.0) + [inst.end]
    default = search(inst, Problem.TSP, 5000.0, 7, 400, None, start).route
    assert search(inst, Problem.TSP, 5000.0, 7, 400, None, start,
                  ruin_max=RUIN_MAX).route == default
    assert search(inst, Problem.TSP, 5000.0, 7, 400, None, start, ruin_max=1).route != default
    with pytest.raises(DcrError, match="ruin_max"):
        search(inst, Problem.TSP, 5000.0, 7, 400, None, start, ruin_max=0)
