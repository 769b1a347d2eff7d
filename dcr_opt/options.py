"""Checks of the options every method shares (seed, time limit, counts), as one-line errors.

``solve()`` runs :func:`check_common` on whatever options a call passes, before the method
starts, so a wrong type or range is a :class:`~dcr_opt.errors.DcrError` naming the option
for every method alike, never a numba ``TypingError`` or a solver's traceback.

Accepted ranges
---------------
- ``seed``: an integer in ``[0, 2**31 - 1]`` (the range HiGHS, CBC and numba all take).
- ``time_limit``: ``None`` or a finite number of seconds ``> 0``, wall clock.
- ``threads``, ``iterations``, ``episodes``, ``agents``: integers (``threads``, ``agents``
  at least 1, the counts at least 0); ``threads`` at most the machine's cores (a solver
  asked for 100,000 threads aborted the process).
- ``mip_gap``: a number in ``[0, 1)`` (checked by the exact driver).
"""

from __future__ import annotations

import math
import numbers
import os
from typing import Any

from .errors import DcrError

#: Largest seed accepted by every method.
MAX_SEED = 2**31 - 1


def check_int(name: str, value: Any, *, low: int | None = None,
              high: int | None = None) -> int:
    """``value`` as an ``int`` if it is an integer (not a bool) in ``[low, high]``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise DcrError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        lo = "" if low is None else f">= {low}"
        hi = "" if high is None else f"<= {high}"
        raise DcrError(f"{name} must be {' and '.join(t for t in (lo, hi) if t)}, got {v}")
    return v


def check_seed(value: Any) -> int:
    return check_int("seed", value, low=0, high=MAX_SEED)


def check_time_limit(value: Any) -> float | None:
    """``None`` or a finite number of seconds ``> 0``."""
    return None if value is None else check_real("time limit (seconds)", value, low=0.0,
                                                 low_open=True)


def check_real(name: str, value: Any, *, low: float | None = None, high: float | None = None,
               low_open: bool = False) -> float:
    """``value`` as a finite ``float`` within the bounds."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise DcrError(f"{name} must be a number, got {value!r}")
    v = float(value)
    bad = (not math.isfinite(v) or (low is not None and (v <= low if low_open else v < low))
           or (high is not None and v > high))
    if bad:
        rng = f"{'(' if low_open else '['}{low if low is not None else '-inf'}, " \
              f"{high if high is not None else 'inf'}]"
        raise DcrError(f"{name} must be a finite number in {rng}, got {value!r}")
    return v


def check_threads(value: Any) -> int:
    """A thread count from 1 to the cores of this machine."""
    cores = os.cpu_count() or 1
    v = check_int("threads", value, low=1)
    if v > cores:
        raise DcrError(f"threads must be <= {cores}, the cores of this machine, got {v}")
    return v


#: Options shared by several methods and how each is checked.
_COMMON = {
    "seed": check_seed,
    "time_limit": check_time_limit,
    "threads": lambda v: check_threads(v),
    "iterations": lambda v: check_int("iterations", v, low=0),
    "episodes": lambda v: check_int("episodes", v, low=0),
    "agents": lambda v: check_int("agents", v, low=1),
}


def check_common(options: dict[str, Any]) -> None:
    """Check every shared option present in ``options`` (raises :class:`DcrError`)."""
    for name, check in _COMMON.items():
        if name in options:
            check(options[name])
