"""Exceptions raised by dcr-opt.

Every error that a user can cause with bad input derives from :class:`DcrError`;
the CLI prints its message on one line and exits with status 2.
"""

from __future__ import annotations


class DcrError(Exception):
    """Base class for user-facing errors (bad input, unknown names, missing solvers)."""


class InstanceError(DcrError):
    """An instance is malformed (NaN coordinates, negative packets, duplicate ids ...)."""


class FormatError(DcrError):
    """A file cannot be read in the format it claims to have."""


class BudgetError(DcrError):
    """A budget quantity cannot be parsed or converted."""


class UnknownNameError(DcrError):
    """A method, solver, preset or format name is not registered."""


class SolverUnavailableError(DcrError):
    """A solver back end is registered but cannot run on this machine."""


class InvalidRouteError(DcrError):
    """A route fails validation against its instance and budget."""
