"""SCIP's settings for in-tree separation, one place for the back end and the handler
(``benchmarks/scip_settings.py`` changes them in its child processes to compare settings
side by side). What each bought, and what was tried and not kept: docs/benchmarks.md."""

from __future__ import annotations

from typing import Any

#: Separation rounds at a node below the root after which a round that raised the node's
#: LP bound by less than :data:`TAILING_OFF` (relative) ends the separation there.
NODE_ROUNDS = 5
TAILING_OFF = 1e-3

#: SCIP parameters with in-tree separation. Gomory cuts are off: on ``lazy``'s LPs of
#: 10,000 rows and more a round of them cost more than the rest of the root, and without
#: them more cases were proved, each sooner (``benchmarks/scip_gomory.py``).
SEPARATION_PARAMS: dict[str, Any] = {"separating/gomory/freq": -1}

#: SCIP's node selection with in-tree separation: best bound first, no plunging. SCIP's
#: default (``estimate``) dives after primal solutions; here the warm start's route is
#: usually already the best one found, and what is left to do is the bound.
NODE_SELECTION_PARAMS: dict[str, Any] = {"nodeselection/bfs/stdpriority": 1000000,
                                         "nodeselection/bfs/maxplungedepth": 0}

#: SCIP's dual reductions with in-tree separation. SCIP gates its reduced-cost fixing
#: (``propagating/redcost``, ``rootredcost``, ``pseudoobj``) with the weak ones, so they
#: stay on; the handler's constraint locks every variable both ways, which keeps them
#: valid. ``False`` switches both kinds off (SCIP then fixes nothing by reduced cost).
DUAL_REDUCTIONS = True

#: The handler's rows as cuts in SCIP's global cut pool (SCIP adds one to the LP again
#: when an LP solution violates it), not as SCIP linear constraints, which SCIP would
#: propagate at every node (and, on BC-CSP, separate again). ``False``: removable linear
#: constraints that SCIP's linear handler does not separate.
POOL_CUTS = True

#: Priority of the branching rule that branches on the Separation's disjunctions
#: (:class:`.scip_handler.DisjunctionBranching`); SCIP's default, ``relpscost``, has
#: 10000, so an offered disjunction comes first.
BRANCH_PRIORITY = 200_000
