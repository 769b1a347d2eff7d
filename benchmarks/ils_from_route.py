"""``ils`` from its own start (Greedy 2) and from a given route, at one iteration count:
is a gap to a better route in the search's moves or in the basin it settles in?

Usage::

    python benchmarks/ils_from_route.py --iterations 8000 [--seed 1] [--out DIR]
        INSTANCE=ROUTE.sol ...

For each pair the route (an OPLib solution file, ours or published) is read and
re-validated, then ``ils_route`` runs ``--iterations`` iterations with ``--seed`` from
Greedy 2's route and from that route. The rows give both results, the given route's value,
and how many of its stops the first result does not visit. Rows go to
``ils_from_route.csv``; the iteration count, not the machine, decides each route.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from _results import write_rows  # noqa: I001  (benchmarks/ is the script's folder)

ROOT = Path(__file__).resolve().parents[1]


def from_route(instance_path: str, route_path: str, iterations: int, seed: int) -> dict:
    from dcr_opt import evaluate
    from dcr_opt.formats import read_instance
    from dcr_opt.formats.oplib import parse_solution
    from dcr_opt.heuristics.ils import ils_route, warm_up
    from dcr_opt.solution import Problem, route_length, route_value

    warm_up()
    inst = read_instance(instance_path)
    budget = float(inst.budget)
    sol = parse_solution(Path(route_path).read_text(encoding="utf-8"))
    given = evaluate(inst, "tsp", budget, sol.route)  # raises if invalid
    given_idx = list(inst.to_indices(sol.route))
    own = ils_route(inst, Problem.TSP, budget, seed=seed, iterations=iterations)
    started = ils_route(inst, Problem.TSP, budget, seed=seed, iterations=iterations,
                        start=given_idx)
    stops = set(given_idx[1:-1])
    return {"instance": inst.name, "route": Path(route_path).name, "seed": seed,
            "iterations": iterations, "route_packets": given.objective,
            "route_stops": len(stops),
            "route_stops_not_in_own": len(stops - set(own[1:-1])),
            "own_packets": route_value(inst, Problem.TSP, own),
            "own_length": round(route_length(inst, own), 1),
            "from_route_packets": route_value(inst, Problem.TSP, started),
            "from_route_length": round(route_length(inst, started), 1)}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pairs", nargs="+", metavar="INSTANCE=ROUTE.sol")
    ap.add_argument("--iterations", type=int, required=True)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "ils_from_route")
    args = ap.parse_args(argv)
    rows = []
    for pair in args.pairs:
        instance_path, _, route_path = pair.partition("=")
        rows.append(from_route(instance_path, route_path, args.iterations, args.seed))
        print(rows[-1], flush=True)
    write_rows(rows, args.out / "ils_from_route.csv")


if __name__ == "__main__":
    main()
