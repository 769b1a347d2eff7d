"""``ils`` of two or more versions of the code side by side: at one iteration count, its
speed and whether the versions find the same routes; at one time limit, what each finds
(run on demand; results go to ``benchmarks/results/ils_speed/ils_speed_Nit.csv`` or
``ils_speed_Ss.csv``).

Usage::

    python benchmarks/ils_speed.py --code OLD=DIR --code NEW=DIR
        [--iterations 3000 | --time-limit S] [--seeds 1] [--rounds 3] [--out DIR] [FILE ...]

``DIR`` is a folder that holds a ``dcr_opt`` package (a frozen clone's, with ``models``
and ``heuristics`` copied in as the wheel lays them out); each run is ``dcr-opt solve FILE
--method ils --seed S --option iterations=N --json`` (or ``--time-limit S``) in its own
process with ``PYTHONPATH=DIR``,
and its ``runtime_s`` (the search, without imports or compilation) is what is compared.
The versions take turns on each file, round after round, so a load that comes and goes
falls on all of them alike; run it alone on the machine. With an iteration count the seed
alone decides a version's route, so ``same_route`` (the route's digest equals the first
version's) says whether a change was meant to alter the search or only its speed. The
default files are the 15 OPLib files with 400-1002 nodes (rd400, pcb442, att532, u724,
pr1002, Gen1-3, their own budgets). Resumable: a rerun skips the (file, code, seed,
round) rows already in its CSV.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import statistics
from pathlib import Path

from _results import FILES_400_1002, add_data_option, data_dir, read_rows, run_cli, write_rows  # noqa: I001  (benchmarks/ is the script's folder)

ROOT = Path(__file__).resolve().parents[1]


def parse_code(text: str) -> tuple[str, Path]:
    """``LABEL=DIR`` -> ``(LABEL, DIR)``; DIR must hold a ``dcr_opt`` package."""
    label, eq, folder = text.partition("=")
    path = Path(folder).resolve()
    if not eq or not label or not (path / "dcr_opt" / "__init__.py").exists():
        raise SystemExit(f"--code: {text!r} is not LABEL=DIR with DIR/dcr_opt a package")
    return label, path


def one_run(path: Path, code: tuple[str, Path], seed: int, iterations: int | None,
            time_limit: float | None, rnd: int) -> dict:
    """One ``ils`` run of ``code`` on ``path`` (an iteration count or a time limit): its
    row."""
    label, folder = code
    env = dict(os.environ, PYTHONPATH=str(folder))
    limit = (["--option", f"iterations={iterations}"] if time_limit is None
             else ["--time-limit", f"{time_limit:g}"])
    argv = ["solve", str(path), "--method", "ils", "--seed", str(seed), *limit, "--json"]
    res, wall, rss = run_cli(argv, env=env)
    row = {"instance": path.stem, "code": label, "seed": seed, "round": rnd,
           "iterations": iterations, "time_limit": time_limit, "wall_s": round(wall, 2),
           "peak_rss_mb": round(rss, 1),
           "command": f"PYTHONPATH={folder} dcr-opt {' '.join(argv)}"}
    if res is None:
        return {**row, "status": "failed"}
    route = res.get("route") or []
    return {**row, "status": res.get("status"), "objective": res.get("objective"),
            "runtime_s": res.get("runtime_s"),
            "iterations_run": (res.get("stats") or {}).get("iterations"),
            "route_md5": hashlib.md5(repr(route).encode()).hexdigest()[:12]}


def summary(rows: list[dict], codes: list[str]) -> list[str]:
    """Per file: each version's median runtime and its ratio to the first version's (the
    speed, at an iteration count), and its median packets."""
    lines = []
    first = codes[0]
    for inst in sorted({r["instance"] for r in rows}):
        med, obj = {}, {}
        for c in codes:
            mine = [r for r in rows if r["instance"] == inst and r["code"] == c
                    and r.get("runtime_s") not in (None, "")]
            if mine:
                med[c] = statistics.median(float(r["runtime_s"]) for r in mine)
                obj[c] = statistics.median(float(r["objective"]) for r in mine)
        if first not in med:
            continue
        parts = [f"{c} {med[c]:.2f} s ({med[first] / med[c]:.2f}x) {obj[c]:g}" for c in codes
                 if c in med]
        lines.append(f"{inst}: " + ", ".join(parts))
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_data_option(ap)
    ap.add_argument("--code", action="append", type=parse_code, required=True,
                    help="LABEL=DIR, twice or more; the first is the reference")
    how = ap.add_mutually_exclusive_group()
    how.add_argument("--iterations", type=int)
    how.add_argument("--time-limit", type=float)
    ap.add_argument("--seeds", default="1")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "ils_speed")
    ap.add_argument("files", nargs="*")
    args = ap.parse_args()
    if len(args.code) < 2:
        raise SystemExit("--code: give at least two versions to compare")
    inst_dir = data_dir() / "oplib" / "instances"
    files = [Path(f) for f in args.files] or [inst_dir / f"{f}.oplib" for f in FILES_400_1002]
    seeds = [int(s) for s in args.seeds.split(",")]
    if args.time_limit is None and args.iterations is None:
        args.iterations = 3000
    tag = f"{args.iterations}it" if args.time_limit is None else f"{args.time_limit:g}s"
    out = args.out / f"ils_speed_{tag}.csv"
    rows = read_rows(out)
    done = {(r["instance"], r["code"], int(r["seed"]), int(r["round"])) for r in rows}
    for path in files:
        for rnd in range(args.rounds):
            for seed in seeds:
                for code in args.code:
                    if (path.stem, code[0], seed, rnd) in done:
                        continue
                    rows.append(one_run(path, code, seed, args.iterations, args.time_limit,
                                        rnd))
                    write_rows(rows, out, quiet=True)
    def case(r: dict) -> tuple[str, str, str]:  # rows read back hold strings
        return r["instance"], str(r["seed"]), str(r["round"])

    ref = {case(r): r.get("route_md5") for r in rows if r["code"] == args.code[0][0]}
    for r in rows:
        r["same_route"] = r.get("route_md5") == ref.get(case(r))
    write_rows(rows, out)
    for line in summary(rows, [c[0] for c in args.code]):
        print(line)


if __name__ == "__main__":
    main()
