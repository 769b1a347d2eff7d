
import numpy as np
import pytest

from dcr_opt import Instance, Problem, evaluate, generate, solve
from dcr_opt.heuristics.greedy import greedy1, greedy2

from ..brute import brute_force


def test_greedy1_follows_prize_order():
    # Prizes 9 (far), 5, 3. Budget lets it reach 9 first, then only what still fits.
    inst = Instance.from_points("g1", (0, 0), [(1, 0, 4, 9), (2, 1, 0, 5), (3, 2, 0, 3)])
    # 0 -> 1 (4), 1 -> 2 (sqrt 17 = 4.12), 2 -> 0 (1): 9.12 <= 10; then 3 from 2: 1 + 2 > left.
    r = greedy1(inst, Problem.TSP, 10.0)
    assert r.route == (0, 1, 2, 0) and r.objective == 14


def test_greedy1_single_pass_skips_for_good():
    # Node 1 (prize 9) is infeasible from the depot; one pass never returns to it.
    inst = Instance.from_points("g1b", (0, 0), [(1, 6, 0, 9), (2, 3, 0, 5)])
    r = greedy1(inst, Problem.TSP, 8.0)
    assert r.route == (0, 2, 0)


def test_greedy2_prefers_ratio():
    # Node 1: prize 10 at distance 10 (ratio 1); node 2: prize 4 at distance 1 (ratio 4).
    inst = Instance.from_points("g2", (0, 0), [(1, 10, 0, 10), (2, 0, 1, 4)])
    r = greedy2(inst, Problem.TSP, 3.0)
    assert r.route == (0, 2, 0) and r.objective == 4
    r = greedy2(inst, Problem.TSP, 30.0)
    # From node 2 (0, 1) node 1 is at sqrt(101) ~ 10.05: goes there, then home (10).
    assert r.route == (0, 2, 1, 0) and r.objective == 14


def test_greedy2_csp_never_double_counts():
    # Stops 1 and 2 cover the same sensor 3 (prize 50); after visiting 1, stop 2's gain is 0.
    inst = Instance.from_points("c", (0, 0), [(1, 10, 0, 1), (2, 10, 2, 1), (3, 10, 1, 50)],
                                transmission_range=1.5)
    r = greedy2(inst, Problem.CSP, 100.0)
    assert r.objective == 52
    assert r.collected == (0, 1, 2, 3)


def test_greedy2_co_located_nodes_and_zero_prizes():
    inst = Instance.from_points("z", (0, 0), [(1, 0, 0, 5), (2, 3, 0, 0), (3, 3, 0, 2)])
    r = greedy2(inst, Problem.TSP, 6.0)
    assert r.route == (0, 1, 3, 0)  # zero-prize node 2 never visited, w = 0 first


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_greedy_below_brute_force(seed, problem):
    inst = generate(6, 100, 100, seed=seed, transmission_range=30)
    opt = brute_force(inst, Problem(problem), 150.0)
    for m in ("greedy1", "greedy2"):
        r = solve(inst, problem, 150.0, m)
        assert r.objective <= opt


def test_greedy_scales():
    inst = generate(1000, 10_000, 10_000, seed=1)
    r = solve(inst, "csp", 60_000.0, "greedy2")
    assert r.objective > 0 and np.isfinite(r.length)
    assert evaluate(inst, "csp", 60_000.0, r.route).objective == r.objective


def test_greedy2_deadline_stops_with_a_valid_partial_route():
    """``ils`` passes its time limit to Greedy 2 (its start): a deadline already past
    gives the start alone; none gives the full route."""
    import time

    from dcr_opt.heuristics.greedy import greedy2_route

    inst = generate(50, 1000, 1000, seed=2)
    assert greedy2_route(inst, Problem.TSP, 3000.0, deadline=time.perf_counter() - 1) == [0]
    assert len(greedy2_route(inst, Problem.TSP, 3000.0, deadline=time.perf_counter() + 60)
               ) == len(greedy2_route(inst, Problem.TSP, 3000.0)) > 1
