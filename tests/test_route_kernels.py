"""The compiled route moves behind ``ils``: they keep routes valid and do what they claim."""

import numpy as np
import pytest

from dcr_opt import generate, solve
from dcr_opt.heuristics import route_kernels as rk
from dcr_opt.heuristics.ils import _kernel_data, local_optimum
from dcr_opt.solution import Problem, budget_cap, evaluate, route_length, route_value


def _random_route(inst, rng, size):
    inner = rng.permutation(inst.sensors)[:size]
    return np.array([inst.start, *inner, inst.end], dtype=np.int64)


@pytest.mark.parametrize("seed", range(4))
def test_two_opt_leaves_no_improving_reversal(seed):
    inst = generate(30, 1000, 1000, seed=seed)
    rng = np.random.default_rng(seed)
    route = _random_route(inst, rng, 20)
    before = route.copy()
    k = len(route)
    rk.two_opt(route, k, inst.dist)
    d = inst.dist
    assert route[0] == before[0] and route[-1] == before[-1]
    assert sorted(route) == sorted(before)
    assert route_length(inst, list(route)) <= route_length(inst, list(before)) + 1e-9
    for i in range(k - 3):
        for j in range(i + 2, k - 1):
            delta = (d[route[i], route[j]] + d[route[i + 1], route[j + 1]]
                     - d[route[i], route[i + 1]] - d[route[j], route[j + 1]])
            assert delta >= -1e-7


@pytest.mark.parametrize("seed", range(4))
def test_or_opt_keeps_the_nodes_and_never_lengthens(seed):
    inst = generate(30, 1000, 1000, seed=seed)
    rng = np.random.default_rng(10 + seed)
    route = _random_route(inst, rng, 25)
    before = route.copy()
    changed = rk.or_opt(route, len(route), inst.dist, 3)
    assert route[0] == before[0] and route[-1] == before[-1]
    assert sorted(route) == sorted(before)
    after, orig = route_length(inst, list(route)), route_length(inst, list(before))
    assert after <= orig + 1e-9 and (after < orig - 1e-9) == changed


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
def test_local_optimum_repairs_an_over_budget_route(problem):
    inst = generate(40, 1000, 1000, seed=3, transmission_range=150)
    everything = [inst.start, *map(int, inst.sensors), inst.end]
    budget = 0.4 * route_length(inst, everything)
    route = local_optimum(inst, problem, budget, everything)
    ev = evaluate(inst, problem, budget, inst.to_ids(route))  # raises if invalid
    assert ev.objective == route_value(inst, problem, route) > 0
    assert route_length(inst, route) <= budget_cap(budget)


def test_kernel_value_counts_each_sensor_once():
    inst = generate(40, 1000, 1000, seed=5, transmission_range=250)
    dist, cand, cov_ptr, cov_idx, packets = _kernel_data(inst, Problem.CSP)
    rng = np.random.default_rng(0)
    for size in (3, 8, 15):
        route = _random_route(inst, rng, size)
        inroute = np.zeros(inst.size, dtype=np.bool_)
        cnt = np.zeros(inst.size, dtype=np.int64)
        value = rk.load(route, len(route), inroute, cnt, cov_ptr, cov_idx, packets)
        assert value == route_value(inst, Problem.CSP, list(route))


def test_marl_local_search_never_worse():
    inst = generate(30, 1000, 1000, seed=2, transmission_range=150)
    for problem in ("tsp", "csp"):
        raw = solve(inst, problem, 3000.0, "marl", seed=1, episodes=200, local_search=False)
        polished = solve(inst, problem, 3000.0, "marl", seed=1, episodes=200)
        assert polished.objective >= raw.objective


def test_negative_iterations_and_episodes_are_clear_errors():
    from dcr_opt.errors import DcrError

    inst = generate(10, 1000, 1000, seed=1)
    with pytest.raises(DcrError, match="iterations"):
        solve(inst, "tsp", 2000.0, "ils", iterations=-1)
    with pytest.raises(DcrError, match="episodes"):
        solve(inst, "tsp", 2000.0, "marl", episodes=-1)
