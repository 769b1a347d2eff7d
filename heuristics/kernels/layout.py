"""The granular kernels' data layout: constants, the instance (:data:`Data`) and the
search state (:data:`State`) as namedtuples of arrays. No numba here: importing it costs
nothing, and :mod:`.refs` (the structrefs) and every kernel module import it.

A route is an int64 array ``route[:k]`` (start first, end last). What a route collects
is tracked by ``cnt[j]``, the number of its stops that collect location ``j`` (BC-TSP: a
stop collects itself; BC-CSP: every sensor within ``Tr``), given as a CSR matrix
``cov_ptr, cov_idx`` and its transpose ``by_ptr, by_idx`` (who collects ``j``). A
candidate ``u`` adds ``gain[u]``, the packets of its locations with ``cnt == 0``, kept up
to date as stops come and go, and a stop ``v`` loses those with ``cnt == 1``, so nothing
is ever counted twice.

The search is granular: every move of a node ``a`` is tried only against the ``K``
nearest nodes of ``a`` (``near``), and positions (``pos``) make a move's evaluation O(1):

* 2-opt: the reversals that make ``a`` adjacent to a neighbour (symmetric distances);
* Or-opt: a segment of 1-3 stops starting at ``a`` moved next to a neighbour of its
  first or last stop, either orientation;
* exchange: stop ``a`` swapped for an unvisited neighbour that collects more, in place
  or at the neighbour's own cheapest position;
* insertion: each candidate's cheapest position among the edges next to its neighbours
  and the two end edges, cached and recomputed only when an edge it looks at changed
  (``touched`` nodes mark their reverse neighbours ``dirty``);
* kick (``kick_tour``, not granular): a double bridge of three segments within
  ``KICK_WINDOW`` positions, repaired by the moves above and undone unless shorter.

Moves are driven by a queue of touched nodes (don't-look bits): after a ruin only the
nodes whose edges changed are examined again, so an iteration costs what the ruin
touched, plus one O(n) pass per insertion over the cached insertion costs.
Everything a kernel needs of the instance is a :data:`Data`; the mutable search state
is a :data:`State`. With ``K >= n - 1`` the neighbourhoods are the full ones.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

EPS = 1e-9
#: A 2-opt or Or-opt move is taken only when it shortens the route by more than ``EPS``
#: and by more than ``LENGTH_TOL`` times the sum of the distances it adds and removes. Each
#: distance is rounded to about 1e-16 of itself, so a change below that sum's 1e-15 may be
#: noise: with the absolute ``EPS`` alone, coordinates near 1e18 turned rounding into
#: gains and two moves undid each other forever. With it every move taken truly shortens
#: the route, so the local search ends at any scale (no route repeats), and a far-away
#: node does not blunt the moves among near ones.
LENGTH_TOL = 1e-13
#: Moves one call of :func:`improve` makes at most, per node of the instance: a bound on
#: the time of one kernel call (the deadline is checked between calls), never reached by a
#: search that converges.
MOVES_PER_NODE = 200
#: "No position / no node", the two flags, :func:`add_cover`'s two signs and two indices
#: as numpy scalars: numba types a Python literal argument (``-1``, ``True``) as a
#: constant and compiles the callee once more for it.
NONE = np.int64(-1)
YES, NO = np.bool_(True), np.bool_(False)
IN, OUT = np.int64(1), np.int64(-1)  # add_cover's sign
ZERO, ONE = np.int64(0), np.int64(1)  # overfill's first index

#: Local search rounds at most (moves to a local optimum, then insertion), while value grows.
POLISH_ROUNDS = 50
#: Or-opt moves segments of up to this many stops.
OR_OPT_SEGMENT = 3
#: The ruins of an ILS iteration, by index: a random segment, random stops, the stops
#: nearest a random stop, over-fill with random nodes, over-fill with a node and its
#: neighbours. Each is drawn with probability proportional to its weight (all equal,
#: unless the weights adapt: :data:`ADAPT_SEGMENT`).
RUIN_SEGMENT, RUIN_RANDOM, RUIN_SPATIAL, RUIN_OVERFILL, RUIN_NEAR_FILL = 0, 1, 2, 3, 4
N_RUINS = 5
#: The region swap (``swap``: the stops near one stop out, the non-stops near another node
#: in, :func:`.ruins.region_swap`), drawn instead of the weighted ruins with probability
#: ``SWAP_SHARE`` (as often as each of the five when their weights are equal); it has no
#: adaptive weight.
RUIN_SWAP = 5
SWAP_SHARE = 1.0 / (N_RUINS + 1)
#: The recreates, by index: noisy insertion by ``gain / extra`` or by ``gain**2 / extra``.
N_RECREATES = 2
#: Adaptive weights (ALNS, Ropke and Pisinger 2006): every ``ADAPT_SEGMENT`` iterations an
#: operator's weight moves ``ADAPT_REACTION`` of the way to its mean score per use in that
#: segment (a new best, better than the current route, accepted: the three
#: ``ADAPT_SCORE_*``; rejected: 0), and never below ``ADAPT_FLOOR``, so no operator dies
#: out. Weights, the segment's scores and uses, and its iteration count share one float
#: array of ``ADAPT_SIZE`` (:func:`.ils_loop.new_adapt`): weights ``[0:N_OPS]``, scores
#: ``[N_OPS:2 N_OPS]``, uses ``[2 N_OPS:3 N_OPS]``, the count last. Fixed, every weight is 1.
ADAPT_SEGMENT = 100
ADAPT_REACTION = 0.2
ADAPT_SCORE_BEST, ADAPT_SCORE_BETTER, ADAPT_SCORE_ACCEPTED = 3.0, 2.0, 1.0
ADAPT_FLOOR = 0.1
N_OPS = N_RUINS + N_RECREATES
ADAPT_SIZE = 3 * N_OPS + 1
#: The acceptance schedule of :func:`.ils_loop.ils_chunk` (simulated annealing), one float
#: array of ``SCHED_SIZE``: the temperatures at the start and at the end of the search
#: (``SCHED_HOT``, ``SCHED_COLD``, in packets per mean stop of the best route), and the
#: search's progress at iteration ``i`` of a chunk, ``(sched[SCHED_BASE] + i) *
#: sched[SCHED_STEP]`` (0 to 1; an integer base keeps it independent of where chunks end).
#: A hot temperature of 0 turns annealing off (the record-to-record rule instead).
SCHED_HOT, SCHED_COLD, SCHED_BASE, SCHED_STEP = 0, 1, 2, 3
SCHED_SIZE = 4
#: Where the ruins' and the recreates' weights start and end, as int64 (see :data:`NONE`).
RUINS_LO, RECREATES_LO, OPS_HI = np.int64(0), np.int64(N_RUINS), np.int64(N_OPS)
#: A removal ruin takes ``RUIN_SHARE_MIN + RUIN_SHARE_SPREAD * U(0, 1)`` of the stops ...
RUIN_SHARE_MIN, RUIN_SHARE_SPREAD = 0.1, 0.4
#: ... and at most this many, however long the route: a ruin stays local at scale.
RUIN_MAX = 60
#: Tour kicks (``kick``: on each new best): this many local double bridges per stop, each
#: cutting the route at three positions within ``KICK_WINDOW`` of each other.
KICKS_PER_STOP = 2
KICK_WINDOW = 50
#: Recreate: every insertion ratio times ``U(1 - RECREATE_NOISE, 1 + RECREATE_NOISE)``.
RECREATE_NOISE = 0.3
#: A restart (after ``max_stale`` iterations without a new best) builds its route with this noise.
RESTART_NOISE = 0.6
#: A region restart (``region``) removes a random run of consecutive stops of the best
#: route, ``REGION_SHARE_MIN + REGION_SHARE_SPREAD * U(0, 1)`` of them (no cap: it is meant
#: to leave the region), and keeps them out of the refill.
REGION_SHARE_MIN, REGION_SHARE_SPREAD = 0.15, 0.25
#: A restart's construction ranks by ``gain / extra`` with this probability, else by
#: ``gain**2 / extra``.
LINEAR_RATIO_SHARE = 0.5

#: The instance as the kernels see it: dense distances (``sym``: symmetric), candidate
#: stops (``cand``, ``is_cand``), ``near[u]`` (``K`` nearest nodes) and its transpose
#: ``rev_ptr, rev_idx``, coverage CSR ``cov_*`` and its transpose ``by_*``, packets.
Data = namedtuple("Data", ["dist", "sym", "cand", "is_cand", "near", "rev_ptr", "rev_idx",
                           "cov_ptr", "cov_idx", "by_ptr", "by_idx", "packets"])

#: Search state: ``route[:meta[K]]``, length and value (``fmeta``), stop positions
#: (``pos``, -1 for non-stops and the two ends), ``inroute``, ``cnt``, ``gain``, the
#: insertion cache (``ext`` over edge ``ea -> eb``, ``dirty``), the touched list and
#: queue, ``blocked`` (tabu), per-candidate ``noise``, two scratch masks and the stops'
#: loss / saving ratios while :func:`.insertion.drop_to` runs (``drop``).
State = namedtuple("State", ["route", "meta", "fmeta", "pos", "inroute", "cnt", "gain", "ext",
                             "ea", "eb", "dirty", "touched", "tmark", "queue", "inq",
                             "blocked", "noise", "mark", "buf", "drop"])

K, NT, QH, QN = 0, 1, 2, 3  # meta: route size, touched count, queue head, queue count
LEN, VAL = 0, 1  # fmeta: route length, route value
