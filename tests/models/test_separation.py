"""GSEC separation (``models/separation.py``) against enumeration of every sensor set."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from dcr_opt import Instance, generate
from dcr_opt.models import lazy
from dcr_opt.models.separation import fractional_gsecs


def _violation(m, val, subset, k) -> float:
    """``2 y[k] - x(delta(S))``: positive when the GSEC of (S, k) is violated."""
    cut = sum(val(m.x[e]) for e in m.E if (e[0] in subset) != (e[1] in subset))
    return 2 * val(m.y[k]) - cut


def _random_values(m, rng, density):
    xs = {id(v): (rng.random() if rng.random() < density else 0.0) for v in m.x.values()}
    ys = {id(v): rng.random() for v in m.y.values()}
    return lambda v: xs.get(id(v), ys.get(id(v), 0.0))


def _most_violated(m, val):
    stops = list(m.V)
    best = 0.0
    for r in range(1, len(stops) + 1):
        for subset in itertools.combinations(stops, r):
            s = frozenset(subset)
            best = max(best, max(_violation(m, val, s, k) for k in s))
    return best


@pytest.mark.parametrize("end", [None, (900.0, 900.0)])
@pytest.mark.parametrize("seed", range(12))
def test_separation_finds_a_cut_whenever_one_is_violated(seed, end):
    rng = np.random.default_rng(seed)
    base = generate(7, 1000, 1000, seed=seed)
    inst = base if end is None else Instance.from_points(
        "open", tuple(base.xy[0]), [(int(i), *base.xy[j], int(base.packets[j]))
                                    for j, i in enumerate(base.ids) if j > 0], end=end)
    m = lazy.build_model(inst, "tsp", 1e9)
    val = _random_values(m, rng, density=0.15 + 0.05 * (seed % 4))
    cuts = fractional_gsecs(m, val)
    for subset, k in cuts:  # every reported cut is violated on the exact values
        assert k in subset and m.dcr.s not in subset and m.dcr.t not in subset
        assert _violation(m, val, subset, k) > 1e-4
    if _most_violated(m, val) > 1e-3:
        assert cuts, "a violated GSEC exists but none was separated"
    else:
        assert not cuts


def _csp_case(seed, end):
    base = generate(7, 1000, 1000, seed=seed, transmission_range=350)
    if end is None:
        return base
    return Instance.from_points("open", tuple(base.xy[0]),
                                [(int(i), *base.xy[j], int(base.packets[j]))
                                 for j, i in enumerate(base.ids) if j > 0], end=end,
                                transmission_range=350)


def _cover_violation(m, val, subset, j) -> float:
    """``2 z[j] - x(delta(S))``: positive when the covering cut of (S, j) is violated."""
    cut = sum(val(m.x[e]) for e in m.E if (e[0] in subset) != (e[1] in subset))
    return 2 * val(m.z[j]) - cut


@pytest.mark.parametrize("end", [None, (900.0, 900.0)])
@pytest.mark.parametrize("seed", range(10))
def test_cover_cuts_are_found_violated_and_valid_for_every_route(seed, end):
    """Covering cuts (BC-CSP) against enumeration of every set ``S`` that holds the stops
    covering ``j``, and checked, as the rows ``add_gsec`` writes, on real routes."""
    from dcr_opt.models.linear import violation
    from dcr_opt.models.separation import fractional_cover_cuts

    rng = np.random.default_rng(100 + seed)
    inst = _csp_case(seed, end)
    m = lazy.build_model(inst, "csp", 1e9)
    data = m.dcr
    xs = {id(v): (rng.random() if rng.random() < 0.3 else 0.0) for v in m.x.values()}
    ys = {id(v): 0.4 * rng.random() for v in m.y.values()}  # weak stops, strong coverage
    zs = {id(v): rng.random() for v in m.z.values()}
    vals = {**xs, **ys, **zs}

    def val(v):
        return vals.get(id(v), 0.0)

    cuts = fractional_cover_cuts(m, val)
    for subset, j, covered in cuts:
        assert covered and set(data.cover[j]) <= subset
        assert data.s not in subset and data.t not in subset
        assert _cover_violation(m, val, subset, j) > 1e-4
    stops = list(m.V)
    worst = 0.0
    for j in m.J:
        if val(m.z[j]) <= max(val(m.y[k]) for k in data.cover[j]) + 1e-3:
            continue  # a GSEC of that stop is as strong: fractional_gsecs' part
        rest = [v for v in stops if v not in data.cover[j]]
        for r in range(len(rest) + 1):
            for extra in itertools.combinations(rest, r):
                subset = frozenset(data.cover[j]) | frozenset(extra)
                worst = max(worst, _cover_violation(m, val, subset, j))
    if worst > 1e-3:
        assert cuts, f"a covering cut is violated by {worst:.4f} but none was separated"

    rows = [lazy.add_gsec(m, *cut) for cut in cuts]
    for _ in range(20):  # any set of stops, visited in index order, is a route here
        visit = [v for v in stops if rng.random() < 0.5]
        route = [data.s, *visit, data.t] if visit or not data.closed else [data.s]
        lazy.set_start(m, route)  # and the coverage it implies
        for c in rows:
            assert violation(c, lambda v: float(v.value or 0.0)) < 1e-9, (visit, c.expr)
