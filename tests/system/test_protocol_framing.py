"""Malformed input on a live link: garbage and bad-CRC frames between valid ones are
counted (STATUSTEXT), every valid frame is still answered, and the vehicle keeps running."""

import pathlib
import random
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from protocol_link import Link, m  # noqa: E402

NAMES = ["MIS_TAKEOFF_ALT", "RTL_RETURN_ALT", "MPC_XY_VEL_MAX", "COM_DL_LOSS_T", "NAV_DLL_ACT", "BAT_LOW_THR"]


def test_garbage_and_bad_crc_between_valid_frames(vehicle_factory):
    v = vehicle_factory(speed=1.0)
    link = Link(v.link_port("extra0"))
    rng = random.Random(4)
    frames = [m.MAVLink_param_request_read_message(link.target, 1, n.encode(), -1).pack(link.mav) for n in NAMES]
    bad_crc = bytearray(m.MAVLink_param_request_read_message(link.target, 1, b"MC_ROLL_P", -1).pack(link.mav))
    bad_crc[-1] ^= 0x5A
    garbage = b"\xfd\xff\x00" + bytes(rng.randrange(256) for _ in range(120)) + b"\xfe"  # a start byte, length 255
    stray = b"\xfd\x30\x00"  # a lone start byte announcing 48 bytes
    datagram = (frames[0] + garbage + frames[1] + bytes(bad_crc) + frames[2] + stray + frames[3]
                + frames[4][:9] + frames[4] + frames[5])  # 4 corruptions: garbage, CRC, stray, truncated
    link.conn.write(datagram)
    got = set()
    while len(got) < len(NAMES):
        p = link.expect("PARAM_VALUE", 3.0, lambda p: p.param_id in NAMES and p.param_id not in got,
                        f"PARAM_VALUE for each of {NAMES} (got {sorted(got)})")
        got.add(p.param_id)
    assert link.recv("PARAM_VALUE", 0.5, lambda p: p.param_id == "MC_ROLL_P") is None, "the bad-CRC frame was used"
    link.text("extra0: 4 malformed frames dropped (4 in total)")
    # A stream of pure noise, then business as usual.
    link.conn.write(bytes(rng.randrange(256) for _ in range(2000)))
    link.conn.write(bytes(rng.choice((0xFD, 0xFE, 0x00, 0xFF)) for _ in range(600)))
    assert link.param_read("MPC_XY_VEL_MAX").param_id == "MPC_XY_VEL_MAX"
    assert link.command(m.MAV_CMD_REQUEST_MESSAGE, m.MAVLINK_MSG_ID_HOME_POSITION).result in (0, 1)
    link.expect("HEARTBEAT", 3.0, lambda h: h.get_srcComponent() == 1)
    assert v.group.poll_failure() is None
