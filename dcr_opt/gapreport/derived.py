"""The figures derived for each stored run before it is reported: the case's best known
value (the best of its runs, or the published value of a library instance), the gap to
it, the root gap and the primal integral."""

from __future__ import annotations

import csv
import dataclasses
from collections.abc import Iterable, Mapping
from typing import Any

from ..data import DATA_DIR
from ..solution import relative_gap
from .metrics import primal_integral
from .rows import RunRow, as_rows


def published_values() -> dict[tuple[str, float], float]:
    """Published values of library instances (``known_values.csv``), by (name, budget)."""
    out = {}
    with open(DATA_DIR / "known_values.csv", encoding="utf-8") as fh:
        for rec in csv.DictReader(fh):
            out[(rec["instance"], float(rec["budget"]))] = float(rec["value"])
    return out


def derive(rows: Iterable[RunRow | Mapping[str, Any]]) -> list[RunRow]:
    """Copies of the rows with best_known, gap_to_best, root_gap and primal_integral set.

    The best known value of a case is the best objective of any run of it, or the
    published value for a library instance (BC-TSP at the file's budget) if higher.
    """
    rows = as_rows(rows)
    pub = published_values()
    best: dict[tuple, tuple[float, str]] = {}
    for r in rows:
        if r.objective is None:
            continue
        c = (r.instance, r.problem, r.budget)
        if c not in best or r.objective > best[c][0]:
            best[c] = (float(r.objective), "runs")
    for r in rows:
        c = (r.instance, r.problem, r.budget)
        try:
            key = (r.instance, float(r.budget))
        except (TypeError, ValueError):
            key = None
        if r.problem == "tsp" and key in pub and pub[key] > best.get(c, (-1, ""))[0]:
            best[c] = (pub[key], "published")
    out = []
    for r in rows:
        bk, src = best.get(r.case, (None, None))
        obj = r.objective
        integral = None
        if bk is not None and r.runtime_s is not None:
            trace = [(p[0], p[1]) for p in r.trace]
            if not trace and obj is not None:
                trace = [(r.runtime_s, obj)]
            integral = primal_integral(trace, max(r.runtime_s, 1e-9), bk)
        out.append(dataclasses.replace(
            r, best_known=bk, best_known_source=src,
            gap_to_best=None if bk is None or obj is None else relative_gap(bk, obj),
            root_gap=(None if bk is None or r.root_bound is None
                      else relative_gap(r.root_bound, bk)),
            primal_integral=integral))
    return out
