"""Exact Pyomo formulations and solver back ends; importing registers them.

- :mod:`.mtz`: the thesis's MTZ model (corrected), method ``mtz``;
- :mod:`.lazy`: the undirected model with generalized subtour cuts, method ``lazy``;
- :mod:`.backend`: the back-end protocol; :mod:`.highs_backend`, :mod:`.cbc_backend` and
  :mod:`.scip_backend` implement it as the ``highs``, ``cbc`` and ``scip`` solvers (``scip``
  separates cuts in its own branch-and-cut tree);
- :mod:`.driver`: warm starts, the cut loop and the Result;
- :mod:`.formulations` and :mod:`.solvers` register the methods and back ends by name; the
  modules that import Pyomo or a solver load only when an exact method runs.
"""

if __name__ != "dcr_opt.models":  # e.g. ``import models`` from the repository root
    raise ImportError(f"this folder is the package dcr_opt.models: import it under that name, "
                      f"not as {__name__!r} (pip install -e . installs it)")

from . import formulations, solvers  # noqa: E402, F401  (registration, no Pyomo import)
