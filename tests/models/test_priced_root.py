"""The priced root (:mod:`dcr_opt.models.priced_root`): its bound is valid for every edge,
whatever the duals, and the edges it eliminates are in no better route."""

from __future__ import annotations

import time

import numpy as np
import pytest

from dcr_opt import Instance, generate, solve
from dcr_opt.models.core_lp import CoreLP
from dcr_opt.models.data import FormulationData
from dcr_opt.models.lp_bounds import lazy_lp_bound
from dcr_opt.models.priced_root import priced_root
from dcr_opt.solution import Problem, Status

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def _data(inst: Instance, problem: str, budget: float) -> FormulationData:
    return FormulationData(inst, Problem.parse(problem), budget)


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_lp_bound_is_the_lp_of_every_edge(problem):
    """A core of 2 neighbours misses most edges; pricing brings in what the LP needs, so
    the LP bound before cuts is the full model's (cvxpy, every edge a column), and the
    bound after the cuts is the last LP's value, no higher than that."""
    inst = generate(40, 1000, 1000, seed=3, transmission_range=120)
    data = _data(inst, problem, 2500.0)
    pr = priced_root(data, incumbent=0, route=None, neighbours=2)
    assert pr is not None and pr.priced_out
    assert pr.columns < pr.edges
    assert pr.lp_bound == pytest.approx(lazy_lp_bound(inst, problem, 2500.0), rel=1e-7)
    assert pr.bound <= pr.lp_bound + 1e-7
    assert pr.cut_rounds > 0 and pr.cuts


def test_any_duals_give_a_valid_bound(grid_cases, optimum):
    """The Lagrangian bound holds for any row duals, not only optimal ones: random duals
    (large, of either sign) never give a bound below the brute-force optimum, and the
    optimal duals give the LP's own value."""
    rng = np.random.default_rng(5)
    for problem in ("tsp", "csp"):
        for inst, budget in grid_cases.values():
            data = _data(inst, problem, budget)
            lp = CoreLP(data, 3, None, conflict_rows=True)
            lp.solve(None)
            lp.separate()
            lp.solve(None)
            best = optimum(inst, problem, budget)
            p = lp.duals()
            d_cols, d_edges = lp.reduced_costs(p)
            value = data.constant - lp.h.getInfo().objective_function_value
            assert data.constant - lp.lower_bound(p, d_cols, d_edges) >= value - 1e-7
            for _ in range(20):
                q = rng.normal(0, 50, p.size)
                lo, hi = lp.h.getLp().row_lower_, lp.h.getLp().row_upper_
                q[(q > 0) & (np.asarray(lo) <= -1e30)] = 0
                q[(q < 0) & (np.asarray(hi) >= 1e30)] = 0
                dc, de = lp.reduced_costs(q)
                assert data.constant - lp.lower_bound(q, dc, de) >= best - 1e-6


def _route_ids(inst: Instance) -> tuple[int, ...]:
    """The empty route: what a weak warm start gives."""
    return inst.to_ids([inst.start, inst.end])


@pytest.mark.parametrize("solver", ["highs", "scip"])
@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_elimination_keeps_every_better_route(grid_cases, optimum, solver, problem):
    """From the empty route, and from the optimum less one packet's worth (the incumbent the
    edges are eliminated against), the restricted MIP still finds the brute-force optimum;
    the edges are really cut down on some case, so the test sees elimination at work."""
    cut_down = 0
    for inst, budget in grid_cases.values():
        best = optimum(inst, problem, budget)
        r = solve(inst, problem, budget, "lazy", solver=solver, warm_start=_route_ids(inst),
                  time_limit=60)
        assert r.status is Status.OPTIMAL and r.objective == best
        data = _data(inst, problem, budget)
        pr = priced_root(data, incumbent=best - 1, route=None)
        assert pr is not None and pr.bound >= best - 1e-7
        kept = set(pr.kept)
        r2 = solve(inst, problem, budget, "lazy", solver=solver, time_limit=60,
                   warm_start="none", settings={"priced_root": False})
        route = inst.to_indices(r2.route)
        pos = {v: i for i, v in enumerate(data.nodes)}
        for a, b in zip(route[:-1], route[1:], strict=True):
            e = (a, b) if pos[a] < pos[b] else (b, a)
            assert e in kept, f"the optimal route's edge {e} was eliminated"
        cut_down += len(kept) < pr.edges
    assert cut_down > 0


def test_a_spent_deadline_gives_no_bound():
    inst = generate(30, 1000, 1000, seed=1)
    assert priced_root(_data(inst, "tsp", 2000.0), 0, None,
                       deadline=time.perf_counter() - 1) is None


def test_settings_switch_it_off(grid_cases):
    inst, budget = grid_cases["n12-s1"]
    on = solve(inst, "tsp", budget, "lazy", solver="highs")
    off = solve(inst, "tsp", budget, "lazy", solver="highs", settings={"priced_root": False})
    assert on.objective == off.objective
    assert on.stats.kept_edges is not None and off.stats.kept_edges is None
    # with the rows of the sets every better route leaves the bound is that of the better
    # routes, below the incumbent when there is none (here the warm start is optimal)
    assert on.stats.priced_root_bound >= on.objective or on.stats.leave_rows > 0
    plain = solve(inst, "tsp", budget, "lazy", solver="highs",
                  settings={"improving_rows": False})
    assert plain.objective == on.objective and plain.stats.leave_rows == 0
    assert plain.stats.priced_root_bound >= plain.objective


def test_path_cuts_in_the_priced_root_keep_the_bound_valid(grid_cases, optimum):
    """With ``path_cuts`` the priced root also adds infeasible-path rows: its bound stays at
    or above the brute-force optimum and at or below the bound without them."""
    for problem in ("tsp", "csp"):
        for inst, budget in grid_cases.values():
            data = _data(inst, problem, budget)
            best = optimum(inst, problem, budget)
            plain = priced_root(data, 0, None)
            paths = priced_root(data, 0, None, path_cuts=True)
            assert best - 1e-7 <= paths.bound <= plain.bound + 1e-6


def test_nothing_eliminated_gives_the_unpriced_model():
    """When the priced root eliminates no edge (from the empty route), the MIP is the one
    built without it: its tight GSECs are not added as rows, which on pr107-gen3 made SCIP
    search 28% more nodes; when it does eliminate, the MIP is built on fewer edges."""
    inst = generate(30, 1000, 1000, seed=0)
    empty = inst.to_ids([inst.start, inst.end])
    off = solve(inst, "tsp", 3000.0, "lazy", solver="highs", warm_start=empty,
                settings={"priced_root": False})
    on = solve(inst, "tsp", 3000.0, "lazy", solver="highs", warm_start=empty)
    assert on.stats.kept_edges == on.stats.usable_edges
    assert (on.stats.variables, on.stats.constraints) == (off.stats.variables,
                                                          off.stats.constraints)
    assert on.objective == off.objective
    warm = solve(inst, "tsp", 3000.0, "lazy", solver="highs")
    assert warm.stats.kept_edges < warm.stats.usable_edges
    assert warm.stats.variables < off.stats.variables and warm.objective == off.objective


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_the_cut_cap_is_followed_by_pricing_out(grid_cases, optimum, problem):
    """After ``max_rounds`` the LP is priced out, not left with improving edges outside it
    (whose reduced costs a Lagrangian bound has to count): the bound stays valid and is
    that LP's value; separating to the end gives no weaker a bound."""
    for inst, budget in grid_cases.values():
        data = _data(inst, problem, budget)
        best = optimum(inst, problem, budget)
        capped = priced_root(data, 0, None, neighbours=2, max_rounds=1)
        full = priced_root(data, 0, None, neighbours=2)
        assert capped.priced_out and full.priced_out
        assert best - 1e-7 <= full.bound <= capped.bound + 1e-6


def test_cuts_stop_at_their_share_of_the_time(monkeypatch):
    """With a deadline, cuts are separated only during ``CUT_SHARE`` of the time to it;
    the rest prices out. A share of 0: no cut round, and still a priced-out LP whose bound
    is no better than with cuts."""
    from dcr_opt.models import priced_root as module

    inst = generate(40, 1000, 1000, seed=3)
    data = _data(inst, "tsp", 2000.0)
    with_cuts = priced_root(data, 0, None, deadline=time.perf_counter() + 600)
    monkeypatch.setattr(module, "CUT_SHARE", 0.0)
    no_cuts = priced_root(data, 0, None, deadline=time.perf_counter() + 600)
    assert with_cuts.cut_rounds > 0 and no_cuts.cut_rounds == 0
    assert no_cuts.priced_out and no_cuts.bound >= with_cuts.bound - 1e-6
    assert no_cuts.lp_bound == pytest.approx(with_cuts.lp_bound)


def test_cuts_stop_when_the_lp_value_stands_still(monkeypatch, grid_cases, optimum):
    """A separation that reports a cut at every solve and never moves the LP (what a
    degenerate LP does with cuts that are purged and found again) stops after
    ``TAIL_ROUNDS`` solves, not at ``max_rounds``, and the LP is still priced out to a
    valid bound."""
    from dcr_opt.models import priced_root as module

    real = CoreLP.separate

    def stuck(self, cuts=True):
        added = real(self, cuts)
        return added if not cuts or added else 1  # "a cut", though none was added

    monkeypatch.setattr(CoreLP, "separate", stuck)
    for inst, budget in list(grid_cases.values())[:3]:
        data = _data(inst, "tsp", budget)
        pr = priced_root(data, 0, None, neighbours=2, max_rounds=2000)
        assert pr.priced_out
        assert module.TAIL_ROUNDS < pr.cut_rounds < 4 * module.TAIL_ROUNDS
        assert pr.bound >= optimum(inst, "tsp", budget) - 1e-7
