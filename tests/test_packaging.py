"""The wheel, the README's commands in a fresh virtual environment, and what a CLI call imports
and compiles (slow: real venvs and processes)."""

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_wheel_ships_namespaced_packages(tmp_path):
    """The wheel holds ``dcr_opt.models``/``dcr_opt.heuristics`` and the packaged data, and
    installs on its own. (The README test runs the CLI and the main job from ``pip install
    .``, which installs this same wheel.) It is built from a copy of the sources: pip builds
    in the source tree, where the README test may build at the same time (``pytest -n``)."""
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".git", "build", "dist", "site", "*.egg-info", "__pycache__", ".*cache", ".venv"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-q",
                    "-w", str(tmp_path / "dist")], check=True)
    wheel = next((tmp_path / "dist").glob("dcr_opt-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names}
    assert "models" not in tops and "heuristics" not in tops
    assert "dcr_opt/models/__init__.py" in names and "dcr_opt/heuristics/greedy.py" in names
    assert "dcr_opt/data/example.json" in names and "dcr_opt/data/networks/N1.txt" in names
    assert "dcr_opt/data/oplib/ea4op/eil51-gen1-50.sol" in names  # the tests' EA4OP routes
    assert "dcr_opt/data/tsiligirides/tsiligirides_problem_1_budget_05.txt" in names
    # pyproject.toml lists the packages: every folder with an __init__.py ships, under dcr_opt/
    for top, inside in (("dcr_opt", "dcr_opt"), ("models", "dcr_opt/models"),
                        ("heuristics", "dcr_opt/heuristics")):
        for init in (ROOT / top).rglob("__init__.py"):
            shipped = f"{inside}/{init.relative_to(ROOT / top).as_posix()}"
            assert shipped in names, shipped

    venv = _venv_with_parent_deps(tmp_path)
    py = venv / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--ignore-installed",
                    str(wheel)], check=True)
    code = ("import dcr_opt, dcr_opt.models, dcr_opt.heuristics, importlib.util as u, sys;"
            "assert dcr_opt.__file__.startswith(sys.prefix), dcr_opt.__file__;"
            "assert u.find_spec('models') is None and u.find_spec('heuristics') is None;"
            "from dcr_opt.registry import methods; assert 'greedy2' in methods()")
    subprocess.run([str(py), "-c", code], check=True, cwd=tmp_path)
    out = subprocess.run([str(venv / "bin" / "dcr-opt"), "solve", "@example", "--json"],
                         check=True, capture_output=True, text=True, cwd=tmp_path)
    assert '"validated": true' in out.stdout


def _venv_with_parent_deps(tmp_path: Path) -> Path:
    """A fresh venv whose heavy dependencies come from the running interpreter's
    site-packages (a plain path entry: its .pth files, such as an editable install's
    finder, are not processed)."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()"
                           "['purelib'])"], check=True, capture_output=True, text=True)
    parent = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    Path(site.stdout.strip(), "_parent_deps.pth").write_text("\n".join(sorted(parent)) + "\n")
    return venv


@pytest.mark.slow
def test_readme_commands_in_order_then_cli_from_elsewhere(tmp_path):
    """The README's main-job command, then its test command's install, in one venv.

    The main job here is a smaller gap-report than the built-in one (same code paths: numba
    kernels compiled and cached, exact runs, the store and the report); then ``pip install
    -e '.[test]'`` on top, and the CLI from another folder. numba's cache must land in the
    user cache (``$HOME/.cache/dcr-opt``), never inside the installed package, where it
    once shadowed the editable install.
    """
    venv = _venv_with_parent_deps(tmp_path)
    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items()
           if k not in ("DCR_OPT_CACHE_DIR", "NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env.update(HOME=str(home), PATH=f"{venv / 'bin'}:{env.get('PATH', '')}",
               VIRTUAL_ENV=str(venv))
    pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "-q"]
    subprocess.run([*pip, "."], check=True, cwd=ROOT, env=env)
    subprocess.run(["dcr-opt", "gap-report", "@example", "--budgets", "30Wh",
                    "--methods", "greedy2,ils,lazy", "--option", "ils.iterations=300",
                    "--out", str(tmp_path / "gr"),
                    "--quiet", "--no-plots", "--jobs", "1"], check=True, cwd=tmp_path, env=env,
                   capture_output=True)
    site = Path(subprocess.run([str(venv / "bin" / "python"), "-c", "import sysconfig; "
                                "print(sysconfig.get_paths()['purelib'])"], check=True,
                               capture_output=True, text=True).stdout.strip())
    leftovers = [p for p in (site / "dcr_opt").rglob("*") if p.suffix in (".nbi", ".nbc")]
    assert not leftovers, leftovers
    assert list((home / ".cache" / "dcr-opt" / "numba").rglob("*.nbi"))
    subprocess.run([*pip, "-e", ".[test]"], check=True, cwd=ROOT, env=env)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = subprocess.run(["dcr-opt", "--version"], check=True, capture_output=True, text=True,
                         cwd=elsewhere, env=env)
    assert out.stdout.startswith("dcr-opt ")
    # greedy2: a stale dcr_opt folder left in site-packages shadows the editable install
    # on any import; compiling the kernels once more (new source paths) would add nothing
    run = subprocess.run(["dcr-opt", "solve", "@example", "--budget", "30Wh", "--method",
                          "greedy2", "--json"], check=True, capture_output=True, text=True,
                         cwd=elsewhere, env=env)
    assert '"validated": true' in run.stdout


#: Runs the CLI with numba's compile events recorded; prints ``{kernel: signatures}``.
_COUNTING_CLI = """
import collections, json, sys
from numba.core import event
from dcr_opt.cli import main
with event.install_recorder("numba:compile") as rec:
    code = main(sys.argv[1:])
seen = collections.defaultdict(set)
for _, e in rec.buffer:
    if e.is_start:
        f = e.data["dispatcher"].py_func
        if (f.__module__ or "").startswith("dcr_opt"):
            seen[f.__module__ + "." + f.__name__].add(str(e.data["args"]))
print(json.dumps({k: len(v) for k, v in seen.items()}), file=sys.stderr)
sys.exit(code)
"""


@pytest.mark.slow
def test_runtime_excludes_compilation(tmp_path):
    """A cold numba cache: the process compiles, ``runtime_s`` stays the algorithm's
    milliseconds, and every kernel is compiled for one signature only (numba compiled a
    kernel once more for each literal argument, ``-1`` or ``True``, and the whole set took
    2-2.5 minutes to compile; now it is about half a minute)."""
    import json
    import time

    env = dict(os.environ, DCR_OPT_CACHE_DIR=str(tmp_path / "cache"))
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _COUNTING_CLI, "solve", "@example", "--budget",
                          "40Wh", "--method", "ils", "--json"], check=True,
                         capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    runtime = json.loads(out.stdout)["runtime_s"]
    assert list((tmp_path / "cache" / "numba").rglob("*.nbi"))  # it did compile, there
    assert runtime < 0.25 * wall, (runtime, wall)
    signatures = json.loads(out.stderr.strip().splitlines()[-1])
    kernels = {k: n for k, n in signatures.items() if ".kernels." in k}
    assert len(kernels) > 20 and set(kernels.values()) == {1}, signatures


def test_importing_a_folder_under_its_bare_name_is_a_clear_error():
    for name in ("heuristics", "models"):
        proc = subprocess.run([sys.executable, "-c", f"import dcr_opt, {name}"], cwd=ROOT,
                              capture_output=True, text=True)
        assert proc.returncode != 0
        last = proc.stderr.strip().splitlines()[-1]
        assert last.startswith("ImportError") and f"dcr_opt.{name}" in last, last


#: What a CLI call must not import unless a method that needs it runs.
HEAVY = ("pyomo", "numba", "pyscipopt", "highspy", "pulp", "cvxpy", "matplotlib")


def _imported_after(code: str) -> list[str]:
    probe = (f"import sys\n{code}\n"
             f"print('HEAVY:' + ' '.join(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True,
                         text=True)
    line = next(x for x in out.stdout.splitlines() if x.startswith("HEAVY:"))
    return line[len("HEAVY:"):].split()


def test_listing_methods_and_a_greedy_solve_import_nothing_heavy():
    """Methods and solvers are registered by name; Pyomo, numba and the solver libraries
    load only when a method that needs them runs (start-up of every CLI call)."""
    assert _imported_after(
        "from dcr_opt.cli import main\nmain(['methods'])\n"
        "main(['solve', '@example', '--budget', '40Wh', '--method', 'greedy2', '--json'])\n"
        "main(['solve', '@example', '--budget', '40Wh', '--method', 'greedy1', '--problem', "
        "'csp'])") == []
    assert "numba" in _imported_after(
        "from dcr_opt.cli import main\n"
        "main(['solve', '@example', '--budget', '40Wh', '--method', 'ils'])")
    exact = _imported_after(
        "from dcr_opt.cli import main\n"
        "main(['solve', '@example', '--budget', '40Wh', '--method', 'mtz', '--warm-start', "
        "'none'])")
    # the default solver is scip: HiGHS stays unloaded (mtz has no priced root)
    assert "pyomo" in exact and "pyscipopt" in exact and "highspy" not in exact
