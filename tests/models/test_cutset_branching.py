"""Cut-set branching (``models/cutset_branching.py``): its sets, its disjunction's
validity on every route, its choice, and SCIP's proofs when it branches."""

from __future__ import annotations

import itertools

import pytest

from dcr_opt import Instance, solve
from dcr_opt.models.settings import ExactSettings
from dcr_opt.solution import Status

NEAR = [(1, 100, 30, 9), (2, 130, -40, 8), (3, 60, 80, 9), (4, 150, 60, 8)]
FAR = [(5, 1000, 0, 20), (6, 1000, 200, 24), (7, 1000, 400, 28), (8, 1200, 0, 22),
       (9, 1200, 200, 26), (10, 1200, 400, 30), (11, 1400, 0, 25), (12, 1400, 200, 27)]


def _clusters(near=NEAR, far=FAR) -> Instance:
    """A cluster of cheap stops by the depot and a cluster of rich ones 1 km away."""
    return Instance.from_points("clusters", (0, 0), [*near, *far])


def _holds(cond, val) -> bool:
    lhs = sum(c * val(v) for c, v in cond.terms)
    return ((cond.lo is None or lhs >= cond.lo - 1e-9)
            and (cond.up is None or lhs <= cond.up + 1e-9))


def _value(v) -> float:
    return 0.0 if v.value is None else float(v.value)


def test_the_candidates_are_the_far_sets_and_the_clusters():
    from dcr_opt.models import lazy
    from dcr_opt.models.cutset_branching import candidate_sets

    inst = _clusters()
    m = lazy.build_model(inst, "tsp", 3000.0)
    sets = candidate_sets(m.dcr)
    far = frozenset(inst.index_of[i] for i, *_ in FAR)
    near = frozenset(inst.index_of[i] for i, *_ in NEAR)
    stops = frozenset(m.dcr.stops)
    assert far in sets and near in sets  # a far set and a cluster (both, here)
    assert all(2 <= len(s) < len(stops) and s <= stops for s in sets)
    assert len(sets) == len(set(sets))


def test_every_route_satisfies_one_child_of_every_candidate():
    """A route crosses a set's boundary an even number of times: it leaves the set alone
    (first child) or enters it and crosses twice or more (second child)."""
    from dcr_opt.models import lazy
    from dcr_opt.models.cutset_branching import candidate_sets, cutset_children

    inst = _clusters(NEAR[:3], FAR[:3])
    m = lazy.build_model(inst, "tsp", 1e6)  # every edge is in the model
    stops = list(m.dcr.stops)
    sets = candidate_sets(m.dcr)
    children = [cutset_children(m, s) for s in sets]
    routes = 0
    for k in range(1, len(stops) + 1):  # and the empty route crosses nothing
        for order in itertools.permutations(stops, k):
            lazy.set_start(m, [inst.start, *order, inst.end])
            routes += 1
            for subset, kids in zip(sets, children, strict=True):
                inside = [v in subset for v in order]
                ok = [all(_holds(c, _value) for c in kid) for kid in kids]
                assert ok[0] == (not any(inside)) and ok[1] == any(inside), (order, subset)
    assert routes == sum(len(list(itertools.permutations(stops, k)))
                         for k in range(1, len(stops) + 1))


def test_it_branches_on_a_fractional_trip_to_the_far_cluster_only():
    from dcr_opt.models import lazy
    from dcr_opt.models.cutset_branching import choose_cutset

    inst = _clusters()
    m = lazy.build_model(inst, "tsp", 3000.0)
    far = [inst.index_of[i] for i in (5, 8, 9, 6)]
    lazy.set_start(m, [inst.start, *far, inst.end])
    assert choose_cutset(m, _value) is None  # a route: every crossing is 0 or 2

    def half(v):  # half of that trip, half of staying at the depot
        return _value(v) / 2

    chosen = choose_cutset(m, half)
    assert chosen is not None and set(far) <= chosen
    assert not chosen & {inst.index_of[i] for i, *_ in NEAR}


@pytest.mark.parametrize("budget", [2600.0, 2900.0])
def test_scip_branches_on_cut_sets_and_proves_the_brute_force_optimum(
        monkeypatch, tmp_path, optimum, budget):
    """With the fractional separation switched off, SCIP's LPs cross the far cluster's
    boundary fractionally and the back end branches on the cut set; the proof is still the
    brute-force optimum (the GSECs of integral solutions keep it exact)."""
    from dcr_opt.models import scip_backend, separation

    monkeypatch.setattr(separation, "separate_lazy", lambda m, val: [])
    children = {}
    real = scip_backend.ScipBackend._outcome

    def outcome(self):
        path = tmp_path / "stats.txt"
        self.translation.scip.writeStatistics(str(path))
        line = next(ln for ln in path.read_text().splitlines()
                    if ln.split(":")[0].strip() == "dcr_disjunction")
        children["n"] = int(line.split()[-1])
        return real(self)

    monkeypatch.setattr(scip_backend.ScipBackend, "_outcome", outcome)
    inst = _clusters()
    # the tree's improving-route rows (off by default) would close those LPs before SCIP
    # branches
    r = solve(inst, "tsp", budget, "lazy", solver="scip", warm_start="none",
              settings={"tree_improving_rows": False})
    assert r.status is Status.OPTIMAL and r.objective == optimum(inst, "tsp", budget)
    assert children["n"] > 0


def test_bc_csp_and_the_switch_leave_the_branching_to_scip(monkeypatch):
    from dcr_opt.models import cutset_branching, lazy

    inst = _clusters()
    m = lazy.build_model(inst, "tsp", 3000.0)

    def half(v):
        return _value(v) / 2

    lazy.set_start(m, [inst.start, *(inst.index_of[i] for i in (5, 8)), inst.end])
    assert cutset_branching.branch(m, half) is not None
    off = lazy.build_model(inst, "tsp", 3000.0, ExactSettings(cutset_branching=False))
    lazy.set_start(off, [inst.start, *(inst.index_of[i] for i in (5, 8)), inst.end])
    assert cutset_branching.branch(off, half) is None
    csp = lazy.build_model(inst.with_transmission_range(50.0), "csp", 3000.0)
    lazy.set_start(csp, [inst.start, *(inst.index_of[i] for i in (5, 8)), inst.end])
    assert cutset_branching.branch(csp, half) is None


def test_candidates_on_a_model_whose_last_stop_has_no_edge(grid_cases):
    """The priced root may leave a stop without edges; the membership matrix was sized by
    the largest edge end, and a candidate holding a larger stop raised IndexError (in
    SCIP's branching callback, which ended d198-gen2's solve at the root)."""
    from dcr_opt.models import lazy
    from dcr_opt.models.cutset_branching import CutsetCandidates, choose_cutset
    from dcr_opt.models.data import FormulationData
    from dcr_opt.solution import Problem

    inst, budget = grid_cases["n12-s0"]
    data = FormulationData(inst, Problem.TSP, budget)
    last = max(data.stops)
    edges = [e for e in lazy._edges(data) if last not in e]
    m = lazy.build_model(inst, "tsp", budget, edges=edges)
    cands = CutsetCandidates(m)
    assert any(last in s for s in cands.sets)
    choose_cutset(m, lambda v: 0.5)  # every crossing open: the whole matrix is read
