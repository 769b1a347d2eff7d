"""gap-report: store and resume, row invariants, agreement of exact methods, config = flags."""

import json
from pathlib import Path

import pytest

from dcr_opt.cli import build_parser, experiment_from_args, main
from dcr_opt.formats import read_instance
from dcr_opt.gapreport.experiment import Experiment, expand, parse_seeds
from dcr_opt.gapreport.metrics import performance_profile, primal_gap, primal_integral
from dcr_opt.gapreport.rows import RunRow
from dcr_opt.gapreport.runner import run_all
from dcr_opt.gapreport.store import RunStore
from dcr_opt.solution import evaluate, relative_gap

SMALL = Experiment(instances=["@example"], budgets=["30Wh", "45Wh"], problems=["tsp", "csp"],
                   methods=["greedy2", "ils", "lazy", "mtz-dl"], solvers=["highs", "cbc"],
                   warm_starts=["none", "greedy2"], method_seeds=[0, 1], time_limit=30,
                   options={"ils": {"iterations": 300}})


def test_gap_and_primal_integral_formulas():
    assert relative_gap(120, 100) == pytest.approx(20 / 120)
    assert primal_gap(None, 50) == 1.0 and primal_gap(0, 0) == 0.0
    # no incumbent for 2 s (gap 1), then 80 of 100 (gap 0.2) for 3 s, then optimal for 5 s
    trace = [(2.0, 80.0), (5.0, 100.0)]
    assert primal_integral(trace, 10.0, 100.0) == pytest.approx(2.0 + 0.6)
    assert primal_integral([], 4.0, 10.0) == pytest.approx(4.0)
    prof = performance_profile({"a": {"c1": 1.0, "c2": None}, "b": {"c1": 3.0, "c2": 2.0}},
                               [1.0, 3.0])
    assert prof == {"a": [0.5, 0.5], "b": [0.5, 1.0]}


def test_seed_ranges():
    assert parse_seeds("1-3,7") == [1, 2, 3, 7] and parse_seeds(4) == [4]


class Stop(Exception):
    pass


def test_store_resumes_after_interruption(tmp_path):
    runs = expand(SMALL)
    store = RunStore(tmp_path)

    def interrupt(k, n, t):
        if k == 5:
            raise Stop

    with pytest.raises(Stop):
        run_all(runs, store, jobs=1, progress=interrupt)
    assert len(store.keys()) == 5
    store.close()
    store = RunStore(tmp_path)  # a new process would open it the same way
    executed = run_all(runs, store, jobs=2).executed
    assert executed == len(runs) - 5
    rows = store.rows()
    assert len(rows) == len(runs) and len({r.key for r in rows}) == len(runs)
    assert run_all(runs, store, jobs=1).executed == 0  # nothing left to do
    inst = read_instance(__import__("dcr_opt.data", fromlist=["x"]).example_path())
    optimal: dict = {}
    for r in rows:
        assert r.status != "error", r.error
        assert r.validated
        if r.bound is not None:
            assert r.objective <= r.bound + 1e-9
        ev = evaluate(inst, r.problem, r.budget_distance, r.route)
        assert ev.objective == r.objective
        if r.status == "optimal":
            optimal.setdefault((r.problem, r.budget), set()).add(r.objective)
    assert optimal and all(len(v) == 1 for v in optimal.values())
    store.close()


def test_toml_and_flags_give_identical_runs(tmp_path):
    toml = tmp_path / "exp.toml"
    toml.write_text("""
[experiment]
instances = ["@example"]
generate = "thesis-small"
seeds = "1-2"
budgets = ["30Wh", "45Wh"]
problems = ["tsp", "csp"]
methods = ["greedy2", "marl", "lazy"]
solvers = ["highs", "cbc"]
warm_starts = ["none", "ils"]
method_seeds = [0, 1]
time_limit = 5.0

[experiment.options.marl]
episodes = 500
""")
    parser = build_parser()
    a = experiment_from_args(parser.parse_args(["gap-report", "--config", str(toml)]))
    b = experiment_from_args(parser.parse_args([
        "gap-report", "@example", "--generate", "thesis-small", "--seeds", "1-2",
        "--budgets", "30Wh,45Wh", "--problems", "tsp,csp", "--methods", "greedy2,marl,lazy",
        "--solvers", "highs,cbc", "--warm-starts", "none,ils", "--method-seeds", "0,1",
        "--time-limit", "5", "--option", "marl.episodes=500"]))
    ka, kb = [r.key for r in expand(a)], [r.key for r in expand(b)]
    assert ka == kb and len(ka) == 3 * 2 * 2 * (1 + 2 + 2 * 2)


def test_cli_gap_report_outputs_and_rebuild(tmp_path, capsys):
    out = tmp_path / "gr"
    argv = ["gap-report", "@example", "--budgets", "30Wh", "--problems", "tsp,csp",
            "--methods", "greedy2,lazy", "--solvers", "highs", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    for col in ("instance", "n", "problem", "budget", "method", "solver", "warm_start", "seed",
                "status", "objective", "bound", "gap", "root_bound", "root_gap", "runtime_s",
                "time_to_first_s", "time_to_best_s", "nodes", "cuts", "primal_integral",
                "gap_to_best", "validated"):
        assert col in header
    rows = [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines()]
    assert len(rows) == 4 and all(r["validated"] for r in rows)
    report = (out / "report.md").read_text()
    assert report.index("## Headline") < report.index("## Settings") < report.index(
        "## Per method")
    assert "performance_profile.png" in report
    png = (out / "performance_profile.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    (out / "report.md").unlink()
    assert main(["gap-report", "--from", str(out), "--no-plots"]) == 0
    rebuilt = (out / "report.md").read_text()
    # the same runs give the same answer: everything up to the figures is identical
    def answer(text):
        return text.split("## Figures")[0].split("## Per run")[0]

    assert "## Headline" in rebuilt and answer(rebuilt) == answer(report)
    assert main(["gap-report", "--from", str(tmp_path / "nothing")]) == 2
    capsys.readouterr()


@pytest.mark.parametrize("argv, needle", [
    (["--methods", "nope"], "unknown method"),
    (["--problems", "vrp"], "problem"),
    (["/no/such/file.json"], "no such file"),
    (["--seeds", "x"], "seeds"),
])
def test_cli_gap_report_errors(tmp_path, capsys, argv, needle):
    base = ["gap-report", "--out", str(tmp_path), "--quiet"]
    if not any(a.startswith("/") for a in argv):
        base.append("@example")
    code = main(base + argv)
    err = capsys.readouterr().err
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_dask_path_matches_local_path(tmp_path):
    distributed = pytest.importorskip("distributed")
    exp = Experiment(instances=["@example"], budgets=["30Wh"], problems=["tsp", "csp"],
                     methods=["greedy2", "ils", "lazy"], solvers=["highs"], time_limit=30,
                     options={"ils": {"iterations": 300}})
    runs = expand(exp)
    local = RunStore(tmp_path / "local")
    run_all(runs, local, jobs=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None, processes=True) as cluster:
        remote = RunStore(tmp_path / "dask")
        assert run_all(runs, remote, scheduler=cluster.scheduler_address).executed == len(runs)

    def essence(store):
        return sorted((r.key, r.status, r.objective, tuple(r.route))
                      for r in store.rows())

    assert essence(local) == essence(remote)


def test_documented_example_experiment_expands():
    from pathlib import Path

    toml = Path(__file__).resolve().parents[2] / "docs" / "example-experiment.toml"
    runs = expand(Experiment.from_toml(toml))
    # 3 instances x 2 budgets x 2 problems x (greedy2 + ils x2 + marl x2 + 2 exact x 2 x 2)
    assert len(runs) == 3 * 2 * 2 * (1 + 2 + 2 + 2 * 2 * 2)


def test_thesis_preset_plan_and_claims():
    from collections import Counter

    from dcr_opt.gapreport.thesis import claims, thesis_runs

    runs = thesis_runs()
    groups = Counter(r.group for r in runs)
    assert groups == {"fig12": 120, "fig21": 256, "fig24": 150, "fig25": 40, "fig18": 16}
    assert len({r.key for r in runs}) == len(runs)
    assert {dict(r.options).get("agents") for r in runs if r.group == "fig18"} == {1, 5, 10, 15}
    def row(group, method, objective, instance="Network1", budget="1kWh", problem="tsp",
            **kw):
        return RunRow(f"{group}-{method}-{problem}", instance, 20, problem, budget, method,
                      group=group, objective=objective, **kw)

    rows = [
        row("fig21", "lazy", 100, "N1", "50Wh", status="optimal"),
        row("fig21", "marl", 99, "N1", "50Wh"),
        row("fig12", "greedy2", 130), row("fig12", "yang", 100), row("fig12", "marl", 140),
        row("fig24", "greedy2", 100, "T1"), row("fig24", "greedy2", 141, "T1", problem="csp"),
    ]
    c = claims(rows)
    assert [x["holds"] for x in c] == [False, True, True, True, None]
    assert "1.00% below" in c[0]["measured"] and "+41.0%" in c[2]["measured"]


def test_longevity_section_in_report(tmp_path, capsys):
    out = tmp_path / "gr"
    assert main(["gap-report", "@example", "--budgets", "60Wh", "--methods", "greedy2",
                 "--out", str(out), "--quiet", "--no-plots", "--longevity",
                 "--longevity-rounds", "50"]) == 0
    report = (out / "report.md").read_text()
    assert "## Network longevity" in report and "csp:greedy2" in report
    capsys.readouterr()


def test_progress_is_plain_lines_when_stderr_is_not_a_terminal(capsys):
    from dcr_opt.gapreport.runner import progress_bar

    for k in range(1, 41):
        progress_bar(k, 40, 0.5 * k)
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert "\r" not in err and len(lines) == 20  # every 5% of the runs, one line each
    assert lines[-1].startswith("40/40 runs") and "ETA 0.0 s" in lines[-1]


def test_run_rows_round_trip_and_keep_unknown_keys(tmp_path):
    """A RunRow survives the store as JSON; keys this version does not know (a newer
    store's) are kept and written back; an older row without the newer keys loads."""
    row = RunRow("k1", "example-12", 12, "tsp", "30Wh", "lazy", solver="scip",
                 options={"root_rounds": 5}, status="optimal", objective=7, bound=7.0,
                 route=[0, 3, 0], trace=[[0.1, 7.0, 9.0]],
                 extra={"from_the_future": {"x": 1}})
    assert RunRow.from_dict(row.to_dict()) == row
    with RunStore(tmp_path) as store:
        store.put(row.key, row)
        (back,) = store.rows()
    assert back == row and back.extra == {"from_the_future": {"x": 1}} and back.exact
    old = {"key": "k0", "instance": "a", "n": 1, "problem": "csp", "budget": "1",
           "method": "greedy2", "options": None, "route": None}
    r = RunRow.from_dict(old)
    assert r.options == {} and r.route == [] and r.environment is None and not r.exact
    assert r.case == ("a", "csp", "1")


def test_isolated_runs_record_their_own_peak_memory(tmp_path):
    """``isolate``: each run in a fresh process, whose peak memory is the run's own."""
    from dcr_opt.gapreport import run

    exp = Experiment(instances=["@example"], budgets=["30Wh", "45Wh"], methods=["greedy2"],
                     isolate=True)
    report = run(exp, tmp_path, jobs=2, plots=False)
    assert report.ok and report.runs == 2
    assert all(r.peak_rss_mb is not None and 20 < r.peak_rss_mb < 2000 for r in report.rows)
    header = (tmp_path / "results.csv").read_text().splitlines()[0].split(",")
    assert "peak_rss_mb" in header
    plain = run(Experiment(instances=["@example"], budgets=["30Wh"], methods=["greedy2"]),
                tmp_path / "pool", jobs=1, plots=False)
    assert plain.rows[0].peak_rss_mb is None  # a pool worker's peak is not one run's


def test_benchmark_experiments_expand(bench):
    """The benchmark sweeps written as gap-report experiments (benchmarks/*.toml) load,
    with instance paths relative to the file."""
    root = Path(__file__).resolve().parents[2] / "benchmarks"
    for toml in sorted(root.glob("*.toml")):
        exp = Experiment.from_toml(toml)
        runs = expand(exp)
        assert runs and exp.isolate, toml.name
