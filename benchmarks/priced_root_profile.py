"""Where the priced root's time goes on one case: LP solves, simplex iterations, LP size.

Usage::

    python benchmarks/priced_root_profile.py FILE [--problem csp --tr TR --budget B]
        [--purge-every 5] [--out DIR]

One process: an ``ils`` warm start (2000 iterations, seed 0), then
:func:`dcr_opt.models.priced_root.priced_root` with every LP solve timed. Prints and writes
(``DIR/priced_root_profile.csv``, one row per call, appended) the total time, the LP's share,
the solves, the simplex iterations, the largest LP (rows, nonzeros), the bounds and the edges
kept. ``--purge-every 0`` never deletes slack cuts (the setting measured against the
default in docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--problem", default="tsp", choices=("tsp", "csp"))
    ap.add_argument("--tr", type=float)
    ap.add_argument("--budget", type=float, help="distance (default: the file's own)")
    ap.add_argument("--purge-every", type=int, default=None)
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "priced_root_profile")
    args = ap.parse_args(argv)

    from dcr_opt import solve
    from dcr_opt.models import core_lp, priced_root
    from dcr_opt.models.data import FormulationData
    from dcr_opt.solution import Problem
    from dcr_opt.sources import load_instance

    inst = load_instance(args.file, tr=args.tr)
    budget = args.budget if args.budget is not None else float(inst.budget)
    warm = solve(inst, args.problem, budget, "ils", iterations=2000, seed=0)
    data = FormulationData(inst, Problem.parse(args.problem), budget)
    if args.purge_every is not None:
        priced_root.PURGE_EVERY = args.purge_every or 10**9
    real = core_lp.CoreLP.solve
    seen = {"solves": 0, "lp_s": 0.0, "iterations": 0, "rows": 0, "nonzeros": 0}

    def timed(self, seconds):
        t = time.perf_counter()
        ok = real(self, seconds)
        seen["lp_s"] += time.perf_counter() - t
        seen["solves"] += 1
        seen["iterations"] += self.h.getInfo().simplex_iteration_count
        seen["rows"] = max(seen["rows"], self.h.getNumRow())
        seen["nonzeros"] = max(seen["nonzeros"], self.h.getNumNz())
        return ok

    core_lp.CoreLP.solve = timed
    t = time.perf_counter()
    pr = priced_root.priced_root(data, warm.objective, inst.to_indices(warm.route))
    total = time.perf_counter() - t
    row = {"case": inst.name, "problem": args.problem, "tr": args.tr, "budget": budget,
           "purge_every": priced_root.PURGE_EVERY, "warm_start": warm.objective,
           "total_s": round(total, 2), "lp_s": round(seen["lp_s"], 2),
           "lp_share": round(seen["lp_s"] / total, 3), "solves": seen["solves"],
           "iterations": seen["iterations"], "max_rows": seen["rows"],
           "max_nonzeros": seen["nonzeros"], "lp_bound": pr and pr.lp_bound,
           "bound": pr and round(pr.bound, 2), "kept_edges": pr and len(pr.kept),
           "usable_edges": pr and pr.edges}
    print(row)
    path = args.out / "priced_root_profile.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    new = not path.exists()
    with open(path, "a", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(row))
        if new:
            w.writeheader()
        w.writerow(row)


if __name__ == "__main__":
    main()
