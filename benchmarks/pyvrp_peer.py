"""PyVRP as the peer of ``ils`` in the benchmarks (``pip install pyvrp``; not a dependency).

The orienteering problem as PyVRP's prize-collecting VRP: one vehicle, clients optional with
their packets as prizes, ``max_distance`` = the budget. PyVRP minimises distance cost plus
uncollected prizes, so prizes are scaled by ``budget + 1``: one packet outweighs any tour
length, and among tours with equal packets the shorter wins. Distances must be integers
(the OPLib rules round them). The returned route is validated by dcr-opt like every other.
"""

from __future__ import annotations

import numpy as np

from dcr_opt import Instance, Problem, evaluate


def pyvrp_route(instance: Instance, budget: float, seconds: float, seed: int = 1
                ) -> tuple[int, tuple[int, ...] | None]:
    """``(packets, route ids)`` of PyVRP's best feasible solution (``(0, None)`` if none)."""
    import pyvrp
    from pyvrp.stop import MaxRuntime

    if instance.end_is_distinct or instance.transmission_range:
        raise ValueError("the PyVRP peer models closed BC-TSP tours only")
    dist = np.asarray(instance.dist)
    if not np.array_equal(dist, np.round(dist)):
        raise ValueError("PyVRP needs integer distances")
    scale = int(budget) + 1
    locs = [pyvrp.Location(float(x), float(y)) for x, y in instance.xy]
    sensors = [int(i) for i in instance.sensors]
    clients = [pyvrp.Client(location=i, prize=int(instance.packets[i]) * scale, required=False)
               for i in sensors]
    data = pyvrp.ProblemData(
        locations=locs, clients=clients, depots=[pyvrp.Depot(location=0)],
        vehicle_types=[pyvrp.VehicleType(num_available=1, max_distance=int(budget))],
        distance_matrices=[dist.astype(np.int64)],
        duration_matrices=[np.zeros_like(dist, dtype=np.int64)])
    res = pyvrp.solve(data, stop=MaxRuntime(seconds), seed=seed, display=False)
    best = res.best
    if not best.is_feasible() or not best.routes():
        return 0, None
    # a client activity's idx is its index in ``clients``
    visits = [sensors[a.idx] for a in best.routes()[0] if a.is_client()]
    route = instance.to_ids([instance.start, *visits, instance.end])
    return evaluate(instance, Problem.TSP, budget, route).objective, route
