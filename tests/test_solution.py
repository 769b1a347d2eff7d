import pytest

from dcr_opt import Instance, Problem, Result, Solution, Status, evaluate, relative_gap, solve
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
