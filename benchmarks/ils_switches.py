"""``ils`` with one of its switches on and off, on the same files and seeds (run on demand;
results go to ``benchmarks/results/ils_switches/SWITCH_N.csv``, ``N`` the iterations as
``8000it`` or the time limit as ``60s``).

Usage::

    python benchmarks/ils_switches.py
        --switch recombine|adaptive|kick|region|mature|swap|anneal|NAME=VALUE
        (--iterations N | --time-limit S) [--with region,...] [--seeds 1,2,3] [--jobs 1]
        [--out DIR] [FILE ...]

Each run is ``ils_route(..., seed=s, SWITCH=on/off)`` from Greedy 2's route, in a worker
process (``--jobs`` of them; numba compiled or loaded before any clock starts). A numeric
parameter of the search is compared the same way: ``NAME=VALUE`` (one of
:data:`PARAMETERS`: ``accept_stops``, ``threshold``, ``tabu``, ``stale_per_node``, the
iterations without a new best before a restart per node, ``runs``, independent searches
one after another sharing the limit or the iterations, ``ruin_max``, the most stops a
ruin removes or adds, or ``neighbours``, the nearest nodes a move or a spatial ruin
considers per node) runs it at ``VALUE`` ("on") and
at its default ("off"); its CSV is ``NAMEVALUE_N.csv``. With
``--iterations`` the seed alone decides the route, so the comparison does not depend on
the machine's load. With ``--time-limit`` it does: run it with ``--jobs 2`` on an
otherwise idle machine, and the on and off runs of a file and seed go side by side. The
default files are the 400-1002-node OPLib files of the best-known table (rd400, pcb442,
att532, u724, pr1002, Gen1-3, their own budgets). Resumable: a rerun skips the (file,
seed, value) rows already in its CSV. ``--with`` turns further switches on in both
runs (``--switch stale_per_node=2 --with region``: restarts twice as often, both with
region restarts); the CSV's name then ends ``_with_region``.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from _results import FILES_400_1002, add_data_option, data_dir, read_rows, write_rows  # noqa: I001  (benchmarks/ is the script's folder)

ROOT = Path(__file__).resolve().parents[1]
SWITCHES = ("recombine", "adaptive", "kick", "region", "mature", "swap", "anneal")
#: The numeric parameters ``--switch NAME=VALUE`` sets.
PARAMETERS = ("accept_stops", "threshold", "tabu", "stale_per_node", "runs", "ruin_max",
              "neighbours")


def defaults() -> dict[str, float]:
    """The values ``ils`` runs the :data:`PARAMETERS` at (read from the code)."""
    from dcr_opt.heuristics import ils_search as s
    from dcr_opt.heuristics.kernel_data import NEIGHBOURS
    from dcr_opt.heuristics.kernels.layout import RUIN_MAX

    return {"accept_stops": s.ACCEPT_STOPS, "threshold": s.THRESHOLD, "tabu": s.TABU,
            "stale_per_node": float(s.STALE_PER_NODE), "runs": 1.0,
            "ruin_max": float(RUIN_MAX), "neighbours": float(NEIGHBOURS)}


def switch_defaults() -> dict[str, bool]:
    """What ``ils_route`` sets each of the :data:`SWITCHES` to (read from its signature)."""
    import inspect

    from dcr_opt.heuristics.ils import ils_route

    params = inspect.signature(ils_route).parameters
    return {s: params[s].default for s in SWITCHES}


def parse_switch(text: str) -> tuple[str, float | None]:
    """``recombine`` -> ``("recombine", None)``; ``tabu=0.2`` -> ``("tabu", 0.2)``."""
    name, eq, value = text.partition("=")
    if not eq and name in SWITCHES:
        return name, None
    if eq and name in PARAMETERS:
        try:
            return name, float(value)
        except ValueError:
            pass
    raise SystemExit(f"--switch: {text!r} is not one of {', '.join(SWITCHES)} or "
                     f"NAME=VALUE with NAME one of {', '.join(PARAMETERS)}")


def _warm() -> None:
    from dcr_opt.heuristics.ils import warm_up

    warm_up()


def run_one(path: str, switch: str, on: bool, seed: int, iterations: int | None,
            time_limit: float | None, value: float | None = None,
            with_: tuple[str, ...] = ()) -> dict:
    """One seeded run of ``ils_route`` with ``switch`` set to ``on`` (a parameter: to
    ``value`` when on, its default when off) and the switches ``with_`` on: its row."""
    from dcr_opt import read_instance
    from dcr_opt.heuristics.ils_search import search_runs
    from dcr_opt.solution import Problem, route_length, route_value

    inst = read_instance(path)
    base = defaults()
    flags: dict[str, float | bool] = {**switch_defaults(), **base}
    flags.update(dict.fromkeys(with_, True))
    flags[switch] = on if value is None else (value if on else base[switch])
    max_stale = max(1, round(flags["stale_per_node"] * inst.size))
    t = time.perf_counter()
    route, done, _ = search_runs(
        inst, Problem.TSP, float(inst.budget), seed, iterations, time_limit, None,
        round(flags["runs"]), max_stale=max_stale, ruin_max=round(flags["ruin_max"]),
        neighbours=round(flags["neighbours"]),
        **{p: flags[p] for p in ("threshold", "accept_stops", "tabu")},
        **{s: flags[s] for s in SWITCHES})
    seconds = time.perf_counter() - t
    name = switch if value is None else f"{switch}={value:g}"
    return {"instance": Path(path).stem, "seed": seed, "switch": name, "on": on,
            "iterations": done, "time_limit": time_limit or "",
            "objective": route_value(inst, Problem.TSP, route),
            "length": round(route_length(inst, route), 3), "seconds": round(seconds, 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_data_option(ap)
    ap.add_argument("files", nargs="*")
    ap.add_argument("--switch", required=True,
                    help=f"{' | '.join(SWITCHES)} | NAME=VALUE, NAME one of "
                         f"{', '.join(PARAMETERS)}")
    how = ap.add_mutually_exclusive_group(required=True)
    how.add_argument("--iterations", type=int)
    how.add_argument("--time-limit", type=float)
    ap.add_argument("--with", dest="with_", default="",
                    help=f"comma-separated switches on in both runs, from {', '.join(SWITCHES)}")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "ils_switches")
    args = ap.parse_args()
    switch, value = parse_switch(args.switch)
    with_ = tuple(filter(None, args.with_.split(",")))
    for w in with_:
        if w not in SWITCHES or w == switch:
            ap.error(f"--with: {w!r} is not one of {', '.join(SWITCHES)} other than --switch")
    inst_dir = data_dir() / "oplib" / "instances"
    files = [Path(f) for f in args.files] or [inst_dir / f"{f}.oplib" for f in FILES_400_1002]
    tag = f"{args.iterations}it" if args.iterations is not None else f"{args.time_limit:g}s"
    suffix = "".join(f"_with_{w}" for w in with_)
    out = args.out / f"{switch}{'' if value is None else f'{value:g}'}_{tag}{suffix}.csv"
    rows = read_rows(out)
    done = {(r["instance"], str(r["seed"]), str(r["on"])) for r in rows}
    todo = [(str(p), on, int(s)) for p in files for s in args.seeds.split(",")
            for on in (True, False) if (p.stem, s, str(on)) not in done]
    print(f"{len(todo)} runs to do, {len(rows)} in {out} already", flush=True)
    with ProcessPoolExecutor(args.jobs, initializer=_warm) as pool:
        futures = [pool.submit(run_one, p, switch, on, s, args.iterations, args.time_limit,
                               value, with_) for p, on, s in todo]
        for fut in futures:
            rows.append(fut.result())
            print(rows[-1], flush=True)
            write_rows(rows, out, quiet=True)
    write_rows(rows, out)


if __name__ == "__main__":
    main()
