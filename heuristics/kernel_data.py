"""What the granular kernels need of an instance: each node's nearest neighbours, the
reverse neighbour lists, what each stop collects and who collects each sensor, as the
kernels' :data:`.kernels.layout.Data` (``ils``, ``--improve``, Yang's algorithm and the
exact methods' route repair build it here)."""

from __future__ import annotations

from typing import Any

import numpy as np

from dcr_opt.instance import Instance
from dcr_opt.solution import Problem

from . import kernels as gk
from .common import collects, csr

#: Neighbours per node of the granular moves and the spatial ruins.
NEIGHBOURS = 40
#: Rows of the distance matrix ranked at a time when the neighbour lists are built.
_ROW_BLOCK = 256


def nearest(dist: np.ndarray, k: int) -> np.ndarray:
    """``(N, k)`` int64: each node's ``k`` nearest other nodes, nearest first (ties by
    index), ranked ``_ROW_BLOCK`` rows at a time so memory stays O(N k + N * block)."""
    n = dist.shape[0]
    k = min(k, n - 1)
    out = np.empty((n, max(k, 0)), dtype=np.int64)
    if k <= 0:
        return out
    for lo in range(0, n, _ROW_BLOCK):
        rows = np.array(dist[lo:lo + _ROW_BLOCK], dtype=np.float64)
        idx = np.arange(lo, lo + rows.shape[0])
        rows[idx - lo, idx] = np.inf  # never its own neighbour
        part = (np.argpartition(rows, k - 1, axis=1)[:, :k] if k < n - 1
                else np.argsort(rows, axis=1, kind="stable")[:, :k])
        vals = np.take_along_axis(rows, part, axis=1)
        order = np.lexsort((part, vals), axis=1)
        out[lo:lo + rows.shape[0]] = np.take_along_axis(part, order, axis=1)
    return out


def _transpose(ptr: np.ndarray, idx: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR of the transpose of an ``n x n`` CSR pattern."""
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(ptr))
    order = np.argsort(idx, kind="stable")
    t_ptr = np.zeros(n + 1, dtype=np.int64)
    np.add.at(t_ptr, idx + 1, 1)
    return np.cumsum(t_ptr), np.ascontiguousarray(rows[order])


def kernel_data(instance: Instance, problem: Problem, neighbours: int | None = None
                ) -> Any:
    """What the granular kernels need of ``instance`` (:data:`.kernels.layout.Data`)."""
    n = instance.size
    if problem is Problem.CSP:
        cov_ptr, cov_idx = csr(collects(instance, problem))
    else:  # a stop collects itself: the identity, without an N x N mask
        cov_ptr, cov_idx = np.arange(n + 1, dtype=np.int64), np.arange(n, dtype=np.int64)
    by_ptr, by_idx = _transpose(cov_ptr, cov_idx, n)
    packets = instance.packets.astype(np.float64)
    sensors = instance.sensors
    gains = np.add.reduceat(packets[cov_idx], cov_ptr[:-1]) if cov_idx.size else np.zeros(n)
    gains[np.diff(cov_ptr) == 0] = 0.0
    cand = np.ascontiguousarray(sensors[gains[sensors] > 0], dtype=np.int64)
    is_cand = np.zeros(n, dtype=np.bool_)
    is_cand[cand] = True
    dist = np.ascontiguousarray(instance.dist, dtype=np.float64)
    sym = instance.distance_rule != "EXPLICIT" or bool(np.array_equal(dist, dist.T))
    near = nearest(dist, NEIGHBOURS if neighbours is None else neighbours)
    near_ptr = np.arange(n + 1, dtype=np.int64) * near.shape[1]
    rev_ptr, rev_idx = _transpose(near_ptr, near.ravel(), n)
    from .kernels.refs import make_data  # imports numba

    return make_data(gk.Data(dist, sym, cand, is_cand, near, rev_ptr, rev_idx, cov_ptr,
                             cov_idx, by_ptr, by_idx, packets))
