"""Per-step cost of the control chain: ``python -m fcuemu.tools.bench.control [--n N] [--mode M]``.

Times each stage (position, attitude + rate, mixer) on a representative flying state
(tilted, moving, non-zero errors, mixer not saturated and saturated), best of 5 runs of
N calls, in microseconds per call. No plant, no estimator: the cores alone.
"""

from __future__ import annotations

import argparse
import math
import time

from fcuemu.fcu.control.attitude import euler_to_quat
from fcuemu.fcu.control.chain import ControlChain
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.topics import Estimate, TrajectorySetpoint

DT = 0.004


def _estimate() -> Estimate:
    r, p, y = 0.05, -0.08, 0.3
    return Estimate(0, euler_to_quat(r, p, y), (0.2, -0.1, 0.05), r, p, y, (1.0, -2.0, -9.5),
                    (0.5, 0.2, -0.1), (0.3, -0.2, 0.1), attitude_valid=True, local_valid=True)


def _time(fn, n: int) -> float:
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, time.perf_counter() - t0)
    return best / n * 1e6


def run(n: int = 20000, mode: int = 0) -> dict[str, float]:
    params = ParamRegistry()
    params.set("ATT_CTRL_MODE", mode)
    ch = ControlChain(params)
    est = _estimate()
    sp = TrajectorySetpoint(0, (3.0, 1.0, -10.0), (1.0, 0.0, 0.0), yaw_rad=0.5)
    att = ch.position(sp, est, DT)
    torque = ch.attitude(att, est, DT)
    thrust = -att.thrust_body[2]
    out = {
        "position": _time(lambda: ch.position(sp, est, DT), n),
        "attitude+rate" if mode == 0 else "attitude": _time(lambda: ch.attitude(att, est, DT), n),
        "mixer": _time(lambda: ch.mix(torque, thrust), n),
        "mixer (saturated)": _time(lambda: ch.mix((0.6, -0.4, 0.5), 0.9), n),
    }
    # the whole chain; integrators held at zero so that the constant error of this static
    # state does not wind them up into saturation (which a closed loop would not do)
    pids = ch.rate_ctrl.pids + ch.euler_ctrl.pids
    vi = ch.position_ctrl.vel_int

    def hold():
        for p in pids:
            p.integral = 0.0
        vi[0] = vi[1] = vi[2] = 0.0

    def step():
        hold()
        ch.step(sp, est, DT)

    out["chain.step"] = _time(step, n) - _time(hold, n)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000, help="calls per timing run")
    ap.add_argument("--mode", type=int, default=None, choices=(0, 1, 2),
                    help="ATT_CTRL_MODE (default: all three)")
    a = ap.parse_args(argv)
    for mode in ([a.mode] if a.mode is not None else [0, 1, 2]):
        res = run(a.n, mode)
        print(f"ATT_CTRL_MODE={mode}: " + ", ".join(f"{k} {v:.2f} us" for k, v in res.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
