"""``ils``'s stall stop: a search that ends when it stops improving, not at its limit."""

import time

import pytest

from dcr_opt import Problem, generate, solve
from dcr_opt.errors import DcrError
from dcr_opt.heuristics.ils import ils


def test_a_stalled_search_stops_before_its_limit_and_returns_as_good_a_route():
    """On 30 sensors the search settles within a fraction of a second: with ``stall`` it
    ends about its 1 s floor after the last new best, not at the 20 s limit, and its route
    is at least as good as that of 2000 iterations of the same seed."""
    inst = generate(30, 2000, 2000, seed=4)
    r = solve(inst, "tsp", 3000.0, "ils", seed=1, time_limit=20, stall=0.5)
    assert r.runtime_s < 10
    assert dict(r.stats.parameters)["stall"] == 0.5
    assert any(n.startswith("stopped after") for n in r.notes), r.notes
    fixed = solve(inst, "tsp", 3000.0, "ils", seed=1, iterations=2000)
    assert r.objective >= fixed.objective


def test_without_stall_the_time_limit_is_the_end():
    inst = generate(30, 2000, 2000, seed=4)
    r = solve(inst, "tsp", 3000.0, "ils", seed=1, time_limit=1.5)
    assert r.runtime_s >= 1.4
    assert "stall" not in dict(r.stats.parameters)
    assert any("until the time limit" in n for n in r.notes), r.notes


def test_a_search_that_runs_its_count_is_not_called_stalled():
    """No count and no limit: the default 2000 iterations finish long before a stall of 5
    (at least 5 s) could end them, and the note says nothing of a stall."""
    inst = generate(10, 1000, 1000, seed=0)
    r = solve(inst, "tsp", 2000.0, "ils", seed=1, stall=5.0)
    assert dict(r.stats.parameters)["iterations"] == 2000
    assert not any("stall" in n for n in r.notes), r.notes


@pytest.mark.parametrize("bad", [-1.0, float("nan"), "1", True])
def test_a_bad_stall_is_a_one_line_error(bad):
    inst = generate(10, 1000, 1000, seed=0)
    with pytest.raises(DcrError, match="stall"):
        ils(inst, Problem.TSP, 2000.0, iterations=10, stall=bad)


def test_the_exact_runs_warm_start_stall_ends_the_start_early_and_stays_exact(
        grid_cases, optimum):
    """``ExactSettings.warm_start_stall``: the default start (a tenth of the limit from 200
    sensors) stops when it settles; below 200 sensors it keeps its 2000 iterations (so it
    is never below ``ils`` alone), and the run is still proved against brute force."""
    from dcr_opt.models.settings import ExactSettings
    from dcr_opt.models.warm_start import resolve_warm_start

    big = generate(200, 10_000, 10_000, seed=3)
    t0 = time.perf_counter()
    route, label = resolve_warm_start(big, Problem.TSP, 40_000.0, "default",
                                      time_limit=100.0, stall=0.1)
    assert time.perf_counter() - t0 < 8.0  # its share is 10 s
    assert route is not None and "until it stalls (0.1)" in label
    for problem in ("tsp", "csp"):
        inst, budget = grid_cases["n12-path"]
        r = solve(inst, problem, budget, "lazy", solver="scip", time_limit=60,
                  settings={"warm_start_stall": 1.0})
        assert r.objective == optimum(inst, problem, budget) and r.gap == 0.0
        assert r.stats.warm_start.startswith("ils, 2000 iterations")
        assert "stalls" not in r.stats.warm_start
    with pytest.raises(DcrError, match="warm_start_stall"):
        ExactSettings(warm_start_stall=-1.0)
