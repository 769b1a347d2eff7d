"""Insertion costs (each candidate's cheapest position among the edges next to its
neighbours and the two end edges, cached until an edge it looks at changes), the
ratio-greedy fill of the free budget, and the drop of stops back to the budget."""

from __future__ import annotations

import numpy as np

from dcr_opt.compiled import jit

from .layout import EPS, LEN, NONE, VAL, ZERO, K
from .state import cheaper, edge_extra, flush, insert, loss_of, remove


@jit
def best_insertion(D, st, u, skip):
    """Cheapest insertion of ``u`` over the two end edges and the edges at its neighbours
    that are stops; edges at stop ``skip`` (or none, -1) are left out. ``(extra, p)``; a
    tie goes to the edge :func:`.state.cheaper` prefers, whatever the order it was seen in."""
    r, pos, dist, near = st.route, st.pos, D.dist, D.near
    k = st.meta[K]
    best, bp, by, bz = np.inf, NONE, NONE, NONE
    for p in (0, k - 2):
        y, z = r[p], r[p + 1]
        if y == skip or z == skip:
            continue
        e = edge_extra(dist, r, u, p)
        if cheaper(e, y, z, best, by, bz):
            best, bp, by, bz = e, p, y, z
    for a in range(near.shape[1]):
        w = near[u, a]
        pw = pos[w]
        if pw < 1 or w == skip:
            continue
        for p in (pw - 1, pw):
            y, z = r[p], r[p + 1]
            if y == skip or z == skip:
                continue
            e = edge_extra(dist, r, u, p)
            if cheaper(e, y, z, best, by, bz):
                best, bp, by, bz = e, p, y, z
    return best, bp


@jit
def cached_insertion(dist, route, pos, k, ext, ea, eb, dirty, u):
    """The cached cheapest insertion of ``u`` (the end edges looked at afresh), or
    ``(inf, -1)`` when the cache is stale: its edge is gone, or it was marked dirty
    (:func:`.state.flush`)."""
    if dirty[u]:
        return np.inf, -1
    a = ea[u]
    pa = 0 if a == route[0] else pos[a]
    if pa < 0 or pa + 1 >= k or route[pa + 1] != eb[u]:
        return np.inf, -1
    best, bp, by, bz = ext[u], pa, a, eb[u]
    for p in (0, k - 2):  # the end edges are not watched: look at them each time
        y, z = route[p], route[p + 1]
        e = edge_extra(dist, route, u, p)
        if cheaper(e, y, z, best, by, bz):
            best, bp, by, bz = e, p, y, z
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
def fill(D, st, cap, noise, power):
    """Insert by best ``gain**power / extra`` (times a per-candidate ``U(1-noise, 1+noise)``
    drawn once per call) while something fits (the first candidate on a tie). Returns the
    value added.

    A candidate whose cache is stale is recomputed only when its lower bound (``ext``, see
    :func:`.state.flush`, and the two end edges) lets it fit and beat the best ratio so
    far: one that could not is left stale, and the insertion chosen is the same."""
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
                low = min(ext[u], edge_extra(dist, r, u, ZERO), edge_extra(dist, r, u, k - 2))
                if length + low > cap:
                    continue
                bound = g ** power / max(low, EPS)
                if noise > 0.0:
                    bound *= st.noise[u]
                if bound <= best_r:
                    continue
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
def drop_ratio(D, st, p):
    """What removing the stop at position ``p`` loses per length it saves."""
    r = st.route
    v = r[p]
    saving = D.dist[r[p - 1], v] + D.dist[v, r[p + 1]] - D.dist[r[p - 1], r[p + 1]]
    return loss_of(D.cov_ptr, D.cov_idx, D.packets, st.cnt, v) / max(saving, EPS)


@jit
def drop_to(D, st, cap):
    """Remove the stop with the smallest loss / saving ratio (the first in route order on a
    tie) until the route fits.

    The ratios are kept per stop (``st.drop``) and after a removal recomputed only where
    they changed: the saving of the two stops now next to each other, and the loss of a
    stop that is now the only one to collect a location the removed stop collected. So a
    drop costs a pass over the kept ratios, not one over the distances and coverage of
    every stop, and the stops dropped are the ones a full recomputation drops."""
    if st.fmeta[LEN] <= cap:
        return
    r, ratio = st.route, st.drop
    for p in range(1, st.meta[K] - 1):
        ratio[r[p]] = drop_ratio(D, st, p)
    while st.fmeta[LEN] > cap and st.meta[K] > 2:
        k = st.meta[K]
        best_r, best_p = np.inf, NONE
        for p in range(1, k - 1):
            x = ratio[r[p]]
            if x < best_r:
                best_r, best_p = x, p
        v = remove(D, st, best_p)
        k -= 1
        for p in (best_p - 1, best_p):
            if 1 <= p <= k - 2:
                ratio[r[p]] = drop_ratio(D, st, p)
        for a in range(D.cov_ptr[v], D.cov_ptr[v + 1]):  # BC-CSP: losses that grew
            j = D.cov_idx[a]
            if st.cnt[j] != 1:
                continue
            for b in range(D.by_ptr[j], D.by_ptr[j + 1]):
                s = D.by_idx[b]
                if st.inroute[s] and st.pos[s] >= 1:
                    ratio[s] = drop_ratio(D, st, st.pos[s])
