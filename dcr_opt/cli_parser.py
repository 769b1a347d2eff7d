"""The ``dcr-opt`` argument parser: every subcommand's flags and help, and the few rules
of reading a command line (``NAME=VALUE`` options, a value that starts with a dash).
:mod:`dcr_opt.cli` runs the commands."""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence
from typing import Any

from . import __version__
from .errors import DcrError
from .formats import FORMATS
from .generator import PRESETS
from .registry import DEFAULT_SOLVER
from .sources import INSTANCE_HELP


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse's own convention)
        self.exit(2, f"{self.prog}: error: {message}\n")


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


def _add_solve(sub: Any) -> None:
    """The ``solve`` subcommand."""
    case = [_instance_parent(), _case_parent(), _robot_parent()]
    p = sub.add_parser("solve", help="solve one instance with one method", parents=case)
    p.add_argument("--method", default="greedy2", help="registered method (see `dcr-opt "
                   "methods`); default greedy2")
    p.add_argument("--solver", help=f"MIP solver of exact methods (default {DEFAULT_SOLVER}; "
                   "`dcr-opt methods` lists the solvers)")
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
    p.add_argument("--save-route", metavar="FILE.sol",
                   help="write the route as an OPLib solution file (NAME, TYPE : OP, "
                   "ROUTE_SCORE, ROUTE_COST, NODE_SEQUENCE_SECTION), which validate --route "
                   "checks")
    p.set_defaults(command_func="cmd_solve")


def _add_validate(sub: Any) -> None:
    """The ``validate`` subcommand."""
    case = [_instance_parent(), _case_parent(), _robot_parent()]
    p = sub.add_parser("validate", help="check a route and recompute its packets and length",
                       parents=case)
    p.add_argument("route", nargs="*", help="node ids from start to end, e.g. 0 4 2 0")
    p.add_argument("--route", dest="route_file", metavar="FILE.sol",
                   help="an OPLib solution file instead (ours from solve --save-route, or a "
                   "published one): its route is checked with the instance's distance rule "
                   "and its ROUTE_SCORE and ROUTE_COST against the recomputed ones (exit 1 "
                   "when they disagree)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(command_func="cmd_validate")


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
    p.set_defaults(command_func="cmd_generate")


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
    p.set_defaults(command_func="cmd_longevity")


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
                   help=f"solvers of exact methods (default {DEFAULT_SOLVER})")
    p.add_argument("--warm-starts", metavar="none,ils,default",
                   help="warm starts of exact methods: none, a heuristic, or default (the "
                   "exact methods' own ils start); default none: formulations unaided")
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
    p.add_argument("--isolate", action="store_const", const=True,
                   help="every run in a process of its own, which records its peak memory "
                   "(peak_rss_mb; TOML isolate = true); a second or two more per run")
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
    p.set_defaults(command_func="cmd_gap_report")


def _add_methods(sub: Any) -> None:
    """The ``methods`` subcommand."""
    p = sub.add_parser("methods", help="list registered methods and available solvers")
    p.set_defaults(command_func="cmd_methods")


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


def attach_negative_values(argv: list[str]) -> list[str]:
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
