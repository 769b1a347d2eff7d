"""The gap report: derived figures per run, summaries per method, files and plots."""

from __future__ import annotations

import csv
import json
import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .derived import derive, published_values
from .labels import method_label
from .metrics import shifted_geometric_mean
from .rows import RunRow, as_rows

__all__ = ["derive", "method_label", "published_values", "summarise", "write"]

CSV_COLUMNS = ["instance", "n", "problem", "budget", "method", "options", "solver", "warm_start",
               "seed", "status", "objective", "bound", "gap", "root_bound", "root_gap",
               "runtime_s", "time_to_first_s", "time_to_best_s", "nodes", "cuts",
               "primal_integral", "gap_to_best", "validated", "best_known",
               "best_known_source", "length", "peak_rss_mb", "error"]


def summarise(rows: Sequence[RunRow]) -> list[dict[str, Any]]:
    """Per method label: runs, proved optimal, shifted geometric mean runtime (shift 10 s),
    mean and max gap, mean gap to best known, errors."""
    groups: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        groups[method_label(r)].append(r)
    out = []
    for label, rs in sorted(groups.items()):
        gaps = [r.gap for r in rs if r.gap is not None]
        tb = [r.gap_to_best for r in rs if r.gap_to_best is not None]
        out.append({
            "method": label, "runs": len(rs),
            "optimal": sum(r.status == "optimal" for r in rs),
            "errors": sum(r.status == "error" for r in rs),
            "sgm_runtime_s": shifted_geometric_mean(r.runtime_s for r in rs
                                                    if r.runtime_s is not None),
            "mean_gap": sum(gaps) / len(gaps) if gaps else None,
            "max_gap": max(gaps) if gaps else None,
            "mean_gap_to_best": sum(tb) / len(tb) if tb else None,
        })
    return out


def _cell(key: str, v: Any) -> Any:
    if key == "options":
        return ";".join(f"{k}={x}" for k, x in sorted((v or {}).items()))
    return _fmt(v) if isinstance(v, float) else v


def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.4g}" if not math.isinf(v) else "inf"
    return str(v)


def extra_sections(rows: Iterable[RunRow | Mapping[str, Any]],
                   longevity_rounds: int | None = None) -> list[str]:
    """Sections before the standard ones: the thesis's claims when the rows carry its
    groups, and (``longevity_rounds``) a longevity section on the first three cases."""
    rows = as_rows(rows)
    sections = []
    if any(r.group for r in rows):
        from .thesis import claims_section

        sections.append(claims_section(rows))
    if longevity_rounds is not None:
        from ..longevity import LongevityConfig, markdown_section
        from ..sources import load_instance

        cases = list(dict.fromkeys((r.source, r.tr, r.budget) for r in rows
                                   if r.source))[:3]
        sections.append(markdown_section(
            [(load_instance(src, None, tr), b) for src, tr, b in cases],
            LongevityConfig(rounds=longevity_rounds)))
    return sections


def write(rows: Iterable[RunRow | Mapping[str, Any]], out: Path, plots: bool = True,
          sections: Sequence[str] = ()) -> tuple[dict[str, Path], list[dict[str, Any]]]:
    """Write results.csv, results.jsonl, report.md (with extra markdown ``sections`` after
    the tables) and the PNG plots into ``out``; return the files and the per-method summary.
    ``rows``: :class:`.RunRow` s (or their dicts, as ``results.jsonl`` holds them)."""
    out.mkdir(parents=True, exist_ok=True)
    rows = sorted(derive(rows), key=lambda r: (r.instance, r.problem, str(r.budget),
                                               method_label(r), str(r.seed)))
    files = {"csv": out / "results.csv", "jsonl": out / "results.jsonl",
             "md": out / "report.md"}
    with open(files["csv"], "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows({k: _cell(k, getattr(r, k)) for k in CSV_COLUMNS} for r in rows)
    with open(files["jsonl"], "w", encoding="utf-8") as fh:
        for r in rows:
            fh.write(json.dumps(r.to_dict()) + "\n")
    summary = summarise(rows)
    if plots:
        from .plots import plots as draw

        figs = draw(rows, out)
    else:
        figs = {}
    from .strength import strength_section

    strength = strength_section(rows)
    files["md"].write_text(_markdown(rows, summary, figs, sections,
                                     [strength] if strength else []), encoding="utf-8")
    return files, summary


def _table(cols: list[str], rows: list[dict[str, Any]]) -> list[str]:
    return ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols),
            *("| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |" for r in rows)]


def _markdown(rows, summary, figs, sections=(), analyses=()) -> str:
    """The page a reader opens: the headline (what won, per problem) and the settings
    first, then the extra sections (such as the thesis's claims) and the per-method
    summary, then errors, the analyses (formulation strength) and figures; the per-run
    table last, collapsed (every figure of every run is also in results.csv)."""
    from .headline import compared, headline, settings

    lines = ["# Gap report", "", compared(rows), "", headline(rows).rstrip(), "",
             settings(rows).rstrip()]
    for section in sections:
        lines += ["", section.rstrip()]
    lines += ["", "## Per method", "",
              "Gap: |bound - objective| / max(|bound|, |objective|) (MIPLIB). Gap to best: the"
              " same against the best known value of the case (best objective of any run, or"
              " the published value of a library instance). Primal integral: Berthold's, in"
              " seconds over the run's own runtime. Runtime mean: shifted geometric mean,"
              " shift 10 s.", "", *_table(
        ["method", "runs", "optimal", "errors", "sgm_runtime_s", "mean_gap", "max_gap",
         "mean_gap_to_best"], summary)]
    errors = [r for r in rows if r.status == "error"]
    if errors:
        lines += ["", "## Errors", ""]
        lines += [f"- {r.instance} {r.problem} {r.budget} {method_label(r)}: "
                  f"{r.error}" for r in errors]
    for section in analyses:
        lines += ["", section.rstrip()]
    if figs:
        lines += ["", "## Figures"]
        said: set[str] = set()
        for name, (path, caption) in figs.items():
            lines += ["", f"![{name}]({path.name})", ""]
            # a caption once per kind of figure; the later ones of a kind say their title
            lines.append(f"*{name}.* {caption}" if caption not in said else f"*{name}.*")
            said.add(caption)
    per_run = [dict(r.to_dict(), method=method_label(r)) for r in rows]
    lines += ["", "## Per run", "", f'<details markdown="1"><summary>{len(rows)} runs (also in '
              "results.csv)</summary>", "", *_table(
                  ["instance", "problem", "budget", "method", "seed", "status", "objective",
                   "bound", "gap", "root_gap", "runtime_s", "gap_to_best", "primal_integral",
                   "validated"], per_run), "", "</details>"]
    return "\n".join(lines) + "\n"
