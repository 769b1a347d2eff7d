"""Benchmark of the heuristics (run on demand; results go to benchmarks/results/).

Usage::

    python benchmarks/heuristics_quality.py [--quick] [--out benchmarks/results]

Parts (each row of ``heuristics_quality.csv`` says which):
1. ``speed``: greedy1, greedy2, yang, yang-packets at n = 100 and 1000 (BC-TSP and BC-CSP);
2. ``marl-network1``: MARL with the thesis defaults on the thesis's Network1 at 0.5, 1 and
   2 kWh (100 J/m), 5 seeds, next to greedy2 in the same run; the thesis's Java simulator
   took 11 s, 46 s and 91 s on this machine (issue 4);
3. ``marl-small``: MARL against the exact optimum (``lazy``) on thesis-small instances
   at 50, 70, 90 and 110 Wh over 10 seeds;
   parts 2 and 3 run ``marl`` (learned route polished by local search) and ``marl-no-ls``
   (``local_search=False``, the thesis's algorithm alone) side by side;
4. ``ils-random``: ILS (time limit 2 s) against ``lazy`` (60 s) on 100-sensor random
   instances at 40 km;
5. ``ils-oplib``: ILS (time limit 2 s) on the OPLib instances with n <= 152 against the
   EA4OP values of ``known_values.csv``.
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import time
from pathlib import Path

from _results import write_rows  # noqa: I001  (benchmarks/ is the script's folder)

from dcr_opt import generate, generate_preset, read_instance, solve
from dcr_opt.data import network_path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "benchmarks"


def timed(*args, **kw):
    t = time.perf_counter()
    r = solve(*args, **kw)
    return r, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer seeds and instances")
    ap.add_argument("--parts", default="speed,marl-network1,marl-small,ils-random,ils-oplib",
                    help="comma-separated parts to run (default: all)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []

    def emit(row: dict) -> None:
        rows.append(row)
        print(json.dumps(row), flush=True)

    parts = set(args.parts.split(","))
    warm = generate(5, 100, 100, seed=0)
    for m in ("greedy1", "greedy2", "yang", "yang-packets", "marl", "ils"):
        solve(warm, "tsp", 200.0, m)  # imports, numba cache: not part of any timing
    for n, budget in ((100, 40_000.0), (1000, 60_000.0)) if "speed" in parts else ():
        inst = generate(n, 10_000, 10_000, seed=1)
        for problem in ("tsp", "csp"):
            for m in ("greedy1", "greedy2", "yang", "yang-packets"):
                r, dt = timed(inst, problem, budget, m)
                emit({"part": "speed", "instance": inst.name, "n": n, "problem": problem,
                      "method": m, "objective": r.objective, "runtime_s": round(dt, 4)})

    net = read_instance(network_path("Network1"))
    seeds = range(3) if args.quick else range(5)
    variants = (("marl", {}), ("marl-no-ls", {"local_search": False}))
    for b in ("0.5kWh", "1kWh", "2kWh") if "marl-network1" in parts else ():
        g, _ = timed(net, "tsp", b, "greedy2")
        for label, extra in variants:
            vals, times = [], []
            for seed in seeds:
                r, dt = timed(net, "tsp", b, "marl", seed=seed, **extra)
                vals.append(r.objective)
                times.append(dt)
            emit({"part": "marl-network1", "instance": "Network1", "budget": b, "method": label,
                  "mean_objective": statistics.mean(vals), "objectives": vals,
                  "greedy2": g.objective, "mean_runtime_s": round(statistics.mean(times), 3),
                  "max_runtime_s": round(max(times), 3)})

    small_seeds = range(3) if args.quick else range(10)
    for wh in (50, 70, 90, 110) if "marl-small" in parts else ():
        gaps: dict[str, list[float]] = {label: [] for label, _ in variants}
        for seed in small_seeds:
            inst = generate_preset("thesis-small", seed)
            opt = solve(inst, "tsp", f"{wh}Wh", "lazy", time_limit=120, warm_start="ils")
            ref = opt.bound if opt.bound is not None else opt.objective
            for label, extra in variants:
                r = solve(inst, "tsp", f"{wh}Wh", "marl", seed=seed, **extra)
                gaps[label].append((ref - r.objective) / ref if ref else 0.0)
                emit({"part": "marl-small", "instance": inst.name, "budget": f"{wh}Wh",
                      "method": label, "objective": r.objective, "exact": opt.objective,
                      "exact_status": opt.status.value, "gap_to_bound": gaps[label][-1]})
        for label, _ in variants:
            emit({"part": "marl-small-mean", "budget": f"{wh}Wh", "method": label,
                  "mean_gap": statistics.mean(gaps[label])})

    rs_seeds = range(1, 4) if args.quick else range(1, 11)
    gaps = []
    for seed in rs_seeds if "ils-random" in parts else ():
        inst = generate(100, 10_000, 10_000, seed=seed, name=f"random100-s{seed}")
        opt = solve(inst, "tsp", 40_000.0, "lazy", time_limit=60, warm_start="ils")
        r, dt = timed(inst, "tsp", 40_000.0, "ils", seed=seed, time_limit=2.0, iterations=10**6)
        gaps.append((opt.objective - r.objective) / opt.objective)
        emit({"part": "ils-random", "instance": inst.name, "method": "ils",
              "objective": r.objective, "runtime_s": round(dt, 2), "lazy": opt.objective,
              "lazy_status": opt.status.value, "lazy_bound": opt.bound,
              "gap_to_lazy": gaps[-1]})
    if gaps:
        emit({"part": "ils-random-mean", "mean_gap_to_lazy": statistics.mean(gaps)})

    gaps = []
    with open(SHARED / "known_values.csv", encoding="utf-8") as fh:
        recs = [r for r in csv.DictReader(fh) if r["family"].startswith("OPLib")
                and int(r["n"]) <= 152]
    if args.quick:
        recs = recs[:6]
    if "ils-oplib" not in parts:
        recs = []
    for rec in recs:
        inst = read_instance(SHARED / rec["local_instance_file"])
        known = float(rec["optimal_or_best_value"])
        r, dt = timed(inst, "tsp", float(inst.budget), "ils", seed=1, time_limit=2.0,
                      iterations=10**6)
        gaps.append((known - r.objective) / known)
        emit({"part": "ils-oplib", "instance": rec["instance"], "n": inst.size, "method": "ils",
              "objective": r.objective, "known": known, "gap_to_known": gaps[-1],
              "runtime_s": round(dt, 2)})
    if gaps:
        emit({"part": "ils-oplib-mean", "mean_gap_to_known": statistics.mean(gaps)})
    name = ("heuristics_quality.csv" if len(parts) == 5
            else f"heuristics_{'_'.join(sorted(parts))}.csv")
    write_rows(rows, args.out / name)


if __name__ == "__main__":
    main()
