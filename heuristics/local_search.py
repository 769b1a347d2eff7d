"""Local-search moves on routes (instance indices, start first, end last).

Used by the ILS heuristic, by ``--improve``, and by the exact cut loop to repair a
MIP solution's depot cycle into a good feasible route.
"""

from __future__ import annotations

import numpy as np

from dcr_opt.instance import Instance
from dcr_opt.solution import Problem, collected_mask

from .common import Collector, slack_budget


def route_cost(dist: np.ndarray, route: list[int]) -> float:
    r = np.asarray(route)
    return float(dist[r[:-1], r[1:]].sum())


def two_opt(dist: np.ndarray, route: list[int], max_passes: int = 50) -> list[int]:
    """Shorten a route by 2-opt segment reversals (endpoints fixed), first improvement.

    Notes
    -----
    :math:`O(k^2)` per pass for a route of ``k`` nodes, vectorised over one endpoint.
    """
    r = list(route)
    k = len(r)
    if k < 5:
        return r
    for _ in range(max_passes):
        improved = False
        for i in range(0, k - 3):
            a, b = r[i], r[i + 1]
            js = np.arange(i + 2, k - 1)
            c = np.asarray(r)[js]
            dn = np.asarray(r)[js + 1]
            delta = dist[a, c] + dist[b, dn] - dist[a, b] - dist[c, dn]
            j = int(np.argmin(delta))
            if delta[j] < -1e-9:
                jj = int(js[j])
                r[i + 1:jj + 1] = r[i + 1:jj + 1][::-1]
                improved = True
        if not improved:
            break
    return r


def or_opt(dist: np.ndarray, route: list[int], max_seg: int = 3) -> list[int]:
    """Move segments of 1..max_seg nodes to their best position while the route shortens."""
    r = list(route)
    improved = True
    while improved:
        improved = False
        for seg in range(1, max_seg + 1):
            i = 1
            while i + seg < len(r):
                s_nodes = r[i:i + seg]
                prev, nxt = r[i - 1], r[i + seg]
                gain = (dist[prev, s_nodes[0]] + dist[s_nodes[-1], nxt] - dist[prev, nxt])
                rest = r[:i] + r[i + seg:]
                a = np.asarray(rest[:-1])
                b = np.asarray(rest[1:])
                fwd = dist[a, s_nodes[0]] + dist[s_nodes[-1], b] - dist[a, b]
                rev = dist[a, s_nodes[-1]] + dist[s_nodes[0], b] - dist[a, b]
                p_f, p_r = int(np.argmin(fwd)), int(np.argmin(rev))
                best, pos, flip = (fwd[p_f], p_f, False) if fwd[p_f] <= rev[p_r] else (
                    rev[p_r], p_r, True)
                if best < gain - 1e-9:
                    ins = s_nodes[::-1] if flip else s_nodes
                    r = rest[:pos + 1] + ins + rest[pos + 1:]
                    improved = True
                else:
                    i += 1
    return r


def insertion_costs(dist: np.ndarray, route: list[int], cand: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Cheapest insertion cost of every candidate and the position after which it goes."""
    a = np.asarray(route[:-1])
    b = np.asarray(route[1:])
    extra = dist[np.ix_(cand, a)] + dist[np.ix_(b, cand)].T - dist[a, b][None, :]
    pos = np.argmin(extra, axis=1)
    return extra[np.arange(len(cand)), pos], pos


def greedy_insertion(instance: Instance, problem: Problem, budget: float, route: list[int],
                     rng: np.random.Generator | None = None, noise: float = 0.0) -> list[int]:
    """Insert unvisited nodes by best gain / extra-length ratio while the budget allows.

    ``gain`` is what a stop adds now (BC-CSP: uncollected packets within Tr). With
    ``noise > 0`` ratios are multiplied by ``U(1 - noise, 1 + noise)`` (for perturbation).
    """
    dist = instance.dist
    r = list(route)
    col = Collector(instance, problem)
    for v in r[1:-1]:
        col.visit(v)
    cap = slack_budget(budget)
    length = route_cost(dist, r)
    inroute = np.zeros(instance.size, dtype=bool)
    inroute[r] = True
    sensors = instance.sensors
    while True:
        cand = sensors[(~inroute[sensors]) & (col.gain[sensors] > 0)]
        if cand.size == 0:
            break
        extra, pos = insertion_costs(dist, r, cand)
        ok = length + extra <= cap
        if not ok.any():
            break
        cand, extra, pos = cand[ok], extra[ok], pos[ok]
        gain = col.gain[cand]
        ratio = gain / np.maximum(extra, 1e-12)
        if noise > 0 and rng is not None:
            ratio = ratio * rng.uniform(1 - noise, 1 + noise, size=ratio.size)
        k = int(np.argmax(ratio))
        v = int(cand[k])
        r.insert(int(pos[k]) + 1, v)
        length += float(extra[k])
        inroute[v] = True
        col.visit(v)
    return r


def drop_to_budget(instance: Instance, problem: Problem, budget: float, route: list[int]
                   ) -> list[int]:
    """Remove the stops with the smallest loss / saving ratio until the route fits."""
    dist = instance.dist
    r = list(route)
    cap = slack_budget(budget)
    while route_cost(dist, r) > cap and len(r) > 2:
        best, best_k = None, None
        for k in range(1, len(r) - 1):
            saving = dist[r[k - 1], r[k]] + dist[r[k], r[k + 1]] - dist[r[k - 1], r[k + 1]]
            loss = route_value(instance, problem, r) - route_value(instance, problem,
                                                                   r[:k] + r[k + 1:])
            score = loss / max(saving, 1e-12)
            if best is None or score < best:
                best, best_k = score, k
        r.pop(best_k)
    return r


def route_value(instance: Instance, problem: Problem, route: list[int]) -> int:
    """Packets a route collects (the validator's own rule, without the checks)."""
    return int(instance.packets[collected_mask(instance, problem, route)].sum())


def polish(instance: Instance, problem: Problem, budget: float, route: list[int],
           swaps: bool = True) -> list[int]:
    """Shorten (2-opt, Or-opt), fill the freed budget by insertion, try 1-1 exchanges;
    repeat while the value grows. Never lowers the value of ``route``."""
    dist = instance.dist
    r = list(route)
    best_val = route_value(instance, problem, r)
    for _ in range(10):
        r = or_opt(dist, two_opt(dist, r))
        r = greedy_insertion(instance, problem, budget, r)
        if swaps:
            r = swap_improve(instance, problem, budget, r)
        val = route_value(instance, problem, r)
        if val <= best_val:
            break
        best_val = val
    return r


def _coverage_counts(instance: Instance, problem: Problem, route: list[int]) -> np.ndarray:
    """How many stops (start and end included) collect each location."""
    stops = np.array(sorted(set(route)), dtype=int)
    if problem is Problem.CSP:
        return instance.covers[stops].sum(axis=0)
    counts = np.zeros(instance.size, dtype=np.int64)
    counts[stops] = 1
    return counts


def swap_improve(instance: Instance, problem: Problem, budget: float, route: list[int],
                 max_sweeps: int = 20) -> list[int]:
    """1-1 exchanges: replace a stop by an unvisited node when that collects more.

    For each stop ``v`` (in route order) the unvisited node ``u`` that adds the most
    after ``v`` is removed and still fits the budget at its cheapest position is tried;
    the exchange is kept when the route's recomputed value increases.
    """
    dist = instance.dist
    pk = instance.packets.astype(np.float64)
    cap = slack_budget(budget)
    r = list(route)
    value = route_value(instance, problem, r)
    sensors = instance.sensors
    csp = problem is Problem.CSP
    for _ in range(max_sweeps):
        improved = False
        pos = 1
        while pos < len(r) - 1:
            v = r[pos]
            counts = _coverage_counts(instance, problem, r)
            rv = r[:pos] + r[pos + 1:]
            length = route_cost(dist, rv)
            inroute = np.zeros(instance.size, dtype=bool)
            inroute[r] = True
            cand = sensors[~inroute[sensors]]
            if cand.size == 0:
                break
            if csp:
                after = counts - instance.covers[v]
                open_ = (after == 0).astype(np.float64)
                gain = instance.covers[cand].astype(np.float64) @ (open_ * pk)
                loss = float(pk[(instance.covers[v]) & (counts == 1)].sum())
            else:
                gain = pk[cand]
                loss = float(pk[v])
            better = gain > loss
            if better.any():
                cand, gain = cand[better], gain[better]
                extra, ipos = insertion_costs(dist, rv, cand)
                fits = length + extra <= cap
                if fits.any():
                    idx = np.flatnonzero(fits)
                    k = idx[np.lexsort((extra[idx], -gain[idx]))[0]]
                    new = rv[:int(ipos[k]) + 1] + [int(cand[k])] + rv[int(ipos[k]) + 1:]
                    new_val = route_value(instance, problem, new)
                    if new_val > value:
                        r, value, improved = new, new_val, True
                        continue
            pos += 1
        if not improved:
            break
    return r
