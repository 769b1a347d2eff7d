import math

import pytest

from dcr_opt.energy import (
    FlatRate,
    RadioModel,
    RollingResistance,
    budget_distance,
    parse_budget,
)
from dcr_opt.errors import BudgetError


@pytest.mark.parametrize("text, value, kind", [
    ("1.5kWh", 5.4e6, "energy"), ("80Wh", 288000.0, "energy"), ("36000J", 36000.0, "energy"),
    ("2 kJ", 2000.0, "energy"), ("12km", 12000.0, "length"), ("5000m", 5000.0, "length"),
    ("250", 250.0, "plain"), ("1e3", 1000.0, "plain"), (42, 42.0, "plain"),
])
def test_parse_budget(text, value, kind):
    b = parse_budget(text)
    assert b.kind == kind and math.isclose(b.value, value)


@pytest.mark.parametrize("bad", ["", "abc", "-5Wh", "-1", "5 parsecs", "nan", "1..2kWh", True])
def test_parse_budget_rejects(bad):
    with pytest.raises(BudgetError):
        parse_budget(bad)


def test_flat_rate_matches_thesis_simulator():
    # 1 Wh = 3600 J at 100 J/m is 36 m; 0.5 kWh is 18 km.
    assert budget_distance("1Wh", "m") == pytest.approx(36.0)
    assert budget_distance("0.5kWh", "m") == pytest.approx(18_000.0)
    assert budget_distance("12km", "m") == 12_000.0
    assert budget_distance("7", None) == 7.0


def test_rolling_resistance():
    robot = RollingResistance(mass_kg=20.0, c_rr=0.05)  # 20*9.81*0.05 = 9.81 N
    assert budget_distance("9810J", "m", robot) == pytest.approx(1000.0)
    assert robot.energy_for(robot.distance_for(1234.0)) == pytest.approx(1234.0)
    with pytest.raises(BudgetError):
        RollingResistance(mass_kg=0, c_rr=0.1)
    with pytest.raises(BudgetError):
        FlatRate(0)


def test_units_on_unitless_instance_refused():
    with pytest.raises(BudgetError, match="unitless"):
        budget_distance("10km", None)


def test_radio_model_first_order():
    r = RadioModel()
    k = 3200
    assert r.rx() == pytest.approx(100e-9 * k)
    assert r.tx(0) == pytest.approx(r.rx())
    assert r.tx(100.0) == pytest.approx(100e-9 * k + 100e-12 * k * 100.0**2)
