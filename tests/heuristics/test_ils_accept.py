"""The acceptance rule of ``ils`` (:func:`.kernels.ils_loop.accepted`): annealing by its
schedule, the record-to-record rule without one, and the searches that use each."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pytest

from dcr_opt import generate
from dcr_opt.heuristics import ils_search
from dcr_opt.heuristics import kernels as gk
from dcr_opt.heuristics.kernels.ils_loop import accepted
from dcr_opt.heuristics.kernels.layout import SCHED_BASE, SCHED_COLD, SCHED_HOT, SCHED_STEP
from dcr_opt.solution import Problem, route_value


def _share(sched, loss, draws=20_000, it=0, threshold=0.05):
    """The share of ``draws`` routes ``loss`` packets below the current one (1000 packets,
    the best route 1000 packets over 10 stops) that ``accepted`` takes."""
    gk.seed_rng(5)
    return sum(bool(accepted(1000.0 - loss, 1000.0, 1000.0, 12, it, threshold, 1.5, sched))
               for _ in range(draws)) / draws


def test_annealing_takes_a_loss_with_the_probability_of_its_temperature():
    """At the start (temperature 1 mean stop = 100 packets) a loss of 100 packets is taken
    with probability 1/e, of 50 with e**-0.5; at the end (0.02) almost never; a route as
    good as the current one always."""
    sched = gk.new_sched(1.0, 0.02)
    sched[SCHED_BASE], sched[SCHED_STEP] = 0.0, 1e-3
    assert _share(sched, 100.0) == pytest.approx(np.exp(-1.0), abs=0.015)
    assert _share(sched, 50.0) == pytest.approx(np.exp(-0.5), abs=0.015)
    assert _share(sched, 0.0) == 1.0
    # iteration 500 of the chunk: progress 0.5, temperature 0.02 ** 0.5 (about 0.14)
    assert _share(sched, 10.0, it=500) == pytest.approx(np.exp(-10.0 / (100 * 0.02 ** 0.5)),
                                                         abs=0.015)
    sched[SCHED_BASE] = 1000.0  # progress 1 (and never past it)
    assert _share(sched, 100.0) == 0.0
    assert _share(sched, 100.0, it=5000) == 0.0


def test_without_a_schedule_the_rule_is_record_to_record():
    """Hot temperature 0: within ``min(threshold, accept_stops / stops)`` of the best:
    5% of 1000 packets with ``threshold`` 0.05, 1.5 / 10 of them with 0.5."""
    sched = gk.new_sched()
    assert _share(sched, 49.0, draws=10) == 1.0
    assert _share(sched, 51.0, draws=10) == 0.0
    assert _share(sched, 149.0, draws=10, threshold=0.5) == 1.0
    assert _share(sched, 151.0, draws=10, threshold=0.5) == 0.0


class Chunk(NamedTuple):
    """One ``ils_chunk`` call: its iterations, temperatures and progress at its first and
    last iteration."""

    iters: int
    hot: float
    cold: float
    first: float
    last: float


@pytest.fixture
def schedules(monkeypatch):
    """Every ``ils_chunk`` call's iteration count and schedule (hot, cold, progress at its
    first and last iteration), while the real kernel runs."""
    calls = []
    real = gk.ils_chunk

    def spy(*args):
        iters, sched = args[6], args[-1]
        first = sched[SCHED_BASE] * sched[SCHED_STEP]
        last = (sched[SCHED_BASE] + iters - 1) * sched[SCHED_STEP]
        calls.append(Chunk(iters, sched[SCHED_HOT], sched[SCHED_COLD], first, last))
        return real(*args)

    monkeypatch.setattr(gk, "ils_chunk", spy)
    return calls


def test_a_counted_search_cools_over_its_iterations(schedules):
    """With an iteration count the progress is the share of the iterations run: chunk after
    chunk it runs from 0 to 1 without a gap, the same in any chunking."""
    inst = generate(60, 1000, 1000, seed=4)
    ils_search.search(inst, Problem.TSP, 2500.0, 3, 700, None, None)
    assert schedules and all(c.hot == ils_search.ANNEAL_HOT and c.cold == ils_search.ANNEAL_COLD
                             for c in schedules)
    assert sum(c.iters for c in schedules) == 700
    assert schedules[0].first == 0.0 and schedules[-1].last == pytest.approx(699 / 700)
    for a, b in zip(schedules, schedules[1:], strict=False):
        assert b.first == pytest.approx(a.last + 1 / 700)


def test_a_timed_search_cools_by_the_clock(schedules):
    """With a time limit and no count, the progress is the share of the limit spent: from
    about 0 at the first chunk, rising, to about 1 at the last."""
    from dcr_opt.heuristics.ils import warm_up

    warm_up()  # compiled before the clock starts, as ``ils`` does
    inst = generate(60, 1000, 1000, seed=4)
    schedules.clear()
    ils_search.search(inst, Problem.TSP, 2500.0, 3, None, 1.0, None)
    firsts = [c.first for c in schedules]
    assert len(schedules) > 5 and firsts[0] < 0.05 and firsts == sorted(firsts)
    assert 0.8 < firsts[-1] <= 1.0 and schedules[-1].last < 1.3


@pytest.mark.parametrize("kw", [{"anneal": False}, {"stall": 1.0}])
def test_without_annealing_or_with_a_stall_stop_the_search_is_record_to_record(schedules, kw):
    """``anneal=False``, and a search with a stall stop, pass a schedule that is off."""
    inst = generate(60, 1000, 1000, seed=4)
    r = ils_search.search(inst, Problem.TSP, 2500.0, 3, 300, None, None, **kw)
    assert schedules and all(c.hot == 0.0 for c in schedules)
    assert route_value(inst, Problem.TSP, r.route) > 0


def test_the_exact_runs_warm_start_from_200_sensors_cools_over_its_time_share(schedules):
    """The default warm start from 200 sensors runs by its time share alone: annealing
    cools over that share (with a huge iteration count as its horizon it would stay hot)."""
    from dcr_opt.heuristics.ils import warm_up
    from dcr_opt.models.warm_start import resolve_warm_start

    warm_up()
    schedules.clear()
    inst = generate(200, 10_000, 10_000, seed=3)
    route, label = resolve_warm_start(inst, Problem.TSP, 40_000.0, "default", time_limit=10.0)
    assert route is not None and "a tenth of the time limit" in label
    assert schedules and all(c.hot == ils_search.ANNEAL_HOT for c in schedules)
    assert 0.8 < schedules[-1].first <= 1.0
