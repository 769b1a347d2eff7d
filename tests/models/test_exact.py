"""Exact formulations against brute force, bounds, limits, warm starts, solver errors."""

import pytest

from dcr_opt import Instance, Status, evaluate, generate, solve
from dcr_opt.cli import main
from dcr_opt.errors import DcrError, SolverUnavailableError
from dcr_opt.models.lp_bounds import LP_BOUNDS

from ..conftest import GRID_CASES, OPTIONAL_SOLVERS

METHODS = ["mtz", "mtz-dl", "lazy", "scf", "mcf"]
OPEN_SOLVERS = ["highs", "cbc", "scip"]
SOLVERS = [*OPEN_SOLVERS, *OPTIONAL_SOLVERS]


@pytest.mark.parametrize("warm", [None, "greedy2"])
@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("problem", ["tsp", "csp"])
@pytest.mark.parametrize("case", GRID_CASES)
def test_exact_reaches_brute_force_optimum(grid_cases, optimum, case, problem, method, solver,
                                           warm):
    inst, budget = grid_cases[case]
    opt = optimum(inst, problem, budget)
    kwargs = {"warm_start": warm or "none"}
    r = solve(inst, problem, budget, method, solver=solver, time_limit=120, **kwargs)
    assert r.status is Status.OPTIMAL, r.summary()
    assert r.objective == opt
    assert r.bound is not None and r.bound >= opt and r.gap == 0.0
    assert r.solver == solver
    assert evaluate(inst, problem, budget, r.route).objective == opt  # the route, rechecked


@pytest.mark.parametrize("method", METHODS)
def test_root_lp_bound_matches_cvxpy(grid_cases, optimum, method):
    for name in ("n12-s0", "n12-path"):
        inst, budget = grid_cases[name]
        for problem in ("tsp", "csp"):
            r = solve(inst, problem, budget, method, time_limit=60)
            assert r.stats.root_lp_bound == pytest.approx(
                LP_BOUNDS[method](inst, problem, budget), rel=1e-6, abs=1e-6)
            assert r.stats.root_lp_bound >= optimum(inst, problem, budget) - 1e-6


def test_lazy_root_cuts_tighten_the_bound(grid_cases):
    inst, budget = grid_cases["n12-s0"]
    r = solve(inst, "tsp", budget, "lazy", time_limit=60)
    assert r.stats.root_bound <= r.stats.root_lp_bound + 1e-9
    assert r.stats.cuts > 0 and r.stats.rounds > 0


@pytest.mark.parametrize("solver", OPEN_SOLVERS)  # 100 sensors: beyond gurobi's pip licence
def test_time_limited_run_returns_incumbent_and_valid_bound(solver):
    inst = generate(100, 10_000, 10_000, seed=3)
    heuristic = solve(inst, "tsp", 40_000.0, "greedy2")
    r = solve(inst, "tsp", 40_000.0, "mtz", solver=solver, time_limit=3, warm_start="greedy2")
    assert r.status in (Status.TIME_LIMIT, Status.OPTIMAL)
    assert r.objective >= heuristic.objective  # never worse than its warm start
    assert r.bound is not None and r.bound >= r.objective
    # the trace: times in order, routes never worse, bounds never looser, ending at the
    # result's own route and bound; the first route came when the warm start did
    trace = r.stats.trace
    times = [t for t, _, _ in trace]
    routes = [p for _, p, _ in trace if p is not None]
    bounds = [b for _, _, b in trace if b is not None]
    assert times == sorted(times) and routes == sorted(routes)
    assert bounds == sorted(bounds, reverse=True)
    assert routes[-1] == r.objective and bounds[-1] == r.bound
    assert 0 <= r.stats.time_to_first_s <= r.stats.time_to_best_s <= r.runtime_s


def test_warm_start_given_as_route_and_never_worse(grid_cases):
    inst, budget = grid_cases["n12-s1"]
    start = solve(inst, "csp", budget, "greedy1")
    r = solve(inst, "csp", budget, "lazy", warm_start=start.solution, time_limit=30)
    assert r.objective >= start.objective and r.stats.warm_start_objective == start.objective


def test_invalid_warm_start_is_refused(grid_cases):
    inst, budget = grid_cases["n12-s1"]
    with pytest.raises(DcrError, match="repeats"):
        solve(inst, "tsp", budget, "lazy", warm_start=(0, 1, 1, 0))
    with pytest.raises(DcrError, match="heuristic"):
        solve(inst, "tsp", budget, "lazy", warm_start="mtz")


@pytest.mark.parametrize("method", METHODS)
def test_infeasible_start_end_pair(method):
    inst = Instance.from_points("far", (0, 0), [(1, 1, 1, 5)], end=(100, 0))
    r = solve(inst, "tsp", 50.0, method)
    assert r.status is Status.INFEASIBLE and r.route is None


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("solver", SOLVERS)
def test_budget_too_small_gives_empty_tour(method, solver):
    inst = generate(8, 1000, 1000, seed=2)
    r = solve(inst, "tsp", 10.0, method, solver=solver)
    assert r.status is Status.OPTIMAL and r.route == (0, 0) and r.objective == 0


def test_single_sensor_tour_uses_depot_edge_twice():
    inst = Instance.from_points("one", (0, 0), [(1, 3, 4, 10), (2, 30, 40, 99)])
    for method in METHODS:
        r = solve(inst, "tsp", 10.0, method)
        assert r.route == (0, 1, 0) and r.objective == 10 and r.status is Status.OPTIMAL


def test_missing_solver_is_a_clear_error(grid_cases, monkeypatch, capsys):
    monkeypatch.setenv("DCR_OPT_CBC", "/nonexistent/cbc")
    inst, budget = grid_cases["n12-s0"]
    with pytest.raises(SolverUnavailableError, match="cbc"):
        solve(inst, "tsp", budget, "lazy", solver="cbc")
    code = main(["solve", "@example", "--method", "lazy", "--solver", "cbc"])
    err = capsys.readouterr().err
    assert code == 2 and "not available" in err and len(err.strip().splitlines()) == 1
    with pytest.raises(DcrError, match="unknown solver"):
        solve(inst, "tsp", budget, "lazy", solver="no-such-solver")


def test_cli_csp_lazy_json(capsys):
    import json

    code = main(["solve", "@example", "--problem", "csp", "--budget", "2kWh", "--method", "lazy",
                 "--solver", "highs", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["validated"] and d["bound"] is not None and d["status"] == "optimal"
    assert d["objective"] <= d["bound"]


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_reduced_cost_fixing_keeps_the_optimum(grid_cases, optimum, problem):
    fixed = 0
    for inst, budget in grid_cases.values():
        # the re-solve loop's fixing, on every edge (the priced root leaves it little)
        r = solve(inst, problem, budget, "lazy", solver="highs", time_limit=120,
                  warm_start="ils", settings={"priced_root": False})
        assert r.status is Status.OPTIMAL and r.objective == optimum(inst, problem, budget)
        fixed += r.stats.fixed_by_reduced_cost
    assert fixed > 0  # the fixing ran, and the optimum survived it


def test_gsec_rows_are_sparse_and_cut_off_subtours(grid_cases):
    import pyomo.environ as pyo
    from pyomo.core.expr.visitor import identify_variables

    from dcr_opt.models import lazy

    inst, budget = grid_cases["n12-s0"]
    m = lazy.build_model(inst, "tsp", budget)
    a, b, c = list(m.V)[:3]
    assert {(a, b), (b, c), (a, c)} <= set(m.E)
    small = lazy.add_gsec(m, frozenset({a, b, c}), a)
    assert len(list(identify_variables(small.body))) <= 5  # 3 inner edges, y_b, y_c
    big = lazy.add_gsec(m, frozenset(m.V), a)
    # All sensors: the cut form x(delta(S)) >= 2 y_a (depot edges and y_a) is the sparser.
    assert len(list(identify_variables(big.body))) <= len(m.V) + 1
    # The integer subtour a-b-c-a, depot unused, violates both rows.
    for v in m.component_data_objects(pyo.Var):
        v.set_value(0)
    for e in ((a, b), (b, c), (a, c)):
        m.x[min(e), max(e)].set_value(1)
    for v in (a, b, c):
        m.y[v].set_value(1)
    for row in (small, big):
        lo, up, body = row.lower, row.upper, pyo.value(row.body)
        assert (lo is not None and body < pyo.value(lo)) or (up is not None
                                                              and body > pyo.value(up))


@pytest.mark.parametrize("solver,banner", [("highs", "HiGHS"), ("cbc", "CBC"),
                                           ("scip", "SCIP Status")])
def test_verbose_log_goes_to_stderr_without_hanging(tmp_path, solver, banner):
    """The solver's log never reaches standard output (where --json writes)."""
    import json
    import subprocess
    import sys

    err = tmp_path / "log.txt"
    with open(err, "w") as fh:
        proc = subprocess.run([sys.executable, "-m", "dcr_opt.cli", "solve", "@example",
                               "--budget", "60Wh", "--method", "lazy", "--solver", solver,
                               "--verbose", "--json"],
                              stdout=subprocess.PIPE, stderr=fh, text=True, timeout=120)
    assert proc.returncode == 0 and json.loads(proc.stdout)["status"] == "optimal"
    assert banner in err.read_text()


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_no_heuristic_beats_a_proved_optimum_on_the_grid(grid_cases, optimum, problem):
    """Every method of the test grid on every case: a proof is never below a route."""
    from dcr_opt.registry import methods

    for name, (inst, budget) in grid_cases.items():
        opt = optimum(inst, problem, budget)
        for spec in methods().values():
            if spec.kind == "heuristic":
                r = solve(inst, problem, budget, spec.name)
                assert r.objective <= opt, (name, spec.name)


@pytest.mark.parametrize("method", ["mtz", "lazy"])
def test_the_empty_tour_as_warm_start(grid_cases, optimum, method):
    """The empty closed tour (start, start) is a valid warm start; ``lazy`` looked up the
    edge start-start for it and raised KeyError."""
    inst, budget = grid_cases["n12-s0"]
    r = solve(inst, "tsp", budget, method, solver="highs",
              warm_start=inst.to_ids([inst.start, inst.end]))
    assert r.status is Status.OPTIMAL and r.objective == optimum(inst, "tsp", budget)
