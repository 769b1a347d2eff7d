"""The immutable problem data: depot, optional end node, sensors, range, distance rule."""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import distances
from .errors import InstanceError

#: Distances within this absolute tolerance of ``Tr`` still count as "within range".
COVER_TOL = 1e-9
#: Packets over all locations may add up to this at most: every sum is exact in float64
#: (the compiled heuristics) and fits an int64 (the objectives).
MAX_TOTAL_PACKETS = 2**53


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only copy of ``a`` (the caller may still hold and change ``a``)."""
    return _sealed(np.array(a, copy=True))


def _sealed(a: np.ndarray) -> np.ndarray:
    """``a`` itself made read-only: for arrays computed here that no one else holds (a
    copy of the distance matrix is 438 MB at 7397 nodes)."""
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Instance:
    """A data-collection instance.

    Locations are indexed ``0 .. N-1``. Index 0 is the start (the depot, id 0). When the
    route ends elsewhere (``end`` given), the end node is the last index. All other
    indices are sensors. Routes exchanged with users use the external ``ids``.

    Parameters
    ----------
    name
        Instance name.
    ids
        External id of every location; ``ids[0]`` must be 0 (the depot).
    xy
        ``(N, 2)`` coordinates. Must be finite.
    packets
        Packets (prizes) of every location, non-negative integers. The depot's and end
        node's packets are always collected (OPLib counts the depot's score).
    end_is_distinct
        Whether the last location is a separate end node.
    transmission_range
        ``Tr`` for BC-CSP, ``>= 0``, in distance units of the instance.
    budget
        Optional default budget as a quantity string (``"80Wh"``, ``"12km"``, ``"5000"``).
    distance_rule
        ``"euclidean"`` (default) or a TSPLIB rule (``EUC_2D``, ``CEIL_2D``, ``ATT``,
        ``GEO``) or ``"EXPLICIT"`` with ``explicit`` given.
    explicit
        ``(N, N)`` distance matrix for ``distance_rule="EXPLICIT"``.
    unit
        Length unit of distances: ``"m"`` for physical fields, ``None`` when unitless
        (library instances); unit-bearing budgets are refused on unitless instances.
    """

    name: str
    ids: tuple[int, ...]
    xy: np.ndarray
    packets: np.ndarray
    end_is_distinct: bool = False
    transmission_range: float = 0.0
    budget: str | None = None
    distance_rule: str = "euclidean"
    explicit: np.ndarray | None = field(default=None, repr=False)
    unit: str | None = "m"

    def __post_init__(self) -> None:
        ids = tuple(int(i) for i in self.ids)
        object.__setattr__(self, "ids", ids)
        n = len(ids)
        if n == 0 or ids[0] != 0:
            raise InstanceError("the depot must be the first location, with id 0")
        if len(set(ids)) != n:
            dup = sorted({i for i in ids if ids.count(i) > 1})
            raise InstanceError(f"duplicate node ids: {dup}")
        if any(i < 0 for i in ids):
            raise InstanceError("node ids must be >= 0")
        xy = np.asarray(self.xy, dtype=float)
        if xy.shape != (n, 2):
            raise InstanceError(f"coordinates must have shape ({n}, 2), got {xy.shape}")
        if not np.all(np.isfinite(xy)):
            bad = [ids[i] for i in np.flatnonzero(~np.isfinite(xy).all(axis=1))]
            raise InstanceError(f"non-finite coordinates at node ids {bad}")
        with np.errstate(over="ignore", invalid="ignore"):
            span = xy.max(axis=0) - xy.min(axis=0) if n else np.zeros(2)
            spread = float(np.sum(span * span))
        if not math.isfinite(spread):
            raise InstanceError("coordinates too far apart: squared differences overflow "
                                "(keep the field's extent below about 1e150)")
        raw = np.asarray(self.packets)
        if raw.shape != (n,):
            raise InstanceError(f"packets must have length {n}, got shape {raw.shape}")
        try:
            pk = raw.astype(float)
        except (TypeError, ValueError):
            raise InstanceError("packets must be numbers") from None
        if not np.all(np.isfinite(pk)) or np.any(pk != np.round(pk)):
            raise InstanceError("packets must be integers")
        if np.any(pk < 0):
            bad = [ids[i] for i in np.flatnonzero(pk < 0)]
            raise InstanceError(f"negative packets at node ids {bad}")
        if float(pk.sum()) > MAX_TOTAL_PACKETS:
            raise InstanceError(f"packets add up to {float(pk.sum()):.3g}, more than "
                                f"2**53 = {MAX_TOTAL_PACKETS} (sums must stay exact)")
        tr = float(self.transmission_range)
        if not math.isfinite(tr) or tr < 0:
            raise InstanceError(f"transmission range must be finite and >= 0, got {tr}")
        if self.end_is_distinct and n < 2:
            raise InstanceError("an instance with a distinct end node needs at least 2 locations")
        if self.distance_rule == "EXPLICIT":
            if self.explicit is None:
                raise InstanceError("distance_rule EXPLICIT needs an explicit matrix")
            m = np.asarray(self.explicit, dtype=float)
            if m.shape != (n, n) or not np.all(np.isfinite(m)) or np.any(m < 0):
                raise InstanceError("explicit distance matrix must be finite, >= 0, shape (N, N)")
            object.__setattr__(self, "explicit", _frozen(m))
        elif self.distance_rule not in distances.RULES:
            raise InstanceError(f"unknown distance rule {self.distance_rule!r}")
        object.__setattr__(self, "xy", _frozen(xy))
        object.__setattr__(self, "packets", _frozen(pk.astype(np.int64)))
        object.__setattr__(self, "transmission_range", tr)

    # ------------------------------------------------------------------ structure
    @property
    def size(self) -> int:
        """Number of locations ``N`` (depot, sensors and end node)."""
        return len(self.ids)

    @property
    def start(self) -> int:
        """Index of the start node (always 0)."""
        return 0

    @property
    def end(self) -> int:
        """Index of the end node (0 unless the route ends elsewhere)."""
        return self.size - 1 if self.end_is_distinct else 0

    @cached_property
    def sensors(self) -> np.ndarray:
        """Indices of the sensor nodes (every location but start and end)."""
        idx = np.arange(self.size)
        mask = (idx != self.start) & (idx != self.end)
        return _sealed(idx[mask])

    @property
    def n_sensors(self) -> int:
        return len(self.sensors)

    @cached_property
    def index_of(self) -> dict[int, int]:
        """Map from external id to location index."""
        return {nid: i for i, nid in enumerate(self.ids)}

    # ------------------------------------------------------------------ metrics
    @cached_property
    def dist(self) -> np.ndarray:
        """``(N, N)`` distance matrix, computed once."""
        if self.distance_rule == "EXPLICIT":
            return self.explicit  # type: ignore[return-value]
        return _sealed(distances.matrix(self.distance_rule, self.xy))

    @cached_property
    def covers(self) -> np.ndarray:
        """``covers[i, j]``: a stop at ``i`` collects sensor ``j`` in BC-CSP (``d <= Tr``)."""
        return _sealed(self.dist <= self.transmission_range + COVER_TOL)

    def edge_lengths(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``dist[a[k], b[k]]`` for index arrays: read from the matrix once it exists, else
        computed for these pairs alone (checking a route on a 720,000-node file needs its
        edges, not a matrix of 4 TB)."""
        a, b = np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64)
        if "dist" in self.__dict__ or self.distance_rule == "EXPLICIT":
            return self.dist[a, b]
        d = distances.pairs(self.distance_rule, self.xy[a], self.xy[b])
        d[a == b] = 0.0  # a location and itself, as in the matrix
        return d

    def cover_rows(self, stops: np.ndarray) -> np.ndarray:
        """``covers[stops]``, from the matrix once it exists, else for these rows alone."""
        stops = np.asarray(stops, dtype=np.int64)
        if "covers" in self.__dict__ or "dist" in self.__dict__ or (
                self.distance_rule == "EXPLICIT"):
            return self.covers[stops]
        rows = np.empty((stops.size, self.size), dtype=bool)
        for k, i in enumerate(stops):
            d = distances.RULES[self.distance_rule](self.xy[i:i + 1], self.xy)[0]
            d[i] = 0.0
            rows[k] = d <= self.transmission_range + COVER_TOL
        return rows

    @property
    def total_packets(self) -> int:
        return int(self.packets.sum())

    def content_hash(self) -> str:
        """SHA-256 of everything that defines the instance (for result stores)."""
        h = hashlib.sha256()
        h.update(repr((self.ids, self.end_is_distinct, self.transmission_range,
                       self.distance_rule, self.unit)).encode())
        h.update(self.xy.tobytes())
        h.update(self.packets.tobytes())
        if self.explicit is not None:
            h.update(self.explicit.tobytes())
        return h.hexdigest()

    # ------------------------------------------------------------------ helpers
    def to_indices(self, route_ids: Iterable[int]) -> list[int]:
        """Translate external ids to location indices (unknown ids raise)."""
        out = []
        for nid in route_ids:
            try:
                out.append(self.index_of[int(nid)])
            except KeyError:
                raise InstanceError(f"unknown node id {nid} in route") from None
        return out

    def to_ids(self, route_idx: Sequence[int]) -> tuple[int, ...]:
        return tuple(self.ids[i] for i in route_idx)

    def with_transmission_range(self, tr: float) -> Instance:
        return dataclasses.replace(self, transmission_range=tr)

    def with_budget(self, budget: str | None) -> Instance:
        return dataclasses.replace(self, budget=budget)

    def describe(self) -> str:
        end = f", end id {self.ids[self.end]}" if self.end_is_distinct else ""
        return (f"{self.name}: {self.n_sensors} sensors{end}, {self.total_packets} packets, "
                f"Tr {self.transmission_range:g}, distances {self.distance_rule}")

    @classmethod
    def from_points(
        cls,
        name: str,
        depot: tuple[float, float],
        sensors: Sequence[tuple[int, float, float, int]],
        *,
        end: tuple[float, float] | None = None,
        end_packets: int = 0,
        depot_packets: int = 0,
        **kwargs,
    ) -> Instance:
        """Build from a depot point and ``(id, x, y, packets)`` sensor tuples.

        A distinct end node gets the id ``max(sensor ids) + 1``.

        Examples
        --------
        >>> inst = Instance.from_points("toy", (0, 0), [(1, 3, 4, 10), (2, 6, 8, 5)])
        >>> float(inst.dist[0, 1]), inst.n_sensors
        (5.0, 2)
        """
        ids = [0] + [int(s[0]) for s in sensors]
        xy = [tuple(depot)] + [(s[1], s[2]) for s in sensors]
        pk = [depot_packets] + [s[3] for s in sensors]
        if end is not None:
            ids.append(max(ids) + 1)
            xy.append(tuple(end))
            pk.append(end_packets)
        return cls(name=name, ids=tuple(ids), xy=np.array(xy, dtype=float),
                   packets=np.array(pk, dtype=float), end_is_distinct=end is not None, **kwargs)

