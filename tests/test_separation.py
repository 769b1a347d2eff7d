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
