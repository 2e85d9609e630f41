"""An emulated link's transport: the real transport seen through a LinkEmulator (linkemu.py).

The VehicleInterface wraps the transport of every endpoint whose link spec (linkspec.py) asks
for emulation; the endpoint and everything above it do not know.
"""

from __future__ import annotations

from .endpoint import Endpoint
from .linkemu import LinkEmulator


class _Segmenter:
    """Splits a byte stream into MAVLink frames with pymavlink's parser (the endpoint's resync rules)."""

    def __init__(self, datagram: bool):
        is_datagram = datagram

        class _Null:
            kind = "udpin" if is_datagram else "serial"
            datagram = is_datagram

            def recv(self):
                return b""

        self.ep = Endpoint("segmenter", _Null(), 0)

    def frames(self, data: bytes) -> list:
        return [bytes(m.get_msgbuf()) for m in self.ep.parse(data)]


class EmulatedTransport:
    """A transport seen through a LinkEmulator; same interface as the transports in
    fcuemu.iolib.transport.

    `send` puts a frame into the air radio's buffer; `recv` takes what the peer sent into the
    ground radio's buffer and returns nothing: frames reach the vehicle when `pump()` (the
    fcu's link_emu task, every tick) finds them due. `inner` is the real transport.
    """

    def __init__(self, inner, emu: LinkEmulator):
        self.inner = inner
        self.emu = emu
        self.kind = getattr(inner, "kind", "")
        self.datagram = getattr(inner, "datagram", False)
        self.port = getattr(inner, "port", None)
        self.description = f"{getattr(inner, 'description', '?')};{emu.spec.describe()}"
        self._seg = _Segmenter(self.datagram)
        self._down_seg = _Segmenter(True)  # what we send: whole frames, possibly several per write

    def fileno(self) -> int:
        return self.inner.fileno()

    def send(self, data: bytes) -> None:
        """Frames into the air radio's buffer, one by one (a write may hold several)."""
        offer = self.emu.offer_down
        for frame in self._down_seg.frames(data):
            offer(frame)

    def recv(self, max_bytes: int | None = None) -> bytes:
        """Hand what arrived to the radio model (it delivers in vehicle time, through `pump`)."""
        data = self.inner.recv() if max_bytes is None else self.inner.recv(max_bytes)
        if data:
            self.emu.offer_up(self._seg.frames(data))
        return b""

    def pump(self, now_us: int) -> bytes:
        """Advance the radios to `now_us`; deliver to the peer; return the bytes due at the vehicle."""
        send = self.inner.send
        for frame in self.emu.step(now_us):
            send(frame)
        return self.emu.take_inbound()

    def bulk_room(self) -> int:
        return self.emu.bulk_room()

    def close(self) -> None:
        self.inner.close()

    def __getattr__(self, name):  # clients, baud, device ... of the real transport
        if name.startswith("recv"):  # every read goes through the radio model (`recv`, then `pump`)
            raise AttributeError(name)
        return getattr(self.inner, name)
