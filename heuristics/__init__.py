"""Heuristics for BC-TSP and BC-CSP; importing this package registers them."""

from . import greedy  # noqa: F401  (registers greedy1, greedy2)
