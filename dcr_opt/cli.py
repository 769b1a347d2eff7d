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
from .solution import Problem, Status, evaluate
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
    if args.json:
        print(json.dumps(result.to_dict(), indent=2 if args.pretty else None))
    else:
        print(result.summary())
    return 1 if result.status is Status.ERROR else 0


def cmd_validate(args: argparse.Namespace) -> int:
    inst = load_instance(args.instance, args.format, args.tr)
    budget = resolve_budget(inst, args.budget, _robot(args))
    tokens = [t for chunk in args.route for t in re.split(r"[,\s]+", chunk) if t]
    try:
        route = [int(t) for t in tokens]
    except ValueError:
        raise DcrError(f"route must be node ids, got {' '.join(tokens)!r}") from None
    ev = evaluate(inst, args.problem, budget, route)
    out = {"valid": True, "objective": ev.objective, "length": ev.length, "budget": budget,
           "collected": list(ev.collected)}
    print(json.dumps(out) if args.json else
          f"valid: {ev.objective} packets, length {ev.length:.6g} of budget {budget:.6g}")
    return 0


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


def _csv(text: str | None, flag: str = "") -> list[str] | None:
    """A comma-separated flag's items; an empty one is an error, never "the default"."""
    if text is None:
        return None
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise DcrError(f"{flag} is empty: give at least one item, or leave the flag out "
                       "for its default")
    return items


def _experiment_options(items: Sequence[str] | None) -> dict[str, dict[str, Any]] | None:
    """``--option METHOD.NAME=VALUE`` items of gap-report, as an experiment's options."""
    if not items:
        return None
    out: dict[str, dict[str, Any]] = {}
    for (_key, value), item in zip(parse_assignments(items, "--option"), items, strict=True):
        method, dot, name = item.partition("=")[0].strip().rpartition(".")
        if not dot or not method or not name:
            raise DcrError(f"--option must look like METHOD.NAME=VALUE (e.g. "
                           f"ils.iterations=5000), got {item!r}")
        out.setdefault(method, {})[name.replace("-", "_")] = value
    return out


def experiment_from_args(args: argparse.Namespace):
    """The experiment of a gap-report command line: TOML first, flags on top."""
    from .gapreport.experiment import Experiment, builtin_experiment, parse_seeds

    if args.config:
        exp = Experiment.from_toml(args.config)
    elif not args.instances and not args.generate:
        exp = builtin_experiment()
    else:
        exp = Experiment()
    flags = {
        "instances": args.instances or None, "generate": args.generate,
        "seeds": parse_seeds(args.seeds) if args.seeds is not None else None,
        "budgets": _csv(args.budgets, "--budgets"), "problems": _csv(args.problems, "--problems"),
        "methods": _csv(args.methods, "--methods"), "solvers": _csv(args.solvers, "--solvers"),
        "warm_starts": _csv(args.warm_starts, "--warm-starts"),
        "method_seeds": (parse_seeds(args.method_seeds) if args.method_seeds is not None
                         else None),
        "time_limit": args.time_limit, "tr": args.tr,
    }
    for k, v in flags.items():
        if v is not None:
            setattr(exp, k, v)
    for method, opts in (_experiment_options(args.option) or {}).items():
        exp.options = {**exp.options, method: {**exp.options.get(method, {}), **opts}}
    for p in exp.problems:
        Problem.parse(p)
    return exp


def cmd_gap_report(args: argparse.Namespace) -> int:
    from . import gapreport

    rounds = args.longevity_rounds if args.longevity else None
    if args.longevity_rounds < 1:  # checked before the sweep, not after it
        raise DcrError(f"--longevity-rounds must be >= 1, got {args.longevity_rounds}")
    if args.from_dir:
        return _print_report(gapreport.rebuild(args.from_dir, plots=not args.no_plots,
                                               longevity_rounds=rounds))
    if args.jobs is not None and args.jobs < 1:
        raise DcrError(f"--jobs must be >= 1, got {args.jobs}")
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
    if args.preset == "thesis":
        from .gapreport.thesis import thesis_runs

        experiment: Any = thesis_runs()
    else:
        experiment = experiment_from_args(args)
    from .gapreport.runner import progress_bar

    def started(total: int, already: int, store: Path) -> None:
        print(f"{total} runs, {already} already in {store}", file=sys.stderr)

    return _print_report(gapreport.run(
        experiment, args.out, jobs=args.jobs, scheduler=args.scheduler, fresh=args.fresh,
        plots=not args.no_plots, longevity_rounds=rounds,
        progress=None if args.quiet else progress_bar, on_start=started))


def check_scheduler_address(address: str) -> None:
    """A Dask scheduler address: ``tcp://HOST:PORT`` (or another Dask protocol), or
    ``HOST:PORT``; anything else is refused before the sweep starts."""
    m = re.fullmatch(r"(?:(tcp|tls|inproc|ucx|ws|wss)://)?([^\s:/]+|\[[0-9a-fA-F:]+\]):"
                     r"(\d{1,5})", address.strip())
    if not m or not 0 < int(m.group(3)) < 65536:
        raise DcrError(f"--scheduler must look like tcp://HOST:PORT, got {address!r}")


def _print_report(report: Any) -> int:
    """The terminal table of a written report; 1 when a run ended in error or was lost."""
    cols = ("method", "runs", "optimal", "errors", "sgm_runtime_s", "mean_gap",
            "mean_gap_to_best")
    print(terminal_table(cols, [[_cell(s[c]) for c in cols] for s in report.summary]))
    files = report.files
    print(f"wrote {files['md']}, {files['csv']}, {files['jsonl']}")
    if report.errors:
        print(f"dcr-opt: {report.errors} of {report.runs} runs ended in error (column 'error' "
              f"of {files['csv']}); a resume runs them again", file=sys.stderr)
    if report.lost:
        print(f"dcr-opt: {report.lost} runs were lost with a failed worker; run the same "
              "command again to run them", file=sys.stderr)
    return 0 if report.ok else 1


def terminal_table(cols: Sequence[str], rows: Sequence[Sequence[str]], width: int = 100) -> str:
    """Columns as wide as their widest cell; a first column that would push the table past
    ``width`` characters is cut with an ellipsis (the files keep the full labels)."""
    widths = [max([len(c), *(len(r[k]) for r in rows)]) for k, c in enumerate(cols)]
    rest = sum(widths[1:]) + 2 * (len(cols) - 1)
    first = max(len(cols[0]), min(widths[0], width - rest))

    def line(cells: Sequence[str]) -> str:
        head = cells[0] if len(cells[0]) <= first else cells[0][:first - 1] + "\u2026"
        return "  ".join([f"{head:<{first}}", *(f"{c:>{w}}" for c, w in
                                                  zip(cells[1:], widths[1:], strict=True))])

    return "\n".join([line(list(cols)), *(line(list(r)) for r in rows)])


def _cell(v: Any, none: str = "", digits: str = ".4g") -> str:
    """A terminal-table cell."""
    return none if v is None else f"{v:{digits}}" if isinstance(v, float) else str(v)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; 0 on success, 1 when a run ended in error, 2 on a user error.

    Set ``DCR_OPT_DEBUG=1`` to see the traceback of an internal error.
    """
    parser = build_parser()
    args = parser.parse_args(attach_negative_values(list(sys.argv[1:] if argv is None
                                                          else argv)))
    try:
        return globals()[args.command_func](args)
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
