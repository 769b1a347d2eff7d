"""``lazy``'s infeasible-path inequalities against enumeration of every route.

``separation.fractional_path_cuts`` reports paths of stops that no route within the budget
contains, and finds the most violated one whenever enumeration of every simple path finds
one; ``lazy.add_path_cut`` writes rows that every route within the budget satisfies; and
``lazy`` still reaches the brute-force optimum when it separates them.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from dcr_opt import Instance, generate, solve
from dcr_opt.models import lazy, separation
from dcr_opt.models.linear import violation
from dcr_opt.models.settings import ExactSettings
from dcr_opt.solution import within_budget


def _case(seed: int, open_path: bool) -> tuple[Instance, float]:
    """Seven random sensors around a central depot (closed) or between two ends (open),
    with a budget that leaves long paths out of reach (Euclidean: the shortest way from the
    start to a stop is the direct one, so "no route contains it" is the separation's test)."""
    base = generate(7, 1000, 1000, seed=500 + seed, transmission_range=150)
    sensors = [(int(i), *base.xy[j], int(base.packets[j])) for j, i in enumerate(base.ids)
               if j > 0]
    if not open_path:
        return Instance.from_points("closed", (500.0, 500.0), sensors,
                                    transmission_range=150), 1700.0 + 150 * (seed % 3)
    return Instance.from_points("open", (500.0, 0.0), sensors, end=(500.0, 1000.0),
                                transmission_range=150), 1600.0 + 150 * (seed % 3)


def _feasible_routes(inst: Instance, budget: float, stops) -> list[tuple[int, ...]]:
    """Every route within the budget: an ordered choice of distinct stops."""
    d, s, t = inst.dist, inst.start, inst.end
    out = []
    for k in range(len(stops) + 1):
        for order in itertools.permutations(stops, k):
            route = (s, *order, t)
            if within_budget(float(sum(d[a, b] for a, b in itertools.pairwise(route))), budget):
                out.append(route)
    return out


def _contains(route, path) -> bool:
    """True if ``path`` is a run of consecutive stops of ``route``, either way round."""
    k = len(path)
    runs = {tuple(route[i:i + k]) for i in range(len(route) - k + 1)}
    return tuple(path) in runs or tuple(path[::-1]) in runs


def _path_violation(m, val, path) -> float:
    """``x(P) - y(inner stops of P)``."""
    edges = [(a, b) if (a, b) in m.x else (b, a) for a, b in itertools.pairwise(path)]
    if any(e not in m.x for e in edges):
        return -np.inf
    return sum(val(m.x[e]) for e in edges) - sum(val(m.y[v]) for v in path[1:-1])


def _fractional_values(m, rng):
    """Random LP-like values that satisfy the logical rows ``x[e] <= y[v]``."""
    ys = {v: rng.random() for v in m.V}
    vals = {id(m.y[v]): ys[v] for v in m.V}
    for a, b in m.E:
        cap = min(ys.get(a, 1.0), ys.get(b, 1.0))
        vals[id(m.x[a, b])] = cap * rng.random() ** 0.3 if rng.random() < 0.6 else 0.0
    return lambda v: vals.get(id(v), 0.0)


@pytest.mark.parametrize("open_path", [False, True])
@pytest.mark.parametrize("seed", range(6))
def test_path_cuts_are_infeasible_paths_and_the_most_violated_is_found(seed, open_path):
    inst, budget = _case(seed, open_path)
    m = lazy.build_model(inst, "tsp", budget)
    stops = list(m.V)
    routes = _feasible_routes(inst, budget, stops)
    infeasible = [p for k in range(2, len(stops) + 1)
                  for p in itertools.permutations(stops, k) if p[0] < p[-1]
                  and not any(_contains(r, p) for r in routes)]
    assert any(len(p) >= 3 for p in infeasible), "the case has no long infeasible path"
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(8):
        val = _fractional_values(m, rng)
        cuts = separation.fractional_path_cuts(m, val, max_cuts=10_000, max_steps=10**7)
        for (cut,) in cuts:  # each is out of every route's reach, and violated
            assert not any(_contains(r, cut.nodes) for r in routes), cut
            assert _path_violation(m, val, cut.nodes) > 1e-2
        worst = max((_path_violation(m, val, p) for p in infeasible), default=-np.inf)
        if worst > 1e-2 + 1e-9:
            hits += 1
            assert cuts, f"a path is violated by {worst:.4f} but none was separated"
            assert _path_violation(m, val, cuts[0][0].nodes) == pytest.approx(worst)
        else:
            assert not cuts
    assert hits, "no draw had a violated path: the test checks nothing"


@pytest.mark.parametrize("open_path", [False, True])
@pytest.mark.parametrize("seed", range(3))
def test_every_route_within_the_budget_satisfies_the_path_rows(seed, open_path):
    inst, budget = _case(seed, open_path)
    m = lazy.build_model(inst, "tsp", budget)
    rng = np.random.default_rng(50 + seed)
    rows = []
    for _ in range(8):
        cuts = separation.fractional_path_cuts(m, _fractional_values(m, rng), max_cuts=50)
        rows += [lazy.add_cut(m, *cut) for cut in cuts]
    assert rows
    assert all(c.parent_component() is m.path_cut for c in rows)
    for route in _feasible_routes(inst, budget, list(m.V)):
        closed_and_empty = len(route) == 2 and m.dcr.closed
        lazy.set_start(m, [route[0]] if closed_and_empty else list(route))
        for c in rows:
            assert violation(c, lambda v: float(v.value or 0.0)) < 1e-9, (route, c.expr)


@pytest.mark.parametrize("solver", ["highs", "scip"])
@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_lazy_with_path_cuts_reaches_the_brute_force_optimum(solver, problem, optimum,
                                                             monkeypatch):
    found = []
    paths = separation.fractional_path_cuts

    def counted(m, val, **kw):
        cuts = paths(m, val, **kw)
        found.extend(cuts)
        return cuts

    monkeypatch.setattr(separation, "fractional_path_cuts", counted)
    for seed, open_path in ((0, False), (1, True), (2, False), (4, True)):
        inst, budget = _case(seed, open_path)
        r = solve(inst, problem, budget, "lazy", solver=solver, time_limit=60,
                  warm_start="none", settings=ExactSettings(path_cuts=True))
        assert r.status.value == "optimal", r.summary()
        assert r.objective == optimum(inst, problem, budget)
    assert found, "no path cut was separated: the test does not exercise them"
