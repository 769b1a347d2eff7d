"""Where the priced root's time goes on one case: LP solves, simplex iterations, LP size.

Usage::

    python benchmarks/priced_root_profile.py FILE [--problem csp --tr TR --budget B]
        [--purge-every 5] [--max-rounds N] [--no-improving] [--commit REV] [--out DIR]

One process: an ``ils`` warm start (2000 iterations, seed 0), then
:func:`dcr_opt.models.priced_root.priced_root` with every LP solve timed. Prints and writes
(``DIR/priced_root_profile.csv``, one row per call, appended) the total time, the LP's share,
the solves (and those that separated cuts), whether the last LP was priced out, the
simplex iterations, the largest LP (rows, nonzeros), the bounds and the edges kept.
``--purge-every 0`` never deletes slack cuts (the setting measured against the default in
docs/benchmarks.md); ``--max-rounds N`` caps the solves that separate cuts (default the
module's ``MAX_ROUNDS``); ``--no-improving`` leaves out the rows of the sets every route
better than the warm start leaves (:mod:`dcr_opt.models.improving`); ``--commit`` is
written in the row (the code measured, from a frozen clone). The priced root runs without
a deadline.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from _results import read_rows, write_rows  # noqa: I001  (benchmarks/ is the script's folder)

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--problem", default="tsp", choices=("tsp", "csp"))
    ap.add_argument("--tr", type=float)
    ap.add_argument("--budget", type=float, help="distance (default: the file's own)")
    ap.add_argument("--purge-every", type=int, default=None)
    ap.add_argument("--max-rounds", type=int, default=None)
    ap.add_argument("--no-improving", action="store_true")
    ap.add_argument("--commit", default="")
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
    caps = {} if args.max_rounds is None else {"max_rounds": args.max_rounds}
    caps["improving"] = not args.no_improving
    pr = priced_root.priced_root(data, warm.objective, inst.to_indices(warm.route), **caps)
    total = time.perf_counter() - t
    row = {"case": inst.name, "problem": args.problem, "tr": args.tr, "budget": budget,
           "purge_every": priced_root.PURGE_EVERY, "warm_start": warm.objective,
           "max_rounds": args.max_rounds or getattr(priced_root, "MAX_ROUNDS", 500),
           "commit": args.commit, "cut_rounds": pr and pr.cut_rounds,
           "priced_out": pr and pr.priced_out,
           "total_s": round(total, 2), "lp_s": round(seen["lp_s"], 2),
           "lp_share": round(seen["lp_s"] / total, 3), "solves": seen["solves"],
           "iterations": seen["iterations"], "max_rows": seen["rows"],
           "max_nonzeros": seen["nonzeros"], "lp_bound": pr and pr.lp_bound,
           "bound": pr and round(pr.bound, 2), "kept_edges": pr and len(pr.kept),
           "usable_edges": pr and pr.edges, "improving_rows": not args.no_improving,
           "leave_rows": pr and pr.leave_rows}
    print(row)
    path = args.out / "priced_root_profile.csv"
    write_rows([*read_rows(path), row], path)


if __name__ == "__main__":
    main()
