"""The gap report's figures: gaps to best, bounds over time, performance profile, routes.

Every method label has one style (:func:`dcr_opt.figures.style`): a colour per method
family, a line style or bar hatch per solver, a marker when warm-started.
"""

from __future__ import annotations

import math
import textwrap
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..figures import file_stem, parse_label, plt, save, style
from .labels import method_label
from .metrics import performance_profile
from .rows import RunRow, as_rows

#: Panels of one page of the bounds-over-time figure (every case is drawn, on as many
#: pages as it takes), and route figures at most.
MAX_BOUND_PANELS = 6
MAX_ROUTE_FIGURES = 24

#: What each kind of figure shows, printed under it in the report.
CAPTIONS = {
    "gap": "Gap to the best known value of each case (one dot per case and seed), per "
           "method label, grouped by method family (colour). 0% on the left is the best "
           "any run found (or the published value); further right is worse.",
    "bounds": "Best route (thick) and dual bound (thin) against time, one panel per case, "
              "log time. The y-range is set by the runs that end near the case's best "
              "value; runs ending outside it are counted in the panel's title.",
    "profile": "Dolan-More performance profile of the time to proof: the share of cases "
               "each exact label proved within tau times the fastest label's time on that "
               "case. Higher and further left is better; colour by method family, line "
               "style by solver, markers for a warm start.",
    "strength": "Root gap to the best known value against the number of sensors, mean per "
                "formulation: a stronger formulation sits lower.",
    "route": "The best route found for the case, drawn from the named run; the title also "
             "counts the other labels that reached the same value.",
}


def plots(rows: Sequence[RunRow], out: Path) -> dict[str, tuple[Path, str]]:
    """Write every figure of the report into ``out``; ``{title: (path, caption)}``. ``rows``:
    derived :class:`.RunRow` s (or their dicts, as ``results.jsonl`` holds them)."""
    rows = as_rows(rows)
    figs: dict[str, tuple[Path, str]] = {}
    for kind, part in (("gap", gap_plots), ("bounds", bounds_plot),
                       ("profile", profile_plot), ("strength", strength_plot),
                       ("route", route_plots)):
        figs.update({title: (path, CAPTIONS[kind]) for title, path in part(rows, out).items()})
    return figs


def _legend(ax: Any, n: int) -> None:
    ax.legend(fontsize=7 if n <= 8 else 6, ncol=1 if n <= 8 else 2, frameon=False)


def gap_plots(rows: Sequence[RunRow], out: Path) -> dict[str, Path]:
    """Per problem: each method label's gap to the best known value of every case (a strip
    of dots), labels grouped by method family. A bar chart of packets from 0 hid a 10%
    difference; a gap axis shows it."""
    figs: dict[str, Path] = {}
    by_problem: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        if r.gap_to_best is not None:
            by_problem[r.problem].append(r)
    for prob, rs in sorted(by_problem.items()):
        labels = sorted({method_label(r) for r in rs},
                        key=lambda lab: (parse_label(lab)[0], lab))
        fig, ax = plt.subplots(figsize=(7.5, 1.2 + 0.28 * len(labels)))
        for k, lab in enumerate(labels):
            gaps = [100 * r.gap_to_best for r in rs if method_label(r) == lab]
            jitter = [k + 0.25 * ((t * 0.618) % 1.0 - 0.5) for t in range(len(gaps))]
            st = style(lab)
            ax.scatter(gaps, jitter, s=14, color=st["color"], alpha=0.8, zorder=3,
                       marker="o" if st["marker"] is None else "D",
                       edgecolors="none")
            ax.plot([sum(gaps) / len(gaps)] * 2, [k - 0.35, k + 0.35], color=st["color"],
                    lw=1.5, zorder=2)  # the mean
        ax.set_yticks(range(len(labels)), labels, fontsize=7)
        for tick, lab in zip(ax.get_yticklabels(), labels, strict=True):
            tick.set_color(style(lab)["color"])
        ax.invert_yaxis()
        ax.axvline(0, color="0.6", lw=0.8)
        ax.set_xlim(left=-0.5)
        ax.set_xlabel("gap to the case's best known value (%); bar: mean")
        ax.set_title(f"BC-{prob.upper()}: {len({(r.instance, r.budget) for r in rs})} "
                     "cases", fontsize=9)
        ax.grid(axis="x", color="0.9", zorder=0)
        figs[f"gap to best, {prob.upper()}"] = save(fig, out / f"gap_to_best_{prob}.png")
    return figs


def bounds_plot(rows: Sequence[RunRow], out: Path) -> dict[str, Path]:
    """Best route (thick) and bound (thin) against time, one panel per case, log time;
    every case, :data:`MAX_BOUND_PANELS` to a page."""
    cases: dict[tuple, list] = defaultdict(list)
    for r in rows:
        if r.trace:
            cases[(r.instance, r.problem, r.budget, r.seed)].append(r)
    ordered = sorted(cases.items(), key=lambda kv: str(kv[0]))
    pages = [ordered[k:k + MAX_BOUND_PANELS] for k in range(0, len(ordered), MAX_BOUND_PANELS)]
    figs = {}
    for number, page in enumerate(pages, 1):
        name = "bounds_over_time.png" if number == 1 else f"bounds_over_time_{number}.png"
        title = "bounds over time" + (f" ({number} of {len(pages)})" if len(pages) > 1 else "")
        figs[title] = _bounds_page(page, out / name)
    return figs


def _y_range(primal: list[float], dual: list[float]) -> tuple[float, float, int]:
    """A panel's y-range from its runs' final values, around the best route's value:
    values more than half of it away do not stretch it (they are counted instead)."""
    best = max(primal) if primal else max(dual)
    scale = max(abs(best), 1.0)
    inside = [v for v in primal + dual if abs(v - best) <= 0.5 * scale]
    lo, hi = min(inside), max(inside)
    pad = max(1.0, 0.1 * (hi - lo), 0.02 * scale)
    return max(0.0, lo - pad), hi + pad, len(primal) + len(dual) - len(inside)


def _bounds_page(page: list, path: Path) -> Path:
    ncol = min(3, len(page))
    nrow = math.ceil(len(page) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow + 0.9),
                             squeeze=False)
    handles: dict[str, Any] = {}
    for ax, ((inst, prob, budget, seed), rs) in zip(axes.flat, page, strict=False):
        primal: list[float] = []
        dual: list[float] = []
        for r in rs:
            lab = method_label(r)
            st = style(lab)
            p = [(max(t, 1e-3), v) for t, v, _ in r.trace if v is not None]
            d = [(max(t, 1e-3), b) for t, _, b in r.trace if b is not None]
            if p:
                handles[lab], = ax.step(*zip(*p, strict=True), where="post", lw=1.8, **st)
                primal.append(p[-1][1])
            if d:
                ax.step(*zip(*d, strict=True), where="post", lw=0.9, alpha=0.6,
                        color=st["color"], linestyle=st["linestyle"])
                dual.append(d[-1][1])
        outside = 0
        if primal or dual:
            lo, hi, outside = _y_range(primal, dual)
            ax.set_ylim(lo, hi)
        ax.set_xscale("log")
        ax.set_title(f"{inst} {prob.upper()} {budget}" + ("" if seed is None else f" s{seed}")
                     + (f" ({outside} off the range)" if outside else ""), fontsize=8)
        ax.set_xlabel("time (s, log scale)")
        ax.set_ylabel("packets")
    for ax in list(axes.flat)[len(page):]:
        ax.set_visible(False)
    fig.suptitle("best route (thick) and bound (thin) over time", fontsize=9)
    labels = sorted(handles, key=lambda lab: (parse_label(lab)[0], lab))
    fig.legend([handles[k] for k in labels], labels, loc="lower center", fontsize=7,
               ncol=min(6, len(labels)), frameon=False)
    rows_of_legend = math.ceil(len(labels) / 6)
    return save(fig, path, rect=(0, (0.25 + 0.18 * rows_of_legend) / (3.2 * nrow + 0.9),
                                 1, 1))


def profile_plot(rows: Sequence[RunRow], out: Path) -> dict[str, Path]:
    """Dolan-More performance profile of the time to proof, on a log2 tau axis."""
    times: dict[str, dict[str, float | None]] = defaultdict(dict)
    for r in rows:
        if r.trace is not None and r.solver:
            case = f"{r.instance}|{r.problem}|{r.budget}|{r.seed}"
            times[method_label(r)][case] = (r.runtime_s if r.status == "optimal"
                                            else None)
    if not times:
        return {}
    taus = [2 ** (k / 8) for k in range(0, 8 * 12 + 1)]  # 1 .. 4096
    prof = performance_profile(times, taus)
    fig, ax = plt.subplots(figsize=(8.4, 4.2))
    for lab in sorted(prof, key=lambda lab: (parse_label(lab)[0], lab)):
        st = style(lab)
        st.pop("markevery")
        ax.step(taus, prof[lab], where="post", label=lab, markevery=12, **st)
    ax.set_xscale("log", base=2)
    ax.set_xlabel("tau: time to proof / fastest time to proof (log2 scale)")
    ax.set_ylabel("share of cases proved within tau")
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=7 if len(prof) <= 16 else 6, ncol=1 if len(prof) <= 16 else 2,
              frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # off the curves
    return {"performance profile": save(fig, out / "performance_profile.png")}


def strength_plot(rows: Sequence[RunRow], out: Path) -> dict[str, Path]:
    """Root gap against the number of sensors, one line per formulation (mean over runs)."""
    from .strength import exact_methods

    exact = exact_methods()
    gaps: dict[str, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r.solver and r.method in exact and r.root_gap is not None:
            gaps[r.method][int(r.n)].append(float(r.root_gap))
    if len(gaps) < 2:
        return {}
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for form, by_n in sorted(gaps.items()):
        ns = sorted(by_n)
        st = style(form)
        ax.plot(ns, [100 * sum(by_n[n]) / len(by_n[n]) for n in ns], marker="o", label=form,
                color=st["color"])
    ax.set_xlabel("sensors n")
    ax.set_ylabel("root gap to the best known value (%, mean)")
    _legend(ax, len(gaps))
    return {"root gap by formulation": save(fig, out / "root_gap_by_formulation.png")}


def route_plots(rows: Sequence[RunRow], out: Path) -> dict[str, Path]:
    """The best route of each case, drawn from a run that proved it when one did (then the
    shortest), naming how many other labels reached its value."""
    from ..sources import load_instance

    def rank(r: RunRow) -> tuple:
        return (r.objective, r.status == "optimal", -(r.length or 0.0))

    figs = {}
    best: dict[tuple, RunRow] = {}
    reached: dict[tuple, set[str]] = defaultdict(set)
    for r in rows:
        c = (r.instance, r.problem, r.budget)
        if r.route and (c not in best or rank(r) > rank(best[c])):
            best[c] = r
    for r in rows:
        c = (r.instance, r.problem, r.budget)
        if c in best and r.objective == best[c].objective:
            reached[c].add(method_label(r))
    for c, r in sorted(best.items())[:MAX_ROUTE_FIGURES]:
        if r.source:
            figs[f"route {c[0]} {c[1]} {c[2]}"] = _route_figure(
                load_instance(r.source, None, r.tr), r, sorted(reached[c]), out)
    return figs


def _route_figure(inst: Any, r: RunRow, labels: list[str], out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(5.2, 5.6))
    xy = inst.xy
    ax.scatter(xy[inst.sensors, 0], xy[inst.sensors, 1], s=12, c="0.5", zorder=2,
               label="sensor")
    idx = inst.to_indices(r.route)
    if r.problem == "csp":
        for i in idx:
            ax.add_patch(plt.Circle(xy[i], inst.transmission_range, alpha=0.12,
                                    color="tab:orange", zorder=1))
    ax.plot(xy[idx, 0], xy[idx, 1], "-o", ms=4, color="tab:blue", zorder=3, label="route")
    ax.plot(*xy[0], "ks", ms=8, zorder=4, label="depot")
    ax.set_aspect("equal")
    unit = f" ({inst.unit})" if getattr(inst, "unit", None) else ""
    ax.set_xlabel(f"x{unit}")
    ax.set_ylabel(f"y{unit}")
    drawn = method_label(r)
    others = [lab for lab in labels if lab != drawn]
    also = f"; {len(others)} other labels reached it too" if others else ""
    ax.set_title(textwrap.fill(f"{r.instance} {r.problem.upper()} {r.budget}: "
                               f"{r.objective} packets, route of {drawn}{also}", 60),
                 fontsize=8)
    ax.legend(fontsize=7, loc="best", frameon=False)
    return save(fig, out / f"route_{file_stem(r.instance)}_{r.problem}_"
                          f"{file_stem(str(r.budget))}.png")
