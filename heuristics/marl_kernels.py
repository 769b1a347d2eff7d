"""The compiled (numba) kernels of MARL: the learning episodes and the execution stage
(see :mod:`.marl` for the algorithm and its deviations from the thesis)."""

from __future__ import annotations

import numpy as np

from dcr_opt.compiled import jit

#: With the thesis's W = 10,000, a route collecting every packet is reinforced by half
#: the initial Q value (``W / REWARD_SCALE * Q0``).
REWARD_SCALE = 20_000.0


@jit
def _feasible_max_q(q, dist, r, t, left, visited, gain):
    best = 0.0
    found = False
    for z in range(dist.shape[0]):
        if visited[z] or gain[z] <= 0.0:
            continue
        if dist[r, z] + dist[z, t] <= left and (not found or q[r, z] > best):
            best = q[r, z]
            found = True
    return best


@jit
def _visit(v, gain, covered, cov_ptr, cov_idx, rev_ptr, rev_idx, packets):
    """Collect at ``v``; update the marginal gains; return the packets added."""
    added = 0.0
    for a in range(cov_ptr[v], cov_ptr[v + 1]):
        k = cov_idx[a]
        if not covered[k]:
            covered[k] = True
            added += packets[k]
            for b in range(rev_ptr[k], rev_ptr[k + 1]):
                gain[rev_idx[b]] -= packets[k]
    return added


@jit
def learn_setup(dist, packets, cov_ptr, cov_idx, rev_ptr, rev_idx, s, t, sensors_mask, beta,
                 seed):
    """Seed numba's generator; the initial Q, 1 / w^beta, the start's gains and coverage."""
    np.random.seed(seed)  # noqa: NPY002  (numba supports the legacy generator only)
    n = dist.shape[0]
    total = packets.sum()
    mean_d = 0.0
    cnt = 0
    for i in range(n):
        for j in range(n):
            if i != j:
                mean_d += dist[i, j]
                cnt += 1
    mean_d = mean_d / max(cnt, 1) if cnt > 0 else 1.0
    if mean_d <= 0.0:
        mean_d = 1.0
    tiny = 1e-9 * mean_d
    q_init = 1.0 / (n * mean_d)
    q = np.full((n, n), q_init)
    eta = np.empty((n, n))  # 1 / w^beta, computed once
    for i in range(n):
        for j in range(n):
            eta[i, j] = 1.0 / max(dist[i, j], tiny) ** beta
    gain0 = np.zeros(n)
    covered0 = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        for a in range(cov_ptr[i], cov_ptr[i + 1]):
            gain0[i] += packets[cov_idx[a]]
    base = _visit(s, gain0, covered0, cov_ptr, cov_idx, rev_ptr, rev_idx, packets)
    if t != s:
        base += _visit(t, gain0, covered0, cov_ptr, cov_idx, rev_ptr, rev_idx, packets)
    for v in range(n):
        if not sensors_mask[v]:
            gain0[v] = 0.0
    return q, eta, gain0, covered0, base, q_init, total


@jit
def learn(q, eta, gain0, covered0, base, q_init, total, reward, best_route, best, dist, packets,
           cov_ptr, cov_idx, rev_ptr, rev_idx, s, t, budget, episodes, agents, alpha, gamma, q0,
           delta, w_reward, thesis_reward):
    """``episodes`` more learning episodes on ``q`` and ``reward`` (updated in place).

    ``best_route`` and ``best = [best_prize, best_len]`` carry the best agent route across
    calls, so running the episodes in several calls gives the same result as in one.
    """
    n = dist.shape[0]
    best_prize = best[0]
    best_len = int(best[1])
    routes = np.empty((agents, n + 2), dtype=np.int64)
    lens = np.zeros(agents, dtype=np.int64)
    prize = np.zeros(agents)
    left = np.zeros(agents)
    here = np.zeros(agents, dtype=np.int64)
    done = np.zeros(agents, dtype=np.bool_)
    visited = np.zeros((agents, n), dtype=np.bool_)
    gain = np.zeros((agents, n))
    covered = np.zeros((agents, n), dtype=np.bool_)
    weights = np.zeros(n)
    for _ep in range(episodes):
        for j in range(agents):
            lens[j] = 1
            routes[j, 0] = s
            prize[j] = base
            left[j] = budget
            here[j] = s
            done[j] = False
            visited[j, :] = False
            visited[j, s] = True
            visited[j, t] = True
            gain[j, :] = gain0
            covered[j, :] = covered0
        active = agents
        while active > 0:
            for j in range(agents):
                if done[j]:
                    continue
                r = here[j]
                total_w = 0.0
                best_w = -1.0
                best_u = -1
                for u in range(n):
                    weights[u] = 0.0
                    if visited[j, u] or gain[j, u] <= 0.0:
                        continue
                    if dist[r, u] + dist[u, t] > left[j]:
                        continue
                    qv = q[r, u] if delta == 1.0 else q[r, u] ** delta
                    val = qv * gain[j, u] * eta[r, u]
                    weights[u] = val
                    total_w += val
                    if val > best_w:
                        best_w = val
                        best_u = u
                if best_u < 0:
                    # termination: go to t
                    done[j] = True
                    active -= 1
                    left[j] -= dist[r, t]
                    nxt = _feasible_max_q(q, dist, t, t, left[j], visited[j], gain[j])
                    q[r, t] = (1 - alpha) * q[r, t] + alpha * gamma * nxt
                    routes[j, lens[j]] = t
                    lens[j] += 1
                    here[j] = t
                    continue
                if np.random.random() <= q0 or total_w <= 0.0:  # noqa: NPY002
                    u = best_u
                else:
                    x = np.random.random() * total_w  # noqa: NPY002
                    acc = 0.0
                    u = best_u
                    for c in range(n):
                        if weights[c] > 0.0:
                            acc += weights[c]
                            if acc >= x:
                                u = c
                                break
                left[j] -= dist[r, u]
                prize[j] += _visit(u, gain[j], covered[j], cov_ptr, cov_idx, rev_ptr, rev_idx,
                                   packets)
                visited[j, u] = True
                nxt = _feasible_max_q(q, dist, u, t, left[j], visited[j], gain[j])
                q[r, u] = (1 - alpha) * q[r, u] + alpha * gamma * nxt
                routes[j, lens[j]] = u
                lens[j] += 1
                here[j] = u
        jb = 0
        for j in range(1, agents):
            if prize[j] > prize[jb]:
                jb = j
        if prize[jb] > best_prize:
            best_prize = prize[jb]
            best_len = lens[jb]
            for i in range(best_len):  # a loop: numba compiles a slice assignment slowly
                best_route[i] = routes[jb, i]
        if prize[jb] - base > 0.0 and total > 0.0:
            if thesis_reward:
                delta_r = w_reward / prize[jb]
            else:
                delta_r = (w_reward / REWARD_SCALE) * q_init * prize[jb] / total
            for a in range(lens[jb] - 1):
                u = routes[jb, a]
                v = routes[jb, a + 1]
                reward[u, v] += delta_r
                mq = q[v, 0]
                for b in range(1, n):
                    if q[v, b] > mq:
                        mq = q[v, b]
                q[u, v] = (1 - alpha) * q[u, v] + alpha * (reward[u, v] + gamma * mq)
    best[0] = best_prize
    best[1] = best_len


@jit
def execute(q, dist, packets, cov_ptr, cov_idx, rev_ptr, rev_idx, s, t, sensors_mask, budget):
    n = dist.shape[0]
    gain = np.zeros(n)
    for i in range(n):
        for a in range(cov_ptr[i], cov_ptr[i + 1]):
            gain[i] += packets[cov_idx[a]]
    covered = np.zeros(n, dtype=np.bool_)
    prize = _visit(s, gain, covered, cov_ptr, cov_idx, rev_ptr, rev_idx, packets)
    if t != s:
        prize += _visit(t, gain, covered, cov_ptr, cov_idx, rev_ptr, rev_idx, packets)
    visited = np.zeros(n, dtype=np.bool_)
    visited[s] = True
    visited[t] = True
    route = np.empty(n + 2, dtype=np.int64)
    route[0] = s
    k = 1
    r = s
    left = budget
    while True:
        best_u = -1
        for u in range(n):
            if visited[u] or not sensors_mask[u] or gain[u] <= 0.0:
                continue
            if dist[r, u] + dist[u, t] > left:
                continue
            if best_u < 0 or q[r, u] > q[r, best_u]:
                best_u = u
        if best_u < 0:
            break
        left -= dist[r, best_u]
        prize += _visit(best_u, gain, covered, cov_ptr, cov_idx, rev_ptr, rev_idx, packets)
        visited[best_u] = True
        route[k] = best_u
        k += 1
        r = best_u
    route[k] = t
    return route[:k + 1].copy(), prize
