"""The optional ``gurobi`` back end: registered only where gurobipy imports; in-tree cuts;
a model beyond the pip wheel's size-limited licence is a one-line error.

Its exactness against brute force runs in ``test_exact.py`` with every solver."""

from __future__ import annotations

import importlib.util

import pytest

from dcr_opt import Status, solve
from dcr_opt.cli import main
from dcr_opt.models.settings import ExactSettings
from dcr_opt.registry import solvers

HAVE = importlib.util.find_spec("gurobipy") is not None


def test_registered_exactly_when_gurobipy_imports():
    assert ("gurobi" in solvers()) == HAVE


@pytest.mark.skipif(not HAVE, reason="gurobipy is not installed")
def test_lazy_on_gurobi_separates_in_the_tree(grid_cases, optimum):
    inst, budget = grid_cases["n12-s1"]
    r = solve(inst, "csp", budget, "lazy", solver="gurobi", warm_start="none")
    assert r.status is Status.OPTIMAL and r.objective == optimum(inst, "csp", budget)
    assert r.stats.separation == "in the tree" and r.stats.mip_solves == 1


@pytest.mark.skipif(not HAVE, reason="gurobipy is not installed")
def test_lazy_stops_get_gurobis_branching_priority(grid_cases):
    from dcr_opt.models import lazy
    from dcr_opt.models.backend import SolverOptions
    from dcr_opt.models.gurobi_backend import GurobiBackend

    inst, budget = grid_cases["n12-s1"]
    m = lazy.build_model(inst, "csp", budget)
    b = GurobiBackend(m, SolverOptions())
    b.gm.update()
    priority = {v.parent_component().local_name: set() for v in b.columns.variables}
    for v, g in zip(b.columns.variables, b.gvars, strict=True):
        priority[v.parent_component().local_name].add(g.BranchPriority)
    assert priority["y"] == {ExactSettings().stop_priority} and priority["x"] == {0}


@pytest.mark.skipif(not HAVE, reason="gurobipy is not installed")
def test_a_model_beyond_the_licence_is_a_one_line_error(capsys):
    import gurobipy as gp

    try:  # a full licence solves it: then there is nothing to check
        env = gp.Env(empty=True)
        env.setParam("OutputFlag", 0)
        env.start()
        m = gp.Model(env=env)
        m.addVars(2500)
        m.optimize()
        pytest.skip("an unrestricted Gurobi licence is installed")
    except gp.GurobiError:
        pass
    code = main(["solve", "@thesis-large:1", "--budget", "40km", "--method", "mtz",
                 "--solver", "gurobi"])
    err = capsys.readouterr().err
    assert code == 2 and "size-limited" in err and len(err.strip().splitlines()) == 1
