"""Lazy subtour-cut formulation (Fischetti, Salazar-Gonzalez & Toth 1998) of BC-TSP / BC-CSP.

Undirected edges ``x[e]``, visit variables ``y[v]``, degree ``x(delta(v)) = 2 y[v]``, logical
cuts ``x[e] <= y[v]``, the budget row, conflict rows (at most one stop of a set no route
within the budget can visit two of), and generalized subtour elimination constraints
(GSECs) ``x(delta(S)) >= 2 y[k]`` for sensor sets ``S`` and ``k`` in ``S``, added to
``m.gsec`` only when violated (see :mod:`dcr_opt.models.separation` and
:mod:`dcr_opt.models.driver`).

Closed tours (start = end): depot edges take values in {0, 1, 2} so that a tour through a
single sensor uses its depot edge twice, and the depot's degree is ``2 y0`` with ``y0`` in
{0, 1} so that the empty tour stays feasible. Start != end: the start and end have degree 1;
the route is a path, and an edge joining them directly is the empty route.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from typing import Any, NamedTuple

import networkx as nx
import numpy as np
import pyomo.environ as pyo
from pyomo.core.expr.numeric_expr import LinearExpression, MonomialTermExpression

from dcr_opt.errors import DcrError
from dcr_opt.instance import Instance
from dcr_opt.solution import Problem

from . import linear
from .data import FormulationData
from .improving import LeaveSet
from .objective import add_objective, set_cover_start
from .settings import DEFAULT, ExactSettings


def _edges(data: FormulationData, only: Collection[tuple[int, int]] | None = None
           ) -> list[tuple[int, int]]:
    nodes = data.nodes
    a, b = data.edge_positions
    out = [(nodes[i], nodes[j]) for i, j in zip(a.tolist(), b.tolist(), strict=True)]
    if only is not None:
        keep = set(only)
        out = [e for e in out if e in keep]
    return out


def build_model(instance: Instance, problem: Problem | str, budget: float,
                settings: ExactSettings = DEFAULT,
                edges: Collection[tuple[int, int]] | None = None) -> pyo.ConcreteModel:
    """Build the undirected orienteering model without subtour cuts.

    Parameters
    ----------
    instance
        The problem data (symmetric distances).
    problem
        ``"tsp"`` or ``"csp"``.
    budget
        Budget as a distance.
    settings
        The formulation's switches (:class:`.settings.ExactSettings`: conflict rows, lazy
        logical rows, the stops' branching priority); kept on the model as
        ``m.dcr_settings`` for the separation and the branching.
    edges
        Only these of the usable edges (``(i, j)`` in the order of
        :attr:`.FormulationData.nodes`): the edges the priced root kept
        (:mod:`.priced_root`), so the model holds the routes better than its incumbent.
        ``None`` for every usable edge.

    Returns
    -------
    pyomo.environ.ConcreteModel
        With ``x`` (edges), ``y`` (stops), ``z`` (BC-CSP), ``packets``, the empty
        ``ConstraintList`` objects ``gsec`` and ``path_cut`` that the cut loop fills, the
        local suffix ``branch_priority`` (``settings.stop_priority`` on every ``y``) and the
        local suffix ``lazy_row`` (1 on every logical row, with
        ``settings.lazy_logical_rows``);
        ``m.dcr`` holds the data.

    Notes
    -----
    Edges no route within the budget can use are left out, and each conflict clique of
    stops (:attr:`FormulationData.conflict_cliques`) is the row ``m.conflict[c]``:
    ``y(C) <= y0`` (closed) or ``y(C) <= 1``. :math:`O(n^2)` edges and rows.

    References
    ----------
    M. Fischetti, J. J. Salazar-Gonzalez and P. Toth, *Solving the orienteering problem
    through branch-and-cut*, INFORMS Journal on Computing 10 (1998) 133-148.

    Examples
    --------
    >>> from dcr_opt import Instance
    >>> inst = Instance.from_points("toy", (0, 0), [(1, 3, 4, 10), (2, 6, 8, 5)])
    >>> m = build_model(inst, "tsp", 20.0)
    >>> sorted(m.E)
    [(0, 1), (0, 2), (1, 2)]
    """
    data = FormulationData(instance, Problem.parse(problem), float(budget))
    if not data.symmetric:
        raise DcrError("the lazy formulation needs symmetric distances; use mtz")
    s, t = data.s, data.t
    d = instance.dist
    m = pyo.ConcreteModel(name=f"lazy[{instance.name}]")
    m.dcr = data
    m.V = pyo.Set(initialize=data.stops, ordered=True)
    m.E = pyo.Set(initialize=_edges(data, edges), dimen=2, ordered=True)

    def x_bounds(m, i, j):
        return (0, 2) if data.closed and s in (i, j) else (0, 1)

    m.x = pyo.Var(m.E, within=pyo.NonNegativeIntegers, bounds=x_bounds)
    m.y = pyo.Var(m.V, within=pyo.Binary)
    incident: dict[int, list] = {v: [] for v in data.nodes}
    for e in m.E:
        incident[e[0]].append(e)
        incident[e[1]].append(e)

    def degree_rule(m, v):
        return sum(m.x[e] for e in incident[v]) == 2 * m.y[v]

    m.degree = pyo.Constraint(m.V, rule=degree_rule)
    if data.closed:
        m.y0 = pyo.Var(within=pyo.Binary)  # the tour leaves the depot at all
        m.depot_degree = pyo.Constraint(expr=sum(m.x[e] for e in incident[s]) == 2 * m.y0)
        m.link = pyo.Constraint(m.V, rule=lambda m, v: m.y[v] <= m.y0)
    else:
        m.start_degree = pyo.Constraint(expr=sum(m.x[e] for e in incident[s]) == 1)
        m.end_degree = pyo.Constraint(expr=sum(m.x[e] for e in incident[t]) == 1)

    sensor_edges = [(i, j) for i, j in m.E if i in data.stops and j in data.stops]
    m.SE = pyo.Set(initialize=sensor_edges, dimen=2, ordered=True)
    m.logical_i = pyo.Constraint(m.SE, rule=lambda m, i, j: m.x[i, j] <= m.y[i])
    m.logical_j = pyo.Constraint(m.SE, rule=lambda m, i, j: m.x[i, j] <= m.y[j])
    m.budget = pyo.Constraint(rule=lambda m: sum(float(d[i, j]) * m.x[i, j] for i, j in m.E)
                              <= data.cap if len(m.E) else pyo.Constraint.Skip)
    cliques = data.conflict_cliques if settings.conflict_rows else ()
    m.conflict = pyo.Constraint(range(len(cliques)), rule=lambda m, c: sum(
        m.y[v] for v in cliques[c]) <= (m.y0 if data.closed else 1))
    m.gsec = pyo.ConstraintList()
    m.path_cut = pyo.ConstraintList()
    add_objective(m, data)
    # a hint for back ends that branch themselves (``linear.branch_priorities``)
    m.branch_priority = pyo.Suffix(direction=pyo.Suffix.LOCAL, datatype=pyo.Suffix.INT)
    m.branch_priority.set_value(m.y, settings.stop_priority, expand=True)
    m.dcr_settings = settings
    if settings.lazy_logical_rows:  # a hint for back ends with lazy rows (``linear.lazy_rows``)
        m.lazy_row = pyo.Suffix(direction=pyo.Suffix.LOCAL, datatype=pyo.Suffix.INT)
        m.lazy_row.set_value(m.logical_i, 1, expand=True)
        m.lazy_row.set_value(m.logical_j, 1, expand=True)
    return m


class InfeasiblePath(NamedTuple):
    """A path of stops, in order, that no route within the budget contains."""

    nodes: tuple[int, ...]


def add_cut(m: pyo.ConcreteModel, *key: Any) -> Any:
    """Add the cut a separation key names (:func:`add_path_cut` for ``(InfeasiblePath,)``,
    :func:`add_leave_row` for ``(LeaveSet,)``, :func:`add_gsec` for ``(S, k)`` and
    ``(S, j, True)``); return it."""
    if isinstance(key[0], InfeasiblePath):
        return add_path_cut(m, key[0].nodes)
    if isinstance(key[0], LeaveSet):
        return add_leave_row(m, key[0].inside)
    return add_gsec(m, *key)


def add_path_cut(m: pyo.ConcreteModel, path: Sequence[int]) -> Any:
    """Add the infeasible-path inequality of ``path = (v1, ..., vk)``; return it.

    ``sum x[v_i, v_{i+1}] <= y[v2] + ... + y[v_{k-1}]``, valid when no route within the
    budget contains the whole path. On a route, the path's edges that it uses form
    node-disjoint segments; a segment of ``e`` edges visits ``e + 1`` stops of the path, of
    which only ``v1`` and ``vk`` are not inner stops, and a single segment holding both is
    the whole path. So the inner stops visited are at least the edges used. Edges fixed to
    0 are left out of the row.
    """
    edges = [_edge(m, a, b) for a, b in zip(path[:-1], path[1:], strict=True)]
    terms = [m.x[e] for e in edges if m.x[e].ub != 0]
    return m.path_cut.add(sum(terms) <= sum(m.y[v] for v in path[1:-1]))


def add_leave_row(m: pyo.ConcreteModel, inside: frozenset[int]) -> Any:
    """Add ``x(delta(W)) >= 2`` for a set ``W`` (start and end in it) that every route better
    than the incumbent leaves (:mod:`.improving`); return it. Only a model that holds the
    routes better than the incumbent (a restricted run) takes it. Fixed edges keep their
    terms (their value is 0); a set no edge leaves is an error."""
    cut, _ = edge_masks(m, inside)
    ev = m.edge_vars
    xs = [ev[i] for i in np.flatnonzero(cut).tolist()]
    if not xs:
        raise DcrError("no edge of the model leaves the set of an improving-route row")
    return m.gsec.add(LinearExpression(args=xs) >= 2)


def _edge(m: pyo.ConcreteModel, i: int, j: int) -> tuple[int, int]:
    """The key of the undirected edge ``ij`` in ``m.x``; KeyError if the model has none."""
    e = (i, j) if (i, j) in m.x else (j, i)
    if e not in m.x:
        raise KeyError(f"edge {i}-{j} is not in the model")
    return e


def add_gsec(m: pyo.ConcreteModel, subset: frozenset[int], k: int,
             covered: bool = False) -> Any:
    """Add the GSEC of a set ``S`` of stops and ``k`` in ``S``; return it.

    ``x(delta(S)) >= 2 y[k]`` or, when it has fewer terms, the equivalent (by the degree
    equations) ``x(E(S)) <= y(S) - y[k]``: a small ``S`` in a large graph has far fewer
    inner edges than cut edges, and sparse rows keep every LP of the cut loop fast
    (the form is chosen on the edge counts before fixed edges are dropped). With
    ``covered`` (BC-CSP), ``k`` is a sensor whose covering stops are all in ``S`` and the
    row is the covering cut ``x(delta(S)) >= 2 z[k]`` (or ``x(E(S)) <= y(S) - z[k]``).
    Edges fixed to 0 are left out of the row.
    """
    cut, inner = edge_masks(m, subset)
    need = m.z[k] if covered else m.y[k]
    # The rows are built as the linear expressions they are (as ``sum(x) <= sum(y) - need``
    # and ``sum(x) >= 2 need`` would read, terms in the same order, a term of coefficient
    # 1 as its bare variable, as Pyomo's sums keep it): a separation round adds many, and
    # Pyomo's generic sums cost several times more.
    if np.count_nonzero(inner) + len(subset) < np.count_nonzero(cut):
        xs = unfixed_vars(m, inner)
        ys = [m.y[v] for v in sorted(subset) if covered or v != k]
        if not xs:  # every inner edge fixed out: the row Pyomo made of ``0 <= y(S) - ...``
            return m.gsec.add(LinearExpression(
                args=ys + ([_times(-1.0, need)] if covered else [])) >= 0)
        return m.gsec.add(LinearExpression(
            args=xs + [_times(-1.0, v) for v in ys] + ([need] if covered else [])) <= 0)
    xs = unfixed_vars(m, cut)
    return m.gsec.add(LinearExpression(
        args=[_times(2.0, need), *(_times(-1.0, v) for v in xs)]) <= 0)


def _times(coef: float, v: Any) -> MonomialTermExpression:
    return MonomialTermExpression((coef, v))


def edge_masks(m: pyo.ConcreteModel, subset: frozenset[int]) -> tuple[np.ndarray, np.ndarray]:
    """``(cut, inner)``: boolean masks over ``m.E``'s order of the edges with one end in
    ``subset`` (``delta(S)``) and with both (``E(S)``)."""
    ends = _edge_ends(m)
    member = np.zeros(int(ends.max(initial=0)) + 1, dtype=bool)
    member[[v for v in subset if v < member.size]] = True
    a, b = member[ends[:, 0]], member[ends[:, 1]]
    return a != b, a & b


def unfixed(m: pyo.ConcreteModel, mask: np.ndarray) -> list[tuple[int, int]]:
    """The edges of ``mask`` (over :func:`edge_masks`' order) not fixed to 0 (reduced-cost
    fixing: their term is 0)."""
    edges = m.edge_list
    return [edges[i] for i in _unfixed_positions(m, mask)]


def unfixed_vars(m: pyo.ConcreteModel, mask: np.ndarray) -> list[Any]:
    """The variables ``x[e]`` of :func:`unfixed`, in its order."""
    ev = m.edge_vars
    return [ev[i] for i in _unfixed_positions(m, mask)]


def _unfixed_positions(m: pyo.ConcreteModel, mask: np.ndarray) -> list[int]:
    """The positions in ``m.edge_list`` of :func:`unfixed`'s edges."""
    ev = m.edge_vars
    return [i for i in np.flatnonzero(mask).tolist() if ev[i].ub != 0]


def _edge_ends(m: pyo.ConcreteModel) -> np.ndarray:
    """``m.E`` as an ``(|E|, 2)`` array, kept on the model with the list ``m.edge_list``
    and the edges' variables in that order, ``m.edge_vars`` (a separation round reads every
    edge, and Pyomo's indexing costs more than the values)."""
    ends = getattr(m, "edge_ends", None)
    if ends is None:
        m.edge_list = list(m.E)
        m.edge_vars = [m.x[e] for e in m.edge_list]
        ends = m.edge_ends = np.array(m.edge_list, dtype=np.int64).reshape(-1, 2)
    return ends


def edge_values(m: pyo.ConcreteModel, val: Callable[[pyo.Var], float]
                ) -> tuple[np.ndarray, np.ndarray]:
    """``(ends, x)``: ``m.E`` as an ``(|E|, 2)`` array and ``val`` of each edge's ``x``, in
    ``m.E``'s order."""
    return _edge_ends(m), linear.values_of(val, m.edge_vars)


def route_from_values(m: pyo.ConcreteModel, val: Callable[[pyo.Var], float]
                      ) -> tuple[list[int] | None, list[list[int]]]:
    """(route through the start as indices, subtours) of an integer solution.

    The route is the depot's cycle (or the start-end path); every other connected
    component of the support graph is a subtour, returned as a list of its nodes.
    """
    data: FormulationData = m.dcr
    g = nx.MultiGraph()
    g.add_nodes_from(data.nodes)
    ends, x = edge_values(m, val)
    for i in np.flatnonzero(x > 0.5):
        for _ in range(int(round(x[i]))):
            g.add_edge(int(ends[i, 0]), int(ends[i, 1]))
    subtours = [sorted(c) for c in nx.connected_components(g)
                if data.s not in c and len(c) > 1]
    route = _walk(g, data)
    return route, subtours


def _walk(g: nx.MultiGraph, data: FormulationData) -> list[int] | None:
    """The start's cycle (closed) or the start-end path, following unused edges."""
    s, t = data.s, data.t
    if g.degree(s) == 0:
        return [s, t] if data.closed else None
    route, here, used = [s], s, set()
    while not (here == t and len(route) > 1):
        step = next(((v, k) for _, v, k in g.edges(here, keys=True)
                     if (frozenset((here, v)), k) not in used), None)
        if step is None:
            return None
        v, k = step
        used.add((frozenset((here, v)), k))
        route.append(v)
        here = v
    return route


def set_start(m: pyo.ConcreteModel, route: Sequence[int]) -> None:
    """Set variable values to a route (instance indices from start to end).

    Bounds are not checked: the driver may have fixed some of the route's variables to 0
    (reduced-cost fixing) and then does not pass the values on as a MIP start.
    """
    data: FormulationData = m.dcr
    for v in m.x.values():
        v.set_value(0)
    for v in m.y.values():
        v.set_value(0)
    for i, j in zip(route[:-1], route[1:], strict=True):
        if i == j:  # the empty closed tour (start, start): no edge
            continue
        e = _edge(m, i, j)
        m.x[e].set_value(m.x[e].value + 1, skip_validation=True)
    for v in route[1:-1]:
        m.y[v].set_value(1, skip_validation=True)
    if data.closed:
        m.y0.set_value(1 if len(route) > 2 else 0)
    set_cover_start(m, data)
