"""SCIP's Gomory cuts on and off under ``lazy``'s in-tree separation, side by side.

Usage::

    python benchmarks/scip_gomory.py [--time-limit 180] [--out benchmarks/results]
        [CASE ...]

A case is ``spec,tr,budget,problem`` (``-`` for an OPLib file's own range and budget), for
example ``@T1,200,200Wh,csp``; the default list is the one behind the table in
``docs/models.md``. For each case two processes run at once, one with
``models.scip_backend.SEPARATION_PARAMS`` as shipped (Gomory off) and one with it empty
(SCIP's defaults), so their times are comparable with each other. Rows go to
``scip_gomory.csv``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from _results import write_rows  # noqa: I001  (benchmarks/ is the script's folder)

ROOT = Path(__file__).resolve().parents[1]
GEN3 = ROOT.parent / "shared" / "benchmarks" / "oplib" / "instances" / "gen3"
CASES = [f"{GEN3 / (name + '-gen3-50.oplib')},-,-,tsp" for name in (
    "kroA100", "lin105", "bier127", "pr136", "rat99", "pr124", "pr107", "pr144", "gr137")] + [
    "@T1,200,200Wh,csp", "@T3,200,200Wh,csp"]

#: One run in its own process; prints the Result's fields as JSON.
_RUN = """
import json, sys
from dcr_opt import solve
from dcr_opt.energy import budget_distance
from dcr_opt.models import scip_backend
from dcr_opt.sources import load_instance
spec, tr, budget, problem, limit, gomory = sys.argv[1:]
if gomory == "on":
    scip_backend.SEPARATION_PARAMS = {}
inst = load_instance(spec, tr=None if tr == "-" else float(tr))
b = float(inst.budget) if budget == "-" else budget_distance(budget, inst.unit)
r = solve(inst, problem, b, "lazy", solver="scip", time_limit=float(limit), threads=1)
print(json.dumps({"status": r.status.value, "objective": r.objective, "bound": r.bound,
                  "runtime_s": r.runtime_s, "nodes": r.stats.nodes, "cuts": r.stats.cuts}))
"""


def case_label(case: str) -> str:
    """``pr107-gen3-50`` for an OPLib file at its own budget, ``@T1@200Wh`` for a field (the
    budget is part of the label: one field at two budgets is two cases)."""
    spec, _tr, budget, _problem = case.split(",")
    name = Path(spec).stem if not spec.startswith("@") else spec
    return name if budget == "-" else f"{name}@{budget}"


def run(case: str, limit: float, gomory: str) -> dict:
    out = subprocess.run([sys.executable, "-c", _RUN, *case.split(","), str(limit), gomory],
                         capture_output=True, text=True)
    row = {"case": case_label(case), "gomory": gomory, "time_limit": limit}
    try:
        row.update(json.loads(out.stdout.strip().splitlines()[-1]))
    except (IndexError, json.JSONDecodeError):
        row["status"] = "crashed"
    return row


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", default=CASES)
    ap.add_argument("--time-limit", type=float, default=180.0)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    args = ap.parse_args(argv)
    rows = []
    with ThreadPoolExecutor(2) as pool:
        for case in args.cases:
            for row in pool.map(lambda g, c=case: run(c, args.time_limit, g), ("on", "off")):
                rows.append(row)
                print(json.dumps(row), flush=True)
    write_rows(rows, args.out / "scip_gomory.csv")


if __name__ == "__main__":
    main()
