"""``lazy``'s root LP on a sparse core of edges, priced over every edge, and the edges it
eliminates: the only ones a route better than the incumbent may use.

At 300-400 nodes the full model has 45,000-80,000 edge columns, and the root's LP and its
separation rounds are where a branch-and-cut spends its time. Here the LP starts on the
edges of a k-nearest-neighbour graph (and the incumbent route's), GSECs (and, in BC-CSP,
covering cuts) are separated by max-flow and logical rows ``x_e <= y_v`` added where
violated, and every other usable edge is priced against the duals: edges whose reduced
cost is improving join the LP, until no cut is violated and no edge prices out.

The bound is Lagrangian, so it is valid for the full edge set whatever the LP did: for
the minimisation ``min c x`` over ``L <= A x <= U``, ``l <= x <= u``, every row dual ``p``
(signs clipped where a row bound is infinite) gives, with ``d = c - A^T p`` for every
column including the ones never added (their column of ``A`` is known in closed form),

    ``c x >= sum_r min(p_r L_r, p_r U_r) + sum_j min(d_j l_j, d_j u_j)``

for every feasible ``x``. The same sum with ``x_j >= 1`` gains ``max(d_j, 0)``, so an edge or
stop whose ``max(d_j, 0)`` exceeds the gap between the bound and the incumbent plus one packet
(objectives are integers) is in no better route: the MIP is built on the edges that remain.
With the rows of :mod:`.improving` (which only the routes better than the incumbent
satisfy) the feasible ``x`` are those routes, so the bound is theirs: below the incumbent,
it proves the incumbent optimal.

References
----------
M. Fischetti, J. J. Salazar-Gonzalez and P. Toth, *Solving the orienteering problem through
branch-and-cut*, INFORMS Journal on Computing 10 (1998) 133-148 (a core of nearest
neighbours, pricing, and fixing by reduced cost).
G. Kobeaga, J. Rojas-Delgado, M. Merino and J. A. Lozano, *A revisited branch-and-cut
algorithm for large-scale orienteering problems*, EJOR 313 (2024) 44-68.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .core_lp import CoreLP
from .data import FormulationData

#: Every this many LP solves, the slack cuts with zero duals leave the LP
#: (:meth:`.CoreLP.purge`).
PURGE_EVERY = 5
#: LP solves that may separate cuts: a guard, not the stop, which is no violated cut or
#: the deadline's cut share (a low cap ended large roots early, docs/benchmarks.md).
MAX_ROUNDS = 20_000
#: The share of the time to the deadline in which cuts are separated; the rest is for
#: pricing the last LP out, since a bound from an LP that still has improving edges
#: outside it counts their reduced costs and is weaker.
CUT_SHARE = 0.8
#: The cuts also stop once the LP value has moved by less than ``TAIL_TOL`` (relative) over
#: the last ``TAIL_ROUNDS`` solves that separated cuts: a degenerate LP can take a
#: violated cut at every solve without its value moving (alternative optima, the slack
#: cuts purged and found again), and the deadline is then the only stop.
TAIL_ROUNDS = 50
TAIL_TOL = 1e-5
#: Solves after the cuts stop that only price (each adds the edges that improve the LP;
#: none left ends it).
PRICING_ROUNDS = 1_000

@dataclass(frozen=True)
class PricedRoot:
    """What the priced root LP proved.

    Attributes
    ----------
    bound
        An upper bound on the packets of every route (valid for the full edge set), or,
        when ``leave_rows``, of every route better than the incumbent.
    lp_bound
        The LP relaxation's value on every edge before any cut (None if the time ran out
        first).
    kept
        The edges (instance indices, ``i < j`` in ``FormulationData.nodes`` order) a route
        better than the incumbent may use, with the incumbent route's own edges.
    cuts
        The GSEC keys (``(S, k)`` and, BC-CSP, ``(S, j, True)``) and the
        ``(LeaveSet,)`` keys of :mod:`.improving` tight at the last LP.
    edges, columns
        Usable edges in all; edge columns of the last LP.
    eliminated_stops
        Stops no better route visits.
    rounds, cut_rounds, seconds, priced_out
        LP solves; those after which cuts or logical rows were added once the LP bound was
        known; time; whether the last LP had no improving edge left (its value is
        then the LP bound of the full graph with these cuts).
    leave_rows
        Rows of :mod:`.improving` added: when any was, ``bound`` holds for the routes
        better than the incumbent only, and may be below it (which proves it optimal).
    """

    bound: float
    lp_bound: float | None
    kept: tuple[tuple[int, int], ...]
    cuts: tuple[tuple[Any, ...], ...]
    edges: int
    columns: int
    eliminated_stops: int
    rounds: int
    cut_rounds: int
    seconds: float
    priced_out: bool
    leave_rows: int = 0


def priced_root(data: FormulationData, incumbent: int, route: Sequence[int] | None, *,
                neighbours: int = 10, deadline: float | None = None,
                max_rounds: int = MAX_ROUNDS, conflict_rows: bool = True,
                path_cuts: bool = False, improving: bool = True) -> PricedRoot | None:
    """Solve ``lazy``'s root LP on a priced core and eliminate edges (module docstring).

    Parameters
    ----------
    data
        The case (symmetric distances).
    incumbent, route
        The best route's packets and the route (node indices, kept whole).
    neighbours
        The core's edges per node (its ``neighbours`` cheapest usable ones).
    deadline
        ``time.perf_counter()`` value at which to stop: the bound of the last LP solved is
        returned (valid, if weaker). Cuts are separated during the first
        :data:`CUT_SHARE` of the time to it; the rest prices the last LP out.
    max_rounds
        LP solves that may separate cuts; after them the LP is priced out (at most
        :data:`PRICING_ROUNDS` more solves).
    conflict_rows
        ``lazy``'s conflict rows in the LP (:attr:`.settings.ExactSettings.conflict_rows`).
    path_cuts
        Infeasible-path inequalities when no GSEC is violated
        (:func:`.separation.path_cuts_of`).
    improving
        The rows every route better than ``incumbent`` satisfies (:mod:`.improving`), the
        most violated one in every separation round. The bound then holds for the routes better
        than the incumbent (it may fall below it: the incumbent is then optimal), as the
        eliminated edges do.

    Returns
    -------
    PricedRoot or None
        None when no LP was solved to optimality (no bound to use).

    Notes
    -----
    Each round is one dual-simplex re-solve of an LP with :math:`O(kn)` columns plus the
    ones priced in, one separation (:func:`.separation.gsecs_of`, max-flows on the support
    graph) and, when no cut is violated, one pricing pass over all :math:`O(n^2)` edges,
    :math:`O(n^2)` per cut with a nonzero dual.
    """
    t0 = time.perf_counter()
    lp = CoreLP(data, neighbours, route, conflict_rows, path_cuts,
                incumbent if improving else None)
    if lp.ea.size == 0:
        return None
    cut_until = None if deadline is None else t0 + CUT_SHARE * (deadline - t0)
    rounds, cut_rounds, priced_out, solved, lp_bound = 0, 0, False, None, None
    values: list[float] = []  # the LP's value at each solve that separated cuts
    while rounds < max_rounds + PRICING_ROUNDS:
        now = time.perf_counter()
        left = None if deadline is None else deadline - now
        if left is not None and left <= 0:
            break
        rounds += 1
        if not lp.solve(left):
            break
        if rounds % PURGE_EVERY == 0 and lp.purge() and not lp.solve(left):
            break  # the same point: the rows deleted were slack, with zero duals
        solved = lp.duals()
        # before the LP bound is known only logical rows are separated (that LP is the
        # model's relaxation); the cuts stop at max_rounds, at cut_until or tailing off
        cutting = lp_bound is None or (rounds <= max_rounds
                                       and (cut_until is None or now < cut_until)
                                       and not _tailing_off(values))
        value = lp.h.getInfo().objective_function_value  # (new rows reset it)
        if cutting and lp.separate(cuts=lp_bound is not None):
            if lp_bound is not None:
                cut_rounds += 1
                values.append(value)
            continue
        _, d_edges = lp.reduced_costs(solved)
        if lp.price(d_edges, max(2 * lp.n, 100)) > 0:
            values.clear()  # a new LP: its cuts may move it again
            continue
        if lp_bound is None:  # the LP relaxation of every edge, before any cut
            lp_bound = data.constant - lp.h.getInfo().objective_function_value
            continue
        priced_out = True
        break
    if solved is None:
        return None
    p = lp.duals() if priced_out else np.concatenate(
        [solved, np.zeros(lp.h.getNumRow() - solved.size)])
    d_cols, d_edges = lp.reduced_costs(p)
    bound = data.constant - lp.lower_bound(p, d_cols, d_edges)
    slack = bound - incumbent - 1 + 1e-6 * max(1.0, abs(bound))
    gone_stop = np.zeros(lp.n, dtype=bool)
    for v, c in lp.ycol.items():
        gone_stop[lp.pos[v]] = max(d_cols[c], 0.0) > slack
    on_route = np.zeros(lp.ea.size, dtype=bool)
    on_route[lp.route_edges(route)] = True
    if route is not None:
        gone_stop[[lp.pos[int(v)] for v in route]] = False
    keep = on_route | ((np.maximum(d_edges, 0.0) <= slack) & ~gone_stop[lp.ea]
                       & ~gone_stop[lp.eb])
    sol = lp.h.getSolution()
    act = np.asarray(sol.row_value)
    last = lp.h.getLp()
    lo, hi = np.asarray(last.row_lower_), np.asarray(last.row_upper_)
    tight = []
    for (row, _, _), key in zip(lp.secs, lp.keys, strict=True):
        if row < act.size and min(abs(act[row] - lo[row]), abs(act[row] - hi[row])) < 1e-6:
            tight.append(key)
    kept = tuple((int(lp.nodes[a]), int(lp.nodes[b]))
                 for a, b in zip(lp.ea[keep], lp.eb[keep], strict=True))
    return PricedRoot(bound=bound, lp_bound=lp_bound, kept=kept, cuts=tuple(tight),
                      edges=int(lp.ea.size),
                      columns=int(np.count_nonzero(lp.column >= 0)),
                      eliminated_stops=int(gone_stop.sum()), rounds=rounds,
                      cut_rounds=cut_rounds,
                      seconds=time.perf_counter() - t0, priced_out=priced_out,
                      leave_rows=lp.leave_rows)


def _tailing_off(values: list[float]) -> bool:
    """Whether the last :data:`TAIL_ROUNDS` LP values (of solves that separated cuts)
    moved by less than :data:`TAIL_TOL`, relative."""
    if len(values) <= TAIL_ROUNDS:
        return False
    old, new = values[-TAIL_ROUNDS - 1], values[-1]
    return abs(new - old) < TAIL_TOL * max(1.0, abs(old))
