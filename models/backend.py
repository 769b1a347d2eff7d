"""The contract between the exact driver and a MIP solver: :class:`Backend`.

A back end wraps one solver around one built Pyomo model (``factory(model, options)``, the
factory registered with :func:`dcr_opt.registry.register_solver`) and gives the driver six
operations: add rows, solve the LP relaxation, read its reduced costs, fix variables to 0,
solve the MIP (optionally stopping when an incumbent satisfies a predicate), and reset the
solver's state. Values come back as :data:`ValueOf` functions of Pyomo variables, so the
driver never sees a solver's column numbering. ``highs`` (:mod:`.highs_backend`), ``cbc``
(:mod:`.cbc_backend`), ``scip`` (:mod:`.scip_backend`) and ``gurobi``
(:mod:`.gurobi_backend`) implement it; a new solver implements it and registers a factory,
and the driver's loop stays as it is. A back end that can separate cuts inside its own
branch-and-cut tree (``scip``, ``gurobi``) also implements :class:`SeparatingBackend`.
"""

from __future__ import annotations

import contextlib
import enum
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol, runtime_checkable

import pyomo.environ as pyo

#: Values of a solution: a function of a Pyomo variable (data object).
ValueOf = Callable[[Any], float]


class MipStatus(str, enum.Enum):
    """How a MIP solve ended."""

    OPTIMAL = "optimal"  #: optimal for the model as it stands (within the gaps)
    LIMIT = "limit"  #: a time (or iteration) limit stopped it
    INTERRUPTED = "interrupted"  #: ``stop_when`` held for an incumbent
    INFEASIBLE = "infeasible"
    ERROR = "error"  #: anything else; ``message`` says what


@dataclass
class Incumbent:
    """An improving solution seen during a MIP solve."""

    time_s: float  # since the back end's solve call started
    objective: float
    bound: float | None
    value: ValueOf


@dataclass
class MipOutcome:
    status: MipStatus
    objective: float | None
    bound: float | None
    nodes: int | None
    value: ValueOf | None  # values of the final solution, None without one
    incumbents: list[Incumbent] = field(default_factory=list)
    message: str = ""
    note: str = ""  # something the run's notes should say (a solution the solver lost)
    root_bound: float | None = None  # in-tree separation: the bound after the root's cuts


@dataclass(frozen=True)
class SolverOptions:
    time_limit: float | None = None
    mip_gap: float = 0.0
    threads: int = 1
    seed: int = 0
    verbose: bool = False
    #: the run's :class:`.settings.ExactSettings` (None: what ships)
    settings: Any = None


class SolverFailure(Exception):
    """The solver itself failed (a crashed process, a non-zero exit): the run keeps the best
    route it has and says so, instead of losing it to a traceback."""


@runtime_checkable
class Backend(Protocol):
    """What the exact driver needs from a solver; see the module docstring."""

    name: str

    def add_rows(self, rows: list[Any]) -> None:
        """Rows just added to the Pyomo model (cuts) become part of the solver's model."""

    def solve_lp(self, time_limit: float | None = None
                 ) -> tuple[float | None, ValueOf | None]:
        """The LP relaxation's optimal value and values, or ``(None, None)`` without an
        optimal LP (a limit, an error)."""

    def reduced_costs(self) -> ValueOf | None:
        """Reduced costs of the last optimal LP relaxation (``None`` if not available)."""

    def fix_to_zero(self, variables: list[Any]) -> None:
        """Upper bound 0 on ``variables``, in the Pyomo model and in the solver."""

    def solve_mip(self, time_limit: float | None, warm_start: bool,
                  stop_when: Callable[[ValueOf], bool] | None = None,
                  min_time: float = 0.0) -> MipOutcome:
        """Solve the MIP; with ``warm_start`` from the variables' current values. With
        ``stop_when``, a back end that sees incumbents may stop once one found after
        ``min_time`` seconds satisfies it (status ``INTERRUPTED``)."""

    def reset(self) -> None:
        """Drop solver state (basis, solution) but keep the model and its rows."""

    # solve_lp and solve_mip raise SolverFailure when the solver process fails.


class Condition(NamedTuple):
    """``lo <= sum(coef * var) <= up`` over Pyomo variables (a side that is ``None`` is
    absent): one row of a branching child that holds only below the branching node."""

    terms: tuple[tuple[float, Any], ...]
    lo: float | None
    up: float | None


@dataclass(frozen=True)
class Separation:
    """What an in-tree back end calls to separate a formulation's cuts inside its search.

    ``fractional`` and ``integral`` take the values of a solution and return Pyomo rows just
    added to the model (the formulation's own cuts, so the model stays the one statement of
    the formulation); an empty list means nothing is violated.

    fractional
        Violated cuts of a fractional LP solution (may miss some: a heuristic separation).
    integral
        Cuts that an integral solution violates; empty exactly when the solution is
        feasible for the full formulation (no subtour).
    violated
        Whether an integral solution violates a cut, adding no row (a solver checks
        candidate solutions where it cannot take rows).
    primal
        A primal heuristic: from a fractional LP solution, a validated route better than
        the best one so far, set as the model's variable values (True), or nothing (False).
    branch
        A branching disjunction at a fractional LP solution: children whose conditions
        every integral solution of one of them satisfies (a list of :class:`Condition`
        per child), or ``None`` to leave the branching to the solver.
    """

    fractional: Callable[[ValueOf], list[Any]]
    integral: Callable[[ValueOf], list[Any]]
    violated: Callable[[ValueOf], bool]
    primal: Callable[[ValueOf], bool] = lambda val: False
    branch: Callable[[ValueOf], tuple[list[Condition], ...] | None] = lambda val: None


@runtime_checkable
class SeparatingBackend(Backend, Protocol):
    """A back end that separates cuts at every node of its own branch-and-cut tree.

    The driver hands it the formulation's :class:`Separation` before the first MIP and
    then skips its own root cutting planes and re-solve loop: one MIP proves the result.
    """

    def set_separation(self, separation: Separation) -> None:
        """Use ``separation`` in every later ``solve_mip``."""


#: What :func:`dcr_opt.registry.register_solver` registers: ``factory(model, options)``.
BackendFactory = Callable[[pyo.ConcreteModel, SolverOptions], Backend]


def model_value(v: Any) -> float:
    """A variable's value as loaded into the Pyomo model (0 when unset)."""
    return 0.0 if v.value is None else float(v.value)


@contextlib.contextmanager
def log_to_stderr(enabled: bool):
    """Send what Pyomo echoes of a solver log to standard error.

    Pyomo captures file descriptors 1 and 2 while HiGHS runs and copies the log to
    ``sys.stdout``; that copy goes to a duplicate of descriptor 2, not to ``sys.stderr``
    itself, which would write back into the captured pipe (and hang).
    """
    if not enabled:
        yield
        return
    sys.stderr.flush()
    with os.fdopen(os.dup(sys.stderr.fileno()), "w", buffering=1) as err, \
            contextlib.redirect_stdout(err):
        yield


