"""Separation of generalized subtour elimination constraints from fractional solutions, and
of their covering counterparts in BC-CSP."""

from __future__ import annotations

import numpy as np
import pyomo.environ as pyo
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components, maximum_flow

from .backend import ValueOf

#: Capacities are scaled to integers for scipy's max-flow (it takes integer capacities);
#: every cut it suggests is then checked on the exact values, so the scale only decides
#: which sets are tried, never whether a cut is violated.
FLOW_SCALE = 1e6


class SupportGraph:
    """The edges with ``x[e] > eps`` as arrays over node positions ``0..N-1``."""

    def __init__(self, m: pyo.ConcreteModel, val: ValueOf, eps: float = 1e-6) -> None:
        data = m.dcr
        self.nodes = list(data.nodes)
        pos = {v: i for i, v in enumerate(self.nodes)}
        edges = [(pos[a], pos[b], x) for (a, b) in m.E if (x := val(m.x[a, b])) > eps]
        self.a = np.array([e[0] for e in edges], dtype=np.int64)
        self.b = np.array([e[1] for e in edges], dtype=np.int64)
        self.x = np.array([e[2] for e in edges], dtype=float)
        self.pos = pos

    def matrix(self, weights: np.ndarray, dtype: type) -> csr_matrix:
        n = len(self.nodes)
        rows = np.concatenate([self.a, self.b])
        cols = np.concatenate([self.b, self.a])
        return csr_matrix((np.concatenate([weights, weights]).astype(dtype), (rows, cols)),
                          shape=(n, n))

    def cut_value(self, inside: np.ndarray) -> float:
        """``x(delta(S))`` for the boolean node mask ``inside``."""
        return float(self.x[inside[self.a] != inside[self.b]].sum())


def _sink_side(caps: csr_matrix, source: int, sink: int) -> np.ndarray:
    """Boolean mask of the sink side of a minimum ``source``-``sink`` cut."""
    flow = maximum_flow(caps, source, sink, method="dinic").flow
    residual = (caps - flow).tocsr()
    residual.data[residual.data < 0] = 0
    residual.eliminate_zeros()
    reach = breadth_first_order(residual, source, directed=True, return_predecessors=False)
    mask = np.ones(caps.shape[0], dtype=bool)
    mask[reach] = False
    return mask


def fractional_gsecs(m: pyo.ConcreteModel, val: ValueOf, eps: float = 1e-4,
                     max_cuts: int = 200) -> list[tuple[frozenset[int], int]]:
    """Violated GSECs ``x(delta(S)) >= 2 y[k]`` by minimum ``s``-``k`` cuts.

    First the connected components of the support graph that do not hold the start: each
    with a stop ``y[k] > eps`` is a violated cut (``x(delta(S)) = 0``). If there is none, for
    each stop ``k`` with ``y[k] > eps`` (largest first) a maximum flow from the start (merged
    with the end when they differ) to ``k`` on the support graph gives a minimum cut; if its
    value, recomputed from the exact values, is below ``2 y[k] - eps``, ``S``, the component
    of ``k`` in the support graph on the sink side, is a violated cut. A set found for
    several stops is returned once (for the first, largest ``y[k]``).

    Notes
    -----
    One max-flow (Dinic, scipy) per stop on the support graph, whose edges are few
    (about ``n`` at an LP vertex): :math:`O(n)` flows of :math:`O(n^2 \\sqrt{n})` each at
    worst, usually far less.
    """
    data = m.dcr
    g = SupportGraph(m, val)
    ys = sorted(((val(m.y[v]), v) for v in m.V), reverse=True)
    ys = [(yk, k) for yk, k in ys if yk > eps]
    if not ys:
        return []
    s, t = g.pos[data.s], g.pos[data.t]
    inner = np.ones(len(g.nodes), dtype=bool)
    inner[[s, t]] = False
    keep = inner[g.a] & inner[g.b]
    _, label = connected_components(_restricted(g, keep), directed=False)
    found = _component_cuts(g, ys, label, s, t, max_cuts)
    if found:
        return found
    caps = g.matrix(np.maximum(1, np.round(g.x * FLOW_SCALE)), np.int32)
    if not data.closed:  # merge the end into the start
        caps = caps + csr_matrix((np.array([2 ** 30, 2 ** 30], dtype=np.int32),
                                  ([s, t], [t, s])), shape=caps.shape)
    seen: set[frozenset[int]] = set()
    for yk, k in ys:
        if len(found) >= max_cuts:
            break
        kp = g.pos[k]
        if not (np.any(g.a == kp) or np.any(g.b == kp)):
            continue
        side = _sink_side(caps, s, kp) & inner
        side &= label == label[kp]  # k's component of the sink side: a sparser row
        if g.cut_value(side) < 2 * yk - eps:
            subset = frozenset(g.nodes[i] for i in np.flatnonzero(side))
            if subset not in seen:
                seen.add(subset)
                found.append((subset, k))
    return found


def fractional_cover_cuts(m: pyo.ConcreteModel, val: ValueOf, eps: float = 1e-4,
                          max_cuts: int = 200) -> list[tuple[frozenset[int], int, bool]]:
    """BC-CSP: violated covering cuts ``x(delta(S)) >= 2 z[j]``, ``S`` holding every stop that
    covers sensor ``j`` and neither the start nor the end.

    A route that covers ``j`` visits a stop of ``C(j)`` (the stops within ``Tr``), so it
    crosses the boundary of any such ``S`` twice. The GSECs only ask ``2 y[k]`` of one stop
    ``k``; an LP that covers ``j`` with several stops at ``y = 0.2`` each satisfies those
    and not this. A sensor is tried when ``z[j]`` exceeds every ``y[k]``, ``k`` in ``C(j)``
    (otherwise a GSEC of that ``k`` is at least as strong): a maximum flow from the start
    (merged with the end) to ``C(j)``, merged into one sink, gives the minimum such ``S``;
    it is a cut when its value, recomputed exactly, is below ``2 z[j] - eps``. Returned as
    ``(S, j, True)`` for :func:`.lazy.add_gsec`.

    Notes
    -----
    One max-flow per candidate sensor on the support graph plus one sink, as in
    :func:`fractional_gsecs`.
    """
    data = m.dcr
    if not data.csp or not hasattr(m, "z"):
        return []
    cands = []
    for j in m.J:
        zj = val(m.z[j])
        gain = zj - max(val(m.y[k]) for k in data.cover[j])
        if zj > eps and gain > eps:
            cands.append((gain, zj, j))
    if not cands:
        return []
    cands.sort(reverse=True)
    g = SupportGraph(m, val)
    n = len(g.nodes)
    s, t = g.pos[data.s], g.pos[data.t]
    base = g.matrix(np.maximum(1, np.round(g.x * FLOW_SCALE)), np.int32).tocoo()
    rows, cols, caps = [base.row], [base.col], [base.data]
    if not data.closed:  # merge the end into the start
        rows.append(np.array([s, t])), cols.append(np.array([t, s]))
        caps.append(np.array([2 ** 30, 2 ** 30], dtype=np.int32))
    inner = np.ones(n + 1, dtype=bool)
    inner[[s, t, n]] = False
    found: list[tuple[frozenset[int], int, bool]] = []
    seen: set[frozenset[int]] = set()
    for _, zj, j in cands:
        if len(found) >= max_cuts:
            break
        members = np.array([g.pos[k] for k in data.cover[j]], dtype=np.int64)
        sink = np.full(members.size, n, dtype=np.int64)
        big = np.full(members.size, 2 ** 30, dtype=np.int32)
        mat = csr_matrix((np.concatenate([*caps, big, big]),
                          (np.concatenate([*rows, members, sink]),
                           np.concatenate([*cols, sink, members]))), shape=(n + 1, n + 1))
        side = (_sink_side(mat, s, n) & inner)[:n]
        if g.cut_value(side) < 2 * zj - eps:
            subset = frozenset(g.nodes[i] for i in np.flatnonzero(side))
            if subset not in seen:
                seen.add(subset)
                found.append((subset, j, True))
    return found


def separate_lazy(m: pyo.ConcreteModel, val: ValueOf) -> list[tuple]:
    """``lazy``'s fractional separation: GSECs, then (BC-CSP) covering cuts."""
    return [*fractional_gsecs(m, val), *fractional_cover_cuts(m, val)]


def _restricted(g: SupportGraph, keep: np.ndarray) -> csr_matrix:
    """The support graph on the edges ``keep`` (as a symmetric 0/1 matrix)."""
    n = len(g.nodes)
    a, b = g.a[keep], g.b[keep]
    return csr_matrix((np.ones(2 * len(a)), (np.concatenate([a, b]), np.concatenate([b, a]))),
                      shape=(n, n))


def _component_cuts(g: SupportGraph, ys: list[tuple[float, int]], label: np.ndarray, s: int,
                    t: int, max_cuts: int) -> list[tuple[frozenset[int], int]]:
    """Components of the sensors' support graph that no edge joins to the start or end."""
    touches = np.zeros(label.max() + 1, dtype=bool)
    for end in (s, t):
        touches[label[g.b[g.a == end]]] = True
        touches[label[g.a[g.b == end]]] = True
    found, seen = [], set()
    for yk, k in ys:
        c = label[g.pos[k]]
        if touches[c] or c in seen or len(found) >= max_cuts:
            continue
        seen.add(c)
        side = label == c
        side[[s, t]] = False
        if g.cut_value(side) < 2 * yk - 1e-9:
            found.append((frozenset(g.nodes[i] for i in np.flatnonzero(side)), k))
    return found
