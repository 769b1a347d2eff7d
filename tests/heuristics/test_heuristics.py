"""Every heuristic on random and edge-case instances: validity, determinism, quality."""

import pytest

from dcr_opt import Instance, Problem, Status, evaluate, generate, solve
from dcr_opt.registry import methods

from ..brute import brute_force

HEURISTICS = sorted(name for name, spec in methods().items() if spec.kind == "heuristic")


def _edge_cases():
    base = generate(10, 1000, 1000, seed=4, transmission_range=200)
    sensors = [(int(base.ids[i]), *base.xy[i], int(base.packets[i])) for i in base.sensors]
    yield "no-budget", base, 0.0
    yield "all-budget", base, 1e6
    yield "zero-prizes", Instance.from_points("z", (0, 0), [(s[0], s[1], s[2], 0)
                                                            for s in sensors]), 2000.0
    yield "co-located", Instance.from_points("c", (0, 0), [(1, 5, 5, 3), (2, 5, 5, 4),
                                                           (3, 0, 0, 7), (4, 9, 9, 1)]), 30.0
    yield "start-end", Instance.from_points("p", (0, 0), sensors, end=(1000, 0),
                                            transmission_range=200), 2500.0
    yield "random", generate(40, 1000, 1000, seed=9, transmission_range=150), 3000.0


EDGE = {name: (inst, budget) for name, inst, budget in _edge_cases()}


@pytest.mark.parametrize("problem", ["tsp", "csp"])
@pytest.mark.parametrize("case", sorted(EDGE))
@pytest.mark.parametrize("method", HEURISTICS)
def test_heuristic_returns_validated_route(method, case, problem):
    inst, budget = EDGE[case]
    r = solve(inst, problem, budget, method)
    assert r.status is Status.FEASIBLE
    assert evaluate(inst, problem, budget, r.route).objective == r.objective  # independently
    assert r.route[0] == 0 and r.route[-1] == inst.ids[inst.end]
    assert r.length <= budget + 1e-6
    if case == "all-budget" and problem == "tsp":
        assert r.objective == inst.total_packets
    if case == "zero-prizes":
        assert r.objective == 0


@pytest.mark.parametrize("method", [m for m in HEURISTICS if methods()[m].randomized])
def test_same_seed_same_route(method):
    inst, budget = EDGE["random"]
    a = solve(inst, "csp", budget, method, seed=5)
    b = solve(inst, "csp", budget, method, seed=5)
    assert a.route == b.route


SMALL = [generate(12, 1000, 1000, seed=s, transmission_range=150) for s in range(6)]


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_heuristics_below_optimum_and_ils_reaches_it(problem):
    hits = 0
    for inst in SMALL:
        opt = brute_force(inst, problem, 1800.0)
        for method in HEURISTICS:
            assert solve(inst, problem, 1800.0, method).objective <= opt
        hits += solve(inst, problem, 1800.0, "ils", seed=1).objective == opt
    assert hits >= 5  # "most of them": measured 6 of 6 on these instances


@pytest.mark.parametrize("method", ["greedy1", "greedy2"])
def test_improve_never_worse(method):
    """Never worse, and better where the greedy route leaves packets within reach (an
    ``improve`` that returned its input would fail the second assertion)."""
    gained = 0
    for inst in SMALL[:3]:
        base = solve(inst, "tsp", 1800.0, method)
        better = solve(inst, "tsp", 1800.0, method, improve=True)
        assert better.objective >= base.objective and better.method == f"{method}+ils"
        assert better.stats.to_dict()["improved_from"] == base.objective
        gained += better.objective > base.objective
    assert gained >= 2


def test_improve_keeps_an_exact_result_proved():
    inst = SMALL[0]
    r = solve(inst, "tsp", 1800.0, "lazy", improve=True)
    assert r.status is Status.OPTIMAL and r.objective <= r.bound


def test_marl_time_limit_is_wall_clock_and_chunks_change_nothing():
    import time

    from dcr_opt.heuristics.marl import marl_route, warm_up

    inst = generate(40, 1000, 1000, seed=4)
    warm_up()
    one_call = marl_route(inst, Problem.TSP, 2500.0, seed=3, episodes=400)
    chunked = marl_route(inst, Problem.TSP, 2500.0, seed=3, episodes=400, time_limit=1000.0)
    assert one_call == chunked  # the same seed gives the same route, chunked or not
    t0 = time.perf_counter()
    solve(inst, "tsp", 2500.0, "marl", seed=1, episodes=10**7, time_limit=0.5)
    assert time.perf_counter() - t0 < 3.0  # 10 million episodes would take hours
