"""The gap report's figures: packets per budget, bounds over time, performance profile, routes.

Every method label has one style (:func:`dcr_opt.figures.style`): a colour per method
family, a line style or bar hatch per solver, a marker when warm-started.
"""

from __future__ import annotations

import math
import textwrap
from collections import defaultdict
from pathlib import Path
from typing import Any

from ..figures import hatch, plt, save, style
from .metrics import performance_profile
from .report import method_label

#: Cases drawn in the bounds-over-time figure (one panel each) and route figures at most.
MAX_BOUND_PANELS = 6
MAX_ROUTE_FIGURES = 24


def plots(rows: list[dict[str, Any]], out: Path) -> dict[str, Path]:
    """Write every figure of the report into ``out``; ``{caption: path}``."""
    figs: dict[str, Path] = {}
    for part in (packet_plots, bounds_plot, profile_plot, strength_plot, route_plots):
        figs.update(part(rows, out))
    return figs


def _legend(ax: Any, n: int) -> None:
    ax.legend(fontsize=7 if n <= 8 else 6, ncol=1 if n <= 8 else 2, frameon=False)


def packet_plots(rows: list[dict[str, Any]], out: Path) -> dict[str, Path]:
    """Packets against budget per method (the thesis's bar charts), per instance/problem."""
    figs: dict[str, Path] = {}
    by_ip: dict[tuple, list] = defaultdict(list)
    for r in rows:
        if r.get("objective") is not None:
            by_ip[(r["instance"], r["problem"])].append(r)
    for (inst, prob), rs in sorted(by_ip.items()):
        budgets = list(dict.fromkeys(r["budget"] for r in rs))
        labels = sorted({method_label(r) for r in rs})
        fig, ax = plt.subplots(figsize=(8.5, 4.2))
        width = 0.8 / max(1, len(labels))
        for k, lab in enumerate(labels):
            vals = []
            for b in budgets:
                objs = [r["objective"] for r in rs if r["budget"] == b and method_label(r) == lab]
                vals.append(sum(objs) / len(objs) if objs else 0)
            warm = style(lab)["marker"] is not None  # warm-started: lighter
            ax.bar([i + k * width for i in range(len(budgets))], vals, width, label=lab,
                   color=style(lab)["color"], hatch=hatch(lab), edgecolor="white",
                   linewidth=0.3, alpha=0.55 if warm else 1.0)
        ax.set_xticks([i + 0.4 - width / 2 for i in range(len(budgets))], budgets)
        ax.set_xlabel("budget per tour")
        ax.set_ylabel("packets collected (mean over seeds)")
        ax.set_title(f"{inst} ({prob.upper()})")
        ax.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.0, 1.0),
                  ncol=1 if len(labels) <= 14 else 2)
        figs[f"packets {inst} {prob}"] = save(fig, out / f"packets_{safe(inst)}_{prob}.png")
    return figs


def bounds_plot(rows: list[dict[str, Any]], out: Path) -> dict[str, Path]:
    """Best route (thick) and bound (thin) against time, one panel per case, log time."""
    cases: dict[tuple, list] = defaultdict(list)
    for r in rows:
        if r.get("trace"):
            cases[(r["instance"], r["problem"], r["budget"], r.get("seed"))].append(r)
    if not cases:
        return {}
    picked = sorted(cases.items(), key=lambda kv: str(kv[0]))[:MAX_BOUND_PANELS]
    ncol = min(3, len(picked))
    nrow = math.ceil(len(picked) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow + 0.9),
                             squeeze=False)
    handles: dict[str, Any] = {}
    for ax, ((inst, prob, budget, seed), rs) in zip(axes.flat, picked, strict=False):
        finals: list[float] = []
        for r in rs:
            lab = method_label(r)
            st = style(lab)
            p = [(max(t, 1e-3), v) for t, v, _ in r["trace"] if v is not None]
            d = [(max(t, 1e-3), b) for t, _, b in r["trace"] if b is not None]
            if p:
                handles[lab], = ax.step(*zip(*p, strict=True), where="post", lw=1.8, **st)
                finals.append(p[-1][1])
            if d:
                ax.step(*zip(*d, strict=True), where="post", lw=0.9, alpha=0.6,
                        color=st["color"], linestyle=st["linestyle"])
                finals.append(d[-1][1])
        if finals:  # the end game, not the first LP bound or the empty route
            lo, hi = min(finals), max(finals)
            pad = max(1.0, 0.15 * hi)
            ax.set_ylim(max(0.0, lo - pad), hi + pad)
        ax.set_xscale("log")
        ax.set_title(f"{inst} {prob.upper()} {budget}" + ("" if seed is None else f" s{seed}"),
                     fontsize=8)
        ax.set_xlabel("time (s, log scale)")
        ax.set_ylabel("packets")
    for ax in list(axes.flat)[len(picked):]:
        ax.set_visible(False)
    fig.suptitle("best route (thick) and bound (thin) over time", fontsize=9)
    labels = sorted(handles)
    fig.legend([handles[k] for k in labels], labels, loc="lower center", fontsize=7,
               ncol=min(6, len(labels)), frameon=False)
    fig.tight_layout(rect=(0, 0.9 / (3.2 * nrow + 0.9) + 0.02, 1, 1))
    fig.savefig(out / "bounds_over_time.png", dpi=110)
    plt.close(fig)
    return {"bounds over time": out / "bounds_over_time.png"}


def profile_plot(rows: list[dict[str, Any]], out: Path) -> dict[str, Path]:
    """Dolan-More performance profile of the time to proof, on a log2 tau axis."""
    times: dict[str, dict[str, float | None]] = defaultdict(dict)
    for r in rows:
        if r.get("trace") is not None and r.get("solver"):
            case = f"{r['instance']}|{r['problem']}|{r['budget']}|{r.get('seed')}"
            times[method_label(r)][case] = (r["runtime_s"] if r.get("status") == "optimal"
                                            else None)
    if not times:
        return {}
    taus = [2 ** (k / 8) for k in range(0, 8 * 12 + 1)]  # 1 .. 4096
    prof = performance_profile(times, taus)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for lab, ys in sorted(prof.items()):
        st = style(lab)
        st.pop("markevery")
        ax.step(taus, ys, where="post", label=lab, markevery=12, **st)
    ax.set_xscale("log", base=2)
    ax.set_xlabel("tau: time to proof / fastest time to proof (log2 scale)")
    ax.set_ylabel("share of cases proved within tau")
    ax.set_ylim(0, 1.02)
    _legend(ax, len(prof))
    return {"performance profile": save(fig, out / "performance_profile.png")}


def strength_plot(rows: list[dict[str, Any]], out: Path) -> dict[str, Path]:
    """Root gap against the number of sensors, one line per formulation (mean over runs)."""
    from .strength import exact_methods

    exact = exact_methods()
    gaps: dict[str, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r.get("solver") and r["method"] in exact and r.get("root_gap") is not None:
            gaps[r["method"]][int(r["n"])].append(float(r["root_gap"]))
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


def route_plots(rows: list[dict[str, Any]], out: Path) -> dict[str, Path]:
    """The best route of each case, naming every method that reached its value."""
    from ..sources import load_instance

    figs = {}
    best: dict[tuple, dict] = {}
    reached: dict[tuple, set[str]] = defaultdict(set)
    for r in rows:
        c = (r["instance"], r["problem"], r["budget"])
        if r.get("route") and (c not in best or r["objective"] > best[c]["objective"]):
            best[c] = r
    for r in rows:
        c = (r["instance"], r["problem"], r["budget"])
        if c in best and r.get("objective") == best[c]["objective"]:
            reached[c].add(method_label(r))
    for c, r in sorted(best.items())[:MAX_ROUTE_FIGURES]:
        if r.get("source"):
            figs[f"route {c[0]} {c[1]} {c[2]}"] = _route_figure(
                load_instance(r["source"], None, r.get("tr")), r, sorted(reached[c]), out)
    return figs


def _route_figure(inst: Any, r: dict[str, Any], labels: list[str], out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(5.2, 5.6))
    xy = inst.xy
    ax.scatter(xy[inst.sensors, 0], xy[inst.sensors, 1], s=12, c="0.5", zorder=2,
               label="sensor")
    idx = inst.to_indices(r["route"])
    if r["problem"] == "csp":
        for i in idx:
            ax.add_patch(plt.Circle(xy[i], inst.transmission_range, alpha=0.12,
                                    color="tab:orange", zorder=1))
    ax.plot(xy[idx, 0], xy[idx, 1], "-o", ms=4, color="tab:blue", zorder=3, label="route")
    ax.plot(*xy[0], "ks", ms=8, zorder=4, label="depot")
    ax.set_aspect("equal")
    unit = f" ({inst.unit})" if getattr(inst, "unit", None) else ""
    ax.set_xlabel(f"x{unit}")
    ax.set_ylabel(f"y{unit}")
    reached = textwrap.fill("reached by " + ", ".join(labels), 72)
    ax.set_title(f"{r['instance']} {r['problem'].upper()} {r['budget']}: {r['objective']} "
                 f"packets\n{reached}", fontsize=8)
    ax.legend(fontsize=7, loc="best", frameon=False)
    return save(fig, out / f"route_{safe(r['instance'])}_{r['problem']}_"
                          f"{safe(str(r['budget']))}.png")


def safe(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in text)
