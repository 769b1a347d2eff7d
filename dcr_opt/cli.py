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
from .energy import DEFAULT_ROBOT, FlatRate, RobotModel, RollingResistance
from .errors import DcrError
from .formats import FORMATS
from .formats.json_format import dumps
from .generator import PRESETS, generate, generate_preset
from .registry import MethodKind, methods, solvers
from .solution import Problem, Status, evaluate
from .solve import resolve_budget, solve
from .sources import INSTANCE_HELP, load_instance


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse's own convention)
        self.exit(2, f"{self.prog}: error: {message}\n")


def _robot(args: argparse.Namespace) -> RobotModel:
    if args.robot == "rolling":
        if args.mass is None or args.crr is None:
            raise DcrError("--robot rolling needs --mass KG and --crr COEFFICIENT")
        return RollingResistance(args.mass, args.crr)
    if args.joules_per_metre is not None:
        return FlatRate(args.joules_per_metre)
    return DEFAULT_ROBOT


def _instance_parent() -> argparse.ArgumentParser:
    """The instance argument, its format and Tr override: shared by solve, validate and
    longevity."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("instance", help=INSTANCE_HELP)
    p.add_argument("--format", choices=sorted(FORMATS), help="file format (default: detected)")
    p.add_argument("--tr", type=float, metavar="METRES",
                   help="override the transmission range Tr (BC-CSP)")
    return p


def _robot_parent() -> argparse.ArgumentParser:
    """The energy-to-distance model's options: shared by solve, validate and longevity."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--robot", choices=["flat", "rolling"], default="flat",
                   help="energy-to-distance model: flat J/m (default 100 J/m, the thesis "
                        "simulator) or rolling resistance d = E/(m g C_rr)")
    p.add_argument("--joules-per-metre", type=float, metavar="J", help="flat model's J/m")
    p.add_argument("--mass", type=float, metavar="KG", help="robot mass (rolling model)")
    p.add_argument("--crr", type=float, metavar="C", help="rolling coefficient (rolling model)")
    return p


def _case_parent() -> argparse.ArgumentParser:
    """Problem and budget of one case: shared by solve and validate."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--problem", choices=["tsp", "csp"], default="tsp",
                   help="BC-TSP (collect at visited nodes) or BC-CSP (within Tr); default tsp")
    p.add_argument("--budget", metavar="Q",
                   help="budget: 80Wh, 1.5kWh, 36000J, 12km, 5000m or a bare number in "
                        "instance units (default: the instance's own budget)")
    return p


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


def parse_value(text: str) -> Any:
    """A method option's value from the command line: an integer, a number, true/false,
    none, or else the text itself (the method's own rules then check it)."""
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    if low == "none":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def parse_assignments(items: Sequence[str], flag: str) -> list[tuple[str, Any]]:
    """``NAME=VALUE`` items (``--option``), names with ``-`` or ``_`` alike."""
    out = []
    for item in items:
        name, eq, value = item.partition("=")
        name = name.strip().replace("-", "_")
        if not eq or not name:
            raise DcrError(f"{flag} must look like NAME=VALUE, got {item!r}")
        out.append((name, parse_value(value)))
    return out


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


def out_dir(path: str | Path) -> Path:
    """An output folder, made if missing; a one-line error when a file is in the way."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise DcrError(f"--out {p}: a file is in the way (give a folder)")
    p.mkdir(parents=True, exist_ok=True)
    return p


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
    from .gapreport.store import RunStore

    if args.from_dir:
        with RunStore(args.from_dir, writer=False) as store:
            rows = store.rows()
        return _write_gap_report(args, Path(args.from_dir), rows, errors=0, lost=0)
    if args.jobs is not None and args.jobs < 1:
        raise DcrError(f"--jobs must be >= 1, got {args.jobs}")
    if args.longevity_rounds < 1:  # checked before the sweep, not after it
        raise DcrError(f"--longevity-rounds must be >= 1, got {args.longevity_rounds}")
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
    if args.preset == "thesis":
        from .gapreport.thesis import thesis_runs

        runs = thesis_runs()
    else:
        from .gapreport.experiment import expand

        runs = expand(experiment_from_args(args))  # every name and number checked first
    out = out_dir(args.out)
    from .gapreport.runner import progress_bar, run_all

    with RunStore(out, fresh=args.fresh) as store:
        done = len({r.key for r in runs} & store.done_keys())
        print(f"{len(runs)} runs, {done} already in {store.path}", file=sys.stderr)
        outcome = run_all(runs, store, jobs=args.jobs or (os.cpu_count() or 1),
                          progress=None if args.quiet else progress_bar,
                          scheduler=args.scheduler)
        keys = {r.key for r in runs}
        rows = [r for r in store.rows() if r.get("key") in keys]
    errors = sum(r.get("status") == "error" for r in rows)
    return _write_gap_report(args, out, rows, errors=errors, lost=outcome.lost)


def check_scheduler_address(address: str) -> None:
    """A Dask scheduler address: ``tcp://HOST:PORT`` (or another Dask protocol), or
    ``HOST:PORT``; anything else is refused before the sweep starts."""
    m = re.fullmatch(r"(?:(tcp|tls|inproc|ucx|ws|wss)://)?([^\s:/]+|\[[0-9a-fA-F:]+\]):"
                     r"(\d{1,5})", address.strip())
    if not m or not 0 < int(m.group(3)) < 65536:
        raise DcrError(f"--scheduler must look like tcp://HOST:PORT, got {address!r}")


def _write_gap_report(args: argparse.Namespace, out: Path, rows: list[dict[str, Any]], *,
                      errors: int, lost: int) -> int:
    """Report files and the terminal table; 1 when a run of the sweep ended in error."""
    from .gapreport.report import extra_sections, write

    sections = extra_sections(rows, longevity_rounds=args.longevity_rounds
                              if args.longevity else None)
    files, summary = write(rows, out, plots=not args.no_plots, sections=sections)
    cols = ("method", "runs", "optimal", "errors", "sgm_runtime_s", "mean_gap",
            "mean_gap_to_best")
    print(terminal_table(cols, [[_cell(s[c]) for c in cols] for s in summary]))
    print(f"wrote {files['md']}, {files['csv']}, {files['jsonl']}")
    if errors:
        print(f"dcr-opt: {errors} of {len(rows)} runs ended in error (column 'error' of "
              f"{files['csv']}); a resume runs them again", file=sys.stderr)
    if lost:
        print(f"dcr-opt: {lost} runs were lost with a failed worker; run the same command "
              "again to run them", file=sys.stderr)
    return 1 if errors or lost else 0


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


def _add_solve(sub: Any) -> None:
    """The ``solve`` subcommand."""
    case = [_instance_parent(), _case_parent(), _robot_parent()]
    p = sub.add_parser("solve", help="solve one instance with one method", parents=case)
    p.add_argument("--method", default="greedy2", help="registered method (see `dcr-opt "
                   "methods`); default greedy2")
    p.add_argument("--solver", help="MIP solver of exact methods (default highs; `dcr-opt "
                   "methods` lists the solvers)")
    p.add_argument("--time-limit", type=float, metavar="S",
                   help="wall-clock limit in seconds from the solve's start, distance matrix "
                   "included (methods that take one; default: none); ils and marl without "
                   "an iteration / episode count run until it")
    p.add_argument("--mip-gap", type=float, metavar="G",
                   help="relative MIP gap to stop at (default 0: prove optimality)")
    p.add_argument("--threads", type=int, metavar="N", help="solver threads (default 1)")
    p.add_argument("--seed", type=int, metavar="N", help="random seed (default 0; "
                   "deterministic methods accept and ignore it)")
    p.add_argument("--warm-start", metavar="METHOD", help="exact methods: MIP start from this "
                   "heuristic's route, or none (default: ils with its defaults, 2000 iterations "
                   "within a tenth of the time limit; from 200 sensors the whole tenth)")
    p.add_argument("--improve", action="store_const", const=True,
                   help="improve the method's route with local search")
    p.add_argument("--option", action="append", metavar="NAME=VALUE",
                   help="any option the method takes (`dcr-opt methods` lists them), e.g. "
                   "--option iterations=5000 --option agents=5 (repeatable). ils and marl "
                   "given --time-limit and no iterations / episodes run until the limit")
    p.add_argument("--verbose", action="store_true", help="solver log to stderr")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument("--pretty", action="store_true", help="with --json: indented")
    p.set_defaults(func=cmd_solve)


def _add_validate(sub: Any) -> None:
    """The ``validate`` subcommand."""
    case = [_instance_parent(), _case_parent(), _robot_parent()]
    p = sub.add_parser("validate", help="check a route and recompute its packets and length",
                       parents=case)
    p.add_argument("route", nargs="+", help="node ids from start to end, e.g. 0 4 2 0")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_validate)


def _add_generate(sub: Any) -> None:
    """The ``generate`` subcommand."""
    p = sub.add_parser("generate", help="write a seeded random instance as JSON")
    p.add_argument("--preset", choices=sorted(PRESETS),
                   help="; ".join(f"{k}: {v.summary}" for k, v in PRESETS.items()))
    p.add_argument("--nodes", "--n", dest="n", type=int, metavar="N",
                   help="number of sensors (default: the preset's)")
    p.add_argument("--size", default="1000x1000", help="field LxW in metres (default 1000x1000)")
    p.add_argument("--packets", metavar="LO:HI", help="packets range, inclusive (default 0:100)")
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument("--tr", type=float, metavar="METRES", help="transmission range (default 500)")
    p.add_argument("--budget", metavar="Q", help="default budget stored in the file")
    p.add_argument("--name", help="instance name")
    p.add_argument("-o", "--output", metavar="FILE", help="output file (default: stdout)")
    p.set_defaults(func=cmd_generate)


def _add_longevity(sub: Any) -> None:
    """The ``longevity`` subcommand."""
    p = sub.add_parser("longevity", help="simulate network lifetime over collection rounds",
                       parents=[_instance_parent(), _robot_parent()])
    p.add_argument("--budget", metavar="Q", help="robot budget per round (thesis preset: 800Wh)")
    p.add_argument("--rounds", type=int, default=1000, help="rounds at most (default 1000)")
    p.add_argument("--strategy", action="append", metavar="PROBLEM:METHOD",
                   help="e.g. tsp:greedy2, csp:marl, tsp:lazy (repeatable; default "
                        "tsp:greedy2 and csp:greedy2)")
    p.add_argument("--packets-per-round", metavar="A:B",
                   help="packets sensed per sensor and round, uniform in A..B (default 0:200)")
    p.add_argument("--buffer", type=int, metavar="K", help="buffer capacity in packets")
    p.add_argument("--overwrite", action="store_true",
                   help="new packets replace the buffered ones (the thesis simulator)")
    p.add_argument("--recharge", type=float, metavar="J", help="sensor recharge per round (J)")
    p.add_argument("--charge-robot-rx", action="store_true",
                   help="charge the robot's receive energy to its budget")
    p.add_argument("--seed", type=int, default=0, help="seed of the sensing draws (default 0)")
    p.add_argument("--method-seed", type=int, help="seed passed to randomised methods")
    p.add_argument("--time-limit", type=float, metavar="S", help="time limit per tour (exact "
                   "methods, ils)")
    p.add_argument("--until", choices=["fnd", "hnd", "lnd"],
                   help="stop once the first / half / last sensor died")
    p.add_argument("--preset", choices=["thesis"], help="thesis simulator values: battery "
                   "6480 J, k 3200 bits, 0.108 J per stored packet, 0:200 packets, overwrite, "
                   "800 Wh, lifetime sweep 0-200 ... 800-1000")
    p.add_argument("--sweep", metavar="A:B,C:D", help="also run first-node-dies per range")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.set_defaults(func=cmd_longevity)


def _add_gap_report(sub: Any) -> None:
    """The ``gap-report`` subcommand."""
    p = sub.add_parser("gap-report", help="run an experiment and report gaps, bounds, times",
                       description="Without arguments: a built-in example (the example field "
                       "and thesis-small seed 1, 40 and 60 Wh, BC-TSP and BC-CSP, greedy1, "
                       "greedy2, ils, marl, and mtz, mtz-dl, scf, mcf and lazy on HiGHS, CBC "
                       "and SCIP with and without an ils warm start, 10 s per exact run).")
    p.add_argument("instances", nargs="*", help="instance files, folders, globs or @built-ins")
    p.add_argument("--generate", metavar="PRESET", choices=sorted(PRESETS),
                   help="generated instances from a preset (with --seeds)")
    p.add_argument("--seeds", metavar="1-10", help="generator seeds (default 1)")
    p.add_argument("--budgets", metavar="Q,Q",
                   help="budgets, comma-separated (default: each instance's own budget)")
    p.add_argument("--problems", metavar="tsp,csp", help="problems (default tsp)")
    p.add_argument("--methods", metavar="M,M", help="methods (default greedy2,lazy)")
    p.add_argument("--solvers", metavar="highs,cbc",
                   help="solvers of exact methods (default highs)")
    p.add_argument("--warm-starts", metavar="none,ils",
                   help="warm starts of exact methods (default none: formulations unaided)")
    p.add_argument("--method-seeds", metavar="0-4", help="seeds of randomised methods "
                   "(default 0)")
    p.add_argument("--time-limit", type=float, metavar="S",
                   help="wall-clock limit per run (default 60; the built-in example 10)")
    p.add_argument("--tr", type=float, metavar="METRES", help="override Tr of every instance")
    p.add_argument("--option", action="append", metavar="METHOD.NAME=VALUE",
                   help="a further option of one method, e.g. ils.iterations=5000 or "
                   "marl.agents=5 (repeatable; TOML: [experiment.options.ils]); ils and marl "
                   "without iterations / episodes run until the time limit")
    p.add_argument("--config", metavar="TOML", help="experiment file (flags override it)")
    p.add_argument("--out", default="out/gap-report", metavar="DIR",
                   help="output folder (default out/gap-report)")
    p.add_argument("--fresh", action="store_true", help="discard finished runs and start over")
    p.add_argument("--from", dest="from_dir", metavar="DIR",
                   help="rebuild the report from DIR/runs.sqlite without running anything")
    p.add_argument("--jobs", type=int, metavar="N", help="parallel runs (default: one per core)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on a Dask distributed cluster instead (extra dcr-opt[dask])")
    p.add_argument("--preset", choices=["thesis"],
                   help="the thesis's chapter 6 experiments on its own networks, with a table "
                        "of its claims (582 runs; several minutes on 2 cores)")
    p.add_argument("--longevity", action="store_true",
                   help="add a network-longevity section (tsp:greedy2 against csp:greedy2 on "
                        "the first three instance/budget pairs)")
    p.add_argument("--longevity-rounds", type=int, default=1000, metavar="N",
                   help="rounds of the longevity section (default 1000)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_gap_report)


def _add_methods(sub: Any) -> None:
    """The ``methods`` subcommand."""
    p = sub.add_parser("methods", help="list registered methods and available solvers")
    p.set_defaults(func=cmd_methods)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="dcr-opt", description=(
        "Optimisation models and heuristics for data collection in robotic sensor networks: "
        "BC-TSP (orienteering) and BC-CSP (budget-constrained covering salesman)."))
    parser.add_argument("--version", action="version", version=f"dcr-opt {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in (_add_solve, _add_validate, _add_generate, _add_longevity, _add_gap_report,
                _add_methods):
        add(sub)
    return parser


def _attach_negative_values(argv: list[str]) -> list[str]:
    """``--budget -5Wh`` as ``--budget=-5Wh``: argparse takes a value that starts with a
    dash and is not a plain number for an option, and says "expected one argument"
    instead of what is wrong with the value."""
    out: list[str] = []
    for tok in argv:
        if (out and re.fullmatch(r"-[\d.].*", tok) and out[-1].startswith("--")
                and "=" not in out[-1]):
            out[-1] = f"{out[-1]}={tok}"
        else:
            out.append(tok)
    return out


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; 0 on success, 1 when a run ended in error, 2 on a user error.

    Set ``DCR_OPT_DEBUG=1`` to see the traceback of an internal error.
    """
    parser = build_parser()
    args = parser.parse_args(_attach_negative_values(list(sys.argv[1:] if argv is None
                                                          else argv)))
    try:
        return args.func(args)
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
