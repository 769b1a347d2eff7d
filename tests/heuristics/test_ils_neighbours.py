"""``ils``'s ``neighbours``: how many nearest nodes the granular moves and the spatial ruins
consider, reaching the kernels from the API, the threads and the command line."""

from __future__ import annotations

import json
import os

import pytest

from dcr_opt import Problem, generate, solve
from dcr_opt.errors import DcrError
from dcr_opt.heuristics.greedy import greedy2_route
from dcr_opt.heuristics.ils_search import search
from dcr_opt.heuristics.kernel_data import NEIGHBOURS

from ..conftest import run_main


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
def test_the_default_is_neighbours_and_another_count_searches_differently(problem):
    """Left out, the search runs at :data:`NEIGHBOURS`: the same route as when it is given;
    at 3 the same seed and start give another route, and every route is validated."""
    inst = generate(150, 2000, 2000, seed=5, transmission_range=120)
    start = greedy2_route(inst, problem, 6000.0) + [inst.end]
    default = search(inst, problem, 6000.0, 2, 400, None, start).route
    assert search(inst, problem, 6000.0, 2, 400, None, start,
                  neighbours=NEIGHBOURS).route == default
    assert search(inst, problem, 6000.0, 2, 400, None, start, neighbours=3).route != default
    r = solve(inst, problem.value, 6000.0, "ils", seed=2, iterations=400, neighbours=3)
    assert r.validated and r.stats.to_dict()["neighbours"] == 3
    assert "neighbours" not in solve(inst, problem.value, 6000.0, "ils", seed=2,
                                     iterations=50).stats.to_dict()


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="two threads need two cores")
def test_two_threads_search_at_the_given_count():
    """Thread 0 of a two-thread run is the one-thread search of its seed, so with an
    iteration count the two-thread result at 3 neighbours is never below the one-thread
    result at 3, and differs from the two-thread result at the default (the option was
    dropped on the way to the threads before it reached them)."""
    inst = generate(150, 2000, 2000, seed=6)
    one = solve(inst, "tsp", 6000.0, "ils", seed=4, iterations=300, neighbours=3)
    two = solve(inst, "tsp", 6000.0, "ils", seed=4, iterations=300, threads=2, neighbours=3)
    default = solve(inst, "tsp", 6000.0, "ils", seed=4, iterations=300, threads=2)
    assert (two.objective, -two.length) >= (one.objective, -one.length)
    assert two.route != default.route


def test_more_neighbours_than_nodes_means_every_node():
    """At ``size - 1`` and above the neighbour lists are complete: the same route."""
    inst = generate(30, 1000, 1000, seed=3)
    full = solve(inst, "tsp", 2500.0, "ils", seed=1, iterations=200, neighbours=inst.size - 1)
    more = solve(inst, "tsp", 2500.0, "ils", seed=1, iterations=200, neighbours=10_000)
    assert full.route == more.route


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "20"])
def test_a_bad_neighbours_is_a_one_line_error(bad):
    inst = generate(10, 1000, 1000, seed=0)
    with pytest.raises(DcrError, match="neighbours must be"):
        solve(inst, "tsp", 2000.0, "ils", iterations=10, neighbours=bad)


def test_the_command_line_sets_it(capsys):
    code, out, err = run_main(capsys, "solve", "@example", "--method", "ils", "--option",
                              "neighbours=4", "--option", "iterations=20", "--json")
    assert code == 0, err
    assert json.loads(out)["stats"]["neighbours"] == 4
    code, _, err = run_main(capsys, "solve", "@example", "--method", "ils", "--option",
                            "neighbours=0")
    assert code == 2 and "neighbours must be >= 1" in err
    assert len(err.strip().splitlines()) == 1
