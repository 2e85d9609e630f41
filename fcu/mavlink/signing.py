"""MAVLink 2 message signing, vehicle side: one secret key for every GCS / API link.

What signing does: every frame carries a 48-bit timestamp and a truncated SHA-256 of
(key, frame); a receiver with the key knows the frame came from someone who has the key,
was not altered, and is not a replay (its timestamp must be newer than the last one seen
from that link id / system / component). What it does NOT do: encrypt. Anyone on the
link can still read every frame, telemetry and commands alike.

pymavlink does all of it (`MAVLink.signing`: signing outgoing frames, checking incoming
ones, replay rejection by timestamp); this module only decides the policy and keeps the
key:
- A key arrives from `--signing-key` (64 hex digits, or a passphrase whose SHA-256 is the
  key, as MAVProxy's `signing setup`), or from SETUP_SIGNING on a *trusted* link (serial
  links, or any link whose spec says `trusted`); SETUP_SIGNING elsewhere is refused. An
  all-zero key with timestamp 0 turns signing off. On a trusted link SETUP_SIGNING is
  accepted even unsigned, so a lost key can be replaced over a cable.
- With a key, every link (except one whose spec says `signing=off`) signs what it sends
  and accepts only frames signed with the key, except HEARTBEAT and RADIO_STATUS, which
  may come unsigned (a radio cannot sign; a viewer without the key still shows up). A frame
  with a bad signature (wrong key, or an old timestamp: a replay) is rejected whatever its
  type. Rejections are counted per link (pymavlink's counters) and reported in a STATUSTEXT
  at most every few seconds.
- The key and the newest timestamp are kept in a JSON file (`--signing-file`, default next
  to `--params`), written atomically (temporary file + rename, mode 0600) on every change
  of key and every few seconds while signing, so a restart keeps the key and does not
  accept frames older than those it had seen (MAVLink accepts a new stream up to one
  minute older than its own timestamp). The vehicle's timestamp starts at the newest of the
  persisted value and the host's clock (a real autopilot uses GPS time; the simulated,
  deterministic vehicle clock would lag a ground station's real one by more than the minute
  MAVLink tolerates), rises to the newest timestamp received (pymavlink), and by one per
  frame sent. It never goes back.
"""

from __future__ import annotations

import json
import os
import sys
import time
import types

from fcuemu.iolib.argtypes import InputError
from fcuemu.iolib.files import atomic_write
from fcuemu.iolib.signing import KEY_LEN, check_signature_keeping_streams, fingerprint, timestamp_now
from fcuemu.iolib.signing import key_from_text as shared_key_from_text

from .dialect import mavlink as m

ALLOWED_UNSIGNED = frozenset({m.MAVLINK_MSG_ID_HEARTBEAT, m.MAVLINK_MSG_ID_RADIO_STATUS})
SAVE_PERIOD_S = 5.0
REPORT_PERIOD_S = 5.0


class SigningError(InputError):
    pass


def key_from_text(text: str) -> bytes:
    """64 hex digits -> those 32 bytes; anything else is a passphrase -> SHA-256(passphrase)."""
    return shared_key_from_text(text, SigningError)


class _Link:
    __slots__ = ("ep", "link_id", "trusted", "required", "badsig_seen", "reported_reject")

    def __init__(self, ep, link_id: int, trusted: bool, required: bool):
        self.ep, self.link_id, self.trusted, self.required = ep, link_id, trusted, required
        self.badsig_seen = 0
        self.reported_reject = 0


class VehicleSigning:
    def __init__(self, path: str | None = None, key_text: str | None = None, log=None):
        self.path = path
        self.key: bytes | None = None
        self.timestamp = 0
        self.links: list[_Link] = []
        self._by_ep: dict = {}
        self._saved_wall = 0.0
        self._report_wall = -REPORT_PERIOD_S
        self._log = log or (lambda text: print(f"fcu: {text}", file=sys.stderr, flush=True))
        if path and os.path.exists(path):
            self._load(path)
        if key_text:
            key = key_from_text(key_text)
            if key != self.key:
                self.key = key
                self.save()

    # -- persistence --------------------------------------------------------------------
    def _load(self, path: str) -> None:
        try:
            with open(path, encoding="utf-8") as f:
                doc = json.load(f)
            key = doc.get("key")
            self.key = bytes.fromhex(key) if key else None
            if self.key is not None and len(self.key) != KEY_LEN:
                raise ValueError(f"key of {len(self.key)} bytes")
            self.timestamp = int(doc.get("timestamp", 0))
        except (OSError, ValueError, AttributeError, TypeError) as e:
            raise SigningError(f"signing file {path}: {e}") from None

    def save(self) -> None:
        """Key and newest timestamp, atomically; no file given: kept in memory only."""
        self.timestamp = self.current_timestamp()
        self._write(self.key, self.timestamp)

    def _write(self, key: bytes | None, timestamp: int) -> None:
        """OSError (a full disk) leaves the file as it was: the old key and timestamp, whole."""
        if not self.path:
            return
        atomic_write(self.path, json.dumps({"key": key.hex() if key else None, "timestamp": timestamp,
                                            "fingerprint": fingerprint(key) if key else None}), mode=0o600)
        self._saved_wall = time.monotonic()

    # -- links ---------------------------------------------------------------------------
    @property
    def active(self) -> bool:
        return self.key is not None

    def attach(self, ep, link_id: int, trusted: bool, required: bool = True) -> None:
        lk = _Link(ep, link_id & 0xFF, trusted, required)
        self.links.append(lk)
        self._by_ep[ep] = lk
        self._apply(lk)

    def trusted(self, ep) -> bool:
        lk = self._by_ep.get(ep)
        return lk is not None and lk.trusted

    def signed_here(self, ep) -> bool:
        lk = self._by_ep.get(ep)
        return lk is not None and self.key is not None and lk.required

    def _apply(self, lk: _Link) -> None:
        s = lk.ep.mav.signing
        if self.key is None or not lk.required:
            s.secret_key = None
            s.sign_outgoing = False
            s.allow_unsigned_callback = None
            return
        s.secret_key = self.key
        s.sign_outgoing = True
        s.link_id = lk.link_id
        s.timestamp = max(s.timestamp, self.timestamp, timestamp_now())
        s.allow_unsigned_callback = self._callback(lk)
        lk.badsig_seen = s.badsig_count
        if "check_signature" not in vars(lk.ep.mav):
            lk.ep.mav.check_signature = types.MethodType(check_signature_keeping_streams, lk.ep.mav)

    @staticmethod
    def _callback(lk: _Link):
        def allow(mav, msg_id: int) -> bool:
            s = mav.signing
            if s.badsig_count != lk.badsig_seen:  # this frame's signature did not check: never let it in
                lk.badsig_seen = s.badsig_count
                return False
            if msg_id in ALLOWED_UNSIGNED:
                return True
            return lk.trusted and msg_id == m.MAVLINK_MSG_ID_SETUP_SIGNING

        return allow

    def current_timestamp(self) -> int:
        ts = self.timestamp
        for lk in self.links:
            if lk.ep.mav.signing.timestamp > ts:
                ts = lk.ep.mav.signing.timestamp
        return ts

    # -- changes -----------------------------------------------------------------------------
    def enable(self, key: bytes, initial_timestamp: int = 0) -> None:
        """The new key, stored first: OSError (the file cannot be written) changes nothing."""
        timestamp = max(self.current_timestamp(), int(initial_timestamp))
        self._write(bytes(key), timestamp)
        self.timestamp, self.key = timestamp, bytes(key)
        for lk in self.links:
            self._apply(lk)

    def disable(self) -> None:
        timestamp = self.current_timestamp()
        self._write(None, timestamp)
        self.timestamp, self.key = timestamp, None
        for lk in self.links:
            self._apply(lk)

    def setup_message(self, ep, msg) -> tuple[bool, str]:
        """SETUP_SIGNING from `ep`: (applied, text for the ground)."""
        lk = self._by_ep.get(ep)
        name = ep.name
        if lk is None or not lk.trusted:
            return False, (f"SETUP_SIGNING refused on link {name}: not a trusted link "
                           "(serial, or a link spec with 'trusted')")
        key = bytes(msg.secret_key)
        try:
            if not any(key) and msg.initial_timestamp == 0:
                self.disable()
                return True, f"MAVLink signing disabled (from link {name})"
            if len(key) != KEY_LEN:
                return False, "SETUP_SIGNING refused: the key must be 32 bytes"
            self.enable(key, msg.initial_timestamp)
        except OSError as e:
            return False, f"SETUP_SIGNING refused: cannot save the signing state to {self.path}: {e.strerror or e}"
        where = f"saved to {self.path}" if self.path else "not persisted (no --params / --signing-file)"
        return True, f"MAVLink signing enabled, key {fingerprint(key)}, {where}"

    # -- periodic ---------------------------------------------------------------------------------
    def tick(self, now: float) -> list[str]:
        """Wall-clock duties: one timestamp for every link, persisted now and then; rejection reports."""
        if self.key is None:
            return []
        ts = self.current_timestamp()
        for lk in self.links:
            s = lk.ep.mav.signing
            if s.secret_key is not None and s.timestamp < ts:
                s.timestamp = ts
        self.timestamp = ts
        if self.path and now - self._saved_wall >= SAVE_PERIOD_S:
            try:
                self.save()
            except OSError as e:
                self._log(f"cannot save the signing state to {self.path}: {e}")
                self._saved_wall = now
        texts = []
        if now - self._report_wall >= REPORT_PERIOD_S:
            for lk in self.links:
                s = lk.ep.mav.signing
                if s.reject_count != lk.reported_reject:
                    texts.append(f"MAVLink link {lk.ep.name}: {s.reject_count - lk.reported_reject} unsigned or "
                                 f"badly signed frames rejected ({s.reject_count} in total)")
                    lk.reported_reject = s.reject_count
            if texts:
                self._report_wall = now
        return texts

    def stats(self, ep) -> dict:
        s = ep.mav.signing
        lk = self._by_ep.get(ep)
        return {"signing": bool(lk and self.key is not None and lk.required), "trusted": bool(lk and lk.trusted),
                "signed_ok": s.goodsig_count, "bad_signature": s.badsig_count, "unsigned_accepted": s.unsigned_count,
                "rejected": s.reject_count}

    def close(self) -> None:
        if self.key is not None or self.timestamp:
            try:
                self.save()
            except OSError as e:
                self._log(f"cannot save the signing state to {self.path}: {e}")
