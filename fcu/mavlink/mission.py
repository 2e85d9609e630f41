"""The MAVLink mission protocol, vehicle side (PX4's MavlinkMissionManager behaviour), on fcu.mission.store.

Upload (client -> vehicle): MISSION_COUNT -> we request every item with MISSION_REQUEST_INT
(lowest missing seq first) -> MISSION_ITEM_INT (a MISSION_ITEM is accepted too) -> MISSION_ACK.
- Each item is validated on arrival; a bad one ends the transfer with the matching
  MAV_MISSION_RESULT and a STATUSTEXT; the stored mission is replaced only when the whole
  list arrived and validated, so a failed upload leaves it unchanged.
- A request that goes unanswered is sent again every RETRY_S; the transfer is abandoned
  (MISSION_ACK OPERATION_CANCELLED, STATUSTEXT) after TIMEOUT_S without a useful item.
  Both timers are wall-clock: they are about the link (a lost datagram), not the vehicle,
  and must keep working when the vehicle is paused or runs at 20x.
- Duplicates are ignored; an item nobody asked for yet (out of order) is kept, so it need
  not be requested again; a new MISSION_COUNT from the same client restarts the transfer;
  one from another client while a transfer runs is refused (MAV_MISSION_DENIED).
- A repeat of the last item after the final ACK (the ACK got lost) is answered with the ACK again.

Download (vehicle -> client): MISSION_REQUEST_LIST -> MISSION_COUNT; every MISSION_REQUEST_INT
is answered with that MISSION_ITEM_INT (MISSION_REQUEST with a float MISSION_ITEM, as PX4), in
any order, from a snapshot taken at the list request; the client's MISSION_ACK ends it.
Out-of-range requests get MAV_MISSION_INVALID_SEQUENCE.

Clear: MISSION_CLEAR_ALL -> MISSION_ACK. Set current: MISSION_SET_CURRENT -> MISSION_CURRENT.

Mission types, each with its own store and the same protocol: 0 the mission (fcu/mission/store.py,
flown by AUTO.MISSION), 1 the geofence (fcu/mission/fence.py, enforced by the commander), 2 rally
points (fcu/mission/rally.py, return mode's destinations). Only one upload runs at a time.
MISSION_CLEAR_ALL with MAV_MISSION_TYPE_ALL clears all three. Other types: MAV_MISSION_UNSUPPORTED.
"""

from __future__ import annotations

import math

from ..mission import fence, rally
from ..mission import store as st
from .dialect import mavlink as m

RETRY_S = 0.25  # PX4 MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT
TIMEOUT_S = 5.0  # PX4 MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT
ACK_MEMORY_S = 5.0
DOWNLOAD_MEMORY_S = 10.0

TYPE_MISSION, TYPE_FENCE, TYPE_RALLY, TYPE_ALL = 0, 1, 2, 255
TYPE_NAMES = {TYPE_MISSION: "Mission", TYPE_FENCE: "Geofence", TYPE_RALLY: "Rally point"}
_GLOBAL_INT_FRAMES = st.GLOBAL_FRAMES | st.RELATIVE_FRAMES

ACCEPTED = m.MAV_MISSION_ACCEPTED
ERROR = m.MAV_MISSION_ERROR
UNSUPPORTED = m.MAV_MISSION_UNSUPPORTED
NO_SPACE = m.MAV_MISSION_NO_SPACE
INVALID_SEQUENCE = m.MAV_MISSION_INVALID_SEQUENCE
DENIED = m.MAV_MISSION_DENIED
CANCELLED = m.MAV_MISSION_OPERATION_CANCELLED


def item_from_msg(msg) -> st.MissionItem:
    """A stored item from MISSION_ITEM_INT, or from a (float) MISSION_ITEM in a global frame (degrees -> degE7)."""
    x, y = msg.x, msg.y
    if msg.get_type() == "MISSION_ITEM":
        if msg.frame in _GLOBAL_INT_FRAMES:
            x, y = _deg_e7(x), _deg_e7(y)
        else:
            x, y = _int_or_zero(x), _int_or_zero(y)
    return st.MissionItem(msg.seq, msg.frame, msg.command, msg.param1, msg.param2, msg.param3, msg.param4,
                          int(x), int(y), msg.z, msg.autocontinue)


def _deg_e7(v: float) -> int:
    return int(round(v * 1e7)) if math.isfinite(v) else 2**31 - 1  # out of range: rejected by validation


def _int_or_zero(v: float) -> int:
    return int(round(v)) if math.isfinite(v) and abs(v) < 2**31 else 0


class _Upload:
    __slots__ = ("ep", "partner", "mission_type", "items", "missing", "requested", "last_progress", "last_request")

    def __init__(self, ep, partner, count: int, now: float, mission_type: int = TYPE_MISSION):
        self.ep = ep
        self.partner = partner
        self.mission_type = mission_type
        self.items: list = [None] * count
        self.missing = count
        self.requested = 0
        self.last_progress = now
        self.last_request = now

    def first_missing(self, start: int = 0) -> int:
        """Lowest seq not received yet (every seq below the one we requested has arrived)."""
        items = self.items
        for i in range(start, len(items)):
            if items[i] is None:
                return i
        return self.first_missing(0) if start else -1


def _max_items(mission_type: int) -> int:
    return {TYPE_MISSION: st.MAX_ITEMS, TYPE_FENCE: fence.MAX_ITEMS, TYPE_RALLY: rally.MAX_ITEMS}[mission_type]


# Checks of one item as it arrives (the whole list is checked again before it replaces the stored one).
_VALIDATE = {TYPE_MISSION: st.validate, TYPE_FENCE: fence.validate_item, TYPE_RALLY: rally.validate_item}


class MissionServer:
    """One per vehicle; `handle` takes the mission messages of every link, `tick` runs the retry timers."""

    MESSAGES = ("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_REQUEST_LIST",
                "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "MISSION_CLEAR_ALL",
                "MISSION_SET_CURRENT")

    def __init__(self, store: st.MissionStore, statustext, current_msg=None, fence_store=None, rally_store=None):
        self.store = store
        # mission type -> its store (items, replace(), clear()); fence and rally are optional
        self.stores = {TYPE_MISSION: store}
        if fence_store is not None:
            self.stores[TYPE_FENCE] = fence_store
        if rally_store is not None:
            self.stores[TYPE_RALLY] = rally_store
        self.statustext = statustext  # (severity, text) -> STATUSTEXT on every link
        self.current_msg = current_msg  # () -> MISSION_CURRENT (for MISSION_SET_CURRENT replies)
        self.upload: _Upload | None = None
        self._done: dict = {}  # partner -> (wall time, count, ack type, endpoint): re-ACK a repeated last item
        self._downloads: dict = {}  # (partner, mission_type) -> (wall time, items snapshot)
        self.stats = {"uploads": 0, "downloads": 0, "retries": 0, "duplicates": 0, "rejected": 0, "timeouts": 0}
        self._handlers = {
            "MISSION_COUNT": self._on_count, "MISSION_ITEM_INT": self._on_item, "MISSION_ITEM": self._on_item,
            "MISSION_REQUEST_LIST": self._on_request_list, "MISSION_REQUEST_INT": self._on_request,
            "MISSION_REQUEST": self._on_request, "MISSION_ACK": self._on_ack,
            "MISSION_CLEAR_ALL": self._on_clear, "MISSION_SET_CURRENT": self._on_set_current,
        }

    @property
    def active(self) -> bool:
        """True while a timer may need to fire (an upload is waiting for items)."""
        return self.upload is not None

    # -- plumbing -------------------------------------------------------------------
    def handle(self, ep, msg, now: float) -> None:
        self._handlers[msg.get_type()](ep, msg, (msg.get_srcSystem(), msg.get_srcComponent()), now)

    def _ack(self, ep, partner, result: int, mission_type: int) -> None:
        ep.send(m.MAVLink_mission_ack_message(partner[0], partner[1], result, mission_type))

    def _request(self, up: _Upload, seq: int, now: float) -> None:
        up.requested = seq
        up.last_request = now
        up.ep.send(m.MAVLink_mission_request_int_message(up.partner[0], up.partner[1], seq, up.mission_type))

    def _fail(self, up: _Upload, result: int, text: str) -> None:
        self.upload = None
        self.stats["rejected"] += 1
        self._ack(up.ep, up.partner, result, up.mission_type)
        self.statustext(4, f"{TYPE_NAMES[up.mission_type]} upload rejected: {text}")

    def tick(self, now: float) -> None:
        up = self.upload
        if up is not None:
            if now - up.last_progress > TIMEOUT_S:
                self.upload = None
                self.stats["timeouts"] += 1
                self._ack(up.ep, up.partner, CANCELLED, up.mission_type)
                what = TYPE_NAMES[up.mission_type]
                self.statustext(4, f"{what} upload timed out waiting for item {up.requested}; "
                                   f"{what.lower()} list unchanged")
            elif now - up.last_request >= RETRY_S:
                self.stats["retries"] += 1
                self._request(up, up.requested, now)
        if self._done or self._downloads:
            for k in [k for k, v in self._done.items() if now - v[0] > ACK_MEMORY_S]:
                del self._done[k]
            for k in [k for k, v in self._downloads.items() if now - v[0] > DOWNLOAD_MEMORY_S]:
                del self._downloads[k]

    # -- upload -----------------------------------------------------------------------
    def _on_count(self, ep, msg, partner, now) -> None:
        mt, n = msg.mission_type, msg.count
        store = self.stores.get(mt)
        if store is None:
            self._ack(ep, partner, UNSUPPORTED, mt)
            return
        up = self.upload
        if up is not None and (up.partner != partner or up.mission_type != mt) and now - up.last_progress <= TIMEOUT_S:
            self._ack(ep, partner, DENIED, mt)
            self.statustext(4, f"{TYPE_NAMES[mt]} upload refused: another upload is running")
            return
        self._done.pop(partner, None)
        limit = _max_items(mt)
        if n > limit:
            self.upload = None
            self._ack(ep, partner, NO_SPACE, mt)
            self.statustext(4, f"{TYPE_NAMES[mt]} upload refused: {n} items, at most {limit} fit")
            return
        if n == 0:
            self.upload = None
            store.clear()
            self._ack(ep, partner, ACCEPTED, mt)
            return
        self.upload = up = _Upload(ep, partner, n, now, mt)  # a new COUNT (also a repeated one) restarts
        self._request(up, 0, now)

    def _on_item(self, ep, msg, partner, now) -> None:
        mt = msg.mission_type
        up = self.upload
        if up is None or up.partner != partner or up.mission_type != mt:
            done = self._done.get(partner)
            if done is not None and msg.seq == done[1] - 1 and done[4] == mt:
                self._ack(ep, partner, done[2], mt)  # our final ACK was lost: say it again
            return
        seq = msg.seq
        if not 0 <= seq < len(up.items):
            self._fail(up, INVALID_SEQUENCE, f"item seq {seq} outside the announced {len(up.items)} items")
            return
        if up.items[seq] is not None:
            self.stats["duplicates"] += 1
            return
        item = item_from_msg(msg)
        try:
            _VALIDATE[mt](item)
        except st.MissionError as e:
            self._fail(up, e.code, str(e))
            return
        up.items[seq] = item
        up.missing -= 1
        up.last_progress = now
        up.ep = ep
        if up.missing == 0:
            self._finish_upload(up, now)
        elif seq == up.requested:
            self._request(up, up.first_missing(seq + 1), now)

    def _finish_upload(self, up: _Upload, now: float) -> None:
        self.upload = None
        mt = up.mission_type
        try:
            self.stores[mt].replace(up.items)
        except st.MissionError as e:
            self.stats["rejected"] += 1
            self._done[up.partner] = (now, len(up.items), e.code, up.ep, mt)
            self._ack(up.ep, up.partner, e.code, mt)
            self.statustext(4, f"{TYPE_NAMES[mt]} upload rejected: {e}")
            return
        self.stats["uploads"] += 1
        self._done[up.partner] = (now, len(up.items), ACCEPTED, up.ep, mt)
        self._ack(up.ep, up.partner, ACCEPTED, mt)

    # -- download ---------------------------------------------------------------------
    def _on_request_list(self, ep, msg, partner, now) -> None:
        mt = msg.mission_type
        store = self.stores.get(mt)
        if store is None:
            self._ack(ep, partner, UNSUPPORTED, mt)
            return
        items = store.items
        if items:
            self._downloads[(partner, mt)] = (now, items)
        ep.send(m.MAVLink_mission_count_message(partner[0], partner[1], len(items), mt))

    def _on_request(self, ep, msg, partner, now) -> None:
        mt = msg.mission_type
        store = self.stores.get(mt)
        if store is None:
            self._ack(ep, partner, UNSUPPORTED, mt)
            return
        snap = self._downloads.get((partner, mt))
        items = snap[1] if snap is not None else store.items
        seq = msg.seq
        if not 0 <= seq < len(items):
            self._ack(ep, partner, INVALID_SEQUENCE, mt)
            self.statustext(4, f"{TYPE_NAMES[mt]} download: item {seq} requested, the list has {len(items)}")
            return
        if snap is not None:
            self._downloads[(partner, mt)] = (now, items)
        it = items[seq]
        current = 1 if mt == TYPE_MISSION and seq == self.store.current else 0
        if msg.get_type() == "MISSION_REQUEST_INT":
            out = m.MAVLink_mission_item_int_message(partner[0], partner[1], seq, it.frame, it.command, current,
                                                     it.autocontinue, it.param1, it.param2, it.param3, it.param4,
                                                     it.x, it.y, it.z, mt)
        else:
            glob = it.frame in _GLOBAL_INT_FRAMES
            out = m.MAVLink_mission_item_message(partner[0], partner[1], seq, it.frame, it.command, current,
                                                 it.autocontinue, it.param1, it.param2, it.param3, it.param4,
                                                 it.x * 1e-7 if glob else float(it.x),
                                                 it.y * 1e-7 if glob else float(it.y), it.z, mt)
        ep.send(out)

    def _on_ack(self, ep, msg, partner, now) -> None:
        if self._downloads.pop((partner, msg.mission_type), None) is not None:
            self.stats["downloads"] += 1
        up = self.upload
        if up is not None and up.partner == partner and msg.mission_type == up.mission_type:
            # The client gave up (or cancelled) its upload.
            self.upload = None
            what = TYPE_NAMES[up.mission_type]
            self.statustext(6, f"{what} upload cancelled by the client; {what.lower()} list unchanged")

    # -- clear / set current --------------------------------------------------------------
    def _on_clear(self, ep, msg, partner, now) -> None:
        mt = msg.mission_type
        targets = list(self.stores) if mt == TYPE_ALL else [mt]
        if any(t not in self.stores for t in targets):
            self._ack(ep, partner, UNSUPPORTED, mt)
            return
        if self.upload is not None and self.upload.mission_type in targets:
            self.upload = None
        for t in targets:
            self.stores[t].clear()
        self._ack(ep, partner, ACCEPTED, mt)

    def _on_set_current(self, ep, msg, partner, now) -> None:
        try:
            self.store.set_current(msg.seq)
        except st.MissionError as e:
            self.statustext(4, f"Mission set current refused: {e}")
        if self.current_msg is not None:
            ep.send(self.current_msg())
