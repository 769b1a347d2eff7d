"""Distance rules: real Euclidean and the TSPLIB rules used by library instances.

Each rule maps two coordinate arrays, ``(M, 2)`` and ``(N, 2)``, to the ``(M, N)`` float
matrix of their distances, with numpy broadcasting; :func:`matrix` fills the dense
``(N, N)`` matrix of one instance a block of :data:`ROW_BLOCK` rows at a time, so the
temporaries stay O(N * block) (a 7397-node instance needs its 438 MB matrix, not 2 GB of
broadcast intermediates).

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


#: Rows of a distance matrix computed at a time by :func:`matrix`.
ROW_BLOCK = 256


def _squares(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Squared distances, ``dx * dx + dy * dy`` in place (no ``(m, n, 2)`` array)."""
    dx = a[:, None, 0] - b[None, :, 0]
    dy = a[:, None, 1] - b[None, :, 1]
    dx *= dx
    dy *= dy
    dx += dy
    return dx


def euclidean(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Real (unrounded) Euclidean distances."""
    d = _squares(a, b)
    return np.sqrt(d, out=d)


def euc_2d(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """TSPLIB ``EUC_2D``: Euclidean distance rounded to the nearest integer."""
    return _nint(euclidean(a, b))


def ceil_2d(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """TSPLIB ``CEIL_2D``: Euclidean distance rounded up."""
    d = euclidean(a, b)
    return np.ceil(d, out=d)


def att(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """TSPLIB ``ATT`` pseudo-Euclidean distance."""
    r = np.sqrt(_squares(a, b) / 10.0)
    t = _nint(r)
    return np.where(t < r, t + 1.0, t)


def _radians(xy: np.ndarray) -> np.ndarray:
    deg = np.trunc(xy)
    minutes = xy - deg
    return _GEO_PI * (deg + 5.0 * minutes / 3.0) / 180.0


def geo(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """TSPLIB ``GEO``: great-circle distance on the TSPLIB sphere, coordinates DDD.MM.

    The degree part is truncated (``(int) x``), as in TSPLIB's reference code and
    Concorde; the 1995 document's ``nint`` is a known misprint. The formula gives 1 for a
    point and itself; :func:`matrix` sets the diagonal to 0.
    """
    ra, rb = _radians(a), _radians(b)
    q1 = np.cos(ra[:, None, 1] - rb[None, :, 1])
    q2 = np.cos(ra[:, None, 0] - rb[None, :, 0])
    q3 = np.cos(ra[:, None, 0] + rb[None, :, 0])
    arg = np.clip(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3), -1.0, 1.0)
    return np.floor(_GEO_RRR * np.arccos(arg) + 1.0)


#: Rules computed from coordinates, by name. ``EXPLICIT`` matrices come from files.
RULES: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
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
    xy = np.asarray(xy, dtype=float)
    n = xy.shape[0]
    out = np.empty((n, n))
    for lo in range(0, n, ROW_BLOCK):
        block = out[lo:lo + ROW_BLOCK]
        block[:] = fn(xy[lo:lo + ROW_BLOCK], xy)
        rows = np.arange(block.shape[0])
        block[rows, lo + rows] = 0.0  # a location and itself
    return out


def pairs(rule: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``d(a[k], b[k])`` for two ``(M, 2)`` coordinate arrays, equal to the entries of
    :func:`matrix` (the same arithmetic), in O(M * ROW_BLOCK) time: a route's edges without
    the whole matrix."""
    fn = RULES[rule]
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    out = np.empty(a.shape[0])
    for lo in range(0, a.shape[0], ROW_BLOCK):
        out[lo:lo + ROW_BLOCK] = np.diagonal(fn(a[lo:lo + ROW_BLOCK], b[lo:lo + ROW_BLOCK]))
    return out
