"""Figures of merit for comparing runs: gaps, primal integral, shifted means, profiles."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from ..solution import relative_gap


def primal_gap(value: float | None, best: float) -> float:
    """Berthold's primal gap of an incumbent against the best known value, in [0, 1].

    1 without an incumbent; ``|best - value| / max(|best|, |value|)`` otherwise, 0 when
    both are 0 (and when the incumbent opposes the best's sign it is 1).

    Examples
    --------
    >>> primal_gap(None, 10), primal_gap(10, 10), primal_gap(8, 10)
    (1.0, 0.0, 0.2)
    """
    if value is None:
        return 1.0
    if value * best < 0:
        return 1.0
    return relative_gap(best, value) or 0.0


def primal_integral(trace: Sequence[tuple[float, float | None]], horizon: float,
                    best: float) -> float:
    """Integral of the primal gap over ``[0, horizon]`` seconds (Berthold 2013).

    ``trace`` lists ``(time_s, incumbent)`` points in time order (``None`` = no incumbent
    yet); the gap is a step function that changes at those points. Unit: seconds; 0 means
    the best value was known at time 0, ``horizon`` means nothing was found.

    References
    ----------
    T. Berthold, *Measuring the impact of primal heuristics*, Operations Research Letters
    41 (2013) 611-614.

    Examples
    --------
    >>> primal_integral([(1.0, 5.0), (3.0, 10.0)], 4.0, 10.0)
    2.0
    """
    total, t_prev, gap = 0.0, 0.0, 1.0
    for t, value in trace:
        t = min(max(t, 0.0), horizon)
        total += gap * (t - t_prev)
        t_prev, gap = t, primal_gap(value, best)
    total += gap * max(0.0, horizon - t_prev)
    return total


def shifted_geometric_mean(values: Iterable[float], shift: float = 10.0) -> float | None:
    """``exp(mean(log(v + shift))) - shift``: the usual MIP benchmark mean of runtimes.

    Examples
    --------
    >>> round(shifted_geometric_mean([1.0, 100.0]), 4)
    24.7851
    """
    vals = [float(v) for v in values]
    if not vals:
        return None
    return math.exp(sum(math.log(v + shift) for v in vals) / len(vals)) - shift


def performance_profile(times: dict[str, dict[str, float | None]], taus: Sequence[float]
                        ) -> dict[str, list[float]]:
    """Dolan-More profile: for each method the share of cases solved within ``tau`` times
    the fastest method's time on that case (unsolved: ``None``, never counted).

    ``times[method][case]`` is the time to solve (prove optimality) or ``None``.

    Examples
    --------
    >>> performance_profile({"a": {"x": 1.0, "y": 4.0}, "b": {"x": 2.0, "y": 2.0}}, [1, 2])
    {'a': [0.5, 1.0], 'b': [0.5, 1.0]}
    """
    cases = sorted({c for per in times.values() for c in per})
    best = {}
    for c in cases:
        vals = [per[c] for per in times.values() if per.get(c) is not None]
        best[c] = min(vals) if vals else None
    out = {}
    for m, per in times.items():
        ratios = []
        for c in cases:
            t, b = per.get(c), best[c]
            ratios.append(math.inf if t is None or b is None else t / max(b, 1e-9))
        out[m] = [sum(r <= tau for r in ratios) / len(cases) if cases else 0.0 for tau in taus]
    return out
