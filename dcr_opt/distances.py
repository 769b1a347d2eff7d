"""Distance rules: real Euclidean and the TSPLIB rules used by library instances.

All functions take an ``(N, 2)`` coordinate array and return a dense ``(N, N)``
float matrix, computed with numpy broadcasting (no Python loops over pairs).

References
----------
G. Reinelt, *TSPLIB 95*, Universität Heidelberg, 1995, section 2 (distance functions).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .errors import FormatError

#: TSPLIB's value of pi and the earth radius used by the GEO rule.
_GEO_PI = 3.141592
_GEO_RRR = 6378.388


def _nint(a: np.ndarray) -> np.ndarray:
    """TSPLIB's ``nint``: round half up, ``(int)(x + 0.5)``."""
    return np.floor(a + 0.5)


def _euclid(xy: np.ndarray) -> np.ndarray:
    diff = xy[:, None, :] - xy[None, :, :]
    return np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))


def euclidean(xy: np.ndarray) -> np.ndarray:
    """Real (unrounded) Euclidean distances."""
    return _euclid(xy)


def euc_2d(xy: np.ndarray) -> np.ndarray:
    """TSPLIB ``EUC_2D``: Euclidean distance rounded to the nearest integer."""
    return _nint(_euclid(xy))


def ceil_2d(xy: np.ndarray) -> np.ndarray:
    """TSPLIB ``CEIL_2D``: Euclidean distance rounded up."""
    return np.ceil(_euclid(xy))


def att(xy: np.ndarray) -> np.ndarray:
    """TSPLIB ``ATT`` pseudo-Euclidean distance."""
    diff = xy[:, None, :] - xy[None, :, :]
    r = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff) / 10.0)
    t = _nint(r)
    return np.where(t < r, t + 1.0, t)


def geo(xy: np.ndarray) -> np.ndarray:
    """TSPLIB ``GEO``: great-circle distance on the TSPLIB sphere, coordinates DDD.MM.

    The degree part is truncated (``(int) x``), as in TSPLIB's reference code and
    Concorde; the 1995 document's ``nint`` is a known misprint.
    """
    deg = np.trunc(xy)
    minutes = xy - deg
    rad = _GEO_PI * (deg + 5.0 * minutes / 3.0) / 180.0
    lat, lon = rad[:, 0], rad[:, 1]
    q1 = np.cos(lon[:, None] - lon[None, :])
    q2 = np.cos(lat[:, None] - lat[None, :])
    q3 = np.cos(lat[:, None] + lat[None, :])
    arg = np.clip(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3), -1.0, 1.0)
    d = np.floor(_GEO_RRR * np.arccos(arg) + 1.0)
    np.fill_diagonal(d, 0.0)
    return d


#: Rules computed from coordinates, by name. ``EXPLICIT`` matrices come from files.
RULES: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "euclidean": euclidean,
    "EUC_2D": euc_2d,
    "CEIL_2D": ceil_2d,
    "ATT": att,
    "GEO": geo,
}


def matrix(rule: str, xy: np.ndarray) -> np.ndarray:
    """Distance matrix for ``rule`` (a key of :data:`RULES`)."""
    try:
        fn = RULES[rule]
    except KeyError:
        known = ", ".join(sorted(RULES))
        msg = f"unsupported distance rule {rule!r} (known: {known}, EXPLICIT)"
        raise FormatError(msg) from None
    return fn(np.asarray(xy, dtype=float))
