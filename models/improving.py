"""Rows that every route better than the incumbent satisfies, and no other route needs to:
it must leave the sets around its start and end whose stops cannot collect more.

Let ``W`` hold the start and end and some stops, and let every route that visits only
stops of ``W`` collect at most the incumbent's ``z*`` packets: at most the constant ``C``
(what every route collects) plus, in BC-TSP, the packets of ``W``'s stops or, in BC-CSP,
of every sensor a stop of ``W`` covers. A route collecting more than ``z*`` then visits a
stop outside ``W`` and, starting and ending inside it, crosses its boundary twice:

    ``x(delta(W)) >= 2``.

``W = {s, t}`` (``C <= z*`` always) is the smallest: on a closed tour it reads ``y0 = 1``
(a better route is not empty), on a path it forbids the direct edge ``st``. These rows
cut the LP point that the budget row alone allows: a longer tour at a fraction ``y0 < 1``
of itself (the rest the empty route) fits the budget on average, and where a tour's
packets grow faster than its length (the first part of the budget only gets it to the
packets) that fraction collects more than any tour within the budget. The root LPs of the
pr files and of BC-CSP's ``csp-scale`` cases are such points (docs/models.md).

The sets separated here are nested: ``W_k`` holds the start, the end and the ``k`` stops
nearest to them (by ``d(s, v) + d(v, t)``, shortest paths), for every ``k`` whose set's
packets stay within ``z*``. They hold for the routes better than the incumbent, so a run
that uses them is *restricted* (:class:`.incumbent.Incumbent`): a bound below ``z*``
proves the incumbent optimal. The priced root (:mod:`.core_lp`) adds the most violated one
in every separation round; in a back end's tree
:func:`.separation.fractional_leave_rows` separates them at every node for the incumbent
of the moment (a better incumbent, larger sets).

References
----------
The rows are a form of the conditional cuts of the revisited branch-and-cut (G. Kobeaga,
J. Rojas-Delgado, M. Merino and J. A. Lozano, *A revisited branch-and-cut algorithm for
large-scale orienteering problems*, EJOR 313 (2024) 44-68): an improving route must visit
a set of stops whose prizes the others cannot make up.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from .data import FormulationData


class LeaveSet(NamedTuple):
    """The row ``x(delta(W)) >= 2`` of a set ``W`` (instance indices, start and end in it)
    that every route better than the incumbent leaves."""

    inside: frozenset[int]


def nested_ranks(data: FormulationData, incumbent: int) -> tuple[np.ndarray, int]:
    """``(rank, K)``: over ``data.nodes``' positions, 0 for the start and end and ``k`` for
    the ``k``-th stop nearest to them; ``W_k = {rank <= k}`` is a :class:`LeaveSet` for
    every ``k <= K`` (``K`` the largest whose set collects at most ``incumbent``).

    Notes
    -----
    :math:`O(n \\log n)` for the order, plus, in BC-CSP, one pass over the cover lists.
    """
    nodes = list(data.nodes)
    s, t = data.s, data.t
    stops = sorted(data.stops, key=lambda v: (float(data.sp[s, v] + data.sp[v, t]), v))
    pos = {v: i for i, v in enumerate(nodes)}
    rank = np.full(len(nodes), len(stops) + 1, dtype=np.int64)
    rank[[pos[s], pos[t]]] = 0
    covers: dict[int, list[int]] = {}
    for j, who in data.cover.items():
        for v in who:
            covers.setdefault(v, []).append(j)
    packets = data.constant
    covered: set[int] = set()
    k = 0
    for v in stops:
        if data.csp:
            new = [j for j in covers.get(v, ()) if j not in covered]
            gain = sum(data.prize(j) for j in new)
        else:
            new, gain = [], data.prize(v)
        if packets + gain > incumbent:
            break
        packets += gain
        covered.update(new)
        k += 1
        rank[pos[v]] = k
    if packets > incumbent:  # only when the incumbent is below what every route collects
        return rank, -1
    return rank, k


def most_violated(rank: np.ndarray, last: int, ea: np.ndarray, eb: np.ndarray,
                  x: np.ndarray, eps: float = 1e-4) -> int | None:
    """The ``k <= last`` whose set ``{rank <= k}`` has the smallest ``x(delta(W_k))``, if
    that is below ``2 - eps``; edges ``(ea, eb)`` (node positions) with values ``x``.

    Notes
    -----
    An edge crosses the boundary of ``W_k`` exactly for ``min(rank) <= k < max(rank)`` of
    its ends, so one difference array gives every set's cut: :math:`O(|E| + K)`.
    """
    if last < 0:
        return None
    lo = np.minimum(rank[ea], rank[eb])
    hi = np.minimum(np.maximum(rank[ea], rank[eb]), last + 1)
    on = lo <= last
    diff = np.zeros(last + 2)
    np.add.at(diff, lo[on], x[on])
    np.add.at(diff, hi[on], -x[on])
    cut = np.cumsum(diff)[:last + 1]
    k = int(np.argmin(cut))
    return k if cut[k] < 2.0 - eps else None


def leave_set(data: FormulationData, rank: np.ndarray, k: int) -> LeaveSet:
    """The :class:`LeaveSet` ``W_k`` of :func:`nested_ranks`' ranks."""
    nodes = np.asarray(data.nodes)
    return LeaveSet(frozenset(int(v) for v in nodes[rank <= k]))


def route_leaves(key: LeaveSet, route: Sequence[int]) -> bool:
    """Whether ``route`` (instance indices) visits a node outside the key's set: a route
    that does not (the incumbent itself may not) violates the row."""
    return any(int(v) not in key.inside for v in route)
