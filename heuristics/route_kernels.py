"""Compiled (numba) route moves and the ruin-and-recreate loop behind ``ils``.

A route is an int64 array ``route[:k]`` (start first, end last). What a route collects
is tracked by ``cnt[j]``, the number of its stops that collect location ``j`` (BC-TSP: a
stop collects itself; BC-CSP: every sensor within ``Tr``), given as a CSR matrix
``cov_ptr, cov_idx``. A candidate stop ``u`` adds the packets of the locations it
collects with ``cnt == 0`` and a stop ``v`` loses those with ``cnt == 1``, so nothing is
ever counted twice. The loop itself is written out in :func:`ils_chunk`.
"""

from __future__ import annotations

import numpy as np

from dcr_opt.compiled import jit

EPS = 1e-9

#: Local search rounds at most (2-opt, Or-opt, fill, exchange), while the value grows.
POLISH_ROUNDS = 50
#: Or-opt moves segments of up to this many stops.
OR_OPT_SEGMENT = 3
#: Ruins of an ILS iteration, by cumulative probability: a random segment (< 0.2), random
#: stops (< 0.4), the stops nearest a random stop (< 0.6), over-fill with random nodes
#: (< 0.8), over-fill with a node and its neighbours (the rest).
RUIN_SEGMENT, RUIN_RANDOM, RUIN_SPATIAL, RUIN_OVERFILL = 0.2, 0.4, 0.6, 0.8
#: A removal ruin takes ``RUIN_SHARE_MIN + RUIN_SHARE_SPREAD * U(0, 1)`` of the stops.
RUIN_SHARE_MIN, RUIN_SHARE_SPREAD = 0.1, 0.4
#: Recreate: every insertion ratio times ``U(1 - RECREATE_NOISE, 1 + RECREATE_NOISE)``.
RECREATE_NOISE = 0.3
#: Recreate ranks by ``gain / extra`` with this probability, else by ``gain**2 / extra``.
LINEAR_RATIO_SHARE = 0.5


@jit
def seed_rng(seed):
    np.random.seed(seed)


@jit
def route_len(route, k, dist):
    total = 0.0
    for i in range(k - 1):
        total += dist[route[i], route[i + 1]]
    return total


@jit
def packets_at_count(u, level, cnt, cov_ptr, cov_idx, packets):
    """Packets of the locations ``u`` collects that exactly ``level`` stops collect now."""
    g = 0.0
    for a in range(cov_ptr[u], cov_ptr[u + 1]):
        j = cov_idx[a]
        if cnt[j] == level:
            g += packets[j]
    return g


@jit
def gain_of(u, cnt, cov_ptr, cov_idx, packets):
    """What adding stop ``u`` would collect (its locations nobody collects yet)."""
    return packets_at_count(u, 0, cnt, cov_ptr, cov_idx, packets)


@jit
def loss_of(v, cnt, cov_ptr, cov_idx, packets):
    """What removing stop ``v`` would lose (its locations only it collects)."""
    return packets_at_count(v, 1, cnt, cov_ptr, cov_idx, packets)


@jit
def add_stop(u, cnt, cov_ptr, cov_idx, packets, sign):
    """Add (``sign = 1``) or remove (``-1``) stop ``u``; return the change in value."""
    delta = 0.0
    for a in range(cov_ptr[u], cov_ptr[u + 1]):
        j = cov_idx[a]
        if sign > 0:
            if cnt[j] == 0:
                delta += packets[j]
            cnt[j] += 1
        else:
            cnt[j] -= 1
            if cnt[j] == 0:
                delta -= packets[j]
    return delta


@jit
def load(route, k, inroute, cnt, cov_ptr, cov_idx, packets):
    """Reset ``inroute`` and ``cnt`` to ``route[:k]``; return its value."""
    inroute[:] = False
    cnt[:] = 0
    value = 0.0
    for i in range(k):
        v = route[i]
        if not inroute[v]:
            inroute[v] = True
            value += add_stop(v, cnt, cov_ptr, cov_idx, packets, 1)
    return value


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
def or_opt(route, k, dist, max_seg):
    """Move segments of 1..max_seg stops (either orientation) while the route shortens."""
    changed = False
    improved = True
    buf = np.empty(max_seg, dtype=np.int64)
    while improved:
        improved = False
        for seg in range(1, max_seg + 1):
            i = 1
            while i + seg < k:
                p, q = route[i - 1], route[i + seg]
                f, e = route[i], route[i + seg - 1]
                saving = dist[p, f] + dist[e, q] - dist[p, q]
                best, best_j, flip = saving - EPS, -1, False
                for j in range(k - 1):
                    if j >= i - 1 and j <= i + seg - 1:
                        continue
                    a, b = route[j], route[j + 1]
                    base = dist[a, b]
                    fwd = dist[a, f] + dist[e, b] - base
                    rev = dist[a, e] + dist[f, b] - base
                    if fwd < best:
                        best, best_j, flip = fwd, j, False
                    if rev < best:
                        best, best_j, flip = rev, j, True
                if best_j < 0:
                    i += 1
                    continue
                for s in range(seg):
                    buf[s] = route[i + seg - 1 - s] if flip else route[i + s]
                if best_j > i:  # insert after route[best_j], which lies after the segment
                    for s in range(i, best_j - seg + 1):
                        route[s] = route[s + seg]
                    dst = best_j - seg + 1
                else:  # insert after route[best_j], before the segment
                    for s in range(i + seg - 1, best_j + seg, -1):
                        route[s] = route[s - seg]
                    dst = best_j + 1
                for s in range(seg):
                    route[dst + s] = buf[s]
                improved = True
                changed = True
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


@jit
def remove_at(route, k, pos):
    for s in range(pos, k - 1):
        route[s] = route[s + 1]
    return k - 1


@jit
def put_in(route, k, pos, u, inroute, cnt, cov_ptr, cov_idx, packets):
    """Make ``u`` a stop after ``route[pos]``; return ``(k, value added)``."""
    k = insert_at(route, k, pos, u)
    inroute[u] = True
    return k, add_stop(u, cnt, cov_ptr, cov_idx, packets, 1)


@jit
def take_out(route, k, pos, inroute, cnt, cov_ptr, cov_idx, packets):
    """Remove the stop at ``route[pos]``; return ``(k, the stop, value lost)``."""
    v = route[pos]
    k = remove_at(route, k, pos)
    inroute[v] = False
    return k, v, -add_stop(v, cnt, cov_ptr, cov_idx, packets, -1)


@jit
def fill(route, k, length, cap, dist, cand, inroute, blocked, cnt, cov_ptr, cov_idx, packets,
         noise, power):
    """Insert by best ``gain**power / extra`` (times ``U(1-noise, 1+noise)``) while it fits.

    Returns ``(k, length, value added)``.
    """
    added = 0.0
    while True:
        best_r, best_u, best_pos, best_extra = -1.0, -1, -1, 0.0
        for u in cand:
            if inroute[u] or blocked[u]:
                continue
            g = gain_of(u, cnt, cov_ptr, cov_idx, packets)
            if g <= 0.0:
                continue
            extra, pos = cheapest_position(u, route, k, dist)
            if length + extra > cap:
                continue
            r = g ** power / max(extra, EPS)
            if noise > 0.0:
                r *= 1.0 + noise * (2.0 * np.random.random() - 1.0)
            if r > best_r:
                best_r, best_u, best_pos, best_extra = r, u, pos, extra
        if best_u < 0:
            break
        k, a = put_in(route, k, best_pos, best_u, inroute, cnt, cov_ptr, cov_idx, packets)
        length += best_extra
        added += a
    return k, length, added


@jit
def drop_to(route, k, length, cap, dist, inroute, cnt, cov_ptr, cov_idx, packets):
    """Remove the stop with the smallest loss / saving ratio until the route fits."""
    lost = 0.0
    while length > cap and k > 2:
        best_r, best_p, best_s = np.inf, -1, 0.0
        for p in range(1, k - 1):
            v = route[p]
            saving = dist[route[p - 1], v] + dist[v, route[p + 1]] - dist[route[p - 1],
                                                                          route[p + 1]]
            r = loss_of(v, cnt, cov_ptr, cov_idx, packets) / max(saving, EPS)
            if r < best_r:
                best_r, best_p, best_s = r, p, saving
        k, _, loss = take_out(route, k, best_p, inroute, cnt, cov_ptr, cov_idx, packets)
        length -= best_s
        lost += loss
    return k, length, lost


@jit
def replace(route, k, length, cap, dist, cand, inroute, blocked, cnt, cov_ptr, cov_idx,
            packets):
    """1-1 exchanges: swap a stop for an unvisited node when the value grows and it fits.

    Returns ``(k, length, value added)``; first improvement over the stops, best
    exchange for each stop.
    """
    added = 0.0
    p = 1
    while p < k - 1:
        v = route[p]
        a, b = route[p - 1], route[p + 1]
        saving = dist[a, v] + dist[v, b] - dist[a, b]
        k, _, loss = take_out(route, k, p, inroute, cnt, cov_ptr, cov_idx, packets)
        base = length - saving
        best_g, best_u, best_pos, best_extra = loss + EPS, -1, -1, 0.0
        for u in cand:
            if inroute[u] or blocked[u] or u == v:
                continue
            g = gain_of(u, cnt, cov_ptr, cov_idx, packets)
            if g < best_g:
                continue
            extra, pos = cheapest_position(u, route, k, dist)
            if base + extra > cap:
                continue
            if g > best_g or extra < best_extra:
                best_g, best_u, best_pos, best_extra = g, u, pos, extra
        if best_u >= 0:
            k, gain = put_in(route, k, best_pos, best_u, inroute, cnt, cov_ptr, cov_idx,
                             packets)
            length = base + best_extra
            added += gain - loss
        else:
            k, _ = put_in(route, k, p - 1, v, inroute, cnt, cov_ptr, cov_idx, packets)
        p += 1
    return k, length, added


@jit
def local_search(route, k, length, cap, dist, cand, inroute, blocked, cnt, cov_ptr, cov_idx,
                 packets):
    """Shorten (2-opt, Or-opt), fill the freed budget, exchange; repeat while value grows.

    Nodes marked in ``blocked`` are never inserted (the ILS blocks what it just removed).
    """
    value_added = 0.0
    for _ in range(POLISH_ROUNDS):
        two_opt(route, k, dist)
        or_opt(route, k, dist, OR_OPT_SEGMENT)
        length = route_len(route, k, dist)
        k, length, a1 = fill(route, k, length, cap, dist, cand, inroute, blocked, cnt,
                             cov_ptr, cov_idx, packets, 0.0, 1.0)
        k, length, a2 = replace(route, k, length, cap, dist, cand, inroute, blocked, cnt,
                                cov_ptr, cov_idx, packets)
        value_added += a1 + a2
        if a1 + a2 <= 0.0:
            break
    two_opt(route, k, dist)
    or_opt(route, k, dist, OR_OPT_SEGMENT)
    length = route_len(route, k, dist)
    return k, length, value_added


@jit
def _better(val, length, ref_val, ref_len):
    return val > ref_val + EPS or (val > ref_val - EPS and length < ref_len - 1e-7)


@jit
def ils_chunk(cur, cur_k, best, best_k, iters, stale, cap, dist, cand, near, cov_ptr, cov_idx,
              packets, max_stale, threshold, tabu):
    """Run ``iters`` ruin-and-recreate iterations from the current and best routes.

    Each iteration ruins a copy of the current route (removes a random segment, random
    stops or the stops nearest a random stop, each with probability 0.2; or over-fills it
    with random nodes, or a random node and its ``near`` neighbours, each 0.2, 2-opts it
    and drops back to the budget); with probability ``tabu`` the removed nodes may not
    return in that iteration. It recreates by noisy ratio insertion and runs
    :func:`local_search`. The copy replaces the current
    route when it is better, or within ``threshold`` (relative) of the best; after
    ``max_stale`` iterations without a new best the search restarts from the best.
    Returns ``(cur_k, best_k, stale)``; the arrays are updated in place.
    """
    n = dist.shape[0]
    inroute = np.zeros(n, dtype=np.bool_)
    cnt = np.zeros(n, dtype=np.int64)
    cand_route = np.empty_like(cur)
    best_val = load(best, best_k, inroute, cnt, cov_ptr, cov_idx, packets)
    best_len = route_len(best, best_k, dist)
    cur_val = load(cur, cur_k, inroute, cnt, cov_ptr, cov_idx, packets)
    cur_len = route_len(cur, cur_k, dist)
    free = np.empty(cand.shape[0], dtype=np.int64)
    is_cand = np.zeros(n, dtype=np.bool_)
    is_cand[cand] = True
    blocked = np.zeros(n, dtype=np.bool_)
    for _ in range(iters):
        k = cur_k
        cand_route[:k] = cur[:k]
        value = load(cand_route, k, inroute, cnt, cov_ptr, cov_idx, packets)
        blocked[:] = False
        m = k - 2
        kind = np.random.random()
        use_tabu = np.random.random() < tabu
        share = RUIN_SHARE_MIN + RUIN_SHARE_SPREAD * np.random.random()
        size = 1 + np.random.randint(0, max(1, int(np.ceil(share * max(m, 1)))))
        if kind < RUIN_SPATIAL and m > 0:
            size = min(size, m)
            if kind < RUIN_SEGMENT:  # a random segment
                first = 1 + np.random.randint(0, m - size + 1)
                for _r in range(size):
                    k, v, loss = take_out(cand_route, k, first, inroute, cnt, cov_ptr,
                                          cov_idx, packets)
                    blocked[v] = use_tabu
                    value -= loss
            elif kind < RUIN_RANDOM:  # random stops
                for _r in range(size):
                    p = 1 + np.random.randint(0, k - 2)
                    k, v, loss = take_out(cand_route, k, p, inroute, cnt, cov_ptr, cov_idx,
                                          packets)
                    blocked[v] = use_tabu
                    value -= loss
            else:  # the stops nearest to a random stop
                c = cand_route[1 + np.random.randint(0, m)]
                removed = 0
                for a in range(-1, near.shape[1]):
                    if removed >= size:
                        break
                    v = c if a < 0 else near[c, a]
                    if not inroute[v] or v == cand_route[0] or v == cand_route[k - 1]:
                        continue
                    p = 1
                    while cand_route[p] != v:  # v is a stop, so this ends before k - 1
                        p += 1
                    k, _, loss = take_out(cand_route, k, p, inroute, cnt, cov_ptr, cov_idx,
                                          packets)
                    blocked[v] = use_tabu
                    value -= loss
                    removed += 1
        else:  # over-fill with random nodes (or a random node's neighbours), drop to budget
            nf = 0
            for u in cand:
                if not inroute[u] and gain_of(u, cnt, cov_ptr, cov_idx, packets) > 0.0:
                    free[nf] = u
                    nf += 1
            if nf > 0:
                size = min(nf, 1 + np.random.randint(0, max(1, m // 3 + 2)))
                if kind < RUIN_OVERFILL:
                    for r in range(size):
                        x = r + np.random.randint(0, nf - r)
                        free[r], free[x] = free[x], free[r]
                else:
                    c = free[np.random.randint(0, nf)]
                    free[0] = c
                    got = 1
                    for a in range(near.shape[1]):
                        if got >= size:
                            break
                        u = near[c, a]
                        if is_cand[u] and not inroute[u]:
                            free[got] = u
                            got += 1
                    size = got
                for r in range(size):
                    u = free[r]
                    if inroute[u]:
                        continue
                    _, pos = cheapest_position(u, cand_route, k, dist)
                    k, a = put_in(cand_route, k, pos, u, inroute, cnt, cov_ptr, cov_idx,
                                  packets)
                    value += a
                two_opt(cand_route, k, dist)
                length = route_len(cand_route, k, dist)
                k, length, lost = drop_to(cand_route, k, length, cap, dist, inroute, cnt,
                                          cov_ptr, cov_idx, packets)
                value -= lost
        length = route_len(cand_route, k, dist)
        power = 1.0 if np.random.random() < LINEAR_RATIO_SHARE else 2.0
        k, length, a = fill(cand_route, k, length, cap, dist, cand, inroute, blocked, cnt,
                            cov_ptr, cov_idx, packets, RECREATE_NOISE, power)
        value += a
        k, length, a = local_search(cand_route, k, length, cap, dist, cand, inroute, blocked,
                                    cnt, cov_ptr, cov_idx, packets)
        value += a
        if length > cap:  # only if even the direct start-end trip breaks the budget
            continue
        if _better(value, length, best_val, best_len):
            best[:k] = cand_route[:k]
            best_k, best_val, best_len = k, value, length
            stale = 0
        else:
            stale += 1
        if _better(value, length, cur_val, cur_len) or value >= best_val * (1.0 - threshold):
            cur[:k] = cand_route[:k]
            cur_k, cur_val, cur_len = k, value, length
        if stale >= max_stale and stale % max_stale == 0:
            cur[:best_k] = best[:best_k]
            cur_k, cur_val, cur_len = best_k, best_val, best_len
    return cur_k, best_k, stale


@jit
def polish_route(route, k, cap, dist, cand, cov_ptr, cov_idx, packets):
    """Drop stops until ``route[:k]`` fits ``cap`` (:func:`drop_to`), then
    :func:`local_search`, in place; return the new ``k``."""
    n = dist.shape[0]
    inroute = np.zeros(n, dtype=np.bool_)
    cnt = np.zeros(n, dtype=np.int64)
    load(route, k, inroute, cnt, cov_ptr, cov_idx, packets)
    length = route_len(route, k, dist)
    k, length, _ = drop_to(route, k, length, cap, dist, inroute, cnt, cov_ptr, cov_idx, packets)
    blocked = np.zeros(n, dtype=np.bool_)
    k, _, _ = local_search(route, k, length, cap, dist, cand, inroute, blocked, cnt, cov_ptr,
                           cov_idx, packets)
    return k
