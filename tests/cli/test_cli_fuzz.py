"""Every input is exit 0 with a validated result or exit 2 with one line; never a traceback.

The named cases are the trust issue's list; the property tests generate instance files and
flag values (valid and broken) and check the same contract on each.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dcr_opt import DcrError, FlatRate, generate, generate_preset, read_instance, solve
from dcr_opt.cli import build_parser, main
from dcr_opt.gapreport.experiment import Experiment
from dcr_opt.solution import evaluate
from dcr_opt.sources import load_instance


def run_cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(argv))
        except SystemExit as exc:  # argparse's own usage errors
            code = exc.code if isinstance(exc.code, int) else 2
    return code, out.getvalue(), err.getvalue()


def assert_contract(code: int, out: str, err: str, argv: tuple[str, ...]) -> None:
    assert "Traceback" not in err and "Traceback" not in out, err
    assert code in (0, 2), (code, argv, err)
    if code == 2:
        lines = err.strip().splitlines()
        assert lines and "error" in lines[-1] and len(lines) <= 3, err  # argparse: usage + error
        if lines[0].startswith("dcr-opt: error"):
            assert len(lines) == 1, err


def one_line_error(*argv: str, needle: str) -> None:
    code, out, err = run_cli(*argv)
    lines = err.strip().splitlines()
    assert code == 2, (argv, code, err)
    assert len(lines) == 1 and lines[0].startswith("dcr-opt: error"), err
    assert needle.lower() in lines[0].lower(), lines[0]


def _json_field(tmp_path, name="f.json", **node):
    base = {"id": 1, "x": 10.0, "y": 0.0, "packets": 5}
    base.update(node)
    d = {"name": "t", "depot": {"x": 0.0, "y": 0.0}, "transmission_range": 100.0,
         "nodes": [base]}
    path = tmp_path / name
    path.write_text(json.dumps(d))
    return path


# --------------------------------------------------------------------------- named cases
def test_named_cli_cases_are_one_line_errors(tmp_path):
    one_line_error("generate", "--seed", "-1", "--nodes", "5", needle="seed")
    one_line_error("solve", "@example", "--method", "ils", "--seed",
                   "99999999999999999999999", needle="seed")
    oplib = tmp_path / "bad.oplib"
    oplib.write_text("NAME : bad\nTYPE : OP\nDIMENSION : 2\nCOST_LIMIT : 10\n"
                     "EDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 3 4\n"
                     "NODE_SCORE_SECTION\n1 0\n2 5\nDEPOT_SECTION\nabc\n-1\nEOF\n")
    one_line_error("solve", str(oplib), needle="DEPOT_SECTION")
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 200_000 + "]" * 200_000)
    one_line_error("solve", str(deep), needle="nested")
    one_line_error("generate", "--nodes", "3", "-o", str(tmp_path), needle="folder")
    one_line_error("generate", "--nodes", "3", "-o", str(tmp_path / "missing" / "dir" / "f.json"),
                   needle="does not exist")
    a_file = tmp_path / "a-file.txt"
    a_file.write_text("x")
    one_line_error("longevity", "@example", "--budget", "40Wh", "--rounds", "2", "--out",
                   str(a_file), needle="file is in the way")
    one_line_error("gap-report", "@example", "--budgets", "30Wh", "--methods", "greedy2",
                   "--out", str(a_file), needle="file is in the way")


def test_named_toml_cases(tmp_path):
    bad_utf8 = tmp_path / "latin1.toml"
    bad_utf8.write_bytes("[experiment]\ninstances = [\"caf\xe9\"]\n".encode("latin-1"))
    one_line_error("gap-report", "--config", str(bad_utf8), needle="UTF-8")
    wide = tmp_path / "wide.toml"
    wide.write_text('[experiment]\ninstances = ["@example"]\ntr = "wide"\n')
    one_line_error("gap-report", "--config", str(wide), needle="tr must be a number")
    one_line_error("gap-report", "--config", str(tmp_path), needle="folder")
    seeds = tmp_path / "seeds.toml"
    seeds.write_text('[experiment]\ninstances = ["@example"]\nmethod_seeds = "0-2"\n')
    assert Experiment.from_toml(seeds).method_seeds == [0, 1, 2]  # a range, as on the CLI


def test_silently_wrong_instances_are_refused(tmp_path):
    path = tmp_path / "huge.json"
    path.write_text('{"name": "t", "depot": {"x": 0, "y": 0}, "transmission_range": 1, '
                    '"nodes": [{"id": 1, "x": 1, "y": 0, "packets": 1' + "0" * 30 + "}]}")
    one_line_error("solve", str(path), "--budget", "10", needle="2**53")
    far = tmp_path / "far.json"
    far.write_text(json.dumps({"name": "far", "depot": {"x": 0, "y": 0},
                               "transmission_range": 1,
                               "nodes": [{"id": 1, "x": 1e308, "y": 0, "packets": 1},
                                         {"id": 2, "x": -1e308, "y": 0, "packets": 1}]}))
    one_line_error("solve", str(far), "--budget", "10", needle="overflow")
    inf = tmp_path / "inf.json"
    inf.write_text(_json_field(tmp_path).read_text().replace("10.0", "Infinity"))
    one_line_error("solve", str(inf), "--budget", "10", needle="Infinity")
    one_line_error("solve", "@example", "--budget", "20Wh", "--joules-per-metre", "0",
                   needle="joules per metre")
    one_line_error("solve", "@example", "--budget", "20Wh", "--robot", "rolling", "--mass",
                   "inf", "--crr", "0.01", needle="mass")
    empty = tmp_path / "empty.json"
    empty.write_text('{"name": "e", "depot": {"x": 0, "y": 0}, "transmission_range": 0, '
                     '"nodes": []}')
    code, out, err = run_cli("solve", str(empty), "--budget", "100", "--json")
    assert code == 0 and "no sensors" in " ".join(json.loads(out)["notes"])


def test_python_api_raises_dcr_error_for_wrong_types():
    inst = generate(5, 100, 100, seed=1)
    bad = [
        lambda: solve("field.json", "tsp", 100, "greedy2"),
        lambda: solve(inst, "tsp", 100, "ils", time_limit="ten"),
        lambda: solve(inst, "tsp", 100, "ils", seed=1.5),
        lambda: solve(inst, "tsp", 100, "lazy", warm_start=5),
        lambda: solve(inst, "tsp", 100, "greedy2", robot=None),
        lambda: generate_preset("thesis-small", seed=-1),
        lambda: solve(inst, "tsp", 100, "marl", alpha=math.nan),
        lambda: solve(inst, "tsp", 100, "marl", episodes=1.5),
        lambda: solve(inst, "tsp", 100, "lazy", threads=-2),
        lambda: solve(inst, "tsp", 100, "ils", time_limit=-1),
    ]
    for call in bad:
        with pytest.raises(DcrError):
            call()
    slow = solve(inst, "tsp", "1kJ", "greedy2", robot=FlatRate(50))
    assert slow.budget == 20.0  # 1000 J at 50 J/m


def test_seed_nodes_and_defaults_for_scripting_users(tmp_path):
    for method in ("greedy1", "greedy2", "yang", "ils", "lazy"):
        code, out, err = run_cli("solve", "@example", "--budget", "30Wh", "--method", method,
                                 "--seed", "1", "--json")
        assert code == 0, err
    code, out, _ = run_cli("generate", "--nodes", "7", "--seed", "2")
    assert code == 0 and len(json.loads(out)["nodes"]) == 7
    helps = {name: " ".join(sub.format_help().split()) for name, sub in
             build_parser()._subparsers._group_actions[0].choices.items()}
    assert "default scip" in helps["solve"] and "default: ils with its defaults" in helps["solve"]
    assert "default: none" in helps["solve"] and "default 0" in helps["solve"]
    assert "default 60; the built-in example 10" in helps["gap-report"]
    assert "default: each instance's own budget" in helps["gap-report"]
    code, out, _ = run_cli("methods")
    assert "deterministic: --seed is accepted and ignored" in out


# --------------------------------------------------------------------------- property tests
finite = st.floats(min_value=-2000, max_value=2000, allow_nan=False)
number = st.one_of(finite, st.just(1e308), st.just(-1e308), st.just(float("nan")),
                   st.just(float("inf")), st.integers(-5, 5), st.text(max_size=3), st.none())
packets = st.one_of(st.integers(0, 100), st.integers(-3, -1), st.just(10**30),
                    st.floats(allow_nan=True), st.text(max_size=2))


@st.composite
def instance_texts(draw):
    n = draw(st.integers(0, 6))
    nodes = []
    for i in range(n):
        node = {"id": draw(st.one_of(st.just(i + 1), st.integers(-1, 3))),
                "x": draw(st.one_of(finite, number)), "y": draw(finite),
                "packets": draw(st.one_of(st.integers(0, 50), packets))}
        if draw(st.integers(0, 9)) == 0:
            node.pop(draw(st.sampled_from(sorted(node))))
        nodes.append(node)
    d = {"name": draw(st.one_of(st.just("fz"), st.integers())),
         "depot": {"x": 0.0, "y": draw(st.one_of(finite, number))},
         "transmission_range": draw(st.one_of(st.just(150.0), number)), "nodes": nodes}
    if draw(st.booleans()):
        d["end"] = {"x": draw(finite), "y": draw(finite)}
    text = json.dumps(d, allow_nan=True)
    if draw(st.integers(0, 9)) == 0:
        text = text[: draw(st.integers(0, len(text)))]  # a truncated file
    return text


budgets = st.one_of(st.sampled_from(["0", "500", "2000", "20Wh", "3km", "-5", "abc", "1e999",
                                     "nan", "Infinity", "12 parsecs", "80wh", ""]),
                    st.floats(min_value=0, max_value=5000).map(lambda v: f"{v:.3f}"))
methods = st.sampled_from(["greedy1", "greedy2", "yang", "yang-packets", "ils", "lazy", "mtz",
                           "nope"])


@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
@given(text=instance_texts(), budget=budgets, method=methods,
       problem=st.sampled_from(["tsp", "csp", "vrp"]))
def test_fuzz_instance_files(tmp_path_factory, text, budget, method, problem):
    path = tmp_path_factory.mktemp("fz") / "field.json"
    path.write_text(text)
    argv = ("solve", str(path), "--budget", budget, "--method", method, "--problem", problem,
            "--json")
    code, out, err = run_cli(*argv)
    assert_contract(code, out, err, argv)
    if code == 0:
        d = json.loads(out)
        if d["route"] is not None:
            inst = read_instance(path)
            ev = evaluate(inst, d["problem"], d["budget"], d["route"])
            assert ev.objective == d["objective"] and d["validated"]
        if d["bound"] is not None and d["objective"] is not None:
            assert d["objective"] <= d["bound"]


flag_values = st.one_of(st.integers(-3, 3).map(str), st.sampled_from(
    ["0.5", "1e400", "-0", "nan", "inf", "x", "99999999999999999999", "2.5", ""]))


@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
@given(method=methods, seed=flag_values, limit=flag_values, threads=flag_values,
       warm=st.sampled_from(["none", "greedy2", "lazy", "nope", "ils"]),
       budget=budgets, tr=st.sampled_from(["0", "150", "-1", "nan", "1e308"]))
def test_fuzz_solve_flags(method, seed, limit, threads, warm, budget, tr):
    argv = ["solve", "@example", "--budget", budget, "--method", method, "--seed", seed,
            "--tr", tr, "--json"]
    if method in ("lazy", "mtz"):
        argv += ["--time-limit", limit, "--threads", threads, "--warm-start", warm]
    elif method == "ils":  # a count: a limit alone runs until it (99999999999999999999 s)
        argv += ["--time-limit", limit, "--option", "iterations=50"]
    code, out, err = run_cli(*argv)
    assert_contract(code, out, err, tuple(argv))
    if code == 0:
        d = json.loads(out)
        inst = load_instance("@example", None, float(tr))
        if d["route"] is not None:
            assert evaluate(inst, d["problem"], d["budget"], d["route"]).objective == (
                d["objective"])
