"""Control laws: pure cores, no I/O, no clocks (see README.md).

position (PX4 PositionControl) -> attitude (PX4 quaternion P, or the seeds' Euler PID /
backstepping, ATT_CTRL_MODE) -> rate (PX4 rate PID) -> mixer (PX4 control allocation).
"""

from .attitude import (AttitudeController, AttitudeGains, BacksteppingController, BacksteppingGains,
                       EulerPidController, EulerPidGains)
from .chain import ControlChain
from .mixer import Allocation, AllocationError, Mixer, MixerConfig, Rotor
from .pid import Pid, PidGains
from .position import PositionController, PositionGains
from .rate import RateController, RateGains

__all__ = ["AttitudeController", "AttitudeGains", "BacksteppingController", "BacksteppingGains",
           "EulerPidController", "EulerPidGains", "ControlChain", "Allocation", "AllocationError",
           "Mixer", "MixerConfig", "Rotor", "Pid", "PidGains", "PositionController", "PositionGains",
           "RateController", "RateGains"]
