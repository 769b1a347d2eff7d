"""What a run measured besides its route: typed statistics of exact and heuristic runs.

``Result.stats`` is an :class:`ExactStats` (exact methods) or a :class:`HeuristicStats`
(heuristics); ``to_dict()`` is what ``--json`` and the gap report's rows show.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

#: A point of a run's primal/dual trace: (seconds, best objective, best bound).
TracePoint = tuple[float, float | None, float | None]


@dataclass
class ExactStats:
    """Counters and bounds of an exact run (filled in by the driver as the run goes).

    Attributes
    ----------
    formulation
        The formulation's name (``mtz``, ``mtz-dl``, ``lazy``).
    cuts, rounds
        GSECs added in all; root cutting-plane rounds.
    mip_solves, nodes
        MIP solves, and branch-and-bound nodes summed over them.
    build_s, variables, constraints
        Model build time and size.
    root_lp_bound, root_bound
        The LP relaxation's bound before any cut, and after the root cutting planes.
    fixed_by_reduced_cost
        Variables fixed to 0 by reduced cost.
    warm_start, warm_start_objective
        The warm start's label and packets (``None`` without one).
    time_to_first_s, time_to_best_s
        When the first and the best validated route were known.
    route_source
        Where the returned route came from (``warm start (...)``, ``solver solution``,
        ``solver incumbent``, ``repaired ...``).
    trace
        ``(time_s, primal, dual)`` at every new best route and every tighter bound.
    improved_from
        With ``--improve``: the packets before the local search.
    priced_root_s, priced_root_bound, usable_edges, kept_edges, leave_rows
        ``lazy``'s priced root (:mod:`dcr_opt.models.priced_root`): its time, its bound
        (valid for every edge; with ``leave_rows``, for every route better than the warm
        start), the edges a route within the budget may use, those the MIP kept (``None``
        without it), and its rows of the sets every better route leaves
        (:mod:`dcr_opt.models.improving`).
    tree_leave_rows
        Those rows separated in a back end's tree (``scip`` only), for the incumbent
        of the moment (:attr:`dcr_opt.models.settings.ExactSettings.tree_improving_rows`).
    separation
        Where subtour cuts were separated: ``in the tree`` (a branch-and-cut back end such
        as ``scip``) or ``re-solve loop`` (the driver's loop); ``None`` without cuts (MTZ).
    """

    formulation: str
    cuts: int = 0
    rounds: int = 0
    mip_solves: int = 0
    nodes: int = 0
    build_s: float | None = None
    variables: int | None = None
    constraints: int | None = None
    root_lp_bound: float | None = None
    root_bound: float | None = None
    fixed_by_reduced_cost: int = 0
    warm_start: str | None = None
    warm_start_objective: int | None = None
    time_to_first_s: float | None = None
    time_to_best_s: float | None = None
    route_source: str | None = None
    trace: tuple[TracePoint, ...] = ()
    improved_from: int | None = None
    separation: str | None = None
    priced_root_s: float | None = None
    priced_root_bound: float | None = None
    usable_edges: int | None = None
    kept_edges: int | None = None
    leave_rows: int = 0
    tree_leave_rows: int = 0

    def to_dict(self, trace: bool = False) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        if not trace:
            d.pop("trace")
        return d


@dataclass(frozen=True)
class HeuristicStats:
    """What a heuristic run records: its seed, its parameters, and (``--improve``) the
    packets before the local search."""

    seed: int | None = None
    parameters: tuple[tuple[str, Any], ...] = ()
    improved_from: int | None = None
    separation: str | None = None

    def to_dict(self, trace: bool = False) -> dict[str, Any]:
        d: dict[str, Any] = dict(self.parameters)
        if self.seed is not None:
            d["seed"] = self.seed
        if self.improved_from is not None:
            d["improved_from"] = self.improved_from
        return d


Stats = ExactStats | HeuristicStats
