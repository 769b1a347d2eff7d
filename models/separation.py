"""Separation of generalized subtour elimination constraints from fractional solutions."""

from __future__ import annotations

import networkx as nx
import pyomo.environ as pyo

from .backend import ValueOf
from .lazy import support_graph


def fractional_gsecs(m: pyo.ConcreteModel, val: ValueOf, eps: float = 1e-4,
                     max_cuts: int = 200) -> list[tuple[frozenset[int], int]]:
    """Violated GSECs ``x(delta(S)) >= 2 y[k]`` by minimum ``s``-``k`` cuts.

    For each stop ``k`` with ``y[k] > eps`` (largest first) a maximum flow from the start
    (merged with the end when they differ) to ``k`` on the support graph gives a minimum
    cut; if its value is below ``2 y[k] - eps``, ``S``, the component of ``k`` in the
    support graph on the sink side, yields a violated cut. Stops inside a set already
    found this round are skipped.

    Notes
    -----
    One max-flow per stop: :math:`O(n)` flows on a graph with :math:`O(n^2)` edges.
    """
    data = m.dcr
    g = support_graph(m, val)
    src = data.s
    if not data.closed:
        g.add_edge(data.s, data.t, capacity=float("inf"))
    ys = sorted(((val(m.y[v]), v) for v in m.V), reverse=True)
    found: list[tuple[frozenset[int], int]] = []
    covered: set[int] = set()
    for yk, k in ys:
        if yk <= eps or len(found) >= max_cuts:
            break
        if k in covered:
            continue
        if g.degree(k) == 0:
            continue
        value, (_, sink_side) = nx.minimum_cut(g, src, k)
        if value < 2 * yk - eps:
            # Keep k's component of the sink side: dropping the others (unvisited nodes
            # among them) never lowers the violation, and a small S gives a sparse row.
            inside = g.subgraph(sink_side - {data.s, data.t})
            subset = frozenset(nx.node_connected_component(inside, k))
            found.append((subset, k))
            covered |= subset
    return found
