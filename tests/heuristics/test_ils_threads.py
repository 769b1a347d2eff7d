"""``ils --threads N``: independent searches side by side, the best kept."""

import os

import pytest

from dcr_opt import generate, solve
from dcr_opt.errors import DcrError


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="two threads need two cores")
@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_two_threads_are_seeded_runs_and_never_worse_than_one(problem):
    """With an iteration count the seed decides the route: two runs of two threads agree,
    and thread 0 is the one-thread run, so two threads never collect less; the other
    thread is the one-thread run of ``seed + 1``."""
    inst = generate(80, 2000, 2000, seed=11, transmission_range=120)
    kw = dict(seed=3, iterations=300)
    one = solve(inst, problem, 5000.0, "ils", **kw)
    other = solve(inst, problem, 5000.0, "ils", seed=4, iterations=300)
    two = solve(inst, problem, 5000.0, "ils", threads=2, **kw)
    again = solve(inst, problem, 5000.0, "ils", threads=2, **kw)
    assert two.route == again.route
    assert two.objective == max(one.objective, other.objective)
    assert two.stats.to_dict()["iterations"] == 600
    assert two.stats.to_dict()["threads"] == 2


def test_threads_above_the_cores_is_an_error():
    inst = generate(10, 1000, 1000, seed=1)
    with pytest.raises(DcrError, match="threads must be <="):
        solve(inst, "tsp", 2000.0, "ils", threads=(os.cpu_count() or 1) + 1, iterations=5)


def test_two_threads_keep_the_time_limit():
    import time

    inst = generate(150, 3000, 3000, seed=2)
    t = time.perf_counter()
    r = solve(inst, "tsp", 6000.0, "ils", threads=min(2, os.cpu_count() or 1), time_limit=1.0)
    assert time.perf_counter() - t < 1.6 and r.validated
