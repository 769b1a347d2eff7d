"""One stored run of a gap report, as the runner records it and the report reads it.

A :class:`RunRow` flows from the runner (:func:`.runner.run_one`) through the store (as
JSON, :meth:`RunRow.to_dict`) to the derived figures (:func:`.derived.derive` fills the
last five fields), the report, its headline and its figures. Keys a store holds that this
version does not know are kept in ``extra`` and written back, so an older or newer store
loses nothing.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass
class RunRow:
    """A run: what was run (the case, the method and its options, where and when), what
    came out (status, route, objective, bound, time, the exact method's statistics) and,
    once derived, how it compares with the case's best known value."""

    key: str
    instance: str
    n: int
    problem: str
    budget: str
    method: str
    solver: str | None = None
    warm_start: str = "none"
    seed: int | None = None
    source: str | None = None
    tr: float | None = None
    options: dict[str, Any] = field(default_factory=dict)
    group: str | None = None
    time_limit: float | None = None
    environment: dict[str, Any] | None = None
    started_at: str | None = None
    # the outcome
    status: str | None = None
    objective: int | None = None
    bound: float | None = None
    gap: float | None = None
    runtime_s: float | None = None
    validated: bool = False
    route: list[int] = field(default_factory=list)
    length: float | None = None
    budget_distance: float | None = None
    notes: list[str] = field(default_factory=list)
    error: str | None = None
    traceback: str | None = None
    # exact methods only
    root_bound: float | None = None
    root_lp_bound: float | None = None
    time_to_first_s: float | None = None
    time_to_best_s: float | None = None
    nodes: int | None = None
    cuts: int | None = None
    trace: list[list[Any]] = field(default_factory=list)
    #: the run's own process's peak resident memory (runs in processes of their own only)
    peak_rss_mb: float | None = None
    # derived by the report (:func:`.derived.derive`)
    best_known: float | None = None
    best_known_source: str | None = None
    gap_to_best: float | None = None
    root_gap: float | None = None
    primal_integral: float | None = None
    #: keys of a stored row that this version does not know, kept as they were
    extra: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def case(self) -> tuple[str, str, str]:
        """``(instance, problem, budget)``."""
        return (self.instance, self.problem, self.budget)

    @property
    def exact(self) -> bool:
        """Whether the run was an exact method's (it ran on a MIP solver)."""
        return self.solver is not None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready fields (``extra`` merged back in)."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
             if f.name != "extra"}
        return {**self.extra, **d}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> RunRow:
        """A row from its dict (a store's JSON, a ``results.jsonl`` line)."""
        known = {f.name for f in dataclasses.fields(cls)} - {"extra"}
        kwargs = {k: v for k, v in d.items() if k in known}
        for name, empty in (("options", dict), ("route", list), ("notes", list),
                            ("trace", list)):
            if name in kwargs and kwargs[name] is None:  # JSON null where a container is
                kwargs[name] = empty()
        return cls(**kwargs, extra={k: v for k, v in d.items() if k not in known})


def as_rows(rows: Iterable[RunRow | Mapping[str, Any]]) -> list[RunRow]:
    """``rows`` as RunRows (dicts, such as ``results.jsonl`` lines, are read)."""
    return [r if isinstance(r, RunRow) else RunRow.from_dict(r) for r in rows]
