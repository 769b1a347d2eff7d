"""Exact Pyomo formulations and solver back ends; importing registers them.

- :mod:`.mtz`: the thesis's MTZ model (corrected), method ``mtz``;
- :mod:`.lazy`: the undirected model with generalized subtour cuts, method ``lazy``;
- :mod:`.backends`: the ``highs`` and ``cbc`` solver back ends;
- :mod:`.driver`: warm starts, the cut loop and the Result.
"""

from . import backends, formulations  # noqa: F401  (registration)
