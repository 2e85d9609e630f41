"""The ULog writer and the logger against pyulog, PX4's reference reader."""

import math

import pytest
from pyulog import ULog

from fcuemu.fcu.logger import topics
from fcuemu.fcu.logger.ulog import ULogWriter, field_struct
from fcuemu.fcu.topics import Estimate, SensorSample


def test_every_logged_topic_packs_its_fields():
    """Each record builds exactly as many values as its PX4 fields (a miscount would corrupt the log)."""
    from fcuemu.fcu.estimator.geo import LocalFrame
    from fcuemu.fcu.topics import Bus

    bus = Bus()
    bus.sensor_combined = SensorSample(4000, (0.1, 0.2, -9.8), (0.01, 0.02, 0.03), (0.2, 0.0, 0.4), 1013.0, 10.0, 20.0, 7)
    bus.estimate = Estimate(time_us=4000, attitude_valid=True, local_valid=True, global_valid=True, ref_lat_deg=47.0,
                            ref_lon_deg=8.0, ref_alt_amsl_m=488.0)
    ctx = topics.Context(frame=LocalFrame())
    for t in topics.TOPICS:
        obj = getattr(bus, t.slot)
        values = None if obj is None else t.build(obj, 4000, ctx)
        if values is not None:
            field_struct(t.fields).pack(*values)


def test_a_written_log_reads_back_in_pyulog(tmp_path):
    path = str(tmp_path / "a.ulg")
    w = ULogWriter(path, 1000, {"sys_name": "fcuemu", "ver_sw_release": 0x010F00FF}, {"MPC_XY_VEL_MAX": 12.0,
                                                                                       "NAV_DLL_ACT": 2})
    fields = (("uint64_t", "timestamp", 1), ("float", "q", 4), ("bool", "valid", 1))
    (mid,) = w.add_topics([("vehicle_attitude", fields)])
    st = field_struct(fields)
    for k in range(3000):  # past a chunk: the writer thread's hand-off keeps the order
        w.data(mid, st.pack(1000 + 4000 * k, math.cos(k * 1e-3), 0.0, 0.0, math.sin(k * 1e-3), True))
    w.log_string(4, 5000, "a warning")
    w.param("MPC_XY_VEL_MAX", 10.0)
    assert w.close() is None
    log = ULog(path)
    d = log.get_dataset("vehicle_attitude").data
    assert len(d["timestamp"]) == 3000 and d["timestamp"][-1] == 1000 + 4000 * 2999
    assert d["q[3]"][1000] == pytest.approx(math.sin(1.0), rel=1e-6)
    assert log.msg_info_dict["sys_name"] == "fcuemu" and log.msg_info_dict["ver_sw_release"] == 0x010F00FF
    assert log.initial_parameters == {"MPC_XY_VEL_MAX": 12.0, "NAV_DLL_ACT": 2}
    assert [(c[1], c[2]) for c in log.changed_parameters] == [("MPC_XY_VEL_MAX", 10.0)]
    assert [(m.log_level_str(), m.message) for m in log.logged_messages] == [("WARNING", "a warning")]


@pytest.mark.parametrize("mode,files", [(-1, 0), (0, 2), (1, 2), (2, 1)])
def test_sdlog_mode_chooses_when_logs_are_written(tmp_path, mode, files):
    """Two armed flights: -1 none; 0 one per flight; 1 from boot to the first disarm, then per flight; 2 one."""
    from fcuemu.fcu.estimator.geo import LocalFrame
    from fcuemu.fcu.logger.logger import Logger, log_files
    from fcuemu.fcu.params import ParamRegistry
    from fcuemu.fcu.topics import Bus, VehicleStatus

    params = ParamRegistry()
    params.set("SDLOG_MODE", mode)
    bus = Bus()
    clock = iter(range(10_000, 10_000_000, 1000))
    logger = Logger(bus, params, LocalFrame(), str(tmp_path), sysid=1, info={"sys_name": "t"},
                    wall_utc_s=lambda: float(next(clock)))
    t = 0
    for armed in [False] * 5 + [True] * 5 + [False] * 5 + [True] * 5 + [False] * 5:
        t += 4000
        bus.vehicle_status = VehicleStatus(time_us=t, armed=armed)
        logger.task(t)
    logger.stop()
    found = log_files(str(tmp_path))
    assert len(found) == files
    for path in found:
        assert ULog(path).get_dataset("vehicle_status")
