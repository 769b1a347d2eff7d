"""Route helpers in numpy (instance indices, start first, end last) for the constructive
heuristics; the ILS and the exact cut loop use the compiled moves of ``route_kernels``."""

from __future__ import annotations

import numpy as np

from dcr_opt.instance import Instance
from dcr_opt.solution import Problem, collected_mask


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


def insertion_costs(dist: np.ndarray, route: list[int], cand: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Cheapest insertion cost of every candidate and the position after which it goes."""
    a = np.asarray(route[:-1])
    b = np.asarray(route[1:])
    extra = dist[np.ix_(cand, a)] + dist[np.ix_(b, cand)].T - dist[a, b][None, :]
    pos = np.argmin(extra, axis=1)
    return extra[np.arange(len(cand)), pos], pos


def route_value(instance: Instance, problem: Problem, route: list[int]) -> int:
    """Packets a route collects (the validator's own rule, without the checks)."""
    return int(instance.packets[collected_mask(instance, problem, route)].sum())
