"""mavfast: a measured fast path for the hot HIL messages, derived from pymavlink's definitions.

A library both processes use, like pymavlink itself; it knows nothing of fcu or sim.
`Encoder(msg_class, mav)` packs one message type with a pre-built struct (field order,
array lengths, CRC extra and id all read from the pymavlink class) and pymavlink's own
x25crc; the bytes are identical to `msg_class(...).pack(mav)` (tests/mavfast prove it
for every message we use it for, both ways). `Decoder(msg_class)` accepts exactly one
unsigned MAVLink 2 frame of that type — the datagram a lockstep peer sends — and returns
its fields; anything else (another message, several frames, a partial or signed frame, a
bad CRC) returns None and the caller hands the bytes to pymavlink as usual. So framing,
signing and every other message stay pymavlink's.

Measured (tools/bench, this machine): pymavlink create+pack HIL_SENSOR 6.5 us, parse 20 us;
HIL_ACTUATOR_CONTROLS pack 15 us, parse 38 us (loaded machine); see BENCHMARKS.md.
"""

from .codec import Decoder, Encoder

__all__ = ["Decoder", "Encoder"]
