"""HiGHS options under ``lazy``'s re-solve loop, side by side, and HiGHS's time-limit overrun.

Usage::

    python benchmarks/highs_settings.py [--settings shipped,analytic-centre]
        [--time-limit 150] [--out DIR] [CASE ...]
    python benchmarks/highs_settings.py --overrun [--overrun-limit 35]

Cases are those of ``scip_settings.py`` (the same default list), each setting in its own
child process, two at a time, a case's settings together. Settings change what
``models.highs_backend`` ships, in the child only:

- ``shipped``: as shipped;
- ``analytic-centre``: HiGHS computes the analytic centre of the LP in its MIP solves
  (HiGHS's default; ``models.highs_backend.MIP_OPTIONS`` empty), as shipped until the
  analytic centre was found to ignore the time limit.

Rows go to ``highs_settings_<settings>.csv``. ``--overrun`` builds ``lazy``'s model of
rd400-gen3, adds 30 rounds of root GSECs on HiGHS's LP, then solves the MIP with a
``--overrun-limit`` second limit twice on that one HiGHS object, the analytic centre on and
then off, and writes how long each took (``highs_overrun.csv``).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from _results import add_data_option, data_dir, write_rows  # noqa: I001  (benchmarks/ is the script's folder)
from scip_settings import CASES, compare, parse_settings

ROOT = Path(__file__).resolve().parents[1]
RD400 = data_dir() / "oplib" / "instances" / "gen3" / "rd400-gen3-50.oplib"
SETTINGS = ("shipped", "analytic-centre")

#: One run in its own process, with scip_settings.py's arguments; prints JSON.
_RUN = """
import json, sys
from dcr_opt import solve
from dcr_opt.energy import budget_distance
from dcr_opt.models import highs_backend
from dcr_opt.sources import load_instance
spec, tr, budget, problem, limit, setting, _params = sys.argv[1:]
if "analytic-centre" in setting.split("+"):
    highs_backend.MIP_OPTIONS = {}
inst = load_instance(spec, tr=None if tr == "-" else float(tr))
b = float(inst.budget) if budget == "-" else budget_distance(budget, inst.unit)
r = solve(inst, problem, b, "lazy", solver="highs", time_limit=float(limit), threads=1)
print(json.dumps({"status": r.status.value, "objective": r.objective, "bound": r.bound,
                  "runtime_s": r.runtime_s, "nodes": r.stats.nodes, "cuts": r.stats.cuts,
                  "mip_solves": r.stats.mip_solves}))
"""


def overrun(limit: float, rounds: int = 30) -> list[dict]:
    """rd400-gen3's MIP after ``rounds`` root-cut rounds, solved with ``limit`` twice."""
    from dcr_opt.models import lazy, separation
    from dcr_opt.models.backend import SolverOptions
    from dcr_opt.models.highs_backend import HighsBackend
    from dcr_opt.sources import load_instance

    inst = load_instance(str(RD400))
    m = lazy.build_model(inst, "tsp", float(inst.budget))
    backend = HighsBackend(m, SolverOptions(threads=1))
    _, val = backend.solve_lp()
    for _ in range(rounds):
        cuts = separation.separate_lazy(m, val)
        if not cuts:
            break
        backend.add_rows([lazy.add_cut(m, *c) for c in cuts])
        _, val = backend.solve_lp()
    rows = []
    for centre in (True, False):
        backend.reset()
        backend._h.setOptionValue("mip_find_analytic_centre", centre)
        t = time.perf_counter()
        out = backend.solve_mip(limit, False)
        rows.append({"case": "rd400-gen3-50", "analytic_centre": centre, "time_limit": limit,
                     "took_s": round(time.perf_counter() - t, 2), "status": out.status.value,
                     "bound": out.bound})
        print(rows[-1], flush=True)
    return rows


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_data_option(ap)
    ap.add_argument("cases", nargs="*", default=CASES)
    ap.add_argument("--settings", default="shipped,analytic-centre",
                    help=f"comma-separated, from {', '.join(SETTINGS)}")
    ap.add_argument("--time-limit", type=float, default=150.0)
    ap.add_argument("--overrun", action="store_true",
                    help="time HiGHS's MIP on rd400-gen3 with the analytic centre on and off")
    ap.add_argument("--overrun-limit", type=float, default=35.0)
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "highs_settings")
    args = ap.parse_args(argv)
    if args.overrun:
        write_rows(overrun(args.overrun_limit), args.out / "highs_overrun.csv")
        return
    settings = parse_settings(ap, args.settings, SETTINGS)
    rows = compare(args.cases, settings, args.time_limit, program=_RUN)
    write_rows(rows, args.out / f"highs_settings_{'_'.join(settings)}.csv")


if __name__ == "__main__":
    sys.exit(main())
