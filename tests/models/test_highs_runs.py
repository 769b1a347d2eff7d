"""HiGHS objects run many times in one process (:mod:`dcr_opt.models.highs_runs`): the
priced root and the ``highs`` back end give each run its own seconds, and start whatever
thread scheduler an earlier HiGHS left."""

from __future__ import annotations

from collections.abc import Callable

import highspy
import numpy as np
import pytest

from dcr_opt import generate
from dcr_opt.models.backend import SolverOptions
from dcr_opt.models.core_lp import CoreLP
from dcr_opt.models.data import FormulationData
from dcr_opt.models.highs_runs import set_run_limit
from dcr_opt.solution import Problem

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

#: The runs' summed time before the run tested (each run of these LPs takes milliseconds,
#: so half of it is ample for one, even on a loaded machine).
SPENT_S = 0.4


def _spent(h, seconds: float, step) -> None:
    """Run ``step`` until ``h`` has spent ``seconds`` in its runs (bounded)."""
    for _ in range(200_000):
        if h.getRunTime() > seconds:
            return
        step()
    pytest.skip("HiGHS ran too fast to pass the limit")


def _lp() -> tuple[highspy.Highs, Callable[[], None]]:
    """A small LP and a step that re-solves it with new costs."""
    rng = np.random.default_rng(0)
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    n = 200
    for _ in range(n):
        h.addVar(0.0, 1.0)
    for _ in range(150):
        idx = rng.choice(n, 25, replace=False).astype(np.int32)
        h.addRow(-highspy.kHighsInf, 4.0, 25, idx, rng.random(25))
    cols = np.arange(n, dtype=np.int32)

    def step() -> None:
        h.changeColsCost(n, cols, -rng.random(n))
        h.run()

    return h, step


def test_highs_counts_its_limit_over_every_run():
    """The reason for the module: a limit below the runs' sum stops the next run at once;
    the same seconds counted from that sum do not."""
    h, step = _lp()
    _spent(h, SPENT_S, step)
    h.setOptionValue("time_limit", SPENT_S)
    step()
    assert h.getModelStatus() == highspy.HighsModelStatus.kTimeLimit
    set_run_limit(h, 30.0)
    step()
    assert h.getModelStatus() == highspy.HighsModelStatus.kOptimal


def test_the_priced_root_lp_solves_after_its_runs_pass_the_seconds_left():
    inst = generate(60, 1000, 1000, seed=2)
    lp = CoreLP(FormulationData(inst, Problem.parse("tsp"), 2500.0), 3, None, True, False)

    def step() -> None:
        lp.h.clearSolver()  # a re-solve from scratch, as after many cut rounds
        assert lp.solve(None)

    _spent(lp.h, SPENT_S, step)
    assert lp.solve(SPENT_S / 2)  # a re-solve of an optimal LP takes far less


def test_the_highs_back_end_solves_after_its_runs_pass_the_seconds_left():
    import pyomo.environ as pyo

    from dcr_opt.models.highs_backend import HighsBackend

    m = pyo.ConcreteModel()
    m.x = pyo.Var(range(40), bounds=(0, 1))
    m.obj = pyo.Objective(expr=sum((i % 7 + 1) * m.x[i] for i in range(40)),
                          sense=pyo.maximize)
    m.cap = pyo.Constraint(expr=sum((i % 5 + 1) * m.x[i] for i in range(40)) <= 30)
    backend = HighsBackend(m, SolverOptions())

    def step() -> None:
        backend.reset()
        assert backend.solve_lp(None)[0] is not None

    _spent(backend._h, SPENT_S, step)
    backend.reset()
    objective, values = backend.solve_lp(SPENT_S / 2)
    assert objective is not None and values is not None


def test_the_priced_root_runs_after_a_highs_with_other_threads():
    """An earlier HiGHS with its default thread count (cvxpy's, a user's) fixed the
    process's scheduler, and the priced root's one-thread LP then failed at its first
    solve: no priced root at all."""
    from dcr_opt.models.priced_root import priced_root

    highspy.Highs.resetGlobalScheduler(True)  # as in a fresh process
    h, step = _lp()
    h.setOptionValue("threads", 2)
    step()
    assert h.getModelStatus() == highspy.HighsModelStatus.kOptimal
    inst = generate(40, 1000, 1000, seed=3)
    pr = priced_root(FormulationData(inst, Problem.parse("tsp"), 2000.0), 0, None)
    assert pr is not None and pr.priced_out
