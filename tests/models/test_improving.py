"""The rows that every route better than the incumbent satisfies
(:mod:`dcr_opt.models.improving`): checked against every route of small cases, and at
work in the priced root and in a solve."""

from __future__ import annotations

import numpy as np
import pytest

from dcr_opt import Instance, solve
from dcr_opt.models.data import FormulationData
from dcr_opt.models.improving import (
    LeaveSet,
    leave_set,
    most_violated,
    nested_ranks,
    route_leaves,
)
from dcr_opt.models.priced_root import priced_root
from dcr_opt.solution import Problem, collected_mask

from ..brute import brute_force, shortest_tour_lengths

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def _far_cluster() -> Instance:
    """Ten 10-packet sensors 40-60 m from the depot and one 1-packet sensor beside it: a
    budget that reaches the cluster and part of it is where a fraction of a longer tour
    (the rest the empty route) beats every tour within the budget in the LP."""
    rng = np.random.default_rng(1)
    pts = [(1, 2.0, 0.0, 1)] + [(i + 2, float(40 + 20 * rng.random()),
                                 float(-10 + 20 * rng.random()), 10) for i in range(10)]
    return Instance.from_points("far", (0, 0), pts, transmission_range=6.0)


def _cases(grid_cases) -> list[tuple[Instance, float]]:
    far = _far_cluster()
    ends = Instance.from_points("path", (0, 0), [(1, 3, 0, 4), (2, 3, 0, 0), (3, 6, 1, 7),
                                                 (4, 9, 9, 5), (5, 1, 8, 2)],
                                end=(10, 0), end_packets=3, depot_packets=2,
                                transmission_range=3.5)
    return [*grid_cases.values(), (far, 120.0), (far, 100.0), (ends, 26.0)]


def _routes(inst: Instance, problem: str, budget: float):
    """Every route within the budget, as (its stops, its packets)."""
    sens = list(inst.sensors)
    lengths = shortest_tour_lengths(inst)
    for mask in np.flatnonzero(lengths <= budget * (1 + 1e-9) + 1e-6):
        stops = [sens[j] for j in range(len(sens)) if (mask >> j) & 1]
        route = [inst.start, *stops, inst.end]
        yield stops, int(inst.packets[collected_mask(inst, Problem.parse(problem), route)].sum())


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_every_better_route_leaves_every_set(grid_cases, problem):
    """For incumbents from what every route collects to the optimum, every route within
    the budget that collects more visits a stop outside the largest set (so outside every
    nested one); the sets are not all trivial, so the check sees real ones."""
    largest = 0
    for inst, budget in _cases(grid_cases):
        data = FormulationData(inst, Problem.parse(problem), budget)
        routes = list(_routes(inst, problem, budget))
        best = max(v for _, v in routes)
        for z in sorted({data.constant, (data.constant + best) // 2, best - 1, best}):
            if z < data.constant:
                continue
            rank, last = nested_ranks(data, z)
            pos = {v: i for i, v in enumerate(data.nodes)}
            largest = max(largest, last)
            for stops, value in routes:
                if value > z:
                    assert stops and max(rank[pos[v]] for v in stops) > last, (
                        inst.name, problem, z, stops)
            if last >= 0:
                inside = leave_set(data, rank, last).inside
                assert {data.s, data.t} <= inside
                assert len(inside) == last + len({data.s, data.t})
    assert largest >= 3


def test_most_violated_is_the_smallest_cut():
    """The difference array gives each nested set's cut value: the one returned is the
    smallest, computed directly, and none is returned when every cut is at least 2."""
    rng = np.random.default_rng(4)
    for _ in range(50):
        n = 9
        rank = rng.permutation(n)
        ea, eb = rng.integers(0, n, 30), rng.integers(0, n, 30)
        keep = ea != eb
        ea, eb = ea[keep], eb[keep]
        x = rng.random(ea.size) * 0.6
        last = int(rng.integers(0, n - 1))
        cuts = [x[(rank[ea] <= k) != (rank[eb] <= k)].sum() for k in range(last + 1)]
        k = most_violated(rank, last, ea, eb, x)
        if min(cuts) < 2 - 1e-4:
            assert k is not None and cuts[k] == pytest.approx(min(cuts))
        else:
            assert k is None
    assert most_violated(rank, -1, ea, eb, x) is None


def test_route_leaves():
    key = LeaveSet(frozenset({0, 3, 5}))
    assert not route_leaves(key, [0, 3, 5, 0])
    assert route_leaves(key, [0, 3, 4, 0])


def test_priced_root_bound_is_lower_and_valid():
    """On the far cluster the rows lower the priced root's bound (84.3 to 75.6 when
    written); from an incumbent below the optimum the bound stays at or above the
    optimum, and from the optimum itself it may fall below it, proving it."""
    inst, budget = _far_cluster(), 120.0
    data = FormulationData(inst, Problem.TSP, budget)
    opt = brute_force(inst, "tsp", budget)
    without = priced_root(data, opt, None, improving=False)
    with_rows = priced_root(data, opt, None)
    assert without.leave_rows == 0 and with_rows.leave_rows > 0
    assert with_rows.bound < without.bound - 1.0
    for z in (data.constant, opt - 5, opt - 1):
        pr = priced_root(data, z, None)
        assert pr.bound >= opt - 1e-6


@pytest.mark.parametrize("problem", ["tsp", "csp"])
@pytest.mark.parametrize("solver", ["highs", "scip"])
def test_solves_with_the_rows_find_the_optimum(grid_cases, solver, problem):
    """``lazy`` with the rows (as shipped) and without them finds the brute-force optimum
    on every case, from its own warm start and from the empty route (an incumbent that
    stays inside the smallest set, whose row the MIP must then not hold); the rows are at
    work in some of these runs."""
    used = 0
    for inst, budget in _cases(grid_cases):
        opt = brute_force(inst, problem, budget)
        empty = inst.to_ids([inst.start, inst.end])
        for warm in ("default", empty):
            kw = {} if warm == "default" else {"warm_start": warm}
            r = solve(inst, problem, budget, "lazy", solver=solver, **kw)
            assert r.objective == opt and r.status.value == "optimal", (inst.name, warm)
            used += r.stats.leave_rows > 0
        off = solve(inst, problem, budget, "lazy", solver=solver,
                    settings={"improving_rows": False})
        assert off.objective == opt and off.stats.leave_rows == 0
    assert used > 0


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_tree_rows_find_the_optimum(grid_cases, problem):
    """The rows separated in SCIP's tree for the incumbent of the moment (the priced
    root's off, so that every row is a tree row): the brute-force optimum from the warm
    start, from the empty route and from no warm start at all (the incumbent then comes
    from the tree and grows during it); the rows are at work in some of these runs, and
    the run without them agrees."""
    used = 0
    for inst, budget in _cases(grid_cases):
        opt = brute_force(inst, problem, budget)
        empty = inst.to_ids([inst.start, inst.end])
        for warm in ("default", empty, "none"):
            r = solve(inst, problem, budget, "lazy", solver="scip", warm_start=warm,
                      settings={"priced_root": False, "tree_improving_rows": True})
            assert r.objective == opt and r.status.value == "optimal", (inst.name, warm)
            assert r.stats.leave_rows == 0
            used += r.stats.tree_leave_rows > 0
        off = solve(inst, problem, budget, "lazy", solver="scip",
                    settings={"priced_root": False, "tree_improving_rows": False})
        assert off.objective == opt and off.stats.tree_leave_rows == 0
    assert used > 0
