"""Compiled (numba) granular route moves and the ruin-and-recreate loop behind ``ils``.

A route is an int64 array ``route[:k]`` (start first, end last). What a route collects
is tracked by ``cnt[j]``, the number of its stops that collect location ``j`` (BC-TSP: a
stop collects itself; BC-CSP: every sensor within ``Tr``), given as a CSR matrix
``cov_ptr, cov_idx`` and its transpose ``by_ptr, by_idx`` (who collects ``j``). A
candidate ``u`` adds ``gain[u]``, the packets of its locations with ``cnt == 0``, kept up
to date as stops come and go, and a stop ``v`` loses those with ``cnt == 1``, so nothing
is ever counted twice.

The search is granular: every move of a node ``a`` is tried only against the ``K``
nearest nodes of ``a`` (``near``), and positions (``pos``) make a move's evaluation O(1):

* 2-opt: the reversals that make ``a`` adjacent to a neighbour (symmetric distances);
* Or-opt: a segment of 1-3 stops starting at ``a`` moved next to a neighbour of its
  first or last stop, either orientation;
* exchange: stop ``a`` swapped for an unvisited neighbour that collects more, in place
  or at the neighbour's own cheapest position;
* insertion: each candidate's cheapest position among the edges next to its neighbours
  and the two end edges, cached and recomputed only when an edge it looks at changed
  (``touched`` nodes mark their reverse neighbours ``dirty``).

Moves are driven by a queue of touched nodes (don't-look bits): after a ruin only the
nodes whose edges changed are examined again, so an iteration costs what the ruin
touched, plus one O(n) pass per insertion over the cached insertion costs.
Everything a kernel needs of the instance is a :data:`Data`; the mutable search state
is a :data:`State`. With ``K >= n - 1`` the neighbourhoods are the full ones.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np

from dcr_opt.compiled import jit

EPS = 1e-9
#: A 2-opt or Or-opt move is taken only when it shortens the route by more than ``EPS``
#: and by more than ``LENGTH_TOL`` times the sum of the distances it adds and removes. Each
#: distance is rounded to about 1e-16 of itself, so a change below that sum's 1e-15 may be
#: noise: with the absolute ``EPS`` alone, coordinates near 1e18 turned rounding into
#: gains and two moves undid each other forever. With it every move taken truly shortens
#: the route, so the local search ends at any scale (no route repeats), and a far-away
#: node does not blunt the moves among near ones.
LENGTH_TOL = 1e-13
#: Moves one call of :func:`improve` makes at most, per node of the instance: a bound on
#: the time of one kernel call (the deadline is checked between calls), never reached by a
#: search that converges.
MOVES_PER_NODE = 200
#: "No position / no node", the two flags and :func:`add_cover`'s two signs as numpy
#: scalars: numba types a Python literal argument (``-1``, ``True``) as a constant and
#: compiles the callee once more for it.
NONE = np.int64(-1)
YES, NO = np.bool_(True), np.bool_(False)
IN, OUT = np.int64(1), np.int64(-1)  # add_cover's sign

#: Local search rounds at most (moves to a local optimum, then insertion), while value grows.
POLISH_ROUNDS = 50
#: Or-opt moves segments of up to this many stops.
OR_OPT_SEGMENT = 3
#: Ruins of an ILS iteration, by cumulative probability: a random segment (< 0.2), random
#: stops (< 0.4), the stops nearest a random stop (< 0.6), over-fill with random nodes
#: (< 0.8), over-fill with a node and its neighbours (the rest).
RUIN_SEGMENT, RUIN_RANDOM, RUIN_SPATIAL, RUIN_OVERFILL = 0.2, 0.4, 0.6, 0.8
#: A removal ruin takes ``RUIN_SHARE_MIN + RUIN_SHARE_SPREAD * U(0, 1)`` of the stops ...
RUIN_SHARE_MIN, RUIN_SHARE_SPREAD = 0.1, 0.4
#: ... and at most this many, however long the route: a ruin stays local at scale.
RUIN_MAX = 60
#: Recreate: every insertion ratio times ``U(1 - RECREATE_NOISE, 1 + RECREATE_NOISE)``.
RECREATE_NOISE = 0.3
#: A restart (after ``max_stale`` iterations without a new best) builds its route with this noise.
RESTART_NOISE = 0.6
#: Recreate ranks by ``gain / extra`` with this probability, else by ``gain**2 / extra``.
LINEAR_RATIO_SHARE = 0.5

#: The instance as the kernels see it: dense distances (``sym``: symmetric), candidate
#: stops (``cand``, ``is_cand``), ``near[u]`` (``K`` nearest nodes) and its transpose
#: ``rev_ptr, rev_idx``, coverage CSR ``cov_*`` and its transpose ``by_*``, packets.
Data = namedtuple("Data", ["dist", "sym", "cand", "is_cand", "near", "rev_ptr", "rev_idx",
                           "cov_ptr", "cov_idx", "by_ptr", "by_idx", "packets"])

#: Search state: ``route[:meta[K]]``, length and value (``fmeta``), stop positions
#: (``pos``, -1 for non-stops and the two ends), ``inroute``, ``cnt``, ``gain``, the
#: insertion cache (``ext`` over edge ``ea -> eb``, ``dirty``), the touched list and
#: queue, ``blocked`` (tabu), per-candidate ``noise`` and two scratch masks.
State = namedtuple("State", ["route", "meta", "fmeta", "pos", "inroute", "cnt", "gain", "ext",
                             "ea", "eb", "dirty", "touched", "tmark", "queue", "inq",
                             "blocked", "noise", "mark", "buf"])

K, NT, QH, QN = 0, 1, 2, 3  # meta: route size, touched count, queue head, queue count
LEN, VAL = 0, 1  # fmeta: route length, route value


# The kernels take the instance and the state as numba structrefs (one pointer each, made
# by :mod:`.kernel_refs`, imported with numba on first use), not as the namedtuples: a kernel
# with 31 array arguments took about 1 s to compile, and the whole set 2-2.5 minutes on a
# fresh cache. Python reads the fields from the namedtuple a structref was made of (the
# same arrays, no copies).


def new_state(data: Any, start: int, end: int) -> Any:
    """A state holding the route ``start -> end`` (what the two ends collect counted), as
    the kernels take it (a :class:`.kernel_refs.StateRef`)."""
    from .kernel_refs import make_state

    n = data.dist.shape[0]
    arrays = State(route=np.zeros(n + 2, dtype=np.int64), meta=np.zeros(4, dtype=np.int64),
                   fmeta=np.zeros(2), pos=np.full(n, -1, dtype=np.int64),
                   inroute=np.zeros(n, dtype=np.bool_), cnt=np.zeros(n, dtype=np.int64),
                   gain=np.zeros(n), ext=np.zeros(n), ea=np.zeros(n, dtype=np.int64),
                   eb=np.zeros(n, dtype=np.int64), dirty=np.ones(n, dtype=np.bool_),
                   touched=np.zeros(n, dtype=np.int64), tmark=np.zeros(n, dtype=np.bool_),
                   queue=np.zeros(n, dtype=np.int64), inq=np.zeros(n, dtype=np.bool_),
                   blocked=np.zeros(n, dtype=np.bool_), noise=np.ones(n),
                   mark=np.zeros(n, dtype=np.bool_),
                   buf=np.zeros(max(OR_OPT_SEGMENT, n + 2), dtype=np.int64))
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
def flush(D, st):
    """Mark dirty the cached insertions of every node that has a touched node as neighbour."""
    for t in range(st.meta[NT]):
        v = st.touched[t]
        st.tmark[v] = False
        for a in range(D.rev_ptr[v], D.rev_ptr[v + 1]):
            st.dirty[D.rev_idx[a]] = True
    st.meta[NT] = 0


# Hot helpers take arrays, not the Data / State structrefs: an array read through a
# structref is loaded again at every access, which the move loops cannot afford.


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


# ---------------------------------------------------------------- primitives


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


# ---------------------------------------------------------------- insertion costs


@jit
def edge_extra(dist, route, u, p):
    """Extra length of ``u`` between ``route[p]`` and ``route[p + 1]``."""
    a, b = route[p], route[p + 1]
    return dist[a, u] + dist[u, b] - dist[a, b]


@jit
def best_insertion(D, st, u, skip):
    """Cheapest insertion of ``u`` over the two end edges and the edges at its neighbours
    that are stops; edges at stop ``skip`` (or none, -1) are left out. ``(extra, p)``."""
    r, pos, dist, near = st.route, st.pos, D.dist, D.near
    k = st.meta[K]
    best, bp = np.inf, NONE
    for p in (0, k - 2):
        if r[p] == skip or r[p + 1] == skip:
            continue
        e = edge_extra(dist, r, u, p)
        if e < best:
            best, bp = e, p
    for a in range(near.shape[1]):
        w = near[u, a]
        pw = pos[w]
        if pw < 1 or w == skip:
            continue
        for p in (pw - 1, pw):
            if r[p] == skip or r[p + 1] == skip:
                continue
            e = edge_extra(dist, r, u, p)
            if e < best:
                best, bp = e, p
    return best, bp


@jit
def cached_insertion(dist, route, pos, k, ext, ea, eb, dirty, u):
    """The cached cheapest insertion of ``u`` (the end edges looked at afresh), or
    ``(inf, -1)`` when the cache is stale: its edge is gone or a neighbour was touched."""
    if dirty[u]:
        return np.inf, -1
    a = ea[u]
    pa = 0 if a == route[0] else pos[a]
    if pa < 0 or pa + 1 >= k or route[pa + 1] != eb[u]:
        return np.inf, -1
    best, bp = ext[u], pa
    for p in (0, k - 2):  # the end edges are not watched: look at them each time
        e = edge_extra(dist, route, u, p)
        if e < best:
            best, bp = e, p
    return best, bp


@jit
def insertion(D, st, u):
    """:func:`best_insertion` of ``u``, from the cache while its edge and neighbours hold."""
    r = st.route
    best, bp = cached_insertion(D.dist, r, st.pos, st.meta[K], st.ext, st.ea, st.eb,
                                st.dirty, u)
    if bp >= 0:
        return best, bp
    best, bp = best_insertion(D, st, u, NONE)
    st.dirty[u] = False
    st.ext[u] = best
    st.ea[u] = r[bp]
    st.eb[u] = r[bp + 1]
    return best, bp


# ---------------------------------------------------------------- moves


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
def fill(D, st, cap, noise, power):
    """Insert by best ``gain**power / extra`` (times a per-candidate ``U(1-noise, 1+noise)``
    drawn once per call) while something fits. Returns the value added."""
    if noise > 0.0:
        for u in D.cand:
            st.noise[u] = 1.0 + noise * (2.0 * np.random.random() - 1.0)
    added = 0.0
    while True:
        flush(D, st)
        best_r, best_u, best_p = -1.0, NONE, NONE
        length = st.fmeta[LEN]
        dist, r, pos, k = D.dist, st.route, st.pos, st.meta[K]
        inroute, blocked, gain = st.inroute, st.blocked, st.gain
        ext, ea, eb, dirty = st.ext, st.ea, st.eb, st.dirty
        for u in D.cand:
            if inroute[u] or blocked[u]:
                continue
            g = gain[u]
            if g <= 0.0:
                continue
            extra, p = cached_insertion(dist, r, pos, k, ext, ea, eb, dirty, u)
            if p < 0:
                extra, p = insertion(D, st, u)
            if length + extra > cap:
                continue
            ratio = g ** power / max(extra, EPS)
            if noise > 0.0:
                ratio *= st.noise[u]
            if ratio > best_r:
                best_r, best_u, best_p = ratio, u, p
        if best_u < 0:
            break
        before = st.fmeta[VAL]
        insert(D, st, best_p, best_u)
        added += st.fmeta[VAL] - before
    return added


@jit
def drop_to(D, st, cap):
    """Remove the stop with the smallest loss / saving ratio until the route fits."""
    r = st.route
    while st.fmeta[LEN] > cap and st.meta[K] > 2:
        k = st.meta[K]
        best_r, best_p = np.inf, NONE
        for p in range(1, k - 1):
            v = r[p]
            saving = D.dist[r[p - 1], v] + D.dist[v, r[p + 1]] - D.dist[r[p - 1], r[p + 1]]
            ratio = loss_of(D.cov_ptr, D.cov_idx, D.packets, st.cnt, v) / max(saving, EPS)
            if ratio < best_r:
                best_r, best_p = ratio, p
        remove(D, st, best_p)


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
def _better(val, length, ref_val, ref_len):
    return val > ref_val + EPS or (val > ref_val - EPS and length < ref_len - 1e-7)


@jit
def ruin(D, st, cap, tabu, ruin_max):
    """One random ruin of the state's route (see :func:`ils_chunk`)."""
    r = st.route
    k = st.meta[K]
    m = k - 2
    kind = np.random.random()
    use_tabu = np.random.random() < tabu
    share = RUIN_SHARE_MIN + RUIN_SHARE_SPREAD * np.random.random()
    size = 1 + np.random.randint(0, max(1, int(np.ceil(share * max(m, 1)))))
    size = min(size, ruin_max)
    if kind < RUIN_SPATIAL:
        if m <= 0:
            return
        size = min(size, m)
        if kind < RUIN_SEGMENT:  # a random segment
            first = 1 + np.random.randint(0, m - size + 1)
            for _ in range(size):
                st.blocked[remove(D, st, first)] = use_tabu
        elif kind < RUIN_RANDOM:  # random stops
            for _ in range(size):
                p = 1 + np.random.randint(0, st.meta[K] - 2)
                st.blocked[remove(D, st, p)] = use_tabu
        else:  # the stops nearest to a random stop
            c = r[1 + np.random.randint(0, m)]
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
        return
    # over-fill with random nodes (or a random node's neighbours), then drop to the budget
    free = st.buf
    nf = 0
    for u in D.cand:
        if not st.inroute[u] and st.gain[u] > 0.0:
            free[nf] = u
            nf += 1
    if nf == 0:
        return
    size = min(nf, 1 + np.random.randint(0, max(1, m // 3 + 2)), ruin_max)
    if kind < RUIN_OVERFILL:
        for t in range(size):
            x = t + np.random.randint(0, nf - t)
            free[t], free[x] = free[x], free[t]
    else:
        c = free[np.random.randint(0, nf)]
        free[0] = c
        got = 1
        for a in range(D.near.shape[1]):
            if got >= size:
                break
            u = D.near[c, a]
            if D.is_cand[u] and not st.inroute[u]:
                free[got] = u
                got += 1
        size = got
    for t in range(size):
        u = free[t]
        if st.inroute[u]:
            continue
        flush(D, st)
        _, p = insertion(D, st, u)
        insert(D, st, p, u)
    improve(D, st, cap, NO, YES)
    drop_to(D, st, cap)


@jit
def restart(D, st, cap):
    """Replace the state's route by a new noisy construction from the bare start-end trip,
    polished. Returns its ``k``."""
    clear_queue(st)
    clear(st.blocked)
    while st.meta[K] > 2:
        remove(D, st, st.meta[K] - 2)
    power = 1.0 if np.random.random() < LINEAR_RATIO_SHARE else 2.0
    fill(D, st, cap, RESTART_NOISE, power)
    queue_all(st)
    local_search(D, st, cap)
    return st.meta[K]


@jit
def ils_chunk(D, st, cur, cur_k, best, best_k, iters, stale, cap, max_stale, threshold,
              accept_stops, tabu, ruin_max):
    """Run ``iters`` ruin-and-recreate iterations from the current and best routes.

    Each iteration loads the current route, ruins it (removes a random segment, random
    stops or the stops nearest a random stop, each with probability 0.2, at most
    ``ruin_max``; or over-fills it with random nodes, or a random node and its
    neighbours, each 0.2, shortens it and drops back to the budget); with probability
    ``tabu`` the removed nodes may not return in that iteration. It recreates by noisy
    ratio insertion and runs :func:`local_search` from the touched nodes. The result
    replaces the current route when it is better, or within ``threshold`` (relative) of
    the best; after ``max_stale`` iterations without a new best the search restarts from a
    new construction (:func:`restart`), the best kept. Returns ``(cur_k, best_k, stale)``;
    the arrays are updated in place.
    """
    load_route(D, st, best, best_k)
    best_val, best_len = st.fmeta[VAL], st.fmeta[LEN]
    load_route(D, st, cur, cur_k)
    cur_val, cur_len = st.fmeta[VAL], st.fmeta[LEN]
    for _ in range(iters):
        load_route(D, st, cur, cur_k)
        clear_queue(st)
        clear(st.blocked)
        ruin(D, st, cap, tabu, ruin_max)
        power = 1.0 if np.random.random() < LINEAR_RATIO_SHARE else 2.0
        fill(D, st, cap, RECREATE_NOISE, power)
        local_search(D, st, cap)
        k, value, length = st.meta[K], st.fmeta[VAL], st.fmeta[LEN]
        if length > cap:  # only if even the direct start-end trip breaks the budget
            continue
        if _better(value, length, best_val, best_len):
            copy_prefix(best, st.route, k)
            best_k, best_val, best_len = k, value, length
            stale = 0
        else:
            stale += 1
        slack = min(threshold, accept_stops / max(best_k - 2, 1))
        if _better(value, length, cur_val, cur_len) or value >= best_val * (1.0 - slack):
            copy_prefix(cur, st.route, k)
            cur_k, cur_val, cur_len = k, value, length
        if stale >= max_stale and stale % max_stale == 0:
            k = restart(D, st, cap)
            copy_prefix(cur, st.route, k)
            cur_k, cur_val, cur_len = k, st.fmeta[VAL], st.fmeta[LEN]
            if _better(cur_val, cur_len, best_val, best_len):
                copy_prefix(best, cur, k)
                best_k, best_val, best_len = k, cur_val, cur_len
                stale = 0
    return cur_k, best_k, stale


@jit
def seed_rng(seed):
    """Seed numba's generator (one per thread, shared by every kernel)."""
    np.random.seed(seed)


@jit
def insertions(D, st, cand):
    """:func:`insertion` of every node of ``cand``: (extra lengths, positions)."""
    flush(D, st)
    extra = np.empty(cand.shape[0])
    pos = np.empty(cand.shape[0], dtype=np.int64)
    for c in range(cand.shape[0]):
        extra[c], pos[c] = insertion(D, st, cand[c])
    return extra, pos


@jit
def two_opt_all(D, st):
    """2-opt from every node of the route until no reversal at a neighbour shortens it."""
    queue_all(st)
    improve(D, st, np.inf, NO, NO)
