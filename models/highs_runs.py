"""HiGHS objects that run many times in one process: each run's own time limit, and the
process's thread scheduler.

HiGHS compares its ``time_limit`` option with the object's run time summed over every
``run()`` so far (``Highs.getRunTime``), not with the time of the run at hand. A re-solve
loop that gives each run the seconds left of its deadline would have HiGHS stop at once
(``kTimeLimit``) once those sums pass what is left, long before the deadline: the priced
root and the ``highs`` back end re-solve one object hundreds of times.

HiGHS also starts one global thread scheduler per process, sized by the first solve's
``threads``; a later solve asking for another count fails (status ``kNotset``, an error
in the log only). The first solve may not be ours: cvxpy's HiGHS (the LP cross-checks of
``lp_bounds``) starts it with its own count, and so may any earlier solve with other
``threads``.
"""

from __future__ import annotations

import math
from typing import Any

import highspy

#: The least a run is given (HiGHS refuses a limit of 0).
MIN_RUN_S = 0.01


def set_run_limit(h: Any, seconds: float | None) -> None:
    """Let the next ``h.run()`` take ``seconds`` (None: no limit), whatever ran before."""
    h.setOptionValue("time_limit", math.inf if seconds is None
                     else h.getRunTime() + max(seconds, MIN_RUN_S))


def reset_scheduler() -> None:
    """Restart HiGHS's thread scheduler, so that the next object's ``threads`` holds
    (every HiGHS object here is made and run in turn, never two at once)."""
    highspy.Highs.resetGlobalScheduler(True)
