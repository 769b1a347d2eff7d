"""The ruins of an ``ils`` iteration (:func:`.ils_loop.ils_chunk`): removals (a random
segment, random stops, the stops nearest a random stop), over-fills (random nodes, or a
node and its neighbours, inserted beyond the budget, then dropped back to it), and the
region swap, which removes the stops around one stop and over-fills around a node that
is not a stop, so that one move trades one part of the field for another."""

from __future__ import annotations

import numpy as np

from dcr_opt.compiled import jit

from .insertion import drop_to, insertion
from .layout import (
    NO,
    RUIN_OVERFILL,
    RUIN_RANDOM,
    RUIN_SEGMENT,
    RUIN_SHARE_MIN,
    RUIN_SHARE_SPREAD,
    RUIN_SPATIAL,
    RUIN_SWAP,
    YES,
    ZERO,
    K,
)
from .moves import improve
from .state import flush, insert, remove


@jit
def remove_near(D, st, c, size, use_tabu):
    """Remove stop ``c`` and the stops nearest to it, ``size`` at most; with ``use_tabu``
    they may not return in this iteration. Returns how many were removed."""
    removed = 0
    for a in range(-1, D.near.shape[1]):
        if removed >= size:
            break
        v = c if a < 0 else D.near[c, a]
        if st.pos[v] < 1:
            continue
        remove(D, st, st.pos[v])
        st.blocked[v] = use_tabu
        removed += 1
    return removed


@jit
def free_nodes(D, st, free):
    """Write the candidates that are neither stops nor blocked and would add packets to
    ``free``; returns how many."""
    nf = 0
    for u in D.cand:
        if not st.inroute[u] and not st.blocked[u] and st.gain[u] > 0.0:
            free[nf] = u
            nf += 1
    return nf


@jit
def gather_near(D, st, c, size, free):
    """Write ``c`` and its nearest candidates that are neither stops nor blocked to
    ``free``, ``size`` at most; returns how many."""
    free[0] = c
    got = 1
    for a in range(D.near.shape[1]):
        if got >= size:
            break
        u = D.near[c, a]
        if D.is_cand[u] and not st.inroute[u] and not st.blocked[u]:
            free[got] = u
            got += 1
    return got


@jit
def removal_size(m, ruin_max):
    """A removal's size on a route of ``m`` stops: ``1 + U{0, ..., ceil(share * m) - 1}``,
    ``share = RUIN_SHARE_MIN + RUIN_SHARE_SPREAD * U(0, 1)``, at most ``ruin_max`` (two
    draws of the generator, the share first)."""
    share = RUIN_SHARE_MIN + RUIN_SHARE_SPREAD * np.random.random()
    return min(1 + np.random.randint(0, max(1, int(np.ceil(share * max(m, 1))))), ruin_max)


@jit
def ruin(D, st, cap, tabu, ruin_max, kind):
    """Ruin ``kind`` (:data:`.layout.RUIN_SEGMENT` ...) of the state's route, at random
    (see :func:`.ils_loop.ils_chunk`)."""
    if kind == RUIN_SWAP:
        region_swap(D, st, cap, ruin_max)
        return
    r = st.route
    m = st.meta[K] - 2
    use_tabu = np.random.random() < tabu
    size = removal_size(m, ruin_max)  # drawn for every kind, as the draws' order requires
    if kind <= RUIN_SPATIAL:
        if m <= 0:
            return
        size = min(size, m)
        if kind == RUIN_SEGMENT:  # a random segment
            first = 1 + np.random.randint(0, m - size + 1)
            for _ in range(size):
                st.blocked[remove(D, st, first)] = use_tabu
        elif kind == RUIN_RANDOM:  # random stops
            for _ in range(size):
                p = 1 + np.random.randint(0, st.meta[K] - 2)
                st.blocked[remove(D, st, p)] = use_tabu
        else:  # the stops nearest to a random stop
            remove_near(D, st, r[1 + np.random.randint(0, m)], size, use_tabu)
        return
    # over-fill with random nodes (or a random node's neighbours), then drop to the budget
    free = st.buf
    nf = free_nodes(D, st, free)
    if nf == 0:
        return
    size = min(nf, 1 + np.random.randint(0, max(1, m // 3 + 2)), ruin_max)
    if kind == RUIN_OVERFILL:
        for t in range(size):
            x = t + np.random.randint(0, nf - t)
            free[t], free[x] = free[x], free[t]
    else:
        size = gather_near(D, st, free[np.random.randint(0, nf)], size, free)
    overfill(D, st, cap, free, ZERO, size)


@jit
def region_swap(D, st, cap, ruin_max):
    """Remove a random stop and the stops nearest to it (a removal ruin's share of the
    stops, ``ruin_max`` at most; they may not return in this iteration), then over-fill
    with a random other node that is not a stop and as many of its nearest non-stops as
    were removed, and drop back to the budget (:func:`overfill`).

    A removal ruin frees budget that the recreate spends near where it was freed, and an
    over-fill ruin makes room where it inserts; this one moves a region's worth of the
    route's stops to another region in one step, which the acceptance then judges as a
    whole.
    """
    m = st.meta[K] - 2
    if m <= 0:
        return
    size = min(removal_size(m, ruin_max), m)
    removed = remove_near(D, st, st.route[1 + np.random.randint(0, m)], size, YES)
    free = st.buf
    nf = free_nodes(D, st, free)
    if nf == 0:
        return
    got = gather_near(D, st, free[np.random.randint(0, nf)], removed, free)
    overfill(D, st, cap, free, ZERO, got)


@jit
def overfill(D, st, cap, nodes, lo, hi):
    """Insert each of ``nodes[lo:hi]`` that is not a stop at its cheapest position (budget
    ignored), shorten the route (2-opt, Or-opt) and drop the stops with the smallest
    loss / saving ratio until it fits ``cap``."""
    for t in range(lo, hi):
        u = nodes[t]
        if st.inroute[u]:
            continue
        flush(D, st)
        _, p = insertion(D, st, u)
        insert(D, st, p, u)
    improve(D, st, cap, NO, YES)
    drop_to(D, st, cap)
