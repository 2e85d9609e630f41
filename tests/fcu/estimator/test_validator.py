"""Sensor validation from the data alone (fcu/estimator/validator.py): no data, stuck, garbage."""

import random

from fcuemu.fcu.estimator.validator import Validator


def noisy(rng, n=3):
    return tuple(rng.gauss(0.0, 0.01) for _ in range(n))


def test_stale_stuck_garbage_and_recovery():
    rng = random.Random(1)
    v = Validator("gyro", 0.05, 100, 5.0)
    assert v.state(0) == "no data"
    t = 0
    for _ in range(200):
        t += 4000
        assert v.put(t, noisy(rng), True)
    assert v.state(t) == "" and v.state(t + 60_000) == "no data"
    held = noisy(rng)
    for k in range(120):
        t += 4000
        v.put(t, held, True)
    assert v.fault == "stuck"
    for _ in range(5):  # moving again: recovered
        t += 4000
        v.put(t, noisy(rng), True)
    assert v.fault == ""
    for _ in range(20):
        t += 4000
        v.put(t, tuple(rng.gauss(0.0, 17.0) for _ in range(3)), True)
    assert v.state(t) == "garbage"
    for _ in range(100):
        t += 4000
        v.put(t, noisy(rng), True)
    assert v.fault == ""


def test_a_sensor_at_rest_on_the_ground_is_not_stuck():
    v = Validator("accel", 0.05, 100, 30.0)
    for k in range(500):
        assert v.put(4000 * k, (0.0, 0.0, -9.80665), False)  # a noise-free bench repeats itself
    assert v.fault == ""


def test_a_noise_free_gyro_in_a_straight_climb_is_not_stuck():
    v = Validator("gyro", 0.05, 100, 5.0)
    for k in range(500):
        assert v.put(4000 * k, (0.0, 0.0, 0.0), True)  # in the air, exactly still
    assert v.fault == ""
    for k in range(500, 620):
        v.put(4000 * k, (0.0, 1e-3, 0.0), True)  # frozen at a value a still vehicle never reads
    assert v.fault == "stuck"


def test_not_finite_or_out_of_range_is_garbage():
    v = Validator("magnetometer", 0.5, 50, 0.5, (0.05, 1.5))
    for k in range(10):
        v.put(10000 * k, (float("nan"), 0.0, 0.0), True)
    assert v.fault == "garbage"
