"""Exact runs never prove what is false: co-located points, solver disagreements, bounds below
routes, CBC's time stops, and time-limited runs never worse than their warm start."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dcr_opt import Instance, Problem, Status, generate, solve
from dcr_opt.cli import main
from dcr_opt.formats import read_instance
from dcr_opt.sources import load_instance

from ..brute import brute_force
from ..conftest import OPTIONAL_SOLVERS

METHODS = ["mtz", "mtz-dl", "lazy", "scf", "mcf"]
OPEN_SOLVERS = ["highs", "cbc", "scip"]
SOLVERS = [*OPEN_SOLVERS, *OPTIONAL_SOLVERS]

#: The trust issue's field where HiGHS reported optimal 211 with a solution worth 92.
STOPS_EARLY = {"name": "stops-early", "depot": {"x": 0.0, "y": 0.0}, "transmission_range": 400.0,
               "nodes": [{"id": i, "x": x, "y": y, "packets": p} for i, x, y, p in [
                   (1, 170.861, 544.341, 96), (2, 588.972, 515.29, 74),
                   (3, 825.582, 219.99, 45), (4, 634.509, 490.625, 63),
                   (5, 797.682, 40.862, 0), (6, 741.354, 528.475, 93),
                   (7, 977.266, 432.669, 61), (8, 154.348, 555.332, 23),
                   (9, 248.287, 23.172, 92), (10, 400.492, 992.102, 70)]]}


def _stops_early(tmp_path):
    path = tmp_path / "stops-early.json"
    path.write_text(json.dumps(STOPS_EARLY))
    return read_instance(path)


def _line_field(end=None):
    """Issue 17's field: sensor 2 sits on the depot (or sensor 6 on the end point)."""
    sensors = [(1, 300, 0, 10), (2, 0, 0, 7), (3, 600, 0, 5), (4, 900, 0, 3), (5, 0, 600, 11)]
    if end is not None:
        sensors.append((6, *end, 50))
    return Instance.from_points("line", (0, 0), sensors, end=end, transmission_range=300)


def _depot_example():
    """``@example`` with sensor 1 moved onto the depot."""
    ex = load_instance("@example", None, None)
    xy = np.array(ex.xy)
    xy[1] = xy[0]
    return Instance(name="ex-depot", ids=ex.ids, xy=xy, packets=ex.packets,
                    transmission_range=ex.transmission_range)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("method", METHODS)
def test_sensor_on_the_depot_is_collected(method, solver):
    inst = _depot_example()
    opt = brute_force(inst, "tsp", 720.0)
    assert opt == 107
    r = solve(inst, "tsp", "20Wh", method, solver=solver, warm_start="none")
    assert r.status is Status.OPTIMAL and r.objective == opt and r.bound >= opt
    improved = solve(inst, "tsp", "20Wh", method, solver=solver, improve=True)
    assert improved.status is Status.OPTIMAL and improved.objective == opt


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("budget,opt", [(600.0, 17), (0.0, 7), (599.9999, 7)])
def test_zero_distances_are_edges_not_missing(method, budget, opt):
    inst = _line_field()
    assert brute_force(inst, "tsp", budget) == opt
    r = solve(inst, "tsp", budget, method, warm_start="none")
    assert r.status is Status.OPTIMAL and r.objective == opt and r.bound >= opt


@pytest.mark.parametrize("method", METHODS)
def test_sensor_on_the_end_point_is_collected(method):
    inst = _line_field(end=(900, 300))
    budget = 1000.0
    opt = brute_force(inst, "tsp", budget)
    r = solve(inst, "tsp", budget, method, warm_start="none")
    assert r.status is Status.OPTIMAL and r.objective == opt
    assert 6 in r.collected  # 50 packets at the end point's position


def test_stops_early_field_is_solved_to_optimality(tmp_path):
    inst = _stops_early(tmp_path)
    opt = brute_force(inst, "csp", 1258.667)
    assert opt == 211
    for warm in ("none", "greedy2"):
        r = solve(inst, "csp", "1258.667m", "mtz-dl", solver="highs", time_limit=40,
                  warm_start=warm)
        assert r.status is Status.OPTIMAL and r.objective == opt, r.summary()


def _lying_highs(monkeypatch, lies: int) -> list:
    """Make HiGHS report its MIP objective plus 119 on its first ``lies`` solves."""
    from dataclasses import replace

    from dcr_opt.models.highs_backend import HighsBackend

    real, seen = HighsBackend.solve_mip, []

    def lying(self, *args, **kwargs):
        out = real(self, *args, **kwargs)
        seen.append(out.objective)
        if out.objective is None or len(seen) > lies:
            return out
        return replace(out, objective=out.objective + 119)

    monkeypatch.setattr(HighsBackend, "solve_mip", lying)
    return seen


def test_solver_objective_disagreeing_with_its_values_is_an_error(tmp_path, monkeypatch):
    """A MIP objective that disagrees with its solution's values (HiGHS once reported 211
    with the values of a 92-packet solution after an LP solve on the same object) is solved
    again on a cleared solver; a second disagreement is an error, never a result. The fault
    is injected (newer HiGHS releases no longer show it on this field)."""
    inst = _stops_early(tmp_path)
    seen = _lying_highs(monkeypatch, lies=10**6)
    r = solve(inst, "csp", "1258.667m", "mtz-dl", solver="highs", warm_start="none")
    assert r.status is Status.ERROR and r.route is None
    told, true = f"reported objective {seen[-1] + 119:g}", f"give {seen[-1]:g}"
    assert any(told in n and true in n and "twice" in n for n in r.notes), r.notes


def test_one_disagreement_is_solved_again_on_a_cleared_solver(tmp_path, monkeypatch):
    inst = _stops_early(tmp_path)
    seen = _lying_highs(monkeypatch, lies=1)
    r = solve(inst, "csp", "1258.667m", "mtz-dl", solver="highs", warm_start="none")
    assert len(seen) >= 2
    assert r.status is Status.OPTIMAL and r.objective == 211, r.summary()
    assert any("solved again on a cleared solver" in n for n in r.notes), r.notes


def _with_bound_shift(monkeypatch, shift):
    from dcr_opt.models.highs_backend import HighsBackend

    real = HighsBackend.solve_mip

    def solve_mip(self, *args, **kwargs):
        out = real(self, *args, **kwargs)
        if out.bound is not None:
            out.bound -= shift
        return out

    monkeypatch.setattr(HighsBackend, "solve_mip", solve_mip)


def test_bound_below_a_validated_route_is_reported_not_clamped(monkeypatch):
    inst = generate(12, 1000, 1000, seed=0, transmission_range=150)
    opt = brute_force(inst, "tsp", 1800.0)
    _with_bound_shift(monkeypatch, 5.0)
    r = solve(inst, "tsp", 1800.0, "mtz", solver="highs")
    assert r.status is Status.ERROR and r.bound is None and r.route is None
    text = " ".join(r.notes)
    assert "inconsistent" in text and f"{opt - 5}" in text and f"{opt} packets" in text


def test_tolerance_sized_bound_is_accepted(monkeypatch):
    inst = generate(12, 1000, 1000, seed=0, transmission_range=150)
    opt = brute_force(inst, "tsp", 1800.0)
    _with_bound_shift(monkeypatch, 1e-7)
    r = solve(inst, "tsp", 1800.0, "mtz", solver="highs")
    assert r.status is Status.OPTIMAL and r.objective == opt and r.bound == opt


def test_improve_beating_a_wrong_bound_is_an_error_not_a_crash():
    import dataclasses

    from dcr_opt import Problem
    from dcr_opt.heuristics.ils import improve

    inst = generate(12, 1000, 1000, seed=1, transmission_range=150)
    weak = solve(inst, "tsp", 1800.0, "greedy1")
    assert weak.objective < brute_force(inst, "tsp", 1800.0)
    claimed = dataclasses.replace(weak, status=Status.OPTIMAL, bound=float(weak.objective))
    r = improve(inst, Problem.TSP, 1800.0, claimed)
    assert r.status is Status.ERROR and r.route is None
    assert any("above the bound" in n for n in r.notes)


def test_cbc_time_stop_keeps_an_integer_solution():
    inst = generate(70, 10_000, 10_000, seed=2)
    budget = 28_000.0
    greedy = solve(inst, "tsp", budget, "greedy2")
    r = solve(inst, "tsp", budget, "mtz", solver="cbc", time_limit=2)
    assert r.status is Status.TIME_LIMIT and r.objective >= greedy.objective
    assert r.runtime_s < 2 + 5  # wall clock (-timeMode elapsed), not CPU seconds
    assert r.bound is not None and r.bound >= r.objective
    bare = solve(inst, "tsp", budget, "mtz", solver="cbc", time_limit=2, warm_start="none")
    assert bare.status in (Status.TIME_LIMIT, Status.TIME_LIMIT_NO_SOLUTION)
    if bare.route is not None:  # a validated integer route, never LP values read as one
        assert bare.objective <= (bare.bound or np.inf)


def test_cbc_log_incumbent_is_read():
    from dcr_opt.models.cbc_backend import cbc_log_incumbent

    log = ("Cbc0012I Integer solution of -0 found by feasibility pump\n"
           "Cbc0016I Integer solution of -409 found by strong branching after 12 nodes\n")
    assert cbc_log_incumbent(log) == 409
    assert cbc_log_incumbent("Result - Stopped on time limit\n") is None


@pytest.mark.parametrize("solver", OPEN_SOLVERS)  # 100 sensors: beyond gurobi's pip licence
@pytest.mark.parametrize("method", ["mtz", "lazy"])
def test_default_warm_start_means_never_worse_than_a_heuristic(method, solver):
    """A limit far too short to prove anything: the answer is still at least the default
    warm start's (a short ils), hence greedy2's. (At 110 sensors lazy now proves the optimum
    within the second, since the improving-route rows join every separation round.)"""
    inst = generate(180, 10_000, 10_000, seed=5)
    greedy = solve(inst, "tsp", 36_000.0, "greedy2")
    r = solve(inst, "tsp", 36_000.0, method, solver=solver, time_limit=1)
    assert r.status is Status.TIME_LIMIT
    assert r.objective >= r.stats.warm_start_objective >= greedy.objective
    assert r.stats.warm_start.startswith("ils, 2000 iterations")
    assert r.stats.route_source is not None
    assert any(n.startswith("route from the ") for n in r.notes)


def test_from_200_sensors_the_default_warm_start_runs_for_its_whole_share():
    """On rd400 and pcb442 (600 s) every exact run ended below what ils alone found in 60 s:
    200 iterations are too few there. From 200 sensors the default start runs for a tenth of
    the limit; below, and without a limit, it runs ils's own 2000 iterations."""
    import time

    from dcr_opt.models.warm_start import resolve_warm_start

    big = generate(200, 10_000, 10_000, seed=3)
    t0 = time.perf_counter()
    route, label = resolve_warm_start(big, Problem.TSP, 40_000.0, "default", time_limit=3.0)
    assert time.perf_counter() - t0 >= 0.29  # the ils ran to its share of the limit
    assert route is not None and label.startswith("ils, a tenth of the time limit")
    assert resolve_warm_start(big, Problem.TSP, 40_000.0, "default")[1].startswith(
        "ils, 2000 iterations")
    small = generate(199, 10_000, 10_000, seed=3)
    assert resolve_warm_start(small, Problem.TSP, 40_000.0, "default", time_limit=3.0)[1] \
        .startswith("ils, 2000 iterations")


@pytest.mark.parametrize(("problem", "budget"), [("tsp", 28_000.0), ("csp", 36_000.0)])
def test_the_default_warm_start_is_ils_with_its_own_defaults(problem, budget):
    """With 200 iterations, as before, ``highs`` ended pr107-gen3 at 180 s with 1756 where
    ``ils`` alone finds 1877: the default start is now ``ils``'s own defaults (seed 0), so a
    run never returns less than ``ils`` alone when a tenth of its limit lets them finish.
    The field is one where 200 iterations end lower than ils's default count."""
    from dcr_opt.models.warm_start import DEFAULT_WARM_ITERATIONS, resolve_warm_start
    from dcr_opt.registry import get_method

    assert get_method("ils").default_count == DEFAULT_WARM_ITERATIONS
    inst = generate(110, 10_000, 10_000, seed=3, transmission_range=600)
    alone = solve(inst, problem, budget, "ils", seed=0)
    assert solve(inst, problem, budget, "ils", seed=0, iterations=200).objective \
        < alone.objective  # the case tells the two apart
    route, _ = resolve_warm_start(inst, Problem.parse(problem), budget, "default",
                                  time_limit=60.0)
    assert route == list(inst.to_indices(alone.route))
    # 60 s: its tenth lets the 2000 iterations (about 0.6 s at 110 sensors) finish even on
    # a loaded machine (a 10 s limit did not, under CI beside other work); the 50% gap
    # ends the tree as soon as the warm start is in, so the test stays short.
    r = solve(inst, problem, budget, "lazy", solver="highs", time_limit=60, mip_gap=0.5)
    assert r.stats.warm_start == "ils, 2000 iterations (default)"
    assert r.objective >= alone.objective


def test_no_warm_start_is_still_available():
    inst = generate(12, 1000, 1000, seed=0, transmission_range=150)
    r = solve(inst, "tsp", 1800.0, "lazy", warm_start="none")
    assert r.stats.warm_start is None and r.status is Status.OPTIMAL
    assert r.stats.route_source in ("solver solution", "solver incumbent",
                                       "repaired solver incumbent", "repaired solver solution",
                                       "LP rounding, repaired")


def test_cli_never_reports_optimal_below_another_methods_route(tmp_path, capsys):
    """Across every method of the test grid, on the co-located cases."""
    path = tmp_path / "ex-depot.json"
    from dcr_opt.formats.json_format import dumps

    path.write_text(dumps(_depot_example()))
    best_heuristic = 0
    for method in ("greedy1", "greedy2", "ils", "marl", "yang"):
        assert main(["solve", str(path), "--budget", "20Wh", "--method", method, "--json"]) == 0
        best_heuristic = max(best_heuristic, json.loads(capsys.readouterr().out)["objective"])
    for method in METHODS:
        for solver in SOLVERS:
            assert main(["solve", str(path), "--budget", "20Wh", "--method", method,
                         "--solver", solver, "--warm-start", "none", "--json"]) == 0
            d = json.loads(capsys.readouterr().out)
            assert d["status"] == "optimal" and d["objective"] >= best_heuristic


# --------------------------------------------------------------------------- property suite
coord = st.sampled_from([0.0, 100.0, 250.0, 400.0])


@st.composite
def colocated_instances(draw):
    """Up to 7 sensors on a coarse grid, so depot, end and sensors often share a point."""
    n = draw(st.integers(1, 7))
    pts = [(i + 1, draw(coord), draw(coord), draw(st.integers(0, 30))) for i in range(n)]
    end = draw(st.one_of(st.none(), st.tuples(coord, coord)))
    tr = draw(st.sampled_from([0.0, 150.0, 300.0]))
    inst = Instance.from_points("prop", (0.0, 0.0), pts, end=end, transmission_range=tr)
    budget = draw(st.sampled_from([0.0, 300.0, 700.0, 1200.0]))
    budget = max(budget, float(inst.dist[inst.start, inst.end]))
    return inst, budget, draw(st.sampled_from(["tsp", "csp"]))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=colocated_instances(), solver=st.sampled_from(SOLVERS))
def test_exact_equals_brute_force_with_colocated_points(case, solver):
    inst, budget, problem = case
    opt = brute_force(inst, problem, budget)
    for method in METHODS:
        r = solve(inst, problem, budget, method, solver=solver, warm_start="none")
        assert r.status is Status.OPTIMAL, (method, r.summary())
        assert r.objective == opt, (method, r.summary())
        assert r.bound is not None and r.bound >= opt
        assert r.stats.root_lp_bound is None or r.stats.root_lp_bound >= opt - 1e-6


def test_highs_threads_can_change_between_runs_in_one_process():
    """HiGHS sizes one scheduler per process; a later run with other threads failed."""
    inst = generate(12, 1000, 1000, seed=0, transmission_range=150)
    opt = brute_force(inst, "tsp", 1800.0)
    for threads in (1, 2, 1):
        r = solve(inst, "tsp", 1800.0, "lazy", threads=threads, warm_start="none")
        assert r.status is Status.OPTIMAL and r.objective == opt, (threads, r.notes)


def test_highs_mip_skips_the_analytic_centre_that_ignores_its_time_limit():
    """HiGHS's analytic-centre computation does not check the time limit: on rd400-gen3 a
    MIP solve with a 35 s limit took 89 s with it (benchmarks/highs_settings.py)."""
    from dcr_opt.models import lazy
    from dcr_opt.models.backend import SolverOptions
    from dcr_opt.models.highs_backend import HighsBackend

    inst = generate(8, 1000, 1000, seed=0, transmission_range=150)
    backend = HighsBackend(lazy.build_model(inst, "tsp", 1800.0), SolverOptions())
    value = backend._h.getOptionValue("mip_find_analytic_centre")
    assert (value[-1] if isinstance(value, tuple) else value) is False


def test_a_cvxpy_lp_before_a_highs_run_in_one_process():
    """cvxpy's HiGHS (the LP cross-checks) started HiGHS's scheduler with its own thread
    count, and the next HiGHS run ended with status error (termination unknown)."""
    script = (
        "from dcr_opt import generate, solve\n"
        "from dcr_opt.models.lp_bounds import LP_BOUNDS\n"
        "inst = generate(9, 1000, 1000, seed=101, transmission_range=150)\n"
        "LP_BOUNDS['mcf'](inst, 'tsp', 1350.0)\n"
        "r = solve(inst, 'tsp', 1350.0, 'lazy', warm_start='none')\n"
        "print(r.status.value, r.objective)\n")
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True).stdout.split()
    inst = generate(9, 1000, 1000, seed=101, transmission_range=150)
    assert out[-2:] == ["optimal", str(brute_force(inst, "tsp", 1350.0))]


@pytest.mark.parametrize("method", ["mtz", "lazy"])
def test_a_crashing_solver_keeps_the_best_route(tmp_path, monkeypatch, method):
    """CBC 2.10.3 has exited abnormally after a time stop; the run keeps its route."""
    exe = tmp_path / "cbc"
    exe.write_text("#!/bin/sh\necho 'Segmentation fault' >&2\nexit 139\n")
    exe.chmod(0o755)
    monkeypatch.setenv("DCR_OPT_CBC", str(exe))
    inst = generate(12, 1000, 1000, seed=1, transmission_range=150)
    start = solve(inst, "tsp", 1800.0, "greedy2")
    r = solve(inst, "tsp", 1800.0, method, solver="cbc", warm_start=start.solution)
    assert r.status is Status.FEASIBLE and r.objective == start.objective
    assert any("CBC exited abnormally" in n for n in r.notes), r.notes
    bare = solve(inst, "tsp", 1800.0, method, solver="cbc", warm_start="none")
    assert bare.status is Status.ERROR and bare.route is None


def test_a_run_that_runs_out_of_time_says_time_limit(monkeypatch):
    """An interrupted MIP that ends at the deadline without values is still a time-limited
    run, never 'feasible'."""
    import time

    from dcr_opt.models.backend import MipOutcome, MipStatus
    from dcr_opt.models.highs_backend import HighsBackend

    def solve_mip(self, time_limit, warm_start, stop_when=None, min_time=0.0):
        time.sleep(max(0.0, time_limit or 0.0))
        return MipOutcome(MipStatus.INTERRUPTED, None, None, 0, None, [])

    monkeypatch.setattr(HighsBackend, "solve_mip", solve_mip)
    inst = generate(12, 1000, 1000, seed=0, transmission_range=150)
    r = solve(inst, "tsp", 1800.0, "lazy", solver="highs", time_limit=1.0)
    assert r.status is Status.TIME_LIMIT and r.objective is not None, r.notes


@pytest.mark.parametrize("problem", ["tsp", "csp"])
@pytest.mark.parametrize("case", ["n12-s0", "n12-path"])
def test_reach_bound_is_valid_and_exact_when_everything_fits(grid_cases, optimum, problem, case):
    """The bound with no LP: never below the brute-force optimum; with a budget that lets a
    route through every sensor fit, every packet is counted; a tight budget counts fewer."""
    from dcr_opt.models.data import FormulationData

    inst, budget = grid_cases[case]
    data = FormulationData(inst, Problem.parse(problem), budget)
    assert data.reach_bound >= optimum(inst, problem, budget)
    assert FormulationData(inst, Problem.parse(problem), 1e9).reach_bound == inst.packets.sum()
    tight = 0.3 * budget
    small = FormulationData(inst, Problem.parse(problem), tight).reach_bound
    assert optimum(inst, problem, tight) <= small < inst.packets.sum()


@pytest.mark.parametrize("method", ["mtz", "lazy"])
def test_a_limit_spent_building_the_model_still_reports_a_bound(method):
    """A limit used up before the solver starts (building and loading a 100-sensor model
    takes about a second) returns the warm start with the packets-within-reach bound, not
    a bound of None, and starts no solve."""
    inst = generate(100, 10_000, 10_000, seed=3)
    start = solve(inst, "tsp", 40_000.0, "greedy2")
    r = solve(inst, "tsp", 40_000.0, method, time_limit=0.001, warm_start=start.solution)
    assert r.status is Status.TIME_LIMIT and r.objective == start.objective
    assert r.bound is not None and start.objective < r.bound <= inst.packets.sum()
    assert r.stats.mip_solves == 0 and any("ran out while" in n for n in r.notes), r.notes
