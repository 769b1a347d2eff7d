"""SCIP's parameters for in-tree separation, from a run's :class:`.settings.ExactSettings`
(one place for the back end and the handler). What each bought, and what was tried and
not kept: docs/benchmarks.md."""

from __future__ import annotations

from typing import Any

from .settings import ExactSettings

#: SCIP's parameters for Gomory cuts off (``ExactSettings.gomory`` false, what ships): on
#: ``lazy``'s LPs of 10,000 rows and more a round of them costs more than the rest of the
#: root, and without them more cases were proved, each sooner (``benchmarks/scip_gomory.py``).
GOMORY_OFF: dict[str, Any] = {"separating/gomory/freq": -1}

#: SCIP's parameters for best bound first without plunging (``ExactSettings.
#: best_bound_first``, what ships). SCIP's default (``estimate``) dives after primal
#: solutions; here the warm start's route is usually already the best one found, and what
#: is left to do is the bound.
BEST_BOUND_FIRST: dict[str, Any] = {"nodeselection/bfs/stdpriority": 1000000,
                                    "nodeselection/bfs/maxplungedepth": 0}

#: Priority of the branching rule that branches on the Separation's disjunctions
#: (:class:`.scip_handler.DisjunctionBranching`); SCIP's default, ``relpscost``, has
#: 10000, so an offered disjunction comes first.
BRANCH_PRIORITY = 200_000


def parameters(settings: ExactSettings) -> dict[str, Any]:
    """The SCIP parameters ``settings`` ask for under in-tree separation. Dual reductions
    off (``dual_reductions`` false) switches both kinds off: SCIP gates its reduced-cost
    fixing with the weak ones, and the handler's constraint locks every variable both ways,
    which keeps them valid when on."""
    out: dict[str, Any] = {}
    if not settings.gomory:
        out.update(GOMORY_OFF)
    if settings.best_bound_first:
        out.update(BEST_BOUND_FIRST)
    if not settings.dual_reductions:
        out.update({"misc/allowstrongdualreds": False, "misc/allowweakdualreds": False})
    out.update(dict(settings.scip_params))
    return out
