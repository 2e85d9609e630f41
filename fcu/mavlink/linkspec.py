"""Link specs: what `--gcs-link` / `--api-link` / `URL;SPEC` say about one of the fcu's links.

A spec is comma-separated `key=value` items (later items win) and bare words (presets and
flags), e.g. `"baud=57600,loss=0.1,burst=3,latency=80ms,jitter=20ms,duplex=full"`. Most keys
configure the emulated telemetry radio (linkemu.py, put under the link by emulated.py); a few
(`datarate`, `trusted`, `signing`) configure the vehicle's side of the link and do not make it
emulated. `LinkConfig` carries the fcu's link options from its command line.

Units in a link spec: durations `80ms`, `0.08s`, `80000us` (a bare number is ms); rates
`57600`, `57.6k`; probabilities `0.1` or `10%`. See `parse_link_spec` for the keys.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, fields

from fcuemu.iolib.argtypes import InputError

DEFAULT_TXBUF = 2048


class LinkSpecError(InputError):
    pass


@dataclass
class LinkSpec:
    """What one `--gcs-link` / `--api-link` / `URL;...` spec says about a link."""

    baud: int | None = None  # air data rate, bit/s; None / 0 = no bandwidth limit
    txbuf: int = DEFAULT_TXBUF  # bytes each radio can buffer
    loss: float = 0.0  # mean frame loss, each direction
    burst: float = 1.0  # mean loss burst length, frames (1 = independent losses)
    latency_us: int = 0
    jitter_us: int = 0
    corrupt: float = 0.0  # probability a frame gets 1..3 bit errors
    ecc: bool = False  # radios repair a single bit error
    duplex: str = "full"
    radio_hz: float | None = None  # RADIO_STATUS rate; None: 1 Hz on a bandwidth-limited link, else off
    rssi_dbm: float = -60.0
    noise_dbm: float = -100.0
    down: bool = False  # start with the link down
    # Vehicle-side options (not emulation): the fcu's telemetry budget, trust, signing.
    datarate: int | None = None  # bytes/s for the fcu's stream-rate control (PX4 MAV_x_RATE); None: baud/20
    trusted: bool | None = None  # accept SETUP_SIGNING here (None: serial links are trusted)
    signing: bool = True  # with a signing key, require signed frames on this link
    given: frozenset = field(default_factory=frozenset)  # emulation keys given explicitly

    @property
    def emulated(self) -> bool:
        return bool(self.given)

    def describe(self) -> str:
        parts = []
        for f in fields(self):
            if f.name in self.given and f.name != "given":
                v = getattr(self, f.name)
                key = _FIELD_KEYS.get(f.name, f.name)
                if f.name.endswith("_us"):
                    v = f"{v / 1000:g}ms"
                elif isinstance(v, bool):
                    v = "on" if v else "off"
                elif isinstance(v, float):
                    v = f"{v:g}"
                parts.append(f"{key}={v}")
        return ",".join(parts)


PRESETS = {
    # A SiK telemetry radio on its default 57600 baud serial link.
    "sik": {"baud": "57600", "txbuf": str(DEFAULT_TXBUF), "radio": "1"},
    # A link under the emulator but with no impairment (can be taken down at run time).
    "ideal": {"loss": "0"},
}
_KEYS = {"baud": "baud", "txbuf": "txbuf", "loss": "loss", "burst": "burst", "latency": "latency_us",
         "jitter": "jitter_us", "corrupt": "corrupt", "ecc": "ecc", "duplex": "duplex", "radio": "radio_hz",
         "rssi": "rssi_dbm", "noise": "noise_dbm", "down": "down", "datarate": "datarate", "trusted": "trusted",
         "signing": "signing"}
_FIELD_KEYS = {v: k for k, v in _KEYS.items()}
_VEHICLE_SIDE = {"datarate", "trusted", "signing"}


def _duration_us(text: str) -> int:
    t = text.strip().lower()
    for suffix, scale in (("us", 1), ("ms", 1000), ("s", 1_000_000)):
        if t.endswith(suffix):
            return int(round(float(t[:-len(suffix)]) * scale))
    return int(round(float(t) * 1000))


def _rate(text: str) -> int:
    t = text.strip().lower()
    if t.endswith("k"):
        return int(round(float(t[:-1]) * 1000))
    return int(round(float(t)))


def _prob(text: str) -> float:
    t = text.strip()
    v = float(t[:-1]) / 100.0 if t.endswith("%") else float(t)
    if not 0.0 <= v <= 1.0:
        raise ValueError(f"{text!r} is not a probability in 0..1")
    return v


def _bool(text: str) -> bool:
    t = text.strip().lower()
    if t in ("1", "on", "yes", "true", ""):
        return True
    if t in ("0", "off", "no", "false"):
        return False
    raise ValueError(f"{text!r} is not on/off")


def parse_link_spec(text: str | None) -> LinkSpec | None:
    """`"baud=57600,loss=0.1,burst=3,latency=80ms,jitter=20ms,duplex=full"` -> LinkSpec (None for ""/none).

    Keys: baud, txbuf (bytes), loss, burst (frames), latency, jitter, corrupt, ecc, duplex
    (full|half), radio (RADIO_STATUS Hz, 0 = off), rssi / noise (dBm), down; and for the
    vehicle side datarate (bytes/s), trusted, signing (on|off). Bare words: the presets
    `sik`, `ideal`, and flags (`trusted` = `trusted=1`, `ecc`, `down`). Later items win.
    """
    if text is None:
        return None
    text = text.strip()
    if text.lower() in ("", "none", "off"):
        return None
    items: dict[str, str] = {}
    for raw in text.split(","):
        raw = raw.strip()
        if not raw:
            continue
        key, sep, value = raw.partition("=")
        key = key.strip().lower()
        if not sep and key in PRESETS:
            items.update(PRESETS[key])
            continue
        if key not in _KEYS:
            raise LinkSpecError(f"link spec {text!r}: unknown key {key!r} (known: {', '.join(sorted(_KEYS))}; "
                                f"presets: {', '.join(PRESETS)})")
        if not sep and key not in ("ecc", "down", "trusted", "signing"):
            raise LinkSpecError(f"link spec {text!r}: {key} needs a value ({key}=...)")
        items[key] = value
    spec = LinkSpec()
    given = set()
    try:
        for key, value in items.items():
            name = _KEYS[key]
            if key in ("baud", "datarate", "txbuf"):
                v = _rate(value)
                if v < 0 or (key == "txbuf" and v < 64):
                    raise ValueError(f"{value!r} out of range")
            elif key in ("latency", "jitter"):
                v = _duration_us(value)
                if v < 0:
                    raise ValueError("negative")
            elif key in ("loss", "corrupt"):
                v = _prob(value)
            elif key == "burst":
                v = float(value)
                if v < 1.0:
                    raise ValueError("a mean burst length is at least 1 frame")
            elif key in ("ecc", "down", "trusted", "signing"):
                v = _bool(value)
            elif key == "duplex":
                v = value.strip().lower()
                if v not in ("full", "half"):
                    raise ValueError("full or half")
            elif key == "radio":
                v = float(value)
                if v < 0:
                    raise ValueError("negative")
            else:  # rssi, noise
                v = float(value)
            setattr(spec, name, v)
            if key not in _VEHICLE_SIDE:
                given.add(name)
    except ValueError as e:
        raise LinkSpecError(f"link spec {text!r}: {key}={value}: {e}") from None
    spec.given = frozenset(given)
    if spec.burst > 1.0 and spec.loss > 0:
        if spec.loss >= 1.0 or spec.loss / (1.0 - spec.loss) > spec.burst:  # P(good -> bad) would exceed 1
            raise LinkSpecError(f"link spec {text!r}: loss {spec.loss:g} with bursts of {spec.burst:g} frames is not "
                                "possible (needs loss <= burst / (burst + 1))")
    return spec


def split_url(url: str) -> tuple[str, str]:
    """`"udpin:0.0.0.0:14560;loss=0.2"` -> ("udpin:0.0.0.0:14560", "loss=0.2")."""
    base, _, spec = url.partition(";")
    return base, spec


def check_endpoint(url: str, with_spec: bool = True) -> None:
    """InputError unless `url` is an endpoint the fcu can open (iolib.transport's forms, its port or
    baud in range), with a valid link spec after ';' when `with_spec`; nothing is opened. The caller
    names the option and the URL before the message."""
    from fcuemu.iolib.transport import TransportError, parse_url

    base, spec = split_url(url) if with_spec else (url, "")
    parse_link_spec(spec)
    try:
        kind = parse_url(base)[0]
    except TransportError as e:
        raise InputError(str(e)) from None
    if kind == "other":
        raise InputError("not udpin:, udpout:, tcpin:, tcp: or serial:DEVICE:BAUD")


@dataclass
class LinkConfig:
    """The fcu's link options (from its command line), handed to the VehicleInterface."""

    seed: int = 0
    specs: dict = field(default_factory=dict)  # link name -> spec text (for api / gcs)
    signing_key: str | None = None  # hex or passphrase
    signing_file: str | None = None

    @classmethod
    def from_args(cls, args) -> "LinkConfig":
        path = getattr(args, "signing_file", None)
        params = getattr(args, "params", None)
        if path is None and params:
            path = os.path.splitext(params)[0] + ".signing.json"
        return cls(seed=int(getattr(args, "seed", 0) or 0),
                   specs={"api": getattr(args, "api_link", None), "gcs": getattr(args, "gcs_link", None)},
                   signing_key=getattr(args, "signing_key", None), signing_file=path)


def link_spec_for(ep, config: LinkConfig | None) -> LinkSpec | None:
    """The spec of an endpoint: from its URL (`URL;spec`), else from --api-link / --gcs-link."""
    spec = getattr(ep, "link_spec", None)
    if spec is None and config is not None:
        spec = parse_link_spec(config.specs.get(ep.name))
    if spec is not None and spec.emulated and spec.baud is None:
        baud = getattr(ep.transport, "baud", None)
        if baud:  # a serial line: its radio runs at the line's rate
            spec.baud = baud
            spec.given = spec.given | {"baud"}
    return spec
