"""Experiments for ``dcr-opt gap-report``: what to run, from CLI flags or a TOML file.

An experiment is the cross product of instances x budgets x problems x methods, where an
exact method is further crossed with solvers and warm starts, and a randomised method
with seeds. Each element is a :class:`RunSpec`, keyed by the instance's content, the
case, the method's options and the toolkit version, so a re-run skips what is done.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from . import __version__
from .errors import DcrError
from .registry import get_method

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
    solvers: list[str] = field(default_factory=lambda: ["highs"])
    warm_starts: list[str] = field(default_factory=lambda: ["none"])
    method_seeds: list[int] = field(default_factory=lambda: [0])
    time_limit: float | None = 60.0
    tr: float | None = None

    @classmethod
    def from_toml(cls, path: str | Path) -> Experiment:
        try:
            data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise DcrError(f"{path}: no such config file") from None
        except tomllib.TOMLDecodeError as exc:
            raise DcrError(f"{path}: malformed TOML ({exc})") from None
        exp = data.get("experiment", data)
        known = set(cls.__dataclass_fields__)
        extra = sorted(set(exp) - known)
        if extra:
            raise DcrError(f"{path}: unknown key(s) {extra} (allowed: {sorted(known)})")
        if "seeds" in exp:
            exp["seeds"] = parse_seeds(exp["seeds"])
        return cls(**exp)


def parse_seeds(value: Any) -> list[int]:
    """``"1-10"``, ``"1,3,5"``, ``7`` or a list of ints."""
    if isinstance(value, int):
        return [value]
    if isinstance(value, list):
        return [int(v) for v in value]
    out = []
    for part in str(value).split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m:
            raise DcrError(f"seeds must look like 1-10 or 1,2,3, got {value!r}")
        lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
        out.extend(range(lo, hi + 1))
    return out


def expand(exp: Experiment) -> list[RunSpec]:
    """Every run of the experiment (see the module docstring)."""
    from .sources import load_instance

    sources = list(exp.instances)
    if exp.generate:
        sources += [f"@{exp.generate}:{s}" for s in exp.seeds]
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
            for problem in exp.problems:
                for method in exp.methods:
                    spec = get_method(method)
                    solvers = exp.solvers if spec.kind == "exact" else [None]
                    warms = exp.warm_starts if spec.kind == "exact" else ["none"]
                    seeds = exp.method_seeds if spec.randomized else [None]
                    for solver in solvers:
                        for warm in warms:
                            for seed in seeds:
                                runs.append(RunSpec(
                                    src, inst.content_hash(), inst.name, inst.n_sensors,
                                    problem, str(b), method, solver,
                                    None if warm == "none" else warm, seed,
                                    exp.time_limit if "time_limit" in spec.options else None,
                                    exp.tr))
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
