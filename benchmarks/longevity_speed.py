"""Benchmark: 1000 rounds of tsp:greedy2 (and csp:greedy2) on a 100-sensor network.

Usage::

    python benchmarks/longevity_speed.py [--out DIR]

Target (issue 6): under 10 s for tsp:greedy2. Also records the thesis preset's
first-node-dies rounds on T1 (Tr 200 m) for each packets-per-round range.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from _results import write_rows  # noqa: I001  (benchmarks/ is the script's folder)

import dcr_opt.longevity as lg
from dcr_opt import read_instance
from dcr_opt.data import network_path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "longevity_speed")
    args = ap.parse_args()
    rows = []
    inst = read_instance(network_path("T1"), transmission_range=200)
    cfg = dataclasses.replace(lg.LongevityConfig(), rounds=1000, battery_j=1e9)
    for strat in ("tsp:greedy2", "csp:greedy2"):
        t = time.perf_counter()
        (h,) = lg.simulate(inst, [lg.Strategy.parse(strat)], "800Wh", cfg)
        rows.append({"part": "speed", "strategy": strat, "rounds": len(h.rounds),
                     "runtime_s": round(time.perf_counter() - t, 2)})
        print(rows[-1], flush=True)
    strategies = [lg.Strategy.parse("tsp:greedy2"), lg.Strategy.parse("csp:greedy2")]
    for row in lg.lifetime_sweep(inst, strategies, lg.THESIS_BUDGET,
                                 dataclasses.replace(lg.THESIS, rounds=2000), lg.THESIS_SWEEP):
        rows.append({"part": "thesis-fnd", **row})
        print(rows[-1], flush=True)
    write_rows(rows, args.out / "longevity_speed.csv")


if __name__ == "__main__":
    main()
