"""Fixtures for system tests: real sim + fcu processes, free ports, cleaned up even on failure."""

from __future__ import annotations

import contextlib

import pytest

from fcuemu.tools.launcher import ProcessGroup
from fcuemu.tools.vehicle_spec import VehicleSpec, start_vehicle


@contextlib.contextmanager
def running_vehicle(**kw):
    """A vehicle on an automatically chosen instance, stopped in `finally`."""
    kw.setdefault("instance", "auto")
    kw.setdefault("peer_timeout_s", 5.0)  # shared CI machines: a loaded core must not read as a dead peer
    kw.setdefault("mavlink", ["udpin:127.0.0.1:0"])
    group = ProcessGroup()
    try:
        yield start_vehicle(VehicleSpec(**kw), group)
    finally:
        group.stop()


@pytest.fixture
def vehicle_run():
    """`running_vehicle` itself, for a test that starts and stops vehicles one after another (a test
    module cannot import it: `conftest` names whichever test folder's conftest was imported first)."""
    return running_vehicle


@pytest.fixture
def vehicle_factory():
    with contextlib.ExitStack() as stack:
        yield lambda **kw: stack.enter_context(running_vehicle(**kw))
