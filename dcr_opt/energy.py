"""Energy models: budget quantities, robot mobility models, the first-order radio model.

A budget is written as a quantity: ``1.5kWh``, ``80Wh``, ``36000J``, ``12km``, ``5000m``,
or a bare number in the instance's own distance units. Energy becomes distance through
a :class:`RobotModel`.

References
----------
J. Xiao and W. Whittaker, *Energy utilization and energetic estimation of wheeled
mobile robots*, CMU-RI-TR-14-16, 2014.
W. Heinzelman, A. Chandrakasan and H. Balakrishnan, *Energy-efficient communication
protocol for wireless microsensor networks*, HICSS 2000.
"""

from __future__ import annotations

import enum
import math
import re
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from .errors import BudgetError

#: Energy units to joules.
ENERGY_UNITS = {"j": 1.0, "kj": 1e3, "mj": 1e6, "wh": 3600.0, "kwh": 3.6e6}
#: Length units to metres.
LENGTH_UNITS = {"m": 1.0, "km": 1e3}

_QUANTITY = re.compile(r"^\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*([A-Za-z]*)\s*$")


class BudgetKind(str, enum.Enum):
    """What a budget quantity measures: energy (J), length (m) or bare instance units."""

    ENERGY = "energy"
    LENGTH = "length"
    PLAIN = "plain"


@dataclass(frozen=True)
class Budget:
    """A parsed budget: ``value`` in joules (energy), metres (length) or instance units."""

    value: float
    kind: BudgetKind
    text: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", BudgetKind(self.kind))

    def __str__(self) -> str:
        return self.text


def parse_budget(text: str | float | int) -> Budget:
    """Parse a budget quantity.

    Examples
    --------
    >>> parse_budget("1.5kWh").value
    5400000.0
    >>> parse_budget("12km")
    Budget(value=12000.0, kind=<BudgetKind.LENGTH: 'length'>, text='12km')
    >>> parse_budget(250).kind.value
    'plain'
    """
    if isinstance(text, bool):
        raise BudgetError(f"budget must be a quantity, got {text!r}")
    if isinstance(text, int | float):
        value, unit, shown = float(text), "", f"{text:g}"
    else:
        m = _QUANTITY.match(str(text))
        if not m:
            raise BudgetError(f"cannot parse budget {text!r} (examples: 80Wh, 1.5kWh, 36000J, "
                              "12km, 5000m, or a bare number)")
        value, unit, shown = float(m.group(1)), m.group(2).lower(), str(text).strip()
    if not math.isfinite(value):
        raise BudgetError(f"budget must be finite, got {text!r}")
    if value < 0:
        raise BudgetError(f"budget must be >= 0, got {text!r}")
    if unit == "":
        return Budget(value, BudgetKind.PLAIN, shown)
    if unit in ENERGY_UNITS:
        return Budget(value * ENERGY_UNITS[unit], BudgetKind.ENERGY, shown)
    if unit in LENGTH_UNITS:
        return Budget(value * LENGTH_UNITS[unit], BudgetKind.LENGTH, shown)
    raise BudgetError(f"unknown budget unit {m.group(2)!r} in {text!r} "
                      f"(energy: J, kJ, MJ, Wh, kWh; length: m, km)")


@runtime_checkable
class RobotModel(Protocol):
    """Turns a robot's battery energy (J) into travel distance (m)."""

    name: str

    def distance_for(self, energy_j: float) -> float: ...

    def energy_for(self, distance_m: float) -> float: ...


@dataclass(frozen=True)
class FlatRate:
    """Travel costs a flat ``joules_per_metre`` (the thesis simulator: 100 J/m, 36 m per Wh)."""

    joules_per_metre: float = 100.0
    name: str = "flat"

    def __post_init__(self) -> None:
        jpm = self.joules_per_metre
        if not (isinstance(jpm, int | float) and math.isfinite(jpm) and jpm > 0):
            raise BudgetError(f"joules per metre must be a finite number > 0, got {jpm}")

    def distance_for(self, energy_j: float) -> float:
        return energy_j / self.joules_per_metre

    def energy_for(self, distance_m: float) -> float:
        return distance_m * self.joules_per_metre


@dataclass(frozen=True)
class RollingResistance:
    """Xiao & Whittaker's ideal range of a wheeled robot, ``d = E / (m * g * C_rr)``."""

    mass_kg: float
    c_rr: float
    g: float = 9.81
    name: str = "rolling"

    def __post_init__(self) -> None:
        values = (self.mass_kg, self.c_rr, self.g)
        if not all(isinstance(v, int | float) and math.isfinite(v) and v > 0 for v in values):
            raise BudgetError("rolling-resistance model needs finite mass > 0, C_rr > 0 and "
                              f"g > 0, got mass {self.mass_kg}, C_rr {self.c_rr}, g {self.g}")

    def distance_for(self, energy_j: float) -> float:
        return energy_j / (self.mass_kg * self.g * self.c_rr)

    def energy_for(self, distance_m: float) -> float:
        return distance_m * self.mass_kg * self.g * self.c_rr


DEFAULT_ROBOT = FlatRate()


def budget_distance(budget: Budget | str | float, unit: str | None,
                    robot: RobotModel = DEFAULT_ROBOT) -> float:
    """The distance a budget buys, in the instance's distance units.

    ``unit`` is the instance's length unit (``"m"`` or ``None`` for unitless library
    instances, which accept only bare numbers).
    """
    b = budget if isinstance(budget, Budget) else parse_budget(budget)
    if b.kind is BudgetKind.PLAIN:
        return b.value
    if unit is None:
        raise BudgetError(f"budget {b.text!r} has a unit but this instance's distances are "
                          "unitless: give a bare number")
    metres = b.value if b.kind is BudgetKind.LENGTH else robot.distance_for(b.value)
    distance = metres / LENGTH_UNITS[unit]
    if not math.isfinite(distance):
        raise BudgetError(f"budget {b.text!r} is not a finite distance with the {robot.name} "
                          "robot model")
    return distance


@dataclass(frozen=True)
class RadioModel:
    """First-order radio model per packet of ``k`` bits (Heinzelman et al. 2000).

    ``tx(d) = E_elec*k + eps_amp*k*d^2`` and ``rx() = E_elec*k``, in joules.
    Defaults: ``E_elec`` 100 nJ/bit, ``eps_amp`` 100 pJ/bit/m^2, ``k`` 3200 bits.
    """

    e_elec: float = 100e-9
    eps_amp: float = 100e-12
    k_bits: int = 3200

    def tx(self, d: float) -> float:
        """Energy to transmit one packet over ``d`` metres."""
        return self.e_elec * self.k_bits + self.eps_amp * self.k_bits * d * d

    def rx(self) -> float:
        """Energy to receive one packet."""
        return self.e_elec * self.k_bits


#: Sensor battery of the thesis simulator, in joules.
SENSOR_BATTERY_J = 6480.0
