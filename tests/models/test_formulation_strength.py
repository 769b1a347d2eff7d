"""LP bounds of the five formulations against each other: theorems and observations.

As bounds on a maximisation, a stronger formulation has a *smaller* LP value. Theorems
(``docs/models.md`` has the arguments): ``LP(mcf) <= LP(scf)`` always, and
``LP(gsec) <= LP(mcf)`` for closed tours on symmetric distances, ``gsec`` being ``lazy``
with every violated GSEC added. Observed only (checked here on fixed random fields):
``LP(mtz-dl) <= LP(mtz)`` and ``LP(gsec) == LP(mcf)``.
"""

from __future__ import annotations

import pytest

from dcr_opt import Instance, generate, solve
from dcr_opt.models.lp_bounds import LP_BOUNDS

TOL = 1e-6


def _case(seed: int, open_path: bool) -> tuple[Instance, float]:
    base = generate(8 + seed % 5, 1000, 1000, seed=100 + seed, transmission_range=150)
    budget = 1200.0 + 150 * (seed % 4)
    if not open_path:
        return base, budget
    sensors = [(int(i), *base.xy[j], int(base.packets[j])) for j, i in enumerate(base.ids)
               if j > 0]
    return Instance.from_points("open", tuple(base.xy[0]), sensors, end=(900.0, 800.0),
                                transmission_range=150), budget + 600.0


def _gsec(inst: Instance, problem: str, budget: float, **settings) -> float:
    """``lazy``'s LP with every violated GSEC added (no incumbent: no fixing), the root
    cutting planes of the re-solve loop (``highs``)."""
    return solve(inst, problem, budget, "lazy", solver="highs", warm_start="none",
                 settings=settings or None).stats.root_bound


@pytest.mark.parametrize("problem", ["tsp", "csp"])
@pytest.mark.parametrize("seed", range(8))
def test_closed_tour_lp_orderings(seed, problem, monkeypatch):
    inst, budget = _case(seed, open_path=False)
    lp = {m: LP_BOUNDS[m](inst, problem, budget) for m in ("mtz", "mtz-dl", "scf", "mcf")}
    with_conflicts = _gsec(inst, problem, budget)
    gsec = _gsec(inst, problem, budget, conflict_rows=False)
    scale = TOL * max(1.0, lp["mtz"])
    assert lp["mcf"] <= lp["scf"] + scale  # theorem
    assert gsec <= lp["mcf"] + 1e-4 * max(1.0, lp["mcf"])  # theorem (closed, symmetric)
    assert with_conflicts <= gsec + 1e-4 * max(1.0, gsec)  # theorem (more rows)
    assert lp["mtz-dl"] <= lp["mtz"] + scale  # observed
    assert gsec == pytest.approx(lp["mcf"], rel=1e-4, abs=1e-4)  # observed


def test_the_conflict_rows_cut_some_of_the_cases():
    """Observed: on 4 of the 8 closed BC-TSP cases the conflict rows give ``lazy``
    a lower bound than LP(gsec) = LP(mcf)."""
    cut = 0
    for seed in range(8):
        inst, budget = _case(seed, open_path=False)
        mcf = LP_BOUNDS["mcf"](inst, "tsp", budget)
        cut += _gsec(inst, "tsp", budget) < mcf - 1e-3 * max(1.0, mcf)
    assert cut == 4


@pytest.mark.parametrize("seed", range(4))
def test_open_path_flow_ordering(seed):
    inst, budget = _case(seed, open_path=True)
    for problem in ("tsp", "csp"):
        assert (LP_BOUNDS["mcf"](inst, problem, budget)
                <= LP_BOUNDS["scf"](inst, problem, budget) + TOL * budget)


def test_the_flow_lps_bound_the_optimum(grid_cases, optimum):
    for inst, budget in grid_cases.values():
        for problem in ("tsp", "csp"):
            opt = optimum(inst, problem, budget)
            for m in ("scf", "mcf"):
                assert LP_BOUNDS[m](inst, problem, budget) >= opt - 1e-6
