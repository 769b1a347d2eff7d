"""The compiled minimum cuts behind the separation (``models/min_cut.py``), against networkx."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from dcr_opt.models.min_cut import arc_lists, min_cut


def _random_graph(rng, n, density):
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < density]
    a = np.array([i for i, _ in pairs], dtype=np.int64)
    b = np.array([j for _, j in pairs], dtype=np.int64)
    # LP-like values: many halves and thirds, some arbitrary
    x = rng.choice([1 / 3, 1 / 2, 2 / 3, 1.0, 1e-3], size=len(pairs))
    x = np.where(rng.random(len(pairs)) < 0.3, rng.random(len(pairs)), x)
    return a, b, x


def _networkx_cut(n, a, b, x, source, sinks):
    g = nx.DiGraph()
    g.add_nodes_from(range(n + 1))
    for u, v, c in zip(a, b, x, strict=True):
        for p, q in ((u, v), (v, u)):
            w = g.get_edge_data(p, q, {"capacity": 0.0})["capacity"]
            g.add_edge(p, q, capacity=w + c)
    for k in sinks:
        g.add_edge(int(k), n, capacity=1e9)
    value, _ = nx.minimum_cut(g, source, n)
    return value


@pytest.mark.parametrize("seed", range(25))
def test_min_cut_value_and_side_match_networkx(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 12))
    a, b, x = _random_graph(rng, n, float(rng.uniform(0.2, 0.9)))
    ptr, out, head = arc_lists(n, a, b)
    sinks = rng.choice(np.arange(1, n), size=int(rng.integers(1, min(3, n - 1) + 1)),
                       replace=False)
    sink = np.zeros(n, dtype=bool)
    sink[sinks] = True
    expected = _networkx_cut(n, a, b, x, 0, sinks)
    flow, reached = min_cut(ptr, out, head, x, 0, sink, np.inf)
    assert flow == pytest.approx(expected, abs=1e-9)
    # the reached nodes are a cut of that value: the start inside, every sink outside
    assert reached[0] and not reached[sinks].any()
    crossing = reached[a] != reached[b]
    assert x[crossing].sum() == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("seed", range(10))
def test_min_cut_stops_at_need_and_only_then(seed):
    rng = np.random.default_rng(100 + seed)
    n = 9
    a, b, x = _random_graph(rng, n, 0.6)
    ptr, out, head = arc_lists(n, a, b)
    sink = np.zeros(n, dtype=bool)
    sink[n - 1] = True
    best = _networkx_cut(n, a, b, x, 0, [n - 1])
    # a need below the max flow: the flow stops at or above it (no cut is below it)
    flow, _ = min_cut(ptr, out, head, x, 0, sink, best / 2)
    assert best / 2 <= flow <= best + 1e-9
    # a need above the max flow: the flow is the minimum cut's value
    flow, reached = min_cut(ptr, out, head, x, 0, sink, best + 0.5)
    assert flow == pytest.approx(best, abs=1e-9)
    assert x[reached[a] != reached[b]].sum() == pytest.approx(best, abs=1e-9)


def test_a_sink_cut_off_from_the_start_has_flow_zero():
    a = np.array([0, 2], dtype=np.int64)
    b = np.array([1, 3], dtype=np.int64)
    ptr, out, head = arc_lists(4, a, b)
    sink = np.array([False, False, False, True])
    flow, reached = min_cut(ptr, out, head, np.array([0.7, 0.9]), 0, sink, 2.0)
    assert flow == 0.0
    assert reached.tolist() == [True, True, False, False]
