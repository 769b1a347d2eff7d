"""The thesis simulator's network files: ``id x y packets`` a line, node 0 the depot.

Coordinates are metres. The files carry no transmission range; the default is
:data:`DEFAULT_TR` (the thesis text's 500 m), overridable on reading.
"""

from __future__ import annotations

import numpy as np

from ..errors import FormatError
from ..instance import Instance

DEFAULT_TR = 500.0


def sniff(text: str) -> bool:
    rows = [ln.split() for ln in text.splitlines()[:5] if ln.strip()]
    return bool(rows) and all(len(r) == 4 for r in rows) and rows[0][0] == "0"


def parse(text: str, default_name: str = "instance") -> Instance:
    rows = [ln.split() for ln in text.splitlines() if ln.strip()]
    if not rows:
        raise FormatError("empty network file")
    for k, r in enumerate(rows, 1):
        if len(r) != 4:
            raise FormatError(f"line {k}: expected 'id x y packets', got {len(r)} fields")
    try:
        ids = [int(r[0]) for r in rows]
        xy = np.array([[float(r[1]), float(r[2])] for r in rows])
        packets = np.array([float(r[3]) for r in rows])
    except ValueError:
        raise FormatError("non-numeric value") from None
    if ids[0] != 0:
        raise FormatError("the first line must be the depot, id 0")
    return Instance(name=default_name, ids=tuple(ids), xy=xy, packets=packets,
                    transmission_range=DEFAULT_TR, unit="m")
