import time

import pytest

from dcr_opt import (
    Instance,
    Problem,
    Result,
    Solution,
    Status,
    distances,
    evaluate,
    generate,
    registry,
    relative_gap,
    solve,
)
from dcr_opt.errors import DcrError, InvalidRouteError


@pytest.fixture
def line():
    # depot at 0, sensors at x = 1, 2, 10 with packets 5, 7, 100; Tr = 1.
    return Instance.from_points("line", (0, 0), [(1, 1, 0, 5), (2, 2, 0, 7), (3, 10, 0, 100)],
                                transmission_range=1.0)


def test_evaluate_tsp_and_csp(line):
    assert evaluate(line, "tsp", 4, [0, 1, 2, 0]).objective == 12
    # CSP: a stop at 2 covers 1 (d = 1 <= Tr) and the depot covers 1 too; counted once.
    ev = evaluate(line, "csp", 4, [0, 2, 0])
    assert ev.objective == 12 and ev.collected == (0, 1, 2)
    assert evaluate(line, Problem.CSP, 0, [0, 0]).objective == 5  # depot covers sensor 1


@pytest.mark.parametrize("route, msg", [
    ([1, 2, 0], "start"), ([0, 1, 2], "end"), ([0, 1, 1, 0], "repeats"),
    ([0, 1, 0, 2, 0], "middle"), ([0, 3, 0], "exceeds"), ([0, 9, 0], "unknown"), ([0], "at least"),
])
def test_evaluate_rejects(line, route, msg):
    with pytest.raises((InvalidRouteError, DcrError), match=msg):
        evaluate(line, "tsp", 4, route)


def test_budget_tolerance(line):
    assert evaluate(line, "tsp", 4 - 1e-9, [0, 1, 2, 0]).length == 4.0
    with pytest.raises(InvalidRouteError):
        evaluate(line, "tsp", 4 - 1e-4, [0, 1, 2, 0])


def test_result_invariants(line):
    r = Result.from_route(line, "tsp", 4, [0, 1, 2, 0], method="m", bound=20)
    assert r.objective == 12 and r.gap == pytest.approx(8 / 20) and r.validated
    with pytest.raises(ValueError, match="exceeds bound"):
        Result.from_route(line, "tsp", 4, [0, 1, 2, 0], method="m", bound=11)
    with pytest.raises(ValueError, match="validated"):
        Result(instance="x", problem="tsp", method="m", status=Status.FEASIBLE, budget=1,
               solution=Solution((0, 1, 0)), objective=3)
    with pytest.raises(ValueError, match="needs a solution"):
        Result(instance="x", problem="tsp", method="m", status=Status.OPTIMAL, budget=1)
    assert "packets 12" in r.summary()
    d = r.to_dict()
    for key in ("problem", "method", "solver", "status", "objective", "bound", "gap", "route",
                "length", "budget", "runtime_s"):
        assert key in d


def test_relative_gap_definition():
    assert relative_gap(0, 0) == 0.0
    assert relative_gap(100, 100) == 0.0
    assert relative_gap(110, 100) == pytest.approx(10 / 110)
    assert relative_gap(None, 5) is None


def test_solve_infeasible_start_end():
    inst = Instance.from_points("se", (0, 0), [(1, 1, 1, 3)], end=(10, 0))
    r = solve(inst, "tsp", 5, "greedy2")
    assert r.status is Status.INFEASIBLE and r.route is None and "start-end" in r.notes[0]


def test_solve_empty_tour_note(line):
    r = solve(line, "tsp", 1.0, "greedy2")
    assert r.route == (0, 0) and r.objective == 0 and any("too small" in n for n in r.notes)


def test_solve_refuses_unknown_options_and_methods(line):
    with pytest.raises(DcrError, match="does not take"):
        solve(line, "tsp", 4, "greedy2", iterations=3)
    # A deterministic method accepts and ignores a seed, so one command line sweeps all.
    assert solve(line, "tsp", 4, "greedy2", seed=1).route == solve(line, "tsp", 4,
                                                                    "greedy2").route
    with pytest.raises(DcrError, match="unknown method"):
        solve(line, "tsp", 4, "nope")
    with pytest.raises(DcrError, match="no budget"):
        solve(line, "tsp", None, "greedy2")


def _sleeper(instance, problem, budget, *, time_limit=None):
    """A method that sleeps for its whole time limit, then returns the empty tour."""
    _sleeper.given.append(time_limit)
    time.sleep(time_limit)
    return Result.from_route(instance, problem, budget,
                             instance.to_ids([instance.start, instance.end]),
                             method="test-sleeper")


@pytest.fixture
def sleeper(monkeypatch):
    """``test-sleeper`` registered for one test (other tests list every method)."""
    monkeypatch.setitem(registry._METHODS, "test-sleeper", None)  # removed after the test
    registry._METHODS.pop("test-sleeper")
    registry.register_method("test-sleeper", kind="heuristic", options=("time_limit",),
                             summary="sleeps for its time limit")(_sleeper)
    _sleeper.given = []
    return _sleeper.given


def test_the_time_limit_counts_the_distance_matrix(monkeypatch, sleeper):
    """The clock starts when ``solve`` does, not after the distance matrix: computing it
    takes seconds at 7397 nodes, and ``dcr-opt solve --time-limit 1`` took 3.5 s there."""
    slow = distances.matrix

    def matrix(rule, xy):
        time.sleep(0.8)
        return slow(rule, xy)

    monkeypatch.setattr(distances, "matrix", matrix)
    inst = Instance.from_points("fresh", (0, 0), [(1, 3, 4, 10), (2, 6, 8, 5)])
    t0 = time.perf_counter()
    r = solve(inst, "tsp", 20, "test-sleeper", time_limit=1.0)
    wall = time.perf_counter() - t0
    assert sleeper and sleeper[0] <= 1.0 - 0.7  # the method gets what the matrix left
    assert wall < 1.0 + 0.5
    assert 0.8 <= r.runtime_s <= wall  # runtime_s includes the matrix


def test_improve_is_held_to_the_time_limit():
    """``improve=True`` runs the ILS within what the method left of the limit (it ran 2000
    iterations after any limit before)."""
    inst = generate(200, 5000, 5000, seed=4)
    free = solve(inst, "tsp", 20_000.0, "greedy2", improve=True)  # kernels loaded here
    assert free.runtime_s > 0.5, "the test needs an unlimited improve that takes longer"
    t0 = time.perf_counter()
    r = solve(inst, "tsp", 20_000.0, "greedy2", improve=True, time_limit=0.2)
    wall = time.perf_counter() - t0
    assert r.runtime_s < 0.2 + 0.3 and wall < 0.2 + 0.3
    assert r.objective >= solve(inst, "tsp", 20_000.0, "greedy2").objective
