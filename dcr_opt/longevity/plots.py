"""The longevity simulation's PNG figures (imported only when a command writes plots)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from matplotlib.ticker import MaxNLocator

from ..figures import plt, save
from .simulation import StrategyHistory


def longevity_plots(histories: Sequence[StrategyHistory], out: Path) -> list[Path]:
    """``alive.png`` (living sensors per round) and ``delivered.png`` (cumulative packets)."""
    paths = []
    for fname, ylabel, series in (
        ("alive.png", "living sensors", lambda h: [r.alive for r in h.rounds]),
        ("delivered.png", "cumulative delivered packets",
         lambda h: list(_cumsum(r.delivered for r in h.rounds))),
    ):
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        for h in histories:
            ax.plot([r.round for r in h.rounds], series(h), label=h.strategy)
        ax.set_xlabel("collection round")
        ax.set_ylabel(ylabel)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # sensors, packets: counts
        ax.legend()
        ax.grid(alpha=0.3)
        paths.append(save(fig, out / fname))
    return paths


def lifetime_plot(rows: Sequence[dict], out: Path) -> Path:
    """``lifetime.png``: first-node-dies round against packets per round, per strategy."""
    ranges = list(dict.fromkeys(r["packets_per_round"] for r in rows))
    strategies = list(dict.fromkeys(r["strategy"] for r in rows))
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    width = 0.8 / max(1, len(strategies))
    for k, s in enumerate(strategies):
        vals = [next((r["fnd"] or r["rounds"]) for r in rows
                     if r["strategy"] == s and r["packets_per_round"] == p) for p in ranges]
        ax.bar([i + k * width for i in range(len(ranges))], vals, width, label=s)
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(ranges))], ranges)
    ax.set_xlabel("packets generated per sensor and round")
    ax.set_ylabel("rounds until the first sensor dies")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend()
    return save(fig, out / "lifetime.png")


def _cumsum(values):
    total = 0
    for v in values:
        total += v
        yield total
