"""The interactive viewer: the scene and the plots in Rerun (rerun-sdk, the `fcuemu[view]` extra).

Entities: `world` (NED: ViewCoordinates RIGHT_HAND_Z_DOWN, so up is up and x is north),
`world/<item>` for the static scene items, `world/vehicle` (a Transform3D over time; the body
items under it in FRD), `world/setpoint` and `world/trail` (points over time, shown from the
start to the cursor), `plots/<panel>/<signal>` (scalars), `log` (status texts). The timeline
is `vehicle_time`. A replay sends whole columns (`send_columns`); the live view logs the
latest values once per frame.
"""

from __future__ import annotations

import numpy as np

from . import plots, scene
from .flight import Flight

TIMELINE = "vehicle_time"
INSTALL_HINT = "pip install 'fcuemu[view]'"
TRAIL_HZ = 10.0


class ViewerMissing(RuntimeError):
    pass


def import_rerun():
    try:
        import rerun as rr
        import rerun.blueprint as rrb
    except ImportError:
        raise ViewerMissing(f"the interactive viewer needs rerun-sdk: {INSTALL_HINT} "
                            "(or --snapshot OUT.png, which needs nothing more)") from None
    return rr, rrb


def blueprint():
    rr, rrb = import_rerun()
    trail = rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                 end=rrb.TimeRangeBoundary.cursor_relative())
    view3d = rrb.Spatial3DView(origin="world", name="flight (world NED, body FRD)", time_ranges=[trail],
                               line_grid=rrb.LineGrid3D(visible=True, spacing=1.0))
    series = [rrb.TimeSeriesView(origin=f"plots/{p.key}", name=f"{p.title} ({p.unit})" if p.unit else p.title)
              for p in plots.PANELS]
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(view3d, rrb.TextLogView(origin="log", name="status"),
                                                     row_shares=[4, 1]),
                                        rrb.Vertical(*series), column_shares=[3, 2]),
                         rrb.TimePanel(state="expanded", timeline=TIMELINE), rrb.BlueprintPanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"))


def _color(c) -> list:
    return [int(v) for v in c]


def log_item(rec, path: str, item, static: bool = True) -> None:
    rr, _ = import_rerun()
    if isinstance(item, scene.Lines):
        rec.log(path, rr.LineStrips3D([np.asarray(s, dtype=np.float32) for s in item.strips],
                                      colors=_color(item.color), radii=rr.Radius.ui_points(item.width_px / 2)),
                static=static)
    elif isinstance(item, scene.Points):
        radius = item.radius_m if item.radius_m > 0 else rr.Radius.ui_points(0.5)
        rec.log(path, rr.Points3D(item.positions, colors=_color(item.color), radii=radius,
                                  labels=list(item.labels) if item.labels else None, show_labels=bool(item.labels)),
                static=static)
    else:
        rec.log(path, rr.Arrows3D(origins=item.origins, vectors=item.vectors,
                                  colors=[_color(c) for c in item.colors],
                                  labels=list(item.labels) if item.labels else None, show_labels=bool(item.labels)),
                static=static)


def log_static(rec, sc: scene.Scene, label: str = "vehicle") -> None:
    """The world frame, the static scene items and the vehicle's body (under its transform)."""
    rr, _ = import_rerun()
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)
    for item in sc.world:
        log_item(rec, f"world/{item.name}", item)
    for item in sc.body:
        log_item(rec, f"world/vehicle/{item.name}", item)
    rec.log("world/vehicle/marker", rr.Points3D([[0.0, 0.0, 0.0]], radii=rr.Radius.ui_points(5.0),
                                                colors=[_color(scene.BLACK)], labels=[label], show_labels=True),
            static=True)


def log_series_styles(rec, sigs) -> None:
    rr, _ = import_rerun()
    for sig in sigs:
        rec.log(f"plots/{sig.panel}/{sig.key}", rr.SeriesLines(colors=[_color(sig.color)], names=[sig.label],
                                                                 widths=[1.0 if sig.dashed else 2.0]), static=True)


def _xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    q = np.asarray(q_wxyz, dtype=float)
    return np.column_stack([q[:, 1], q[:, 2], q[:, 3], q[:, 0]])


def replay(rec, flight: Flight) -> None:
    """Send a whole recorded flight: scene, vehicle pose, setpoints, trail, plots, status texts."""
    rr, _ = import_rerun()
    sc = scene.build(flight)
    log_static(rec, sc, flight.airframe or "vehicle")
    pos = flight.series["pos_ned_m"]
    q = flight.series.get("q_wxyz")
    if q is not None and len(q.t_s) == len(pos.t_s) and np.array_equal(q.t_s, pos.t_s):
        cols = rr.Transform3D.columns(translation=pos.values, quaternion=_xyzw(q.values))
        rec.send_columns("world/vehicle", indexes=[rr.TimeColumn(TIMELINE, duration=pos.t_s)], columns=cols)
    else:
        rec.send_columns("world/vehicle", indexes=[rr.TimeColumn(TIMELINE, duration=pos.t_s)],
                         columns=rr.Transform3D.columns(translation=pos.values))
        if q is not None:
            rec.send_columns("world/vehicle", indexes=[rr.TimeColumn(TIMELINE, duration=q.t_s)],
                             columns=rr.Transform3D.columns(quaternion=_xyzw(q.values)))
    step = max(1, int(round(len(pos.t_s) / max(1.0, (pos.t_s[-1] - pos.t_s[0]) * TRAIL_HZ))))
    rec.send_columns("world/trail", indexes=[rr.TimeColumn(TIMELINE, duration=pos.t_s[::step])],
                     columns=rr.Points3D.columns(positions=pos.values[::step]))
    rec.log("world/trail", rr.Points3D.from_fields(colors=[_color(scene.BLUE)], radii=rr.Radius.ui_points(1.5)),
            static=True)
    sp = flight.series.get("pos_sp_ned_m")
    if sp is not None:
        ok = np.all(np.isfinite(sp.values), axis=1)
        idx = np.flatnonzero(ok)[::step]
        if len(idx):
            rec.send_columns("world/setpoint", indexes=[rr.TimeColumn(TIMELINE, duration=sp.t_s[idx])],
                             columns=rr.Points3D.columns(positions=sp.values[idx]))
            rec.log("world/setpoint", rr.Points3D.from_fields(colors=[_color(scene.MAGENTA)],
                                                              radii=rr.Radius.ui_points(2.5)), static=True)
    sigs = plots.signals_of(flight)
    log_series_styles(rec, sigs)
    for sig in sigs:
        t, y = plots.curve(flight, sig)
        ok = np.isfinite(y)
        if ok.any():
            rec.send_columns(f"plots/{sig.panel}/{sig.key}", indexes=[rr.TimeColumn(TIMELINE, duration=t[ok])],
                             columns=rr.Scalars.columns(scalars=y[ok]))
    for t_s, severity, text in flight.messages:
        rec.set_time(TIMELINE, duration=t_s)
        rec.log("log", rr.TextLog(text, level=_LEVELS.get(severity, "INFO")))


_LEVELS = {0: "CRITICAL", 1: "CRITICAL", 2: "CRITICAL", 3: "ERROR", 4: "WARN", 5: "INFO", 6: "INFO", 7: "DEBUG"}


def log_text(rec, t_s: float, severity: int, text: str) -> None:
    rr, _ = import_rerun()
    rec.set_time(TIMELINE, duration=t_s)
    rec.log("log", rr.TextLog(text, level=_LEVELS.get(severity, "INFO")))


class LivePublisher:
    """Draws a live link's latest state once per frame (what came in between is skipped)."""

    def __init__(self, rec, link, rotors, airframe: str | None = None):
        self.rec = rec
        self.link = link
        self.rotors = rotors
        self.label = airframe or "vehicle"
        self.version = None
        self.frames = 0
        self.last_t_s = None
        self.last = None  # what the last frame drew: {"t_s", "pos_ned_m", ...}
        self._texts = 0
        self._styled = set()
        self._world: set = set()

    def _static(self, d) -> None:
        rr, _ = import_rerun()
        flight = Flight(home_ned_m=d.home_ned_m, home_lla=d.home_lla, mission=d.mission_items(), regions=d.regions(),
                        rotors=self.rotors, airframe=self.label)
        sc = scene.build(flight)
        log_static(self.rec, sc, self.label)
        names = {item.name for item in sc.world}
        for gone in self._world - names:  # a mission cleared, a fence removed
            self.rec.log(f"world/{gone}", rr.Clear(recursive=False), static=True)
        self._world = names

    def frame(self) -> bool:
        """Draw the newest state; False if nothing new has arrived since the last frame."""
        rr, _ = import_rerun()
        d = self.link.decoder
        with d.lock:
            latest = {name: rows[-1] for name, rows in d.rows.items() if rows}
            version = d.version
            texts = d.messages[self._texts:]
            self._texts = len(d.messages)
        if version != self.version or self.version is None:
            self.version = version
            self._static(d)
        for t_s, severity, text in texts:
            log_text(self.rec, t_s, severity, text)
        pos = latest.get("pos_ned_m")
        if pos is None or pos[0] == self.last_t_s:
            return False
        t_s = pos[0]
        rec = self.rec
        rec.set_time(TIMELINE, duration=t_s)
        q = latest.get("q_wxyz")
        tf = {"translation": pos[1]}
        if q is not None:
            w, x, y, z = q[1]
            tf["quaternion"] = rr.Quaternion(xyzw=[x, y, z, w])
        rec.log("world/vehicle", rr.Transform3D(**tf))
        rec.log("world/trail", rr.Points3D([pos[1]], colors=[_color(scene.BLUE)], radii=rr.Radius.ui_points(1.5)))
        sp = latest.get("pos_sp_ned_m")
        if sp is not None and all(np.isfinite(sp[1])):
            rec.log("world/setpoint", rr.Points3D([sp[1]], colors=[_color(scene.MAGENTA)],
                                                  radii=rr.Radius.ui_points(2.5)))
        has_speeds = "rotor_rad_s" in latest
        for sig in plots.SIGNALS:
            row = latest.get(sig.series)
            if row is None or (has_speeds and sig.series == "rotor_cmd"):
                continue
            value = float(sig.extract(np.array([row[1]], dtype=float))[0])
            if not np.isfinite(value):
                continue
            path = f"plots/{sig.panel}/{sig.key}"
            if path not in self._styled:
                self._styled.add(path)
                log_series_styles(rec, [sig])
            rec.log(path, rr.Scalars(value))
        self.frames += 1
        self.last_t_s = t_s
        self.last = {"t_s": t_s, "pos_ned_m": tuple(pos[1]), "q_wxyz": tuple(q[1]) if q is not None else None,
                     "mission_items": len(d.items[0])}
        return True
