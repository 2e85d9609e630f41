"""`gcs arm`, `disarm`, `takeoff`, `land`, `rtl`, `hold`, `mode`, `goto`: flight commands."""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from ..protocols import modes
from ..protocols.params import ParamError
from ..session import EXIT_USAGE, NAN, GcsError, Session, _await, _expect_ok, _set_mode


def cmd_arm(s: Session, a) -> dict:
    force = 21196.0 if a.force else 0.0
    res = s.cmd.long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, force)
    _expect_ok("arm", res)
    _await(s, lambda sn: sn.get("armed") is True, a.timeout, "armed state")
    s.out.line("armed")
    return {"armed": True, "ack": res.to_dict()}


def cmd_disarm(s: Session, a) -> dict:
    res = s.cmd.long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, 21196.0 if a.force else 0.0)
    _expect_ok("disarm", res)
    _await(s, lambda sn: sn.get("armed") is False, a.timeout, "disarmed state")
    s.out.line("disarmed")
    return {"armed": False, "ack": res.to_dict()}


def cmd_takeoff(s: Session, a) -> dict:
    p7 = NAN
    target_rel = a.alt
    if a.alt is not None:
        home = s.home()
        p7 = home[2] + a.alt
    before = s.snap()
    res = s.cmd.long(mavlink.MAV_CMD_NAV_TAKEOFF, NAN, NAN, NAN, NAN, NAN, NAN, p7)
    _expect_ok("takeoff", res)
    if before.get("in_air"):
        s.out.line("takeoff accepted (already in the air)")
        return {"ack": res.to_dict(), "in_air": True}
    snap = _await(s, lambda sn: sn.get("mode") == "AUTO.TAKEOFF" or sn.get("landed_state") in ("TAKEOFF", "IN_AIR"),
                  a.timeout, "takeoff")
    doc = {"ack": res.to_dict(), "mode": snap.get("mode")}
    if a.wait:
        if target_rel is None:
            try:
                target_rel = float(s.params.read("MIS_TAKEOFF_ALT").value)
            except ParamError:
                target_rel = None
        tol = 0.5

        def done(sn):
            if sn.get("mode") == "AUTO.TAKEOFF" or sn.get("alt") is None:
                return False
            return target_rel is None or sn["alt"] >= target_rel - tol

        snap = _await(s, done, a.wait_timeout, f"takeoff altitude {target_rel} m")
        doc.update(mode=snap.get("mode"), alt=snap.get("alt"))
        s.out.line(f"took off: {snap.get('alt'):.1f} m above home, {snap.get('mode')}")
    else:
        s.out.line(f"taking off ({snap.get('mode')})" + (f" to {a.alt:g} m above home" if a.alt is not None else ""))
    return doc


def _landing_wait(s: Session, a, doc: dict) -> dict:
    if a.wait:
        snap = _await(s, lambda sn: sn.get("landed") is True and (sn.get("armed") is False or not a.disarmed),
                      a.wait_timeout, "landed" + (" and disarmed" if a.disarmed else ""))
        doc.update(landed=True, armed=snap.get("armed"))
        s.out.line("landed" + (", disarmed" if snap.get("armed") is False else ""))
    return doc


def cmd_land(s: Session, a) -> dict:
    res = s.cmd.long(mavlink.MAV_CMD_NAV_LAND)
    _expect_ok("land", res)
    snap = _await(s, lambda sn: (sn.get("mode") == "AUTO.LAND" or sn.get("landed_state") == "LANDING"
                                 or sn.get("landed")), a.timeout, "landing")
    s.out.line(f"landing ({snap.get('mode')})")
    return _landing_wait(s, a, {"ack": res.to_dict(), "mode": snap.get("mode")})


def cmd_rtl(s: Session, a) -> dict:
    res = s.cmd.long(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    if res.result == mavlink.MAV_RESULT_UNSUPPORTED:  # some autopilots only know the mode
        return _set_mode(s, "AUTO.RTL", a.timeout)
    _expect_ok("rtl", res)
    snap = _await(s, lambda sn: sn.get("mode") == "AUTO.RTL" or sn.get("landed"), a.timeout, "mode AUTO.RTL")
    s.out.line(f"returning to launch ({snap.get('mode')})")
    return _landing_wait(s, a, {"ack": res.to_dict(), "mode": snap.get("mode")})


def cmd_hold(s: Session, a) -> dict:
    return _set_mode(s, "AUTO.LOITER", a.timeout)


def cmd_mode(s: Session, a) -> dict:
    try:
        name = modes.normalize(a.name)
    except modes.UnknownMode as e:
        raise GcsError(EXIT_USAGE, str(e)) from None
    return _set_mode(s, name, a.timeout)


def cmd_goto(s: Session, a) -> dict:
    if a.ned is not None:
        n, e, d = a.ned
        home = s.home()
        lat, lon = _offset(home[0], home[1], n, e)
        alt, frame, alt_desc = -d, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, f"{-d:g} m above home"
    else:
        if a.coords is None or len(a.coords) != 3:
            raise GcsError(EXIT_USAGE, "goto needs LAT LON ALT, or --ned N E D")
        lat, lon, alt = a.coords
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise GcsError(EXIT_USAGE, f"goto: {lat}, {lon} is not a latitude, longitude")
        frame = mavlink.MAV_FRAME_GLOBAL_INT if a.amsl else mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        alt_desc = f"{alt:g} m " + ("AMSL" if a.amsl else "above home")
    yaw = math.radians(a.yaw) if a.yaw is not None else NAN
    speed = a.speed if a.speed is not None else -1.0
    res = s.cmd.int(mavlink.MAV_CMD_DO_REPOSITION, frame, speed, float(mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE),
                    NAN, yaw, int(round(lat * 1e7)), int(round(lon * 1e7)), float(alt))
    _expect_ok("goto", res)
    amsl = frame == mavlink.MAV_FRAME_GLOBAL_INT
    doc = {"ack": res.to_dict(),
           "target": {"lat": lat, "lon": lon, "alt": alt, "alt_frame": "amsl" if amsl else "relative"}}
    if a.wait:
        def arrived(sn):
            if "lat" not in sn:
                return False
            from ..link.state import distance_m

            dz = (sn["alt_amsl"] if frame == mavlink.MAV_FRAME_GLOBAL_INT else sn["alt"]) - alt
            return distance_m(sn["lat"], sn["lon"], lat, lon) <= a.radius and abs(dz) <= max(0.5, a.radius / 2)

        snap = _await(s, arrived, a.wait_timeout, f"position {lat:.7f}, {lon:.7f}")
        doc["arrived"] = True
        doc["position"] = {k: snap.get(k) for k in ("lat", "lon", "alt", "alt_amsl")}
        s.out.line(f"arrived at {lat:.7f}, {lon:.7f}, {alt_desc}")
    else:
        s.out.line(f"going to {lat:.7f}, {lon:.7f}, {alt_desc}")
    return doc


def _offset(lat, lon, n, e):
    from ..link.state import offset_latlon

    return offset_latlon(lat, lon, n, e)
