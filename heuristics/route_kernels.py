"""Compiled (numba) dense route helpers of Yang's covering algorithm.

Route length, the cheapest insertion position of every candidate (an O(k) scan each) and a
full first-improvement 2-opt, on an int64 route array ``route[:k]`` and a dense distance
matrix. The ILS and the local search of ``--improve``, MARL and the exact cut loop use the
granular kernels of :mod:`.granular_kernels` instead.
"""

from __future__ import annotations

import numpy as np

from dcr_opt.compiled import jit

EPS = 1e-9


@jit
def route_len(route, k, dist):
    total = 0.0
    for i in range(k - 1):
        total += dist[route[i], route[i + 1]]
    return total


@jit
def two_opt(route, k, dist):
    """First-improvement 2-opt (endpoints fixed) until no reversal shortens the route."""
    improved = True
    changed = False
    while improved:
        improved = False
        for i in range(k - 3):
            a, b = route[i], route[i + 1]
            dab = dist[a, b]
            for j in range(i + 2, k - 1):
                c, d = route[j], route[j + 1]
                if dist[a, c] + dist[b, d] - dab - dist[c, d] < -EPS:
                    lo, hi = i + 1, j
                    while lo < hi:
                        route[lo], route[hi] = route[hi], route[lo]
                        lo += 1
                        hi -= 1
                    improved = True
                    changed = True
                    b = route[i + 1]
                    dab = dist[a, b]
    return changed


@jit
def cheapest_position(u, route, k, dist):
    best, pos = np.inf, -1
    for i in range(k - 1):
        a, b = route[i], route[i + 1]
        extra = dist[a, u] + dist[u, b] - dist[a, b]
        if extra < best:
            best, pos = extra, i
    return best, pos


@jit
def cheapest_positions(cand, route, k, dist):
    """:func:`cheapest_position` of every candidate: (extra lengths, positions)."""
    extra = np.empty(cand.shape[0])
    pos = np.empty(cand.shape[0], dtype=np.int64)
    for c in range(cand.shape[0]):
        extra[c], pos[c] = cheapest_position(cand[c], route, k, dist)
    return extra, pos


@jit
def insert_at(route, k, pos, u):
    """Insert ``u`` after ``route[pos]``; return the new ``k``."""
    for s in range(k, pos + 1, -1):
        route[s] = route[s - 1]
    route[pos + 1] = u
    return k + 1
