from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("DCR_OPT_SHARED", ROOT.parent / "shared"))
BENCH = SHARED / "benchmarks"


@pytest.fixture(scope="session")
def bench() -> Path:
    if not BENCH.is_dir():
        pytest.skip(f"shared benchmarks not found at {BENCH} (set DCR_OPT_SHARED)")
    return BENCH


# --------------------------------------------------------------------------- shared cases
#: Names of the exact-method grid's cases (for ``parametrize``; the instances come from the
#: ``grid_case`` fixture).
GRID_CASES = ("n12-path", "n12-s0", "n12-s1")

#: Licensed solvers the exact tests also run where their package is installed (the pip
#: gurobipy wheel solves these small cases without a licence file).
OPTIONAL_SOLVERS = [s for s, mod in (("gurobi", "gurobipy"),)
                    if importlib.util.find_spec(mod) is not None]


def _grid_cases():
    from dcr_opt import Instance, generate

    path = generate(12, 1000, 1000, seed=7, transmission_range=150)
    ends = Instance.from_points("path", (0, 0), [(int(path.ids[i]), *path.xy[i],
                                                  int(path.packets[i])) for i in path.sensors],
                                end=(1000, 1000), transmission_range=150)
    return {"n12-s0": (generate(12, 1000, 1000, seed=0, transmission_range=150), 1800.0),
            "n12-s1": (generate(12, 1000, 1000, seed=1, transmission_range=150), 1800.0),
            "n12-path": (ends, 2100.0)}


@pytest.fixture(scope="session")
def grid_cases():
    """The exact grid's cases, ``name -> (instance, budget)``: two closed tours through 12
    random sensors (Tr 150 m, 1.8 km) and one start != end path (2.1 km)."""
    return _grid_cases()


@pytest.fixture(scope="session")
def optimum():
    """``optimum(instance, problem, budget)``: the Held-Karp brute-force optimum
    (``tests/brute.py``), computed once per case for the whole session."""
    from .brute import brute_force

    cache: dict = {}

    def get(instance, problem, budget):
        key = (instance.content_hash(), str(problem), float(budget))
        if key not in cache:
            cache[key] = brute_force(instance, problem, budget)
        return cache[key]

    return get


def run_main(capsys, *argv: str) -> tuple[int, str, str]:
    """``dcr-opt ARGV`` in this process: (exit code, stdout, stderr)."""
    from dcr_opt.cli import main

    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err
