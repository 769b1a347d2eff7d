"""Benchmark of the exact methods (run on demand; results go to benchmarks/results/).

Usage::

    python benchmarks/exact_speed.py [--quick] [--time-limit 60] [--out DIR]
    python benchmarks/exact_speed.py --scale [exact_scale.py options]

Parts:
1. model build time of ``mtz`` and ``lazy`` at n = 100 and 200;
2. ``lazy`` on HiGHS, warm-started from ``ils``, on random thesis-large-style instances
   (100 sensors, 10 km x 10 km, packets 0..100) at 40 km and 60 km;
3. ``lazy`` on HiGHS on the OPLib Gen1-3 instances with n <= 76 in ../shared/benchmarks,
   against the EA4OP values (an "optimum" below one would be a bug);
4. root gaps: MTZ's and MTZ-DL's LP bound next to lazy's LP bound before and after the
   root subtour cuts, on the same instances (relative to the best objective found).

``--scale`` runs :mod:`exact_scale` instead (``lazy`` on every solver at 99-150 nodes and on
the thesis's BC-CSP networks, one process per run).

``--formulations`` runs the five formulations (``mtz``, ``mtz-dl``, ``scf``, ``mcf``,
``lazy``) unaided on HiGHS on the same random fields and OPLib instances, writing
``exact_formulations.csv``: LP bound, root bound, root gap to the best objective of the
case, time to proof. ``mcf`` is skipped where it would exceed 200,000 flow variables
(``n**3``), as the gap report's strength section does.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

from _results import add_data_option, data_dir, write_rows  # noqa: I001  (benchmarks/ is the script's folder)

from dcr_opt import generate, read_instance, solve
from dcr_opt.models import lazy, mtz
from dcr_opt.models.lp_bounds import LP_BOUNDS
from dcr_opt.solution import Problem, relative_gap

ROOT = Path(__file__).resolve().parents[1]
SHARED = data_dir()


def _cases(quick: bool) -> list[tuple]:
    """(part, instance, budget): random 100-sensor fields at 40 and 60 km, OPLib n <= 76."""
    seeds = range(1, 4) if quick else range(1, 11)
    out = [("random", generate(100, 10_000, 10_000, seed=s, name=f"random100-s{s}"), b)
           for b in (40_000.0, 60_000.0) for s in seeds]
    with open(SHARED / "known_values.csv", encoding="utf-8") as fh:
        names = sorted((rec["instance"], rec["local_instance_file"]) for rec in csv.DictReader(fh)
                       if "-gen" in rec["instance"] and "gen4" not in rec["instance"])
    oplib = [read_instance(SHARED / path) for _, path in names]
    oplib = [i for i in oplib if i.size <= 76]
    return out + [("oplib", i, float(i.budget)) for i in (oplib[:4] if quick else oplib)]


def build_times(rows: list[dict]) -> None:
    for n in (100, 200):
        inst = generate(n, 10_000, 10_000, seed=1)
        for name, mod in (("mtz", mtz), ("lazy", lazy)):
            t = time.perf_counter()
            m = mod.build_model(inst, Problem.CSP, 40_000.0)
            rows.append({"part": "build", "instance": inst.name, "n": n, "method": name,
                         "runtime_s": round(time.perf_counter() - t, 3),
                         "variables": m.nvariables(), "constraints": m.nconstraints()})


def exact_run(part: str, inst, budget: float, limit: float, known=None) -> dict:
    t = time.perf_counter()
    r = solve(inst, "tsp", budget, "lazy", solver="highs", time_limit=limit, warm_start="ils")
    wall = time.perf_counter() - t
    mtz_lp = LP_BOUNDS["mtz"](inst, "tsp", budget)
    dl_lp = LP_BOUNDS["mtz-dl"](inst, "tsp", budget)
    ref = r.objective
    return {"part": part, "instance": inst.name, "n": inst.n_sensors, "budget": budget,
            "method": "lazy", "status": r.status.value, "objective": r.objective,
            "bound": r.bound, "gap": r.gap, "runtime_s": round(wall, 2),
            "time_to_best_s": r.stats.time_to_best_s,
            "warm_start_objective": r.stats.warm_start_objective,
            "cuts": r.stats.cuts, "mip_solves": r.stats.mip_solves,
            "known": known, "beats_or_matches_known": None if known is None
            else r.objective >= known,
            "root_gap_mtz": relative_gap(mtz_lp, ref),
            "root_gap_mtz_dl": relative_gap(dl_lp, ref),
            "root_gap_lazy_lp": relative_gap(r.stats.root_lp_bound, ref),
            "root_gap_lazy_cuts": relative_gap(r.stats.root_bound, ref)}


FORMULATIONS = ("mtz", "mtz-dl", "scf", "mcf", "lazy")


def formulation_runs(cases: list[tuple], limit: float) -> list[dict]:
    """Every formulation unaided on every case; root gaps against the case's best."""
    rows = []
    for part, inst, budget in cases:
        case = []
        for form in FORMULATIONS:
            row = {"part": part, "instance": inst.name, "n": inst.n_sensors, "budget": budget,
                   "method": form}
            if form == "mcf" and inst.n_sensors ** 3 > 200_000:
                case.append({**row, "status": "skipped (mcf too large)"})
                continue
            r = solve(inst, "tsp", budget, form, solver="highs", time_limit=limit,
                      warm_start="none")
            case.append({**row, "status": r.status.value, "objective": r.objective,
                         "bound": r.bound, "root_lp_bound": r.stats.root_lp_bound,
                         "root_bound": r.stats.root_bound, "runtime_s": round(r.runtime_s, 2),
                         "variables": r.stats.variables, "constraints": r.stats.constraints,
                         "time_to_proof_s": round(r.runtime_s, 2)
                         if r.status.value == "optimal" else None})
            print(json.dumps(case[-1]), flush=True)
        best = max((c["objective"] for c in case if c.get("objective") is not None),
                   default=None)
        for c in case:
            c["root_gap"] = (None if best is None or c.get("root_bound") is None
                             else relative_gap(c["root_bound"], best))
        rows += case
    return rows


def main() -> None:
    import sys

    if "--scale" in sys.argv[1:]:
        import exact_scale

        exact_scale.main([a for a in sys.argv[1:] if a != "--scale"])
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_data_option(ap)
    ap.add_argument("--quick", action="store_true", help="3 random seeds, 4 OPLib instances")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--formulations", action="store_true",
                    help="the five formulations side by side (exact_formulations.csv)")
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "exact_speed")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    if args.formulations:
        write_rows(formulation_runs(_cases(args.quick), args.time_limit),
                   args.out / "exact_formulations.csv")
        return
    rows: list[dict] = []
    build_times(rows)
    seeds = range(1, 4) if args.quick else range(1, 11)
    for budget in (40_000.0, 60_000.0):
        for seed in seeds:
            inst = generate(100, 10_000, 10_000, seed=seed, name=f"random100-s{seed}")
            rows.append(exact_run("random", inst, budget, args.time_limit))
            print(json.dumps(rows[-1]), flush=True)
    known = {}
    with open(SHARED / "known_values.csv", encoding="utf-8") as fh:
        for rec in csv.DictReader(fh):
            known[rec["instance"]] = (rec["local_instance_file"],
                                      float(rec["optimal_or_best_value"]))
    oplib = sorted((k, v) for k, v in known.items() if "-gen" in k and "gen4" not in k)
    picked = []
    for _name, (path, value) in oplib:
        inst = read_instance(SHARED / path)
        if inst.size <= 76:
            picked.append((inst, value))
    if args.quick:
        picked = picked[:4]
    for inst, value in picked:
        rows.append(exact_run("oplib", inst, float(inst.budget), args.time_limit, value))
        print(json.dumps(rows[-1]), flush=True)
    write_rows(rows, args.out / "exact_speed.csv")


if __name__ == "__main__":
    main()
