"""Whole-process timings of CLI calls: what a user waits for, start-up included.

Usage::

    python benchmarks/startup.py [--repeat 5] [--out DIR]

Each command runs ``--repeat`` times in a new process (after one untimed run that fills the
numba cache and Python's bytecode caches: "warm cache"); min and median wall-clock seconds go to
``benchmarks/results/startup/startup.csv``. The ``first call`` rows run once each on an empty numba
cache (a new ``$DCR_OPT_CACHE_DIR``): what the first use of a compiled heuristic costs
after installing, compilation included (``--no-cold`` skips them). The MARL row also gives
the ratio to the thesis's Java simulator on Network1 at 1 kWh (123 s, quoted in issue 14),
for the whole process.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from _results import write_rows  # noqa: I001  (benchmarks/ is the script's folder)

ROOT = Path(__file__).resolve().parents[1]
JAVA_MARL_1KWH_S = 123.0

COMMANDS = {
    "--help": ["--help"],
    "methods": ["methods"],
    "solve greedy2 @example": ["solve", "@example", "--budget", "40Wh", "--method", "greedy2"],
    "solve ils 1 s, 100 sensors": ["solve", "@thesis-large:1", "--budget", "40km", "--method",
                                   "ils", "--time-limit", "1"],
    "solve lazy @example": ["solve", "@example", "--budget", "40Wh", "--method", "lazy"],
    "solve marl Network1 1 kWh": ["solve", "@Network1", "--budget", "1kWh", "--method",
                                  "marl", "--seed", "0"],
}
TARGETS = {"--help": 0.5, "methods": 0.5, "solve greedy2 @example": 0.8,
           "solve ils 1 s, 100 sensors": 2.5}
#: First calls on an empty numba cache (each compiles the kernels its method uses), and
#: the same commands again on the filled cache ("warm call"), side by side.
COLD = {f"first call, {m}": ["solve", "@example", "--budget", "30Wh", "--method", m]
        for m in ("ils", "yang", "marl", "lazy")}
COLD_TARGET_S = 60.0


def user_env(**extra: str) -> dict[str, str]:
    """This environment as a user's shell has it: Python writes and reads its bytecode
    caches (``PYTHONDONTWRITEBYTECODE``, set on some build machines, is dropped; with it
    every call compiled the package's sources again, 0.1 s more per call here)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    return {**env, **extra}


def timed(args: list[str], env: dict[str, str] | None = None) -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "dcr_opt.cli", *args], check=True,
                   env=env or user_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def cold_rows() -> list[dict]:
    """One run per command with a new, empty numba cache."""
    import tempfile

    rows = []
    for name, cmd in COLD.items():
        with tempfile.TemporaryDirectory() as cache:
            env = user_env(DCR_OPT_CACHE_DIR=cache)
            s = timed(cmd, env=env)
            warm = timed(cmd, env=env)
        rows.append({"command": "dcr-opt " + " ".join(cmd), "label": name, "min_s": round(s, 3),
                     "median_s": round(s, 3), "target_s": COLD_TARGET_S,
                     "meets_target": s <= COLD_TARGET_S, "warm_call_s": round(warm, 3),
                     "first_over_warm": round(s / warm, 1)})
        print(rows[-1], flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "startup")
    ap.add_argument("--no-cold", action="store_true", help="skip the empty-cache first calls")
    args = ap.parse_args()
    rows = []
    for name, cmd in COMMANDS.items():
        timed(cmd)  # fills the numba cache
        times = [timed(cmd) for _ in range(args.repeat)]
        row = {"command": "dcr-opt " + " ".join(cmd), "label": name,
               "min_s": round(min(times), 3), "median_s": round(statistics.median(times), 3),
               "target_s": TARGETS.get(name),
               "meets_target": None if name not in TARGETS else min(times) <= TARGETS[name]}
        if name.startswith("solve marl"):
            row["java_over_whole_process"] = round(JAVA_MARL_1KWH_S / row["median_s"], 1)
        rows.append(row)
        print(row, flush=True)
    if not args.no_cold:
        rows += cold_rows()
    args.out.mkdir(parents=True, exist_ok=True)
    write_rows(rows, args.out / "startup.csv")


if __name__ == "__main__":
    main()
