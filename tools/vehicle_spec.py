"""One description of a simulated vehicle, turned into the sim / fcu / vserial command lines.

`fcuemu sitl`, the time-control API (tools.vehicle), pil, campaign and bench all start
vehicles through `start_vehicle`, so every vehicle is wired the same way.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import sys
import tempfile
from dataclasses import dataclass, field

from fcuemu.iolib.args import format_param_value
from fcuemu.iolib.wire import HIL_BASE_PORT

from .launcher import CHILD_MODULE, LaunchError, ProcessGroup

DEFAULT_HOME = (47.397742, 8.545594, 488.0)


@dataclass
class VehicleSpec:
    airframe: str = "luukkonen"
    instance: str = "0"  # "N" or "auto"
    seed: int = 0
    speed: float = 1.0
    link: str = "udp"  # udp | serial
    baud: int = 921600
    home: tuple = DEFAULT_HOME
    log_dir: str | None = None
    duration_s: float | None = None
    params_file: str | None = None
    param_set: dict = field(default_factory=dict)
    mavlink: list = field(default_factory=list)  # extra fcu endpoints
    realtime: bool = False
    noise: bool = True
    wind_ned_m_s: tuple = (0.0, 0.0, 0.0)
    gust_std_m_s: float = 0.0
    truth: bool = False
    start_paused: bool = False
    peer_timeout_s: float = 1.0
    api_link: bool = True
    gcs_link: bool = True
    gps_fix_delay_s: float = 0.0
    physics_dt_us: int = 4000
    # The communication link (fcu/mavlink/README.md): radio emulation specs, a serial GCS link, signing.
    gcs_link_spec: str | None = None  # e.g. "baud=57600,loss=0.1"
    api_link_spec: str | None = None
    gcs_serial_baud: int | None = None  # the GCS link over a vserial pair at this baud (radio emulation: sik)
    signing_key: str | None = None
    signing_file: str | None = None
    # The vehicle's state folder (fcu/storage.py: parameters, ULog flight logs, the FTP root); "{instance}" in
    # it becomes the instance number. None: no state folder (nothing persists, no flight logs).
    state_dir: str | None = None
    clean_state: bool = False  # remove the state folder first: a new vehicle
    snapshot_dir: str | None = None  # snapshot slots, shared by sim and fcu (default: theirs per system id)
    # The plant (scenarios): another motor model, the state at t = 0.
    motor_model: str | None = None
    init_pos_ned_m: tuple = (0.0, 0.0, 0.0)
    init_vel_ned_m_s: tuple = (0.0, 0.0, 0.0)
    init_attitude_deg: tuple = (0.0, 0.0, 0.0)
    init_rates_deg_s: tuple = (0.0, 0.0, 0.0)
    # Obstacles and the range sensor (sim/world.py's document; the sim's --world), None: an open field.
    world: dict | None = None


def fcu_defaults_file(spec: VehicleSpec, directory: str) -> str:
    """Write the firmware's airframe defaults (model + gains) derived from the plant's airframe file."""
    from .airframes import fcu_defaults

    path = os.path.join(directory, "airframe_defaults.json")
    with open(path, "w", encoding="utf-8") as f:
        json.dump(fcu_defaults(spec.airframe), f, indent=1, sort_keys=True)
    return path


def _py(program: str) -> list[str]:
    return [sys.executable, "-m", CHILD_MODULE, program]


def sim_argv(spec: VehicleSpec, hil: str | None) -> list[str]:
    # `--opt=VALUE` for lists: "-1.5,0,0" as a separate argument reads as an option to argparse.
    a = _py("sim") + ["--airframe", spec.airframe, "--instance", str(spec.instance), "--seed", str(spec.seed),
                      "--speed", repr(spec.speed), "--home=" + ",".join(repr(v) for v in spec.home),
                      "--peer-timeout", repr(spec.peer_timeout_s), "--wind=" + ",".join(repr(v) for v in spec.wind_ned_m_s),
                      "--gust-std", repr(spec.gust_std_m_s), "--gps-fix-delay", repr(spec.gps_fix_delay_s),
                      "--physics-dt-us", str(spec.physics_dt_us)]
    if hil:
        a += ["--hil", hil]
    if spec.realtime:
        a.append("--realtime")
    if not spec.noise:
        a.append("--no-noise")
    if spec.duration_s is not None:
        a += ["--duration", repr(spec.duration_s)]
    if spec.log_dir:
        a += ["--log-dir", spec.log_dir]
    if spec.start_paused:
        a.append("--start-paused")
    if spec.snapshot_dir:
        a += ["--snapshot-dir", spec.snapshot_dir]
    if spec.truth:
        a += ["--truth-rate", "250"]
    if spec.motor_model:
        a += ["--motor-model", spec.motor_model]
    if spec.world:
        a.append("--world=" + json.dumps(spec.world, separators=(",", ":")))
    for opt, v in (("--init-pos", spec.init_pos_ned_m), ("--init-vel", spec.init_vel_ned_m_s),
                   ("--init-att", spec.init_attitude_deg), ("--init-rates", spec.init_rates_deg_s)):
        if any(v):
            a.append(opt + "=" + ",".join(repr(float(x)) for x in v))
    return a


def fcu_argv(spec: VehicleSpec, instance: int, hil: str, defaults: str) -> list[str]:
    a = _py("fcu") + ["--instance", str(instance), "--hil", hil, "--defaults", defaults,
                      "--airframe-name", os.path.splitext(os.path.basename(spec.airframe))[0],
                      "--peer-timeout", repr(spec.peer_timeout_s)]
    if spec.params_file:
        a += ["--params", spec.params_file]
    for name, value in spec.param_set.items():
        a += ["--set", f"{name}={format_param_value(value)}"]
    for url in spec.mavlink:
        a += ["--mavlink", url]
    if spec.log_dir:
        a += ["--log-dir", spec.log_dir]
    if spec.snapshot_dir:
        a += ["--snapshot-dir", spec.snapshot_dir]
    if spec.realtime:
        a.append("--realtime")
    if spec.truth:
        a.append("--truth")
    if not spec.api_link:
        a.append("--no-api-link")
    if not spec.gcs_link:
        a.append("--no-gcs-link")
    a += ["--seed", str(spec.seed)]
    if spec.gcs_link_spec:
        a += ["--gcs-link", spec.gcs_link_spec]
    if spec.api_link_spec:
        a += ["--api-link", spec.api_link_spec]
    if spec.signing_key:
        a += ["--signing-key", spec.signing_key]
    if spec.signing_file:
        a += ["--signing-file", spec.signing_file]
    if spec.state_dir:
        a += ["--state-dir", state_dir_of(spec, instance)]
    return a


def state_dir_of(spec: VehicleSpec, instance: int) -> str | None:
    return spec.state_dir.replace("{instance}", str(instance)) if spec.state_dir else None


@dataclass
class RunningVehicle:
    group: ProcessGroup
    spec: VehicleSpec
    instance: int
    sysid: int
    sim_ready: dict
    fcu_ready: dict
    tmpdir: str
    gcs_device: str | None = None  # with gcs_serial_baud: the ground station's end of the serial pair

    def link_port(self, name: str) -> int | None:
        return self.fcu_ready["links"].get(name, {}).get("port")


def start_vehicle(spec: VehicleSpec, group: ProcessGroup | None = None, ready_timeout_s: float = 30.0) -> RunningVehicle:
    """Start (vserial,) sim and fcu; return once both report ready. On failure everything is stopped.

    The spec is checked first (tools/preflight.py): a bad value or file raises InputError before
    anything is spawned."""
    from .preflight import check_spec

    check_spec(spec)
    group = group or ProcessGroup()
    tmpdir = tempfile.mkdtemp(prefix="fcuemu-")
    group.on_stop(lambda: shutil.rmtree(tmpdir, ignore_errors=True))
    try:
        defaults = fcu_defaults_file(spec, tmpdir)
        if spec.log_dir:
            os.makedirs(spec.log_dir, exist_ok=True)
        sim_hil = None
        fcu_hil_serial = None
        if spec.link == "serial" and spec.speed > 0:
            # A paced line: the vserial pump delivers the bytes at the baud rate in vehicle time.
            group.spawn("vserial", _py("vserial") + ["--baud", str(spec.baud), "--rate-scale", repr(spec.speed)])
            vs = group.wait_ready("vserial", ready_timeout_s)
            sim_hil = f"serial:{vs['a']}:{spec.baud}"
            fcu_hil_serial = f"serial:{vs['b']}:{spec.baud}"
        elif spec.link == "serial":
            # Lockstep as fast as it goes: the line is not throttled, so no pump; the sim offers a
            # pseudo-terminal and the fcu opens it as its serial port (its ready line names it).
            sim_hil = f"pty:{spec.baud}"
        elif spec.link != "udp":
            raise LaunchError(f"unknown link {spec.link!r} (udp or serial)")
        gcs_pair = None
        if spec.gcs_serial_baud:
            # The wire only (unthrottled): the fcu's link emulation is the radio, in vehicle time.
            group.spawn("vserial-gcs", _py("vserial") + ["--baud", str(spec.gcs_serial_baud), "--rate-scale", "0"])
            gcs_pair = group.wait_ready("vserial-gcs", ready_timeout_s)
        # Pairs this sim with this fcu: a sim adopts only the firmware whose HIL HEARTBEAT carries it.
        token = secrets.randbits(31) + 1
        group.spawn("sim", sim_argv(spec, sim_hil) + ["--pair-token", str(token)])

        def spawn_fcu(instance: int, hil: str) -> None:
            if spec.state_dir and spec.clean_state:
                from fcuemu.fcu.storage import StateDir

                StateDir(state_dir_of(spec, instance)).clean()
            argv = fcu_argv(spec, instance, hil, defaults) + ["--pair-token", str(token)]
            if gcs_pair is not None:
                argv += ["--gcs-url", f"serial:{gcs_pair['b']}:{spec.gcs_serial_baud}"]
                if not spec.gcs_link_spec:  # a telemetry radio at the line's rate, reporting RADIO_STATUS
                    argv += ["--gcs-link", f"baud={spec.gcs_serial_baud},radio=1"]
            group.spawn("fcu", argv)

        # A fixed instance over UDP: the sim's port is known, so both processes start at once (the
        # fcu greets the simulator until it answers). "auto": the sim takes the first free instance
        # (port HIL_BASE_PORT + N) and reports it; serial: the pty pair's far end. Then the fcu.
        early = spec.link == "udp" and str(spec.instance) != "auto"
        if early:
            spawn_fcu(int(spec.instance), f"udpout:127.0.0.1:{HIL_BASE_PORT + int(spec.instance)}")
        sim = group.wait_ready("sim", ready_timeout_s)
        instance = int(sim["instance"])
        if sim.get("device"):
            fcu_hil_serial = f"serial:{sim['device']}:{spec.baud}"
        if not early:
            spawn_fcu(instance, fcu_hil_serial or f"udpout:127.0.0.1:{sim['port']}")
        fcu = group.wait_ready("fcu", ready_timeout_s)
        return RunningVehicle(group, spec, instance, fcu["sysid"], sim, fcu, tmpdir,
                              gcs_pair["a"] if gcs_pair else None)
    except BaseException:
        group.stop()
        raise
