"""The back-end protocol is the only contract: a back end registered from outside the package
(a fake that delegates to HiGHS and counts calls) runs every exact method unchanged."""

from __future__ import annotations

import time

import pytest

from dcr_opt import Status, generate, registry, solve
from dcr_opt.models.backend import Backend, SeparatingBackend, SolverOptions

from ..brute import brute_force


class CountingBackend:
    """Delegates every operation to the HiGHS back end and counts them."""

    name = "counting"

    def __init__(self, model, options: SolverOptions) -> None:
        from dcr_opt.models.highs_backend import HighsBackend

        self.inner = HighsBackend(model, options)
        self.calls: dict[str, int] = {}
        CountingBackend.last = self

    def _count(self, op: str) -> None:
        self.calls[op] = self.calls.get(op, 0) + 1

    def add_rows(self, rows):
        self._count("add_rows")
        self.inner.add_rows(rows)

    def solve_lp(self, time_limit=None):
        self._count("solve_lp")
        return self.inner.solve_lp(time_limit)

    def reduced_costs(self):
        self._count("reduced_costs")
        return self.inner.reduced_costs()

    def fix_to_zero(self, variables):
        self._count("fix_to_zero")
        self.inner.fix_to_zero(variables)

    def solve_mip(self, time_limit, warm_start, stop_when=None, min_time=0.0):
        self._count("solve_mip")
        return self.inner.solve_mip(time_limit, warm_start, stop_when, min_time)

    def reset(self):
        self._count("reset")
        self.inner.reset()


@pytest.fixture
def counting_solver(monkeypatch):
    monkeypatch.setitem(registry._SOLVERS, "counting", None)  # restored after the test
    registry._SOLVERS.pop("counting")
    registry.register_solver("counting", probe=lambda: None,
                             summary="test back end delegating to HiGHS")(CountingBackend)
    return "counting"


@pytest.mark.parametrize("method", ["mtz", "mtz-dl", "lazy"])
@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_a_backend_from_outside_the_package_runs_every_formulation(counting_solver, method,
                                                                   problem):
    inst = generate(12, 1000, 1000, seed=1, transmission_range=150)
    r = solve(inst, problem, 1800.0, method, solver=counting_solver, warm_start="none")
    assert r.status is Status.OPTIMAL and r.solver == "counting"
    assert r.objective == brute_force(inst, problem, 1800.0)
    backend = CountingBackend.last
    assert isinstance(backend, Backend)  # it satisfies the protocol
    assert backend.calls["solve_lp"] >= 1 and backend.calls["solve_mip"] >= 1


def test_the_shipped_backends_satisfy_the_protocol():
    from dcr_opt.models import lazy
    from dcr_opt.models.cbc_backend import CbcBackend
    from dcr_opt.models.highs_backend import HighsBackend
    from dcr_opt.models.scip_backend import ScipBackend

    inst = generate(6, 1000, 1000, seed=1)
    m = lazy.build_model(inst, "tsp", 1500.0)
    for cls in (HighsBackend, CbcBackend):
        assert isinstance(cls(m, SolverOptions()), Backend)
        assert not isinstance(cls(m, SolverOptions()), SeparatingBackend)
    assert isinstance(ScipBackend(m, SolverOptions()), SeparatingBackend)


def test_a_solver_name_is_registered_once():
    with pytest.raises(ValueError, match="already registered"):
        registry.register_solver("highs", probe=lambda: None, summary="again")(object)


def _translating_backends():
    """The back ends that compile the Pyomo model themselves (``cbc`` goes through Pyomo's
    own CBC interface)."""
    import importlib.util

    from dcr_opt.models.highs_backend import HighsBackend
    from dcr_opt.models.scip_backend import ScipBackend

    classes = [HighsBackend, ScipBackend]
    if importlib.util.find_spec("gurobipy") is not None:
        from dcr_opt.models.gurobi_backend import GurobiBackend

        classes.append(GurobiBackend)
    return classes


@pytest.mark.parametrize("cls", _translating_backends(), ids=lambda c: c.name)
def test_a_fixed_variable_is_a_constant_in_rows_and_in_later_cuts(cls):
    """The translating back ends compile the model (a fixed variable is a constant, not a
    column); a row added later that names it, or a variable no row had, still counts."""
    import pyomo.environ as pyo

    m = pyo.ConcreteModel()
    m.x = pyo.Var(range(3), domain=pyo.Binary)
    m.y = pyo.Var(domain=pyo.Binary)
    m.w = pyo.Var(domain=pyo.Binary)  # in the objective only, until the cut
    m.z = pyo.Var(domain=pyo.Binary)  # in nothing, until the cut
    m.y.fix(1)
    m.obj = pyo.Objective(expr=sum(m.x.values()) + 2 * m.y + m.w, sense=pyo.maximize)
    m.pair = pyo.Constraint(expr=m.x[0] + m.x[1] + m.y <= 2)
    backend = cls(m, SolverOptions())
    first = backend.solve_mip(None, warm_start=False)
    assert round(first.objective) == 5 and first.value(m.y) == 1.0  # x0 or x1, x2, y, w
    m.cut = pyo.Constraint(expr=m.x[2] + m.w + m.y + m.z <= 2)
    backend.reset()
    backend.add_rows([m.cut])
    second = backend.solve_mip(None, warm_start=False)
    assert round(second.objective) == 4, second  # x2 and w no longer both
    assert second.value(m.x[2]) + second.value(m.w) == pytest.approx(1.0)
    assert second.value(m.z) == pytest.approx(0.0) and second.value(m.y) == 1.0
    every = [m.x[0], m.x[1], m.x[2], m.y, m.w, m.z]
    assert list(second.value.array(every)) == [second.value(v) for v in every]


def test_columns_read_a_list_of_variables_as_one_value_at_a_time_does():
    """``Columns.values(...).array(vs)`` (how a separation round reads every edge) agrees
    with reading each variable: a fixed one is its value, one in no row 0, and positions
    kept for a list are recomputed once a column is added."""
    import pyomo.environ as pyo

    from dcr_opt.models.linear import Columns, values_of

    m = pyo.ConcreteModel()
    m.x = pyo.Var(range(4), domain=pyo.Binary)
    m.x[1].fix(1)
    cols = Columns()
    for i in (3, 0):
        cols.add(m.x[i])
    every = [m.x[i] for i in range(4)]
    val = cols.values([0.25, 0.75])  # x3, x0
    assert list(val.array(every)) == [0.75, 1.0, 0.0, 0.25] == [val(v) for v in every]
    assert cols.add(m.x[2]) == 2
    assert val(m.x[2]) == 0.0 and val.array(every)[2] == 0.0  # read before x2 had one
    val = cols.values([0.25, 0.75, 0.5])
    assert list(val.array(every)) == [0.75, 1.0, 0.5, 0.25] == [val(v) for v in every]
    assert list(values_of(lambda v: 2.0, every)) == [2.0] * 4  # a plain ValueOf
    for _ in range(20):  # new lists every time: the kept positions stay few
        val.array(list(every))
    assert len(cols._lists) <= 8


class SlowMipBackend(CountingBackend):
    """HiGHS, but every MIP solve returns 1.5 s after its time limit (as HiGHS's root node
    did on rd400-gen3: 77 s against a limit of 35 s)."""

    name = "slow-mip"

    def solve_mip(self, time_limit, warm_start, stop_when=None, min_time=0.0):
        began = time.perf_counter()
        out = self.inner.solve_mip(time_limit, warm_start, stop_when, min_time)
        time.sleep(max(0.0, began + time_limit + 1.5 - time.perf_counter()))
        return out


def test_a_solver_that_overruns_its_time_limit_is_named_in_the_notes(monkeypatch):
    monkeypatch.setitem(registry._SOLVERS, "slow-mip", None)
    registry._SOLVERS.pop("slow-mip")
    registry.register_solver("slow-mip", probe=lambda: None,
                             summary="test back end overrunning its limit")(SlowMipBackend)
    inst = generate(12, 1000, 1000, seed=1, transmission_range=150)
    r = solve(inst, "tsp", 1800.0, "lazy", solver="slow-mip", warm_start="none", time_limit=3)
    assert r.runtime_s > 4.2
    over = [n for n in r.notes if "the slow-mip MIP ran" in n]
    assert over and "over): it did not stop at its limit" in over[0], r.notes
    fine = solve(inst, "tsp", 1800.0, "lazy", solver="highs", warm_start="none", time_limit=3)
    assert not any("against a time limit" in n for n in fine.notes), fine.notes
