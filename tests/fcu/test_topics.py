"""Topics (fcu/topics.py): frozen, slotted dataclasses whose fast constructor behaves as the dataclass's own."""

import dataclasses
import inspect
import pickle

import pytest

from fcuemu.fcu import topics
from fcuemu.fcu.topics import Estimate, SensorSample, topic

TOPICS = [c for c in vars(topics).values()
          if isinstance(c, type) and dataclasses.is_dataclass(c) and c.__module__ == topics.__name__]


def test_every_topic_is_a_frozen_slotted_dataclass_with_the_fast_constructor():
    assert len(TOPICS) >= 20
    for cls in TOPICS:
        assert cls.__dataclass_params__.frozen and "__slots__" in cls.__dict__, cls.__name__
        assert cls.__init__.__qualname__ == f"{cls.__qualname__}.__init__", cls.__name__
        params = list(inspect.signature(cls).parameters.values())
        fields = dataclasses.fields(cls)
        assert [p.name for p in params] == [f.name for f in fields], cls.__name__
        for p, f in zip(params, fields):
            assert p.default == (inspect.Parameter.empty if f.default is dataclasses.MISSING else f.default) \
                or (p.default != p.default and f.default != f.default), (cls.__name__, f.name)  # NaN defaults


def test_the_fast_constructor_fills_every_field_and_the_instance_stays_frozen():
    e = Estimate(7, roll_rad=0.25, pos_ned_m=(1.0, 2.0, -3.0), global_valid=True)
    assert (e.time_us, e.roll_rad, e.pos_ned_m, e.global_valid, e.eph_m) == (7, 0.25, (1.0, 2.0, -3.0), True, 99.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        e.roll_rad = 1.0
    moved = dataclasses.replace(e, yaw_rad=1.5)
    assert moved.yaw_rad == 1.5 and moved.roll_rad == 0.25 and e.yaw_rad == 0.0
    assert pickle.loads(pickle.dumps(moved)) == moved and hash(moved) == hash(dataclasses.replace(e, yaw_rad=1.5))
    assert e != moved
    with pytest.raises(TypeError, match="missing 7 required positional arguments"):
        SensorSample(1)
    with pytest.raises(TypeError, match="unexpected keyword argument"):
        Estimate(speed=1.0)


def test_a_topic_without_fields_can_be_declared():
    @topic
    class Empty:
        pass

    assert Empty() == Empty() and dataclasses.fields(Empty) == ()
