"""Time-limited exact runs against greedy2 (run on demand; results go to benchmarks/results/).

Usage::

    python benchmarks/exact_time_limited.py [--quick] [--time-limit 10] [--jobs 2]

On 10 random fields of 100-120 sensors (10 km x 10 km, budgets 30-40 km, Tr 0 m on the
even seeds and 500 m on the odd ones), both problems, ``lazy`` and ``mtz`` on HiGHS and CBC
with a time limit: the default run (its default warm start, an ils run) next to
``--warm-start none``, and greedy2's own objective. The default run must never return less
than greedy2. Each run is
its own process (``dcr-opt solve --json``), as a user would run it, so wall clock includes
start-up; ``runtime_s`` is the algorithm's. ``--jobs 2`` runs two at once on a 2-core
machine (each single-threaded).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from _results import write_rows  # noqa: I001  (benchmarks/ is the script's folder)

from dcr_opt import generate, solve
from dcr_opt.formats import write_json

ROOT = Path(__file__).resolve().parents[1]


def fields(count: int) -> list[tuple[object, float]]:
    out = []
    for seed in range(1, count + 1):
        n = 100 + (seed * 7) % 21  # 100..120
        tr = 0.0 if seed % 2 == 0 else 500.0
        budget = 30_000.0 + 10_000.0 * ((seed * 3) % 11) / 10  # 30..40 km
        out.append((generate(n, 10_000, 10_000, seed=seed, transmission_range=tr), budget))
    return out


def one(path: str, problem: str, budget: float, method: str, solver: str, warm: str | None,
        limit: float) -> dict:
    argv = [sys.executable, "-m", "dcr_opt.cli", "solve", path, "--problem", problem,
            "--budget", f"{budget:g}", "--method", method, "--solver", solver,
            "--time-limit", str(limit), "--json"]
    if warm is not None:
        argv += ["--warm-start", warm]
    t = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if proc.returncode not in (0, 1):
        return {"status": "cli-error", "error": proc.stderr.strip()[-300:], "wall_s": wall}
    d = json.loads(proc.stdout)
    return {"status": d["status"], "objective": d["objective"], "bound": d["bound"],
            "runtime_s": round(d["runtime_s"], 3), "wall_s": round(wall, 3),
            "route_source": d["stats"].get("route_source")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 fields, HiGHS only")
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out",
                    default=str(ROOT / "benchmarks" / "results" / "exact_time_limited"))
    args = ap.parse_args()
    cases = fields(2 if args.quick else 10)
    solvers = ["highs"] if args.quick else ["highs", "cbc"]
    tmp = Path(tempfile.mkdtemp(prefix="dcr-tl-"))
    jobs = []
    greedy: dict[tuple[str, str], int] = {}
    for inst, budget in cases:
        path = tmp / f"{inst.name}-tr{inst.transmission_range:g}.json"
        write_json(inst, path)
        for problem in ("tsp", "csp"):
            greedy[inst.name, problem] = solve(inst, problem, budget, "greedy2").objective
            for method in ("lazy", "mtz"):
                for solver in solvers:
                    for warm in (None, "none"):
                        jobs.append((inst, budget, str(path), problem, method, solver, warm))

    def run(job):
        inst, budget, path, problem, method, solver, warm = job
        row = one(path, problem, budget, method, solver, warm, args.time_limit)
        g = greedy[inst.name, problem]
        row.update(part="time-limited", instance=inst.name, n=inst.n_sensors,
                   tr=inst.transmission_range, budget=budget, problem=problem, method=method,
                   solver=solver, warm_start="default" if warm is None else warm,
                   time_limit=args.time_limit, greedy2=g,
                   at_least_greedy2=None if row.get("objective") is None
                   else row["objective"] >= g)
        print(row["instance"], problem, method, solver, row["warm_start"], row["status"],
              row.get("objective"), "greedy2", g, flush=True)
        return row

    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        rows = list(pool.map(run, jobs))
    default = [r for r in rows if r["warm_start"] != "none"]
    bare = [r for r in rows if r["warm_start"] == "none"]
    summary = {"part": "summary", "runs_default": len(default),
               "default_below_greedy2": sum(r["at_least_greedy2"] is not True for r in default),
               "runs_none": len(bare),
               "none_below_greedy2": sum(r["at_least_greedy2"] is not True for r in bare),
               "max_wall_s": max(r["wall_s"] for r in rows), "time_limit": args.time_limit}
    print(summary)
    write_rows(rows + [summary], Path(args.out) / (
        "exact_time_limited_quick.csv" if args.quick else "exact_time_limited.csv"))


if __name__ == "__main__":
    main()
