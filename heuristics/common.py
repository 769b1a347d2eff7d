"""Shared building blocks of the heuristics: marginal prizes, budget feasibility, CSR data.

Route lengths, values and the budget cap live with the validator in
:mod:`dcr_opt.solution` (``route_length``, ``route_value``, ``budget_cap``); the route moves
(2-opt, Or-opt, insertion) live in :mod:`.kernels`.
"""

from __future__ import annotations

import numpy as np

from dcr_opt.instance import Instance
from dcr_opt.solution import Problem

#: The count of an open-ended search (ILS iterations, MARL episodes) given a time limit and
#: no count: the limit alone ends the run.
UNLIMITED = 2**62
#: Seconds of work per call of a compiled search loop: the deadline is checked, and a
#: signal handled, between calls.
CHUNK_S = 0.05


def resolve_count(name: str, count: int | None, time_limit: float | None,
                  default: int) -> int:
    """The count of an open-ended search (``iterations``, ``episodes``): ``count`` when
    given; else, with a time limit, as many as the limit allows (the limit stops the run,
    as PyVRP's ``MaxRuntime``); else ``default``."""
    from dcr_opt.options import check_int

    if count is not None:
        return check_int(name, count, low=0)
    return UNLIMITED if time_limit is not None else default


class Collector:
    """Tracks what is still uncollected and each location's marginal prize.

    For BC-TSP a stop collects only itself; for BC-CSP every sensor within ``Tr`` of
    it. ``gain[i]`` is the packets a stop at ``i`` would add now, so nothing is counted
    twice. Start and end are collected from the outset.
    """

    def __init__(self, instance: Instance, problem: Problem) -> None:
        self.instance = instance
        self.csp = problem is Problem.CSP
        self.packets = instance.packets.astype(np.float64)
        self.collected = np.zeros(instance.size, dtype=bool)
        if self.csp:
            self.cover = instance.covers
            self.gain = self.cover.astype(np.float64) @ self.packets
        else:
            self.gain = self.packets.copy()
        self.total = 0.0
        for v in {instance.start, instance.end}:
            self.visit(v)

    def visit(self, i: int) -> float:
        """Collect at stop ``i``; return the packets added."""
        if self.csp:
            newly = self.cover[i] & ~self.collected
            added = float(self.packets[newly].sum())
            if added or newly.any():
                self.gain -= self.cover[:, newly].astype(np.float64) @ self.packets[newly]
                self.collected |= newly
        else:
            added = 0.0 if self.collected[i] else float(self.packets[i])
            self.collected[i] = True
            self.gain[i] = 0.0
        self.total += added
        return added


def collects(instance: Instance, problem: Problem) -> np.ndarray:
    """``m[i, j]``: a stop at ``i`` collects location ``j`` (BC-TSP: only ``i`` itself)."""
    return instance.covers if problem is Problem.CSP else np.eye(instance.size, dtype=bool)


def feasible_mask(instance: Instance, here: int, remaining: float,
                  unvisited: np.ndarray) -> np.ndarray:
    """Budget-feasible nodes: unvisited ``u`` with ``d(here, u) + d(u, end) <= remaining``."""
    d = instance.dist
    return unvisited & (d[here] + d[:, instance.end] <= remaining)


def csr(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row pointers and column indices (int64) of a boolean matrix's true entries."""
    rows, cols = np.nonzero(mask)
    ptr = np.zeros(mask.shape[0] + 1, dtype=np.int64)
    np.add.at(ptr, rows + 1, 1)
    return np.cumsum(ptr), cols.astype(np.int64)
