"""The ``gap-report`` command: its flags as an experiment, the library call, the terminal
table (also the longevity command's)."""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .cli_parser import parse_value
from .errors import DcrError
from .solution import Problem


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
    for item in items:
        key, eq, value = item.partition("=")
        method, dot, name = key.strip().rpartition(".")
        if not eq or not dot or not method or not name:
            raise DcrError(f"--option must look like METHOD.NAME=VALUE (e.g. "
                           f"ils.iterations=5000), got {item!r}")
        out.setdefault(method, {})[name.replace("-", "_")] = parse_value(value)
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
        "time_limit": args.time_limit, "tr": args.tr, "isolate": args.isolate,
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
