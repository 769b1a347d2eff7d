"""The granular moves (2-opt, Or-opt, 1-1 exchange), the queue-driven local search that
applies them to a local optimum, ``polish`` (a route dropped to the budget, then locally
optimal) and ``kick_tour`` (double bridges that shorten a route's tour of its stops). A
move is taken only when it truly shortens the route (:data:`.layout.LENGTH_TOL`)."""

from __future__ import annotations

import numpy as np

from dcr_opt.compiled import jit

from .insertion import best_insertion, cached_insertion, drop_to, fill, insertion
from .layout import (
    EPS,
    KICK_WINDOW,
    LEN,
    LENGTH_TOL,
    MOVES_PER_NODE,
    NO,
    NONE,
    OR_OPT_SEGMENT,
    POLISH_ROUNDS,
    VAL,
    YES,
    K,
)
from .state import (
    clear_queue,
    copy_prefix,
    flush,
    insert,
    load_route,
    loss_of,
    move_segment,
    other_end,
    pop,
    position,
    queue_all,
    remove,
    reverse,
    route_length_of,
)


@jit
def two_opt_node(D, st, a):
    """Best 2-opt reversal that makes ``a`` adjacent to one of its neighbours; apply it if
    it shortens the route. Returns whether it did."""
    r, pos = st.route, st.pos
    k = st.meta[K]
    best, bi, bj = -EPS, NONE, NONE
    for pa in (position(r, st.pos, k, a), other_end(r, k, a)):
        if pa < 0:
            continue
        for t in range(D.near.shape[1]):
            c = D.near[a, t]
            for pc in (position(r, pos, k, c), other_end(r, k, c)):
                if pc < 0:
                    continue
                lo, hi = min(pa, pc), max(pa, pc)
                if hi < lo + 2:
                    continue
                x, y = r[lo], r[hi]
                if hi <= k - 2:  # edges (lo, lo+1), (hi, hi+1) -> (lo, hi), (lo+1, hi+1)
                    add = D.dist[x, y] + D.dist[r[lo + 1], r[hi + 1]]
                    rem = D.dist[x, r[lo + 1]] + D.dist[y, r[hi + 1]]
                    d = add - rem
                    if d < best and d < -LENGTH_TOL * (add + rem):
                        best, bi, bj = d, lo + 1, hi
                if lo >= 1:  # edges (lo-1, lo), (hi-1, hi) -> (lo-1, hi-1), (lo, hi)
                    add = D.dist[r[lo - 1], r[hi - 1]] + D.dist[x, y]
                    rem = D.dist[r[lo - 1], x] + D.dist[r[hi - 1], y]
                    d = add - rem
                    if d < best and d < -LENGTH_TOL * (add + rem):
                        best, bi, bj = d, lo, hi - 1
    if bi < 0:
        return False
    reverse(st, bi, bj)
    st.fmeta[LEN] += best
    return True


@jit
def or_opt_node(D, st, a):
    """Best Or-opt move of a segment of 1..OR_OPT_SEGMENT stops starting at stop ``a``,
    next to a neighbour of its first or last stop; apply it if it shortens the route."""
    r, pos = st.route, st.pos
    k = st.meta[K]
    i = pos[a]
    if i < 1:
        return False
    best, bl, bj, bflip = -EPS, NONE, NONE, NO
    for seg in range(1, OR_OPT_SEGMENT + 1):
        if i + seg - 1 > k - 2:
            break
        f, e = r[i], r[i + seg - 1]
        p, q = r[i - 1], r[i + seg]
        saving = D.dist[p, f] + D.dist[e, q] - D.dist[p, q]
        mag = D.dist[p, f] + D.dist[e, q] + D.dist[p, q]  # what the rounding scales with
        internal = 0.0  # extra length of the reversed segment (0 when distances are symmetric)
        if not D.sym:
            for s in range(i, i + seg - 1):
                internal += D.dist[r[s + 1], r[s]] - D.dist[r[s], r[s + 1]]
                mag += D.dist[r[s + 1], r[s]] + D.dist[r[s], r[s + 1]]
        for end in range(2 if seg > 1 else 1):
            src = f if end == 0 else e
            for t in range(D.near.shape[1]):
                c = D.near[src, t]
                for pc in (position(r, pos, k, c), other_end(r, k, c)):
                    if pc < 0:
                        continue
                    for j in (pc - 1, pc):
                        if j < 0 or j > k - 2 or (j >= i - 1 and j <= i + seg - 1):
                            continue
                        x, y = r[j], r[j + 1]
                        base = D.dist[x, y]
                        fwd = D.dist[x, f] + D.dist[e, y] - base - saving
                        rev = D.dist[x, e] + D.dist[f, y] - base + internal - saving
                        noise = LENGTH_TOL * (mag + base + D.dist[x, f] + D.dist[e, y]
                                              + D.dist[x, e] + D.dist[f, y])
                        if fwd < best and fwd < -noise:
                            best, bl, bj, bflip = fwd, seg, j, False
                        if rev < best and rev < -noise:
                            best, bl, bj, bflip = rev, seg, j, True
    if bj < 0:
        return False
    move_segment(st, i, bl, bj, bflip)
    st.fmeta[LEN] += best
    return True


@jit
def exchange_node(D, st, v, cap):
    """Swap stop ``v`` for the unvisited neighbour that adds the most value (then the
    shortest), in ``v``'s place or at the neighbour's cheapest position, within ``cap``.
    Returns the value added (0 when no exchange helps)."""
    r = st.route
    p = st.pos[v]
    if p < 1:
        return 0.0
    a, b = r[p - 1], r[p + 1]
    saving = D.dist[a, v] + D.dist[v, b] - D.dist[a, b]
    loss = loss_of(D.cov_ptr, D.cov_idx, D.packets, st.cnt, v)
    for t in range(D.cov_ptr[v], D.cov_ptr[v + 1]):  # what only v collects
        j = D.cov_idx[t]
        st.mark[j] = st.cnt[j] == 1
    flush(D, st)
    base = st.fmeta[LEN] - saving
    best_g, best_len, best_u, best_p = loss + EPS, np.inf, NONE, NONE
    for t in range(D.near.shape[1]):
        u = D.near[v, t]
        if not D.is_cand[u] or st.inroute[u] or st.blocked[u]:
            continue
        g = st.gain[u]
        for s in range(D.cov_ptr[u], D.cov_ptr[u + 1]):
            if st.mark[D.cov_idx[s]]:
                g += D.packets[D.cov_idx[s]]
        if g < best_g:
            continue
        here = D.dist[a, u] + D.dist[u, b] - D.dist[a, b]
        extra, q = cached_insertion(D.dist, r, st.pos, st.meta[K], st.ext, st.ea, st.eb,
                                    st.dirty, u)
        if q < 0:
            extra, q = insertion(D, st, u)
        if r[q] == v or r[q + 1] == v:
            # leaving out the edges at v can only cost more: ``low`` bounds the result,
            # and when v's own place is no dearer than the edge at v, it is the result
            low = min(here, extra)
            if base + low > cap or (g <= best_g and base + low >= best_len):
                continue
            if here <= extra:
                extra, q = here, NONE
            else:
                extra, q = best_insertion(D, st, u, v)
        if here <= extra:
            extra, q = here, NONE
        if base + extra > cap:
            continue
        if g > best_g or base + extra < best_len:
            best_g, best_len, best_u, best_p = g, base + extra, u, q
    for t in range(D.cov_ptr[v], D.cov_ptr[v + 1]):
        st.mark[D.cov_idx[t]] = False
    if best_u < 0:
        return 0.0
    before = st.fmeta[VAL]
    remove(D, st, p)
    # best_p is a position before v left: shift it (edges at v were never candidates)
    q = p - 1 if best_p < 0 else (best_p if best_p < p else best_p - 1)
    insert(D, st, q, best_u)
    return st.fmeta[VAL] - before


@jit
def improve(D, st, cap, exchanges, relocate):
    """Granular local search from the queued nodes until none of them has an improving
    2-opt, (``relocate``) Or-opt or (``exchanges``) exchange move. Returns the value added."""
    added = 0.0
    moves = 0
    limit = MOVES_PER_NODE * D.dist.shape[0]
    while moves < limit:
        v = pop(st)
        if v < 0:
            break
        if not st.inroute[v]:
            continue
        moves += 1
        if D.sym and two_opt_node(D, st, v):
            continue
        if relocate and or_opt_node(D, st, v):
            continue
        if exchanges and st.fmeta[LEN] <= cap:
            added += exchange_node(D, st, v, cap)
    return added


@jit
def two_opt_all(D, st):
    """2-opt from every node of the route until no reversal at a neighbour shortens it."""
    queue_all(st)
    improve(D, st, np.inf, NO, NO)


@jit
def local_search(D, st, cap):
    """:func:`improve` to a local optimum, fill the freed budget, repeat while value grows;
    then the exact length."""
    for _ in range(POLISH_ROUNDS):
        improve(D, st, cap, YES, YES)
        if fill(D, st, cap, 0.0, 1.0) <= 0.0:
            break
    improve(D, st, cap, NO, YES)
    st.fmeta[LEN] = route_length_of(D, st)


@jit
def polish(D, st, route, k, cap):
    """Load ``route[:k]``, drop stops until it fits ``cap``, then :func:`local_search` from
    every node; the result is written back to ``route``; returns its ``k``."""
    load_route(D, st, route, k)
    clear_queue(st)
    drop_to(D, st, cap)
    queue_all(st)
    local_search(D, st, cap)
    k = st.meta[K]
    copy_prefix(route, st.route, k)
    return k


@jit
def kick_tour(D, st, kicks):
    """Shorten the route's tour of its stops (the stops stay): ``kicks`` local double
    bridges, each repaired by 2-opt and Or-opt from the nodes at its cuts and kept only when
    the route comes out shorter, else undone. Returns how much shorter it is.

    A double bridge ``A B C D -> A C B D`` (three cuts within :data:`.layout.KICK_WINDOW`
    positions) is the move 2-opt and Or-opt cannot undo, the kick of the classic TSP
    iterated local search (Martin, Otto and Felten 1991; Johnson and McGeoch 1997).

    Notes
    -----
    A kick costs :math:`O(w)` to apply plus the local search from six nodes; an undone one
    :math:`O(k)` (the route is reloaded from a copy).
    """
    k = st.meta[K]
    if k < 8:
        return 0.0
    save = np.empty(k, dtype=np.int64)
    start = st.fmeta[LEN]
    for _ in range(kicks):
        k = st.meta[K]
        m = k - 2
        w = min(KICK_WINDOW, m)
        if w < 4:
            break
        copy_prefix(save, st.route, k)
        before = st.fmeta[LEN]
        a = 1 + np.random.randint(0, m - w + 1)  # cuts p1 < p2 < p3 in [a + 1, a + w - 1]
        p1 = a + 1 + np.random.randint(0, w - 3)
        p2 = p1 + 1 + np.random.randint(0, a + w - 2 - p1)
        p3 = p2 + 1 + np.random.randint(0, a + w - 1 - p2)
        r = st.route
        x0, b0, b1, c0, c1, d0 = r[p1 - 1], r[p1], r[p2 - 1], r[p2], r[p3 - 1], r[p3]
        st.fmeta[LEN] += (D.dist[x0, c0] + D.dist[c1, b0] + D.dist[b1, d0]
                          - D.dist[x0, b0] - D.dist[b1, c0] - D.dist[c1, d0])
        move_segment(st, p1, p2 - p1, p3 - 1, NO)  # B between C and D
        improve(D, st, np.inf, NO, YES)
        if st.fmeta[LEN] < before - LENGTH_TOL * before:
            continue
        load_route(D, st, save, k)  # undone (the length recomputed)
        clear_queue(st)
    return start - st.fmeta[LEN]
