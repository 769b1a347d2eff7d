"""Experiments for ``dcr-opt gap-report``: what to run, from CLI flags or a TOML file.

An experiment is the cross product of instances x budgets x problems x methods, where an
exact method is further crossed with solvers and warm starts, and a randomised method
with seeds. Each element is a :class:`RunSpec`, keyed by the instance's content, the
case, the method's options and the toolkit version, so a re-run skips what is done.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from .. import __version__
from ..energy import budget_distance
from ..errors import DcrError
from ..options import check_seed, check_time_limit
from ..registry import DEFAULT_SOLVER, MethodKind, get_method

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]


@dataclass(frozen=True)
class RunSpec:
    instance: str  # a path or an @ built-in, loaded again by the worker
    instance_hash: str
    instance_name: str
    n: int
    problem: str
    budget: str
    method: str
    solver: str | None = None
    warm_start: str | None = None
    seed: int | None = None
    time_limit: float | None = None
    tr: float | None = None
    fmt: str | None = None
    options: tuple[tuple[str, Any], ...] = ()  # further method options, e.g. (("agents", 5),)
    group: str | None = None  # an experiment's own label (the thesis preset's figures)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready fields (options as ``[name, value]`` pairs)."""
        d = asdict(self)
        d["options"] = [list(kv) for kv in self.options]
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RunSpec:
        d = dict(d)
        d["options"] = tuple((str(k), v) for k, v in d.get("options", ()))
        return cls(**d)

    @property
    def key(self) -> str:
        d = asdict(self)
        d.pop("instance")  # the content hash identifies the instance
        d["version"] = __version__
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()

    @property
    def case(self) -> tuple[str, str, str]:
        return (self.instance_name, self.problem, self.budget)


@dataclass
class Experiment:
    instances: list[str] = field(default_factory=list)
    generate: str | None = None  # preset name
    seeds: list[int] = field(default_factory=lambda: [1])  # generator seeds
    budgets: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=lambda: ["tsp"])
    methods: list[str] = field(default_factory=lambda: ["greedy2", "lazy"])
    solvers: list[str] = field(default_factory=lambda: [DEFAULT_SOLVER])
    warm_starts: list[str] = field(default_factory=lambda: ["none"])
    method_seeds: list[int] = field(default_factory=lambda: [0])
    time_limit: float | None = 60.0
    tr: float | None = None
    #: Further options per method, e.g. ``{"ils": {"iterations": 5000}}`` (TOML table
    #: ``[experiment.options.ils]``, flag ``--option ils.iterations=5000``).
    options: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: Every local run in a process of its own, which records its own peak memory
    #: (``peak_rss_mb``); how the runs execute, not what they are (no part of a run's key).
    isolate: bool = False

    @classmethod
    def from_toml(cls, path: str | Path) -> Experiment:
        p = Path(path)
        if p.is_dir():
            raise DcrError(f"{path}: is a folder, not a TOML config file")
        try:
            data = tomllib.loads(p.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise DcrError(f"{path}: no such config file") from None
        except UnicodeDecodeError:
            raise DcrError(f"{path}: not UTF-8 text (TOML files are UTF-8)") from None
        except OSError as exc:
            raise DcrError(f"{path}: cannot read ({exc.strerror or exc})") from None
        except tomllib.TOMLDecodeError as exc:
            raise DcrError(f"{path}: malformed TOML ({exc})") from None
        exp = data.get("experiment", data)
        if not isinstance(exp, dict):
            raise DcrError(f"{path}: [experiment] must be a table")
        known = set(cls.__dataclass_fields__)
        extra = sorted(set(exp) - known)
        if extra:
            raise DcrError(f"{path}: unknown key(s) {extra} (allowed: {sorted(known)})")
        try:
            fields = {k: _TOML_TYPES[k](k, v) for k, v in exp.items()}
            # a relative instance path is relative to the TOML file, as in pyproject.toml
            fields["instances"] = [s if s.startswith("@") or Path(s).is_absolute()
                                   else str(p.resolve().parent / s)
                                   for s in fields.get("instances", [])]
            return cls(**fields)
        except DcrError as exc:
            raise DcrError(f"{path}: {exc}") from None


def _names(key: str, value: Any) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise DcrError(f"{key} must be a list of names such as [\"greedy2\"], got {value!r}")
    return list(value)


def _budgets(key: str, value: Any) -> list[str]:
    if not isinstance(value, list) or not all(
            isinstance(v, str | int | float) and not isinstance(v, bool) for v in value):
        raise DcrError(f"{key} must be a list of quantities such as \"40Wh\", got {value!r}")
    return [str(v) for v in value]


def _optional_number(key: str, value: Any) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise DcrError(f"{key} must be a number, got {value!r}")
    return float(value)


def _optional_name(key: str, value: Any) -> str | None:
    if value is not None and not isinstance(value, str):
        raise DcrError(f"{key} must be a name, got {value!r}")
    return value


_TOML_TYPES = {
    "instances": _names, "generate": _optional_name,
    "seeds": lambda k, v: parse_seeds(v, k), "budgets": _budgets, "problems": _names,
    "methods": _names, "solvers": _names, "warm_starts": _names,
    "method_seeds": lambda k, v: parse_seeds(v, k), "time_limit": _optional_number,
    "tr": _optional_number, "options": lambda k, v: _method_options(k, v),
    "isolate": lambda k, v: _flag(k, v),
}


def _flag(key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise DcrError(f"{key} must be true or false, got {value!r}")
    return value

#: Options an experiment sets through its own fields, never through ``options``.
_OWN_FIELDS = {"solver": "solvers", "warm_start": "warm_starts", "seed": "method_seeds",
               "time_limit": "time_limit"}


def _method_options(key: str, value: Any) -> dict[str, dict[str, Any]]:
    if not isinstance(value, dict) or not all(isinstance(v, dict) for v in value.values()):
        raise DcrError(f"{key} must be a table of tables, e.g. [experiment.options.ils] "
                       f"with iterations = 5000; got {value!r}")
    return {str(m): dict(v) for m, v in value.items()}


def check_method_options(options: dict[str, dict[str, Any]]) -> None:
    """Each method's further options: a registered method, options it takes, the shared
    option rules (:func:`dcr_opt.options.check_common`)."""
    from ..options import check_common

    for method, opts in options.items():
        spec = get_method(method)
        for name in opts:
            if name in _OWN_FIELDS:
                raise DcrError(f"options of {method}: set {name} with the experiment's "
                               f"{_OWN_FIELDS[name]}, not as a method option")
            if name not in spec.options:
                accepted = ", ".join(sorted(set(spec.options) - set(_OWN_FIELDS))) or "none"
                raise DcrError(f"method {method!r} does not take option {name!r} "
                               f"(accepted: {accepted})")
        check_common(opts)
        if "settings" in opts:  # an exact method's ExactSettings, as a table
            from ..models.settings import ExactSettings

            ExactSettings.from_value(opts["settings"])


def builtin_experiment() -> Experiment:
    """What ``dcr-opt gap-report`` runs without arguments: every heuristic, the five
    formulations on the three solvers with and without an ils warm start."""
    return Experiment(
        instances=["@example", "@thesis-small:1"], budgets=["40Wh", "60Wh"],
        problems=["tsp", "csp"],
        methods=["greedy1", "greedy2", "ils", "marl", "mtz", "mtz-dl", "scf", "mcf", "lazy"],
        solvers=["highs", "cbc", "scip"], warm_starts=["none", "ils"], method_seeds=[0],
        time_limit=10.0,
        # Fixed counts: the heuristics' rows depend on the seed alone, and take a second or
        # less each instead of the whole 10 s limit of the exact runs.
        options={"ils": {"iterations": 2000}, "marl": {"episodes": 10_000}})


def parse_seeds(value: Any, what: str = "seeds") -> list[int]:
    """``"1-10"``, ``"1,3,5"``, ``7`` or a list of ints, each in ``[0, 2**31 - 1]``."""
    if isinstance(value, bool):
        raise DcrError(f"{what} must look like 1-10 or 1,2,3, got {value!r}")
    if isinstance(value, int):
        return [check_seed(value)]
    if isinstance(value, list):
        return [check_seed(v) for v in value]
    if not isinstance(value, str):
        raise DcrError(f"{what} must look like 1-10 or 1,2,3, got {value!r}")
    out = []
    for part in value.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m:
            raise DcrError(f"{what} must look like 1-10 or 1,2,3, got {value!r}")
        lo, hi = check_seed(int(m.group(1))), check_seed(int(m.group(2) or m.group(1)))
        if hi < lo:
            raise DcrError(f"{what}: range {lo}-{hi} is empty")
        if hi - lo >= 100_000:
            raise DcrError(f"{what}: range {lo}-{hi} has more than 100,000 seeds")
        out.extend(range(lo, hi + 1))
    return out


def check_experiment(exp: Experiment) -> None:
    """Every name, number and range of ``exp``, before anything runs (one-line errors)."""
    from ..registry import get_solver
    from ..solution import Problem

    for p in exp.problems:
        Problem.parse(p)
    specs = [get_method(m) for m in exp.methods]
    check_time_limit(exp.time_limit)
    for seed in [*exp.seeds, *exp.method_seeds]:
        check_seed(seed)
    if exp.tr is not None and not (math.isfinite(exp.tr) and exp.tr >= 0):
        raise DcrError(f"tr must be a finite number >= 0, got {exp.tr}")
    if any(s.kind is MethodKind.EXACT for s in specs):
        if not exp.solvers:
            raise DcrError("no solvers given for the exact methods")
        for name in exp.solvers:
            get_solver(name).require()
        for warm in exp.warm_starts:
            if warm not in ("none", "default") and (
                    get_method(warm).kind is not MethodKind.HEURISTIC):
                raise DcrError(f"warm start {warm!r} must be a heuristic, default or none")
    for name, values in (("problems", exp.problems), ("methods", exp.methods)):
        if not values:
            raise DcrError(f"no {name} given")
    check_method_options(exp.options)


def expand(exp: Experiment) -> list[RunSpec]:
    """Every run of the experiment (see the module docstring)."""
    from ..sources import load_instance

    sources = list(exp.instances)
    if exp.generate:
        sources += [f"@{exp.generate}:{s}" for s in exp.seeds]
    check_experiment(exp)
    sources = [s for src in sources for s in _expand_paths(src)]
    if not sources:
        raise DcrError("no instances given")
    budgets = exp.budgets or [None]
    runs: list[RunSpec] = []
    for src in sources:
        inst = load_instance(src, None, exp.tr)
        for budget in budgets:
            b = budget if budget is not None else inst.budget
            if b is None:
                raise DcrError(f"instance {inst.name!r} has no default budget: give budgets")
            try:
                budget_distance(b, inst.unit)
            except DcrError as exc:
                raise DcrError(f"budget {b!r} on {inst.name}: {exc}") from None
            for problem in exp.problems:
                for method in exp.methods:
                    spec = get_method(method)
                    exact = spec.kind is MethodKind.EXACT
                    solvers = exp.solvers if exact else [None]
                    warms = exp.warm_starts if exact else ["none"]
                    seeds = exp.method_seeds if spec.randomized else [None]
                    extra = tuple(sorted(exp.options.get(method, {}).items()))
                    for solver in solvers:
                        for warm in warms:
                            for seed in seeds:
                                runs.append(RunSpec(
                                    src, inst.content_hash(), inst.name, inst.n_sensors,
                                    problem, str(b), method, solver,
                                    None if warm == "none" else warm, seed,
                                    exp.time_limit if "time_limit" in spec.options else None,
                                    exp.tr, options=extra))
    return runs


def _expand_paths(src: str) -> list[str]:
    if src.startswith("@"):
        return [src]
    p = Path(src)
    if p.is_dir():
        files = sorted(f for f in p.iterdir() if f.is_file() and not f.name.startswith("."))
        return [str(f) for f in files]
    if any(ch in src for ch in "*?["):
        found = sorted(str(f) for f in Path().glob(src)) if not p.is_absolute() else sorted(
            str(f) for f in Path(p.anchor).glob(str(p.relative_to(p.anchor))))
        if not found:
            raise DcrError(f"no files match {src!r}")
        return found
    return [src]
