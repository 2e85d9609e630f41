"""iolib: the I/O library the three programs (fcu, sim, gcs) share, like they share pymavlink.

- `iolib.transport`: byte transports from pymavlink-style URLs (UDP in/out, TCP server and
  client, serial through pyserial), non-blocking, one `fileno()` each for a poll loop.
- `iolib.fast`: the measured fast path for the two hot HIL messages (HIL_SENSOR,
  HIL_ACTUATOR_CONTROLS), derived from pymavlink's definitions, proven byte-identical.
- `iolib.steplog`: the per-step binary logs (writer and reader).
- `iolib.wire`: the wire contract (ports, custom commands, fault ids, PX4 modes).
- `iolib.spin`, `iolib.files`, `iolib.signing`, `iolib.tlog`, `iolib.args`: busy-wait
  governor, atomic writes, signing helpers, tlog writer, NAME=VALUE parsing.

It knows nothing of any program and imports none of them (tests/test_import_contracts.py):
MAVLink stays the only coupling between the processes.
"""
