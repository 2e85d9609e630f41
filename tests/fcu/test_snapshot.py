"""The fcu's part of a snapshot, in a real fcu process object (sockets, log files, a parameter file, an
emulated link) flown in-process: the core holds nothing of the process's I/O, the shell holds nothing of
the core but its anchors, and a restore keeps every holder working on the same live objects."""

import argparse
import dataclasses
import gc
import io
import json
import select
import socket
import threading
import types

import pytest

from fcuemu.fcu import __main__ as fcu_main
from fcuemu.fcu import snapshot as fcu_snapshot
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.process import FcuProcess
from fcuemu.iolib import snapshot as snap
from fcuemu.tools.airframes import fcu_defaults
from fcuemu.tools.mil import MilVehicle
from fcuemu.tools.scenario.drivers import MilDriver

from ..tools.flight_plan import SCENARIO, fly_to

IO_TYPES = (socket.socket, io.IOBase, threading.Thread, type(threading.Lock()), select.poll().__class__)


@pytest.fixture(scope="module")
def flying_process(tmp_path_factory):
    """An FcuProcess whose core flies the snapshot flight (mission in progress, a motor fault), run by
    a MIL plant through the process's own schedule (HIL answer, telemetry, link emulation, step log)."""
    tmp = tmp_path_factory.mktemp("fcu")
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    defaults = tmp / "defaults.json"
    defaults.write_text(json.dumps(fcu_defaults("luukkonen")))
    p = argparse.ArgumentParser()
    fcu_main.add_arguments(p)
    args = p.parse_args(["--hil", f"udpout:127.0.0.1:{sink.getsockname()[1]}", "--no-api-link", "--no-gcs-link",
                         "--mavlink", "udpin:127.0.0.1:0", "--mavlink", "udpin:127.0.0.1:0;loss=0.1,latency=20ms",
                         "--defaults", str(defaults), "--params", str(tmp / "params.json"),
                         "--log-dir", str(tmp / "logs"), "--snapshot-dir", str(tmp / "state"), "--seed", "4"])
    proc = FcuProcess(args)
    # The core's mutable objects as the process was built (kept alive: their ids stay theirs).
    built = [obj for _, obj in _walk_state(fcu_snapshot.anchors(proc.fw)) if _mutable(obj)]
    d = MilDriver(SCENARIO)
    fly_to(d, 2_000_000, set())  # MIL to the mission, then the process's own core takes over
    fcu_snapshot.restore(snap.unpack(d.v.snapshot())[1]["fcu"], proc.fw, proc.sched)
    d.v.fw, d.v.sched = proc.fw, proc.sched
    proc.last_sensor_t = proc.fw.time_us
    fly_to(d, 4_000_000, {0, 1, 2})
    yield proc, d, built
    proc.close()
    sink.close()


def _is_io(obj) -> bool:
    return isinstance(obj, IO_TYPES)


def _walk_state(anchors: dict):
    """(path, object) for everything pickle would store for these anchors (each object's own
    __getstate__ where it has one), stopping at anchors, modules, classes and functions."""
    anchor_ids = {id(a) for a in anchors.values()}
    seen = set()
    stack = [(name, a.__getstate__()) for name, a in anchors.items()]
    while stack:
        path, obj = stack.pop()
        if id(obj) in seen or isinstance(obj, (type, types.ModuleType, types.FunctionType, types.BuiltinFunctionType)):
            continue
        seen.add(id(obj))
        yield path, obj
        if isinstance(obj, dict):
            children = [(f"{path}[{k!r}]", v) for k, v in obj.items()]
        elif isinstance(obj, (list, tuple, set, frozenset)):
            children = [(f"{path}[{i}]", v) for i, v in enumerate(obj)]
        elif isinstance(obj, types.MethodType):
            children = [(f"{path}.__self__", obj.__self__)]
        elif type(obj).__module__.startswith("fcuemu.") and hasattr(obj, "__getstate__"):
            children = [(f"{path}.state", obj.__getstate__())]
        else:
            children = [(f"{path}.?", r) for r in gc.get_referents(obj)]
        stack.extend((p, c) for p, c in children if id(c) not in anchor_ids)


def test_nothing_reachable_from_the_core_is_io_and_it_all_pickles(flying_process):
    proc = flying_process[0]
    anchors = fcu_snapshot.anchors(proc.fw)
    assert {"firmware", "firmware.params", "firmware.bus", "firmware.mission", "firmware.commander",
            "firmware.estimator", "firmware.control"} <= set(anchors)
    io_fields = [path for path, obj in _walk_state(anchors) if _is_io(obj)]
    assert not io_fields, f"I/O reachable from the core: {io_fields[:5]}"
    data = fcu_snapshot.capture(proc.fw, proc.sched)
    assert 10_000 < len(data) < 1_000_000


def _mutable(obj) -> bool:
    if isinstance(obj, (list, dict, set, bytearray)):
        return True
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return not type(obj).__dataclass_params__.frozen
    return hasattr(obj, "__dict__") and not isinstance(obj, (type, types.ModuleType, types.FunctionType,
                                                              types.MethodType))


def test_the_shell_holds_nothing_of_the_core_but_its_anchors(flying_process):
    """Whatever the process keeps of the core must be restored in place (an anchor); a deeper mutable
    object of the core held by the shell would keep the old state after a restore (the fixture has
    restored once: such an object would now be an orphan of the core as it was built)."""
    proc, _, built = flying_process
    anchors = fcu_snapshot.anchors(proc.fw)
    anchor_ids = {id(a) for a in anchors.values()}
    core = {id(obj): "object (as built)" for obj in built}
    core.update({id(obj): path for path, obj in _walk_state(anchors) if _mutable(obj)})
    seen, stack, held = set(), [("proc", proc)], []
    while stack:
        path, obj = stack.pop()
        if id(obj) in seen or id(obj) in anchor_ids or isinstance(obj, (type, types.ModuleType)):
            continue
        seen.add(id(obj))
        if id(obj) in core and _mutable(obj):
            held.append(f"{path} is the core's {core[id(obj)]}")
            continue
        if isinstance(obj, types.FunctionType):
            children = [c.cell_contents for c in obj.__closure__ or () if c.cell_contents is not None]
        elif isinstance(obj, dict):
            children = list(obj.values()) + list(obj.keys())
        else:
            children = gc.get_referents(obj)
        stack.extend((f"{path}>{type(c).__name__}", c) for c in children)
    assert not held, held[:5]


def test_a_restore_keeps_every_holder_on_the_live_objects(flying_process, tmp_path):
    proc, d, _ = flying_process
    data = fcu_snapshot.capture(proc.fw, proc.sched)
    fw, params, mission = proc.fw, proc.fw.params, proc.fw.mission
    listeners, bound = list(params._listeners), params._path
    items_before = mission.items
    fly_to(d, 6_000_000, {0, 1, 2, 3})
    params.set("MPC_XY_VEL_MAX", 3.0)
    fcu_snapshot.restore(data, proc.fw, proc.sched)
    assert proc.fw is fw and proc.fw.params is params and proc.vehicle.telemetry.params is params
    assert proc.vehicle.params.params is params and proc.vehicle.missions.store is mission
    assert proc.fw.mission is mission and repr(mission.items) == repr(items_before)
    assert params["MPC_XY_VEL_MAX"] != 3.0 and params._listeners == listeners and params._path == bound
    assert proc.fw.time_us == 4_000_000 - 4000


def test_the_parameter_registry_keeps_its_wiring(tmp_path):
    p = ParamRegistry()
    seen = []
    p.subscribe(lambda name, value: seen.append(name))
    p.bind_file(str(tmp_path / "p.json"))
    state = snap.capture({"p": p})
    p.set("MPC_XY_VEL_MAX", 3.0)
    snap.restore(state, {"p": p})
    assert p["MPC_XY_VEL_MAX"] != 3.0
    p.set("MPC_Z_VEL_MAX_UP", 2.0)
    assert seen == ["MPC_XY_VEL_MAX", "MPC_Z_VEL_MAX_UP"]  # the listener is still there
    assert "MPC_Z_VEL_MAX_UP" in (tmp_path / "p.json").read_text()  # and the bound file


def test_a_mil_snapshot_is_a_process_snapshot():
    v = MilVehicle(seed=2)
    v.run_to(400_000)
    meta, parts = snap.unpack(v.snapshot())
    assert set(parts) == {"sim", "fcu"} and meta["airframe"] == "luukkonen" and meta["time_us"] == 400_000
