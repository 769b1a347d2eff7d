"""Compiled (numba) granular route moves and the ruin-and-recreate loop behind ``ils``,
one family to a module:

- :mod:`.layout`: constants and the data layout (:data:`~.layout.Data`,
  :data:`~.layout.State`), no numba;
- :mod:`.refs`: the two as numba structrefs (one pointer per kernel argument);
- :mod:`.state`: bookkeeping and primitive route edits;
- :mod:`.insertion`: insertion costs, fill, drop to the budget;
- :mod:`.moves`: 2-opt, Or-opt, exchanges, the local search, ``polish``;
- :mod:`.ruins`: the ruins of an ILS iteration (removals, over-fills, the region swap);
- :mod:`.ils_loop`: restarts, recombination and a chunk of ILS iterations.

This package re-exports them (``from dcr_opt.heuristics import kernels as gk``).

numba's cache is keyed by a kernel's own file: a kernel here calls kernels of the sibling
modules, so :func:`dcr_opt.compiled.configure_numba` keeps the cache in a folder named
after a digest of every kernel module's source, and any change compiles them all again.
"""

from .ils_loop import (
    adapt_score,
    adapt_segment,
    ils_chunk,
    new_adapt,
    new_sched,
    pick,
    recombine,
    region_restart,
    restart,
    seed_rng,
)
from .insertion import (
    best_insertion,
    cached_insertion,
    drop_to,
    fill,
    insertion,
    insertions,
)
from .layout import (
    ADAPT_SEGMENT,
    ADAPT_SIZE,
    EPS,
    IN,
    KICK_WINDOW,
    KICKS_PER_STOP,
    LEN,
    LENGTH_TOL,
    LINEAR_RATIO_SHARE,
    MOVES_PER_NODE,
    N_OPS,
    N_RECREATES,
    N_RUINS,
    NO,
    NONE,
    NT,
    OR_OPT_SEGMENT,
    OUT,
    POLISH_ROUNDS,
    QH,
    QN,
    RECREATE_NOISE,
    RESTART_NOISE,
    RUIN_MAX,
    RUIN_NEAR_FILL,
    RUIN_OVERFILL,
    RUIN_RANDOM,
    RUIN_SEGMENT,
    RUIN_SHARE_MIN,
    RUIN_SHARE_SPREAD,
    RUIN_SPATIAL,
    RUIN_SWAP,
    SWAP_SHARE,
    VAL,
    YES,
    Data,
    K,
    State,
)
from .moves import (
    exchange_node,
    improve,
    kick_tour,
    local_search,
    or_opt_node,
    polish,
    two_opt_all,
    two_opt_node,
)
from .ruins import free_nodes, gather_near, overfill, region_swap, remove_near, ruin
from .state import (
    add_cover,
    clear,
    clear_queue,
    copy_prefix,
    edge_extra,
    flush,
    init_state,
    insert,
    load_route,
    loss_of,
    move_segment,
    new_state,
    other_end,
    pop,
    position,
    queue_all,
    remove,
    reverse,
    route_length_of,
    touch,
)

__all__ = [
    "EPS", "LENGTH_TOL", "MOVES_PER_NODE", "NONE", "YES", "NO", "IN", "OUT", "POLISH_ROUNDS",
    "OR_OPT_SEGMENT", "RUIN_SEGMENT", "RUIN_RANDOM", "RUIN_SPATIAL", "RUIN_OVERFILL",
    "RUIN_NEAR_FILL", "N_RUINS", "N_RECREATES", "N_OPS", "ADAPT_SEGMENT", "ADAPT_SIZE",
    "RUIN_SHARE_MIN", "RUIN_SHARE_SPREAD", "RUIN_MAX", "RECREATE_NOISE", "RESTART_NOISE",
    "LINEAR_RATIO_SHARE", "Data", "State", "K", "NT", "QH", "QN", "LEN", "VAL", "new_state",
    "copy_prefix", "clear", "init_state", "add_cover", "loss_of", "touch", "pop", "clear_queue",
    "flush", "position", "other_end", "route_length_of", "insert", "remove", "reverse",
    "move_segment", "load_route", "queue_all", "edge_extra", "best_insertion", "cached_insertion",
    "insertion", "insertions", "fill", "drop_to", "two_opt_node", "or_opt_node", "exchange_node",
    "improve", "two_opt_all", "local_search", "polish", "kick_tour", "KICKS_PER_STOP",
    "KICK_WINDOW", "ruin", "region_swap", "overfill", "remove_near", "free_nodes",
    "gather_near", "RUIN_SWAP", "SWAP_SHARE", "restart", "recombine", "region_restart", "ils_chunk",
    "new_sched",
    "seed_rng", "new_adapt", "pick", "adapt_score", "adapt_segment"
]
