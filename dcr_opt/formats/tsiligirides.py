"""Tsiligirides / Chao text files: start-end path instances.

First line: ``budget paths``. Then one point a line, ``x y prize``: the first point is
the start, the second the end. Distances are real Euclidean; the instance is unitless.
Sensors get ids 1..n in file order (from the third point), the end node id n + 1.
"""

from __future__ import annotations

import numpy as np

from ..errors import FormatError
from ..instance import Instance


def _rows(text: str) -> list[list[str]]:
    return [ln.split() for ln in text.splitlines() if ln.strip()]


def sniff(text: str) -> bool:
    rows = _rows(text[:20000])
    return len(rows) >= 3 and len(rows[0]) == 2 and all(len(r) == 3 for r in rows[1:4])


def parse(text: str, default_name: str = "instance") -> Instance:
    rows = _rows(text)
    if len(rows) < 3 or len(rows[0]) != 2:
        raise FormatError("expected a first line 'budget paths' and at least two points")
    try:
        budget = float(rows[0][0])
        paths = int(float(rows[0][1]))
        pts = np.array([[float(v) for v in r] for r in rows[1:]], dtype=float)
    except ValueError:
        raise FormatError("non-numeric value") from None
    if paths != 1:
        raise FormatError(f"only single-path instances are supported, file asks for {paths}")
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise FormatError("every point line must be 'x y prize'")
    start, end, sensors = pts[0], pts[1], pts[2:]
    ids = (0, *range(1, len(sensors) + 1), len(sensors) + 1)
    xy = np.vstack([start[:2], sensors[:, :2], end[:2]])
    packets = np.concatenate([[start[2]], sensors[:, 2], [end[2]]])
    return Instance(name=default_name, ids=ids, xy=xy, packets=packets, end_is_distinct=True,
                    budget=f"{budget:g}", unit=None)
