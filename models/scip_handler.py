"""SCIP's callbacks for in-tree separation (``scip`` back end): the constraint handler
that separates the driver's :class:`.Separation` and rejects subtours, the branching rule
on its disjunctions, and the recorder of new incumbents. A callback that fails stops the
solve (:func:`_guarded`)."""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from typing import Any

from pyscipopt import SCIP_EVENTTYPE, SCIP_RESULT, Branchrule, Conshdlr, Eventhdlr, Model

from . import linear
from .backend import Incumbent, ValueOf, model_value

#: The :class:`.scip_backend.ScipBackend` that owns a callback (not imported: the back end
#: imports this module). A callback reads its ``separation``, ``translation``,
#: ``settings``, ``failure``, ``lp_mode``, ``root_lp``, ``tree_rows``, ``incumbents`` and
#: ``t0``.
ScipBackend = Any


def _guarded(fallback: str) -> Callable:
    """A callback that fails stops the solve and answers ``fallback``, never a guess.

    An exception raised into SCIP ends the solve as SCIP's "unspecified error" (the
    exception, and a Ctrl-C that arrived in Python code, are lost). It is kept on the back
    end instead and raised after the solve (``KeyboardInterrupt`` as itself).
    """

    def deco(method: Callable) -> Callable:
        @functools.wraps(method)
        def wrapper(self: Any, *args: Any) -> dict[str, Any]:
            result = {"result": getattr(SCIP_RESULT, fallback)}
            if self.backend.failure is not None:
                return result
            try:
                return method(self, *args)
            except BaseException as exc:  # noqa: BLE001 - KeyboardInterrupt included
                self.backend.failure = exc
                self.model.interruptSolve()
                return result

        return wrapper

    return deco


class GsecHandler(Conshdlr):
    """Calls the driver's Separation at every node; see the module docstring."""

    def __init__(self, backend: ScipBackend) -> None:
        self.backend = backend
        self.node: tuple[int, int, float] | None = None  # (node, rounds, last bound)

    def _add(self, rows: list[Any], val: ValueOf) -> Any | None:
        """Add ``rows``: SCIP's result, or ``None`` if none of them cuts off the current
        LP solution (a result that says rows were added must change the LP, or SCIP would
        loop)."""
        violated = []
        infeasible = False
        for c in rows:
            self.backend.tree_rows.append(c)
            row = linear.row_bounds(c)  # (terms, lo, up), read once (Pyomo's repn)
            violated.append(linear.terms_violation(*row, val) > 1e-6)
            if self.backend.settings.pool_cuts:
                infeasible |= self._pool_cut(c, row, violated[-1])
            else:  # a linear constraint, which SCIP's linear handler does not separate
                self.backend.translation.add_row(c, removable=True, separate=False)
        if not any(violated):
            return None
        if not self.backend.settings.pool_cuts:
            return SCIP_RESULT.CONSADDED
        return SCIP_RESULT.CUTOFF if infeasible else SCIP_RESULT.SEPARATED

    def _pool_cut(self, c: Any, row: tuple[list[tuple[float, Any]], float | None,
                                           float | None], cuts_off: bool) -> bool:
        """The Pyomo row ``c``, read as ``row`` (:func:`.linear.row_bounds`: fixed variables
        already in the bounds), as a global cut in SCIP's cut pool, and in the LP if it cuts
        off the LP solution; whether the node's local bounds make it infeasible."""
        m = self.model
        cut = self.backend.translation.cut_row(c, row)
        m.addPoolCut(cut)
        infeasible = bool(m.addCut(cut, forcecut=True)) if cuts_off else False
        m.releaseRow(cut)
        return infeasible

    def _tailing_off(self) -> bool:
        m = self.model
        node = m.getCurrentNode().getNumber()
        lp = m.getLPObjVal()
        if m.getDepth() == 0:
            return False
        if self.node is None or self.node[0] != node:
            self.node = (node, 0, lp)
            return False
        _, rounds, last = self.node
        self.node = (node, rounds + 1, lp)
        # SCIP's LP objective is the transformed one (sign and offset may differ): the
        # change of its value, not its direction, measures progress.
        s = self.backend.settings
        return rounds + 1 >= s.node_rounds and abs(last - lp) < s.tailing_off * max(1.0, abs(lp))

    @_guarded("DIDNOTRUN")
    def conssepalp(self, constraints, nusefulconss):
        if self.backend.lp_mode or self._tailing_off():
            return {"result": SCIP_RESULT.DIDNOTRUN}
        val = self.backend.translation.lp_values()
        if self.model.getDepth() == 0:  # the root's LP value after the cuts so far
            self.backend.root_lp = self.backend.translation.objective_at(val)
        self._primal(val)
        rows = self.backend.separation.fractional(val)
        return {"result": self._add(rows, val) or SCIP_RESULT.DIDNOTFIND}

    def _primal(self, val: ValueOf) -> None:
        """Offer SCIP the route the Separation's primal heuristic builds from ``val``."""
        if not self.backend.separation.primal(val):
            return
        m, tr = self.model, self.backend.translation
        values = _transformed_values(m, [(var, model_value(v))
                                         for v, var in zip(tr.vars.variables, tr.columns,
                                                           strict=True)])
        if values is None:
            return  # no solution of SCIP's presolved problem, so no better one for SCIP
        sol = m.createSol(None)
        try:
            for var, x in values:
                m.setSolVal(sol, var, x)
        except Exception:  # noqa: BLE001 - SCIP refused a value ("error in input data")
            m.freeSol(sol)
            return
        m.trySol(sol)

    @_guarded("INFEASIBLE")
    def consenfolp(self, constraints, nusefulconss, solinfeasible):
        if self.backend.lp_mode:
            return {"result": SCIP_RESULT.FEASIBLE}
        val = self.backend.translation.lp_values()
        rows = self.backend.separation.integral(val)
        if not rows:
            return {"result": SCIP_RESULT.FEASIBLE}
        # A subtour whose cut the LP already satisfies (numerics): let SCIP branch.
        return {"result": self._add(rows, val) or SCIP_RESULT.INFEASIBLE}

    @_guarded("INFEASIBLE")
    def consenfops(self, constraints, nusefulconss, solinfeasible, objinfeasible):
        # A pseudo solution does not change when rows are added: report, SCIP branches.
        if self.backend.lp_mode:
            return {"result": SCIP_RESULT.FEASIBLE}
        violated = self.backend.separation.violated(self.backend.translation.values())
        return {"result": SCIP_RESULT.INFEASIBLE if violated else SCIP_RESULT.FEASIBLE}

    @_guarded("INFEASIBLE")
    def conscheck(self, constraints, solution, checkintegrality, checklprows, printreason,
                  completely):
        if self.backend.lp_mode:
            return {"result": SCIP_RESULT.FEASIBLE}
        val = self.backend.translation.values(solution)
        feasible = not self.backend.separation.violated(val)
        return {"result": SCIP_RESULT.FEASIBLE if feasible else SCIP_RESULT.INFEASIBLE}

    def conslock(self, constraint, locktype, nlockspos, nlocksneg):
        # The handler's one constraint: a GSEC can be violated by moving any variable
        # either way, so every column is locked in both directions.
        n = nlockspos + nlocksneg
        try:
            for var in self.backend.translation.columns:
                self.model.addVarLocksType(var, locktype, n, n)
        except ReferenceError:  # SCIP unlocks while the Python model is being freed
            pass


class DisjunctionBranching(Branchrule):
    """Branches on the disjunction the driver's Separation offers at an LP solution
    (:attr:`.Separation.branch`), one child per list of conditions, each a local row of
    its child; when it offers none, SCIP's own branching rules decide."""

    def __init__(self, backend: ScipBackend) -> None:
        self.backend = backend

    @_guarded("DIDNOTRUN")
    def branchexeclp(self, allowaddcons):
        b = self.backend
        if b.lp_mode or not allowaddcons:
            return {"result": SCIP_RESULT.DIDNOTRUN}
        children = b.separation.branch(b.translation.lp_values())
        if not children:
            return {"result": SCIP_RESULT.DIDNOTRUN}
        rows = [[b.translation.local_row(c) for c in child] for child in children]
        if any(r is None for child in rows for r in child):
            return {"result": SCIP_RESULT.DIDNOTRUN}  # a constant condition: SCIP branches
        m = self.model
        estimate = m.getLPObjVal()
        for child in rows:
            node = m.createChild(1.0, estimate)
            for row in child:
                m.addConsNode(node, row)
        return {"result": SCIP_RESULT.BRANCHED}

    def branchexecext(self, allowaddcons):
        return {"result": SCIP_RESULT.DIDNOTRUN}

    def branchexecps(self, allowaddcons):
        return {"result": SCIP_RESULT.DIDNOTRUN}


def _transformed_values(m: Model, values: list[tuple[Any, float]]
                        ) -> list[tuple[Any, float]] | None:
    """The ``(variable, value)`` pairs a solution of SCIP's transformed problem is set from,
    or ``None`` when it cannot take these values.

    Presolve or the tree may have fixed a variable globally (reduced-cost fixing against
    SCIP's incumbent): ``setSolVal`` fails for another value, and the values are no solution
    of SCIP's problem. A fixed variable at its value, and a multi-aggregated one (whose
    value follows from the others), are left out. An aggregated variable's failures are
    caught where the values are set.
    """
    out = []
    for var, x in values:
        t = m.getTransformedVar(var)
        status = t.getStatus()
        if status == "FIXED":
            if abs(t.getLbGlobal() - x) > 1e-9:
                return None
        elif status != "MULTAGGR":
            out.append((var, x))
    return out


class IncumbentRecorder(Eventhdlr):
    """Records every new best solution as an Incumbent (the run's primal trace)."""

    def __init__(self, backend: ScipBackend) -> None:
        self.backend = backend

    def eventinit(self):
        self.model.catchEvent(SCIP_EVENTTYPE.BESTSOLFOUND, self)

    def eventexit(self):
        self.model.dropEvent(SCIP_EVENTTYPE.BESTSOLFOUND, self)

    @_guarded("DIDNOTRUN")
    def eventexec(self, event):
        m, b = self.model, self.backend
        sol = m.getBestSol()
        dual = m.getDualbound()
        b.incumbents.append(Incumbent(time.perf_counter() - b.t0, m.getSolObjVal(sol),
                                      dual if math.isfinite(dual) else None,
                                      b.translation.values(sol)))
