"""What a new user meets (issue 38): method options on the command line, time limits that
mean what they say, the last bad inputs. Each test failed on the code before its fix."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from dcr_opt import Instance, generate, solve
from dcr_opt.cli import main
from dcr_opt.solution import Problem, evaluate

from ..conftest import run_main


def run(capsys, *argv):
    return run_main(capsys, *argv)


def _far_node(x: float) -> Instance:
    """Eight sensors on a 1 km field, node 1 moved to ``x`` (the issue's reproduction)."""
    base = generate(8, 1000, 1000, seed=1)
    xy = base.xy.copy()
    xy[1, 0] = x
    return Instance(name="far", ids=base.ids, xy=xy, packets=base.packets,
                    transmission_range=500.0, budget="5000")


# ------------------------------------------------------------------ method options
def test_solve_sets_any_method_option(capsys):
    code, out, err = run(capsys, "solve", "@example", "--method", "ils", "--option",
                         "iterations=7", "--json")
    assert code == 0, err
    assert json.loads(out)["stats"]["iterations"] == 7
    code, out, _ = run(capsys, "solve", "@example", "--method", "marl", "--option",
                       "agents=2", "--option", "episodes=30", "--json")
    assert code == 0
    stats = json.loads(out)["stats"]
    assert stats["agents"] == 2 and stats["episodes"] == 30


@pytest.mark.parametrize("argv, needle", [
    (["--method", "ils", "--option", "iteration=5"], "does not take option(s) iteration"),
    (["--method", "ils", "--option", "iterations=-1"], "iterations must be >= 0"),
    (["--method", "marl", "--option", "alpha=2"], "alpha"),
    (["--method", "ils", "--option", "iterations"], "NAME=VALUE"),
    (["--method", "ils", "--option", "seed=1", "--seed", "2"], "given twice"),
])
def test_bad_method_options_are_one_line_errors(capsys, argv, needle):
    code, _, err = run(capsys, "solve", "@example", *argv)
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1


def test_a_time_limit_without_a_count_runs_until_the_limit():
    inst = generate(40, 1000, 1000, seed=2)
    r = solve(inst, "tsp", 2500.0, "ils", time_limit=0.6)
    assert 0.5 <= r.runtime_s <= 2.0
    assert r.stats.to_dict()["iterations"] > 2000  # the old default stopped at 2000
    assert any("until the time limit" in n for n in r.notes)
    fixed = solve(inst, "tsp", 2500.0, "ils", time_limit=30.0, iterations=20)
    assert fixed.runtime_s < 5.0 and fixed.stats.to_dict()["iterations"] == 20
    m = solve(inst, "tsp", 2500.0, "marl", time_limit=0.5)
    assert m.runtime_s >= 0.45 and any("until the time limit" in n for n in m.notes)


def test_methods_and_help_say_so(capsys):
    code, out, _ = run(capsys, "methods")
    assert code == 0
    assert "--time-limit without iterations: runs until the limit" in out
    assert "--time-limit without episodes: runs until the limit" in out
    with pytest.raises(SystemExit):
        main(["solve", "--help"])
    assert "--option NAME=VALUE" in capsys.readouterr().out


def test_ils_chunks_change_nothing(monkeypatch):
    """Without a limit the iterations also run in chunks (so a signal is seen between
    them): chunk sizes must not change the route."""
    from dcr_opt.heuristics import ils_search
    from dcr_opt.heuristics.ils import ils_route

    inst = generate(60, 1000, 1000, seed=4)
    routes = []
    for chunk_s in (1e-9, 1e9):
        monkeypatch.setattr(ils_search, "CHUNK_S", chunk_s)
        routes.append([ils_route(inst, p, 3000.0, seed=s, iterations=150)
                       for s in (1, 2) for p in Problem])
    assert routes[0] == routes[1]


# ------------------------------------------------------------------ the 3e18 hang
@pytest.mark.slow
@pytest.mark.parametrize("argv", [["--method", "ils"], ["--method", "greedy1", "--improve"],
                                  ["--method", "lazy", "--solver", "highs"]])
def test_far_coordinates_end_within_the_limit(tmp_path, argv):
    """A node at x = 3e18: rounding noise passed for gains and two moves undid each other
    forever, whatever the time limit (the process had to be killed)."""
    from dcr_opt import write_json

    path = tmp_path / "far.json"
    write_json(_far_node(3e18), path)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "dcr_opt.cli", "solve", str(path), *argv,
                           "--time-limit", "1", "--json"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert d["runtime_s"] < 3.0 and time.perf_counter() - t0 < 100


@pytest.mark.parametrize("x", [3e18, 1e30, 1e149])
@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_local_search_ends_at_any_scale(x, problem):
    """The kernels' local search ends on far coordinates (a fixed iteration count, no
    limit: only the search itself can stop it) and its route is valid."""
    inst = _far_node(x)
    r = solve(inst, problem, 5000.0, "ils", iterations=200)
    evaluate(inst, problem, 5000.0, r.route)
    near = solve(_far_node(500.0), problem, 5000.0, "ils", iterations=200)
    # the far node is out of reach: the rest is the same field, and as good a route
    assert r.objective >= near.objective - int(_far_node(500.0).packets[1])


# ------------------------------------------------------------------ threads, generate, ...
def test_threads_above_the_machine_are_refused(capsys):
    code, _, err = run(capsys, "solve", "@example", "--method", "lazy", "--threads", "100000")
    assert code == 2 and f"<= {os.cpu_count()}" in err


@pytest.mark.parametrize("argv, needle", [
    (["generate", "--n", "5", "--packets", "0:100000000000000000000"], "2**53"),
    (["generate", "--nodes", "100000000000"], "<= 1000000"),
    (["generate", "--n", "3", "--budget", "abc"], "cannot parse budget"),
    (["solve", "@example", "--budget", "-5Wh"], "budget must be >= 0"),
    (["gap-report", "@example", "--budgets", ""], "--budgets is empty"),
    (["gap-report", "@example", "--methods", " , "], "--methods is empty"),
    (["gap-report", "--scheduler", "notaurl"], "tcp://HOST:PORT"),
    (["gap-report", "@example", "--option", "ils.iteration=3", "--methods", "ils"],
     "does not take option 'iteration'"),
    (["gap-report", "@example", "--option", "ils.time_limit=3", "--methods", "ils"],
     "experiment's time_limit"),
])
def test_bad_inputs_exit_2(capsys, argv, needle):
    code, _, err = run(capsys, *argv)
    assert code == 2 and needle in err, err
    assert "internal error" not in err and len(err.strip().splitlines()) == 1


def test_longevity_rounds_are_checked_before_the_sweep(tmp_path, capsys):
    code, _, err = run(capsys, "gap-report", "@example", "--methods", "greedy2",
                       "--longevity", "--longevity-rounds", "-5", "--out", str(tmp_path))
    assert code == 2 and "--longevity-rounds" in err
    assert not (tmp_path / "runs.sqlite").exists()  # nothing ran


def test_toml_lists_must_be_lists(tmp_path):
    from dcr_opt.errors import DcrError
    from dcr_opt.gapreport.experiment import Experiment

    cfg = tmp_path / "e.toml"
    cfg.write_text('[experiment]\ninstances = ["@example"]\nmethods = "greedy2"\n')
    with pytest.raises(DcrError, match="methods must be a list"):
        Experiment.from_toml(cfg)
    cfg.write_text('[experiment]\ninstances = ["@example"]\nmethods = ["ils"]\n'
                   '[experiment.options.ils]\niterations = 9\n')
    from dcr_opt.gapreport.experiment import expand

    runs = expand(Experiment.from_toml(cfg))
    assert runs and all(dict(r.options) == {"iterations": 9} for r in runs)


@pytest.mark.parametrize("value", ["-5", "nan", "1e400"])
def test_oplib_cost_limit_errors_name_the_file(tmp_path, capsys, value):
    from dcr_opt.data import DATA_DIR

    text = (DATA_DIR / "oplib" / "eil51-gen1-50.oplib").read_text()
    lines = [f"COST_LIMIT : {value}" if ln.startswith("COST_LIMIT") else ln
             for ln in text.splitlines()]
    path = tmp_path / "bad-limit.oplib"
    path.write_text("\n".join(lines) + "\n")
    code, _, err = run(capsys, "solve", str(path))
    assert code == 2 and "bad-limit.oplib" in err and "COST_LIMIT" in err


def test_validate_needs_only_the_routes_edges():
    """``validate`` of a short route on a large field computes its edges, not the matrix
    (a 720,000-sensor file asked for 4 TB)."""
    inst = generate(3000, 1000, 1000, seed=3, transmission_range=40.0)
    route = [0, 5, 9, 0]
    ev = evaluate(inst, "csp", 5000.0, route)
    assert "dist" not in inst.__dict__ and "covers" not in inst.__dict__
    assert len(ev.collected) > 4  # sensors within range of the stops
    idx = np.array(route)
    full = float(inst.dist[idx[:-1], idx[1:]].sum())  # now the matrix exists
    assert ev.length == full  # the same arithmetic, bit for bit
    assert evaluate(inst, "csp", 5000.0, route) == ev


def test_figure_file_names_are_bounded(tmp_path):
    from dcr_opt.figures import file_stem

    stem = file_stem("x" * 5000)
    assert len(stem) <= 60 and stem != file_stem("x" * 4999)
    assert file_stem("eil51-gen1") == "eil51-gen1"


def test_missing_glyphs_are_said_once(tmp_path, capfd):
    import warnings

    from dcr_opt import figures

    figures._missing_said = False
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a glyph warning left through would raise here
        for k in range(2):
            fig, ax = figures.plt.subplots()
            ax.set_title("传感器网络测试")
            figures.save(fig, tmp_path / f"f{k}.png")
    err = capfd.readouterr().err
    assert err.count("drawn as boxes") == 1


# ------------------------------------------------------------------ time limits
def test_cbc_is_not_started_without_time_for_it():
    """CBC takes whole seconds: a solve started with 0.3 s left ran 1.3 s or more past the
    run's limit. Now no CBC process starts with less than CBC_MIN_S left."""
    from dcr_opt.registry import get_solver

    if get_solver("cbc").availability() is not None:
        pytest.skip("CBC not installed")
    inst = generate(20, 1000, 1000, seed=5)
    r = solve(inst, "tsp", 2500.0, "mtz", solver="cbc", time_limit=1.0)
    assert r.runtime_s < 1.25, r.notes
    assert r.route is not None  # the warm start's route


@pytest.mark.slow
def test_sweep_workers_die_with_the_sweep(tmp_path):
    """SIGTERM to a sweep running long ILS searches (one on the far-node field that hung
    a worker in a kernel, deaf to SIGTERM): no worker is left running."""
    from dcr_opt import write_json

    write_json(_far_node(3e18), tmp_path / "far.json")  # the kernels hung on it
    cfg = tmp_path / "e.toml"
    cfg.write_text(f'[experiment]\ninstances = ["{tmp_path / "far.json"}", '
                   '"@thesis-large:2"]\nmethods = ["ils"]\ntime_limit = 120\n'
                   'budgets = ["5000"]\n')
    proc = subprocess.Popen([sys.executable, "-m", "dcr_opt.cli", "gap-report", "--config",
                             str(cfg), "--out", str(tmp_path / "out"), "--quiet", "--jobs",
                             "2"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    kids: list[int] = []
    while time.monotonic() < deadline and len(kids) < 2:
        time.sleep(0.5)
        kids = _children(proc.pid)
    assert kids, "the sweep started no worker"
    time.sleep(3.0)  # the workers are inside their searches
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=30)
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline and any(_alive(k) for k in kids):
        time.sleep(0.2)
    assert not any(_alive(k) for k in kids)


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True,
                         text=True).stdout
    return [int(t) for t in out.split()]


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


# ------------------------------------------------------------------ first call
def test_compiling_is_said_once_per_version(tmp_path, monkeypatch, capsys):
    """A first run compiles the kernels for 10-30 s: said once on stderr, then never again
    for the same sources (a marker beside numba's cache)."""
    from dcr_opt import compiled

    monkeypatch.setattr(compiled, "configure_numba", lambda: str(tmp_path))
    for _ in range(2):
        with compiled.compile_notice("local search"):
            pass
    err = capsys.readouterr().err
    assert err.count("compiling the local search kernels") == 1
    (tmp_path / "k-other").mkdir()
    monkeypatch.setattr(compiled, "configure_numba", lambda: str(tmp_path / "k-other"))
    with compiled.compile_notice("local search"):
        pass
    assert "compiling" in capsys.readouterr().err  # changed sources: another folder
    with pytest.raises(RuntimeError), compiled.compile_notice("MARL"):
        raise RuntimeError("a failed warm-up leaves no marker")
    capsys.readouterr()
    with compiled.compile_notice("MARL"):
        pass
    assert "compiling the MARL kernels" in capsys.readouterr().err
