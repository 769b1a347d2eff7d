"""Greedy 1 and Greedy 2 of the thesis (Algorithms 1 and 2), for BC-TSP and BC-CSP."""

from __future__ import annotations

import time

import numpy as np

from dcr_opt.instance import Instance
from dcr_opt.registry import MethodKind, register_method
from dcr_opt.solution import Problem, Result, budget_cap

from .common import Collector, feasible_mask


def _finish(instance: Instance, problem: Problem, budget: float, route: list[int],
            method: str) -> Result:
    route = route + [instance.end]
    return Result.from_route(instance, problem, budget, instance.to_ids(route), method=method)


def greedy1_route(instance: Instance, problem: Problem, budget: float) -> list[int]:
    """Route (indices, without the end node) of Greedy 1."""
    col = Collector(instance, problem)
    sens = instance.sensors
    # Sort once by prize, descending (stable: ties keep index order), as in line 2.
    order = sens[np.argsort(-col.gain[sens], kind="stable")]
    here, left = instance.start, budget_cap(budget)
    d = instance.dist
    route = [here]
    end = instance.end
    for v in order:  # one pass over the sorted nodes (lines 3-12)
        if col.gain[v] <= 0:
            continue  # nothing left to collect there (BC-CSP: already covered)
        if d[here, v] + d[v, end] <= left:
            left -= d[here, v]
            col.visit(v)
            route.append(int(v))
            here = int(v)
    return route


@register_method("greedy1", kind=MethodKind.HEURISTIC,
                 summary="Thesis Algorithm 1: one pass over nodes by descending prize")
def greedy1(instance: Instance, problem: Problem, budget: float) -> Result:
    """Greedy 1: visit budget-feasible nodes in descending order of their prize.

    Parameters
    ----------
    instance, problem, budget
        The instance, ``Problem.TSP`` or ``Problem.CSP``, and the budget as a distance.

    Returns
    -------
    Result
        A validated route from start to end.

    Notes
    -----
    One pass over the sensors sorted by prize (for BC-CSP, the packets within ``Tr``);
    a node is taken when it is budget-feasible from the current position,
    ``d(r, v) + d(v, t) <= B``, and still adds packets (BC-CSP: sensors already
    covered are not counted again). :math:`O(n \\log n)` plus the coverage updates.

    References
    ----------
    *Data preservation in robotic sensor networks: a budget-constrained covering salesman
    approach* (the source thesis), chapter 4, Algorithm 1.

    Examples
    --------
    >>> from dcr_opt import Instance
    >>> inst = Instance.from_points("toy", (0, 0), [(1, 1, 0, 5), (2, 0, 3, 9)])
    >>> greedy1(inst, Problem.TSP, 6.5).route
    (0, 2, 0)
    """
    return _finish(instance, problem, budget, greedy1_route(instance, problem, budget), "greedy1")


def greedy2_route(instance: Instance, problem: Problem, budget: float, *,
                  deadline: float | None = None) -> list[int]:
    """Route (indices, without the end node) of Greedy 2; with a ``deadline``
    (``time.perf_counter()`` value) it stops there with the route built so far."""
    col = Collector(instance, problem)
    d = instance.dist
    unvisited = np.zeros(instance.size, dtype=bool)
    unvisited[instance.sensors] = True
    here, left = instance.start, budget_cap(budget)
    route = [here]
    while deadline is None or time.perf_counter() < deadline:
        cand = feasible_mask(instance, here, left, unvisited) & (col.gain > 0)
        if not cand.any():
            break
        idx = np.flatnonzero(cand)
        w = d[here, idx]
        p = col.gain[idx]
        with np.errstate(divide="ignore"):
            ratio = np.where(w > 0, p / np.where(w > 0, w, 1.0), np.inf)
        # Largest ratio; co-located nodes (w = 0) first; ties by larger prize, then index.
        best = idx[np.lexsort((idx, -p, -ratio))[0]]
        left -= d[here, best]
        col.visit(best)
        unvisited[best] = False
        route.append(int(best))
        here = int(best)
    return route


@register_method("greedy2", kind=MethodKind.HEURISTIC,
                 summary="Thesis Algorithm 2: next node with the largest prize/distance ratio")
def greedy2(instance: Instance, problem: Problem, budget: float) -> Result:
    """Greedy 2: always move to the budget-feasible node with the largest prize/distance ratio.

    Parameters
    ----------
    instance, problem, budget
        The instance, ``Problem.TSP`` or ``Problem.CSP``, and the budget as a distance.

    Returns
    -------
    Result
        A validated route from start to end.

    Notes
    -----
    ``pcr(r, v) = p_v / w(r, v)`` where ``p_v`` is what a stop at ``v`` adds now
    (BC-CSP: uncollected packets within ``Tr``). A co-located node (``w = 0``) with a
    positive prize ranks first; nodes that add nothing are never visited, so zero
    prizes never enter a division. :math:`O(n^2)` time.

    References
    ----------
    Thesis, chapter 4, Algorithm 2.

    Examples
    --------
    >>> from dcr_opt import Instance
    >>> inst = Instance.from_points("toy", (0, 0), [(1, 1, 0, 5), (2, 0, 3, 9)])
    >>> greedy2(inst, Problem.TSP, 10).route
    (0, 1, 2, 0)
    """
    return _finish(instance, problem, budget, greedy2_route(instance, problem, budget), "greedy2")
