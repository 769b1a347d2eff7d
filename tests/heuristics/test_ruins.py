"""The ruins of an ``ils`` iteration (:mod:`dcr_opt.heuristics.kernels.ruins`)."""

import numpy as np
import pytest

from dcr_opt import generate
from dcr_opt.heuristics import kernels as gk
from dcr_opt.heuristics.ils import ils_route
from dcr_opt.solution import Problem, route_length

from .test_route_kernels import _check_state, _state


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
@pytest.mark.parametrize("seed", range(4))
def test_region_swap_trades_a_region_of_stops_for_another_within_the_budget(problem, seed):
    """The region swap removes a stop and its nearest stops, which stay out of the route
    (blocked), inserts non-stops elsewhere and drops back to the budget: the state stays
    exact and the route fits (what came in may have been dropped again)."""
    inst = generate(120, 1000, 1000, seed=seed, transmission_range=60)
    cap = 3000.0
    before = np.array(ils_route(inst, problem, cap, seed=seed, iterations=30), dtype=np.int64)
    assert len(before) - 2 >= 8
    data, st = _state(inst, problem, before)
    gk.clear_queue(st)
    gk.clear(st.blocked)
    gk.seed_rng(seed)
    gk.region_swap(data, st, cap, gk.RUIN_MAX)
    _check_state(inst, problem, data, st)
    k = int(st.meta[gk.K])
    after = [int(v) for v in st.route[:k]]
    assert route_length(inst, after) <= cap + 1e-9
    out = np.flatnonzero(st.blocked)
    assert len(out) >= 1 and set(out.tolist()) <= set(before[1:-1].tolist())
    assert not set(out.tolist()) & set(after)


def test_region_swap_with_ruin_max_one_trades_one_stop_for_one_new_stop():
    """With ``ruin_max=1`` and a budget nothing breaks, the swap removes exactly one stop
    (blocked) and brings in exactly one node that was not a stop."""
    inst = generate(80, 1000, 1000, seed=3)
    cap = 1e9  # nothing is dropped: what comes in stays
    before = np.array(ils_route(inst, Problem.TSP, 3000.0, seed=3, iterations=20),
                      dtype=np.int64)
    data, st = _state(inst, Problem.TSP, before)
    gk.clear_queue(st)
    gk.clear(st.blocked)
    gk.seed_rng(5)
    gk.region_swap(data, st, cap, 1)
    _check_state(inst, Problem.TSP, data, st)
    k = int(st.meta[gk.K])
    after = [int(v) for v in st.route[:k]]
    assert int(st.blocked.sum()) == 1 and k == len(before)
    assert len(set(after) - set(before.tolist())) == 1
