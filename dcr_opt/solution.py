"""Solutions, the route validator, and the one ``Result`` type every method returns."""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import DcrError, InvalidRouteError
from .instance import Instance
from .stats import ExactStats, HeuristicStats

#: A route may exceed its budget by this relative amount (floating-point noise only) ...
LENGTH_RTOL = 1e-9
#: ... plus this absolute amount, in distance units.
LENGTH_ATOL = 1e-6


class Problem(str, enum.Enum):
    """``tsp``: collect at visited nodes only. ``csp``: a stop collects every sensor within Tr."""

    TSP = "tsp"
    CSP = "csp"

    @classmethod
    def parse(cls, value: str | Problem) -> Problem:
        try:
            return cls(str(value.value if isinstance(value, Problem) else value).lower())
        except ValueError:
            raise DcrError(f"unknown problem {value!r} (use tsp or csp)") from None


class Status(str, enum.Enum):
    OPTIMAL = "optimal"  #: proved optimal (within the requested mip gap)
    FEASIBLE = "feasible"  #: a validated route without a proof (heuristics)
    TIME_LIMIT = "time_limit"  #: stopped by a limit, with an incumbent
    TIME_LIMIT_NO_SOLUTION = "time_limit_no_solution"  #: stopped by a limit, no incumbent
    INFEASIBLE = "infeasible"  #: no route from start to end fits the budget
    ERROR = "error"  #: the method failed; see ``notes``

    @property
    def has_solution(self) -> bool:
        return self in (Status.OPTIMAL, Status.FEASIBLE, Status.TIME_LIMIT)


@dataclass(frozen=True)
class Solution:
    """A route as external node ids from start to end (e.g. ``(0, 4, 2, 0)``)."""

    route: tuple[int, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "route", tuple(int(v) for v in self.route))

    @property
    def stops(self) -> tuple[int, ...]:
        """The nodes strictly between start and end."""
        return self.route[1:-1]


@dataclass(frozen=True)
class Evaluation:
    """What a route is worth, recomputed from the instance."""

    objective: int
    length: float
    collected: tuple[int, ...]  # ids of every location whose packets are collected


def relative_gap(bound: float | None, objective: float | None) -> float | None:
    """MIPLIB relative gap ``|bound - obj| / max(|bound|, |obj|)``; 0 when both are 0.

    Examples
    --------
    >>> relative_gap(110, 100)
    0.0909...
    >>> relative_gap(0, 0)
    0.0
    """
    if bound is None or objective is None:
        return None
    b, o = float(bound), float(objective)
    den = max(abs(b), abs(o))
    return 0.0 if den == 0 else abs(b - o) / den


def route_length(instance: Instance, idx: Sequence[int]) -> float:
    if len(idx) < 2:
        return 0.0
    a = np.asarray(idx[:-1])
    b = np.asarray(idx[1:])
    return float(instance.edge_lengths(a, b).sum())


def collected_mask(instance: Instance, problem: Problem, idx: Iterable[int]) -> np.ndarray:
    """Boolean mask of locations whose packets a route with these stops collects."""
    idx = list(idx)
    mask = np.zeros(instance.size, dtype=bool)
    mask[idx] = True
    mask[instance.start] = mask[instance.end] = True
    if problem is Problem.CSP and idx:
        stops = np.array(sorted(set(idx) | {instance.start, instance.end}))
        mask |= instance.cover_rows(stops).any(axis=0)
    return mask


def within_budget(length: float, budget: float) -> bool:
    return length <= budget * (1.0 + LENGTH_RTOL) + LENGTH_ATOL


def start_end_shortfall(instance: Instance, budget: float) -> str | None:
    """Why no route fits ``budget`` (it is shorter than the start-end distance), or
    ``None`` when the direct route fits."""
    direct = float(instance.edge_lengths([instance.start], [instance.end])[0])
    if within_budget(direct, budget):
        return None
    return f"budget {budget:g} is shorter than the start-end distance {direct:g}"


def budget_cap(budget: float) -> float:
    """What a method may plan with: the budget plus the validator's tolerance, half its
    absolute part kept as a margin against round-off in the method's own sums."""
    return budget * (1.0 + LENGTH_RTOL) + LENGTH_ATOL * 0.5


def route_value(instance: Instance, problem: Problem, idx: Sequence[int]) -> int:
    """Packets a route (indices, start to end) collects: the validator's rule, no checks."""
    return int(instance.packets[collected_mask(instance, problem, idx)].sum())


def evaluate(instance: Instance, problem: Problem | str, budget: float,
             route: Sequence[int] | Solution) -> Evaluation:
    """Validate a route (external ids) and recompute its packets and length.

    Checks: the route starts at the start node and ends at the end node, visits every
    other node at most once, and its length is within ``budget`` (relative tolerance
    ``LENGTH_RTOL`` plus ``LENGTH_ATOL``). Raises :class:`InvalidRouteError` otherwise.

    Examples
    --------
    >>> from dcr_opt.instance import Instance
    >>> inst = Instance.from_points("toy", (0, 0), [(1, 3, 4, 10), (2, 6, 8, 5)])
    >>> evaluate(inst, "tsp", 20, [0, 1, 2, 0])
    Evaluation(objective=15, length=20.0, collected=(0, 1, 2))
    """
    problem = Problem.parse(problem)
    ids = route.route if isinstance(route, Solution) else tuple(int(v) for v in route)
    if len(ids) < 2:
        raise InvalidRouteError("a route needs at least its start and end node")
    idx = instance.to_indices(ids)
    s, t = instance.start, instance.end
    if idx[0] != s:
        raise InvalidRouteError(f"route must start at node {instance.ids[s]}, starts at {ids[0]}")
    if idx[-1] != t:
        raise InvalidRouteError(f"route must end at node {instance.ids[t]}, ends at {ids[-1]}")
    inner = idx[1:-1]
    if len(set(inner)) != len(inner):
        rep = sorted({instance.ids[i] for i in inner if inner.count(i) > 1})
        raise InvalidRouteError(f"route repeats node(s) {rep}")
    if s in inner or t in inner:
        raise InvalidRouteError("route passes through its start or end node in the middle")
    length = route_length(instance, idx)
    if not within_budget(length, budget):
        raise InvalidRouteError(f"route length {length:.6g} exceeds budget {budget:.6g}")
    mask = collected_mask(instance, problem, idx)
    objective = int(instance.packets[mask].sum())
    return Evaluation(objective, length, tuple(instance.ids[i] for i in np.flatnonzero(mask)))


@dataclass(frozen=True)
class Result:
    """The outcome of one method on one instance, problem and budget.

    Built by :meth:`from_route` (which validates the route and recomputes packets and
    length from the instance) or :meth:`without_route`. ``__post_init__`` checks the
    invariants: a status with a solution has one, the objective never exceeds the bound.
    """

    instance: str
    problem: Problem
    method: str
    status: Status
    budget: float
    solution: Solution | None = None
    objective: int | None = None
    length: float | None = None
    collected: tuple[int, ...] = ()
    bound: float | None = None
    runtime_s: float = 0.0
    solver: str | None = None
    stats: ExactStats | HeuristicStats = field(default_factory=HeuristicStats)
    notes: tuple[str, ...] = ()
    validated: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "problem", Problem.parse(self.problem))
        object.__setattr__(self, "status", Status(self.status))
        if self.status.has_solution:
            if self.solution is None or self.objective is None:
                raise ValueError(f"status {self.status.value} needs a solution and objective")
            if not self.validated:
                raise ValueError("a result with a solution must be validated (use from_route)")
        if self.bound is not None:
            if math.isnan(self.bound):
                raise ValueError("bound is NaN")
            if self.objective is not None and self.objective > self.bound + 1e-6 * max(
                    1.0, abs(self.bound)):
                raise ValueError(f"objective {self.objective} exceeds bound {self.bound}")

    @property
    def gap(self) -> float | None:
        """Relative gap between bound and objective (see :func:`relative_gap`)."""
        return relative_gap(self.bound, self.objective)

    @property
    def route(self) -> tuple[int, ...] | None:
        return None if self.solution is None else self.solution.route

    @classmethod
    def from_route(cls, instance: Instance, problem: Problem | str, budget: float,
                   route: Sequence[int] | Solution, *, method: str,
                   status: Status = Status.FEASIBLE, **kwargs) -> Result:
        """Validate ``route`` and build the result from recomputed figures."""
        sol = route if isinstance(route, Solution) else Solution(tuple(route))
        ev = evaluate(instance, problem, budget, sol)
        return cls(instance=instance.name, problem=Problem.parse(problem), method=method,
                   status=status, budget=float(budget), solution=sol, objective=ev.objective,
                   length=ev.length, collected=ev.collected, validated=True, **kwargs)

    @classmethod
    def without_route(cls, instance: Instance, problem: Problem | str, budget: float, *,
                      method: str, status: Status, **kwargs) -> Result:
        if status.has_solution:
            raise ValueError(f"status {status.value} needs a route")
        return cls(instance=instance.name, problem=Problem.parse(problem), method=method,
                   status=status, budget=float(budget), **kwargs)

    def revalidate(self, instance: Instance) -> Result:
        """Check the route again against ``instance``; raise if any figure disagrees."""
        if self.solution is None:
            return self
        ev = evaluate(instance, self.problem, self.budget, self.solution)
        if ev.objective != self.objective or not math.isclose(ev.length, self.length or 0.0,
                                                              rel_tol=1e-9, abs_tol=1e-9):
            raise InvalidRouteError(f"{self.method}: reported figures do not match the route")
        return self

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (the CLI's ``--json`` output)."""
        return {
            "instance": self.instance,
            "problem": self.problem.value,
            "method": self.method,
            "solver": self.solver,
            "status": self.status.value,
            "objective": self.objective,
            "bound": self.bound,
            "gap": self.gap,
            "route": list(self.route) if self.route is not None else None,
            "length": self.length,
            "budget": self.budget,
            "runtime_s": self.runtime_s,
            "collected": list(self.collected),
            "validated": self.validated,
            "notes": list(self.notes),
            "stats": self.stats.to_dict(),
        }

    def summary(self) -> str:
        """A short human-readable description."""
        lines = [f"{self.method} on {self.instance} ({self.problem.value.upper()}), "
                 f"status {self.status.value}"]
        if self.objective is not None:
            lines.append(f"  packets {self.objective}, length {self.length:.6g} "
                         f"of budget {self.budget:.6g}")
        if self.bound is not None:
            lines.append(f"  bound {self.bound:.6g}, gap {100 * (self.gap or 0):.3f}%")
        if self.route is not None:
            lines.append("  route " + " ".join(map(str, self.route)))
        lines.append(f"  runtime {self.runtime_s:.3f} s" + (f", solver {self.solver}"
                                                           if self.solver else ""))
        lines.extend(f"  note: {n}" for n in self.notes)
        return "\n".join(lines)
