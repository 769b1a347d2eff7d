"""The search state's bookkeeping: stops in and out, coverage counts and gains, the
touched-node queue (don't-look bits), positions, and the primitive route edits (insert,
remove, reverse, move a segment). See :mod:`.layout` for what the arrays hold.

No slice assignments in the kernels: numba compiles a generic broadcasting helper for
each one, about a second apiece on a fresh cache. Hot helpers (``position``,
``other_end``) take arrays, not the structrefs: an array read through a structref is
loaded again at every access, which the move loops cannot afford.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dcr_opt.compiled import jit

from .layout import IN, LEN, NT, OR_OPT_SEGMENT, OUT, QH, QN, VAL, K, State


def new_state(data: Any, start: int, end: int) -> Any:
    """A state holding the route ``start -> end`` (what the two ends collect counted), as
    the kernels take it (a :class:`.refs.StateRef`)."""
    from .refs import make_state

    n = data.dist.shape[0]
    arrays = State(route=np.zeros(n + 2, dtype=np.int64), meta=np.zeros(4, dtype=np.int64),
                   fmeta=np.zeros(2), pos=np.full(n, -1, dtype=np.int64),
                   inroute=np.zeros(n, dtype=np.bool_), cnt=np.zeros(n, dtype=np.int64),
                   gain=np.zeros(n), ext=np.full(n, -np.inf), ea=np.zeros(n, dtype=np.int64),
                   eb=np.zeros(n, dtype=np.int64), dirty=np.ones(n, dtype=np.bool_),
                   touched=np.zeros(n, dtype=np.int64), tmark=np.zeros(n, dtype=np.bool_),
                   queue=np.zeros(n, dtype=np.int64), inq=np.zeros(n, dtype=np.bool_),
                   blocked=np.zeros(n, dtype=np.bool_), noise=np.ones(n),
                   mark=np.zeros(n, dtype=np.bool_),
                   buf=np.zeros(max(OR_OPT_SEGMENT, n + 2), dtype=np.int64),
                   drop=np.zeros(n))
    st = make_state(arrays)
    init_state(data, st, start, end)
    return st


# ---------------------------------------------------------------- state bookkeeping
# (No slice assignments in the kernels: numba compiles a generic broadcasting helper for
# each one, about a second apiece on a fresh cache.)


@jit
def copy_prefix(dst, src, k):
    """``dst[:k] = src[:k]``."""
    for i in range(k):
        dst[i] = src[i]


@jit
def clear(mask):
    """``mask[:] = False``."""
    for i in range(mask.shape[0]):
        mask[i] = False


@jit
def init_state(D, st, start, end):
    """Route ``start -> end``; gains of every node with nothing collected but the ends."""
    n = D.dist.shape[0]
    for u in range(n):
        g = 0.0
        for a in range(D.cov_ptr[u], D.cov_ptr[u + 1]):
            g += D.packets[D.cov_idx[a]]
        st.gain[u] = g
    st.route[0] = start
    st.route[1] = end
    for i in range(st.meta.shape[0]):
        st.meta[i] = 0
    st.meta[K] = 2
    st.inroute[start] = True
    st.inroute[end] = True
    st.fmeta[LEN] = D.dist[start, end]
    st.fmeta[VAL] = add_cover(D, st, start, IN)
    if end != start:
        st.fmeta[VAL] += add_cover(D, st, end, IN)


@jit
def add_cover(D, st, u, sign):
    """Count stop ``u`` in (``sign = 1``) or out (``-1``); keep ``gain`` exact; return the
    change in value."""
    delta = 0.0
    for a in range(D.cov_ptr[u], D.cov_ptr[u + 1]):
        j = D.cov_idx[a]
        if sign > 0:
            if st.cnt[j] == 0:
                delta += D.packets[j]
                for b in range(D.by_ptr[j], D.by_ptr[j + 1]):
                    st.gain[D.by_idx[b]] -= D.packets[j]
            st.cnt[j] += 1
        else:
            st.cnt[j] -= 1
            if st.cnt[j] == 0:
                delta -= D.packets[j]
                for b in range(D.by_ptr[j], D.by_ptr[j + 1]):
                    st.gain[D.by_idx[b]] += D.packets[j]
    return delta


@jit
def loss_of(cov_ptr, cov_idx, packets, cnt, v):
    """What removing stop ``v`` would lose (its locations only it collects)."""
    g = 0.0
    for a in range(cov_ptr[v], cov_ptr[v + 1]):
        j = cov_idx[a]
        if cnt[j] == 1:
            g += packets[j]
    return g


@jit
def touch(st, v):
    """Note that an edge at ``v`` changed: its reverse neighbours' insertion caches go stale
    (at the next :func:`flush`) and ``v`` is queued for the local search."""
    if not st.tmark[v]:
        st.tmark[v] = True
        st.touched[st.meta[NT]] = v
        st.meta[NT] += 1
    if not st.inq[v]:
        st.inq[v] = True
        n = st.queue.shape[0]
        st.queue[(st.meta[QH] + st.meta[QN]) % n] = v
        st.meta[QN] += 1


@jit
def pop(st):
    """Next queued node, or -1."""
    if st.meta[QN] == 0:
        return -1
    v = st.queue[st.meta[QH]]
    st.meta[QH] = (st.meta[QH] + 1) % st.queue.shape[0]
    st.meta[QN] -= 1
    st.inq[v] = False
    return v


@jit
def clear_queue(st):
    while pop(st) >= 0:
        pass


@jit
def edge_extra(dist, route, u, p):
    """Extra length of ``u`` between ``route[p]`` and ``route[p + 1]``."""
    a, b = route[p], route[p + 1]
    return dist[a, u] + dist[u, b] - dist[a, b]


@jit
def cheaper(e, y, z, best, by, bz):
    """Whether inserting into edge ``(y, z)`` at extra length ``e`` beats ``best`` at edge
    ``(by, bz)``: shorter, or as short and the edge first in ``(y, z)`` order. Every
    insertion cache breaks its ties this way."""
    return e < best or (e == best and (y < by or (y == by and z < bz)))


@jit
def flush(D, st):
    """Bring the cached insertions of the nodes that have a touched node ``v`` as a
    neighbour up to date (the edges at ``v`` changed since the last flush).

    A cache that is clean holds the cheapest insertion over the edges its granular
    neighbourhood looked at (:func:`.insertion.best_insertion`). Those edges change only at
    touched nodes, so a candidate keeps its cache when its cached edge is still in the
    route and is offered the two edges at ``v`` when ``v`` is a stop, taking the cheaper
    (:func:`cheaper`); a candidate whose cached edge is gone, or that is a stop,
    is marked dirty and recomputed in full when next asked. Each touched node costs its
    reverse neighbours two edge lengths each, not a full recomputation of each.

    A dirty candidate's ``ext`` is a lower bound on its cheapest insertion over the same
    edges: the cheapest before its edge went (every other edge it looked at then costs no
    less, and every edge it can look at that came since was offered and lowered the
    bound); ``-inf`` when nothing is known (a stop that left the route).
    :func:`.insertion.fill` skips recomputing a candidate that this bound rules out.

    Ties are broken by :func:`cheaper`, as in the full recomputation, so a clean cache is
    a function of the route alone, not of the moves that led to it: the search does not
    depend on where its chunks end (a seed with an iteration count decides the result)."""
    r, pos, dist, k = st.route, st.pos, D.dist, st.meta[K]
    ext, ea, eb, dirty, inroute = st.ext, st.ea, st.eb, st.dirty, st.inroute
    for t in range(st.meta[NT]):
        v = st.touched[t]
        st.tmark[v] = False
        pv = pos[v] if inroute[v] else -1  # a stop's position; the ends' edges are
        for a in range(D.rev_ptr[v], D.rev_ptr[v + 1]):  # looked at afresh anyway
            w = D.rev_idx[a]
            if inroute[w]:  # a stop: its bound is reset when it leaves the route
                dirty[w] = True
                continue
            if not dirty[w]:
                x = ea[w]
                px = 0 if x == r[0] else pos[x]
                if px < 0 or px + 1 >= k or r[px + 1] != eb[w]:
                    dirty[w] = True  # ext[w] stays, a lower bound now
            if pv < 1:
                continue
            for p in (pv - 1, pv):
                y, z = r[p], r[p + 1]
                e = edge_extra(dist, r, w, p)
                if dirty[w]:
                    if e < ext[w]:
                        ext[w] = e
                elif cheaper(e, y, z, ext[w], ea[w], eb[w]):
                    ext[w] = e
                    ea[w] = y
                    eb[w] = z
    st.meta[NT] = 0


@jit
def position(route, pos, k, v):
    """Position of ``v`` in the route: a stop's, 0 for the start, ``k - 1`` for a distinct
    end, -1 when it is not in the route."""
    if v == route[0]:
        return 0
    if v == route[k - 1]:
        return k - 1
    return pos[v]


@jit
def other_end(route, k, v):
    """``k - 1`` when ``v`` is the depot of a closed tour (it is also at the end), else -1."""
    if v == route[0] and v == route[k - 1]:
        return k - 1
    return -1


@jit
def route_length_of(D, st):
    r = st.route
    total = 0.0
    for i in range(st.meta[K] - 1):
        total += D.dist[r[i], r[i + 1]]
    return total


@jit
def insert(D, st, p, u):
    """Make ``u`` a stop after position ``p``."""
    r = st.route
    k = st.meta[K]
    a, b = r[p], r[p + 1]
    st.fmeta[LEN] += D.dist[a, u] + D.dist[u, b] - D.dist[a, b]
    for s in range(k, p + 1, -1):
        r[s] = r[s - 1]
    r[p + 1] = u
    k += 1
    st.meta[K] = k
    for s in range(p + 1, k - 1):
        st.pos[r[s]] = s
    st.inroute[u] = True
    st.fmeta[VAL] += add_cover(D, st, u, IN)
    touch(st, a)
    touch(st, u)
    touch(st, b)


@jit
def remove(D, st, p):
    """Remove the stop at position ``p``; return it."""
    r = st.route
    k = st.meta[K]
    v, a, b = r[p], r[p - 1], r[p + 1]
    st.fmeta[LEN] -= D.dist[a, v] + D.dist[v, b] - D.dist[a, b]
    for s in range(p, k - 1):
        r[s] = r[s + 1]
    k -= 1
    st.meta[K] = k
    for s in range(p, k - 1):
        st.pos[r[s]] = s
    st.pos[v] = -1
    st.inroute[v] = False
    st.dirty[v] = True
    st.ext[v] = -np.inf  # nothing known of its insertions (see flush)
    st.fmeta[VAL] += add_cover(D, st, v, OUT)
    touch(st, a)
    touch(st, v)
    touch(st, b)
    return v


@jit
def reverse(st, i, j):
    """Reverse ``route[i..j]`` (stops only); the caller accounts for the length."""
    r = st.route
    touch(st, r[i - 1])
    touch(st, r[i])
    touch(st, r[j])
    touch(st, r[j + 1])
    lo, hi = i, j
    while lo < hi:
        r[lo], r[hi] = r[hi], r[lo]
        lo += 1
        hi -= 1
    for s in range(i, j + 1):
        st.pos[r[s]] = s


@jit
def move_segment(st, i, seg, j, flip):
    """Move ``route[i:i+seg]`` between ``route[j]`` and ``route[j+1]`` (``j`` outside
    ``[i-1, i+seg-1]``), reversed when ``flip``; the caller accounts for the length."""
    r = st.route
    touch(st, r[i - 1])
    touch(st, r[i])
    touch(st, r[i + seg - 1])
    touch(st, r[i + seg])
    touch(st, r[j])
    touch(st, r[j + 1])
    for s in range(seg):
        st.buf[s] = r[i + seg - 1 - s] if flip else r[i + s]
    if j >= i + seg:
        for s in range(i, j - seg + 1):
            r[s] = r[s + seg]
        dst, lo, hi = j - seg + 1, i, j
    else:
        for s in range(i + seg - 1, j + seg, -1):
            r[s] = r[s - seg]
        dst, lo, hi = j + 1, j + 1, i + seg - 1
    for s in range(seg):
        r[dst + s] = st.buf[s]
    for s in range(lo, hi + 1):
        st.pos[r[s]] = s


@jit
def load_route(D, st, src, ks):
    """Make ``src[:ks]`` (same ends) the state's route, touching only what differs."""
    r = st.route
    k = st.meta[K]
    for p in range(1, ks - 1):
        st.mark[src[p]] = True
    for p in range(1, ks - 1):  # stops whose neighbours differ (or that are new)
        v = src[p]
        op = st.pos[v]
        if op < 1 or r[op - 1] != src[p - 1] or r[op + 1] != src[p + 1]:
            touch(st, v)
    if k < 3 or ks < 3 or r[1] != src[1]:
        touch(st, r[0])
    if k < 3 or ks < 3 or r[k - 2] != src[ks - 2]:
        touch(st, r[k - 1])
    for p in range(1, k - 1):  # stops that go
        v = r[p]
        if not st.mark[v]:
            st.fmeta[VAL] += add_cover(D, st, v, OUT)
            st.inroute[v] = False
            st.pos[v] = -1
            st.dirty[v] = True
            st.ext[v] = -np.inf
            touch(st, v)
    for p in range(1, ks - 1):  # stops that come
        v = src[p]
        st.mark[v] = False
        if not st.inroute[v]:
            st.fmeta[VAL] += add_cover(D, st, v, IN)
            st.inroute[v] = True
    copy_prefix(r, src, ks)
    st.meta[K] = ks
    for p in range(1, ks - 1):
        st.pos[r[p]] = p
    st.fmeta[LEN] = route_length_of(D, st)


@jit
def queue_all(st):
    """Queue every node of the route (a full local search)."""
    for p in range(st.meta[K]):
        touch(st, st.route[p])
