"""The back-end protocol is the only contract: a back end registered from outside the package
(a fake that delegates to HiGHS and counts calls) runs every exact method unchanged."""

from __future__ import annotations

import pytest

from dcr_opt import Status, generate, registry, solve
from dcr_opt.models.backend import Backend, SeparatingBackend, SolverOptions

from .brute import brute_force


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
