"""Seeded random instances: ``n`` sensors uniform in an ``l x m`` field, depot at (0, 0).

Draws use numpy's PCG64 bit generator, whose streams are specified bit for bit, so a
seed gives the same instance on every platform.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import DcrError, UnknownNameError
from .instance import MAX_TOTAL_PACKETS, Instance
from .options import check_int, check_real, check_seed

#: Sensors a generated field has at most: its JSON file is about 100 MB at this size.
MAX_SENSORS = 1_000_000


@dataclass(frozen=True)
class Preset:
    n: int
    length: float
    width: float
    packets: tuple[int, int]
    transmission_range: float
    summary: str


PRESETS: dict[str, Preset] = {
    "thesis-small": Preset(20, 1000.0, 1000.0, (0, 100), 500.0,
                           "20 sensors on 1000 m x 1000 m (thesis ILP-vs-MARL setting)"),
    "thesis-large": Preset(100, 10_000.0, 10_000.0, (0, 100), 500.0,
                           "100 sensors on 10,000 m x 10,000 m (thesis main setting)"),
}


def generate(n: int, length: float, width: float, *, packets: tuple[int, int] = (0, 100),
             seed: int = 0, transmission_range: float = 500.0, budget: str | None = None,
             name: str | None = None) -> Instance:
    """Random field: ``n`` sensors uniform in ``[0, length] x [0, width]``.

    Parameters
    ----------
    n
        Number of sensors (``>= 0``).
    length, width
        Field size in metres.
    packets
        Inclusive range ``(lo, hi)`` of each sensor's packet count.
    seed
        Seed of the PCG64 generator.
    transmission_range
        ``Tr`` in metres.
    budget
        Optional default budget quantity.
    name
        Instance name; ``rand-n{n}-s{seed}`` by default.

    Examples
    --------
    >>> a = generate(5, 100, 100, seed=7)
    >>> b = generate(5, 100, 100, seed=7)
    >>> bool((a.xy == b.xy).all() and (a.packets == b.packets).all())
    True
    """
    n = check_int("number of sensors", n, low=0, high=MAX_SENSORS)
    seed = check_seed(seed)
    length = check_real("field length", length, low=0.0, low_open=True)
    width = check_real("field width", width, low=0.0, low_open=True)
    lo, hi = packets
    check_int("packets low", lo)
    check_int("packets high", hi)
    if lo < 0 or hi < lo:
        raise DcrError(f"packet range must satisfy 0 <= lo <= hi, got {lo}:{hi}")
    if hi * max(n, 1) > MAX_TOTAL_PACKETS:
        raise DcrError(f"packet range {lo}:{hi}: {n} sensors could hold more than 2**53 "
                       "packets in all (sums must stay exact); lower the high end")
    if budget is not None:
        from .energy import budget_distance

        budget_distance(budget, "m")  # a budget that solve would refuse is refused now
    rng = np.random.Generator(np.random.PCG64(seed))
    xy = np.column_stack([rng.uniform(0.0, length, n), rng.uniform(0.0, width, n)])
    pk = rng.integers(lo, hi, size=n, endpoint=True)
    return Instance(
        name=name or f"rand-n{n}-s{seed}",
        ids=tuple(range(n + 1)),
        xy=np.vstack([[0.0, 0.0], xy]),
        packets=np.concatenate([[0], pk]),
        transmission_range=transmission_range,
        budget=budget,
    )


def generate_preset(preset: str, seed: int = 0, *, transmission_range: float | None = None,
                    n: int | None = None, budget: str | None = None) -> Instance:
    """Instance from a named preset (see :data:`PRESETS`), with optional overrides."""
    seed = check_seed(seed)
    try:
        p = PRESETS[preset]
    except (KeyError, TypeError):
        raise UnknownNameError(f"unknown preset {preset!r} (known: {', '.join(PRESETS)})") from None
    return generate(n if n is not None else p.n, p.length, p.width, packets=p.packets, seed=seed,
                    transmission_range=(p.transmission_range if transmission_range is None
                                        else transmission_range),
                    budget=budget, name=f"{preset}-s{seed}")
