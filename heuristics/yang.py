"""Spanning-tree covering algorithm of Yang et al. (2013), budget-constrained.

Polling points are chosen greedily like Prim's algorithm grows a tree: the cost of a
candidate is its distance to the nearest point already chosen (the depot first), and the
next point minimises ``cost / |newly covered sensors|`` (``yang``) or
``cost / newly covered packets`` (``yang-packets``, the thesis's criterion). Each
chosen point is inserted into the tour at its cheapest position (2-opt shortens the
tour after every fifth point and at the end; both are the compiled moves of
:mod:`.kernels` that the ILS uses, with every node a neighbour, so the insertion
is the exact cheapest one); a candidate whose insertion would break
the budget is passed over,
and the algorithm stops when no candidate fits. For BC-TSP a point covers only itself.
"""

from __future__ import annotations

import numpy as np

from dcr_opt.compiled import compile_notice
from dcr_opt.instance import Instance
from dcr_opt.registry import MethodKind, register_method
from dcr_opt.solution import Problem, Result, budget_cap

from . import kernels as gk
from .common import Collector, collects


def yang_route(instance: Instance, problem: Problem, budget: float, *,
               by_packets: bool = False) -> list[int]:
    """Route (indices, start to end) of the budget-constrained spanning-tree covering."""
    from .kernel_data import kernel_data

    data = kernel_data(instance, problem, neighbours=instance.size - 1)
    dist = data.dist
    st = gk.new_state(data, instance.start, instance.end)
    col = Collector(instance, problem)
    covers = collects(instance, problem)
    cap = budget_cap(budget)
    chosen = np.zeros(instance.size, dtype=bool)
    chosen[[instance.start, instance.end]] = True
    tree_dist = np.minimum(dist[instance.start], dist[instance.end])
    sensors = instance.sensors
    while True:
        cand = sensors[~chosen[sensors] & (col.gain[sensors] > 0)]
        if cand.size == 0:
            break
        if by_packets:
            newly = col.gain[cand]
        else:
            newly = (covers[cand] & ~col.collected[None, :]).sum(axis=1).astype(float)
        alpha = tree_dist[cand] / np.maximum(newly, 1e-12)
        extra, pos = gk.insertions(data, st, np.ascontiguousarray(cand, dtype=np.int64))
        fits = st.fmeta[gk.LEN] + extra <= cap
        if not fits.any():
            break
        idx = np.flatnonzero(fits)
        best = idx[np.lexsort((cand[idx], alpha[idx]))[0]]
        v = int(cand[best])
        gk.insert(data, st, int(pos[best]), v)
        if st.meta[gk.K] % 5 == 0:  # 2-opt every fifth point keeps n = 1000 well under 1 s
            gk.two_opt_all(data, st)
        chosen[v] = True
        col.visit(v)
        tree_dist = np.minimum(tree_dist, dist[v])
    gk.two_opt_all(data, st)
    return [int(u) for u in st.route[:st.meta[gk.K]]]


def warm_up(options: dict | None = None) -> None:
    """Compile (or load from the cache) the kernels Yang's algorithm calls, off the clock."""
    from .ils import warm_up_instance

    inst = warm_up_instance()
    with compile_notice("local search"):
        for problem in Problem:
            yang_route(inst, problem, 3.0)


def _yang(instance: Instance, problem: Problem, budget: float, by_packets: bool,
          name: str) -> Result:
    route = yang_route(instance, problem, budget, by_packets=by_packets)
    return Result.from_route(instance, problem, budget, instance.to_ids(route), method=name)


@register_method("yang", kind=MethodKind.HEURISTIC, prepare=warm_up,
                 summary="Yang et al. spanning-tree covering, cost / newly covered sensors")
def yang(instance: Instance, problem: Problem, budget: float) -> Result:
    """Budget-constrained spanning-tree covering (Yang et al. 2013): sensor counts.

    Parameters
    ----------
    instance, problem, budget
        The instance, ``Problem.TSP`` or ``Problem.CSP``, and the budget as a distance.

    Returns
    -------
    Result
        A validated closed (or start-end) route within the budget.

    Notes
    -----
    Each step scores every candidate (:math:`O(n \\cdot k)` for the insertion costs of a
    tour of ``k`` points, cached between steps); every fifth step runs 2-opt on the tour,
    :math:`O(k n)` a pass (every node a neighbour).
    The thesis's simulator cut the tree at the first MST edge where twice the tree cost
    exceeded the budget; this version grows a real tour and checks its length.

    References
    ----------
    Z. Yang et al., *Spanning-tree based covering for data gathering*, 2013, as used
    in the thesis, chapter 4.

    Examples
    --------
    >>> from dcr_opt import Instance
    >>> inst = Instance.from_points("y", (0, 0), [(1, 1, 0, 5), (2, 2, 0, 1), (3, 0, 5, 9)],
    ...                             transmission_range=1.0)
    >>> yang(inst, Problem.CSP, 4.0).route
    (0, 1, 0)
    """
    return _yang(instance, problem, budget, False, "yang")


@register_method("yang-packets", kind=MethodKind.HEURISTIC, prepare=warm_up,
                 summary="Yang's algorithm with the thesis's criterion: cost / new packets")
def yang_packets(instance: Instance, problem: Problem, budget: float) -> Result:
    """Yang's spanning-tree covering with the thesis's criterion, newly covered packets.

    Parameters
    ----------
    instance, problem, budget
        The instance, ``Problem.TSP`` or ``Problem.CSP``, and the budget as a distance.

    Returns
    -------
    Result
        A validated route within the budget.

    Notes
    -----
    As :func:`yang`, with ``alpha = cost / newly covered packets`` (thesis Fig. 25).

    References
    ----------
    Thesis, chapter 4.

    Examples
    --------
    >>> from dcr_opt import Instance
    >>> inst = Instance.from_points("y", (0, 0), [(1, 1, 0, 5), (2, 2, 0, 1), (3, 0, 5, 9)],
    ...                             transmission_range=1.0)
    >>> yang_packets(inst, Problem.TSP, 4.0).route
    (0, 2, 1, 0)
    """
    return _yang(instance, problem, budget, True, "yang-packets")
