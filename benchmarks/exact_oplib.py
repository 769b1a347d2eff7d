"""``lazy`` against the classic branch-and-cut on OPLib Gen1-3: time to proof per instance.

Usage::

    python benchmarks/exact_oplib.py [--max-n 400] [--min-n 0] [--gens 1,2,3]
        [--names rd400,pcb442] [--time-limit 600] [--jobs 2] [--solver scip] [--out DIR]
    python benchmarks/exact_oplib.py --csp [--time-limit 600] [--jobs 2] [--out DIR]
    python benchmarks/exact_oplib.py ... --report-only   # summarise a merged results file

Every ``gen{1,2,3}/*.oplib`` file of ``../shared/benchmarks/oplib/instances`` (or ``--data``)
with ``min-n <= n <= max-n`` is solved by ``dcr-opt solve FILE --method lazy --solver S
--threads 1 --time-limit T --json``, each run in a process of its own (peak RSS from
``wait4``), ``--jobs`` at a time. ``best_known.csv`` gives each file's best-known value and
the time of the classic branch-and-cut (Fischetti, Salazar-Gonzalez and Toth 1998, as run
for the EA4OP paper, 5-hour cap), printed beside ours.

``--csp`` (the ``csp-scale`` part) solves BC-CSP instead on 12 Gen2 files with 100-400
nodes (:data:`CSP_FILES`), each rebuilt from the file alone: the budget is a quarter of the
file's TSP tour (half its ``COST_LIMIT``, which OPLib sets to half the optimal tour), and
``Tr`` is the distance between two of its nodes at which a node has the number of other
nodes within ``Tr`` nearest 4 on average (TSPLIB distances, the ones coverage uses).
Its rows go to ``exact_oplib_csp.csv`` and ``.md``; ``--names`` picks some of its files.

A route above its file's best-known value is kept as ``DIR/routes/CASE.sol`` (OPLib's
solution format, which ``dcr-opt validate FILE --route CASE.sol`` re-checks).

Resumable: rows already in ``DIR/exact_oplib.csv`` for the same file, solver and limit are
kept and not run again, so a long table is made in chunks (stop it at any time; every
finished run is written at once). ``DIR/exact_oplib.md`` gets the summary: proved counts,
the shifted geometric mean (shift 10 s) of the time to proof of both codes (a run without a
proof counts at the limit; the classic's times are capped at the same limit there), and
``DIR/exact_oplib_profile.png`` the performance profile.
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import json
import math
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from _results import add_data_option, data_dir, read_rows, run_cli, write_rows  # noqa: I001

ROOT = Path(__file__).resolve().parents[1]
SHARED = data_dir()
SHIFT_S = 10.0
CSP_FILES = ("kroA100", "eil101", "pr124", "kroA150", "u159", "rat195", "kroA200", "ts225",
             "gil262", "a280", "lin318", "rd400")


def dimension(path: Path) -> int:
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if line.split(":")[0].strip() == "DIMENSION":
                return int(line.split(":")[1])
    raise ValueError(f"{path}: no DIMENSION")


def best_known() -> dict[str, dict[str, str]]:
    with open(SHARED / "best_known.csv", encoding="utf-8") as fh:
        return {r["instance"]: r for r in csv.DictReader(fh)}


def named(case: str, names: set[str]) -> bool:
    """Whether ``--names`` (base names such as ``rd400``; none: every file) takes ``case``."""
    return not names or case.split("-")[0] in names


def cases(gens: list[str], min_n: int, max_n: int, names: set[str]) -> list[dict]:
    known = best_known()
    out = []
    for gen in gens:
        for path in sorted((SHARED / "oplib" / "instances" / f"gen{gen}").glob("*.oplib")):
            n = dimension(path)
            name = path.stem
            if not (min_n <= n <= max_n and named(name, names)):
                continue
            k = known.get(name, {})
            out.append({"case": name, "path": str(path), "n": n, "gen": int(gen),
                        "best_known": _num(k.get("best_known")),
                        "bc_time_s": _num(k.get("bc_time_s")),
                        "bc_proved": k.get("bc_proved") == "1"})
    return sorted(out, key=lambda c: (c["n"], c["case"]))


def csp_cases() -> list[dict]:
    """The ``csp-scale`` part: :data:`CSP_FILES` in Gen2, Tr and budget from each file."""
    import numpy as np

    from dcr_opt.sources import load_instance

    out = []
    for base in CSP_FILES:
        path = SHARED / "oplib" / "instances" / "gen2" / f"{base}-gen2-50.oplib"
        inst = load_instance(str(path))
        n = inst.size
        pairs = np.sort(inst.dist[np.triu_indices(n, 1)])
        values = np.unique(pairs[: 4 * n])
        mean = 2 * np.searchsorted(pairs, values, side="right") / n  # others within Tr
        tr = float(values[np.argmin(np.abs(mean - 4))])
        budget = float(inst.budget) / 2
        out.append({"case": path.stem, "path": str(path), "n": n, "gen": 2,
                    "best_known": None, "bc_time_s": None, "bc_proved": False,
                    "problem": "csp", "tr": tr, "budget": budget,
                    "extra": ["--problem", "csp", "--tr", f"{tr:g}", "--budget", f"{budget:g}"]})
    return out


def _num(text: str | None) -> float | None:
    return None if text in (None, "") else float(text)


def run(case: dict, solver: str, limit: float, warm_start: str,
        routes: Path | None = None) -> dict:
    """One run of ``case``; with ``routes``, a route above the case's best-known value is
    kept there as ``CASE.sol`` (``dcr-opt solve --save-route``), any other is not."""
    sol = None
    if routes is not None and case["best_known"] is not None:
        routes.mkdir(parents=True, exist_ok=True)
        sol = routes / f"{case['case']}.sol"
    res, wall, rss = run_cli(["solve", case["path"], *case.get("extra", ()), "--method",
                              "lazy", "--solver", solver, "--threads", "1", "--time-limit",
                              str(limit), "--warm-start", warm_start, "--json",
                              *(("--save-route", str(sol)) if sol is not None else ())])
    if sol is not None and sol.exists() and not (
            res is not None and res.get("objective") is not None
            and res["objective"] > case["best_known"]):
        sol.unlink()
    row = {**{k: case[k] for k in ("case", "n", "gen", "best_known", "bc_time_s",
                                   "bc_proved")},
           **{k: case[k] for k in ("problem", "tr", "budget") if k in case},
           "solver": solver, "time_limit": limit, "warm_start": warm_start,
           "wall_s": round(wall, 1),
           "peak_rss_mb": round(rss, 1)}
    if res is None:
        return {**row, "status": "crashed"}
    st = res.get("stats") or {}
    row.update(status=res["status"], objective=res.get("objective"), bound=res.get("bound"),
               gap=res.get("gap"), runtime_s=res.get("runtime_s"), nodes=st.get("nodes"),
               root_bound=st.get("root_bound"), priced_root_bound=st.get("priced_root_bound"),
               priced_root_s=st.get("priced_root_s"), kept_edges=st.get("kept_edges"),
               usable_edges=st.get("usable_edges"), time_to_best_s=st.get("time_to_best_s"),
               time_to_first_s=st.get("time_to_first_s"),
               warm_start_objective=st.get("warm_start_objective"))
    if case["best_known"] is not None and row["objective"] is not None:
        row["vs_best_known"] = row["objective"] - case["best_known"]
        row["bound_below_best_known"] = (row["bound"] is not None
                                         and row["bound"] < case["best_known"])
    return row


def sgm(times: list[float]) -> float:
    return math.exp(sum(math.log(t + SHIFT_S) for t in times) / len(times)) - SHIFT_S


def ours(r: dict) -> float | None:
    """Time to proof, or None without one."""
    return float(r["runtime_s"]) if r.get("status") == "optimal" else None


def theirs(r: dict) -> float | None:
    proved = r.get("bc_proved") in (True, "True")
    return float(r["bc_time_s"]) if proved and r.get("bc_time_s") not in (None, "") else None


def _bands(rows: list[dict]) -> list[tuple[str, list[dict]]]:
    """The rows by size band (the empty bands left out), then all of them."""
    bands = [(0, 152), (153, 299), (300, 400), (401, 10**6), (0, 10**6)]
    out = []
    for lo, hi in bands:
        rs = [r for r in rows if lo <= int(r["n"]) <= hi]
        if rs:
            label = ("all" if (lo, hi) == (0, 10**6) else f"{lo}-{hi}" if hi < 10**6
                     else f">{lo - 1}")
            out.append((label, rs))
    return out


def summary(rows: list[dict], limit: float) -> str:
    lines = ["| n | files | proved | within 180 s | classic proved (5 h) | classic within "
             "the limit | sgm ours (s) | sgm classic, capped (s) |", "|---|---|---|---|---|"
             "---|---|---|"]
    for label, rs in _bands(rows):
        mine = [ours(r) for r in rs]
        classic = [theirs(r) for r in rs]
        cap = [limit if t is None else min(t, limit) for t in classic]
        lines.append(
            f"| {label} | {len(rs)} | {sum(t is not None for t in mine)} | "
            f"{sum(t is not None and t <= 180 for t in mine)} | "
            f"{sum(t is not None for t in classic)} | "
            f"{sum(t is not None and t <= limit for t in classic)} | "
            f"{sgm([limit if t is None else t for t in mine]):.1f} | {sgm(cap):.1f} |")
    lines += ["", "| file | n | status | packets | bound | best known | s | nodes | root bound "
              "| kept / usable edges | peak MB | classic s |", "|---|---|---|---|---|---|---|"
              "---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['n']} | {r.get('status')} | {r.get('objective')} | "
            f"{r.get('bound')} | {r.get('best_known')} | {_fmt(r.get('runtime_s'))} | "
            f"{r.get('nodes')} | {_fmt(r.get('root_bound'))} | {r.get('kept_edges')} / "
            f"{r.get('usable_edges')} | {r.get('peak_rss_mb')} | "
            f"{_fmt(r.get('bc_time_s')) if theirs(r) is not None else 'not proved'} |")
    return "\n".join(lines)


def summary_csp(rows: list[dict], limit: float) -> str:
    """The ``--csp`` table: no classic code to compare with, so the gap instead."""
    lines = ["| n | files | proved | within 180 s | within 2% | sgm ours (s) |",
             "|---|---|---|---|---|---|"]
    for label, rs in _bands(rows):
        mine = [ours(r) for r in rs]
        near = sum(r.get("gap") not in (None, "") and float(r["gap"]) <= 0.02 for r in rs)
        lines.append(f"| {label} | {len(rs)} | {sum(t is not None for t in mine)} | "
                     f"{sum(t is not None and t <= 180 for t in mine)} | {near} | "
                     f"{sgm([limit if t is None else t for t in mine]):.1f} |")
    lines += ["", "| file | n | Tr | budget | status | packets | bound | gap % | s | nodes | "
              "root bound | priced root s | kept / usable edges | peak MB |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        gap = r.get("gap")
        lines.append(
            f"| {r['case']} | {r['n']} | {r.get('tr')} | {r.get('budget')} | "
            f"{r.get('status')} | {r.get('objective')} | {r.get('bound')} | "
            f"{'-' if gap in (None, '') else f'{100 * float(gap):.2f}'} | "
            f"{_fmt(r.get('runtime_s'))} | {r.get('nodes')} | {_fmt(r.get('root_bound'))} | "
            f"{_fmt(r.get('priced_root_s'))} | {r.get('kept_edges')} / "
            f"{r.get('usable_edges')} | {r.get('peak_rss_mb')} |")
    return "\n".join(lines)


def _fmt(v: object) -> str:
    try:
        return f"{float(v):.1f}"  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return "-"


def profile(rows: list[dict], limit: float, path: Path) -> None:
    """Performance profile: the share of files each code proves within a factor ``tau``
    of the faster of the two (Dolan and More 2002)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pairs = [(ours(r), theirs(r)) for r in rows]
    pairs = [(a if a is None or a <= limit else None, b if b is None or b <= limit else None)
             for a, b in pairs]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    taus = [2 ** (k / 8) for k in range(0, 8 * 12 + 1)]
    for idx, label in ((0, "lazy on scip (this toolkit)"), (1, "classic branch-and-cut")):
        ratios = []
        for p in pairs:
            best = min(t for t in p if t is not None) if any(t is not None for t in p) else None
            t = p[idx]
            ratios.append(None if t is None or best is None else
                          (t + 1e-2) / (best + 1e-2))
        share = [sum(r is not None and r <= tau for r in ratios) / len(pairs) for tau in taus]
        ax.step(taus, share, where="post", label=label)
    ax.set_xscale("log", base=2)
    ax.set_xlabel("within this factor of the faster code's time")
    ax.set_ylabel(f"share of the {len(pairs)} files proved")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    ax.set_title(f"Time to proof, limit {limit:g} s (the classic's times from best_known.csv)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_data_option(ap)
    ap.add_argument("--gens", default="1,2,3")
    ap.add_argument("--min-n", type=int, default=0)
    ap.add_argument("--max-n", type=int, default=400)
    ap.add_argument("--names", default="", help="comma-separated base names (rd400,...)")
    ap.add_argument("--time-limit", type=float, default=600.0)
    ap.add_argument("--solver", default="scip")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--warm-start", default="default",
                    help="the runs' --warm-start (default: the exact methods' own)")
    ap.add_argument("--csp", action="store_true",
                    help="the csp-scale part: BC-CSP on 12 Gen2 files (see above)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "exact_oplib")
    ap.add_argument("--report-only", action="store_true",
                    help="run nothing: rewrite the summary (and figure) from the rows "
                         "already in the results file, e.g. after merging chunks run apart")
    args = ap.parse_args(argv)
    names = set(filter(None, args.names.split(",")))
    todo = ([c for c in csp_cases() if named(c["case"], names)]
            if args.csp else cases(args.gens.split(","), args.min_n, args.max_n, names))
    stem = "exact_oplib_csp" if args.csp else "exact_oplib"
    csv_path = args.out / f"{stem}.csv"
    rows = read_rows(csv_path)
    key = (args.solver, args.time_limit, args.warm_start)
    done = {(r["case"], r["solver"], float(r["time_limit"]), r.get("warm_start") or "default")
            for r in rows}
    todo = [] if args.report_only else [c for c in todo if (c["case"], *key) not in done]
    print(f"{len(todo)} to run, {len(rows)} in {csv_path} already", flush=True)
    with ThreadPoolExecutor(args.jobs) as pool:
        for row in pool.map(lambda c: run(c, args.solver, args.time_limit, args.warm_start,
                                          args.out / "routes"), todo):
            rows.append(row)
            print(json.dumps(row), flush=True)
            write_rows(rows, csv_path, quiet=True)
    rows = [r for r in rows if (r["solver"], float(r["time_limit"]),
                                r.get("warm_start") or "default") == key]
    rows.sort(key=lambda r: (int(r["n"]), r["case"]))
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    what = ("--csp" if args.csp else f"--gens {args.gens} --min-n {args.min_n} --max-n "
            f"{args.max_n}") + (f" --names {args.names}" if names else "")
    head = (f"# exact_oplib.py {what} --time-limit {args.time_limit:g} "
            f"--solver {args.solver} --warm-start {args.warm_start} --jobs {args.jobs}\n\n"
            f"Code at `{commit}`, "
            f"{dt.date.today().isoformat()}; one thread a run, {args.jobs} runs at a time.\n\n")
    if args.report_only:  # the rows were run elsewhere: their commit is not this one
        head = (f"# exact_oplib.py {what} --time-limit {args.time_limit:g} "
                f"--solver {args.solver} --warm-start {args.warm_start}\n\n"
                f"The rows of `{stem}.csv`, summarised on {dt.date.today().isoformat()} "
                f"(`--report-only`); `benchmarks/results/README.md` names the commit and "
                f"the chunks that ran them.\n\n")
    table = (summary_csp if args.csp else summary)(rows, args.time_limit)
    (args.out / f"{stem}.md").write_text(head + table + "\n", encoding="utf-8")
    if not args.csp:
        profile(rows, args.time_limit, args.out / "exact_oplib_profile.png")
    print(table)


if __name__ == "__main__":
    main()
