"""How the clients wait on the link: subscriptions, predicates over the state, request and answer.

Everything received updates the vehicles' state under the link's condition variable and is
offered to the subscriptions (messages of some types, from one system if given, queued for a
protocol client). `wait_for` blocks on that condition until a predicate holds; `ask` runs a
request/answer exchange with retries over a subscription; `collect_texts` gathers the
STATUSTEXTs a vehicle sends meanwhile (PX4 explains a refusal that way); `check_alive` raises
VehicleLost once the target's heartbeats stop.
"""

from __future__ import annotations

import queue
import threading
import time

from .errors import LinkError, VehicleLost

VEHICLE_LOST_S = 5.0  # no heartbeat for this long: the vehicle is gone


class Subscription:
    """Messages of some types (from one system, if given), queued for a protocol client."""

    def __init__(self, subscriptions: "Subscriptions", types, sysid: int | None):
        self.subscriptions = subscriptions
        self.types = frozenset(types) if types else None
        self.sysid = sysid
        self.q: "queue.Queue" = queue.Queue()

    def matches(self, msg) -> bool:
        return (self.types is None or msg.get_type() in self.types) and \
            (self.sysid is None or msg.get_srcSystem() == self.sysid)

    def get(self, timeout: float):
        """The next message, or None after `timeout` seconds."""
        try:
            return self.q.get(timeout=max(0.0, timeout))
        except queue.Empty:
            return None

    def close(self) -> None:
        self.subscriptions.remove(self)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class Subscriptions:
    """A link's open subscriptions, guarded by its condition variable."""

    def __init__(self, cond: threading.Condition):
        self.cond = cond
        self._subs: list[Subscription] = []

    def add(self, types=None, sysid: int | None = None) -> Subscription:
        s = Subscription(self, types, sysid)
        with self.cond:
            self._subs.append(s)
        return s

    def remove(self, s: Subscription) -> None:
        with self.cond:
            if s in self._subs:
                self._subs.remove(s)

    def offer(self, msg) -> None:
        """Queue `msg` for every subscription it matches (called with the condition held)."""
        for s in self._subs:
            if s.matches(msg):
                s.q.put(msg)


def wait_for(link, predicate, timeout: float, check_alive: bool = True, min_interval_s: float = 0.0):
    """Block until predicate() is truthy (evaluated under the lock) or `timeout` passes.
    Returns the predicate's value (falsy on timeout). Raises VehicleLost / LinkError.
    `min_interval_s` spaces evaluations of a costly predicate (telemetry may come at 100s of Hz)."""
    deadline = time.monotonic() + timeout
    cond = link.cond
    with cond:
        while True:
            v = predicate()
            if v:
                return v
            if link.error:
                raise LinkError(link.error)
            if check_alive:
                link.check_alive()
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return v
            if min_interval_s > 0:
                # sleep without the lock, so the receiver keeps going, then wait for news
                cond.release()
                try:
                    time.sleep(min(min_interval_s, remaining))
                finally:
                    cond.acquire()
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    continue
            cond.wait(min(remaining, 0.5))


def ask(link, sub: Subscription, send, accept, tries: int, per_try_s: float, on_silence=None):
    """Request and answer with retries, as every MAVLink micro-protocol does it: `send()`, then
    hand each message `sub` delivers to `accept`, whose first non-None result is the answer; after
    `per_try_s` without one, send again, `tries` times in all. `on_silence()`, called after each
    unanswered try, may return True to stop early. None when nothing answered; a lost link
    raises (check_alive); `accept` raises for a refusal."""
    for _ in range(tries):
        send()
        deadline = time.monotonic() + per_try_s
        while True:
            m = sub.get(deadline - time.monotonic())
            if m is None:
                link.check_alive()
                break
            result = accept(m)
            if result is not None:
                return result
        if on_silence is not None and on_silence():
            break
    return None


def collect_texts(link, sysid: int | None = None):
    """(list, stop): the STATUSTEXTs (StatusText) vehicle `sysid` (default: the target) sends
    from now until `stop()` is called, in order; PX4 explains a refusal that way."""
    sysid = link.target if sysid is None else sysid
    texts: list = []
    lock = threading.Lock()

    def on_text(src, st):
        if src == sysid:
            with lock:
                texts.append(st)

    link.text_listeners.append(on_text)
    return texts, lambda: link.text_listeners.remove(on_text)


def check_alive(link) -> None:
    v = link.vehicles.get(link.target) if link.target is not None else None
    if v is not None and v.last_heartbeat_t is not None:
        age = time.monotonic() - v.last_heartbeat_t
        if age > VEHICLE_LOST_S:
            raise VehicleLost(f"vehicle {link.target} lost: no heartbeat for {age:.1f} s")
