"""Exact methods at scale: ``lazy`` on every solver, side by side, each run its own process.

Usage (``exact_speed.py --scale`` runs this with its defaults)::

    python benchmarks/exact_scale.py [--parts gen3,kroA150,csp] [--solvers scip,highs]
        [--time-limit 180] [--jobs 2] [--out DIR] [--cases A,B]

Parts (instances from ``../shared/benchmarks`` or ``$DCR_OPT_SHARED/benchmarks``, known
values from its ``known_values.csv``):

- ``gen3``: the 12 OPLib Gen3 instances with 99-144 nodes (BC-TSP, closed tours);
- ``kroA150``: kroA150-gen3 (certified optimum 5039), at twice the time limit;
- ``small``: every OPLib Gen1-3 instance with n <= 152 not in ``gen3``;
- ``large``: rd400 and pcb442 Gen1-3, at ``--large-limit`` (default 600 s);
- ``csp``: BC-CSP on the thesis's T1-T5 (Tr 200 m) at 200 Wh and 600 Wh and on Network1
  (Tr 500 m) at 1 kWh.

Each run is ``dcr-opt solve ... --method lazy --solver S --threads 1 --json`` in a new
process (so the peak RSS is the run's own, from ``wait4``); the default ``ils`` warm start.
Rows go to ``benchmarks/results/exact_scale.csv``; a summary per part and solver is printed
and written beside it (``exact_scale.md``). With ``--jobs 2`` two runs share the 2-core
machine: both solvers' runs of one case are started together, so their times are
comparable with each other.
"""

from __future__ import annotations

import argparse
import csv
import json
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from _results import add_data_option, data_dir, run_cli, write_rows  # noqa: I001  (benchmarks/ is the script's folder)

ROOT = Path(__file__).resolve().parents[1]
SHARED = data_dir()
GEN3 = ("rat99", "kroA100", "rd100", "eil101", "lin105", "pr107", "gr120", "pr124", "bier127",
        "pr136", "gr137", "pr144")
CSP = [(f"@T{i}", "200", b) for i in range(1, 6) for b in ("200Wh", "600Wh")] + [
    ("@Network1", "500", "1kWh")]


def known_values() -> dict[str, tuple[str, float, str, int]]:
    """instance -> (file, value, value status, n)."""
    out = {}
    with open(SHARED / "known_values.csv", encoding="utf-8") as fh:
        for rec in csv.DictReader(fh):
            out[rec["instance"]] = (rec["local_instance_file"],
                                    float(rec["optimal_or_best_value"]), rec["value_status"],
                                    int(rec["n"]))
    return out


def cases(parts: list[str], limit: float, large_limit: float) -> list[dict]:
    known = known_values()
    out: list[dict] = []

    def oplib(name: str, part: str, lim: float) -> None:
        path, value, status, _n = known[name]
        out.append({"part": part, "case": name, "args": [str(SHARED / path)], "limit": lim,
                    "known": value, "known_status": status, "problem": "tsp"})

    if "gen3" in parts:
        for name in GEN3:
            oplib(f"{name}-gen3-50", "gen3", limit)
    if "kroA150" in parts:
        oplib("kroA150-gen3-50", "kroA150", 2 * limit)
    if "small" in parts:
        for name, (_path, _v, _s, n) in sorted(known.items()):
            if "-gen" in name and "gen4" not in name and n <= 152 and not (
                    name.endswith("gen3-50") and name.split("-")[0] in GEN3):
                oplib(name, "small", limit)
    if "large" in parts:
        for base in ("rd400", "pcb442"):
            for gen in (1, 2, 3):
                oplib(f"{base}-gen{gen}-50", "large", large_limit)
    if "csp" in parts:
        for spec, tr, budget in CSP:
            out.append({"part": "csp", "case": f"{spec[1:]}@{budget}", "limit": limit,
                        "args": [spec, "--tr", tr, "--budget", budget, "--problem", "csp"],
                        "known": None, "known_status": "", "problem": "csp"})
    return out


def run(case: dict, solver: str) -> dict:
    """One run in a new process, with its own peak RSS (:func:`_results.run_cli`)."""
    res, wall, rss = run_cli([
        "solve", *case["args"], "--method", "lazy", "--solver", solver, "--threads", "1",
        "--time-limit", str(case["limit"]), "--json"])
    row = {"part": case["part"], "case": case["case"], "solver": solver,
           "problem": case["problem"], "time_limit": case["limit"], "wall_s": round(wall, 1),
           "known": case["known"], "known_status": case["known_status"],
           "peak_rss_mb": round(rss, 1)}
    if res is None:
        row["status"] = "crashed"
        return row
    stats = res.get("stats") or {}
    row.update(status=res["status"], objective=res.get("objective"), bound=res.get("bound"),
               gap=res.get("gap"), runtime_s=res.get("runtime_s"), nodes=stats.get("nodes"),
               cuts=stats.get("cuts"), mip_solves=stats.get("mip_solves"),
               root_bound=stats.get("root_bound"), route_source=stats.get("route_source"))
    if case["known"] is not None and row["objective"] is not None:
        row["vs_known"] = round(100 * (row["objective"] - case["known"]) / case["known"], 3)
    return row


def summary(rows: list[dict], solvers: list[str]) -> str:
    lines = ["| part | solver | runs | proved | mean gap | worst gap | mean runtime_s (proved) "
             "| below known |", "|---|---|---|---|---|---|---|---|"]
    for part in dict.fromkeys(r["part"] for r in rows):
        for solver in solvers:
            rs = [r for r in rows if r["part"] == part and r["solver"] == solver]
            if not rs:
                continue
            proved = [r for r in rs if r.get("status") == "optimal"]
            gaps = [r["gap"] for r in rs if r.get("gap") is not None]
            below = sum(1 for r in rs if (r.get("vs_known") or 0) < 0)
            mean_t = (sum(r["runtime_s"] for r in proved) / len(proved)) if proved else None
            lines.append(
                f"| {part} | {solver} | {len(rs)} | {len(proved)} | "
                f"{100 * sum(gaps) / len(gaps):.2f}% | {100 * max(gaps):.2f}% | "
                f"{'-' if mean_t is None else f'{mean_t:.1f}'} | {below} |" if gaps else
                f"| {part} | {solver} | {len(rs)} | {len(proved)} | - | - | - | {below} |")
    lines += ["", "| case | " + " | ".join(f"{s} status / obj / bound / s" for s in solvers)
              + " | known |", "|---|" + "---|" * (len(solvers) + 1)]
    for case in dict.fromkeys(r["case"] for r in rows):
        cells = []
        for solver in solvers:
            r = next((r for r in rows if r["case"] == case and r["solver"] == solver), None)
            cells.append("-" if r is None else
                         f"{r.get('status')} / {r.get('objective')} / {r.get('bound')} / "
                         f"{r.get('runtime_s')}")
        known = next(r["known"] for r in rows if r["case"] == case)
        lines.append(f"| {case} | " + " | ".join(cells) + f" | {known or '-'} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_data_option(ap)
    ap.add_argument("--parts", default="gen3,kroA150,csp")
    ap.add_argument("--solvers", default="scip,highs")
    ap.add_argument("--time-limit", type=float, default=180.0)
    ap.add_argument("--large-limit", type=float, default=600.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--cases", default="",
                    help="comma-separated case names: only these of the parts (a re-run)")
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "exact_scale")
    args = ap.parse_args(argv)
    solvers = args.solvers.split(",")
    only = set(filter(None, args.cases.split(",")))
    todo = [(c, s) for c in cases(args.parts.split(","), args.time_limit, args.large_limit)
            if not only or c["case"] in only for s in solvers]
    if missing := only - {c["case"] for c, _ in todo}:
        ap.error(f"no such case in the parts: {', '.join(sorted(missing))}")
    rows: list[dict] = []
    with ThreadPoolExecutor(args.jobs) as pool:
        for row in pool.map(lambda cs: run(*cs), todo):
            rows.append(row)
            print(json.dumps(row), flush=True)
            # rewritten after every run, so a stopped benchmark keeps the runs it finished
            write_rows(rows, args.out / "exact_scale.csv", quiet=True)
    write_rows(rows, args.out / "exact_scale.csv")
    text = summary(rows, solvers)
    (args.out / "exact_scale.md").write_text(
        f"# exact_scale.py --parts {args.parts} --solvers {args.solvers} --time-limit "
        f"{args.time_limit:g}"
        f"{f' --large-limit {args.large_limit:g}' if 'large' in args.parts else ''}"
        f" --jobs {args.jobs}{f' --cases {args.cases}' if only else ''}\n\n{text}\n",
        encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
