"""The cut loop of an exact run on a back end without in-tree separation (``highs``,
``cbc``): root cutting planes with reduced-cost fixing, then MIPs re-solved with the cuts
of each subtour they return (steps 2-4 of :mod:`.driver`)."""

from __future__ import annotations

import time

from .backend import MipOutcome, MipStatus, SolverFailure, ValueOf
from .exact_run import RunState, absorb, note_overrun
from .incumbent import agree_tol


def fix_by_reduced_cost(run: RunState) -> None:
    """Fix to 0 every x and y at 0 in the last LP relaxation whose reduced cost shows that
    a route using it collects at most the best route's packets."""
    bound, vals, reduced = run.last_lp
    best = run.best
    if bound is None or vals is None or reduced is None or best.objective is None:
        return
    slack = bound - best.objective - 1 + 1e-3
    m = run.model
    new = [v for comp in (m.x, m.y) for v in comp.values()
           if id(v) not in run.fixed_ids and v.ub is not None and v.ub > 0
           and vals(v) < 1e-9 and abs(reduced(v)) > slack]
    if not new:
        return
    run.backend.fix_to_zero(new)
    run.fixed.extend(new)
    run.fixed_ids.update(id(v) for v in new)
    best.restricted = True
    run.stats.fixed_by_reduced_cost = len(run.fixed)


def solve_lp(run: RunState) -> tuple[float | None, ValueOf | None]:
    limit, began = run.remaining(), time.perf_counter()
    try:
        lp, values = run.backend.solve_lp(limit)
    except SolverFailure as exc:
        run.notes.append(f"LP relaxation failed: {exc}")
        return None, None
    note_overrun(run, f"an LP relaxation on {run.backend.name}", time.perf_counter() - began,
                  limit)
    if values is not None and lp is not None:
        check = run.objective_at(values)
        if abs(check - lp) > agree_tol(lp):
            run.notes.append(f"the LP relaxation reported {lp:g} but its values give "
                             f"{check:g}; its bound is not used")
            return None, None
        run.last_lp = (lp, values, run.backend.reduced_costs())
    return lp, values


def root_cutting_planes(run: RunState, root_rounds: int, time_limit: float | None) -> None:
    """LP relaxation, then separation rounds until no cut is violated (step 2)."""
    t0 = run.best.t0
    lp, values = solve_lp(run)
    if run.stats.priced_root_bound is None:  # else the model is restricted (priced root)
        run.stats.root_lp_bound = lp
    root = lp
    form = run.form
    if form.separate is not None and values is not None:
        for _ in range(root_rounds):
            if time_limit is not None and time.perf_counter() > t0 + 0.5 * time_limit:
                run.notes.append("root cutting planes stopped at half the time limit")
                break
            if run.stats.rounds % 10 == 0:
                fix_by_reduced_cost(run)
            cuts = form.separate(run.model, values)
            if not cuts:
                break
            run.backend.add_rows([form.add_cut(run.model, *cut) for cut in cuts])
            run.stats.cuts += len(cuts)
            run.stats.rounds += 1
            lp, values = solve_lp(run)
            if values is None:
                break
            root = lp
    best = run.best
    # With fixings the LP only holds routes better than the best one: max() keeps it valid.
    run.stats.root_bound = root if best.objective is None or root is None else (
        max(root, float(best.objective)) if best.restricted else root)
    best.tighten(root, "the root LP relaxation")


def checked_mip(run: RunState, start: bool, patience: float) -> MipOutcome:
    """One MIP solve whose reported objective agrees with its solution's values.

    A disagreement (HiGHS has reported 211 with a solution worth 92 after an LP solve on
    the same object) is solved once more on a cleared solver; a second one is a conflict.
    """
    form = run.form

    def has_subtour(val: ValueOf) -> bool:
        return bool(form.add_cut is not None and form.route_from_values(run.model, val)[1])

    for attempt in (1, 2):
        # Interrupt a MIP whose incumbent has a subtour once it ran min_time (doubling).
        limit, began = run.remaining(), time.perf_counter()
        try:
            out: MipOutcome = run.backend.solve_mip(limit, start,
                                                    stop_when=has_subtour, min_time=patience)
        except SolverFailure as exc:
            return MipOutcome(MipStatus.ERROR, None, None, None, None, [], message=str(exc))
        note_overrun(run, f"the {run.backend.name} MIP", time.perf_counter() - began, limit)
        run.stats.mip_solves += 1
        run.stats.nodes += out.nodes or 0
        if out.value is None or out.objective is None:
            return out
        check = run.objective_at(out.value)
        if abs(check - out.objective) <= agree_tol(out.objective):
            return out
        text = (f"the {run.backend.name} MIP reported objective {out.objective:g} but its "
                f"solution's values give {check:g}")
        if attempt == 2:
            run.best.conflict(text + " (twice, the second time on a cleared solver)")
            return MipOutcome(MipStatus.ERROR, None, None, out.nodes, None, [], message=text)
        run.notes.append(text + "; solved again on a cleared solver")
        run.backend.reset()
    raise AssertionError("unreachable")


def resolve_loop(run: RunState) -> None:
    """MIP, cuts from its subtours, repaired starts, until proved or out of time (step 3)."""
    best, form, m = run.best, run.form, run.model
    patience = 0.5
    while not best.closed and not best.conflicts:
        remaining = run.remaining()
        if remaining is not None and remaining <= 0.05:
            run.hit_limit = True
            break
        fix_by_reduced_cost(run)
        start = best.route is not None
        if start:
            form.set_start(m, best.route)
            # A start that uses a fixed variable is not feasible for the restricted MIP.
            start = not any((v.value or 0) > 0.5 for v in run.fixed)
        out = checked_mip(run, start, patience)
        patience = min(2 * patience, 30.0)
        if out.root_bound is not None and run.stats.mip_solves == 1:
            run.stats.root_bound = out.root_bound  # in-tree: after the solver's root cuts
        if out.note:
            run.notes.append(out.note)
        if out.status is MipStatus.ERROR:
            run.notes.append(f"solver ended with {out.message}")
            break
        if out.status is MipStatus.INFEASIBLE:
            if best.restricted and best.objective is not None:
                best.tighten(best.objective, "an infeasible restricted MIP")
            else:
                best.conflict("the MIP is infeasible, but the empty route is always "
                              "feasible when the start-end distance fits the budget")
            break
        new_cuts: set[tuple[frozenset[int], int]] = set()
        for inc in out.incumbents:
            left = run.remaining()
            if left is not None and left <= 0:
                break  # out of time: the final solution below is the one that matters
            absorb(run, inc.value, new_cuts, "solver incumbent")
        final_is_route = out.value is not None and absorb(run, out.value, new_cuts,
                                                           "solver solution")
        # The dual bound, not the objective: the solvers stop at an absolute gap below 1.
        best.tighten(out.bound, f"the {run.backend.name} MIP")
        left = run.remaining()
        if out.status is MipStatus.LIMIT or (left is not None and left <= 0.05):
            run.hit_limit = True  # however the MIP ended, the run is out of time
            break
        if out.status is MipStatus.OPTIMAL and final_is_route:
            break  # optimal for a relaxation and feasible: proved (within the gap)
        if form.add_cut is None or not new_cuts:
            break
        ordered = sorted(new_cuts, key=lambda c: (len(c[0]), sorted(c[0])))
        run.backend.add_rows([form.add_cut(m, *cut) for cut in ordered])
        run.stats.cuts += len(new_cuts)
