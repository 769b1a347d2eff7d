"""OPLib / TSPLIB-style orienteering files (``TYPE : OP``) and EA4OP solution files.

The depot (first entry of ``DEPOT_SECTION``) becomes location 0 with id 0; every other
node keeps its file number, so a file route ``1 9 38 ... 1`` reads ``0 9 38 ... 0``.
The depot's score counts in the objective, as in the library's published values.
Distances follow ``EDGE_WEIGHT_TYPE`` with TSPLIB's rounding (EUC_2D, CEIL_2D, ATT,
GEO, EXPLICIT in FULL_MATRIX / UPPER_ROW / LOWER_ROW / UPPER_DIAG_ROW / LOWER_DIAG_ROW).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import FormatError
from ..instance import Instance

_HEADER = re.compile(r"^\s*([A-Z_]+)\s*:\s*(.*?)\s*$")
SECTIONS = {"NODE_COORD_SECTION", "EDGE_WEIGHT_SECTION", "NODE_SCORE_SECTION",
            "DEPOT_SECTION", "DISPLAY_DATA_SECTION", "NODE_SEQUENCE_SECTION"}
_UNSUPPORTED = {"FIXED_EDGES_SECTION", "TOUR_SECTION", "DEMAND_SECTION", "EDGE_DATA_SECTION"}
COORD_RULES = {"EUC_2D", "CEIL_2D", "ATT", "GEO"}
#: OPLib Gen3 instances whose scores the library changed after EA4OP's solution files (and
#: the 2019 best-known table) were made: a value or a route score published for them is
#: for the old scores, and a route of theirs re-scores lower on the current file.
STALE_GEN3 = frozenset({"a280", "fnl4461", "nrw1379", "rat195", "rat575", "rat783", "tsp225"})
MATRIX_FORMATS = {"FULL_MATRIX", "UPPER_ROW", "LOWER_ROW", "UPPER_DIAG_ROW", "LOWER_DIAG_ROW"}


def sniff(text: str) -> bool:
    head = text[:4000]
    return bool(re.search(r"^\s*(NAME|TYPE)\s*:", head, re.M)) and "SECTION" in text


@dataclass
class _Raw:
    header: dict[str, str]
    sections: dict[str, list[str]]


def _split(text: str, allowed: set[str]) -> _Raw:
    header: dict[str, str] = {}
    sections: dict[str, list[str]] = {}
    current: list[str] | None = None
    for line in text.splitlines():
        s = line.strip()
        if not s:
            continue
        if s == "EOF":
            break
        word = s.split()[0].rstrip(":")
        if word.endswith("_SECTION"):
            if word in _UNSUPPORTED or word not in allowed:
                raise FormatError(f"unsupported section {word}")
            current = sections.setdefault(word, [])
            rest = s[len(s.split()[0]):].strip().lstrip(":").strip()
            if rest:
                current.extend(rest.split())
            continue
        m = _HEADER.match(s)
        if m and not re.match(r"^[-+\d.]", s):
            header[m.group(1)] = m.group(2)
            current = None
            continue
        if current is None:
            raise FormatError(f"unexpected line outside any section: {s[:40]!r}")
        current.extend(s.split())
    return _Raw(header, sections)


def _floats(tokens: list[str], what: str) -> np.ndarray:
    try:
        return np.array([float(t) for t in tokens], dtype=float)
    except ValueError:
        raise FormatError(f"non-numeric entry in {what}") from None


def _table(tokens: list[str], n: int, width: int, what: str) -> np.ndarray:
    vals = _floats(tokens, what)
    if vals.size != n * width:
        raise FormatError(f"{what} has {vals.size} numbers, expected {n} rows of {width}")
    return vals.reshape(n, width)


def _explicit(tokens: list[str], n: int, fmt: str) -> np.ndarray:
    vals = _floats(tokens, "EDGE_WEIGHT_SECTION")
    m = np.zeros((n, n))
    if fmt == "FULL_MATRIX":
        rows, cols = np.indices((n, n)).reshape(2, -1)
    else:
        lower = fmt.startswith("LOWER")
        diag = "DIAG" in fmt
        pairs = [(i, j) for i in range(n) for j in (range(0, i + diag) if lower
                                                     else range(i + (not diag), n))]
        rows = np.array([p[0] for p in pairs], dtype=int)
        cols = np.array([p[1] for p in pairs], dtype=int)
    if vals.size != rows.size:
        raise FormatError(f"EDGE_WEIGHT_SECTION ({fmt}) has {vals.size} numbers, "
                          f"expected {rows.size} for DIMENSION {n}")
    m[rows, cols] = vals
    if fmt != "FULL_MATRIX":
        m[cols, rows] = vals
    return m


def _depot(tokens: list[str]) -> int:
    """The one node number of ``DEPOT_SECTION`` (terminated by -1)."""
    depot_tokens = [t for t in tokens if t != "-1"]
    if not depot_tokens:
        raise FormatError("DEPOT_SECTION names no depot")
    if len(depot_tokens) > 1:
        raise FormatError("more than one depot in DEPOT_SECTION")
    try:
        return int(depot_tokens[0])
    except ValueError:
        raise FormatError(f"DEPOT_SECTION must name a node number, got "
                          f"{depot_tokens[0]!r}") from None


def _geometry(raw: _Raw, rule: str, n: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Coordinates, the file's node order and (EXPLICIT) the distance matrix."""
    if rule == "EXPLICIT":
        h = raw.header
        fmt = h.get("EDGE_WEIGHT_FORMAT", "").split()[0] if h.get("EDGE_WEIGHT_FORMAT") else ""
        if fmt not in MATRIX_FORMATS:
            raise FormatError(f"unsupported EDGE_WEIGHT_FORMAT {fmt or 'nothing'!r}")
        if "EDGE_WEIGHT_SECTION" not in raw.sections:
            raise FormatError("missing EDGE_WEIGHT_SECTION")
        explicit = _explicit(raw.sections["EDGE_WEIGHT_SECTION"], n, fmt)
        coord_sec = raw.sections.get("DISPLAY_DATA_SECTION")
        xy = (_table(coord_sec, n, 3, "DISPLAY_DATA_SECTION")[:, 1:] if coord_sec
              else np.zeros((n, 2)))
        return xy, np.arange(1, n + 1), explicit
    if "NODE_COORD_SECTION" not in raw.sections:
        raise FormatError("missing NODE_COORD_SECTION")
    coords = _table(raw.sections["NODE_COORD_SECTION"], n, 3, "NODE_COORD_SECTION")
    return coords[:, 1:], coords[:, 0].astype(int), None


def parse(text: str, default_name: str = "instance") -> Instance:
    raw = _split(text, SECTIONS - {"NODE_SEQUENCE_SECTION"})
    h = raw.header
    typ = h.get("TYPE", "").split()[0] if h.get("TYPE") else ""
    if typ != "OP":
        raise FormatError(f"TYPE must be OP, got {typ or 'nothing'!r}")
    try:
        n = int(h["DIMENSION"])
    except (KeyError, ValueError):
        raise FormatError("missing or invalid DIMENSION") from None
    rule = h.get("EDGE_WEIGHT_TYPE", "").split()[0] if h.get("EDGE_WEIGHT_TYPE") else ""
    if rule not in COORD_RULES | {"EXPLICIT"}:
        raise FormatError(f"unsupported EDGE_WEIGHT_TYPE {rule or 'nothing'!r} "
                          f"(supported: {', '.join(sorted(COORD_RULES))}, EXPLICIT)")
    for sec in ("NODE_SCORE_SECTION", "DEPOT_SECTION"):
        if sec not in raw.sections:
            raise FormatError(f"missing {sec}")
    scores = _table(raw.sections["NODE_SCORE_SECTION"], n, 2, "NODE_SCORE_SECTION")
    file_ids = scores[:, 0].astype(int)
    depot = _depot(raw.sections["DEPOT_SECTION"])
    xy, order_ids, explicit = _geometry(raw, rule, n)
    if sorted(order_ids.tolist()) != list(range(1, n + 1)):
        raise FormatError("node numbers must be 1..DIMENSION")
    score_of = dict(zip(file_ids.tolist(), scores[:, 1].tolist(), strict=True))
    if sorted(score_of) != list(range(1, n + 1)):
        raise FormatError("NODE_SCORE_SECTION must score nodes 1..DIMENSION once each")
    if depot not in score_of:
        raise FormatError(f"depot {depot} is not a node")
    pos = {int(fid): k for k, fid in enumerate(order_ids)}
    perm = [pos[depot]] + [pos[i] for i in range(1, n + 1) if i != depot]
    ids = [0] + [i for i in range(1, n + 1) if i != depot]
    packets = [score_of[depot]] + [score_of[i] for i in range(1, n + 1) if i != depot]
    if explicit is not None:
        explicit = explicit[np.ix_(perm, perm)]
    budget = h.get("COST_LIMIT")
    if budget is not None:
        try:
            value = float(budget)
        except ValueError:
            raise FormatError(f"invalid COST_LIMIT {budget!r}") from None
        if not (math.isfinite(value) and value >= 0):
            raise FormatError(f"COST_LIMIT must be a finite number >= 0, got {budget!r}")
    # Named after the file (att48-gen1-50): the NAME field is shared by all generations.
    return Instance(name=default_name, ids=tuple(ids),
                    xy=xy[perm], packets=np.array(packets), budget=budget,
                    distance_rule=rule, explicit=explicit, unit=None)


@dataclass(frozen=True)
class OplibSolution:
    """An EA4OP ``.sol`` file: the route (toolkit ids), its score and cost as printed."""

    name: str
    route: tuple[int, ...]
    score: float
    cost: float


def parse_solution(text: str, depot_file_id: int | None = None) -> OplibSolution:
    """Read an OPLib solution file; the depot's file number (its ``DEPOT_SECTION``, else
    ``depot_file_id``, else 1) is mapped to id 0. A closed tour's sequence may leave the
    return to the depot out (EA4OP's files do); a path's ends are as written."""
    raw = _split(text, SECTIONS)
    seq = [int(float(t)) for t in raw.sections.get("NODE_SEQUENCE_SECTION", []) if t != "-1"]
    if not seq:
        raise FormatError("missing NODE_SEQUENCE_SECTION")
    if depot_file_id is None:
        listed = raw.sections.get("DEPOT_SECTION")
        depot_file_id = _depot(listed) if listed else 1
    route = tuple(0 if v == depot_file_id else v for v in seq)
    if route[-1] != 0 and raw.header.get("TOUR_TYPE", "closed") != "path":
        route = route + (0,)
    try:
        return OplibSolution(raw.header.get("NAME", ""), route,
                             float(raw.header["ROUTE_SCORE"]), float(raw.header["ROUTE_COST"]))
    except (KeyError, ValueError):
        raise FormatError("missing or invalid ROUTE_SCORE / ROUTE_COST") from None


def format_solution(instance: Instance, route: Sequence[int], score: int, cost: float,
                    budget: float, comment: str = "") -> str:
    """An OPLib solution file of ``route`` (toolkit ids, start to end) on ``instance``.

    The layout of EA4OP's files (``NAME``, ``TYPE : OP``, ``ROUTE_SCORE``, ``ROUTE_COST``,
    ``NODE_SEQUENCE_SECTION`` without the return to the depot, ``DEPOT_SECTION``). Ids are
    the instance's own, which for an OPLib file are its node numbers: the depot is written
    as 1 when no other node has id 1 (OPLib's numbering), else as 0. A path (start != end)
    is written whole, with ``TOUR_TYPE : path``.
    """
    ids = list(route)
    depot = 1 if 1 not in instance.ids else 0
    closed = not instance.end_is_distinct
    seq = [depot if v == 0 else v for v in (ids[:-1] if closed else ids)]
    lines = [f"NAME : {instance.name}", "TYPE : OP"]
    if comment:
        lines.append(f"COMMENT : {' '.join(comment.split())}")
    lines += [f"DIMENSION : {instance.size}", f"COST_LIMIT : {budget:.10g}",
              f"ROUTE_NODES : {len(seq)}", f"ROUTE_SCORE : {score}",
              f"ROUTE_COST : {cost:.10g}"]
    if not closed:
        lines.append("TOUR_TYPE : path")
    lines += ["NODE_SEQUENCE_SECTION", *map(str, seq), "-1", "DEPOT_SECTION", str(depot), "-1",
              "EOF"]
    return "\n".join(lines) + "\n"
