"""The switches of the exact methods, as one frozen object passed in a solve's options.

``solve(inst, "tsp", b, "lazy", solver="scip", settings=ExactSettings(pool_cuts=False))``
compares a setting through the API; a gap-report experiment gives it as a table
(``[experiment.options.lazy] settings = {pool_cuts = false}``). The defaults are what ships;
docs/benchmarks.md has what each bought. Formulation switches reach the model builder
(``lazy``), separation and branching read them from the model (``m.dcr_settings``), and the
``scip`` back end from its :class:`.backend.SolverOptions`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from dcr_opt.errors import DcrError
from dcr_opt.options import check_real


@dataclass(frozen=True)
class ExactSettings:
    """What ships, switch by switch (each measured side by side, docs/benchmarks.md)."""

    #: ``lazy``'s conflict rows ``y(C) <= y0`` for cliques of stops no route visits two of.
    conflict_rows: bool = True
    #: ``lazy``'s logical rows ``x_e <= y_v`` marked lazy (outside SCIP's first LP).
    lazy_logical_rows: bool = True
    #: Branching priority of the stops ``y`` (edges have 0); 0 gives them none.
    stop_priority: int = 10
    #: Infeasible-path inequalities when no GSEC is violated.
    path_cuts: bool = False
    #: Cut-set branching (BC-TSP) on back ends that branch themselves.
    cutset_branching: bool = True
    #: ``scip``: the handler's rows as cuts of SCIP's global pool, not linear constraints.
    pool_cuts: bool = True
    #: ``scip``: SCIP's dual reductions (and with them its reduced-cost fixing).
    dual_reductions: bool = True
    #: ``scip``: best bound first without plunging, else SCIP's node selection.
    best_bound_first: bool = True
    #: ``scip``: SCIP's Gomory cuts (off: they cost more than they bought on these LPs).
    gomory: bool = False
    #: ``scip``: separation rounds at a node below the root before tailing off ends them,
    #: and the relative LP-bound gain below which a round counts as tailing off.
    node_rounds: int = 5
    tailing_off: float = 1e-3
    #: ``lazy``: the root LP on a core of each node's ``core_neighbours`` cheapest edges,
    #: priced over every edge (:mod:`.priced_root`); the MIP then holds only the edges
    #: that a route better than the warm start may use.
    priced_root: bool = True
    core_neighbours: int = 10
    #: ``lazy``'s priced root: rows ``x(delta(W)) >= 2`` for the sets ``W`` around the start
    #: and end that every route better than the incumbent leaves (:mod:`.improving`).
    improving_rows: bool = True
    #: ``lazy`` in ``scip``'s tree (the back end that takes rows of the better solutions
    #: only): the same rows, for the run's
    #: incumbent, separated at every node after the GSECs (the model then holds only the
    #: routes better than the incumbent). Off: side by side on four files they moved no
    #: bound and no proof time (``benchmarks/results/scip_settings/tree_improving/``).
    tree_improving_rows: bool = False
    #: ``lazy``: the priced root's tight GSECs as rows of the MIP it restricts (never when
    #: it eliminated nothing: then the MIP is the unpriced one).
    priced_root_rows: bool = True
    #: In-tree primal heuristic (``scip``, ``gurobi``): after its local-search repair, each
    #: new LP rounding is improved by this many ``ils`` iterations (0: none), the searches
    #: together held to at most ``primal_search_share`` of the run's time so far.
    primal_search: int = 0
    primal_search_share: float = 0.2
    #: The default warm start, where it runs for a tenth of the limit (from 200 sensors,
    #: with a limit), also stops once it has gone this many times as long without a new
    #: best route as it took to find the last one (``ils``'s ``stall``; 0: it runs its
    #: whole share), so that the tree starts sooner where the search has settled.
    warm_start_stall: float = 0.0
    #: ``scip``: further SCIP parameters, ``(("presolving/maxrestarts", 0), ...)``.
    scip_params: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        params = self.scip_params
        if isinstance(params, Mapping):
            object.__setattr__(self, "scip_params", tuple(sorted(params.items())))
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            want = {"bool": bool, "int": int, "float": float}.get(str(f.type))
            if want is bool and not isinstance(v, bool) or want is int and (
                    isinstance(v, bool) or not isinstance(v, int)) or want is float and (
                    isinstance(v, bool) or not isinstance(v, int | float)):
                raise DcrError(f"settings: {f.name} must be a {want.__name__}, got {v!r}")
        check_real("settings: warm_start_stall", self.warm_start_stall, low=0.0)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["scip_params"] = dict(self.scip_params)
        return d

    @classmethod
    def from_value(cls, value: ExactSettings | Mapping[str, Any] | None) -> ExactSettings:
        """Settings from themselves, a dict of fields (a TOML table, JSON), or None."""
        if value is None:
            return cls()
        if isinstance(value, ExactSettings):
            return value
        if not isinstance(value, Mapping):
            raise DcrError(f"settings must be ExactSettings or a table of its fields, got "
                           f"{value!r}")
        known = {f.name for f in dataclasses.fields(cls)}
        extra = sorted(set(value) - known)
        if extra:
            raise DcrError(f"unknown settings {extra} (known: {sorted(known)})")
        return cls(**dict(value))


#: What ships.
DEFAULT = ExactSettings()
