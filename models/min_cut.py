"""Minimum cuts on the support graph of an LP solution, compiled (numba): the max-flows
behind the fractional GSEC and covering-cut separation (:mod:`.separation`).

The support graph is undirected with real capacities ``x[e]``. Each edge ``e = {a, b}``
is the pair of arcs ``2e`` (``a -> b``) and ``2e + 1`` (``b -> a``), each the other's
reverse, both starting with capacity ``x[e]``: pushing ``d`` along one takes ``d`` from its
residual capacity and gives ``d`` to its reverse's, which is the undirected edge's flow.

The kernels take plain arrays, so that one call costs microseconds and a separation
round of a hundred flows no more than the LP it cuts (scipy's ``maximum_flow`` spends its
time building and differencing sparse matrices, and needs integer capacities).
"""

from __future__ import annotations

import numpy as np

from dcr_opt.compiled import compile_notice, jit

#: A residual capacity at or below this is saturated. Every cut a flow suggests is checked
#: again on the exact values, so the tolerance only decides which sets are tried.
RESIDUAL_TOL = 1e-9


@jit
def arc_lists(n: int, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                             np.ndarray]:
    """The arcs out of each node as CSR: ``out[ptr[u]:ptr[u + 1]]`` are the arcs leaving
    ``u``, and ``head[arc]`` is where an arc goes. Edge ``e`` is arcs ``2e`` and ``2e + 1``.

    Notes
    -----
    :math:`O(n + m)` for ``m`` edges.
    """
    m = a.size
    ptr = np.zeros(n + 1, dtype=np.int64)
    for e in range(m):
        ptr[a[e] + 1] += 1
        ptr[b[e] + 1] += 1
    for u in range(n):
        ptr[u + 1] += ptr[u]
    fill = ptr[:-1].copy()
    out = np.empty(2 * m, dtype=np.int64)
    head = np.empty(2 * m, dtype=np.int64)
    for e in range(m):
        out[fill[a[e]]] = 2 * e
        fill[a[e]] += 1
        head[2 * e] = b[e]
        out[fill[b[e]]] = 2 * e + 1
        fill[b[e]] += 1
        head[2 * e + 1] = a[e]
    return ptr, out, head


@jit
def min_cut(ptr: np.ndarray, out: np.ndarray, head: np.ndarray, x: np.ndarray, source: int,
            sink: np.ndarray, need: float) -> tuple[float, np.ndarray]:
    """A maximum flow from ``source`` to the nodes with ``sink[v]`` (one merged sink), by
    shortest augmenting paths (Edmonds-Karp), stopped as soon as it reaches ``need``.

    Returns the flow value and the nodes reachable from ``source`` in the residual graph.
    When the flow is below ``need`` the search ended without a path, so those nodes are
    the source side of a minimum cut, whose value is the flow. Otherwise every cut has at
    least ``need`` and the mask means nothing.

    Notes
    -----
    Each augmentation is a breadth-first search, :math:`O(n + m)`; Edmonds-Karp needs at
    most :math:`O(nm)` of them whatever the capacities. On a support graph the flow is at
    most the sink's degree in ``x`` (2 for a stop), reached in a few dozen paths.

    References
    ----------
    J. Edmonds and R. M. Karp, Theoretical improvements in algorithmic efficiency for
    network flow problems, *Journal of the ACM* 19 (1972) 248-264.
    """
    n = ptr.size - 1
    cap = np.empty(2 * x.size, dtype=np.float64)
    for e in range(x.size):
        cap[2 * e] = x[e]
        cap[2 * e + 1] = x[e]
    via = np.empty(n, dtype=np.int64)  # the arc a node was reached by
    queue = np.empty(n, dtype=np.int64)
    reached = np.zeros(n, dtype=np.bool_)
    flow = 0.0
    while True:
        reached[:] = False
        reached[source] = True
        queue[0] = source
        lo, hi, end = 0, 1, -1
        while lo < hi and end < 0:
            u = queue[lo]
            lo += 1
            for i in range(ptr[u], ptr[u + 1]):
                arc = out[i]
                v = head[arc]
                if not reached[v] and cap[arc] > RESIDUAL_TOL:
                    reached[v] = True
                    via[v] = arc
                    if sink[v]:
                        end = v
                        break
                    queue[hi] = v
                    hi += 1
        if end < 0:
            return flow, reached
        push = np.inf
        v = end
        while v != source:
            arc = via[v]
            push = min(push, cap[arc])
            v = head[arc ^ 1]
        v = end
        while v != source:
            arc = via[v]
            cap[arc] -= push
            cap[arc ^ 1] += push
            v = head[arc ^ 1]
        flow += push
        if flow >= need:
            return flow, reached


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernels, off any run's clock."""
    a, b = np.array([0, 1], dtype=np.int64), np.array([1, 2], dtype=np.int64)
    with compile_notice("min-cut"):
        ptr, out, head = arc_lists(3, a, b)
        sink = np.array([False, False, True])
        min_cut(ptr, out, head, np.array([1.0, 0.5]), 0, sink, 2.0)
