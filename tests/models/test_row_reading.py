"""How the in-tree separation reads rows and values (``models/linear.py``, ``lazy.add_gsec``,
``exact_run.lp_route``): the fast paths give what the general ones give."""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import numpy as np
import pyomo.environ as pyo
import pytest
from pyomo.core.expr.numeric_expr import LinearExpression

from dcr_opt import Instance, generate
from dcr_opt.models import exact_run, lazy, linear


def _repn_read(c):
    """``row_bounds`` through Pyomo's standard repn, as every row was read before."""
    const, terms = linear.linear(c.body)
    lo = None if c.lower is None else pyo.value(c.lower) - const
    up = None if c.upper is None else pyo.value(c.upper) - const
    return terms, lo, up


def _same_read(a, b):
    (ta, loa, upa), (tb, lob, upb) = a, b
    return ([(c, id(v)) for c, v in ta] == [(c, id(v)) for c, v in tb]
            and loa == lob and upa == upb)


def test_a_linear_expression_row_is_read_as_pyomo_reads_it():
    m = pyo.ConcreteModel()
    m.x = pyo.Var(range(6), bounds=(0, 1))
    m.p = pyo.Param(initialize=3.0, mutable=True)
    m.c = pyo.ConstraintList()
    xs = [m.x[i] for i in range(6)]
    plain = m.c.add(LinearExpression(linear_coefs=[1.0, -1.0, 2.0], linear_vars=xs[:3]) <= 0)
    assert linear._plain_linear(plain.body) is not None
    rows = [plain,
            # the cases the fast path leaves to Pyomo: a repeated variable (Pyomo merges the
            # terms, here to nothing), a fixed one (a constant), a zero or a Param coefficient
            m.c.add(LinearExpression(linear_coefs=[1.0, -1.0], linear_vars=[xs[0], xs[0]])
                    <= 1),
            m.c.add(LinearExpression(linear_coefs=[1.0, 1.0], linear_vars=xs[3:5]) >= 1),
            m.c.add(LinearExpression(linear_coefs=[0.0, 1.0], linear_vars=xs[:2]) <= 1),
            m.c.add(LinearExpression(linear_coefs=[m.p, 1.0], linear_vars=xs[:2]) <= 2)]
    m.x[4].fix(1)
    for c in rows[1:]:
        assert linear._plain_linear(c.body) is None
    for c in rows:
        assert _same_read(linear.row_bounds(c), _repn_read(c))
    assert linear.row_bounds(rows[2])[1] == 0.0  # 1 - the fixed x[4]


def _old_gsec(m, subset, k, covered=False):
    """``add_gsec`` as it was written with Pyomo sums (the rows SCIP received then)."""
    cut, inner = lazy.edge_masks(m, subset)
    need = m.z[k] if covered else m.y[k]
    if np.count_nonzero(inner) + len(subset) < np.count_nonzero(cut):
        return m.gsec.add(sum(m.x[e] for e in lazy.unfixed(m, inner))
                          <= sum(m.y[v] for v in sorted(subset) if covered or v != k)
                          - (need if covered else 0))
    return m.gsec.add(sum(m.x[e] for e in lazy.unfixed(m, cut)) >= 2 * need)


@pytest.mark.parametrize("problem", ["tsp", "csp"])
def test_gsec_rows_are_the_rows_the_pyomo_sums_gave(problem):
    """Term for term, in order, with the same sides: SCIP gets the same rows."""
    inst = generate(9, 1000, 1000, seed=3, transmission_range=300)
    m = lazy.build_model(inst, problem, 2500.0)
    lazy.edge_masks(m, frozenset())  # the edge lists
    for e in list(m.E)[::4]:
        m.x[e].setub(0)  # some edges fixed out, as reduced-cost fixing does
    stops = list(m.V)
    checked = 0
    for r in (2, 3, 5, 7):  # (one stop: the degree equation, never separated)
        for subset in itertools.islice(itertools.combinations(stops, r), 6):
            s = frozenset(subset)
            keys = [(s, k) for k in s]
            if problem == "csp":
                keys += [(s, j, True) for j in m.J if set(m.dcr.cover[j]) <= s][:2]
            for key in keys:
                new, old = lazy.add_gsec(m, *key), _old_gsec(m, *key)
                assert _same_read(linear.row_bounds(new), _repn_read(old)), key
                checked += 1
    assert checked > 50


def _reference_rounding(inst, m, val):
    left = {v for v in m.V if val(m.y[v]) >= 0.5}
    if not left:
        return None
    route, here = [m.dcr.s], m.dcr.s
    while left:
        here = min(left, key=lambda v: (inst.dist[here, v], v))
        left.discard(here)
        route.append(here)
    return [*route, m.dcr.t]


@pytest.mark.parametrize("seed", range(8))
def test_lp_rounding_is_nearest_neighbour_with_ties_to_the_smaller_index(seed):
    rng = np.random.default_rng(seed)
    base = generate(10, 1000, 1000, seed=seed)
    # co-located sensors: equal distances, which the smaller index wins
    pts = [(int(i), *(base.xy[j] if j % 3 else base.xy[1]), int(base.packets[j]))
           for j, i in enumerate(base.ids) if j > 0]
    inst = Instance.from_points("ties", tuple(base.xy[0]), pts)
    m = lazy.build_model(inst, "tsp", 1e9)
    ys = {id(m.y[v]): float(rng.random()) for v in m.V}
    val = lambda v: ys.get(id(v), 0.0)  # noqa: E731
    run = SimpleNamespace(model=m, instance=inst)
    assert exact_run.lp_route(run, val) == _reference_rounding(inst, m, val)
    none = lambda v: 0.0  # noqa: E731
    assert exact_run.lp_route(run, none) is None
