"""Benchmark of the heuristics (run on demand; results go to
benchmarks/results/heuristics_quality/).

Usage::

    python benchmarks/heuristics_quality.py [--quick] [--out DIR]

Parts (each row of ``heuristics_quality.csv`` says which):
1. ``speed``: greedy1, greedy2, yang, yang-packets at n = 100 and 1000 (BC-TSP and BC-CSP);
2. ``marl-network1``: MARL with the thesis defaults on the thesis's Network1 at 0.5, 1 and
   2 kWh (100 J/m), 5 seeds, next to greedy2 in the same run; the thesis's Java simulator
   took 11 s, 46 s and 91 s on this machine (issue 4);
3. ``marl-small``: MARL against the exact optimum (``lazy`` on ``--reference-solver``,
   120 s; where it is not proved, against its bound) on thesis-small instances at 50, 70,
   90 and 110 Wh over 10 seeds;
   parts 2 and 3 run ``marl`` (learned route polished by local search) and ``marl-no-ls``
   (``local_search=False``, the thesis's algorithm alone) side by side;
4. ``ils-random``: ILS (time limit 2 s) against ``lazy`` (60 s) on 100-sensor random
   instances at 40 km;
5. ``ils-oplib``: ILS (time limit 2 s) on the OPLib instances with n <= 152 against the
   EA4OP values of ``known_values.csv``;
6. ``scale`` (not in the default set; ``--parts scale``): ILS on the OPLib Gen1-3 instances
   with 400 <= n <= 1002 at ``--scale-seconds`` (default 60) and on the larger ones
   (``--large``, comma-separated names, default 1379, 3038 and 7397 nodes of Gen1) at
   ``--large-seconds`` (default 300), each run in a fresh process (peak RSS reported, numba
   compiled before the clock starts), next to PyVRP (``pip install pyvrp``) at the same
   limit when it imports: ``--jobs 2`` runs ours and the peer side by side;
7. ``scale-csp`` (not in the default set): BC-CSP with ``ils`` (``--csp-seconds``, default
   10) on the thesis's T1-T5 (Tr 200 m, 200 and 600 Wh) and Network1 (Tr 500 m, 1 kWh),
   against the exact values and bounds of the ``exact_scale.csv`` files where a run proved
   or bounded them, and on OPLib geometry with a transmission range about the mean node spacing
   (rd400 Tr 50, pr1002 Tr 400, pcb3038 Tr 60, pla7397 Tr 700, the files' budgets), next
   to Greedy 2; each run a fresh ``dcr-opt solve`` process (peak RSS reported);
8. ``scale-time-limit``: ``ils`` with a 1 s limit on the ``--large`` instances (wall clock
   of the method, ``runtime_s``, against the limit);
9. ``best-known`` (``--parts best-known --jobs 2``): ``ils`` (seed 1, ``--best-known-seconds``,
   default 10) on every OPLib Gen1-3 file with ``--min-n`` <= n <= ``--max-n`` (default
   0-400), each a fresh
   ``dcr-opt solve`` process, against the best-known values of ``best_known.csv`` (raised to
   any optimum this project proved) and EA4OP's; resumable, its own CSV
   (``heuristics_best-known.csv``; ``_nMIN-MAX`` with ``--min-n``, ``_threadsN`` with
   ``--threads N``); ``--peer`` runs PyVRP on each file too (beside ours with
   ``--jobs 2``); a route above the best-known value is saved in
   ``--routes`` (default ``benchmarks/results/best-routes/``) as an OPLib solution file.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from _results import add_data_option, data_dir, write_rows  # noqa: I001  (benchmarks/ is the script's folder)

from dcr_opt import evaluate, generate, generate_preset, read_instance, solve
from dcr_opt.data import network_path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_PARTS = "speed,marl-network1,marl-small,ils-random,ils-oplib"
SHARED = data_dir()


def timed(*args, **kw):
    t = time.perf_counter()
    r = solve(*args, **kw)
    return r, time.perf_counter() - t


def _child(kind: str, path: str, seconds: float) -> None:
    """One scale run in this (fresh) process; prints a JSON line."""
    inst = read_instance(Path(path))
    budget = float(inst.budget)
    if kind == "ils":
        from dcr_opt.heuristics.ils import warm_up

        warm_up()  # numba compiled (or loaded) before the clock starts
        t = time.perf_counter()
        r = solve(inst, "tsp", budget, "ils", seed=1, time_limit=seconds)
        print(json.dumps({"objective": r.objective, "runtime_s": r.runtime_s,
                          "wall_s": time.perf_counter() - t}))
    else:
        sys.path.insert(0, str(Path(__file__).parent))
        from pyvrp_peer import pyvrp_route

        t = time.perf_counter()
        value, _ = pyvrp_route(inst, budget, seconds, seed=1)
        print(json.dumps({"objective": value, "runtime_s": time.perf_counter() - t,
                          "wall_s": time.perf_counter() - t}))


def _run_child(kind: str, path: Path, seconds: float) -> dict:
    """Run :func:`_child` in a fresh process; add its own peak RSS (``os.wait4``)."""
    proc = subprocess.Popen([sys.executable, __file__, "--child", kind, str(path),
                             str(seconds)], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0 or not out.strip():
        return {"error": f"exit code {proc.returncode}"}
    row = json.loads(out.strip().splitlines()[-1])
    row["peak_rss_mb"] = round(usage.ru_maxrss / 1024, 1)  # Linux: KiB
    return row


def known_value(rec: dict) -> tuple[float, str]:
    """The EA4OP value of a ``known_values.csv`` row, and where it comes from. A stale one
    (computed on scores the library changed later: nrw1379-gen3) is replaced by the score
    of EA4OP's own route re-scored on the current instance file."""
    if not rec["value_status"].startswith("STALE"):
        return float(rec["optimal_or_best_value"]), "published"
    from dcr_opt.formats.oplib import parse_solution

    gen = rec["family"].split()[-1]
    sol = parse_solution((SHARED / "oplib" / "solutions" / "ea4op" / gen /
                          f"{rec['instance']}.sol").read_text())
    inst = read_instance(SHARED / rec["local_instance_file"])
    ev = evaluate(inst, "tsp", float(inst.budget), sol.route)
    return float(ev.objective), "EA4OP route re-scored (published value stale)"


def _run_cli(argv: list[str]) -> dict:
    """``dcr-opt solve ... --json`` in a fresh process; its result and own peak RSS."""
    entry = "import sys; from dcr_opt.cli import main; sys.exit(main())"
    proc = subprocess.Popen([sys.executable, "-c", entry, "solve", *argv, "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0 or not out.strip():
        return {"error": f"exit code {proc.returncode}"}
    res = json.loads(out)
    return {"objective": res["objective"], "runtime_s": res["runtime_s"],
            "peak_rss_mb": round(usage.ru_maxrss / 1024, 1)}


def best_known_values(shared: Path = SHARED) -> dict[str, dict]:
    """Per OPLib Gen1-3 instance (``rd400-gen1-50``): the best-known value of
    ``best_known.csv`` (Santini's 2019 table), raised to any optimum this project proved
    (``benchmarks/results/exact_scale/*/exact_scale.csv``), EA4OP's published value, and
    whether the table's values are for scores the library changed later (``stale``)."""
    from dcr_opt.formats.oplib import STALE_GEN3

    out: dict[str, dict] = {}
    with open(shared / "best_known.csv", encoding="utf-8") as fh:
        for rec in csv.DictReader(fh):
            base, gen = rec["instance"].split("-")[:2]
            out[rec["instance"]] = {"best_known": float(rec["best_known"]),
                                    "source": "best_known.csv",
                                    "ea4op": float(rec["ea4op"]) if rec["ea4op"] else None,
                                    "stale": gen == "gen3" and base in STALE_GEN3}
    for path in sorted((ROOT / "benchmarks" / "results" / "exact_scale").rglob("*.csv")):
        with open(path, encoding="utf-8") as fh:
            for rec in csv.DictReader(fh):
                known = out.get(rec.get("case", ""))
                if (known and rec.get("status") == "optimal" and rec.get("problem") == "tsp"
                        and float(rec["objective"]) > known["best_known"]):
                    known.update(best_known=float(rec["objective"]), source=str(path.name))
    return out


def _best_known(args, emit) -> None:
    """``best-known``: ``ils`` on every OPLib Gen1-3 file with ``--min-n`` <= n <=
    ``--max-n`` at ``--best-known-seconds`` with ``--threads``, each a fresh ``dcr-opt
    solve`` process (``--jobs`` at once), against the best-known values; with ``--peer``
    PyVRP too, its run of a file beside ours. Resumable (a case and method in the CSV is
    not run again). A route of ours above the best-known value is kept as
    ``best-routes/NAME.sol``."""
    import shutil
    import tempfile

    known = best_known_values()
    files = sorted(p for gen in ("gen1", "gen2", "gen3")
                   for p in (SHARED / "oplib" / "instances" / gen).glob("*.oplib"))
    kinds = ("ils", "pyvrp") if args.peer else ("ils",)
    todo = []
    for path in files:
        with open(path, encoding="utf-8") as fh:
            n = next(int(line.split(":")[1]) for line in fh if line.startswith("DIMENSION"))
        if args.min_n <= n <= args.max_n and path.stem in known:
            todo += [(path, n, kind) for kind in kinds]
    stem = ("heuristics_best-known" if args.min_n == 0 else
            f"heuristics_best-known_n{args.min_n}-{args.max_n}")
    out = args.out / (stem + (f"_threads{args.threads}" if args.threads > 1 else "") + ".csv")
    done: list[dict] = []
    if out.exists():
        with open(out, encoding="utf-8") as fh:
            done = [r for r in csv.DictReader(fh) if r.get("instance")]
    seen = {(r["instance"], r.get("method") or "ils") for r in done}
    todo = [(p, n, kind) for p, n, kind in todo if (p.stem, kind) not in seen]
    routes = args.routes
    lock = threading.Lock()
    tmp = Path(tempfile.mkdtemp(prefix="dcr-opt-best-known-"))
    secs = args.best_known_seconds

    def one(item: tuple[Path, int, str]) -> dict:
        path, n, kind = item
        sol = tmp / f"{path.stem}.sol"
        if kind == "ils":
            cmd = [str(path), "--method", "ils", "--seed", "1", "--time-limit", f"{secs:g}",
                   *(("--threads", str(args.threads)) if args.threads > 1 else ()),
                   "--save-route", str(sol)]
            res = _run_cli(cmd)
            command = "dcr-opt solve " + " ".join(cmd[:-2])
        else:
            res = _run_child("pyvrp", path, secs)
            command = f"benchmarks/pyvrp_peer.py: pyvrp_route(instance, budget, {secs:g}, seed=1)"
        k = known[path.stem]
        row = {"part": "best-known", "instance": path.stem, "n": n, "method": kind,
               "threads": args.threads if kind == "ils" else 1, "seconds": secs,
               "seed": 1, **res, "best_known": k["best_known"], "best_known_source":
               k["source"], "ea4op": k["ea4op"], "stale": k["stale"], "command": command}
        if res.get("objective") is not None:
            obj = float(res["objective"])
            row["gap_to_best_known"] = (k["best_known"] - obj) / k["best_known"]
            row["gap_to_ea4op"] = None if not k["ea4op"] else (k["ea4op"] - obj) / k["ea4op"]
            if kind == "ils" and obj > k["best_known"] and not k["stale"]:
                routes.mkdir(parents=True, exist_ok=True)
                shutil.copy(sol, routes / sol.name)
        with lock:
            done.append(row)
            write_rows(done, out, quiet=True)  # a stopped run keeps what it finished
        emit(row)
        return row

    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        list(pool.map(one, todo))
    for kind in kinds:
        gaps = [float(r["gap_to_best_known"]) for r in done
                if (r.get("method") or "ils") == kind
                and r.get("gap_to_best_known") not in (None, "")
                and str(r.get("stale")) != "True"]
        if gaps:
            print(json.dumps({"part": "best-known-summary", "method": kind,
                              "cases": len(gaps), "mean_gap": statistics.mean(gaps),
                              "worst_gap": max(gaps),
                              "above_best_known": sum(g < 0 for g in gaps)}), flush=True)


def _exact_reference() -> dict[str, tuple[int, float]]:
    """Best objective and smallest bound per BC-CSP case over every ``exact_scale.csv``
    under ``benchmarks/results`` (its folders hold later runs, such as ``csp-cover-cuts``;
    every bound is valid, so the smallest is the best)."""
    ref: dict[str, tuple[int, float]] = {}
    for path in sorted((ROOT / "benchmarks" / "results").rglob("exact_scale.csv")):
        with open(path, encoding="utf-8") as fh:
            for row in csv.DictReader(fh):
                if row["part"] != "csp" or not row["objective"]:
                    continue
                obj, bound = int(float(row["objective"])), float(row["bound"] or "inf")
                old = ref.get(row["case"], (0, float("inf")))
                ref[row["case"]] = (max(old[0], obj), min(old[1], bound))
    return ref


def _scale_csp(args, emit) -> None:
    ref = _exact_reference()
    cases = [(f"T{i}@{b}", [f"@T{i}", "--tr", "200", "--budget", b])
             for i in range(1, 6) for b in ("200Wh", "600Wh")]
    cases.append(("Network1@1kWh", ["@Network1", "--tr", "500", "--budget", "1kWh"]))
    for name, tr in (("rd400-gen1-50", 50), ("pr1002-gen1-50", 400),
                     ("pcb3038-gen1-50", 60), ("pla7397-gen1-50", 700)):
        path = SHARED / "oplib" / "instances" / "gen1" / f"{name}.oplib"
        cases.append((f"{name}@Tr{tr}", [str(path), "--tr", str(tr)]))
    for case, argv in cases:
        base = [*argv, "--problem", "csp"]
        greedy = _run_cli([*base, "--method", "greedy2"])
        row = _run_cli([*base, "--method", "ils", "--seed", "1", "--time-limit",
                        str(args.csp_seconds)])
        best, bound = ref.get(case, (None, None))
        gap = (None if bound in (None, float("inf")) or "objective" not in row
               else (bound - row["objective"]) / bound)
        emit({"part": "scale-csp", "instance": case, "method": "ils",
              "time_limit": args.csp_seconds, "greedy2": greedy.get("objective"),
              "exact_best": best, "exact_bound": bound, "gap_to_bound": gap, **row})


def _scale_time_limit(args, emit) -> None:
    """A 1 s limit on the ``--large`` instances: is it honoured?"""
    with open(SHARED / "known_values.csv", encoding="utf-8") as fh:
        large = [r for r in csv.DictReader(fh) if r["instance"] in args.large.split(",")]
    for rec in large:
        row = _run_child("ils", SHARED / rec["local_instance_file"], 1.0)
        emit({"part": "scale-time-limit", "instance": rec["instance"], "n": int(rec["n"]),
              "method": "ils", "time_limit": 1.0, **row})


def _scale(args, emit) -> None:
    with open(SHARED / "known_values.csv", encoding="utf-8") as fh:
        recs = [r for r in csv.DictReader(fh) if r["family"] in ("OPLib gen1", "OPLib gen2",
                                                                 "OPLib gen3")]
    mid = [r for r in recs if 400 <= int(r["n"]) <= 1002]
    large = [r for r in recs if r["instance"] in args.large.split(",")]
    try:
        import pyvrp  # noqa: F401
        peer = True
    except ImportError:
        peer = False
    jobs = [(r, args.scale_seconds) for r in mid] + [(r, args.large_seconds) for r in large]
    kinds = ("ils", "pyvrp") if peer else ("ils",)
    gaps: dict[str, list[float]] = {k: [] for k in kinds}
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for rec, seconds in jobs:
            path = SHARED / rec["local_instance_file"]
            futs = {k: pool.submit(_run_child, k, path, seconds) for k in kinds}
            known, source = known_value(rec)
            for kind, fut in futs.items():
                row = fut.result()
                gap = (known - row["objective"]) / known if "objective" in row else None
                if gap is not None and int(rec["n"]) <= 1002:
                    gaps[kind].append(gap)
                emit({"part": "scale", "instance": rec["instance"], "n": int(rec["n"]),
                      "method": kind, "time_limit": seconds, "known": known,
                      "known_source": source, "gap_to_known": gap, **row})
    for kind, g in gaps.items():
        if g:
            emit({"part": "scale-mean", "method": kind, "n_range": "400-1002",
                  "mean_gap_to_known": statistics.mean(g), "worst_gap_to_known": max(g)})


def main() -> None:
    if len(sys.argv) == 5 and sys.argv[1] == "--child":
        _child(sys.argv[2], sys.argv[3], float(sys.argv[4]))
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_data_option(ap)
    ap.add_argument("--quick", action="store_true", help="fewer seeds and instances")
    ap.add_argument("--parts", default=DEFAULT_PARTS,
                    help="comma-separated parts to run (default: all)")
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "heuristics_quality")
    ap.add_argument("--scale-seconds", type=float, default=60.0)
    ap.add_argument("--large-seconds", type=float, default=300.0)
    ap.add_argument("--large", default="nrw1379-gen1-50,pcb3038-gen1-50,pla7397-gen1-50")
    ap.add_argument("--jobs", type=int, default=1, help="runs side by side (scale part)")
    ap.add_argument("--csp-seconds", type=float, default=10.0)
    ap.add_argument("--best-known-seconds", type=float, default=10.0,
                    help="time limit of each run of the best-known part (default 10)")
    ap.add_argument("--max-n", type=int, default=400,
                    help="largest instance of the best-known part (default 400)")
    ap.add_argument("--routes", type=Path, default=ROOT / "benchmarks" / "results" / "best-routes",
                    help="where the best-known part keeps routes above the table")
    ap.add_argument("--min-n", type=int, default=0,
                    help="smallest instance of the best-known part (default 0; above 0 the "
                    "rows go to heuristics_best-known_nMIN-MAX.csv)")
    ap.add_argument("--threads", type=int, default=1,
                    help="ils --threads of the best-known part (default 1; above 1 the rows "
                    "go to a file named ..._threadsN.csv)")
    ap.add_argument("--peer", action="store_true",
                    help="the best-known part also runs PyVRP (pip install pyvrp) on each "
                    "file, beside ours with --jobs 2")
    ap.add_argument("--reference-solver", default="highs",
                    help="solver of the exact references of marl-small and ils-random "
                         "(default highs: its re-solve loop; scip separates in the tree)")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []

    def emit(row: dict) -> None:
        rows.append(row)
        print(json.dumps(row), flush=True)

    parts = set(args.parts.split(","))
    if "best-known" in parts:
        _best_known(args, emit)
        parts.discard("best-known")
        if not parts:
            return
    if "scale" in parts:
        _scale(args, emit)
    if "scale-csp" in parts:
        _scale_csp(args, emit)
    if "scale-time-limit" in parts:
        _scale_time_limit(args, emit)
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
            opt = solve(inst, "tsp", f"{wh}Wh", "lazy", time_limit=120, warm_start="ils",
                        solver=args.reference_solver)
            ref = opt.bound if opt.bound is not None else opt.objective
            for label, extra in variants:
                r = solve(inst, "tsp", f"{wh}Wh", "marl", seed=seed, **extra)
                gaps[label].append((ref - r.objective) / ref if ref else 0.0)
                emit({"part": "marl-small", "instance": inst.name, "budget": f"{wh}Wh",
                      "method": label, "objective": r.objective, "exact": opt.objective,
                      "exact_status": opt.status.value, "exact_solver": opt.solver,
                      "gap_to_bound": gaps[label][-1]})
        for label, _ in variants:
            emit({"part": "marl-small-mean", "budget": f"{wh}Wh", "method": label,
                  "mean_gap": statistics.mean(gaps[label])})

    rs_seeds = range(1, 4) if args.quick else range(1, 11)
    gaps = []
    for seed in rs_seeds if "ils-random" in parts else ():
        inst = generate(100, 10_000, 10_000, seed=seed, name=f"random100-s{seed}")
        opt = solve(inst, "tsp", 40_000.0, "lazy", time_limit=60, warm_start="ils",
                    solver=args.reference_solver)
        r, dt = timed(inst, "tsp", 40_000.0, "ils", seed=seed, time_limit=2.0)
        gaps.append((opt.objective - r.objective) / opt.objective)
        emit({"part": "ils-random", "instance": inst.name, "method": "ils",
              "objective": r.objective, "runtime_s": round(dt, 2), "lazy": opt.objective,
              "lazy_status": opt.status.value, "lazy_bound": opt.bound, "lazy_solver": opt.solver,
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
        r, dt = timed(inst, "tsp", float(inst.budget), "ils", seed=1, time_limit=2.0)
        gaps.append((known - r.objective) / known)
        emit({"part": "ils-oplib", "instance": rec["instance"], "n": inst.size, "method": "ils",
              "objective": r.objective, "known": known, "gap_to_known": gaps[-1],
              "runtime_s": round(dt, 2)})
    if gaps:
        emit({"part": "ils-oplib-mean", "mean_gap_to_known": statistics.mean(gaps)})
    name = ("heuristics_quality.csv" if parts == set(DEFAULT_PARTS.split(","))
            else f"heuristics_{'_'.join(sorted(parts))}.csv")
    write_rows(rows, args.out / name)


if __name__ == "__main__":
    main()
