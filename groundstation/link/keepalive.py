"""What the ground station sends on its own: heartbeats, the discovery request, TIMESYNC probes.

Heartbeats go at 1 Hz of the vehicle's clock (faster for a sped-up simulated vehicle, so its
data-link-loss failsafe still hears its GCS in time). While no vehicle is heard, each one
comes with a broadcast MAV_CMD_REQUEST_MESSAGE for HEARTBEAT, so discovery takes a round trip
instead of up to a heartbeat period. TIMESYNC probes (1 Hz wall; faster while `gcs link`
measures) give the round-trip time. The receiver thread runs them: `due`, then `run_due`.
"""

from __future__ import annotations

import time

from pymavlink.dialects.v20 import common as mavlink

from .errors import LinkError

TIMESYNC_PERIOD_S = 1.0
HEARTBEAT_MIN_PERIOD_S = 0.1


class KeepAlive:
    def __init__(self, link):
        self.link = link
        self.heartbeats_enabled = True
        self.timesync_period_s = TIMESYNC_PERIOD_S
        self._next_hb = 0.0
        self._next_ts = time.monotonic() + 0.05

    def due(self, now: float) -> float:
        """When the next timer is due (monotonic time)."""
        return min(self._next_hb if self.heartbeats_enabled else now + 3600, self._next_ts)

    def run_due(self, now: float) -> None:
        link = self.link
        try:
            if self.heartbeats_enabled and now >= self._next_hb:
                self._next_hb = now + self.heartbeat_period()
                self.send_heartbeat()
                if not link.vehicles:
                    # Ask whoever listens for a HEARTBEAT now (MAV_CMD_REQUEST_MESSAGE, broadcast), so
                    # discovery takes a round trip instead of up to a heartbeat period.
                    self._next_hb = now + min(0.25, self.heartbeat_period())
                    link.send(mavlink.MAVLink_command_long_message(
                        0, 0, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, float(mavlink.MAVLINK_MSG_ID_HEARTBEAT),
                        0, 0, 0, 0, 0, 0))
            if now >= self._next_ts:
                self._next_ts = now + self.timesync_period_s
                if link.target is not None:
                    self.send_timesync()
        except LinkError:
            pass

    def timesync_now(self) -> None:
        """A TIMESYNC at once (e.g. for a new target: status shows the round trip without waiting)."""
        self._next_ts = 0.0
        self.link.wake()

    def heartbeat_period(self) -> float:
        r = self.link.stats.clock.rate
        if r is None or r <= 1.0:
            return 1.0
        return max(HEARTBEAT_MIN_PERIOD_S, 1.0 / r)

    def send_heartbeat(self) -> None:
        self.link.send(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                                         mavlink.MAV_STATE_ACTIVE, 3))

    def send_timesync(self) -> None:
        ts1 = time.monotonic_ns()
        self.link.stats.rtt.sent(ts1, time.monotonic())
        self.link.send(mavlink.MAVLink_timesync_message(0, ts1))
