"""The ``scip`` back end: cuts separated in its own tree, failures and Ctrl-C reported.

Its exactness against brute force (closed and open tours, co-located points, both problems,
warm start on and off) is in ``test_exact.py`` and ``test_exact_trust.py``, which run every
solver.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import time

import pytest

from dcr_opt import Status, solve
from dcr_opt.cli import main


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_lazy_on_scip_separates_in_the_tree(grid_cases, optimum, problem):
    inst, budget = grid_cases["n12-s0"]
    r = solve(inst, problem, budget, "lazy", solver="scip", warm_start="none")
    assert r.status is Status.OPTIMAL and r.objective == optimum(inst, problem, budget)
    assert r.stats.separation == "in the tree"
    assert r.stats.mip_solves == 1 and r.stats.rounds == 0  # no driver loop
    assert r.stats.cuts > 0  # the handler separated cuts
    loop = solve(inst, problem, budget, "lazy", solver="highs", warm_start="none")
    assert loop.stats.separation == "re-solve loop" and loop.objective == r.objective
    assert solve(inst, problem, budget, "mtz", solver="scip").stats.separation is None


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_the_handlers_rows_are_cuts_of_scips_pool_not_constraints(
        monkeypatch, grid_cases, optimum, problem):
    # As constraints, SCIP's linear and knapsack handlers propagated and separated every
    # GSEC at every node (pr107-gen3: 228 s against 137 s as pool cuts).
    from dcr_opt.models import scip_handler, scip_translation

    constraints, cuts = [], []
    real_row, real_cut = scip_translation.Translation.add_row, scip_handler.GsecHandler._pool_cut

    def add_row(self, c, **kw):
        constraints.append(kw)
        return real_row(self, c, **kw)

    def pool_cut(self, c, row, cuts_off):
        cuts.append(cuts_off)
        return real_cut(self, c, row, cuts_off)

    monkeypatch.setattr(scip_translation.Translation, "add_row", add_row)
    monkeypatch.setattr(scip_handler.GsecHandler, "_pool_cut", pool_cut)
    inst, budget = grid_cases["n12-s0"]
    r = solve(inst, problem, budget, "lazy", solver="scip", warm_start="none")
    assert r.status is Status.OPTIMAL and r.objective == optimum(inst, problem, budget)
    assert any(cuts) and r.stats.cuts == len(cuts)  # every row the handler found
    assert not [kw for kw in constraints if kw.get("removable")]  # none as a constraint


def test_a_failing_callback_is_an_error_not_a_proof(monkeypatch, grid_cases):
    from dcr_opt.models import in_tree

    real = in_tree.separation

    def broken(run):
        def violated(val):
            raise RuntimeError("separation exploded")

        return dataclasses.replace(real(run), violated=violated)

    monkeypatch.setattr(in_tree, "separation", broken)
    inst, budget = grid_cases["n12-s1"]
    r = solve(inst, "tsp", budget, "lazy", solver="scip", warm_start="none")
    assert r.status is not Status.OPTIMAL
    assert any("separation exploded" in n for n in r.notes)


def test_the_primal_heuristic_offers_only_validated_better_routes(grid_cases, optimum):
    inst, budget = grid_cases["n12-path"]
    start = solve(inst, "tsp", budget, "greedy1")
    r = solve(inst, "tsp", budget, "lazy", solver="scip", warm_start=start.solution)
    assert r.status is Status.OPTIMAL and r.objective == optimum(inst, "tsp", budget)
    assert r.objective >= start.objective


def test_the_primal_heuristic_repairs_each_lp_rounding_once(monkeypatch):
    """The repair is deterministic: a rounding seen before is not repaired again (on this
    instance the separation rounds meet the same rounding several times: 10 roundings, 5
    of them new, when this test was written)."""
    import dcr_opt.models.driver as driver
    from dcr_opt import generate
    from dcr_opt.models import exact_run

    rounded, repaired = [], []
    real_round, real_repair = exact_run.lp_route, driver.route_repair()

    def lp_route(run, val):
        route = real_round(run, val)
        rounded.append(None if route is None else tuple(route))
        return route

    def repair(instance, problem, budget, route):
        repaired.append(None if route is None else tuple(route))
        return real_repair(instance, problem, budget, route)

    monkeypatch.setattr(exact_run, "lp_route", lp_route)
    monkeypatch.setattr(driver, "route_repair", lambda: repair)
    r = solve(generate(20, 1000, 1000, seed=1), "tsp", 2500, "lazy", solver="scip",
              warm_start="none")
    assert r.status is Status.OPTIMAL
    seen = [t for t in rounded if t is not None]
    assert len(seen) > len(set(seen))  # roundings repeat ...
    from_rounding = [t for t in repaired if t in set(seen)]
    assert from_rounding and len(from_rounding) == len(set(from_rounding))  # ... repairs not


def test_a_route_that_scip_has_fixed_out_is_not_offered(monkeypatch, grid_cases):
    """kroB150-gen2: the LP-rounding route used an edge SCIP had fixed to 0, setSolVal
    failed ("error in input data") and the run ended at 168 s of 300 with 0 nodes. Such a
    route is no solution of SCIP's presolved problem: it is skipped, and the solve goes on."""
    from dcr_opt.models import in_tree, scip_backend

    inst, budget = grid_cases["n12-s0"]
    route = list(solve(inst, "tsp", budget, "greedy2").solution.route)
    first = tuple(sorted(route[:2]))
    offered = []
    real = in_tree.separation

    def offering(run):
        def primal(val):  # offers `route` every time, as if it were better
            run.form.set_start(run.model, route)
            offered.append(1)
            return True

        return dataclasses.replace(real(run), primal=primal)

    shipped = scip_backend.ScipBackend.set_separation

    def set_separation(self, separation):
        shipped(self, separation)  # the route's first edge fixed to 0 before presolve
        self.translation.scip.chgVarUb(self.translation.var(self.model.x[first]), 0.0)

    monkeypatch.setattr(in_tree, "separation", offering)
    monkeypatch.setattr(scip_backend.ScipBackend, "set_separation", set_separation)
    r = solve(inst, "tsp", budget, "lazy", solver="scip", warm_start="none")
    assert offered
    assert not any("callback failed" in n for n in r.notes), r.notes
    assert r.status is Status.OPTIMAL  # for SCIP's problem, which the test restricted


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_scip_branches_on_a_fractional_stop_before_an_edge(monkeypatch, grid_cases, optimum,
                                                          problem):
    """``lazy``'s ``branch_priority`` suffix reaches SCIP: at every branching, the
    candidates of top priority SCIP hands a branching rule are stops ``y``, also where
    fractional edges are candidates too (without the priority those are top as well)."""
    from pyscipopt import SCIP_PARAMSETTING, SCIP_RESULT, Branchrule

    from dcr_opt.models import scip_backend

    seen = []

    class Spy(Branchrule):  # runs first, records the candidates, leaves the choice to SCIP
        def __init__(self, names):
            self.names = names

        def branchexeclp(self, allowaddcons):
            cands, _, _, n, top, _ = self.model.getLPBranchCands()
            kinds = [self.names[c.name.removeprefix("t_")] for c in cands[:n]]
            seen.append((set(kinds[:top]), set(kinds)))
            return {"result": SCIP_RESULT.DIDNOTRUN}

        def branchexecps(self, allowaddcons):  # a pseudo solution: left to SCIP as well
            return {"result": SCIP_RESULT.DIDNOTRUN}

    shipped = scip_backend.ScipBackend.set_separation

    def set_separation(self, separation):
        shipped(self, separation)
        tr = self.translation
        s = tr.scip  # no presolve, heuristics or root cuts: the tree must branch
        s.setPresolve(SCIP_PARAMSETTING.OFF)
        s.setHeuristics(SCIP_PARAMSETTING.OFF)
        s.setParam("separating/maxroundsroot", 0)
        names = {var.name: v.parent_component().local_name
                 for v, var in zip(tr.vars.variables, tr.columns, strict=True)}
        s.includeBranchrule(Spy(names), "spy", "records the candidates", priority=10**6,
                            maxdepth=-1, maxbounddist=1.0)

    monkeypatch.setattr(scip_backend.ScipBackend, "set_separation", set_separation)
    inst, budget = grid_cases["n12-s0"]
    r = solve(inst, problem, budget, "lazy", solver="scip", warm_start="none")
    assert r.status is Status.OPTIMAL and r.objective == optimum(inst, problem, budget)
    assert any("x" in every for _, every in seen)  # edges were candidates
    assert seen and all(top == {"y"} for top, every in seen if "y" in every)


def test_methods_lists_where_each_solver_separates(capsys):
    assert main(["methods"]) == 0
    out = capsys.readouterr().out
    scip = out[out.index("  scip"):]
    assert "separated in its branch-and-cut tree" in scip.splitlines()[1]
    highs = out[out.index("  highs"):]
    assert "re-solve loop" in highs.splitlines()[1]


@pytest.mark.slow
def test_ctrl_c_during_a_scip_solve_stops_the_process(tmp_path):
    """A real process: SIGINT while SCIP branches ends it with exit code 130. (From the
    40 km warm start lazy now proves this field within seconds; without a warm start at
    60 km it branches for longer.)"""
    cmd = [sys.executable, "-m", "dcr_opt.cli", "solve", "@thesis-large:1", "--budget", "60km",
           "--method", "lazy", "--solver", "scip", "--time-limit", "300", "--warm-start",
           "none", "--verbose"]
    err = open(tmp_path / "err.txt", "w+")  # noqa: SIM115
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:  # the MIP's node log (the first is the LP's)
            time.sleep(0.5)
            err.seek(0)
            if err.read().count("time | node") >= 2 or proc.poll() is not None:
                break
        assert proc.poll() is None, "the solve ended before it could be interrupted"
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    err.seek(0)
    assert proc.returncode == 130, err.read()[-2000:]
    assert "interrupted" in err.read()


def _scip(model):
    """The ``scip`` back end of a built model (its translation made, nothing solved)."""
    from dcr_opt.models.backend import SolverOptions
    from dcr_opt.models.scip_backend import ScipBackend

    return ScipBackend(model, SolverOptions())


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_the_logical_rows_stay_out_of_scips_first_lp(grid_cases, problem):
    """``lazy`` marks its logical rows ``x[e] <= y[v]`` (suffix ``lazy_row``); SCIP gets
    exactly those outside its first LP, and every other row in it."""
    import pyomo.environ as pyo

    from dcr_opt.models import lazy

    inst, budget = grid_cases["n12-s0"]
    m = lazy.build_model(inst, problem, budget)
    scip = _scip(m).translation.scip
    outside = [c for c in scip.getConss() if not c.isInitial()]
    assert len(outside) == 2 * len(m.SE) > 0
    assert all(c.isRemovable() for c in outside)
    others = [c for c in m.component_data_objects(pyo.Constraint, active=True)
              if c.parent_component().local_name not in ("logical_i", "logical_j")]
    assert len(scip.getConss()) - len(outside) == len(others)


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_scips_lp_relaxation_holds_the_lazy_logical_rows(problem):
    """SCIP's LP relaxation (the driver's ``root_lp_bound``) with the logical rows outside
    the first LP is still the LP of every row (cvxpy's statement), on a field where leaving
    the rows out gives a higher value."""
    from dcr_opt import generate
    from dcr_opt.models import lazy
    from dcr_opt.models.lp_bounds import lazy_lp_bound

    inst, budget = generate(12, 1000, 1000, seed=5, transmission_range=150), 2500.0
    every_row = lazy_lp_bound(inst, problem, budget)
    m = lazy.build_model(inst, problem, budget)
    assert _scip(m).solve_lp()[0] == pytest.approx(every_row, abs=1e-6)
    m.logical_i.deactivate()
    m.logical_j.deactivate()
    assert _scip(m).solve_lp()[0] > every_row + 0.05  # the rows bind here


def test_in_tree_separation_searches_best_bound_first(grid_cases):
    """With the formulation's separation SCIP selects the node with the best bound and does
    not plunge (``ExactSettings.best_bound_first``); without it SCIP's defaults stay."""
    from dcr_opt.models import lazy
    from dcr_opt.models.backend import Separation

    inst, budget = grid_cases["n12-s0"]
    plain = _scip(lazy.build_model(inst, "tsp", budget)).translation.scip
    assert plain.getParam("nodeselection/bfs/stdpriority") < plain.getParam(
        "nodeselection/estimate/stdpriority")
    backend = _scip(lazy.build_model(inst, "tsp", budget))
    backend.set_separation(Separation(fractional=lambda val: [], integral=lambda val: [],
                                      violated=lambda val: False, primal=lambda val: False))
    s = backend.translation.scip
    assert s.getParam("nodeselection/bfs/stdpriority") > max(
        s.getParam(f"nodeselection/{rule}/stdpriority")
        for rule in ("estimate", "hybridestim", "dfs", "restartdfs", "breadthfirst", "uct"))
    assert s.getParam("nodeselection/bfs/maxplungedepth") == 0


def _propagator_calls(backend, name, path):
    """How often SCIP ran propagator ``name`` in ``backend``'s last solve (its statistics)."""
    backend.translation.scip.writeStatistics(str(path))
    text = path.read_text()
    table = text[text.index("Propagators"):text.index("Propagator Timings")]
    line = next(ln for ln in table.splitlines() if ln.split(":")[0].strip() == name)
    return int(line.split(":")[1].split()[0])


def test_the_handlers_constraint_locks_every_variable_both_ways(grid_cases):
    """With in-tree separation the handler owns one constraint whose locks cover every
    column in both directions (a GSEC can be violated by moving any of them either way),
    so SCIP's dual reductions stay valid."""
    from pyscipopt import SCIP_PARAMSETTING

    from dcr_opt.models import lazy
    from dcr_opt.models.backend import Separation

    inst, budget = grid_cases["n12-s0"]
    m = lazy.build_model(inst, "csp", budget)

    def locks(separating):
        backend = _scip(m)
        if separating:
            backend.set_separation(Separation(fractional=lambda val: [],
                                              integral=lambda val: [],
                                              violated=lambda val: False))
        s = backend.translation.scip
        s.setPresolve(SCIP_PARAMSETTING.OFF)
        s.presolve()  # transformed: SCIP counts locks there
        return s, [(v.getNLocksDown(), v.getNLocksUp())
                   for v in backend.translation.columns]

    _, plain = locks(False)
    s, separating = locks(True)
    # SCIP calls conslock for the original and the transformed constraint: more locks,
    # in both directions, on every column
    assert len(separating) == len(plain) > 0
    assert all(d > pd and u > pu for (d, u), (pd, pu) in zip(separating, plain, strict=True))
    assert s.getParam("misc/allowweakdualreds") and s.getParam("misc/allowstrongdualreds")


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_scip_fixes_by_reduced_cost_in_the_tree(monkeypatch, tmp_path, grid_cases, optimum,
                                                problem):
    """SCIP gates its reduced-cost propagators with its weak dual reductions; until 18
    December the back end switched those off, so SCIP never fixed by reduced cost although
    the back end said it did. They run now, and the proof is still the brute-force one
    (on the model of every edge: the priced root leaves SCIP little to fix)."""
    from dcr_opt.models import scip_backend

    calls = {}
    real = scip_backend.ScipBackend._outcome

    def outcome(self):
        calls["redcost"] = _propagator_calls(self, "redcost", tmp_path / "stats.txt")
        return real(self)

    monkeypatch.setattr(scip_backend.ScipBackend, "_outcome", outcome)
    inst, budget = grid_cases["n12-s0"]
    r = solve(inst, problem, budget, "lazy", solver="scip", settings={"priced_root": False})
    assert r.status is Status.OPTIMAL and r.objective == optimum(inst, problem, budget)
    assert calls["redcost"] > 0


def test_settings_are_an_object_passed_in_the_solve(grid_cases, optimum):
    """The exact methods' switches go through the API (``settings=``): a setting that
    changes what SCIP does changes it, the answer stays the optimum, and a wrong field or
    type is a one-line error."""
    from dcr_opt.errors import DcrError
    from dcr_opt.models.settings import ExactSettings

    inst, budget = grid_cases["n12-s0"]
    opt = optimum(inst, "tsp", budget)
    shipped = solve(inst, "tsp", budget, "lazy", solver="scip", warm_start="none")
    rows = solve(inst, "tsp", budget, "lazy", solver="scip", warm_start="none",
                 settings={"pool_cuts": False, "conflict_rows": False, "gomory": True,
                           "scip_params": {"presolving/maxrestarts": 0}})
    assert shipped.objective == rows.objective == opt
    assert rows.status is Status.OPTIMAL
    with pytest.raises(DcrError, match="unknown settings"):
        solve(inst, "tsp", budget, "lazy", solver="scip", settings={"pool_cut": False})
    with pytest.raises(DcrError, match="pool_cuts must be a bool"):
        ExactSettings(pool_cuts="no")
    from dcr_opt.models import lazy
    from dcr_opt.models.backend import Separation, SolverOptions
    from dcr_opt.models.scip_backend import ScipBackend

    m = lazy.build_model(inst, "tsp", budget, ExactSettings(lazy_logical_rows=False))
    assert hasattr(lazy.build_model(inst, "tsp", budget), "lazy_row")
    assert not hasattr(m, "lazy_row")
    none = Separation(fractional=lambda val: [], integral=lambda val: [],
                      violated=lambda val: False, primal=lambda val: False)
    params = {}
    for gomory in (False, True):
        b = ScipBackend(lazy.build_model(inst, "tsp", budget),
                        SolverOptions(settings=ExactSettings(gomory=gomory,
                                                             dual_reductions=gomory)))
        b.set_separation(none)
        s = b.translation.scip
        params[gomory] = (s.getParam("separating/gomory/freq"),
                          s.getParam("misc/allowweakdualreds"))
    assert params[False] == (-1, False) and params[True][0] != -1 and params[True][1]


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_the_in_tree_search_runs_ils_from_repaired_roundings_and_stays_exact(
        grid_cases, optimum, problem, monkeypatch):
    """``settings.primal_search``: each new repaired LP rounding goes through that many
    ils iterations (seeded by the search's count, within the remaining time) and the run
    still proves the brute-force optimum; with 0 (the default) no search runs."""
    import dcr_opt.models.driver as driver

    calls = []
    real = driver.route_repair()

    def repair(instance, problem_, budget, route, **kw):
        calls.append(kw)
        return real(instance, problem_, budget, route, **kw)

    monkeypatch.setattr(driver, "route_repair", lambda: repair)
    for name in ("n12-s0", "n12-s1", "n12-path"):
        inst, budget = grid_cases[name]
        r = solve(inst, problem, budget, "lazy", solver="scip", warm_start="none",
                  settings={"primal_search": 30, "primal_search_share": 1.0})
        assert r.status is Status.OPTIMAL and r.objective == optimum(inst, problem, budget)
    searches = [kw for kw in calls if kw]
    assert searches, "no search ran: the test does not exercise it"
    assert all(kw["search"] == 30 and kw["time_limit"] is None for kw in searches)
    assert min(kw["seed"] for kw in searches) == 1  # a solve's searches are seeded 1, 2, ...
    calls.clear()
    inst, budget = grid_cases["n12-s0"]
    solve(inst, problem, budget, "lazy", solver="scip", warm_start="none")
    assert calls and not any(calls)


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_lp_values_are_the_lp_solution_getsolval_reads(monkeypatch, problem):
    """The handler reads LP solutions by the columns' LP values, kept while SCIP solves no
    other LP at the node: at every read they are what ``getSolVal`` gives there."""
    import numpy as np

    from dcr_opt.models import scip_translation

    real = scip_translation.Translation.lp_values
    reads = []

    def lp_values(self):
        val = real(self)  # and read again at the same LP: the same read
        reads.append(np.array_equal(val.x, self.values().x) and real(self) is val)
        return val

    monkeypatch.setattr(scip_translation.Translation, "lp_values", lp_values)
    from dcr_opt import generate

    inst = generate(25, 1000, 1000, seed=1, transmission_range=120)
    r = solve(inst, problem, 2500, "lazy", solver="scip", warm_start="none")
    assert r.status is Status.OPTIMAL
    assert len(reads) > 5 and all(reads), len(reads)


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_after_a_priced_root_scip_solves_no_lp_before_its_mip(grid_cases, optimum, problem,
                                                              monkeypatch):
    """A priced-out priced root gives ``root_lp_bound``, and SCIP's root solves the same LP:
    a separate LP relaxation first would solve it twice (at 1,000 nodes that first copy
    alone outlasted a 240 s limit). Without a priced root the relaxation still runs: it is
    then the only ``root_lp_bound``."""
    from dcr_opt.models.scip_backend import ScipBackend

    calls: list[float | None] = []
    real = ScipBackend.solve_lp

    def counted(self, time_limit=None):
        calls.append(time_limit)
        return real(self, time_limit)

    monkeypatch.setattr(ScipBackend, "solve_lp", counted)
    for inst, budget in grid_cases.values():
        best = optimum(inst, problem, budget)
        priced = solve(inst, problem, budget, "lazy", solver="scip")
        assert priced.status is Status.OPTIMAL and priced.objective == best
        assert priced.stats.priced_root_bound is not None and calls == []
        assert priced.stats.root_lp_bound is None or priced.stats.root_lp_bound >= best - 1e-6
        plain = solve(inst, problem, budget, "lazy", solver="scip",
                      settings={"priced_root": False})
        assert plain.status is Status.OPTIMAL and plain.objective == best
        assert len(calls) == 1 and plain.stats.root_lp_bound >= best - 1e-6
        calls.clear()


def test_a_priced_root_stopped_early_keeps_the_lp_relaxation(grid_cases, optimum, monkeypatch):
    """A priced root stopped before it was priced out has only a Lagrangian bound, which
    the restricted model's LP relaxation can improve on (BC-CSP lin318-gen2: 9,200 against
    the priced root's 10,109): then SCIP solves that LP before its MIP."""
    from dcr_opt.models import priced_root as module
    from dcr_opt.models.scip_backend import ScipBackend

    real_root, real_lp, calls = module.priced_root, ScipBackend.solve_lp, []

    def one_round(*args, **kwargs):
        return real_root(*args, **{**kwargs, "max_rounds": 1})

    def counted(self, time_limit=None):
        calls.append(time_limit)
        return real_lp(self, time_limit)

    monkeypatch.setattr(module, "priced_root", one_round)
    monkeypatch.setattr(module, "PRICING_ROUNDS", 0)
    monkeypatch.setattr(ScipBackend, "solve_lp", counted)
    inst, budget = grid_cases["n12-s0"]
    r = solve(inst, "tsp", budget, "lazy", solver="scip")
    assert r.status is Status.OPTIMAL and r.objective == optimum(inst, "tsp", budget)
    assert r.stats.priced_root_bound is not None and len(calls) == 1
