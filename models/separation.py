"""Separation of generalized subtour elimination constraints from fractional solutions, and
of their covering counterparts in BC-CSP."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pyomo.environ as pyo
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from .backend import ValueOf
from .data import FormulationData
from .improving import leave_set, most_violated, nested_ranks
from .lazy import InfeasiblePath, edge_values
from .linear import stop_value_map
from .min_cut import arc_lists, min_cut
from .settings import DEFAULT


class SupportGraph:
    """The edges with ``x[e] > eps`` as arrays over node positions ``0..N-1``.

    ``nodes`` are instance indices; ``ends`` is an ``(|E|, 2)`` array of instance indices
    and ``x`` the edges' values (:meth:`of_model` reads them from a ``lazy`` model)."""

    def __init__(self, nodes: Sequence[int], ends: np.ndarray, x: np.ndarray,
                 eps: float = 1e-6) -> None:
        self.nodes = list(nodes)
        pos = {v: i for i, v in enumerate(self.nodes)}
        keep = x > eps
        index = np.full(max(self.nodes) + 1, -1, dtype=np.int64)
        index[self.nodes] = np.arange(len(self.nodes))
        self.a = index[ends[keep, 0]]
        self.b = index[ends[keep, 1]]
        self.x = x[keep]
        self.pos = pos

    @classmethod
    def of_model(cls, m: pyo.ConcreteModel, val: ValueOf, eps: float = 1e-6) -> SupportGraph:
        ends, x = edge_values(m, val)
        return cls(m.dcr.nodes, ends, x, eps)

    def cut_value(self, inside: np.ndarray) -> float:
        """``x(delta(S))`` for the boolean node mask ``inside``."""
        return float(self.x[inside[self.a] != inside[self.b]].sum())


class _Flows:
    """Minimum cuts of a support graph between its start (with the end merged into it)
    and a set of nodes, on the exact values ``x`` (:mod:`.min_cut`)."""

    def __init__(self, g: SupportGraph, s: int, t: int) -> None:
        a, b = g.a.copy(), g.b.copy()
        a[a == t], b[b == t] = s, s  # the end merged into the start; s-t edges dropped
        keep = a != b
        self.x = g.x[keep]
        self.ptr, self.out, self.head = arc_lists(len(g.nodes), a[keep], b[keep])
        self.s = int(s)

    def sink_side(self, sink: np.ndarray, need: float) -> np.ndarray | None:
        """The sink side of a minimum cut from the start to the nodes ``sink`` (a mask),
        or ``None`` when every such cut has at least ``need``."""
        flow, reached = min_cut(self.ptr, self.out, self.head, self.x, self.s, sink,
                                float(need))
        return None if flow >= need else ~reached


def fractional_gsecs(m: pyo.ConcreteModel, val: ValueOf, eps: float = 1e-4,
                     max_cuts: int = 200) -> list[tuple[frozenset[int], int]]:
    """Violated GSECs ``x(delta(S)) >= 2 y[k]`` by minimum ``s``-``k`` cuts.

    First the connected components of the support graph that do not hold the start: each
    with a stop ``y[k] > eps`` is a violated cut (``x(delta(S)) = 0``). If there is none, for
    each stop ``k`` with ``y[k] > eps`` (largest first) a maximum flow from the start (merged
    with the end when they differ) to ``k`` on the support graph gives a minimum cut; if its
    value, recomputed from the exact values, is below ``2 y[k] - eps``, ``S``, the component
    of ``k`` in the support graph on the sink side, is a violated cut. A set found for
    several stops is returned once (for the first, largest ``y[k]``). Every stop gets its
    own flow even when a set found earlier in the round already violates its GSEC: the
    other sets it finds make fewer, cheaper rounds (skipping such stops tripled the LP
    solves of the priced root on u159-gen1, 426 against 120).

    Notes
    -----
    One max-flow (:func:`.min_cut.min_cut`, compiled) per stop on the support graph,
    whose edges are few (about ``n`` at an LP vertex): :math:`O(n)` flows of
    :math:`O(n m^2)` each at worst, usually a few dozen breadth-first searches; a flow
    stops as soon as it reaches ``2 y[k] - eps``.
    """
    return gsecs_of(SupportGraph.of_model(m, val), m.dcr, stop_value_map(m, val), eps,
                    max_cuts)


def gsecs_of(g: SupportGraph, data: FormulationData, y: Mapping[int, float],
             eps: float = 1e-4, max_cuts: int = 200) -> list[tuple[frozenset[int], int]]:
    """:func:`fractional_gsecs` on a support graph and the stops' values ``y``."""
    ys = sorted(((yk, k) for k, yk in y.items() if yk > eps), reverse=True)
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
    flows = _Flows(g, s, t)
    n = len(g.nodes)
    sink = np.zeros(n, dtype=bool)
    touched = np.zeros(n, dtype=bool)
    touched[g.a] = touched[g.b] = True
    names = np.asarray(g.nodes)
    seen: set[frozenset[int]] = set()
    for yk, k in ys:
        if len(found) >= max_cuts:
            break
        kp = g.pos[k]
        if not touched[kp]:
            continue
        sink[kp] = True
        side = flows.sink_side(sink, 2 * yk - eps)
        sink[kp] = False
        if side is None:
            continue
        side &= inner & (label == label[kp])  # k's component of the sink side: a sparser row
        if g.cut_value(side) < 2 * yk - eps:
            subset = frozenset(names[side].tolist())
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
    One max-flow per candidate sensor on the support graph, to the stops of ``C(j)`` as
    one sink (:func:`.min_cut.min_cut`), as in :func:`fractional_gsecs`.
    """
    data = m.dcr
    if not data.csp or not hasattr(m, "z"):
        return []
    y = stop_value_map(m, val)
    z = {j: val(m.z[j]) for j in m.J}
    return cover_cuts_of(lambda: SupportGraph.of_model(m, val), data, y, z, eps, max_cuts)


def cover_cuts_of(graph: Callable[[], SupportGraph], data: FormulationData,
                  y: Mapping[int, float], z: Mapping[int, float], eps: float = 1e-4,
                  max_cuts: int = 200) -> list[tuple[frozenset[int], int, bool]]:
    """:func:`fractional_cover_cuts` on the stops' values ``y`` and the sensors' ``z``;
    ``graph()`` builds the support graph (only when some sensor is a candidate)."""
    cands = []
    for j, zj in z.items():
        gain = zj - max(y[k] for k in data.cover[j])
        if zj > eps and gain > eps:
            cands.append((gain, zj, j))
    if not cands:
        return []
    cands.sort(reverse=True)
    g = graph()
    n = len(g.nodes)
    s, t = g.pos[data.s], g.pos[data.t]
    flows = _Flows(g, s, t)
    inner = np.ones(n, dtype=bool)
    inner[[s, t]] = False
    found: list[tuple[frozenset[int], int, bool]] = []
    seen: set[frozenset[int]] = set()
    for _, zj, j in cands:
        if len(found) >= max_cuts:
            break
        sink = np.zeros(n, dtype=bool)
        sink[[g.pos[k] for k in data.cover[j]]] = True
        side = flows.sink_side(sink, 2 * zj - eps)
        if side is None:
            continue
        side &= inner
        if g.cut_value(side) < 2 * zj - eps:
            subset = frozenset(g.nodes[i] for i in np.flatnonzero(side))
            if subset not in seen:
                seen.add(subset)
                found.append((subset, j, True))
    return found


def fractional_path_cuts(m: pyo.ConcreteModel, val: ValueOf, eps: float = 1e-2,
                         max_cuts: int = 50, max_steps: int = 20_000
                         ) -> list[tuple[InfeasiblePath]]:
    """Violated infeasible-path inequalities ``x(P) <= y(P) - y[v1] - y[vk]``.

    ``P = (v1, ..., vk)`` is a simple path of stops that no route within the budget
    contains: ``d(s, v1) + len(P) + d(vk, t)`` exceeds the budget (:attr:`.cap`) in both
    directions, with shortest-path distances from the start and to the end. The left side
    sums ``P``'s edges, the right side the visits of its inner stops (see
    :func:`.lazy.add_path_cut` for why every route satisfies it). Found by depth-first
    search along the support graph's edges between stops from every stop with ``y > eps``:
    extending a path at its end ``u`` by the edge ``uw`` changes its violation by
    ``x[uw] - y[u] <= 0`` (the logical rows), so a branch stops when its violation falls to
    ``eps`` and a path is reported as soon as it is infeasible (every extension of an
    infeasible path is infeasible and no more violated). So on values that satisfy the
    logical rows the most violated path is found (unless ``max_steps`` ends the search);
    on values that do not (``scip`` keeps those rows out of its first LP), some violated
    paths may be missed, and every path returned is still violated. The ``max_cuts`` most
    violated paths (shortest first among equals) are returned, each once, as
    ``(InfeasiblePath,)`` keys for :func:`.lazy.add_cut`.

    Notes
    -----
    At most ``max_steps`` path extensions in all (a support graph at an LP vertex has about
    ``n`` edges, so few are needed); extending a path of ``k`` stops costs :math:`O(k)`.

    References
    ----------
    Infeasible-path (path) inequalities for the orienteering problem: M. Fischetti,
    J. J. Salazar-Gonzalez and P. Toth, *Solving the orienteering problem through
    branch-and-cut*, INFORMS Journal on Computing 10 (1998) 133-148.
    """
    return path_cuts_of(SupportGraph.of_model(m, val, eps), m.dcr, stop_value_map(m, val),
                        eps, max_cuts, max_steps)


def path_cuts_of(g: SupportGraph, data: FormulationData, y: Mapping[int, float],
                 eps: float = 1e-2, max_cuts: int = 50, max_steps: int = 20000
                 ) -> list[tuple[InfeasiblePath]]:
    """:func:`fractional_path_cuts` on a support graph and the stops' values ``y``."""
    d, sp, cap, s, t = data.instance.dist, data.sp, data.cap, data.s, data.t
    adj: dict[int, list[tuple[int, float]]] = {v: [] for v in y}
    for a, b, xe in zip(g.a, g.b, g.x, strict=True):
        i, j = g.nodes[a], g.nodes[b]
        if i in adj and j in adj:  # an edge between stops
            adj[i].append((j, float(xe)))
            adj[j].append((i, float(xe)))
    found: dict[tuple[int, ...], float] = {}
    steps = 0
    for v1 in sorted((v for v in y if y[v] > eps), key=lambda v: (-y[v], v)):
        stack = [((v1,), 0.0, 0.0)]  # (path, length, violation so far)
        while stack and steps < max_steps:
            path, length, viol = stack.pop()
            u = path[-1]
            for w, xe in adj[u]:
                if w in path:
                    continue
                steps += 1
                gain = viol + xe - (y[u] if len(path) > 1 else 0.0)
                if gain <= eps:
                    continue
                ext, long = (*path, w), length + float(d[u, w])
                if min(sp[s, v1] + long + sp[w, t], sp[s, w] + long + sp[v1, t]) > cap:
                    key = ext if ext[0] < ext[-1] else ext[::-1]
                    found[key] = max(found.get(key, 0.0), gain)
                else:
                    stack.append((ext, long, gain))
    best = sorted(found.items(), key=lambda kv: (-kv[1], len(kv[0]), kv[0]))[:max_cuts]
    return [(InfeasiblePath(p),) for p, _ in best]


def separate_lazy(m: pyo.ConcreteModel, val: ValueOf) -> list[tuple]:
    """``lazy``'s fractional separation: GSECs and (BC-CSP) covering cuts; when none is
    violated, infeasible-path inequalities (with the model's ``settings.path_cuts``)."""
    cuts = [*fractional_gsecs(m, val), *fractional_cover_cuts(m, val)]
    if cuts or not getattr(m, "dcr_settings", DEFAULT).path_cuts:
        return cuts
    return fractional_path_cuts(m, val)


def fractional_leave_rows(m: pyo.ConcreteModel, val: ValueOf, incumbent: int
                          ) -> list[tuple]:
    """The most violated row of a set every route better than ``incumbent`` packets leaves
    (:mod:`.improving`) at ``val``: ``[(LeaveSet,)]``, or ``[]`` when none is violated.
    Only a model that may hold just the routes better than the incumbent takes it.

    Notes
    -----
    The nested sets are ranked once per incumbent value (kept on the model); each call is
    :math:`O(|E|)` (:func:`.improving.most_violated`).
    """
    data: FormulationData = m.dcr
    cached = getattr(m, "leave_ranks", None)
    if cached is None or cached[0] != incumbent:
        m.leave_ranks = cached = (incumbent, *nested_ranks(data, incumbent))
    _, rank, last = cached
    if last < 0:
        return []
    g = SupportGraph.of_model(m, val, eps=0.0)  # an edge at 0 crosses no cut's value
    k = most_violated(rank, last, g.a, g.b, g.x)
    return [] if k is None else [(leave_set(data, rank, k),)]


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
