"""The ``scip`` back end: branch-and-cut in SCIP through PySCIPOpt, cuts separated in the tree.

The built Pyomo model is compiled once (:func:`.linear.compile_model`: its variables,
linear rows and objective; the formulation is never written a second time) into a
PySCIPOpt model. For a formulation with separation (``lazy``), a constraint handler calls
the driver's :class:`.Separation`:

- on every fractional LP solution (``conssepalp``, at every node of the tree, with a
  tailing-off rule), GSECs found by max-flow become globally valid cuts: rows of SCIP's
  global cut pool (which SCIP adds to the LP again whenever an LP solution violates one)
  and, when violated, of the current LP (``ExactSettings.pool_cuts``);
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

import math
import time
from collections.abc import Callable
from typing import Any

import pyomo.environ as pyo
from pyscipopt import SCIP_PARAMSETTING

from . import scip_params
from .backend import (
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
from .scip_handler import DisjunctionBranching, GsecHandler, IncumbentRecorder
from .scip_translation import Translation
from .settings import ExactSettings


class ScipBackend:
    """SCIP through PySCIPOpt, with in-tree separation (see the module docstring)."""

    name = "scip"
    #: Takes rows that only the solutions better than the incumbent satisfy (the
    #: improving-route rows of :mod:`.in_tree`): SCIP holds them like its own objective
    #: cutoff, and a solution they cut off is one no better than the run's incumbent.
    optimality_rows = True

    def __init__(self, model: pyo.ConcreteModel, options: SolverOptions) -> None:
        self.model = model
        self.options = options
        self.translation = Translation(model, quiet=not options.verbose)
        self.settings = ExactSettings.from_value(options.settings)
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
        for key, value in scip_params.parameters(self.settings).items():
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
                            priority=scip_params.BRANCH_PRIORITY, maxdepth=-1, maxbounddist=1.0)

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
        propagators, which ``ExactSettings.dual_reductions`` keeps on)."""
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
        self.translation.forget_lp()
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
