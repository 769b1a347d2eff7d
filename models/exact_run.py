"""What one exact run carries from step to step (:class:`RunState`), the formulation it
runs (:class:`Formulation`), and the steps the cut loop and the in-tree separation share:
a MIP solution offered as a route, a subtour's cut, the LP rounding."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyomo.environ as pyo
from pyomo.repn import generate_standard_repn

from dcr_opt.instance import Instance
from dcr_opt.solution import Problem
from dcr_opt.stats import ExactStats

from .backend import Backend, ValueOf
from .incumbent import Incumbent
from .linear import stop_values

#: ``repair(instance, problem, budget, route)``: a route (indices) dropped to the budget and
#: made locally optimal, or None for None (the registry's route repair by default). The
#: in-tree primal heuristic with ``settings.primal_search`` also calls it with the keywords
#: ``search=N, seed=S, time_limit=T``: then ``N`` ``ils`` iterations from the repaired
#: route, seeded ``S``, within ``T`` seconds (:func:`dcr_opt.heuristics.ils.repair_route`).
Repair = Callable[[Instance, Problem, float, "list[int] | None"], "list[int] | None"]


@dataclass(frozen=True)
class Formulation:
    """How the driver talks to one formulation module."""

    name: str
    build_model: Callable[[Instance, Problem, float], pyo.ConcreteModel]
    set_start: Callable[[pyo.ConcreteModel, Sequence[int]], None]
    route_from_values: Callable[[pyo.ConcreteModel, ValueOf],
                                tuple[list[int] | None, list[list[int]]]]
    #: ``add_cut(model, *key)`` adds the cut a key names (``(S, k)`` for the subtour cut
    #: of a subtour ``S``; ``separate`` may return keys with more fields) and returns it.
    add_cut: Callable[..., Any] | None = None
    separate: Callable[[pyo.ConcreteModel, ValueOf], list[tuple[Any, ...]]] | None = None
    #: ``branch(model, values)``: a branching disjunction for a back end that branches
    #: itself (:attr:`.Separation.branch`), or ``None``.
    branch: Callable[[pyo.ConcreteModel, ValueOf], Any] | None = None
    #: ``build_model(instance, problem, budget, settings)`` takes the run's
    #: :class:`.settings.ExactSettings` (``lazy``'s switches).
    takes_settings: bool = False
    #: ``build_model(..., edges=...)`` takes the edges the priced root kept
    #: (:mod:`.priced_root`; ``lazy``).
    prices_edges: bool = False
    #: ``separate_improving(model, values, incumbent)``: the rows every route better than
    #: ``incumbent`` packets satisfies that the values violate (:mod:`.improving`; ``lazy``).
    separate_improving: Callable[[pyo.ConcreteModel, ValueOf, int], list[tuple[Any, ...]]
                                 ] | None = None


@dataclass
class RunState:
    """What one exact run carries from step to step."""

    form: Formulation
    instance: Instance
    problem: Problem
    budget: float
    model: pyo.ConcreteModel
    loaded: Backend | None  # None until the model is loaded into the solver
    best: Incumbent
    deadline: float | None
    stats: ExactStats
    repair: Repair
    notes: list[str] = field(default_factory=list)
    fixed: list[Any] = field(default_factory=list)
    fixed_ids: set[int] = field(default_factory=set)
    last_lp: tuple[float | None, ValueOf | None, ValueOf | None] = (None, None, None)
    hit_limit: bool = False
    _objective: Any = None

    @property
    def backend(self) -> Backend:
        if self.loaded is None:
            raise AssertionError("the solver is used before the model is loaded")
        return self.loaded

    def remaining(self) -> float | None:
        return None if self.deadline is None else self.deadline - time.perf_counter()

    def objective_at(self, val: ValueOf) -> float:
        """The model's objective recomputed from a solution's values."""
        if self._objective is None:
            repn = generate_standard_repn(self.model.packets.expr, compute_values=True)
            self._objective = (float(repn.constant or 0.0),
                               list(zip(repn.linear_coefs, repn.linear_vars, strict=True)))
        const, terms = self._objective
        return const + sum(float(c) * val(v) for c, v in terms)


def subtour_cut(run: RunState, tour: list[int]) -> tuple[frozenset[int], int]:
    """The GSEC of a subtour: its node set and, as ``k``, its node with the most packets."""
    packets = run.instance.packets
    return frozenset(tour), max(tour, key=lambda v: (packets[v], -v))


def lp_route(run: RunState, val: ValueOf) -> list[int] | None:
    """The stops with ``y >= 1/2`` in an LP solution, in nearest-neighbour order from the
    start (the repair then drops stops to the budget and reorders by 2-opt and Or-opt)."""
    m = run.model
    stops, y = stop_values(m, val)
    left = np.array(sorted(v for v, yv in zip(stops, y.tolist(), strict=True) if yv >= 0.5),
                    dtype=np.int64)
    if not left.size:
        return None
    d = run.instance.dist
    s, t = m.dcr.s, m.dcr.t
    route, here = [s], s
    gone = np.zeros(left.size, dtype=bool)
    for _ in range(left.size):
        # the nearest stop left, the smallest index among equally near ones (left is sorted)
        i = int(np.argmin(np.where(gone, np.inf, d[here, left])))
        gone[i] = True
        here = int(left[i])
        route.append(here)
    return [*route, t]


def absorb(run: RunState, val: ValueOf, cuts: set[tuple[frozenset[int], int]],
            source: str) -> bool:
    """Offer a MIP solution; True if it has no subtour (then it is a real route)."""
    route, subtours = run.form.route_from_values(run.model, val)
    if not subtours:
        run.best.offer(route, source)
        return route is not None
    for tour in subtours:
        cuts.add(subtour_cut(run, tour))
    run.best.offer(run.repair(run.instance, run.problem, run.budget, route),
                   f"repaired {source}")
    return False


#: A step that runs past the time limit it was given by more than this (seconds, or this
#: fraction of the limit if larger) is named in the run's notes.
OVERRUN_NOTE_S, OVERRUN_NOTE_FRACTION = 1.0, 0.02


def note_overrun(run: RunState, step: str, took: float, limit: float | None) -> None:
    """Say so in the notes when ``step`` took longer than its time limit: a solver that does
    not check its limit in every phase overruns it (HiGHS's analytic centre did, on 80,000
    columns, until the ``highs`` back end switched it off), and the
    run's time is then not what was asked for."""
    if limit is None:
        return
    over = took - max(limit, 0.0)
    if over > max(OVERRUN_NOTE_S, OVERRUN_NOTE_FRACTION * max(limit, 0.0)):
        run.notes.append(f"{step} ran {took:.1f} s against a time limit of "
                         f"{max(limit, 0.0):.1f} s ({over:.1f} s over): it did not stop at "
                         "its limit")
