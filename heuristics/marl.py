"""Multi-agent Q-learning (MARL) of the thesis, chapter 5, Algorithm 3, compiled with numba.

The learning stage follows Algorithm 3 (an Ant-Q scheme): ``m`` agents leave the start
each episode, move by the action rule (exploit with probability ``q0``: the unvisited
budget-feasible node maximising ``Q(r,u)^delta * p_u / w(r,u)^beta``; otherwise sample
with probability proportional to it), update ``Q`` on every move, and the best route of
the episode is reinforced. Deviations (``docs/deviations.md``):

- a node is a candidate only when it adds packets (``p_u > 0``; BC-CSP: packets within
  ``Tr`` the agent has not collected yet), so zero prizes never enter a ratio or an empty
  distribution; a zero distance is replaced by a tiny one (co-located nodes rank first);
- the delayed reward is ``(W / 20000) * Q0 * P / P_all`` (``P`` the episode's best prize,
  ``P_all`` all packets, ``Q0`` the initial Q value) instead of ``W / P``, which divides
  by zero, rewards poorer routes more, and is so large next to ``Q0`` that every agent
  locks onto the first episode's best route (``reward="thesis"`` keeps it for
  comparison); an episode where no agent collects anything reinforces nothing;
- the execution stage picks the argmax-``Q`` node among unvisited budget-feasible nodes
  that add packets, then goes to the end node (the thesis's argmax over all nodes can
  revisit nodes and break the budget); the result is the better of that route and the
  best agent route seen while learning;
- both routes are then polished by local search (2-opt, Or-opt, insertion into the freed
  budget, 1-1 exchanges), as ant-colony methods customarily are (``local_search=False``
  returns the learned routes untouched).
"""

from __future__ import annotations

import time

import numpy as np

from dcr_opt.compiled import compile_notice
from dcr_opt.errors import DcrError
from dcr_opt.instance import Instance
from dcr_opt.options import check_int, check_real, check_seed, check_time_limit
from dcr_opt.registry import MethodKind, register_method
from dcr_opt.solution import Problem, Result, budget_cap, route_length, route_value
from dcr_opt.stats import HeuristicStats

from .common import CHUNK_S, collects, csr, resolve_count
from .ils import local_optimum, warm_up_instance
from .marl_kernels import execute, learn, learn_setup

#: Learning episodes when neither a count nor a time limit is given (the thesis's value).
DEFAULT_EPISODES = 10_000


def marl_route(instance: Instance, problem: Problem, budget: float, *, seed: int = 0,
               episodes: int | None = None, agents: int = 10, alpha: float = 0.1,
               gamma: float = 0.3, q0: float = 0.5, delta: float = 1.0, beta: float = 2.0,
               w: float = 10_000.0, reward: str = "scaled", local_search: bool = True,
               time_limit: float | None = None) -> list[int]:
    """Route (indices, start to end) learned by MARL; see the module docstring.

    With ``time_limit`` the episodes run in chunks of about 0.05 s and learning stops at
    the limit (the result can then depend on the machine's speed); without it, or when all
    episodes fit, the route depends on the seed alone. ``episodes=None``: until the limit
    when one is given, else :data:`DEFAULT_EPISODES`.
    """
    if reward not in ("scaled", "thesis"):
        raise DcrError(f"reward must be 'scaled' or 'thesis', got {reward!r}")
    time_limit = check_time_limit(time_limit)
    episodes = resolve_count("episodes", episodes, time_limit, DEFAULT_EPISODES)
    agents = check_int("agents", agents, low=1)
    seed = check_seed(seed)
    alpha, gamma, q0 = (check_real(k, v, low=0.0, high=1.0)
                        for k, v in (("alpha", alpha), ("gamma", gamma), ("q0", q0)))
    delta, beta = (check_real(k, v, low=0.0) for k, v in (("delta", delta), ("beta", beta)))
    w = check_real("w", w, low=0.0, low_open=True)
    if not isinstance(local_search, bool):
        raise DcrError(f"local_search must be True or False, got {local_search!r}")
    cover = collects(instance, problem)
    cov_ptr, cov_idx = csr(cover)
    rev_ptr, rev_idx = csr(cover.T)
    dist = np.ascontiguousarray(instance.dist, dtype=np.float64)
    packets = instance.packets.astype(np.float64)
    mask = np.zeros(instance.size, dtype=np.bool_)
    mask[instance.sensors] = True
    cap = budget_cap(budget)
    s, t = instance.start, instance.end
    q, eta, gain0, covered0, base, q_init, total = learn_setup(
        dist, packets, cov_ptr, cov_idx, rev_ptr, rev_idx, s, t, mask, beta, seed)
    rewards = np.zeros_like(q)
    best_route = np.empty(instance.size + 2, dtype=np.int64)
    best = np.array([-1.0, 0.0])
    t_end = None if time_limit is None else time.perf_counter() + time_limit
    chunk = 1  # then chunks of about CHUNK_S: the limit and signals are seen between them
    done = 0
    while done < episodes:
        tick = time.perf_counter()
        if t_end is not None and tick > t_end:
            break
        step = min(chunk, episodes - done)
        learn(q, eta, gain0, covered0, base, q_init, total, rewards, best_route, best, dist,
               packets, cov_ptr, cov_idx, rev_ptr, rev_idx, s, t, cap, step, agents, alpha,
               gamma, q0, delta, w, reward == "thesis")
        done += step
        per = (time.perf_counter() - tick) / step
        chunk = max(1, min(1000, int(CHUNK_S / max(per, 1e-9))))
    learned = best_route[:int(best[1])]
    executed, exec_prize = execute(q, dist, packets, cov_ptr, cov_idx, rev_ptr, rev_idx, s, t,
                                    mask, cap)
    routes = [[int(v) for v in executed]]
    if len(learned) >= 2:
        routes.append([int(v) for v in learned])
    if local_search:
        routes = [local_optimum(instance, problem, budget, r) for r in routes]
    dist = instance.dist
    return max(routes, key=lambda r: (route_value(instance, problem, r),
                                      -route_length(instance, r)))


_warm = False


def warm_up(options: dict | None = None) -> None:
    """Compile (or load from the cache) the learning kernels and the local search once per
    process, on a three-sensor case, so that no run's ``runtime_s`` includes it."""
    global _warm
    if _warm:
        return
    inst = warm_up_instance()
    with compile_notice("MARL"):
        for problem in Problem:
            marl_route(inst, problem, 3.0, episodes=2, agents=2)
    _warm = True


@register_method("marl", kind=MethodKind.HEURISTIC, randomized=True, prepare=warm_up,
                 options=("seed", "episodes", "agents", "alpha", "gamma", "q0", "delta", "beta",
                          "w", "reward", "local_search", "time_limit"), until_limit="episodes",
                 default_count=DEFAULT_EPISODES,
                 summary="Thesis Algorithm 3: multi-agent Q-learning (numba), then local search")
def marl(instance: Instance, problem: Problem, budget: float, *, seed: int = 0,
         episodes: int | None = None, agents: int = 10, alpha: float = 0.1, gamma: float = 0.3,
         q0: float = 0.5, delta: float = 1.0, beta: float = 2.0, w: float = 10_000.0,
         reward: str = "scaled", local_search: bool = True,
         time_limit: float | None = None) -> Result:
    """Multi-agent reinforcement learning for BC-TSP / BC-CSP (thesis Algorithm 3).

    Parameters
    ----------
    instance, problem, budget
        The instance, ``Problem.TSP`` or ``Problem.CSP``, and the budget as a distance.
    seed
        Seed of numba's generator; the same seed gives the same route.
    episodes, agents, alpha, gamma, q0, delta, beta, w
        The thesis's parameters (defaults 10,000, 10, 0.1, 0.3, 0.5, 1, 2, 10,000); with a
        ``time_limit`` and no ``episodes``, learning runs until the limit.
    reward
        ``"scaled"`` (default): delayed reward ``(W / 20000) * Q0 * P / P_all``;
        ``"thesis"``: the thesis's ``W / P`` (no reward when ``P = 0``).
    local_search
        Polish the executed and the best learned route with 2-opt, Or-opt, insertion and
        1-1 exchanges (:func:`dcr_opt.heuristics.ils.local_optimum`) and return the better
        (default ``True``; ``False`` is the thesis's algorithm alone).
    time_limit
        Optional wall-clock cap in seconds on the learning episodes (checked every ~0.05 s;
        the local search afterwards takes milliseconds at the thesis's sizes).

    Returns
    -------
    Result
        A validated route; ``stats`` records the parameters.

    Notes
    -----
    Each agent step scans all nodes: :math:`O(\\text{episodes} \\cdot m \\cdot k \\cdot n)`
    for routes of ``k`` stops. Compiled with numba (cached after the first call).

    References
    ----------
    Thesis, chapter 5; L. M. Gambardella and M. Dorigo, *Ant-Q: a
    reinforcement learning approach to the traveling salesman problem*, ICML 1995;
    M. Dorigo and L. M. Gambardella, *Ant colony system: a cooperative learning approach
    to the traveling salesman problem*, IEEE Trans. Evolutionary Computation 1 (1997)
    53-66 (local search on the ants' tours).

    Examples
    --------
    >>> from dcr_opt import Instance
    >>> inst = Instance.from_points("m", (0, 0), [(1, 1, 0, 5), (2, 0, 3, 9)])
    >>> marl(inst, Problem.TSP, 10.0, episodes=50, agents=2).objective
    14
    """
    route = marl_route(instance, problem, budget, seed=seed, episodes=episodes, agents=agents,
                       alpha=alpha, gamma=gamma, q0=q0, delta=delta, beta=beta, w=w,
                       reward=reward, local_search=local_search, time_limit=time_limit)
    stats = HeuristicStats(seed, (("episodes", episodes), ("agents", agents), ("alpha", alpha),
                                  ("gamma", gamma), ("q0", q0), ("delta", delta),
                                  ("beta", beta), ("w", w), ("reward", reward),
                                  ("local_search", local_search),
                                  ("time_limit", time_limit)))
    notes = () if episodes is not None or time_limit is None else (
        "no episode count: learned until the time limit",)
    return Result.from_route(instance, problem, budget, instance.to_ids(route), method="marl",
                             stats=stats, notes=notes)
