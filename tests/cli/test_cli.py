import json
import subprocess
import sys

import pytest

from ..conftest import run_main as run


def test_solve_json_fields(capsys):
    code, out, _ = run(capsys, "solve", "@example", "--problem", "csp", "--budget", "60Wh",
                       "--json")
    assert code == 0
    d = json.loads(out)
    for key in ("problem", "method", "solver", "status", "objective", "bound", "gap", "route",
                "length", "budget", "runtime_s"):
        assert key in d
    assert d["problem"] == "csp" and d["route"][0] == 0 and d["route"][-1] == 0
    assert d["bound"] is None and d["gap"] is None and d["length"] <= d["budget"]


def test_solve_uses_instance_default_budget(capsys):
    code, out, _ = run(capsys, "solve", "@example", "--json")
    assert code == 0 and json.loads(out)["budget"] == pytest.approx(60 * 36.0)


def test_validate_good_and_bad(capsys):
    code, out, _ = run(capsys, "validate", "@example", "--budget", "60Wh", "0", "8", "3", "0",
                       "--json")
    assert code == 0 and json.loads(out)["valid"]
    code, _, err = run(capsys, "validate", "@example", "--budget", "60Wh", "0", "8", "8", "0")
    assert code == 2 and "repeats" in err and "Traceback" not in err


def test_generate_writes_json(tmp_path, capsys):
    out = tmp_path / "g.json"
    code, _, _ = run(capsys, "generate", "--preset", "thesis-small", "--seed", "4", "-o", str(out))
    assert code == 0
    code, o2, _ = run(capsys, "solve", str(out), "--budget", "50Wh", "--json")
    assert code == 0 and json.loads(o2)["instance"] == "thesis-small-s4"


@pytest.mark.parametrize("argv, needle", [
    (["solve", "/nonexistent.json", "--budget", "1"], "no such file"),
    (["solve", "@example", "--method", "nope"], "unknown method"),
    (["solve", "@example", "--budget=-5Wh"], "budget"),
    (["solve", "@example", "--budget", "3 parsecs"], "unit"),
    (["solve", "@nope"], "built-in"),
    (["solve", "@example", "--method", "greedy2", "--solver", "highs"], "does not take"),
    (["generate", "--n", "5", "--packets", "9:1"], "packet range"),
])
def test_errors_are_one_line_exit_2(capsys, argv, needle):
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert needle in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("method", ["greedy2", "lazy"])
def test_a_budget_shorter_than_the_start_end_distance_exits_2(tmp_path, capsys, method):
    from dcr_opt import Instance
    from dcr_opt.formats import write_json

    p = tmp_path / "open.json"
    write_json(Instance.from_points("open", (0, 0), [(1, 3, 4, 10)], end=(100, 0)), p)
    code, out, err = run(capsys, "solve", str(p), "--budget", "50", "--method", method,
                         "--json")
    assert code == 2 and out == ""
    assert "shorter than the start-end distance 100" in err
    assert len(err.strip().splitlines()) == 1
    code, _, _ = run(capsys, "solve", str(p), "--budget", "150", "--method", method)
    assert code == 0


@pytest.mark.parametrize("content, needle", [
    ('{"name": "x", "depot": {"x": 0, "y": 0}, "transmission_range": 1, '
     '"nodes": [{"id": 1, "x": NaN, "y": 0, "packets": 1}]}', "finite"),
    ('{"name": "x", "depot": {"x": 0, "y": 0}, "transmission_range": 1, '
     '"nodes": [{"id": 1, "x": 1, "y": 0, "packets": -4}]}', "packets"),
    ('{"name": "x", "depot"', "malformed"),
])
def test_bad_files_exit_2(tmp_path, capsys, content, needle):
    p = tmp_path / "bad.json"
    p.write_text(content)
    code, _, err = run(capsys, "solve", str(p), "--budget", "10")
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1


def test_argparse_errors_exit_2():
    proc = subprocess.run([sys.executable, "-m", "dcr_opt.cli", "solve", "@example",
                           "--problem", "vrp"], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_methods_lists_registered(capsys):
    code, out, _ = run(capsys, "methods")
    assert code == 0 and "greedy2" in out and "solvers:" in out


def test_terminal_table_fits_100_columns():
    from dcr_opt.cli import terminal_table

    cols = ("method", "runs", "optimal", "errors", "sgm_runtime_s", "mean_gap",
            "mean_gap_to_best")
    rows = [["marl[agents=5,episodes=10000,alpha=0.1,gamma=0.3,q0=0.9]", "8", "0", "0", "0.11",
             "", "0"], ["greedy2", "8", "0", "0", "0.0004", "", "0.141"]]
    lines = terminal_table(cols, rows).splitlines()
    assert all(len(line) <= 100 for line in lines) and lines[2].startswith("greedy2 ")
    assert lines[1].split()[0].endswith("\u2026")  # cut, not wrapped into the next column
