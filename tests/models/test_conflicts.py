"""``lazy``'s conflict rows: sets of stops of which no route within the budget visits two.

Checked against the brute-force tour lengths: no feasible set of stops holds two stops of
one clique, every pair the triangle rule names is in some clique, the rows tighten the LP
bound, and ``lazy`` still reaches the optimum with them.
"""

from __future__ import annotations

import itertools

import pytest

from dcr_opt import Instance, generate, solve
from dcr_opt.models.data import FormulationData
from dcr_opt.models.lp_bounds import lazy_lp_bound
from dcr_opt.models.settings import ExactSettings
from dcr_opt.solution import Problem, within_budget

from ..brute import shortest_tour_lengths


def _case(seed: int, open_path: bool) -> tuple[Instance, float]:
    """Ten random sensors around a central depot (closed) or between two ends (open)."""
    base = generate(10, 1000, 1000, seed=300 + seed, transmission_range=150)
    sensors = [(int(i), *base.xy[j], int(base.packets[j])) for j, i in enumerate(base.ids)
               if j > 0]
    if not open_path:
        return Instance.from_points("closed", (500.0, 500.0), sensors,
                                    transmission_range=150), 1300.0 + 100 * (seed % 3)
    return Instance.from_points("open", (500.0, 0.0), sensors, end=(500.0, 1000.0),
                                transmission_range=150), 1500.0


@pytest.mark.parametrize("open_path", [False, True])
@pytest.mark.parametrize("seed", range(5))
def test_no_feasible_route_visits_two_stops_of_a_clique(seed, open_path):
    inst, budget = _case(seed, open_path)
    data = FormulationData(inst, Problem.TSP, budget)
    cliques = data.conflict_cliques
    sens = list(inst.sensors)
    lengths = shortest_tour_lengths(inst)
    feasible = [m for m in range(len(lengths)) if within_budget(float(lengths[m]), budget)]
    bit = {v: 1 << k for k, v in enumerate(sens)}
    for c in cliques:
        assert len(c) >= 2 and len(set(c)) == len(c)
        for mask in feasible:
            assert sum(bool(mask & bit[v]) for v in c) <= 1, (c, mask)
    # every pair the triangle rule names (both orders over the budget) is in a clique
    d, s, t = inst.dist, inst.start, inst.end
    named = {frozenset(p) for c in cliques for p in itertools.combinations(c, 2)}
    pairs = 0
    for i, j in itertools.combinations(data.stops, 2):
        if min(d[s, i] + d[i, j] + d[j, t], d[s, j] + d[j, i] + d[i, t]) > data.cap:
            pairs += 1
            assert frozenset((i, j)) in named, (i, j)
    assert len(named) == pairs  # and no other pair


def test_the_cases_have_conflicts():
    """The cases above exercise the rule: every one has a clique, some of three or more."""
    sizes = []
    for seed in range(5):
        for open_path in (False, True):
            inst, budget = _case(seed, open_path)
            cliques = FormulationData(inst, Problem.TSP, budget).conflict_cliques
            assert cliques, (seed, open_path)
            sizes += [len(c) for c in cliques]
    assert max(sizes) >= 3


def test_the_conflict_rows_tighten_the_lp_bound(monkeypatch, optimum):
    """Closed case 0 (cliques of two and three stops): the LP before any cut falls from 422.4
    to 347, the optimum, and so does the bound after the root's GSECs (398.8 without)."""
    inst, budget = _case(0, open_path=False)
    opt = optimum(inst, "tsp", budget)
    with_rows = solve(inst, "tsp", budget, "lazy", solver="highs", warm_start="none")
    without = solve(inst, "tsp", budget, "lazy", solver="highs", warm_start="none",
                    settings=ExactSettings(conflict_rows=False))
    assert with_rows.objective == without.objective == opt
    assert opt - 1e-6 <= with_rows.stats.root_lp_bound < without.stats.root_lp_bound - 50
    assert opt - 1e-6 <= with_rows.stats.root_bound < without.stats.root_bound - 30
    # the cvxpy statement of the relaxation follows the switch too
    assert lazy_lp_bound(inst, "tsp", budget, conflict_rows=False) == pytest.approx(
        without.stats.root_lp_bound)
    assert lazy_lp_bound(inst, "tsp", budget) == pytest.approx(with_rows.stats.root_lp_bound)


@pytest.mark.parametrize("solver", ["highs", "scip"])
@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_lazy_with_conflict_rows_reaches_the_brute_force_optimum(solver, problem, optimum):
    for seed, open_path in ((0, False), (1, True), (2, False)):
        inst, budget = _case(seed, open_path)
        assert FormulationData(inst, Problem.TSP, budget).conflict_cliques
        r = solve(inst, problem, budget, "lazy", solver=solver, time_limit=60)
        assert r.status.value == "optimal"
        assert r.objective == optimum(inst, problem, budget)
