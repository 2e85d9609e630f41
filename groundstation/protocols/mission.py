"""The mission protocol, client side (upload, download, clear, set current), with retries.

Upload: MISSION_COUNT -> the vehicle asks for each item (MISSION_REQUEST_INT, or the
older MISSION_REQUEST) -> we answer with MISSION_ITEM_INT -> MISSION_ACK ends it. If
the vehicle goes quiet we repeat what we sent last (the COUNT before the first request,
else the last item), up to `retries` times per step.
Download: MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT per seq (each
retried) -> MISSION_ITEM_INT -> we send MISSION_ACK ACCEPTED.
Clear: MISSION_CLEAR_ALL -> MISSION_ACK. Set current: MISSION_SET_CURRENT -> MISSION_CURRENT.
"""

from __future__ import annotations

import time

from pymavlink.dialects.v20 import common as mavlink

from ..files.planfile import MissionItem
from ..link.connection import Link

MISSION_RESULT_NAMES = {k: v.name.replace("MAV_MISSION_", "") for k, v in mavlink.enums["MAV_MISSION_RESULT"].items()
                        if not v.name.endswith("ENUM_END")}
ACCEPTED = mavlink.MAV_MISSION_ACCEPTED


class MissionError(RuntimeError):
    def __init__(self, message: str, result: int | None = None, reason: str | None = None, timeout: bool = False):
        text = message
        if result is not None:
            text += f" ({MISSION_RESULT_NAMES.get(result, result)})"
        if reason:
            text += f": {reason}"
        super().__init__(text)
        self.result = result
        self.result_name = MISSION_RESULT_NAMES.get(result, str(result)) if result is not None else None
        self.reason = reason
        self.timeout = timeout


class MissionClient:
    def __init__(self, link: Link, per_try_s: float = 1.0, retries: int = 5):
        self.link = link
        self.per_try_s = per_try_s
        self.retries = retries
        self.stats = {"retries": 0}

    def _target(self):
        v = self.link.vehicle
        return v.sysid, v.compid

    def _count_retry(self) -> bool:
        self.stats["retries"] += 1
        return False  # keep trying

    @staticmethod
    def _for_us(m, link) -> bool:
        return getattr(m, "target_system", 0) in (0, link.source_system)

    # -- upload --------------------------------------------------------------------------
    def upload(self, items: list, mission_type: int = 0, progress=None) -> dict:
        link = self.link
        ts, tc = self._target()
        n = len(items)
        if n == 0:
            self.clear(mission_type)
            return {"count": 0, "retries": 0}
        texts, stop_texts = link.collect_texts()
        t0 = time.monotonic()
        retries = 0
        try:
            with link.subscribe({"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"}, ts) as sub:
                last_sent = mavlink.MAVLink_mission_count_message(ts, tc, n, mission_type)
                link.send(last_sent)
                misses = 0
                sent_items = set()
                while True:
                    m = sub.get(self.per_try_s)
                    if m is None:
                        link.check_alive()
                        misses += 1
                        if misses > self.retries:
                            what = "the first item request" if not sent_items else "the next request or the ACK"
                            raise MissionError(f"mission upload timed out waiting for {what}",
                                               reason=_reason(texts), timeout=True)
                        retries += 1
                        link.send(last_sent)
                        continue
                    if not self._for_us(m, link) or getattr(m, "mission_type", 0) != mission_type:
                        continue
                    if m.get_type() == "MISSION_ACK":
                        if m.type == ACCEPTED:
                            if len(sent_items) < n:
                                # Accepted before every item was asked for: an ACK of an earlier upload?
                                continue
                            break
                        link.wait_for(lambda: bool(texts), 0.3)
                        raise MissionError("mission upload refused", m.type, _reason(texts))
                    seq = m.seq
                    if not 0 <= seq < n:
                        continue
                    misses = 0
                    it: MissionItem = items[seq]
                    x, y = it.wire_xy()
                    last_sent = mavlink.MAVLink_mission_item_int_message(
                        ts, tc, seq, it.frame, it.command, 1 if seq == 0 else 0, 1 if it.autocontinue else 0,
                        it.param1, it.param2, it.param3, it.param4, x, y, it.z, mission_type)
                    link.send(last_sent)
                    if seq not in sent_items:
                        sent_items.add(seq)
                        if progress:
                            progress(len(sent_items), n)
        finally:
            stop_texts()
        self.stats["retries"] += retries
        return {"count": n, "retries": retries, "elapsed_s": round(time.monotonic() - t0, 3)}

    # -- download ------------------------------------------------------------------------
    def download(self, mission_type: int = 0, progress=None) -> list:
        link = self.link
        ts, tc = self._target()
        texts, stop_texts = link.collect_texts()
        try:
            with link.subscribe({"MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"}, ts) as sub:
                def count_of(m):
                    if not self._for_us(m, link) or getattr(m, "mission_type", 0) != mission_type:
                        return None
                    if m.get_type() == "MISSION_COUNT":
                        return m.count
                    if m.get_type() == "MISSION_ACK" and m.type != ACCEPTED:
                        raise MissionError("mission download refused", m.type, _reason(texts))
                    return None

                count = link.ask(sub, lambda: link.send(mavlink.MAVLink_mission_request_list_message(ts, tc, mission_type)),
                                 count_of, self.retries + 1, self.per_try_s, self._count_retry)
                if count is None:
                    raise MissionError("mission download: no MISSION_COUNT", reason=_reason(texts), timeout=True)
                items: list = [None] * count
                for seq in range(count):
                    def item_of(m):
                        if not self._for_us(m, link) or getattr(m, "mission_type", 0) != mission_type:
                            return None
                        t = m.get_type()
                        if t == "MISSION_ACK" and m.type != ACCEPTED:
                            raise MissionError(f"mission download refused at item {seq}", m.type, _reason(texts))
                        if t in ("MISSION_ITEM_INT", "MISSION_ITEM") and m.seq == seq:
                            return MissionItem.from_wire(m.frame, m.command, m.param1, m.param2, m.param3,
                                                         m.param4, m.x, m.y, m.z, m.autocontinue, m.current,
                                                         is_int=(t == "MISSION_ITEM_INT"))
                        return None

                    got = link.ask(sub, lambda: link.send(
                        mavlink.MAVLink_mission_request_int_message(ts, tc, seq, mission_type)),
                        item_of, self.retries + 1, self.per_try_s, self._count_retry)
                    if got is None:
                        raise MissionError(f"mission download timed out at item {seq} of {count}", timeout=True)
                    items[seq] = got
                    if progress:
                        progress(seq + 1, count)
                link.send(mavlink.MAVLink_mission_ack_message(ts, tc, ACCEPTED, mission_type))
        finally:
            stop_texts()
        return items

    # -- clear / current -----------------------------------------------------------------------
    def clear(self, mission_type: int = 0) -> None:
        link = self.link
        ts, tc = self._target()
        texts, stop_texts = link.collect_texts()
        try:
            def accepted(m):
                if not self._for_us(m, link) or getattr(m, "mission_type", 0) != mission_type:
                    return None
                if m.type == ACCEPTED:
                    return True
                link.wait_for(lambda: bool(texts), 0.3)
                raise MissionError("mission clear refused", m.type, _reason(texts))

            with link.subscribe({"MISSION_ACK"}, ts) as sub:
                if link.ask(sub, lambda: link.send(mavlink.MAVLink_mission_clear_all_message(ts, tc, mission_type)),
                            accepted, self.retries + 1, self.per_try_s):
                    return
        finally:
            stop_texts()
        raise MissionError("mission clear: no MISSION_ACK", timeout=True)

    def set_current(self, seq: int) -> int:
        link = self.link
        ts, tc = self._target()
        with link.subscribe({"MISSION_CURRENT"}, ts) as sub:
            if link.ask(sub, lambda: link.send(mavlink.MAVLink_mission_set_current_message(ts, tc, seq)),
                        lambda m: True if m.seq == seq else None, self.retries + 1, self.per_try_s):
                return seq
        raise MissionError(f"mission set current {seq}: MISSION_CURRENT never showed it", timeout=True)


def _reason(texts) -> str | None:
    if not texts:
        return None
    worst = min(t.severity for t in texts)
    return [t.text for t in texts if t.severity == worst][-1]
