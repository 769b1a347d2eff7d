"""Held-Karp style dynamic programme for the exact optimum of small instances (tests only)."""

from __future__ import annotations

import numpy as np

from dcr_opt.instance import Instance
from dcr_opt.solution import Problem, collected_mask


def shortest_tour_lengths(inst: Instance) -> np.ndarray:
    """``L[mask]``: shortest route from start through exactly the sensors in ``mask`` to end."""
    sens = list(inst.sensors)
    n = len(sens)
    d = inst.dist
    s, t = inst.start, inst.end
    full = 1 << n
    dp = np.full((full, n), np.inf)
    for j in range(n):
        dp[1 << j, j] = d[s, sens[j]]
    sub = d[np.ix_(sens, sens)]
    masks = np.arange(full)
    popcount = np.array([bin(m).count("1") for m in range(full)])
    for size in range(2, n + 1):
        layer = masks[popcount == size]
        for j in range(n):
            rows = layer[(layer >> j) & 1 == 1]
            prev = rows ^ (1 << j)
            dp[rows, j] = (dp[prev] + sub[:, j][None, :]).min(axis=1)
    tails = d[sens, t]
    lengths = (dp + tails[None, :]).min(axis=1)
    lengths[0] = d[s, t]
    return lengths


def brute_force(inst: Instance, problem: Problem | str, budget: float) -> int:
    """Exact optimum by enumerating every subset of sensors with its shortest route."""
    problem = Problem.parse(problem)
    sens = list(inst.sensors)
    lengths = shortest_tour_lengths(inst)
    best = -1
    for mask in np.flatnonzero(lengths <= budget * (1 + 1e-9) + 1e-6):
        stops = [sens[j] for j in range(len(sens)) if (mask >> j) & 1]
        # The whole route, start and end included: in BC-CSP the empty tour still collects
        # what the depot covers.
        route = [inst.start, *stops, inst.end]
        val = int(inst.packets[collected_mask(inst, problem, route)].sum())
        best = max(best, val)
    return best
