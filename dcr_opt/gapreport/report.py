"""The gap report: derived figures per run, summaries per method, files and plots."""

from __future__ import annotations

import csv
import json
import math
from collections import defaultdict
from pathlib import Path
from typing import Any

from ..data import DATA_DIR
from ..solution import relative_gap
from .metrics import performance_profile, primal_integral, shifted_geometric_mean

CSV_COLUMNS = ["instance", "n", "problem", "budget", "method", "options", "solver", "warm_start",
               "seed",
               "status", "objective", "bound", "gap", "root_bound", "root_gap", "runtime_s",
               "time_to_first_s", "time_to_best_s", "nodes", "cuts", "primal_integral",
               "gap_to_best", "validated", "best_known", "best_known_source", "length", "error"]


def published_values() -> dict[tuple[str, float], float]:
    """Published values of library instances (``known_values.csv``), by (name, budget)."""
    out = {}
    with open(DATA_DIR / "known_values.csv", encoding="utf-8") as fh:
        for rec in csv.DictReader(fh):
            out[(rec["instance"], float(rec["budget"]))] = float(rec["value"])
    return out


def method_label(row: dict[str, Any]) -> str:
    label = row["method"]
    if row.get("options"):
        label += "[" + ",".join(f"{k}={v}" for k, v in sorted(row["options"].items())) + "]"
    if row.get("solver"):
        label += f"/{row['solver']}"
    if row.get("warm_start") not in (None, "none"):
        label += f"+{row['warm_start']}"
    return label


def derive(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Add best_known, gap_to_best, root_gap and primal_integral to every row.

    The best known value of a case is the best objective of any run of it, or the
    published value for a library instance (BC-TSP at the file's budget) if higher.
    """
    pub = published_values()
    best: dict[tuple, tuple[float, str]] = {}
    for r in rows:
        if r.get("objective") is None:
            continue
        c = (r["instance"], r["problem"], r["budget"])
        if c not in best or r["objective"] > best[c][0]:
            best[c] = (float(r["objective"]), "runs")
    for r in rows:
        c = (r["instance"], r["problem"], r["budget"])
        try:
            key = (r["instance"], float(r["budget"]))
        except (TypeError, ValueError):
            key = None
        if r["problem"] == "tsp" and key in pub and pub[key] > best.get(c, (-1, ""))[0]:
            best[c] = (pub[key], "published")
    out = []
    for r in rows:
        r = dict(r)
        c = (r["instance"], r["problem"], r["budget"])
        bk, src = best.get(c, (None, None))
        r["best_known"], r["best_known_source"] = bk, src
        obj = r.get("objective")
        r["gap_to_best"] = None if bk is None or obj is None else relative_gap(bk, obj)
        r["root_gap"] = (None if bk is None or r.get("root_bound") is None
                         else relative_gap(r["root_bound"], bk))
        if bk is not None and r.get("runtime_s") is not None:
            trace = [(p[0], p[1]) for p in r.get("trace") or []]
            if not trace and obj is not None:
                trace = [(r["runtime_s"], obj)]
            r["primal_integral"] = primal_integral(trace, max(r["runtime_s"], 1e-9), bk)
        else:
            r["primal_integral"] = None
        out.append(r)
    return out


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per method label: runs, proved optimal, shifted geometric mean runtime (shift 10 s),
    mean and max gap, mean gap to best known, errors."""
    groups: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        groups[method_label(r)].append(r)
    out = []
    for label, rs in sorted(groups.items()):
        gaps = [r["gap"] for r in rs if r.get("gap") is not None]
        tb = [r["gap_to_best"] for r in rs if r.get("gap_to_best") is not None]
        out.append({
            "method": label, "runs": len(rs),
            "optimal": sum(r.get("status") == "optimal" for r in rs),
            "errors": sum(r.get("status") == "error" for r in rs),
            "sgm_runtime_s": shifted_geometric_mean(r["runtime_s"] for r in rs
                                                    if r.get("runtime_s") is not None),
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


def extra_sections(rows: list[dict[str, Any]], longevity_rounds: int | None = None
                   ) -> list[str]:
    """Sections before the standard ones: the thesis's claims when the rows carry its
    groups, and (``longevity_rounds``) a longevity section on the first three cases."""
    sections = []
    if any(r.get("group") for r in rows):
        from .thesis import claims_section

        sections.append(claims_section(rows))
    if longevity_rounds is not None:
        from ..longevity import LongevityConfig, markdown_section
        from ..sources import load_instance

        cases = list(dict.fromkeys((r["source"], r.get("tr"), r["budget"]) for r in rows
                                   if r.get("source")))[:3]
        sections.append(markdown_section(
            [(load_instance(src, None, tr), b) for src, tr, b in cases],
            LongevityConfig(rounds=longevity_rounds)))
    return sections


def write(rows: list[dict[str, Any]], out: Path, plots: bool = True,
          sections: list[str] = ()) -> tuple[dict[str, Path], list[dict[str, Any]]]:
    """Write results.csv, results.jsonl, report.md (with extra markdown ``sections`` after
    the tables) and the PNG plots into ``out``; return the files and the per-method summary."""
    out.mkdir(parents=True, exist_ok=True)
    rows = sorted(derive(rows), key=lambda r: (r["instance"], r["problem"], str(r["budget"]),
                                               method_label(r), str(r.get("seed"))))
    files = {"csv": out / "results.csv", "jsonl": out / "results.jsonl",
             "md": out / "report.md"}
    with open(files["csv"], "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows({k: _cell(k, r.get(k)) for k in CSV_COLUMNS} for r in rows)
    with open(files["jsonl"], "w", encoding="utf-8") as fh:
        for r in rows:
            fh.write(json.dumps(r) + "\n")
    summary = summarise(rows)
    figs = _plots(rows, out) if plots else {}
    files["md"].write_text(_markdown(rows, summary, figs, sections), encoding="utf-8")
    return files, summary


def _table(cols: list[str], rows: list[dict[str, Any]]) -> list[str]:
    return ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols),
            *("| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |" for r in rows)]


def _markdown(rows, summary, figs, sections=()) -> str:
    """The page a reader opens: what the runs say first (the extra sections, such as the
    thesis's claims, and the per-method summary), then errors and figures; the per-run
    table last, collapsed (every figure of every run is also in results.csv)."""
    n_cases = len({(r["instance"], r["problem"], r["budget"]) for r in rows})
    lines = ["# Gap report", "",
             f"{len(rows)} runs over {n_cases}"
             " cases. Gap: |bound - objective| / max(|bound|, |objective|) (MIPLIB). Gap to best:"
             " the same against the best known value of the case (best objective of any run, or"
             " the published value of a library instance). Primal integral: Berthold's, in"
             " seconds over the run's own runtime. Runtime mean: shifted geometric mean, shift"
             " 10 s."]
    for section in sections:
        lines += ["", section.rstrip()]
    lines += ["", "## Per method", "", *_table(
        ["method", "runs", "optimal", "errors", "sgm_runtime_s", "mean_gap", "max_gap",
         "mean_gap_to_best"], summary)]
    errors = [r for r in rows if r.get("status") == "error"]
    if errors:
        lines += ["", "## Errors", ""]
        lines += [f"- {r['instance']} {r['problem']} {r['budget']} {method_label(r)}: "
                  f"{r.get('error')}" for r in errors]
    if figs:
        lines += ["", "## Figures", ""]
        lines += [f"![{name}]({path.name})" for name, path in figs.items()]
    per_run = [dict(r, method=method_label(r)) for r in rows]
    lines += ["", "## Per run", "", f'<details markdown="1"><summary>{len(rows)} runs (also in '
              "results.csv)</summary>", "", *_table(
                  ["instance", "problem", "budget", "method", "seed", "status", "objective",
                   "bound", "gap", "root_gap", "runtime_s", "gap_to_best", "primal_integral",
                   "validated"], per_run), "", "</details>"]
    return "\n".join(lines) + "\n"


def _plots(rows: list[dict[str, Any]], out: Path) -> dict[str, Path]:
    from ..figures import plt

    figs: dict[str, Path] = {}
    for part in (_packet_plots, _bounds_plot, _profile_plot, _route_plots):
        figs.update(part(rows, out, plt))
    return figs


def _packet_plots(rows: list[dict[str, Any]], out: Path, plt: Any) -> dict[str, Path]:
    """Packets against budget per method (the thesis's bar charts), per instance/problem."""
    from ..figures import save

    figs: dict[str, Path] = {}
    by_ip: dict[tuple, list] = defaultdict(list)
    for r in rows:
        if r.get("objective") is not None:
            by_ip[(r["instance"], r["problem"])].append(r)
    for (inst, prob), rs in sorted(by_ip.items()):
        budgets = list(dict.fromkeys(r["budget"] for r in rs))
        labels = sorted({method_label(r) for r in rs})
        fig, ax = plt.subplots(figsize=(7.0, 4.0))
        width = 0.8 / max(1, len(labels))
        for k, lab in enumerate(labels):
            vals = []
            for b in budgets:
                objs = [r["objective"] for r in rs if r["budget"] == b and method_label(r) == lab]
                vals.append(sum(objs) / len(objs) if objs else 0)
            ax.bar([i + k * width for i in range(len(budgets))], vals, width, label=lab)
        ax.set_xticks([i + 0.4 - width / 2 for i in range(len(budgets))], budgets)
        ax.set_xlabel("budget")
        ax.set_ylabel("packets collected (mean over seeds)")
        ax.set_title(f"{inst} ({prob.upper()})")
        ax.legend(fontsize=7)
        path = save(fig, out / f"packets_{_safe(inst)}_{prob}.png")
        figs[f"packets {inst} {prob}"] = path
    return figs


def _bounds_plot(rows: list[dict[str, Any]], out: Path, plt: Any) -> dict[str, Path]:
    """Primal and dual bound against time for the first 12 exact runs."""
    from ..figures import save

    figs: dict[str, Path] = {}
    exact = [r for r in rows if r.get("trace")]
    if exact:
        fig, ax = plt.subplots(figsize=(7.0, 4.0))
        for r in exact[:12]:
            tr = r["trace"]
            lab = f"{r['instance']} {r['problem']} {r['budget']} {method_label(r)}"
            p = [(t, v) for t, v, _ in tr if v is not None]
            d = [(t, b) for t, _, b in tr if b is not None]
            if p:
                line, = ax.step([x for x, _ in p], [y for _, y in p], where="post", label=lab)
                if d:
                    ax.step([x for x, _ in d], [y for _, y in d], where="post", ls="--",
                            color=line.get_color())
        ax.set_xlabel("time (s)")
        ax.set_ylabel("packets: primal (solid), bound (dashed)")
        ax.legend(fontsize=6)
        path = save(fig, out / "bounds_over_time.png")
        figs["bounds over time"] = path
    return figs


def _profile_plot(rows: list[dict[str, Any]], out: Path, plt: Any) -> dict[str, Path]:
    """Dolan-More performance profile of the time to proof."""
    from ..figures import save

    figs: dict[str, Path] = {}
    times: dict[str, dict[str, float | None]] = defaultdict(dict)
    for r in rows:
        if r.get("trace") is not None and r.get("solver"):
            case = f"{r['instance']}|{r['problem']}|{r['budget']}|{r.get('seed')}"
            times[method_label(r)][case] = (r["runtime_s"] if r.get("status") == "optimal"
                                            else None)
    if times:
        taus = [1 + 0.25 * k for k in range(0, 41)]
        prof = performance_profile(times, taus)
        fig, ax = plt.subplots(figsize=(6.0, 4.0))
        for lab, ys in sorted(prof.items()):
            ax.step(taus, ys, where="post", label=lab)
        ax.set_xlabel("tau (runtime / fastest)")
        ax.set_ylabel("share of cases proved optimal")
        ax.set_ylim(0, 1.02)
        ax.legend(fontsize=7)
        path = save(fig, out / "performance_profile.png")
        figs["performance profile"] = path
    return figs


def _route_plots(rows, out, plt) -> dict[str, Path]:
    from ..figures import save
    from ..sources import load_instance

    figs = {}
    best: dict[tuple, dict] = {}
    for r in rows:
        c = (r["instance"], r["problem"], r["budget"])
        if r.get("route") and (c not in best or r["objective"] > best[c]["objective"]):
            best[c] = r
    for (inst_name, prob, budget), r in sorted(best.items())[:24]:
        source = r.get("source")
        if not source:
            continue
        inst = load_instance(source, None, r.get("tr"))
        fig, ax = plt.subplots(figsize=(5.0, 5.0))
        xy = inst.xy
        ax.scatter(xy[inst.sensors, 0], xy[inst.sensors, 1], s=12, c="0.5", zorder=2)
        idx = inst.to_indices(r["route"])
        if prob == "csp":
            for i in idx:
                ax.add_patch(plt.Circle(xy[i], inst.transmission_range, alpha=0.12,
                                        color="tab:orange", zorder=1))
        ax.plot(xy[idx, 0], xy[idx, 1], "-o", ms=4, color="tab:blue", zorder=3)
        ax.plot(*xy[0], "ks", ms=8, zorder=4)
        ax.set_aspect("equal")
        ax.set_title(f"{inst_name} {prob.upper()} {budget}: {r['objective']} packets "
                     f"({method_label(r)})", fontsize=8)
        path = save(fig, out / f"route_{_safe(inst_name)}_{prob}_{_safe(str(budget))}.png")
        figs[f"route {inst_name} {prob} {budget}"] = path
    return figs


def _safe(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in text)
