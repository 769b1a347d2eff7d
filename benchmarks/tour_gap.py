"""How far a route's tour of its stops is from LKH's tour of the same stops.

Usage::

    pip install elkai   # LKH, for this script only (not a dependency of the toolkit)
    python benchmarks/tour_gap.py [--runs 10] [--out DIR] INSTANCE=ROUTE.sol ...

Each route (an OPLib solution file, ours or published) is read and re-validated, its stops
(the start included) are toured by LKH (``elkai``, ``runs`` restarts) on the instance's
rounded distances, and the row gives both lengths and how much shorter LKH's tour is.
Rows go to ``tour_gap.csv``. A route whose tour LKH cannot shorten has its gap to a better
route in the choice of stops, not in their order (docs/deviations.md, the tour kicks).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from _results import write_rows  # noqa: I001  (benchmarks/ is the script's folder)

ROOT = Path(__file__).resolve().parents[1]


def tour_gap(instance_path: str, route_path: str, runs: int) -> dict:
    import elkai

    from dcr_opt import evaluate
    from dcr_opt.formats import read_instance
    from dcr_opt.formats.oplib import parse_solution

    inst = read_instance(instance_path)
    sol = parse_solution(Path(route_path).read_text(encoding="utf-8"))
    checked = evaluate(inst, "tsp", float(inst.budget), sol.route)  # raises if invalid
    idx = list(inst.to_indices(sol.route))
    stops = idx[:-1]  # a closed tour: the start once
    sub = np.asarray(inst.dist)[np.ix_(stops, stops)]
    tour = elkai.DistanceMatrix(np.rint(sub).astype(int).tolist()).solve_tsp(runs=runs)
    lkh = float(sum(sub[a, b] for a, b in zip(tour, tour[1:], strict=False)))  # closed
    ours = float(checked.length)
    return {"instance": inst.name, "route": Path(route_path).name, "stops": len(stops) - 1,
            "packets": checked.objective, "length": round(ours, 1), "lkh_length": round(lkh, 1),
            "lkh_shorter_pct": round(100 * (ours - lkh) / ours, 3), "lkh_runs": runs}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pairs", nargs="+", metavar="INSTANCE=ROUTE.sol")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "tour_gap")
    args = ap.parse_args(argv)
    rows = []
    for pair in args.pairs:
        instance_path, _, route_path = pair.partition("=")
        rows.append(tour_gap(instance_path, route_path, args.runs))
        print(rows[-1], flush=True)
    write_rows(rows, args.out / "tour_gap.csv")


if __name__ == "__main__":
    main()
