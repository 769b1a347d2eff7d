"""``gap-report --preset thesis``: the thesis's chapter 6 experiments and its claims.

The runs use the thesis simulator's own networks (shipped in ``dcr_opt/data/networks``)
and its energy model (100 J per metre):

- ``fig12``: Network1-5 (99 sensors, 10 km x 10 km) at 0.5/1/1.5/2 kWh, BC-TSP, greedy1,
  greedy2, yang and marl (3 seeds) (Figs. 12-13);
- ``fig21``: N1-N8 (19 sensors) at 50-120 Wh, BC-TSP, marl (3 seeds) against the exact
  optimum (``lazy`` on HiGHS) (Figs. 21-22);
- ``fig24``: T1-T5 (99 sensors, 2 km x 2 km, Tr 200 m as in the simulator's code) at
  0.2-1 kWh, BC-CSP against BC-TSP with greedy1, greedy2 and marl (Fig. 24);
- ``fig25``: Network1-5 at 0.5-2 kWh, BC-CSP (Tr 500 m), yang against yang-packets (Fig. 25);
- ``fig18``: Network1 at 0.5-2 kWh, marl with 1, 5, 10 and 15 agents (Figs. 18-20).

:func:`claims` then measures each of the thesis's claims on those rows.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from statistics import mean
from typing import Any

from ..sources import load_instance
from .experiment import RunSpec
from .rows import RunRow, as_rows

MARL_SEEDS = (0, 1, 2)


def _spec(src: str, tr: float | None, problem: str, budget: str, method: str, group: str, *,
          seed: int | None = None, solver: str | None = None, time_limit: float | None = None,
          options: tuple = ()) -> RunSpec:
    inst = load_instance(src, None, tr)
    return RunSpec(src, inst.content_hash(), inst.name, inst.n_sensors, problem, budget, method,
                   solver, None, seed, time_limit, tr, None, options, group)


def thesis_runs() -> list[RunSpec]:
    """Every run of the thesis preset (see the module docstring)."""
    runs: list[RunSpec] = []
    kwh = ("0.5kWh", "1kWh", "1.5kWh", "2kWh")
    for k in range(1, 6):
        src = f"@Network{k}"
        for b in kwh:
            for m in ("greedy1", "greedy2", "yang"):
                runs.append(_spec(src, None, "tsp", b, m, "fig12"))
            runs += [_spec(src, None, "tsp", b, "marl", "fig12", seed=s) for s in MARL_SEEDS]
            for m in ("yang", "yang-packets"):
                runs.append(_spec(src, None, "csp", b, m, "fig25"))
    for k in range(1, 9):
        for wh in range(50, 121, 10):
            b = f"{wh}Wh"
            runs += [_spec(f"@N{k}", None, "tsp", b, "marl", "fig21", seed=s) for s in MARL_SEEDS]
            runs.append(_spec(f"@N{k}", None, "tsp", b, "lazy", "fig21", solver="highs",
                              time_limit=120.0))
    for k in range(1, 6):
        for b in ("0.2kWh", "0.4kWh", "0.6kWh", "0.8kWh", "1kWh"):
            for problem in ("tsp", "csp"):
                for m in ("greedy1", "greedy2"):
                    runs.append(_spec(f"@T{k}", 200.0, problem, b, m, "fig24"))
                runs.append(_spec(f"@T{k}", 200.0, problem, b, "marl", "fig24", seed=0))
    for b in kwh:
        for agents in (1, 5, 10, 15):
            runs.append(_spec("@Network1", None, "tsp", b, "marl", "fig18", seed=0,
                              options=(("agents", agents),)))
    return runs


def _mean_by(rows, group, **match) -> float | None:
    vals = [r.objective for r in rows if r.group == group and r.objective
            is not None and all(getattr(r, k) == v for k, v in match.items())]
    return mean(vals) if vals else None


def claims(rows: Sequence[RunRow]) -> list[dict[str, Any]]:
    """The thesis's claims, each with the figure measured on ``rows`` and whether it holds."""
    rows = as_rows(rows)
    out = []
    # 1. MARL within 0.2% of the ILP optimum (Figs. 21-22)
    exact = {(r.instance, r.budget): r for r in rows if r.group == "fig21"
             and r.method == "lazy" and r.status == "optimal"}
    gaps = [(exact[(r.instance, r.budget)].objective - r.objective)
            / max(exact[(r.instance, r.budget)].objective, 1)
            for r in rows if r.group == "fig21" and r.method == "marl"
            and (r.instance, r.budget) in exact and r.objective is not None]
    g = mean(gaps) if gaps else None
    out.append({"claim": "MARL is within 0.2% of the ILP optimum (N1-N8, 50-120 Wh)",
                "measured": None if g is None else f"{100 * g:.2f}% below on average "
                f"({len(gaps)} runs, {len(exact)} proved optima)",
                "holds": None if g is None else g <= 0.002})
    # 2. Greedy 2 beats Yang's (Fig. 12)
    g2, yg = _mean_by(rows, "fig12", method="greedy2"), _mean_by(rows, "fig12", method="yang")
    out.append({"claim": "Greedy 2 collects more than Yang's algorithm (Network1-5, BC-TSP)",
                "measured": None if g2 is None or yg is None else
                f"greedy2 {g2:.0f} vs yang {yg:.0f} packets on average ({g2 / yg - 1:+.1%})",
                "holds": None if g2 is None or yg is None else g2 > yg})
    # 3. CSP collects about 40% more than TSP (Fig. 24)
    ratios = []
    per = defaultdict(dict)
    for r in rows:
        if r.group == "fig24" and r.objective is not None:
            per[(r.instance, r.budget, r.method)][r.problem] = r.objective
    for v in per.values():
        if v.get("tsp"):
            ratios.append(v.get("csp", 0) / v["tsp"] - 1)
    rr = mean(ratios) if ratios else None
    out.append({"claim": "BC-CSP collects about 40% more than BC-TSP (T1-T5, Tr 200 m)",
                "measured": None if rr is None else f"{rr:+.1%} on average over "
                f"{len(ratios)} cases", "holds": None if rr is None else 0.3 <= rr <= 0.5})
    # 4. 25% more than existing approaches: MARL against Yang's (Fig. 12)
    ml = _mean_by(rows, "fig12", method="marl")
    out.append({"claim": "Our algorithms collect 25% more than existing approaches "
                "(MARL against Yang's, Network1-5, BC-TSP)",
                "measured": None if ml is None or yg is None else
                f"marl {ml:.0f} vs yang {yg:.0f} packets ({ml / yg - 1:+.1%})",
                "holds": None if ml is None or yg is None else ml / yg - 1 >= 0.25})
    # 5. Yang with the thesis's packet criterion beats Yang's own (Fig. 25)
    yp = _mean_by(rows, "fig25", method="yang-packets")
    yc = _mean_by(rows, "fig25", method="yang")
    out.append({"claim": "The packet criterion beats Yang's sensor-count criterion (BC-CSP)",
                "measured": None if yp is None or yc is None else
                f"yang-packets {yp:.0f} vs yang {yc:.0f} ({yp / yc - 1:+.1%})",
                "holds": None if yp is None or yc is None else yp > yc})
    return out


def claims_section(rows: Sequence[RunRow]) -> str:
    lines = ["## Thesis claims", "", "| claim | measured here | holds |", "|---|---|---|"]
    for c in claims(rows):
        holds = "n/a" if c["holds"] is None else ("yes" if c["holds"] else "no")
        lines.append(f"| {c['claim']} | {c['measured'] or 'not measured'} | {holds} |")
    return "\n".join(lines) + "\n"
