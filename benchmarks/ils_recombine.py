"""``ils`` with and without its recombination restarts, on the same files and seeds
(run on demand; results go to benchmarks/results/ils_recombine/ils_recombine_N.csv, N the
iterations).

Usage::

    python benchmarks/ils_recombine.py [--iterations 15000] [--seeds 1,2,3] [FILE ...]

Each run is ``ils_route(..., seed=s, iterations=N, recombine=on/off)`` from Greedy 2's
route, in this process, one after the other: with an iteration count and no time limit
the seed alone decides the route, so the comparison does not depend on the machine's
load. The default files are rd400-gen2, u724-gen3 and pr1002-gen3 (OPLib, their own
budgets).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from _results import add_data_option, data_dir, write_rows  # noqa: I001  (benchmarks/ is the script's folder)

from dcr_opt import read_instance
from dcr_opt.solution import Problem, route_value

ROOT = Path(__file__).resolve().parents[1]
FILES = ("gen2/rd400-gen2-50", "gen3/u724-gen3-50", "gen3/pr1002-gen3-50")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_data_option(ap)
    ap.add_argument("files", nargs="*")
    ap.add_argument("--iterations", type=int, default=15000)
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "ils_recombine")
    args = ap.parse_args()
    from dcr_opt.heuristics.ils import ils_route, warm_up

    warm_up()  # numba compiled (or loaded) before any clock starts
    inst_dir = data_dir() / "oplib" / "instances"
    files = [Path(f) for f in args.files] or [inst_dir / f"{f}.oplib" for f in FILES]
    rows = []
    for path in files:
        inst = read_instance(path)
        for seed in (int(s) for s in args.seeds.split(",")):
            for on in (True, False):
                t = time.perf_counter()
                r = ils_route(inst, Problem.TSP, float(inst.budget), seed=seed,
                              iterations=args.iterations, recombine=on)
                rows.append({"instance": path.stem, "seed": seed, "recombine": on,
                             "iterations": args.iterations,
                             "objective": route_value(inst, Problem.TSP, r),
                             "seconds": round(time.perf_counter() - t, 1)})
                print(rows[-1], flush=True)
    write_rows(rows, args.out / f"ils_recombine_{args.iterations}.csv")


if __name__ == "__main__":
    main()
