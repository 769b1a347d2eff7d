"""The compiled route moves behind ``ils``: they keep routes valid and do what they claim."""

import dataclasses

import numpy as np
import pytest

from dcr_opt import generate, solve
from dcr_opt.errors import DcrError
from dcr_opt.heuristics import kernels as gk
from dcr_opt.heuristics.common import collects
from dcr_opt.heuristics.ils import ils_route, local_optimum
from dcr_opt.heuristics.kernel_data import kernel_data, nearest
from dcr_opt.heuristics.kernels.layout import SCHED_BASE, SCHED_STEP
from dcr_opt.instance import Instance
from dcr_opt.solution import Problem, budget_cap, evaluate, route_length, route_value


def _random_route(inst, rng, size):
    inner = rng.permutation(inst.sensors)[:size]
    return np.array([inst.start, *inner, inst.end], dtype=np.int64)


@pytest.mark.parametrize("seed", range(4))
def test_two_opt_leaves_no_improving_reversal(seed):
    """With every node a neighbour, :func:`two_opt_all` is a full 2-opt (Yang's)."""
    inst = generate(30, 1000, 1000, seed=seed)
    rng = np.random.default_rng(seed)
    before = _random_route(inst, rng, 20)
    data = kernel_data(inst, Problem.TSP, neighbours=inst.size - 1)
    st = gk.new_state(data, inst.start, inst.end)
    gk.load_route(data, st, before, len(before))
    gk.two_opt_all(data, st)
    k = int(st.meta[gk.K])
    route = st.route[:k]
    d = inst.dist
    assert route[0] == before[0] and route[-1] == before[-1]
    assert sorted(route) == sorted(before)
    assert route_length(inst, list(route)) <= route_length(inst, list(before)) + 1e-9
    for i in range(k - 3):
        for j in range(i + 2, k - 1):
            delta = (d[route[i], route[j]] + d[route[i + 1], route[j + 1]]
                     - d[route[i], route[i + 1]] - d[route[j], route[j + 1]])
            assert delta >= -1e-7


def _state(inst, problem, route):
    data = kernel_data(inst, problem)
    st = gk.new_state(data, inst.start, inst.end)
    gk.load_route(data, st, route, len(route))
    return data, st


def _check_state(inst, problem, data, st):
    """Everything the state keeps incrementally, recomputed from its route."""
    k = int(st.meta[gk.K])
    route = [int(v) for v in st.route[:k]]
    assert route[0] == inst.start and route[-1] == inst.end
    assert len(set(route[1:-1])) == k - 2
    assert st.fmeta[gk.VAL] == route_value(inst, problem, route)
    assert st.fmeta[gk.LEN] == pytest.approx(route_length(inst, route), abs=1e-6)
    pos = np.full(inst.size, -1)
    pos[route[1:-1]] = np.arange(1, k - 1)
    assert np.array_equal(st.pos, pos)
    cover = collects(inst, problem)
    cnt = cover[route[:-1] if inst.end == inst.start else route].sum(axis=0)
    assert np.array_equal(st.cnt, cnt)
    gain = (cover & (cnt == 0)[None, :]).astype(float) @ inst.packets.astype(float)
    assert np.allclose(st.gain[data.cand], gain[data.cand])


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize(("region", "mature", "swap"), [(False, False, False), (True, True, True)])
def test_granular_moves_keep_the_state_exact(problem, seed, region, mature, swap):
    """Each move (2-opt, Or-opt, exchange, insertion, removal, reload) leaves positions,
    counts, gains, length and value equal to a recomputation from the route."""
    inst = generate(60, 1000, 1000, seed=seed, transmission_range=120)
    rng = np.random.default_rng(seed)
    route = _random_route(inst, rng, 30)
    data, st = _state(inst, problem, route)
    _check_state(inst, problem, data, st)
    cap = 0.8 * route_length(inst, list(route))
    gk.queue_all(st)
    gk.improve(data, st, 1e12, False, True)  # 2-opt and Or-opt only
    _check_state(inst, problem, data, st)
    assert st.fmeta[gk.LEN] <= route_length(inst, list(route)) + 1e-9
    gk.drop_to(data, st, cap)
    _check_state(inst, problem, data, st)
    assert st.fmeta[gk.LEN] <= cap
    gk.queue_all(st)
    gk.improve(data, st, cap, True, True)  # with exchanges
    _check_state(inst, problem, data, st)
    gk.fill(data, st, cap, 0.3, 2.0)
    _check_state(inst, problem, data, st)
    assert st.fmeta[gk.LEN] <= cap + 1e-9
    other = _random_route(inst, rng, 10)
    gk.load_route(data, st, other, len(other))
    _check_state(inst, problem, data, st)
    gk.seed_rng(seed)
    best = np.zeros(inst.size + 2, dtype=np.int64)
    best[:len(other)] = other
    cur, run = best.copy(), best.copy()
    aux = np.array([len(other), 0, 0], dtype=np.int64)
    # max_stale 3 in 30 iterations: restarts from a construction, a recombination and (region)
    # the best route with a run of its stops taken out
    k_cur, k_best, _ = gk.ils_chunk(data, st, cur, len(other), best, len(other), 30, 0, cap,
                                    3, 0.05, 2.5, 0.5, gk.RUIN_MAX, run, aux, np.bool_(True),
                                    gk.new_adapt(), np.bool_(True), np.bool_(True),
                                    np.bool_(region), np.bool_(mature), np.bool_(swap),
                                    gk.new_sched(1.0, 0.02))
    _check_state(inst, problem, data, st)
    assert aux[1] >= (3 if region else 2) and 2 <= aux[0] <= inst.size + 2
    assert not mature or 0 <= aux[2] < 3  # a run that went 3 without improving restarted
    for arr, kk in ((cur, k_cur), (best, k_best), (run, aux[0])):
        r = [int(v) for v in arr[:kk]]
        assert len(set(r[1:-1])) == kk - 2 and route_length(inst, r) <= cap + 1e-9


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
@pytest.mark.parametrize("seed", range(3))
def test_restart_builds_a_new_route_within_the_budget(problem, seed):
    """A restart empties the route, builds one by noisy insertion and polishes it: the
    state stays exact, the route fits and collects something whenever a stop fits."""
    inst = generate(60, 1000, 1000, seed=seed, transmission_range=120)
    route = _random_route(inst, np.random.default_rng(seed), 30)
    data, st = _state(inst, problem, route)
    cap = 0.5 * route_length(inst, list(route))
    gk.seed_rng(seed)
    k = gk.restart(data, st, cap)
    _check_state(inst, problem, data, st)
    assert k == st.meta[gk.K] and k > 2
    assert st.fmeta[gk.LEN] <= cap + 1e-9 and st.fmeta[gk.VAL] > 0


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
@pytest.mark.parametrize("seed", range(3))
def test_region_restart_leaves_a_run_of_the_best_route(problem, seed):
    """A region restart keeps the best route but for a run of 15-40% of its consecutive
    stops, refilled without them and polished: the state stays exact, the route fits, and
    on these cases it is a route other than the best one."""
    inst = generate(60, 1000, 1000, seed=seed, transmission_range=120)
    cap = 3000.0
    best = np.array(ils_route(inst, problem, cap, seed=seed, iterations=50), dtype=np.int64)
    assert len(best) - 2 >= 4
    data, st = _state(inst, problem, np.array([inst.start, inst.end], dtype=np.int64))
    gk.seed_rng(seed)
    k = gk.region_restart(data, st, cap, best, len(best))
    _check_state(inst, problem, data, st)
    assert k == st.meta[gk.K] and not st.blocked.any()
    assert st.fmeta[gk.LEN] <= cap + 1e-9 and st.fmeta[gk.VAL] > 0
    kept = set(best[1:-1].tolist()) & set(st.route[1:k - 1].tolist())
    assert len(kept) >= 1 and st.route[:k].tolist() != best.tolist()


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
@pytest.mark.parametrize(("region", "mature"), [(False, False), (True, False), (False, True)])
def test_ils_with_a_restart_every_iteration_keeps_its_best(problem, region, mature):
    """``max_stale=1`` restarts after every iteration without a new best: the result is
    still never worse than the start, within the budget, and the same for the same seed
    (with region restarts, and with restarts timed by their own run, too)."""
    inst = generate(50, 1000, 1000, seed=4, transmission_range=120)
    budget = 2500.0
    start = solve(inst, problem, budget, "greedy2")
    start_idx = inst.to_indices(start.route)
    runs = [ils_route(inst, problem, budget, seed=3, iterations=200, max_stale=1,
                      start=start_idx, region=region, mature=mature) for _ in range(2)]
    assert runs[0] == runs[1]
    assert route_value(inst, problem, runs[0]) >= start.objective
    assert route_length(inst, runs[0]) <= budget + 1e-6
    with pytest.raises(DcrError, match="max_stale"):
        ils_route(inst, problem, budget, max_stale=0)


def _naive_drop_to(inst, problem, route, cap):
    """The drop to the budget recomputed from scratch before each removal: the stop with
    the smallest loss / saving ratio, the first in route order on a tie."""
    route = list(route)
    d, cover, packets = inst.dist, collects(inst, problem), inst.packets.astype(float)
    while route_length(inst, route) > cap and len(route) > 2:
        cnt = cover[route[:-1] if inst.end == inst.start else route].sum(axis=0)
        best, best_p = np.inf, -1
        for p in range(1, len(route) - 1):
            a, v, b = route[p - 1], route[p], route[p + 1]
            loss = packets[cover[v] & (cnt == 1)].sum()
            ratio = loss / max(d[a, v] + d[v, b] - d[a, b], gk.EPS)
            if ratio < best:
                best, best_p = ratio, p
        del route[best_p]
    return route


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
@pytest.mark.parametrize("seed", range(4))
def test_drop_to_drops_what_a_full_recomputation_drops(problem, seed):
    """:func:`drop_to` keeps the ratios and recomputes only those a removal changed; it
    removes the same stops in the same order as a recomputation of every ratio before
    each removal (BC-CSP: losses that grow when a location is left to one stop)."""
    inst = generate(120, 1000, 1000, seed=seed, transmission_range=150)
    route = _random_route(inst, np.random.default_rng(seed), 80)
    data, st = _state(inst, problem, route)
    gk.queue_all(st)
    gk.improve(data, st, np.inf, False, True)
    k = int(st.meta[gk.K])
    before = [int(v) for v in st.route[:k]]
    cap = 0.4 * route_length(inst, before)
    gk.drop_to(data, st, cap)
    _check_state(inst, problem, data, st)
    after = [int(v) for v in st.route[:int(st.meta[gk.K])]]
    assert after == _naive_drop_to(inst, problem, before, cap)
    assert len(before) - len(after) > 20


def _check_insertion_caches(data, st):
    """After a flush, every clean insertion cache of a non-stop is what a full recomputation
    over its neighbourhood gives, and every stale one's ``ext`` (with the end edges) is no
    more than it; returns how many were clean."""
    gk.flush(data, st)
    k = int(st.meta[gk.K])
    clean = 0
    for u in data.cand:
        if st.inroute[u]:
            continue
        extra, p = gk.cached_insertion(data.dist, st.route, st.pos, k, st.ext, st.ea, st.eb,
                                       st.dirty, u)
        full = gk.best_insertion(data, st, u, gk.NONE)
        if p < 0:
            low = min(st.ext[u], gk.edge_extra(data.dist, st.route, u, 0),
                      gk.edge_extra(data.dist, st.route, u, k - 2))
            assert low <= full[0] + 1e-9  # a lower bound
            continue
        clean += 1
        assert (extra, p) == full  # ties broken alike
    return clean


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
@pytest.mark.parametrize("seed", range(3))
def test_insertion_caches_stay_exact_through_every_move(problem, seed):
    """A flush offers each clean cache the edges at the touched nodes instead of
    recomputing it: through ruins, fills, local search, reloads and ILS chunks on a field
    larger than the neighbour lists, every clean cache equals a full recomputation."""
    inst = generate(150, 1000, 1000, seed=seed, transmission_range=60)
    rng = np.random.default_rng(seed)
    route = _random_route(inst, rng, 40)
    data, st = _state(inst, problem, route)
    cap = 3000.0  # about a third of the sensors
    gk.drop_to(data, st, cap)
    gk.queue_all(st)
    gk.local_search(data, st, cap)
    gk.seed_rng(seed)
    clean = _check_insertion_caches(data, st)
    cur = np.zeros(inst.size + 2, dtype=np.int64)
    for kind in [gk.RUIN_SEGMENT, gk.RUIN_RANDOM, gk.RUIN_SPATIAL, gk.RUIN_OVERFILL,
                 gk.RUIN_NEAR_FILL, gk.RUIN_SWAP] * 3:
        k = int(st.meta[gk.K])
        gk.copy_prefix(cur, st.route, k)
        gk.ruin(data, st, cap, 0.5, gk.RUIN_MAX, kind)
        clean += _check_insertion_caches(data, st)
        gk.fill(data, st, cap, 0.3, 1.0)
        clean += _check_insertion_caches(data, st)
        gk.local_search(data, st, cap)
        clean += _check_insertion_caches(data, st)
        if kind == gk.RUIN_SWAP:
            gk.load_route(data, st, cur, k)
            clean += _check_insertion_caches(data, st)
    best, run = cur.copy(), cur.copy()
    k = int(st.meta[gk.K])
    gk.copy_prefix(best, st.route, k)
    gk.copy_prefix(cur, st.route, k)
    aux = np.array([k, 0, 0], dtype=np.int64)
    gk.ils_chunk(data, st, cur, k, best, k, 60, 0, cap, 20, 0.05, 1.5, 0.5, gk.RUIN_MAX,
                 run, aux, np.bool_(True), gk.new_adapt(), np.bool_(False), np.bool_(False),
                 np.bool_(False), np.bool_(False), np.bool_(False), gk.new_sched())
    clean += _check_insertion_caches(data, st)
    assert clean > 1000  # the check is not vacuous: most caches stay clean


def _chunks(data, st, start, cap, sizes, seed, anneal=False):
    """``ils_chunk`` from ``start`` in chunks of ``sizes``, the arrays carried over and
    (``anneal``) the schedule's progress set as :func:`.ils_search.search` sets them for
    an iteration count; the best route."""
    k = len(start)
    cur, best, run = (np.zeros(data.dist.shape[0] + 2, dtype=np.int64) for _ in range(3))
    for arr in (cur, best, run):
        arr[:k] = start
    aux, adapt = np.array([k, 0, 0], dtype=np.int64), gk.new_adapt()
    cur_k, best_k, stale = k, k, 0
    sched = gk.new_sched(1.0, 0.02) if anneal else gk.new_sched()
    gk.seed_rng(seed)
    done = 0
    for size in sizes:
        sched[SCHED_BASE], sched[SCHED_STEP] = done, 1.0 / sum(sizes)
        cur_k, best_k, stale = gk.ils_chunk(data, st, cur, cur_k, best, best_k, size, stale,
                                            cap, 15, 0.05, 1.5, 0.5, gk.RUIN_MAX, run, aux,
                                            np.bool_(True), adapt, np.bool_(False),
                                            np.bool_(False), np.bool_(False),
                                            np.bool_(False), np.bool_(False), sched)
        done += size
    return best[:best_k].tolist()


@pytest.mark.parametrize("anneal", [False, True])
@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
@pytest.mark.parametrize("seed", range(4))
def test_ils_chunks_do_not_change_the_search(problem, seed, anneal):
    """Where the chunks of a search end changes nothing (``search`` sizes them by the
    clock): on a grid, where insertion ties abound, 200 iterations in one chunk and in
    chunks of 1, 29, 60, 7 and 103 give the same best route, with the record-to-record
    rule and annealing (whose temperature follows the iteration, not the chunk). (With ties
    left to the order edges were offered in, a cache depended on the moves before it, and
    BC-CSP seed 2 here ended elsewhere.)"""
    sensors = [(i, 100.0 * (i % 12), 100.0 * (i // 12), 1 + i % 3) for i in range(1, 144)]
    inst = Instance.from_points("grid", (0.0, 0.0), sensors, transmission_range=150.0)
    start = np.array([inst.start, inst.end], dtype=np.int64)
    routes = []
    for sizes in ([200], [1, 29, 60, 7, 103]):
        data, st = _state(inst, problem, start)
        routes.append(_chunks(data, st, start, 3000.0, sizes, seed, anneal))
    assert routes[0] == routes[1]
    assert len(routes[0]) > 10


@pytest.mark.parametrize("seed", range(4))
def test_granular_local_optimum_has_no_improving_move_in_the_full_neighbourhood(seed):
    """With at most NEIGHBOURS + 1 nodes the neighbour lists are complete, so after
    :func:`improve` no 2-opt reversal and no single-stop move shortens the route."""
    inst = generate(40, 1000, 1000, seed=seed)
    route = _random_route(inst, np.random.default_rng(seed), 30)
    data, st = _state(inst, Problem.TSP, route)
    gk.queue_all(st)
    gk.improve(data, st, 1e12, False, True)
    k = int(st.meta[gk.K])
    r = st.route[:k].copy()
    d = inst.dist
    assert sorted(r) == sorted(route)
    for i in range(k - 3):
        for j in range(i + 2, k - 1):
            delta = (d[r[i], r[j]] + d[r[i + 1], r[j + 1]]
                     - d[r[i], r[i + 1]] - d[r[j], r[j + 1]])
            assert delta >= -1e-7
    for i in range(1, k - 1):
        saving = d[r[i - 1], r[i]] + d[r[i], r[i + 1]] - d[r[i - 1], r[i + 1]]
        for j in range(k - 1):
            if j in (i - 1, i):
                continue
            assert d[r[j], r[i]] + d[r[i], r[j + 1]] - d[r[j], r[j + 1]] >= saving - 1e-7


def test_neighbour_lists_are_the_nearest_nodes():
    inst = generate(300, 1000, 1000, seed=2)
    near = nearest(inst.dist, 12)
    d = inst.dist
    for u in range(0, inst.size, 7):
        others = np.delete(np.arange(inst.size), u)
        expect = others[np.lexsort((others, d[u, others]))][:12]
        assert np.array_equal(near[u], expect)


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
def test_local_optimum_repairs_an_over_budget_route(problem):
    inst = generate(40, 1000, 1000, seed=3, transmission_range=150)
    everything = [inst.start, *map(int, inst.sensors), inst.end]
    budget = 0.4 * route_length(inst, everything)
    route = local_optimum(inst, problem, budget, everything)
    ev = evaluate(inst, problem, budget, inst.to_ids(route))  # raises if invalid
    assert ev.objective == route_value(inst, problem, route) > 0
    assert route_length(inst, route) <= budget_cap(budget)


def test_kernel_value_counts_each_sensor_once():
    inst = generate(40, 1000, 1000, seed=5, transmission_range=250)
    rng = np.random.default_rng(0)
    data, st = _state(inst, Problem.CSP, _random_route(inst, rng, 2))
    for size in (3, 8, 15, 4):
        route = _random_route(inst, rng, size)
        gk.load_route(data, st, route, len(route))
        assert st.fmeta[gk.VAL] == route_value(inst, Problem.CSP, list(route))


def test_marl_local_search_never_worse():
    """Never worse, and strictly better here (200 episodes leave room): a local search that
    returned the learned route would fail."""
    inst = generate(30, 1000, 1000, seed=2, transmission_range=150)
    for problem in ("tsp", "csp"):
        raw = solve(inst, problem, 3000.0, "marl", seed=1, episodes=200, local_search=False)
        polished = solve(inst, problem, 3000.0, "marl", seed=1, episodes=200)
        assert polished.objective > raw.objective


def test_negative_iterations_and_episodes_are_clear_errors():
    from dcr_opt.errors import DcrError

    inst = generate(10, 1000, 1000, seed=1)
    with pytest.raises(DcrError, match="iterations"):
        solve(inst, "tsp", 2000.0, "ils", iterations=-1)
    with pytest.raises(DcrError, match="episodes"):
        solve(inst, "tsp", 2000.0, "marl", episodes=-1)


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
def test_granular_ils_finds_the_brute_force_optimum(problem):
    """The ILS reaches the optimum that enumeration proves, from the empty route,
    reproducibly."""
    from ..brute import brute_force

    inst = generate(9, 1000, 1000, seed=11, transmission_range=180)
    budget = 2200.0
    opt = brute_force(inst, problem, budget)
    first = ils_route(inst, problem, budget, seed=3, iterations=300,
                      start=[inst.start, inst.end])
    again = ils_route(inst, problem, budget, seed=3, iterations=300,
                      start=[inst.start, inst.end])
    assert first == again
    assert route_value(inst, problem, first) == opt
    assert route_length(inst, first) <= budget_cap(budget)


@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
@pytest.mark.parametrize("seed", range(3))
def test_recombine_keeps_what_both_parents_visit_and_fits(problem, seed):
    """The child of two routes fits the budget, the state stays exact, and where the union
    of the parents fits, the child visits all of it (nothing is dropped that need not be)."""
    inst = generate(60, 1000, 1000, seed=seed, transmission_range=120)
    rng = np.random.default_rng(seed)
    a, b = _random_route(inst, rng, 12), _random_route(inst, rng, 12)
    data, st = _state(inst, problem, a)
    cap = 0.7 * route_length(inst, list(a))
    gk.drop_to(data, st, cap)
    gk.recombine(data, st, cap, b, len(b))
    _check_state(inst, problem, data, st)
    assert st.fmeta[gk.LEN] <= cap + 1e-9
    data, st = _state(inst, problem, a)
    gk.recombine(data, st, 1e12, b, len(b))  # ample budget: the child is the union
    _check_state(inst, problem, data, st)
    child = set(int(v) for v in st.route[1:int(st.meta[gk.K]) - 1])
    assert child == set(int(v) for v in a[1:-1]) | set(int(v) for v in b[1:-1])


def test_recombination_restarts_change_the_search_and_keep_the_seed():
    """``recombine`` is a real switch (a run with restarts differs with and without it),
    and a run is still decided by its seed."""
    inst = generate(80, 1000, 1000, seed=5)
    budget = 2500.0
    kw = dict(seed=3, iterations=400, max_stale=20)
    with_it = ils_route(inst, Problem.TSP, budget, **kw)
    assert with_it == ils_route(inst, Problem.TSP, budget, **kw)
    without = ils_route(inst, Problem.TSP, budget, recombine=False, **kw)
    assert without == ils_route(inst, Problem.TSP, budget, recombine=False, **kw)
    for r in (with_it, without):
        assert route_length(inst, r) <= budget + 1e-6
    trials = [(ils_route(inst, Problem.TSP, budget, seed=s, iterations=300, max_stale=15),
               ils_route(inst, Problem.TSP, budget, seed=s, iterations=300, max_stale=15,
                         recombine=False)) for s in range(4)]
    assert any(x != y for x, y in trials)


def test_pick_draws_only_operators_with_weight():
    """:func:`pick` returns an index of the slice, never one whose weight is 0, and each
    positive weight is drawn."""
    adapt = gk.new_adapt()
    assert adapt.shape == (gk.ADAPT_SIZE,) and np.all(adapt[:gk.N_OPS] == 1.0)
    adapt[:gk.N_RUINS] = [0.0, 2.0, 0.0, 1.0, 0.0]
    gk.seed_rng(1)
    drawn = [gk.pick(adapt, 0, gk.N_RUINS) for _ in range(300)]
    assert set(drawn) == {1, 3}
    assert 0.55 < drawn.count(1) / 300 < 0.8  # two thirds
    assert {gk.pick(adapt, gk.N_RUINS, gk.N_OPS) for _ in range(100)} == {0, 1}


def test_adaptive_weights_move_to_the_mean_score_at_a_segment_end():
    """Within a segment only scores and uses add up; at its end a used operator's weight
    moves 0.2 of the way to its mean score (never below the floor), an unused one keeps its
    weight, and the segment's tallies start again."""
    adapt = gk.new_adapt()
    adapt[2] = 0.1  # at the floor
    for i in range(gk.ADAPT_SEGMENT - 1):
        gk.adapt_score(adapt, 0, 3.0 if i % 2 else 1.0)
        gk.adapt_score(adapt, 2, 0.0)
        gk.adapt_segment(adapt)
    assert np.all(adapt[:gk.N_OPS] == [1.0, 1.0, 0.1, 1.0, 1.0, 1.0, 1.0])
    gk.adapt_score(adapt, 0, 1.0)  # mean (49 * 3 + 50 * 1 + 1) / 100 = 1.98
    gk.adapt_score(adapt, 2, 0.0)
    gk.adapt_segment(adapt)
    assert adapt[0] == pytest.approx(0.8 * 1.0 + 0.2 * 1.98)
    assert adapt[2] == pytest.approx(0.1)  # 0.8 * 0.1 would fall below the floor
    assert np.all(adapt[[1, 3, 4, 5, 6]] == 1.0)
    assert np.all(adapt[gk.N_OPS:] == 0.0)


@pytest.mark.parametrize(("switch", "iterations", "seeds"), [
    ("adaptive", 400, 4),  # the weights first move after 100 iterations
    ("kick", 200, 3),
    ("swap", 200, 3)])
@pytest.mark.parametrize("problem", [Problem.TSP, Problem.CSP])
def test_a_search_switch_changes_the_search_and_keeps_the_seed(problem, switch, iterations,
                                                               seeds):
    """``adaptive``, ``kick`` and ``swap`` are real switches: a run differs with and without one on
    some seed, each route fits the budget and is never worse than the start, and the seed
    decides it."""
    inst = generate(250, 1000, 1000, seed=6, transmission_range=60)
    budget = 3000.0
    start = inst.to_indices(solve(inst, problem, budget, "greedy2").route)
    kw = dict(iterations=iterations, start=start)
    trials = []
    for s in range(seeds):
        on = ils_route(inst, problem, budget, seed=s, **{switch: True}, **kw)
        assert on == ils_route(inst, problem, budget, seed=s, **{switch: True}, **kw)
        off = ils_route(inst, problem, budget, seed=s, **kw)
        for r in (on, off):
            assert route_length(inst, r) <= budget + 1e-6
            assert route_value(inst, problem, r) >= route_value(inst, problem, start)
        trials.append((on, off))
    assert any(x != y for x, y in trials)


@pytest.mark.parametrize("sym", [True, False])
def test_kick_tour_keeps_the_stops_and_shortens_a_two_opt_optimum(sym):
    """:func:`.kernels.kick_tour` changes only the order: the same stops, a consistent
    state, never longer; from a 2-opt / Or-opt local optimum of 60 random stops its double
    bridges find a shorter tour (on symmetric and asymmetric distances)."""
    inst = generate(80, 1000, 1000, seed=3)
    if not sym:  # an asymmetric copy: one direction of every pair 10% longer
        d = np.array(inst.dist, dtype=float)
        d[np.triu_indices_from(d, 1)] *= 1.1
        inst = dataclasses.replace(inst, distance_rule="EXPLICIT", explicit=d)
    rng = np.random.default_rng(0)
    route = _random_route(inst, rng, 60)
    data, st = _state(inst, Problem.TSP, route)
    assert bool(data.sym) == sym
    gk.queue_all(st)
    gk.improve(data, st, np.inf, False, True)
    gk.clear_queue(st)
    k = int(st.meta[gk.K])
    local = [int(v) for v in st.route[:k]]
    gk.seed_rng(1)
    saved = gk.kick_tour(data, st, 400)
    _check_state(inst, Problem.TSP, data, st)
    after = [int(v) for v in st.route[:int(st.meta[gk.K])]]
    assert sorted(after) == sorted(local) and after[0] == local[0] and after[-1] == local[-1]
    assert saved == pytest.approx(route_length(inst, local) - route_length(inst, after))
    assert saved > 0.0
