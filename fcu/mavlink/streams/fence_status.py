"""FENCE_STATUS: the geofence monitor's state (no breach while nothing is set up)."""

from ..dialect import mavlink as m
from . import builder

MSG = "FENCE_STATUS"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    st = v.bus.geofence_status
    if not st.breached:
        kind = m.FENCE_BREACH_NONE
    elif st.max_alt_triggered:
        kind = m.FENCE_BREACH_MAXALT
    else:
        kind = m.FENCE_BREACH_BOUNDARY
    return (1 if st.breached else 0, min(st.breach_count, 65535), kind,
            (st.breach_time_us // 1000) & 0xFFFFFFFF, m.FENCE_MITIGATE_NONE)


CLASS = m.MAVLink_fence_status_message
build = builder(fields, CLASS)
