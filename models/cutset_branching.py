"""Cut-set branching for ``lazy`` (BC-TSP): visit a set of stops, or leave it alone.

Every route crosses the boundary of a set ``S`` of stops (holding neither the start nor
the end) an even number of times, so ``x(delta(S)) = 0`` or ``x(delta(S)) >= 2``. An LP
solution of a clustered instance often crosses the boundary of a far cluster with
``0 < x(delta(S)) < 2``: it pays a fraction of the trip there and collects a like
fraction of every stop of the cluster. Branching on one stop leaves that trade to the stop's
neighbours; branching on the disjunction settles it for the whole set at once. By the
degree rows, ``x(delta(S)) = 2 y(S) - 2 x(E(S))``, so the two children are

- ``y(S) <= 0`` (the route leaves ``S`` alone), and
- ``y(S) - x(E(S)) >= 1`` (the route enters ``S`` and pays the trip in full).

The sets tried are fixed by the instance: the stops farthest from the start and end
(``d(s, v) + d(v, t)``, every prefix of that order) and the clusters of single-linkage
clustering of the stops (the components of the minimum spanning tree without its edges
above a threshold, every threshold). The set branched on has a fractional crossing and
the most LP prize at stake, ``sum p_i y_i`` over ``S`` times the crossing's distance to
``{0, 2}``. ``docs/benchmarks.md`` has what it bought.

References
----------
Branching on the crossing of a set is known from vehicle routing: P. Augerat et al.,
*Computational results with a branch and cut code for the capacitated vehicle routing
problem*, research report (1995); J. Lysgaard, A. N. Letchford and R. W. Eglese, *A new
branch-and-cut algorithm for the capacitated vehicle routing problem*, Mathematical
Programming 100 (2004) 423-445.
"""

from __future__ import annotations

import numpy as np
import pyomo.environ as pyo
from scipy.sparse.csgraph import minimum_spanning_tree

from .backend import Condition, ValueOf
from .data import FormulationData
from .lazy import edge_masks, edge_values, unfixed
from .linear import stop_values
from .settings import DEFAULT

#: A crossing within this distance of 0 or 2 counts as settled.
SETTLED = 0.05


class CutsetCandidates:
    """The candidate sets of one model as a membership matrix over node indices."""

    def __init__(self, m: pyo.ConcreteModel) -> None:
        data: FormulationData = m.dcr
        self.sets = candidate_sets(data)
        size = max(data.nodes) + 1  # a stop may have no edge left (the priced root)
        self.member = np.zeros((len(self.sets), size), dtype=bool)
        for r, subset in enumerate(self.sets):
            self.member[r, sorted(subset)] = True
        self.prize = np.zeros(size)
        for v in data.stops:
            self.prize[v] = data.prize(v)


def candidate_sets(data: FormulationData) -> list[frozenset[int]]:
    """The far sets and single-linkage clusters of the stops, each once, in that order;
    sets of one stop and the set of every stop are left out.

    Notes
    -----
    :math:`O(n^2)` for the minimum spanning tree of ``n`` stops and :math:`O(n^2)` for the
    sets themselves (``2n`` sets of up to ``n`` stops).
    """
    stops = np.array(data.stops, dtype=np.int64)
    if stops.size < 3:
        return []
    via = data.sp[data.s, stops] + data.sp[stops, data.t]
    order = stops[np.argsort(-via, kind="stable")]
    found = [order[:k] for k in range(2, stops.size)]
    d = np.asarray(data.sp[np.ix_(stops, stops)], dtype=float)
    # minimum_spanning_tree reads 0 as "no edge": co-located stops get a tiny length
    d = np.where(d > 0, d, 1e-9)
    np.fill_diagonal(d, 0)
    tree = minimum_spanning_tree(d).tocoo()
    parent = list(range(stops.size))
    members = {i: [i] for i in range(stops.size)}

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for k in np.argsort(tree.data, kind="stable"):
        a, b = root(int(tree.row[k])), root(int(tree.col[k]))
        if a != b:
            parent[b] = a
            members[a] += members.pop(b)
            if len(members[a]) < stops.size:
                found.append(stops[members[a]])
    out, seen = [], set()
    for subset in found:
        key = frozenset(int(v) for v in subset)
        if key not in seen:
            seen.add(key)
            out.append(key)
    return out


def choose_cutset(m: pyo.ConcreteModel, val: ValueOf) -> frozenset[int] | None:
    """The candidate set to branch on at the values ``val``, or ``None`` when every
    candidate's crossing is settled (within :data:`SETTLED` of 0, or at least 2 minus it).

    Notes
    -----
    Two products of the candidates' membership matrix: :math:`O(c (n + e))` for ``c``
    candidates, ``n`` stops and ``e`` edges in the LP's support.
    """
    data: FormulationData = m.dcr
    if not getattr(m, "dcr_settings", DEFAULT).cutset_branching or data.csp:
        return None
    cands = getattr(m, "cutset_candidates", None)
    if cands is None:
        cands = m.cutset_candidates = CutsetCandidates(m)
    if not cands.sets:
        return None
    ends, x = edge_values(m, val)
    keep = x > 1e-9
    inside = cands.member
    cross = (inside[:, ends[keep, 0]] != inside[:, ends[keep, 1]]) @ x[keep]
    y = np.zeros(inside.shape[1])
    stops, ys = stop_values(m, val)
    y[stops] = ys
    stake = (inside @ (cands.prize * y)) * np.minimum(cross, 2 - cross)
    open_ = (cross > SETTLED) & (cross < 2 - SETTLED)
    if not open_.any():
        return None
    score = np.where(open_, stake, -np.inf)
    best = int(np.argmax(score))
    return cands.sets[best] if stake[best] > 0 else None


def branch(m: pyo.ConcreteModel, val: ValueOf) -> tuple[list[Condition], ...] | None:
    """The two children of cut-set branching at ``val`` (see the module docstring), or
    ``None`` when :func:`choose_cutset` finds no set to branch on."""
    subset = choose_cutset(m, val)
    return None if subset is None else cutset_children(m, subset)


def cutset_children(m: pyo.ConcreteModel, subset: frozenset[int]
                    ) -> tuple[list[Condition], list[Condition]]:
    """``([y(S) <= 0], [y(S) - x(E(S)) >= 1])`` for the set ``S`` of stops; edges fixed to
    0 are left out."""
    _, inner = edge_masks(m, subset)
    ys = tuple((1.0, m.y[v]) for v in sorted(subset))
    leave = Condition(ys, None, 0.0)
    enter = Condition(ys + tuple((-1.0, m.x[e]) for e in unfixed(m, inner)), 1.0, None)
    return [leave], [enter]
