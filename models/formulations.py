"""Registers the exact methods ``mtz``, ``mtz-dl`` and ``lazy``; Pyomo loads when one runs.

The formulations themselves live in :mod:`.mtz` and :mod:`.lazy`, the driver in
:mod:`.driver`; this module only names them, so listing methods imports neither.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from dcr_opt.registry import MethodKind, register_method

if TYPE_CHECKING:
    from dcr_opt.instance import Instance
    from dcr_opt.solution import Problem, Result

    from .exact_run import Formulation

#: Options every exact method takes (see :func:`.driver.solve_exact`).
EXACT_OPTIONS = ("solver", "time_limit", "mip_gap", "threads", "seed", "verbose", "warm_start",
                 "root_rounds", "settings")

SUMMARIES = {
    "mtz": "MTZ formulation (thesis ILP, corrected), one MIP solve",
    "mtz-dl": "MTZ with Desrochers-Laporte lifting, one MIP solve",
    "lazy": "Undirected formulation with GSECs: branch-and-cut on scip; root cuts, "
            "reduced-cost fixing and a re-solve loop on highs and cbc",
    "scf": "Single-commodity flow (Gavish-Graves), directed, one MIP solve",
    "mcf": "Multi-commodity flow, one commodity per stop (LP = directed subtour "
           "relaxation; O(n^3) size), one MIP solve",
}


def builtin(name: str) -> Formulation:
    """The built-in formulation ``name`` (imports Pyomo and the formulation modules)."""
    from functools import partial

    from . import cutset_branching, flow, lazy, mtz
    from .exact_run import Formulation
    from .separation import fractional_leave_rows, separate_lazy

    if name == "lazy":
        return Formulation("lazy", lazy.build_model, lazy.set_start, lazy.route_from_values,
                           add_cut=lazy.add_cut, separate=separate_lazy,
                           branch=cutset_branching.branch, takes_settings=True,
                           prices_edges=True, separate_improving=fractional_leave_rows)
    if name == "scf":
        return Formulation("scf", flow.build_scf, flow.set_scf_start, flow.route_from_values)
    if name == "mcf":
        return Formulation("mcf", flow.build_mcf, flow.set_mcf_start, flow.route_from_values)
    build = partial(mtz.build_model, lifted=True) if name == "mtz-dl" else mtz.build_model
    return Formulation(name, build, mtz.set_start, mtz.route_from_values)


def register_exact(name: str, formulation: Callable[[], Formulation], summary: str) -> None:
    """Register the exact method ``name``; ``formulation()`` is called when it runs."""

    def run(instance: Instance, problem: Problem, budget: float, **options: Any) -> Result:
        from .driver import solve_exact

        return solve_exact(formulation(), instance, problem, budget, **options)

    def prepare(options: dict[str, Any]) -> None:
        """Off the clock: import Pyomo, the driver and the solver's back end, compile the
        warm start's kernels and (cut loop) the repair's and the min-cut separation's."""
        from dcr_opt.errors import DcrError
        from dcr_opt.registry import DEFAULT_SOLVER, get_method, get_solver

        from .warm_start import DEFAULT_WARM_START

        # The run itself reports an unknown or missing solver.
        with contextlib.suppress(DcrError, ImportError):
            get_solver(options.get("solver", DEFAULT_SOLVER)).factory  # noqa: B018

        form = formulation()
        if form.prices_edges:
            from . import priced_root  # noqa: F401 (HiGHS, the priced root's LP)
        warm = options.get("warm_start", DEFAULT_WARM_START)
        if warm == DEFAULT_WARM_START:
            warm = "ils"
        if isinstance(warm, str) and warm != "none":
            spec = get_method(warm)
            if spec.prepare is not None:
                spec.prepare({})
        if form.add_cut is not None:
            from dcr_opt.registry import prepare_route_repair

            from .min_cut import warm_up as warm_up_cuts

            prepare_route_repair()
            warm_up_cuts()

    run.__name__ = f"solve_{name.replace('-', '_')}"
    run.__doc__ = f"Exact method {name!r}: see :func:`dcr_opt.models.driver.solve_exact`."
    register_method(name, kind=MethodKind.EXACT, summary=summary, options=EXACT_OPTIONS,
                    prepare=prepare)(run)


def register_formulation(form: Formulation, summary: str) -> None:
    """Register ``form`` as an exact method under its name (it runs on the shared driver,
    with every exact option)."""
    register_exact(form.name, lambda: form, summary)


for _name, _summary in SUMMARIES.items():
    register_exact(_name, lambda name=_name: builtin(name), _summary)
