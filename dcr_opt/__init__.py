"""dcr-opt: optimisation models for data collection in robotic sensor networks.

The public API: :class:`Instance`, :func:`read_instance`, :func:`generate`,
:func:`solve`, :class:`Result`, :class:`Solution`, :func:`evaluate`.
"""

from __future__ import annotations

from .energy import Budget, FlatRate, RadioModel, RollingResistance, parse_budget
from .errors import DcrError
from .formats import read_instance, write_json
from .generator import generate, generate_preset
from .instance import Instance
from .solution import Evaluation, Problem, Result, Solution, Status, evaluate, relative_gap
from .solve import solve

__version__ = "0.1.0"

__all__ = [
    "Budget", "DcrError", "Evaluation", "FlatRate", "Instance", "Problem", "RadioModel",
    "Result", "RollingResistance", "Solution", "Status", "__version__", "evaluate", "generate",
    "generate_preset", "parse_budget", "read_instance", "relative_gap", "solve", "write_json",
]
