"""Heuristics for BC-TSP and BC-CSP; importing this package registers them."""

from . import greedy, ils, marl, yang  # noqa: F401  (registration)
