"""The ``scip`` back end: branch-and-cut in SCIP through PySCIPOpt, cuts separated in the tree.

The built Pyomo model is compiled once (:func:`.linear.compile_model`: its variables,
linear rows and objective; the formulation is never written a second time) into a
PySCIPOpt model. For a formulation with separation (``lazy``), a constraint handler calls
the driver's :class:`.Separation`:

- on every fractional LP solution (``conssepalp``, at every node of the tree, with a
  tailing-off rule), GSECs found by max-flow become globally valid cuts: rows of SCIP's
  global cut pool (which SCIP adds to the LP again whenever an LP solution violates one)
  and, when violated, of the current LP (:data:`POOL_CUTS`);
- on every integral LP solution (``consenfolp``) and pseudo solution (``consenfops``), a
  subtour becomes a GSEC, a cut the same way;
- every candidate solution (``conscheck``: heuristics, the MIP start) with a subtour is
  rejected.

A branching rule (:class:`DisjunctionBranching`, above SCIP's own) branches on the
disjunction the Separation offers at an LP solution (``lazy``: a set of stops is left
alone or entered, :mod:`.cutset_branching`), and otherwise lets SCIP branch.

The handler owns one constraint, which locks every variable in both directions (a GSEC
can be violated by moving any of them either way): SCIP's dual reductions then never fix a
variable the handler's rows depend on, and SCIP's reduced-cost fixing against the
incumbent (which SCIP counts among the weak dual reductions) runs in the tree.

Cuts are Pyomo rows of the model (the formulation's ``add_cut``); after a solve they are
kept as rows of the SCIP problem, so a later solve starts from them. The LP relaxation (the
driver's ``root_lp_bound``) is the same SCIP model solved once with its integer variables
continuous. Time limits are wall clock (``timing/clocktype`` 2); SCIP runs on one thread
whatever ``threads`` says. The model's ``branch_priority`` suffix
(:func:`.linear.branch_priorities`) becomes SCIP's branching priorities; a row its
``lazy_row`` suffix marks (:func:`.linear.lazy_rows`) is a SCIP constraint outside the
first LP (``initial=False, removable=True``), which SCIP separates when an LP solution
violates it and checks on every solution.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from typing import Any

import pyomo.environ as pyo
from pyscipopt import (
    SCIP_EVENTTYPE,
    SCIP_PARAMSETTING,
    SCIP_RESULT,
    Branchrule,
    Conshdlr,
    Eventhdlr,
    Model,
    quicksum,
)

from . import linear
from .backend import (
    Condition,
    Incumbent,
    MipOutcome,
    MipStatus,
    Separation,
    SolverFailure,
    SolverOptions,
    ValueOf,
    log_to_stderr,
    model_value,
)

#: Separation rounds at a node below the root after which a round that raised the node's
#: LP bound by less than :data:`TAILING_OFF` (relative) ends the separation there.
NODE_ROUNDS = 5
TAILING_OFF = 1e-3

#: SCIP parameters with in-tree separation. Gomory cuts on ``lazy``'s 10,000-row LPs took
#: 3 s a round at the root (21 s of a 40 s run on T1 at 200 Wh, SCIP's statistics). Without
#: them (benchmarks/scip_gomory.py, 11 cases at 180 s side by side; docs/models.md has the
#: table) 6 cases were proved against 4, each faster, and 3 of the others ended with a
#: higher bound (at most 1.5%).
SEPARATION_PARAMS: dict[str, Any] = {"separating/gomory/freq": -1}

#: SCIP's node selection with in-tree separation: best bound first, no plunging (SCIP's
#: default, ``estimate``, dives after primal solutions; the warm start's route is usually
#: already the best one found). Side by side on six Gen3 files at 150 s
#: (benchmarks/scip_settings.py; docs/models.md has the table) the four open ones ended
#: with a bound 2.2-5.6% lower; bier127 was proved in 33 s against 59 s, rat99 in 89 s
#: against 65 s.
NODE_SELECTION_PARAMS: dict[str, Any] = {"nodeselection/bfs/stdpriority": 1000000,
                                         "nodeselection/bfs/maxplungedepth": 0}

#: SCIP's dual reductions with in-tree separation. SCIP gates its reduced-cost fixing
#: (``propagating/redcost``, ``rootredcost``, ``pseudoobj``) with the weak ones, so they
#: stay on; the handler's constraint locks every variable both ways, which keeps them
#: valid. ``False`` switches both kinds off, as before 18 December, when the handler had
#: no constraint and no locks and SCIP fixed nothing by reduced cost
#: (``benchmarks/scip_settings.py --settings shipped,no-dual-reds``).
DUAL_REDUCTIONS = True

#: The handler's rows as cuts in SCIP's global cut pool (SCIP adds one to the LP again
#: when an LP solution violates it), not as SCIP linear constraints (removable), which SCIP
#: propagates at every node (and on BC-CSP its linear handler separated them). Side by
#: side (``benchmarks/scip_settings.py --settings shipped,constraint-rows``, 19 December;
#: docs/models.md has the tables) pr107-gen3 was proved in 137 s against 228 s and T1-T5
#: (BC-CSP, 200 Wh) each 13-39% sooner; eight easier Gen3 files took 0.1-5.3 s longer and
#: pcb442-gen3 ended at 600 s with a gap of 7.3% against 4.9%. ``False``: constraints
#: that SCIP's linear handler does not separate.
POOL_CUTS = True

#: Priority of the branching rule that branches on the Separation's disjunctions
#: (:class:`DisjunctionBranching`); SCIP's default, ``relpscost``, has 10000, so an
#: offered disjunction comes first.
BRANCH_PRIORITY = 200_000


class _Translation:
    """One PySCIPOpt model of the Pyomo model: its variables, rows and objective, read at
    once by :func:`.linear.compile_model` (a fixed variable is a constant there, not a
    SCIP variable)."""

    def __init__(self, model: pyo.ConcreteModel, quiet: bool) -> None:
        self.scip = Model()
        if quiet:
            self.scip.hideOutput()
        else:  # through Python's sys.stdout, which log_to_stderr points at standard error
            self.scip.redirectOutput()
        compiled = linear.compile_model(model)
        self.vars = linear.Columns()  # the Pyomo variable of each SCIP column
        self.columns: list[Any] = []  # the SCIP columns, in vars' order
        self.types: list[str] = []
        for j, v in enumerate(compiled.columns):
            self.add_var(v, compiled.lb[j], compiled.ub[j])
        columns = self.columns
        self.offset, self.cost = compiled.offset, compiled.cost
        self.scip.setObjective(
            quicksum(float(c) * columns[j] for j, c in enumerate(self.cost) if c)
            + self.offset, "maximize" if compiled.maximise else "minimize")
        a = compiled.A
        lazy = linear.lazy_rows(model, compiled.rows)
        # SCIP's own names (x1.., c1..): Pyomo's names cost more than the rest of the
        # translation at 100 sensors
        for i in range(len(compiled.rows)):
            lo, hi = a.indptr[i], a.indptr[i + 1]
            expr = quicksum(float(k) * columns[j]
                            for j, k in zip(a.indices[lo:hi], a.data[lo:hi], strict=True))
            # a lazy row joins the LP when violated (SCIP still checks and enforces it)
            self.scip.addCons(_bounded(expr, compiled.row_lo[i], compiled.row_up[i]),
                              initial=not lazy[i], removable=bool(lazy[i]))
        for var, priority in linear.branch_priorities(model, self.var):
            self.scip.chgVarBranchPriority(var, priority)

    def add_var(self, v: Any, lb: float, ub: float) -> Any:
        """A SCIP column for the Pyomo variable ``v`` (infinite bounds as ``None``)."""
        vtype = linear.var_type(v)
        var = self.scip.addVar(vtype=vtype,
                               lb=lb if math.isfinite(lb) else None,
                               ub=ub if math.isfinite(ub) else None)
        self.vars.add(v)
        self.columns.append(var)
        self.types.append(vtype)
        return var

    def var(self, v: Any) -> Any | None:
        """The SCIP column of the Pyomo variable ``v``, or ``None`` if it has none."""
        j = self.vars.get(v)
        return None if j is None else self.columns[j]

    def column(self, v: Any) -> Any:
        """The SCIP column of ``v``, added for a cut's variable that no row had yet."""
        var = self.var(v)
        return self.add_var(v, *linear.var_bounds(v)) if var is None else var

    def row(self, c: Any) -> Any:
        """The SCIP expression constraint of a Pyomo row (a cut added after the build)."""
        terms, lo, up = linear.row_bounds(c)  # fixed variables already in the bounds
        return _bounded(quicksum(coef * self.column(v) for coef, v in terms),
                        -math.inf if lo is None else lo, math.inf if up is None else up)

    def add_row(self, c: Any, **flags: Any) -> None:
        self.scip.addCons(self.row(c), **flags)

    def cut_row(self, c: Any, row: tuple[list[tuple[float, Any]], float | None,
                                         float | None]) -> Any:
        """A global, removable SCIP LP row of the Pyomo row ``c``, read as ``row``
        (:func:`.linear.row_bounds`), for a cut added during the solve; the caller releases
        it."""
        terms, lo, up = row
        cols = [self.var(v) for _, v in terms]
        if any(var is None for var in cols):  # SCIP takes no new column during its solve
            raise ValueError(f"a cut names a variable with no SCIP column: {c.name}")
        s = self.scip
        cut = s.createEmptyRowUnspec(lhs=lo, rhs=up, local=False, modifiable=False,
                                     removable=True)
        s.cacheRowExtensions(cut)
        for (coef, _), var in zip(terms, cols, strict=True):
            s.addVarToRow(cut, var, coef)
        s.flushRowExtensions(cut)
        return cut

    def local_row(self, cond: Condition) -> Any | None:
        """A branching child's condition over SCIP's transformed variables (it is added
        during the solve), or ``None`` when no term has a column (a constant)."""
        const, terms = 0.0, []
        for coef, v in cond.terms:
            var = self.var(v)
            if var is None:
                const += coef * linear.without_column(v)
            else:
                terms.append((float(coef), self.scip.getTransformedVar(var)))
        if not terms:
            return None
        return _bounded(quicksum(c * t for c, t in terms),
                        -math.inf if cond.lo is None else cond.lo - const,
                        math.inf if cond.up is None else cond.up - const)

    def objective_at(self, val: ValueOf) -> float:
        """The model's objective at the values ``val``."""
        n = len(self.cost)  # columns added for cuts later have no cost
        return self.offset + sum(float(c) * val(v)
                                 for c, v in zip(self.cost, self.vars.variables[:n], strict=True)
                                 if c)

    def values(self, sol: Any = None) -> ValueOf:
        """A ValueOf of a SCIP solution (``None``: the current LP or pseudo solution); a
        variable with no column is a fixed one (its value) or in no row (0)."""
        get = self.scip.getSolVal
        # a separation round reads them all
        return self.vars.values([get(sol, var) for var in self.columns])


def _bounded(expr: Any, lo: float, up: float) -> Any:
    """``lo <= expr <= up`` as a SCIP constraint expression (an infinite side is left out;
    a row has at least one finite side)."""
    if math.isfinite(lo) and math.isfinite(up):
        return (expr == lo) if lo == up else (lo <= (expr <= up))
    if math.isfinite(lo):
        return expr >= lo
    return expr <= up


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
            if POOL_CUTS:
                infeasible |= self._pool_cut(c, row, violated[-1])
            else:  # a linear constraint, which SCIP's linear handler does not separate
                self.backend.translation.add_row(c, removable=True, separate=False)
        if not any(violated):
            return None
        if not POOL_CUTS:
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
        return rounds + 1 >= NODE_ROUNDS and abs(last - lp) < TAILING_OFF * max(1.0, abs(lp))

    @_guarded("DIDNOTRUN")
    def conssepalp(self, constraints, nusefulconss):
        if self.backend.lp_mode or self._tailing_off():
            return {"result": SCIP_RESULT.DIDNOTRUN}
        val = self.backend.translation.values()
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
        val = self.backend.translation.values()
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
        children = b.separation.branch(b.translation.values())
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


class ScipBackend:
    """SCIP through PySCIPOpt, with in-tree separation (see the module docstring)."""

    name = "scip"

    def __init__(self, model: pyo.ConcreteModel, options: SolverOptions) -> None:
        self.model = model
        self.options = options
        self.translation = _Translation(model, quiet=not options.verbose)
        self.separation: Separation | None = None
        self.tree_rows: list[Any] = []  # rows added by the handler in the last solve
        self.incumbents: list[Incumbent] = []
        self.t0 = 0.0
        self.failure: BaseException | None = None  # a callback's exception (see _guarded)
        self.lp_mode = False  # solving the LP relaxation: the handler stands aside
        self.root_lp: float | None = None  # the root's LP value at its last separation
        self._set_parameters()

    def _set_parameters(self) -> None:
        s, o = self.translation.scip, self.options
        s.setParam("timing/clocktype", 2)  # wall clock
        s.setParam("randomization/randomseedshift", int(o.seed))
        s.setParam("limits/absgap", 1.0 - 1e-4)  # integer objectives: a gap below 1 proves
        s.setParam("limits/gap", float(o.mip_gap))
        s.setParam("misc/catchctrlc", True)

    def set_separation(self, separation: Separation) -> None:
        """Separate ``separation``'s cuts in the tree (see :class:`.SeparatingBackend`)."""
        self.separation = separation
        s = self.translation.scip
        if not DUAL_REDUCTIONS:
            s.setParam("misc/allowstrongdualreds", False)
            s.setParam("misc/allowweakdualreds", False)
        for key, value in {**SEPARATION_PARAMS, **NODE_SELECTION_PARAMS}.items():
            s.setParam(key, value)
        handler = GsecHandler(self)
        s.includeConshdlr(handler, "dcr_gsec",
                          "separates the formulation's cuts", sepapriority=1000,
                          enfopriority=-1000, chckpriority=-1000, sepafreq=1,
                          needscons=False)
        # Its one constraint holds the locks (conslock); the callbacks ignore it. SCIP keeps
        # a borrowed pointer to the Python object, so the back end keeps the object.
        self._locks = s.createCons(handler, "dcr_gsec_locks", initial=False)
        s.addPyCons(self._locks)
        self._brancher = DisjunctionBranching(self)
        s.includeBranchrule(self._brancher, "dcr_disjunction",
                            "branches on the formulation's disjunctions",
                            priority=BRANCH_PRIORITY, maxdepth=-1, maxbounddist=1.0)

    def _to_problem_stage(self) -> None:
        """Back to SCIP's problem stage (changes need it), keeping the tree's cuts as rows."""
        s = self.translation.scip
        if s.getStage() != 1:  # SCIP_STAGE_PROBLEM
            s.freeTransform()
        for c in self.tree_rows:
            self.translation.add_row(c)
        self.tree_rows = []

    def add_rows(self, rows: list[Any]) -> None:
        """Rows just added to the Pyomo model become rows of the SCIP problem."""
        if rows:
            self._to_problem_stage()
            for c in rows:
                self.translation.add_row(c)

    def fix_to_zero(self, variables: list[Any]) -> None:
        """Upper bound 0 on ``variables``, in the model and in SCIP."""
        if not variables:
            return
        self._to_problem_stage()
        for v in variables:
            v.setub(0)
            self.translation.scip.chgVarUb(self.translation.column(v), 0.0)

    def reset(self) -> None:
        """Drop SCIP's solving state; the problem and its rows stay."""
        self._to_problem_stage()

    def reduced_costs(self) -> ValueOf | None:
        """Not read: SCIP fixes by reduced cost itself, inside the tree (its redcost
        propagators, which :data:`DUAL_REDUCTIONS` keeps on)."""
        return None

    def solve_lp(self, time_limit: float | None = None
                 ) -> tuple[float | None, ValueOf | None]:
        """The LP relaxation of the model's current rows: the same SCIP model with its
        integer variables made continuous, no presolve, heuristics or separation (the
        constraint handler stands aside), then everything restored."""
        self._to_problem_stage()
        tr, s = self.translation, self.translation.scip
        saved = s.getParams()
        ints = [(var, t) for var, t in zip(tr.columns, tr.types, strict=True) if t != "C"]
        for var, _ in ints:
            s.chgVarType(var, "C")
        s.setPresolve(SCIP_PARAMSETTING.OFF)
        s.setHeuristics(SCIP_PARAMSETTING.OFF)
        s.setSeparating(SCIP_PARAMSETTING.OFF)
        s.setParam("limits/time", 1e20 if time_limit is None else max(0.01, time_limit))
        self.lp_mode = True
        try:
            with log_to_stderr(self.options.verbose):
                s.optimize()
            _raise_on_user_interrupt(s)
            out = ((float(s.getObjVal()), tr.values(s.getBestSol()))
                   if s.getStatus() == "optimal" else (None, None))
        finally:
            self.lp_mode = False
            s.freeTransform()
            for var, t in ints:
                s.chgVarType(var, t)
            s.setParams(saved)
        return out

    def _set_start(self) -> None:
        s, tr = self.translation.scip, self.translation
        sol = s.createSol()
        for v, var in zip(tr.vars.variables, tr.columns, strict=True):
            s.setSolVal(sol, var, model_value(v))
        s.addSol(sol)

    def solve_mip(self, time_limit: float | None, warm_start: bool,
                  stop_when: Callable[[ValueOf], bool] | None = None,
                  min_time: float = 0.0) -> MipOutcome:
        """Branch-and-cut; ``stop_when`` is not needed (cuts are separated in the tree)."""
        del stop_when, min_time
        self._to_problem_stage()
        s = self.translation.scip
        s.setParam("limits/time", 1e20 if time_limit is None else max(0.01, time_limit))
        if warm_start:
            self._set_start()
        if not getattr(self, "_recorder", False):
            s.includeEventhdlr(IncumbentRecorder(self), "dcr_incumbents",
                               "records improving solutions")
            self._recorder = True
        self.incumbents = []
        self.failure = None
        self.root_lp = None
        self.t0 = time.perf_counter()
        try:
            with log_to_stderr(self.options.verbose):
                s.optimize()
        except Exception as exc:
            raise SolverFailure(f"SCIP failed ({exc.__class__.__name__}: {exc})") from None
        if isinstance(self.failure, KeyboardInterrupt):
            raise KeyboardInterrupt
        if self.failure is not None:
            exc = self.failure
            raise SolverFailure(f"a SCIP callback failed ({exc.__class__.__name__}: {exc})")
        return self._outcome()

    def _outcome(self) -> MipOutcome:
        s = self.translation.scip
        st = s.getStatus()
        _raise_on_user_interrupt(s)
        status = {"optimal": MipStatus.OPTIMAL, "gaplimit": MipStatus.OPTIMAL,
                  "timelimit": MipStatus.LIMIT, "nodelimit": MipStatus.LIMIT,
                  "memlimit": MipStatus.LIMIT, "infeasible": MipStatus.INFEASIBLE,
                  }.get(st, MipStatus.ERROR)
        best = s.getBestSol() if s.getNSols() > 0 else None
        obj = None if best is None else float(s.getSolObjVal(best))
        value = None if best is None else self.translation.values(best)
        bound = float(s.getDualbound())
        bound = bound if math.isfinite(bound) and abs(bound) < 1e19 else None
        nodes = int(s.getNNodes())
        # SCIP's getDualboundRoot has returned the LP bound before any cut; the handler
        # records the root's LP at its last separation round (a valid bound), and a run
        # solved at the root has its final bound.
        root = bound if nodes <= 1 else self.root_lp
        root = root if root is not None and math.isfinite(root) and abs(root) < 1e19 else None
        return MipOutcome(status, obj, bound, nodes, value, list(self.incumbents),
                          message=st, root_bound=root)


def _raise_on_user_interrupt(s: Any) -> None:
    """SCIP catches Ctrl-C and stops with ``userinterrupt``: raise it as Python would."""
    if s.getStatus() == "userinterrupt":
        raise KeyboardInterrupt
