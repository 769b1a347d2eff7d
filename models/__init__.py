"""Exact Pyomo formulations and solver back ends; importing registers them.

- :mod:`.mtz`: the thesis's MTZ model (corrected), method ``mtz``;
- :mod:`.lazy`: the undirected model with generalized subtour cuts, method ``lazy``;
- :mod:`.backend`: the back-end protocol; :mod:`.highs_backend` and :mod:`.cbc_backend`
  implement it as the ``highs`` and ``cbc`` solvers;
- :mod:`.driver`: warm starts, the cut loop and the Result.
"""

if __name__ != "dcr_opt.models":  # e.g. ``import models`` from the repository root
    raise ImportError(f"this folder is the package dcr_opt.models: import it under that name, "
                      f"not as {__name__!r} (pip install -e . installs it)")

from . import cbc_backend, formulations, highs_backend  # noqa: E402, F401  (registration)
