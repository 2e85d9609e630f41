"""MAVLink 2 signing on the link: pymavlink signs what we send and checks what arrives.

Frames with a bad signature (a wrong key, or a replayed timestamp) are dropped and counted;
unsigned ones are let in and counted (a radio's RADIO_STATUS is never signed). A probe watches
for frames signed with a candidate key without using it yet (`gcs signing setup` switches to
the new key once the vehicle signs with it). The target vehicle's frames are counted signed
and unsigned, which tells `gcs signing` what the vehicle does. The key itself comes from
files/keyfile.py.
"""

from __future__ import annotations

import types

from pymavlink.dialects.v20 import common as mavlink

from fcuemu.iolib.signing import check_signature_keeping_streams, fingerprint, timestamp_now


class LinkSigning:
    def __init__(self, mav, send_lock, cond, source_system: int):
        self.mav = mav
        self._send_lock = send_lock  # what we sign with changes between two frames sent, never within one
        self._cond = cond
        self._source_system = source_system
        self.key: bytes | None = None
        self.signed_from_vehicle = 0  # frames from the target with a good signature
        self.unsigned_from_vehicle = 0
        self._badsig_seen = 0
        self._probe = None  # a pymavlink codec holding a candidate key (gcs signing setup)
        self.probe_ok = False

    def set_key(self, key: bytes | None, link_id: int = 0) -> None:
        """Sign with `key` from now on (None: stop signing), as pymavlink's mavfile.setup_signing does."""
        with self._send_lock:
            s = self.mav.signing
            if key is None:
                s.secret_key = None
                s.sign_outgoing = False
                s.allow_unsigned_callback = None
                self.key = None
                return
            s.secret_key = bytes(key)
            s.sign_outgoing = True
            s.link_id = link_id
            s.timestamp = max(s.timestamp, timestamp_now())
            s.allow_unsigned_callback = self._allow_unsigned
            self._badsig_seen = s.badsig_count
            if "check_signature" not in vars(self.mav):
                self.mav.check_signature = types.MethodType(check_signature_keeping_streams, self.mav)
            self.key = bytes(key)

    def _allow_unsigned(self, mav, msg_id: int) -> bool:
        s = mav.signing
        if s.badsig_count != self._badsig_seen:  # a signature that failed: wrong key or a replay
            self._badsig_seen = s.badsig_count
            return False
        return True  # unsigned: let in (and counted by pymavlink)

    def start_probe(self, key: bytes | None) -> None:
        """Watch for frames signed with `key` (without using it yet): `probe_ok` turns True at the first one."""
        with self._cond:
            self.probe_ok = False
            if key is None:
                self._probe = None
                return
            p = mavlink.MAVLink(None)
            p.signing.secret_key = bytes(key)
            p.signing.allow_unsigned_callback = None  # anything not signed with `key` fails to decode
            self._probe = p

    def probe(self, buf) -> None:
        """Offer a frame received (accepted or refused by our own signing) to the probe, if one runs."""
        if self._probe is None:
            return
        try:
            msg = self._probe.decode(bytearray(buf))
        except mavlink.MAVError:
            return
        if getattr(msg, "_signed", False) and msg.get_srcSystem() != self._source_system:
            self.probe_ok = True
            self._probe = None

    def count_from_vehicle(self, msg) -> None:
        """A frame from the target vehicle, counted signed or unsigned while we sign."""
        if self.key is None:
            return
        if getattr(msg, "_signed", False):
            self.signed_from_vehicle += 1
        else:
            self.unsigned_from_vehicle += 1

    def snapshot(self) -> dict:
        s = self.mav.signing
        return {"enabled": self.key is not None, "fingerprint": fingerprint(self.key),
                "signed_ok": s.goodsig_count, "rejected": s.reject_count, "unsigned": s.unsigned_count,
                "signed_from_vehicle": self.signed_from_vehicle, "unsigned_from_vehicle": self.unsigned_from_vehicle}
