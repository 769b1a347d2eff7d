"""The gap report's formulation-strength section (when more than one formulation ran).

Per case and formulation: the LP relaxation bound the solver reported, the same LP solved
again through cvxpy from an independent statement (``models/lp_bounds.py``), the root
bound (after root cuts for ``lazy``) and its gap to the best known value, the model's size
(variables, rows, nonzeros) and build time, and the fastest time to proof over solvers.
Models are rebuilt here (the builders are pure), so the sizes need nothing from the runs.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

from ..solution import relative_gap
from .rows import RunRow, as_rows

#: Formulations with more variables than this (estimated) get no rebuild or cvxpy LP here.
MAX_VARIABLES = 200_000


def _estimate(formulation: str, n: int) -> int:
    return n ** 3 if formulation == "mcf" else 4 * n * n


def model_size(formulation: str, instance: Any, problem: str, budget: float
               ) -> dict[str, Any]:
    """Variables, rows, nonzeros and build time of a built-in formulation's model (the
    ones :data:`~dcr_opt.models.lp_bounds.LP_BOUNDS` also states in cvxpy)."""
    import pyomo.environ as pyo
    from pyomo.core.expr.visitor import identify_variables

    from ..models.formulations import builtin

    form = builtin(formulation)
    t = time.perf_counter()
    m = form.build_model(instance, problem, budget)
    build = time.perf_counter() - t
    nonzeros = sum(sum(1 for _ in identify_variables(c.body, include_fixed=False))
                   for c in m.component_data_objects(pyo.Constraint, active=True))
    return {"variables": m.nvariables(), "rows": m.nconstraints(), "nonzeros": nonzeros,
            "build_s": build}


def exact_methods() -> set[str]:
    """Names of the registered exact methods (the built-in formulations and any other)."""
    from ..registry import MethodKind, methods

    return {name for name, spec in methods().items() if spec.kind is MethodKind.EXACT}


def _rows_by_case(rows: Sequence[RunRow]) -> dict[tuple, dict[str, list[RunRow]]]:
    exact = exact_methods()
    cases: dict[tuple, dict[str, list[RunRow]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r.solver and r.method in exact and r.source:
            key = (r.instance, r.problem, r.budget, r.seed)
            cases[key][r.method].append(r)
    return cases


def strength_rows(rows: Sequence[RunRow]) -> list[dict[str, Any]]:
    """One row per case and formulation (see the module docstring)."""
    from ..models.lp_bounds import LP_BOUNDS
    from ..sources import load_instance
    from .derived import derive

    out = []
    cases = _rows_by_case(derive(rows))  # best_known: published, else the best run
    for (name, problem, budget, seed), forms in sorted(cases.items(), key=str):
        first = next(iter(forms.values()))[0]
        inst = load_instance(first.source, None, first.tr)
        dist = float(first.budget_distance)
        for form, rs in sorted(forms.items()):
            lp = next((r.root_lp_bound for r in rs if r.root_lp_bound is not None),
                      None)
            root = next((r.root_bound for r in rs if r.root_bound is not None), None)
            best = first.best_known
            proofs = [r.runtime_s for r in rs if r.status == "optimal"]
            row = {"case": f"{name} {problem} {budget}" + ("" if seed is None else f" s{seed}"),
                   "n": first.n, "formulation": form, "lp": lp, "root": root,
                   "root_gap": None if root is None or best is None else
                   relative_gap(root, best), "proof_s": min(proofs) if proofs else None}
            if form in LP_BOUNDS and _estimate(form, inst.n_sensors) <= MAX_VARIABLES:
                row.update(model_size(form, inst, problem, dist))
                row["lp_cvxpy"] = LP_BOUNDS[form](inst, problem, dist)
            out.append(row)
    return out


def strength_section(rows: Sequence[RunRow]) -> str | None:
    """The markdown section, or ``None`` when fewer than two formulations ran."""
    rows = as_rows(rows)
    exact = exact_methods()
    ran = {r.method for r in rows if r.solver and r.method in exact}
    if len(ran) < 2:
        return None
    table = strength_rows(rows)
    cols = ["case", "n", "formulation", "lp", "lp_cvxpy", "root", "root_gap", "variables",
            "rows", "nonzeros", "build_s", "proof_s"]
    lines = ["## Formulation strength", "",
             "Per case and formulation: `lp` the LP relaxation the solver reported, `lp_cvxpy` "
             "the same LP from an independent cvxpy statement (they must agree), `root` the "
             "bound after root cuts (`lazy`; the LP for the compact models), `root_gap` its "
             "gap to the best known value, the model's size and build time, and `proof_s` "
             "the fastest time to proof over solvers (`-`: not proved). A smaller LP is a "
             "stronger formulation (the problem maximises). Theorems: LP(mcf) <= LP(scf), "
             "and on closed tours LP(gsec) <= LP(mcf); observed only: LP(mtz-dl) <= "
             "LP(mtz) and LP(gsec) = LP(mcf) (see docs/models.md).", "",
             "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in table:
        lines.append("| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |")
    mismatch = [r for r in table if r.get("lp") is not None and r.get("lp_cvxpy") is not None
                and abs(r["lp"] - r["lp_cvxpy"]) > 1e-5 * max(1.0, abs(r["lp"]))]
    lines += ["", f"LP values that disagree with cvxpy: {len(mismatch)} of "
                  f"{sum(r.get('lp_cvxpy') is not None for r in table)}."]
    return "\n".join(lines) + "\n"


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
