"""The ruin-and-recreate loop of ``ils``: one chunk of iterations from the current and
best routes, the (optionally adaptive) choice among the ruins (:mod:`.ruins`) and recreates,
the acceptance (annealing or record-to-record), and the restarts (from a new noisy
construction, or from the best route recombined with the last construction's best)."""

from __future__ import annotations

import numpy as np

from dcr_opt.compiled import jit

from .insertion import drop_to, fill
from .layout import (
    ADAPT_FLOOR,
    ADAPT_REACTION,
    ADAPT_SCORE_ACCEPTED,
    ADAPT_SCORE_BEST,
    ADAPT_SCORE_BETTER,
    ADAPT_SEGMENT,
    ADAPT_SIZE,
    EPS,
    KICKS_PER_STOP,
    LEN,
    LINEAR_RATIO_SHARE,
    N_OPS,
    N_RUINS,
    ONE,
    OPS_HI,
    RECREATE_NOISE,
    RECREATES_LO,
    REGION_SHARE_MIN,
    REGION_SHARE_SPREAD,
    RESTART_NOISE,
    RUIN_SWAP,
    RUINS_LO,
    SCHED_BASE,
    SCHED_COLD,
    SCHED_HOT,
    SCHED_SIZE,
    SCHED_STEP,
    SWAP_SHARE,
    VAL,
    K,
)
from .moves import kick_tour, local_search
from .ruins import overfill, ruin
from .state import clear, clear_queue, copy_prefix, load_route, queue_all, remove


@jit
def _better(val, length, ref_val, ref_len):
    return val > ref_val + EPS or (val > ref_val - EPS and length < ref_len - 1e-7)


def new_adapt() -> np.ndarray:
    """The operator weights' array of :func:`ils_chunk` (layout: :data:`.layout.ADAPT_SIZE`),
    every weight 1."""
    adapt = np.zeros(ADAPT_SIZE, dtype=np.float64)
    adapt[:N_OPS] = 1.0
    return adapt


def new_sched(hot: float = 0.0, cold: float = 0.0) -> np.ndarray:
    """The acceptance schedule's array of :func:`ils_chunk` (layout:
    :data:`.layout.SCHED_SIZE`): annealing from ``hot`` to ``cold``, progress 0 (off with
    ``hot = 0``)."""
    sched = np.zeros(SCHED_SIZE, dtype=np.float64)
    sched[SCHED_HOT], sched[SCHED_COLD] = hot, cold
    return sched


@jit
def accepted(value, cur_val, best_val, best_k, it, threshold, accept_stops, sched):
    """Whether a route of ``value`` packets, not better than the current one, replaces it.

    Annealing (``sched[SCHED_HOT] > 0``): with probability ``exp(-(cur_val - value) / T)``,
    ``T`` the best route's mean packets per stop times a temperature falling geometrically
    from ``sched[SCHED_HOT]`` to ``sched[SCHED_COLD]`` with the search's progress at
    iteration ``it`` of the chunk (one draw of the generator). Record-to-record (off):
    when within ``min(threshold, accept_stops / stops)`` (relative) of the best."""
    stops = max(best_k - 2, 1)
    hot = sched[SCHED_HOT]
    if hot > 0.0:
        progress = min(1.0, (sched[SCHED_BASE] + it) * sched[SCHED_STEP])
        temp = hot * (sched[SCHED_COLD] / hot) ** progress * best_val / stops
        return value >= cur_val + temp * np.log(1.0 - np.random.random())
    return value >= best_val * (1.0 - min(threshold, accept_stops / stops))


@jit
def pick(adapt, lo, hi):
    """An index in ``[0, hi - lo)`` drawn with probability proportional to ``adapt[lo:hi]``
    (one draw of the generator)."""
    total = 0.0
    for i in range(lo, hi):
        total += adapt[i]
    r = np.random.random() * total
    acc = 0.0
    for i in range(lo, hi - 1):
        acc += adapt[i]
        if r < acc:
            return i - lo
    return hi - 1 - lo


@jit
def adapt_score(adapt, op, score):
    """Credit operator ``op`` with ``score`` for one use in the current segment."""
    adapt[N_OPS + op] += score
    adapt[2 * N_OPS + op] += 1.0


@jit
def adapt_segment(adapt):
    """Count one iteration; at the end of a segment move each used operator's weight
    ``ADAPT_REACTION`` of the way to its mean score (at least ``ADAPT_FLOOR``), and start a
    new segment."""
    adapt[3 * N_OPS] += 1.0
    if adapt[3 * N_OPS] < ADAPT_SEGMENT:
        return
    for op in range(N_OPS):
        uses = adapt[2 * N_OPS + op]
        if uses > 0.0:
            mean = adapt[N_OPS + op] / uses
            adapt[op] = max(ADAPT_FLOOR, (1.0 - ADAPT_REACTION) * adapt[op]
                            + ADAPT_REACTION * mean)
        adapt[N_OPS + op] = 0.0
        adapt[2 * N_OPS + op] = 0.0
    adapt[3 * N_OPS] = 0.0


@jit
def restart(D, st, cap):
    """Replace the state's route by a new noisy construction from the bare start-end trip,
    polished. Returns its ``k``."""
    clear_queue(st)
    clear(st.blocked)
    while st.meta[K] > 2:
        remove(D, st, st.meta[K] - 2)
    construct(D, st, cap)
    return st.meta[K]


@jit
def construct(D, st, cap):
    """A restart's construction on the state's route: noisy insertion (``RESTART_NOISE``;
    by ``gain / extra`` with probability ``LINEAR_RATIO_SHARE``, else ``gain**2 /
    extra``) while something fits, then :func:`local_search` from every stop."""
    power = 1.0 if np.random.random() < LINEAR_RATIO_SHARE else 2.0
    fill(D, st, cap, RESTART_NOISE, power)
    queue_all(st)
    local_search(D, st, cap)


@jit
def region_restart(D, st, cap, best, best_k):
    """Replace the state's route by the best route ``best[:best_k]`` without a random run
    of ``REGION_SHARE_MIN + REGION_SHARE_SPREAD * U(0, 1)`` of its consecutive stops,
    refilled by a noisy construction that may not take them back, polished, and then
    polished again with them allowed: a restart near the best route that has to look
    elsewhere for part of its packets. Returns its ``k`` (a fresh :func:`restart` when the
    best route has fewer than four stops)."""
    load_route(D, st, best, best_k)
    clear_queue(st)
    clear(st.blocked)
    m = st.meta[K] - 2
    if m < 4:
        return restart(D, st, cap)
    size = max(1, int((REGION_SHARE_MIN + REGION_SHARE_SPREAD * np.random.random()) * m))
    first = 1 + np.random.randint(0, m - size + 1)
    for _ in range(size):
        st.blocked[remove(D, st, first)] = True
    # a removal can lengthen a tour whose rounded distances break the triangle inequality
    drop_to(D, st, cap)
    construct(D, st, cap)
    clear(st.blocked)
    queue_all(st)
    local_search(D, st, cap)
    return st.meta[K]


@jit
def recombine(D, st, cap, other, other_k):
    """Over-fill the state's route with every stop of ``other[:other_k]`` it lacks, each at
    its cheapest position (budget ignored), shorten it (2-opt, Or-opt) and drop the stops
    with the smallest loss / saving ratio back to the budget: the child keeps what both
    parents visit and the best of what only one of them does."""
    overfill(D, st, cap, other, ONE, other_k - 1)


@jit
def ils_chunk(D, st, cur, cur_k, best, best_k, iters, stale, cap, max_stale, threshold,
              accept_stops, tabu, ruin_max, run, aux, recombine_on, adapt, adapt_on,
              kick_on, region_on, mature_on, swap_on, sched):
    """Run ``iters`` ruin-and-recreate iterations from the current and best routes.

    Each iteration loads the current route, ruins it (removes a random segment, random stops
    or the stops nearest a random stop, at most ``ruin_max``; or over-fills it with random
    nodes, or a random node and its neighbours, shortens it and drops back to the budget);
    with probability ``tabu`` the removed nodes may not return in that iteration. It
    recreates by noisy ``gain / extra`` or ``gain**2 / extra`` insertion and runs
    :func:`local_search` from the touched nodes. The ruin and the recreate are drawn with
    probabilities proportional to the weights ``adapt[:N_OPS]`` (:func:`pick`); with
    ``adapt_on`` the weights follow the scores of their operators (:func:`adapt_segment`),
    else they stay as given (all 1: every ruin 0.2, each recreate 0.5). The result replaces
    the current route when it is better, or when :func:`accepted` takes it (annealing on the
    schedule ``sched``, or within ``min(threshold, accept_stops / stops)`` of the best);
    after ``max_stale`` iterations without a new best the search restarts from a new
    construction (:func:`restart`), the best kept. With ``recombine_on`` every second
    restart instead recombines the best route with ``run``, the best route since the
    construction before (:func:`recombine`, then :func:`local_search`), and the search goes
    on from the child: the construction's run brings stops from elsewhere in the field, the
    child keeps the best of both. With ``kick_on`` every new best route's tour is shortened
    by :func:`.moves.kick_tour` (``KICKS_PER_STOP`` kicks per stop) and the budget it frees
    filled (:func:`local_search`) before it is kept. With ``region_on`` every other restart
    that is not a recombination (the 3rd, 7th, ...) starts from the best route with a run of
    its stops taken out (:func:`region_restart`) instead of from a new construction. With
    ``mature_on`` a restart comes once the search has gone ``max_stale`` iterations without
    improving on ``run`` (the best route since the last restart), not on the best route:
    each restart's search is given time to settle, as an independent run would be, before
    the next one replaces it. With ``swap_on`` an iteration's ruin is, with probability
    ``SWAP_SHARE``, the region swap (:func:`.ruins.region_swap`) instead of a weighted one.
    ``run[:aux[0]]`` is the best route since the last restart, ``aux[1]`` counts the
    restarts and ``aux[2]`` the iterations since ``run`` last improved; all three carry over
    between chunks, as does ``adapt``. Returns ``(cur_k, best_k, stale)``; the arrays are
    updated in place.
    """
    load_route(D, st, best, best_k)
    best_val, best_len = st.fmeta[VAL], st.fmeta[LEN]
    load_route(D, st, cur, cur_k)
    cur_val, cur_len = st.fmeta[VAL], st.fmeta[LEN]
    run_k, run_stale = aux[0], aux[2]
    load_route(D, st, run, run_k)
    run_val, run_len = st.fmeta[VAL], st.fmeta[LEN]
    for it in range(iters):
        load_route(D, st, cur, cur_k)
        clear_queue(st)
        clear(st.blocked)
        if swap_on and np.random.random() < SWAP_SHARE:
            kind = RUIN_SWAP
        else:
            kind = pick(adapt, RUINS_LO, RECREATES_LO)
        ruin(D, st, cap, tabu, ruin_max, kind)
        how = pick(adapt, RECREATES_LO, OPS_HI)
        fill(D, st, cap, RECREATE_NOISE, 1.0 + how)
        local_search(D, st, cap)
        k, value, length = st.meta[K], st.fmeta[VAL], st.fmeta[LEN]
        if length > cap:  # only if even the direct start-end trip breaks the budget
            continue
        score = 0.0
        if _better(value, length, best_val, best_len):
            if kick_on:  # never worse: kicks only shorten, the fill only adds
                kick_tour(D, st, KICKS_PER_STOP * (k - 2))
                local_search(D, st, cap)
                k, value, length = st.meta[K], st.fmeta[VAL], st.fmeta[LEN]
            copy_prefix(best, st.route, k)
            best_k, best_val, best_len = k, value, length
            stale = 0
            score = ADAPT_SCORE_BEST
        else:
            stale += 1
        if _better(value, length, run_val, run_len):
            copy_prefix(run, st.route, k)
            run_k, run_val, run_len = k, value, length
            run_stale = 0
        else:
            run_stale += 1
        better = _better(value, length, cur_val, cur_len)
        if better or accepted(value, cur_val, best_val, best_k, it, threshold,
                              accept_stops, sched):
            if score == 0.0:
                score = ADAPT_SCORE_BETTER if better else ADAPT_SCORE_ACCEPTED
            copy_prefix(cur, st.route, k)
            cur_k, cur_val, cur_len = k, value, length
        if adapt_on:
            if kind < N_RUINS:  # the region swap has no weight
                adapt_score(adapt, kind, score)
            adapt_score(adapt, N_RUINS + how, score)
            adapt_segment(adapt)
        # a restart is due after max_stale iterations without a new best of the run
        # (mature) or of the search (and every max_stale after that)
        due = (run_stale >= max_stale) if mature_on else (
            stale >= max_stale and stale % max_stale == 0)
        if due:
            aux[1] += 1
            run_stale = 0
            if recombine_on and aux[1] % 2 == 0:  # the last restart was not one
                load_route(D, st, best, best_k)
                clear_queue(st)
                clear(st.blocked)
                recombine(D, st, cap, run, run_k)
                fill(D, st, cap, 0.0, 1.0)
                local_search(D, st, cap)
                k = st.meta[K]
            elif region_on and aux[1] % 4 == 3:
                k = region_restart(D, st, cap, best, best_k)
            else:
                k = restart(D, st, cap)
            copy_prefix(run, st.route, k)
            run_k, run_val, run_len = k, st.fmeta[VAL], st.fmeta[LEN]
            copy_prefix(cur, st.route, k)
            cur_k, cur_val, cur_len = k, st.fmeta[VAL], st.fmeta[LEN]
            if _better(cur_val, cur_len, best_val, best_len):
                copy_prefix(best, cur, k)
                best_k, best_val, best_len = k, cur_val, cur_len
                stale = 0
    aux[0], aux[2] = run_k, run_stale
    return cur_k, best_k, stale


@jit
def seed_rng(seed):
    """Seed numba's generator (one per thread, shared by every kernel)."""
    np.random.seed(seed)
