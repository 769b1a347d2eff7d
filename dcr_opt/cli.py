"""The ``dcr-opt`` command line. Every user error exits with status 2 and one line."""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import sys
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import __version__
from .cli_gap_report import _cell, cmd_gap_report, experiment_from_args, terminal_table
from .cli_parser import (
    attach_negative_values,
    build_parser,
    parse_assignments,
)
from .energy import DEFAULT_ROBOT, FlatRate, RobotModel, RollingResistance
from .errors import DcrError
from .folders import out_dir
from .formats.json_format import dumps
from .generator import PRESETS, generate, generate_preset
from .registry import MethodKind, methods, solvers
from .solution import Status, evaluate
from .solve import resolve_budget, solve
from .sources import load_instance


def _robot(args: argparse.Namespace) -> RobotModel:
    if args.robot == "rolling":
        if args.mass is None or args.crr is None:
            raise DcrError("--robot rolling needs --mass KG and --crr COEFFICIENT")
        return RollingResistance(args.mass, args.crr)
    if args.joules_per_metre is not None:
        return FlatRate(args.joules_per_metre)
    return DEFAULT_ROBOT


def _method_options(args: argparse.Namespace) -> dict[str, Any]:
    names = ("solver", "time_limit", "seed", "mip_gap", "threads", "warm_start", "improve")
    opts = {k: getattr(args, k) for k in names if getattr(args, k, None) is not None}
    if getattr(args, "verbose", False):
        opts["verbose"] = True
    for name, value in parse_assignments(getattr(args, "option", None) or [], "--option"):
        if name in opts:
            raise DcrError(f"--option {name}: given twice (also as its own flag)")
        opts[name] = value
    return opts


def cmd_solve(args: argparse.Namespace) -> int:
    inst = load_instance(args.instance, args.format, args.tr)
    result = solve(inst, args.problem, args.budget, args.method, robot=_robot(args),
                   **_method_options(args))
    if result.status is Status.INFEASIBLE:  # the budget: a user error, as bad input is
        raise DcrError("; ".join(result.notes))
    if args.save_route:
        _save_route(inst, result, args)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2 if args.pretty else None))
    else:
        print(result.summary())
    return 1 if result.status is Status.ERROR else 0


def _save_route(inst: Any, result: Any, args: argparse.Namespace) -> None:
    """``--save-route``: the result's route as an OPLib solution file."""
    from .formats.oplib import format_solution

    if result.route is None:
        raise DcrError(f"--save-route {args.save_route}: the run found no route to save")
    target = Path(args.save_route)
    if target.is_dir() or not target.parent.is_dir():
        raise DcrError(f"--save-route {target}: give a file in an existing folder")
    opts = " ".join(f"--{k.replace('_', '-')} {v}" for k, v in sorted(
        _method_options(args).items()) if k not in ("verbose", "improve"))
    comment = (f"dcr-opt {__version__} solve {args.instance} --problem {args.problem} "
               f"--budget {args.budget or 'instance'} --method {result.method} {opts}; "
               f"status {result.status.value}")
    target.write_text(format_solution(inst, result.route, result.objective, result.length,
                                      result.budget, comment), encoding="utf-8")


def cmd_validate(args: argparse.Namespace) -> int:
    inst = load_instance(args.instance, args.format, args.tr)
    budget = resolve_budget(inst, args.budget, _robot(args))
    stated = None
    if args.route_file:
        if args.route:
            raise DcrError("give the route as node ids or as --route FILE.sol, not both")
        from .formats.oplib import parse_solution

        path = Path(args.route_file)
        try:
            sol = parse_solution(path.read_text(encoding="utf-8"))
        except DcrError as exc:
            raise DcrError(f"{path}: {exc}") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise DcrError(f"{path}: cannot read ({exc})") from None
        route, stated = list(sol.route), sol
    else:
        tokens = [t for chunk in args.route for t in re.split(r"[,\s]+", chunk) if t]
        if not tokens:
            raise DcrError("give the route as node ids (0 4 2 0) or as --route FILE.sol")
        try:
            route = [int(t) for t in tokens]
        except ValueError:
            raise DcrError(f"route must be node ids, got {' '.join(tokens)!r}") from None
    ev = evaluate(inst, args.problem, budget, route)
    out: dict[str, Any] = {"valid": True, "objective": ev.objective, "length": ev.length,
                           "budget": budget, "collected": list(ev.collected)}
    agrees = True
    if stated is not None:
        agrees = (stated.score == ev.objective
                  and abs(stated.cost - ev.length) <= 1e-6 * max(1.0, abs(ev.length)))
        out.update(file_score=stated.score, file_cost=stated.cost, agrees=agrees)
    if args.json:
        print(json.dumps(out))
    else:
        print(f"valid: {ev.objective} packets, length {ev.length:.6g} of budget {budget:.6g}")
        if stated is not None:
            print(f"  the file says ROUTE_SCORE {stated.score:g}, ROUTE_COST {stated.cost:g}: "
                  + ("agrees" if agrees else "DISAGREES with the recomputed route"))
    return 0 if agrees else 1


def cmd_generate(args: argparse.Namespace) -> int:
    lo, hi = _range(args.packets) if args.packets else (None, None)
    if args.preset:
        inst = generate_preset(args.preset, args.seed, transmission_range=args.tr, n=args.n,
                               budget=args.budget)
        if lo is not None:
            p = PRESETS[args.preset]
            inst = generate(inst.n_sensors, p.length, p.width, packets=(lo, hi), seed=args.seed,
                            transmission_range=inst.transmission_range, budget=args.budget,
                            name=inst.name)
    else:
        if args.n is None:
            raise DcrError("give --preset or --n (with --size LxW)")
        length, width = _size(args.size)
        inst = generate(args.n, length, width, packets=(lo, hi) if lo is not None else (0, 100),
                        seed=args.seed, transmission_range=args.tr if args.tr is not None
                        else 500.0, budget=args.budget, name=args.name)
    text = dumps(inst)
    if args.output:
        target = Path(args.output)
        if target.is_dir():
            raise DcrError(f"-o {target}: is a folder (give a file name)")
        if not target.parent.is_dir():
            raise DcrError(f"-o {target}: folder {target.parent} does not exist")
        target.write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


def _range(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[:-]\s*(\d+)\s*", text)
    if not m:
        raise DcrError(f"packet range must look like LO:HI, got {text!r}")
    return int(m.group(1)), int(m.group(2))


def _size(text: str) -> tuple[float, float]:
    m = re.fullmatch(r"\s*([\d.]+)\s*[xX]\s*([\d.]+)\s*", text)
    if not m:
        raise DcrError(f"field size must look like 1000x1000, got {text!r}")
    return float(m.group(1)), float(m.group(2))


def cmd_methods(args: argparse.Namespace) -> int:
    rows = []
    for m in methods().values():
        notes = ["options: " + (", ".join(sorted(m.options)) or "none")
                 + (" (set any with --option NAME=VALUE)" if m.options else "")]
        if m.until_limit:
            notes.append(f"--time-limit without {m.until_limit}: runs until the limit; "
                         f"neither: {m.default_count} {m.until_limit}")
        if "seed" not in m.options:
            notes.append("deterministic: --seed is accepted and ignored")
        if "time_limit" not in m.options and m.kind is MethodKind.HEURISTIC:
            notes.append("one constructive pass: --time-limit is accepted, nothing to cut")
        if "warm_start" in m.options:
            notes.append("warm start: ils with its defaults (seed 0, 2000 iterations, within "
                         "a tenth of the limit; from 200 sensors the whole tenth); "
                         "--warm-start none: unaided")
        rows.append((m.name, m.kind.value, m.summary, notes))
    w = max(len(r[0]) for r in rows)
    indent = " " * (w + 15)
    print("methods:")
    for name, kind, summary, notes in rows:
        print(textwrap.fill(summary, 100, initial_indent=f"  {name:<{w}}  {kind:<9}  ",
                            subsequent_indent=indent, break_on_hyphens=False))
        for note in notes:
            print(textwrap.fill(note, 100, initial_indent=indent,
                                subsequent_indent=indent + "  ", break_on_hyphens=False))
    print("solvers:")
    table = solvers()
    if not table:
        print("  (none registered)")
    for s in table.values():
        why = s.availability()
        state = "available" if why is None else f"unavailable: {why}"
        print(f"  {s.name:<{w}}  {state}  ({s.summary})")
        cuts = ("separated in its branch-and-cut tree" if s.separates_in_tree
                else "re-solve loop (the driver's)")
        print(f"  {'':<{w}}  lazy's subtour cuts: {cuts}")
    return 0


def cmd_longevity(args: argparse.Namespace) -> int:
    from . import longevity as lg

    inst = load_instance(args.instance, args.format, args.tr)
    base = lg.THESIS if args.preset == "thesis" else lg.LongevityConfig()
    changes: dict[str, Any] = {"rounds": args.rounds, "seed": args.seed, "until": args.until}
    if args.packets_per_round:
        changes["packets_per_round"] = _range(args.packets_per_round)
    if args.buffer is not None:
        changes["buffer"] = args.buffer
    if args.overwrite:
        changes["overwrite"] = True
    if args.recharge is not None:
        changes["recharge_j"] = args.recharge
    if args.charge_robot_rx:
        changes["charge_robot_rx"] = True
    cfg = dataclasses.replace(base, **changes)
    budget = args.budget or (lg.THESIS_BUDGET if args.preset == "thesis" else None)
    opts = {"time_limit": args.time_limit, "seed": args.method_seed}
    strategies = [lg.Strategy.parse(s, **opts) for s in (args.strategy or
                                                         ["tsp:greedy2", "csp:greedy2"])]
    robot = _robot(args)
    histories = lg.simulate(inst, strategies, budget, cfg, robot)
    out = out_dir(args.out)
    written = [lg.write_rounds_csv(histories, out / "rounds.csv"), out / "summary.json"]
    summary = {h.strategy: h.summary() for h in histories}
    sweep = None
    ranges = ([_range(x) for x in args.sweep.split(",")] if args.sweep else
              list(lg.THESIS_SWEEP) if args.preset == "thesis" else None)
    if ranges:
        sweep = lg.lifetime_sweep(inst, strategies, budget, cfg, ranges, robot)
    (out / "summary.json").write_text(json.dumps(
        {"instance": inst.name, "budget": str(budget), "strategies": summary,
         "lifetime_sweep": sweep}, indent=2) + "\n", encoding="utf-8")
    if not args.no_plots:
        from .longevity.plots import lifetime_plot, longevity_plots

        written += longevity_plots(histories, out)
        if sweep:
            written.append(lifetime_plot(sweep, out))
    cols = ("strategy", "rounds", "fnd", "hnd", "lnd", "delivered", "lost", "delivered_fraction")
    print(terminal_table(cols, [[_cell(row[c], "-", ".4f") for c in cols]
                                for row in summary.values()]))
    if sweep:
        print("first node dies, by packets per round:")
        for r in sweep:
            print(f"  {r['packets_per_round']:>9}  {r['strategy']:<14} "
                  f"{'-' if r['fnd'] is None else r['fnd']}")
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


#: The command of each subcommand (``cli_parser`` names them by these keys).
COMMANDS = {"cmd_solve": cmd_solve, "cmd_validate": cmd_validate, "cmd_generate": cmd_generate,
            "cmd_longevity": cmd_longevity, "cmd_gap_report": cmd_gap_report,
            "cmd_methods": cmd_methods}
__all__ = ["COMMANDS", "build_parser", "experiment_from_args", "main", "terminal_table"]


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; 0 on success, 1 when a run ended in error, 2 on a user error.

    Set ``DCR_OPT_DEBUG=1`` to see the traceback of an internal error.
    """
    parser = build_parser()
    args, extra = parser.parse_known_args(attach_negative_values(
        list(sys.argv[1:] if argv is None else argv)))
    if extra and args.command == "validate" and not any(t.startswith("-") for t in extra):
        # validate's route may follow its options (argparse gives an optional positional
        # list the tokens before the first option only)
        args.route = [*args.route, *extra]
    elif extra:
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return COMMANDS[args.command_func](args)
    except DcrError as exc:
        print(f"dcr-opt: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("dcr-opt: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        return 0
    except OSError as exc:  # a file or folder the user named
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"dcr-opt: error: {where}{_one_line(exc.strerror or exc)}", file=sys.stderr)
        return 2
    except Exception as exc:
        if os.environ.get("DCR_OPT_DEBUG"):
            raise
        print(f"dcr-opt: internal error: {exc.__class__.__name__}: {_one_line(exc)} "
              "(please report it; DCR_OPT_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
