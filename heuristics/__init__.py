"""Heuristics for BC-TSP and BC-CSP; importing this package registers them."""

if __name__ != "dcr_opt.heuristics":  # e.g. ``import heuristics`` from the repository root
    raise ImportError(f"this folder is the package dcr_opt.heuristics: import it under that "
                      f"name, not as {__name__!r} (pip install -e . installs it)")

from . import greedy, ils, marl, yang  # noqa: E402, F401  (registration)
