import math

import numpy as np
import pytest

from dcr_opt import Instance, generate, generate_preset
from dcr_opt.errors import InstanceError


def make(**kw):
    base = dict(name="t", ids=(0, 1, 2), xy=[[0, 0], [3, 4], [6, 8]], packets=[0, 5, 7])
    base.update(kw)
    return Instance(**base)


def test_distances_are_euclidean_and_cached():
    inst = make()
    assert inst.dist[0, 1] == 5.0 and inst.dist[0, 2] == 10.0
    assert inst.dist is inst.dist  # computed once
    assert not inst.dist.flags.writeable


@pytest.mark.parametrize("kw, msg", [
    (dict(xy=[[0, 0], [math.nan, 4], [6, 8]]), "non-finite"),
    (dict(xy=[[0, 0], [math.inf, 4], [6, 8]]), "non-finite"),
    (dict(packets=[0, -1, 7]), "negative packets"),
    (dict(packets=[0, 1.5, 7]), "integers"),
    (dict(ids=(0, 1, 1)), "duplicate"),
    (dict(ids=(1, 2, 3)), "depot"),
    (dict(transmission_range=-1), "transmission range"),
    (dict(transmission_range=math.nan), "transmission range"),
    (dict(distance_rule="MANHATTAN"), "distance rule"),
])
def test_constructor_rejects_bad_data(kw, msg):
    with pytest.raises(InstanceError, match=msg):
        make(**kw)


def test_instance_is_immutable():
    inst = make()
    with pytest.raises(AttributeError):
        inst.name = "x"
    with pytest.raises(ValueError):
        inst.packets[1] = 99


def test_end_node_and_sensors():
    inst = Instance.from_points("p", (0, 0), [(1, 1, 0, 3), (5, 2, 0, 4)], end=(3, 0))
    assert inst.end == 3 and inst.ids == (0, 1, 5, 6)
    assert list(inst.sensors) == [1, 2]


def test_coverage_uses_range_inclusive():
    inst = make(transmission_range=5.0)
    assert inst.covers[0, 1] and not inst.covers[0, 2] and inst.covers[1, 2]


def test_generator_is_deterministic_and_seed_sensitive():
    a, b = generate(30, 1000, 500, seed=11), generate(30, 1000, 500, seed=11)
    c = generate(30, 1000, 500, seed=12)
    assert np.array_equal(a.xy, b.xy) and np.array_equal(a.packets, b.packets)
    assert not np.array_equal(a.xy, c.xy)
    assert a.xy[1:, 0].max() <= 1000 and a.xy[1:, 1].max() <= 500 and a.xy.min() >= 0
    assert a.packets.min() >= 0 and a.packets.max() <= 100
    assert tuple(a.xy[0]) == (0.0, 0.0)


def test_generator_fixed_values_platform_independent():
    # PCG64 streams are specified exactly: literal values, so any change to the generator
    # (draw order, distribution, seeding) is noticed.
    inst = generate(3, 1000, 1000, seed=1)
    assert inst.xy[1:].tolist() == [[511.82162470025673, 948.6494471372439],
                                    [950.4636963259353, 311.83145201048546],
                                    [144.15961271963374, 423.32644897257563]]
    assert inst.packets.tolist() == [0, 27, 83, 25]


def test_presets():
    small = generate_preset("thesis-small", 3)
    large = generate_preset("thesis-large", 3, transmission_range=200)
    assert small.n_sensors == 20 and small.transmission_range == 500
    assert large.n_sensors == 100 and large.transmission_range == 200
    assert large.xy.max() <= 10_000 and large.xy[1:].max() > 1000


def test_content_hash_changes_with_data():
    assert make().content_hash() == make().content_hash()
    assert make().content_hash() != make(packets=[0, 5, 8]).content_hash()
