"""The exact-solve driver shared by the formulations: warm start, root cuts, cut loop, Result.

``mtz``, ``mtz-dl``, ``scf`` and ``mcf`` are one MIP solve each. ``lazy`` on a back end that
separates in its own tree (:class:`.SeparatingBackend`: ``scip``, ``gurobi``) is one
branch-and-cut solve: the driver hands it the formulation's :class:`.Separation`, skips the
root cutting planes (step 3), and step 4 ends after its one MIP (no subtour is left). On
``highs`` and ``cbc`` it is a cut loop on a persistent model, because HiGHS's
lazy-constraint callback does not fire (its input cannot add rows) and Pyomo gives CBC
none. The steps live in their own modules: the warm start in :mod:`.warm_start`, the
incumbent and bound in :mod:`.incumbent`, the run's state in :mod:`.exact_run`, the cut
loop in :mod:`.cut_loop`, the in-tree separation in :mod:`.in_tree`:

1. Warm start: a heuristic's route (by default a short ILS run; ``"none"`` for none),
   validated; its time counts in the run. The packets within reach of the budget
   (:attr:`.FormulationData.reach_bound`) bound the run before any LP; a time limit that
   runs out while the model is built or loaded ends the run there (no solve is started).
   **Priced root** (``lazy`` with a warm start, :mod:`.priced_root`): the root LP on a
   core of near edges, priced over every edge; its bound holds for every edge, and the
   model is built on the edges a better route may use (the run is then ``restricted``).
2. LP relaxation without subtour cuts: ``root_lp_bound`` (the priced root's, when it ran;
   after a priced-out priced root a back end that separates in its tree solves no LP
   before its MIP, whose root is that LP).
3. Root cutting planes: GSECs separated from fractional LP solutions by minimum
   ``s``-``k`` cuts (max-flow), LP re-solved, until none is violated (``root_bound``).
   Every 10 rounds and before each MIP, reduced-cost fixing: an ``x`` or ``y`` at 0 in the
   last LP whose reduced cost shows that using it cannot beat the best route by one packet
   is fixed to 0 (then the MIP holds only better routes; a start that uses a fixed
   variable is not passed).
4. Re-solve loop: each MIP is a relaxation of the problem, so its dual bound is a valid
   upper bound (the smallest is kept). Subtours of its solution and of every improving
   incumbent seen by the callback become GSECs; the depot's cycle of every incumbent,
   repaired by 2-opt / Or-opt and insertion, is validated and becomes the next MIP start
   when it is the best route so far. It stops when a MIP solution has no subtour (then it
   is optimal), when the best route reaches the bound, or at the time limit.

Objectives are integer packet counts, so a bound ``b`` is reported as ``floor(b + tol)``.
Nothing is papered over: every MIP solution's objective is recomputed from its values
(a mismatch is solved again on a cleared solver, then reported), and a bound below a
validated route is an error (status ``error``, both numbers in the notes), never raised
to the route's value. The one exception is proved, not assumed: once variables are fixed
by reduced cost, the restricted model holds only routes better than the incumbent, so
``max(bound, incumbent)`` is the valid bound.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

from dcr_opt.errors import DcrError
from dcr_opt.instance import Instance
from dcr_opt.options import check_int, check_seed, check_time_limit
from dcr_opt.registry import DEFAULT_SOLVER, get_solver, route_repair
from dcr_opt.solution import Problem, Result, Status
from dcr_opt.stats import ExactStats

from . import in_tree
from .backend import SeparatingBackend, SolverOptions
from .cut_loop import resolve_loop, root_cutting_planes
from .data import FormulationData
from .exact_run import Formulation, Repair, RunState
from .improving import LeaveSet, route_leaves
from .incumbent import Incumbent
from .settings import ExactSettings
from .warm_start import DEFAULT_WARM_START, resolve_warm_start

if TYPE_CHECKING:
    from .priced_root import PricedRoot

__all__ = ["Formulation", "check_exact_options", "solve_exact"]


def finish(run: RunState, mip_gap: float, solver: str) -> Result:
    """The Result: error on a conflict, else optimal, time limit or feasible (step 4)."""
    best, stats, notes = run.best, run.stats, run.notes
    elapsed = best.now()
    stats.time_to_first_s, stats.time_to_best_s = best.first_s, best.best_s
    stats.route_source = best.source
    stats.trace = (*best.trace, (elapsed, None if best.objective is None
                                 else float(best.objective), best.bound))
    common = dict(method=run.form.name, solver=solver, stats=stats)
    if best.conflicts:
        found = ("no route" if best.route is None else
                 f"best route {' '.join(map(str, run.instance.to_ids(best.route)))} "
                 f"({best.objective} packets, {best.source})")
        return Result.without_route(
            run.instance, run.problem, run.budget, status=Status.ERROR,
            notes=(*notes, *(f"inconsistent: {c}" for c in best.conflicts), found), **common)
    if best.route is None:
        status = Status.TIME_LIMIT_NO_SOLUTION if run.hit_limit else Status.ERROR
        return Result.without_route(run.instance, run.problem, run.budget, status=status,
                                    bound=best.bound, notes=tuple(notes), **common)
    gap_ok = (best.bound is not None and
              (best.closed or (mip_gap > 0 and best.bound - best.objective
                               <= mip_gap * max(abs(best.bound), abs(best.objective)))))
    if gap_ok:
        status = Status.OPTIMAL
        if not best.closed:
            notes.append(f"optimal within the requested mip gap {mip_gap:g}")
    elif run.hit_limit:
        status = Status.TIME_LIMIT
    else:
        status = Status.FEASIBLE
        notes.append("stopped without a proof before the time limit (see the notes above)")
    notes.append(f"route from the {best.source}")
    return Result.from_route(run.instance, run.problem, run.budget,
                             run.instance.to_ids(best.route), status=status, bound=best.bound,
                             notes=tuple(notes), **common)


def check_exact_options(time_limit: Any, mip_gap: Any, threads: Any, seed: Any,
                        root_rounds: Any) -> None:
    """One-line errors for exact-method options of the wrong type or range."""
    check_time_limit(time_limit)
    if isinstance(mip_gap, bool) or not isinstance(mip_gap, int | float) or not (
            0 <= mip_gap < 1):
        raise DcrError(f"mip gap must be a number in [0, 1), got {mip_gap!r}")
    check_int("threads", threads, low=1)
    check_seed(seed)
    check_int("root_rounds", root_rounds, low=0)


def solve_exact(form: Formulation, instance: Instance, problem: Problem, budget: float, *,
                solver: str = DEFAULT_SOLVER, time_limit: float | None = None, mip_gap: float = 0.0,
                threads: int = 1, seed: int = 0, verbose: bool = False,
                warm_start: Any = DEFAULT_WARM_START, root_rounds: int = 1000,
                settings: Any = None, repair: Repair | None = None) -> Result:
    """Solve one case exactly with ``form`` on ``solver``; see the module docstring.

    ``settings``: an :class:`.settings.ExactSettings` or a dict of its fields (what ships
    when None). ``repair`` turns a MIP solution's depot cycle or an LP rounding into a route
    (default: the registry's :func:`~dcr_opt.registry.route_repair`, the ILS's local
    optimum)."""
    check_exact_options(time_limit, mip_gap, threads, seed, root_rounds)
    settings = ExactSettings.from_value(settings)
    spec = get_solver(solver)
    spec.require()
    t0 = time.perf_counter()
    best = Incumbent(instance, problem, budget, t0)
    stats = ExactStats(form.name)
    warm, warm_label = resolve_warm_start(instance, problem, budget, warm_start, time_limit,
                                          settings.warm_start_stall)
    if warm_label:
        stats.warm_start = warm_label
        if best.offer(warm, f"warm start ({warm_label})"):
            stats.warm_start_objective = best.objective

    deadline = None if time_limit is None else t0 + time_limit
    priced = _priced_root(form, instance, problem, budget, settings, best, stats, time_limit)
    tb = time.perf_counter()
    # With nothing eliminated the priced root has only its bound to give, and its tight
    # GSECs as model rows (constraints, not SCIP pool cuts) lengthen SCIP's search
    # (docs/benchmarks.md), so the MIP is then the unpriced one.
    if priced is not None and len(priced.kept) < priced.edges:
        m = form.build_model(instance, problem, budget, settings, edges=priced.kept)
        for key in priced.cuts if settings.priced_root_rows else ():
            # the MIP start is the incumbent: a set it stays inside would make it infeasible
            if isinstance(key[0], LeaveSet) and not route_leaves(key[0], best.route or []):
                continue
            form.add_cut(m, *key)
            stats.cuts += 1
    else:
        m = (form.build_model(instance, problem, budget, settings) if form.takes_settings
             else form.build_model(instance, problem, budget))
    stats.build_s = time.perf_counter() - tb
    stats.variables = m.nvariables()
    stats.constraints = m.nconstraints()
    data = getattr(m, "dcr", None)
    if not isinstance(data, FormulationData):
        data = FormulationData(instance, problem, budget)
    best.tighten(data.reach_bound, "the packets within reach of the budget")
    run = RunState(form, instance, problem, budget, m, None, best, deadline, stats,
                   repair or route_repair())
    if out_of_time(run, "building the model") or best.closed:
        return finish(run, mip_gap, solver)
    run.loaded = spec.factory(m, SolverOptions(time_limit, mip_gap, threads, seed, verbose,
                                               settings))
    if out_of_time(run, f"loading the model into {solver}"):
        return finish(run, mip_gap, solver)
    in_tree_cuts = form.separate is not None and isinstance(run.backend, SeparatingBackend)
    if in_tree_cuts:
        run.backend.set_separation(in_tree.separation(run))
        root_rounds = 0  # the solver separates at the root and in the tree
        stats.separation = "in the tree"
    elif form.separate is not None:
        stats.separation = "re-solve loop"
    # In-tree, the MIP's root solves the same LP: after a priced root that was priced
    # out (its bound is an LP bound of every edge) a separate LP relaxation would only
    # solve it twice, and at 1,000 nodes (500,000 columns) that first copy alone outlasted
    # the time limit. A root stopped before (time, a failed solve) has only a Lagrangian
    # bound, which the restricted model's LP can improve on.
    if not (in_tree_cuts and priced is not None and priced.priced_out):
        root_cutting_planes(run, root_rounds, time_limit)
    resolve_loop(run)
    return finish(run, mip_gap, solver)


#: The priced root may use at most this share of a time limit (the MIP needs the rest).
PRICED_ROOT_SHARE = 0.5


def _priced_root(form: Formulation, instance: Instance, problem: Problem, budget: float,
                 settings: ExactSettings, best: Incumbent, stats: ExactStats,
                 time_limit: float | None) -> PricedRoot | None:
    """Step 1b (``lazy`` with a warm start): the priced root's bound, and the edges the
    MIP keeps. Its bound is valid for every edge; once it has dropped an edge or stop
    the incumbent is ``restricted`` (the MIP holds only better routes)."""
    if not (form.prices_edges and settings.priced_root) or best.objective is None:
        return None
    data = FormulationData(instance, problem, budget)
    if not data.symmetric:
        return None  # the builder says why
    from .priced_root import priced_root  # HiGHS loads only for a priced root
    deadline = (None if time_limit is None
                else best.t0 + time_limit * PRICED_ROOT_SHARE)
    priced = priced_root(data, best.objective, best.route, neighbours=settings.core_neighbours,
                         deadline=deadline, conflict_rows=settings.conflict_rows,
                         path_cuts=settings.path_cuts, improving=settings.improving_rows)
    if priced is None:
        return None
    stats.priced_root_s, stats.priced_root_bound = priced.seconds, priced.bound
    stats.usable_edges, stats.kept_edges = priced.edges, len(priced.kept)
    stats.root_lp_bound = priced.lp_bound
    stats.rounds += priced.cut_rounds
    stats.leave_rows = priced.leave_rows
    if priced.leave_rows and priced.bound < best.objective + 1:
        # a bound of the routes better than the incumbent only (:mod:`.improving`): below
        # the incumbent plus one packet, it proves the incumbent optimal
        best.restricted = True
    best.tighten(priced.bound, "the priced root LP")
    if best.conflicts:
        return None
    if len(priced.kept) < priced.edges:
        best.restricted = True
    return priced


def out_of_time(run: RunState, step: str) -> bool:
    """True (and noted) when the time limit ran out during ``step``: no solve is started."""
    left = run.remaining()
    if left is None or left > 0.05:
        return False
    run.hit_limit = True
    run.notes.append(f"the time limit ran out while {step} ({run.best.now():.2f} s); "
                     f"the bound counts the packets within reach of the budget")
    return True
