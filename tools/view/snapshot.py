"""`--snapshot OUT.png`: the scene and the plots at one instant, drawn headless with matplotlib (Agg).

Three parts: the 3D view (east right, north into the picture, up up: NED shown as a
right-handed east-north-up box, equal scale on all axes), the same scene from above (north up,
east right) with the scale bar, and the plots with a cursor at the instant. `render` returns
where the vehicle landed in the picture (pixels from the top left), for tests and reports.
"""

from __future__ import annotations

import numpy as np

from . import plots, scene
from .flight import Flight, quat_to_euler

BACKGROUND = "white"


def _rgb(c) -> tuple:
    return tuple(v / 255.0 for v in c)


def _enu(p: np.ndarray) -> tuple:
    p = np.atleast_2d(p)
    return p[:, 1], p[:, 0], -p[:, 2]


def _draw3d(ax, item, z: int = 1) -> None:
    """Draw one item; `z` orders what covers what (the vehicle over the scene)."""
    if isinstance(item, scene.Lines):
        for s in item.strips:
            e, n, u = _enu(s)
            ax.plot(e, n, u, color=_rgb(item.color), lw=0.75 * item.width_px, zorder=z)
    elif isinstance(item, scene.Points):
        e, n, u = _enu(item.positions)
        if item.radius_m > 0:
            ax.scatter(e, n, u, color=_rgb(item.color), s=40, depthshade=False, zorder=z)
        for i, text in enumerate(item.labels or ()):
            ax.text(e[i], n[i], u[i], " " + text, color=_rgb(item.color), fontsize=8)
    else:
        for o, v, c, text in zip(item.origins, item.vectors, item.colors, item.labels or [None] * len(item.colors)):
            e, n, u = _enu(np.array([o, o + v]))
            ax.plot(e, n, u, color=_rgb(c), lw=1.5, zorder=z)
            if text:
                ax.text(e[1], n[1], u[1], text, color=_rgb(c), fontsize=8, fontweight="bold")


def _draw_top(ax, item, z: int = 1) -> None:
    if isinstance(item, scene.Lines):
        for s in item.strips:
            ax.plot(s[:, 1], s[:, 0], color=_rgb(item.color), lw=0.75 * item.width_px, zorder=z)
    elif isinstance(item, scene.Points):
        p = item.positions
        if item.radius_m > 0:
            ax.scatter(p[:, 1], p[:, 0], color=_rgb(item.color), s=30, zorder=z)
        for i, text in enumerate(item.labels or ()):
            ax.annotate(text, (p[i, 1], p[i, 0]), color=_rgb(item.color), fontsize=8, xytext=(3, 3),
                        textcoords="offset points", ha="center" if item.name == "scale_label" else "left")
    else:
        for o, v, c, text in zip(item.origins, item.vectors, item.colors, item.labels or [None] * len(item.colors)):
            if abs(v[0]) + abs(v[1]) < 1e-9:  # pointing down: a dot seen from above
                continue
            ax.plot([o[1], o[1] + v[1]], [o[0], o[0] + v[0]], color=_rgb(c), lw=1.5, zorder=z)
            if text:
                ax.annotate(text, (o[1] + v[1], o[0] + v[0]), color=_rgb(c), fontsize=8, fontweight="bold")


def _axes3d(ax, title: str) -> None:
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("E (m)", fontsize=8)
    ax.set_ylabel("N (m)", fontsize=8)
    ax.set_zlabel("up (m)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.view_init(elev=25, azim=-60)
    ax.set_title(title, fontsize=9)


def _close_up(ax, flight: Flight, sc: scene.Scene, t_s: float) -> None:
    """The vehicle at true scale around its centre, with its attitude setpoint as a grey ghost."""
    _, q = flight.pose_at(t_s)
    origin = np.zeros(3)
    q_sp = flight.value_at("q_sp_wxyz", t_s)
    if q_sp is not None and np.all(np.isfinite(q_sp)):
        for item in sc.body:
            if isinstance(item, scene.Lines):
                ghost = scene.Lines(item.name, item.strips, scene.GREY, item.width_px)
                _draw3d(ax, scene.to_world(ghost, origin, q_sp))
    for item in sc.body:
        _draw3d(ax, scene.to_world(item, origin, q))
    r = 1.8 * max(float(np.hypot(ro.x_m, ro.y_m)) for ro in flight.rotors)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_zlim(-r, r)
    _axes3d(ax, "vehicle, true scale (grey: attitude setpoint)")


def _limits(sc: scene.Scene) -> tuple:
    lo, hi = sc.bounds_ned_m
    centre = (lo + hi) / 2
    half = max(float(np.max(hi - lo)) / 2 * 1.15, 1.5)
    return centre, half


def _plot_panels(fig, gs, flight: Flight, t_s: float) -> None:
    panels = plots.panels_of(flight)
    sub = gs.subgridspec(max(len(panels), 1), 1, hspace=0.55)
    t0, t1 = flight.t_range_s()
    for row, (panel, sigs) in enumerate(panels):
        ax = fig.add_subplot(sub[row])
        twin = None
        for sig in sigs:
            t, y = plots.curve(flight, sig)
            target = ax
            if sig.label.endswith("%"):
                twin = twin or ax.twinx()
                target = twin
            target.plot(t, y, color=_rgb(sig.color), lw=0.9, ls="--" if sig.dashed else "-", label=sig.label)
        ax.axvline(t_s, color="k", lw=0.8)
        ax.set_xlim(t0, max(t1, t0 + 1e-3))
        ax.set_title(f"{panel.title} ({panel.unit})" if panel.unit else panel.title, fontsize=8, loc="left")
        ax.tick_params(labelsize=7)
        if twin is not None:
            twin.tick_params(labelsize=7)
        handles = [h for a in (ax, twin) if a is not None for h in a.get_lines() if not h.get_label().startswith("_")]
        ax.legend(handles=handles, fontsize=6, ncol=4, loc="upper left", frameon=False)
        if row == len(panels) - 1:
            ax.set_xlabel("vehicle time (s)", fontsize=8)


def _caption(flight: Flight, t_s: float) -> str:
    pos, q = flight.pose_at(t_s)
    r, p, y = np.degrees(quat_to_euler(q)[0])
    parts = [f"t = {t_s:.2f} s", f"NED {pos[0]:.1f} {pos[1]:.1f} {pos[2]:.1f} m",
             f"roll {r:.0f} pitch {p:.0f} yaw {y:.0f} deg"]
    armed = flight.value_at("armed", t_s)
    if armed is not None:
        parts.append("armed" if armed > 0.5 else "disarmed")
    v = flight.value_at("battery_v", t_s)
    if v is not None and np.isfinite(v):
        parts.append(f"battery {v:.2f} V")
    return "   ".join(parts)


def render(flight: Flight, out_png: str, t_s: float | None = None, dpi: int = 100) -> dict:
    """Write the picture at vehicle time t (default: the end); returns {"t_s", "size_px",
    "vehicle_top_px", "vehicle_3d_px"} (pixel positions of the vehicle's centre)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d import proj3d

    t0, t1 = flight.t_range_s()
    t_s = t1 if t_s is None else min(max(float(t_s), t0), t1)
    sc = scene.build(flight)
    now = scene.instant(flight, t_s, sc.vehicle_scale)
    centre, half = _limits(sc)
    fig = plt.figure(figsize=(16, 9), dpi=dpi, facecolor=BACKGROUND)
    gs = fig.add_gridspec(1, 3, width_ratios=[1.25, 0.85, 1.0], left=0.02, right=0.97, top=0.93, bottom=0.07,
                          wspace=0.18)
    enlarged = f", vehicle drawn x{sc.vehicle_scale:g}" if sc.vehicle_scale > 1 else ""
    ax3 = fig.add_subplot(gs[0], projection="3d", computed_zorder=False)
    body = {i.name for i in sc.body}
    for item in (*sc.world, *now):
        _draw3d(ax3, item, 3 if item.name in body else 1)
    ax3.set_xlim(centre[1] - half, centre[1] + half)
    ax3.set_ylim(centre[0] - half, centre[0] + half)
    up_lo = min(-float(sc.bounds_ned_m[1, 2]), 0.0) - 0.5
    ax3.set_zlim(up_lo, up_lo + 2 * half)
    _axes3d(ax3, f"3D: world NED shown east, north, up{enlarged}")

    col = gs[1].subgridspec(2, 1, height_ratios=[1.0, 0.8], hspace=0.25)
    top = fig.add_subplot(col[0])
    for item in (*sc.world, *now):
        _draw_top(top, item, 4 if item.name in body else 2)
    top.set_xlim(centre[1] - half, centre[1] + half)
    top.set_ylim(centre[0] - half, centre[0] + half)
    top.set_aspect("equal")
    top.set_xlabel("E (m)", fontsize=8)
    top.set_ylabel("N (m)", fontsize=8)
    top.tick_params(labelsize=7)
    top.grid(True, lw=0.3)
    top.set_title(f"from above, north up{enlarged}", fontsize=9)
    close = fig.add_subplot(col[1], projection="3d")
    _close_up(close, flight, sc, t_s)
    _plot_panels(fig, gs[2], flight, t_s)
    fig.suptitle(f"{flight.source or 'flight'}   {_caption(flight, t_s)}", fontsize=9)

    fig.savefig(out_png, dpi=dpi, facecolor=BACKGROUND)  # draws it: the transforms below are those drawn
    w, h = fig.canvas.get_width_height()
    pos, _ = flight.pose_at(t_s)
    tx, ty = top.transData.transform((pos[1], pos[0]))
    x2, y2, _ = proj3d.proj_transform(pos[1], pos[0], -pos[2], ax3.get_proj())
    px, py = ax3.transData.transform((x2, y2))
    plt.close(fig)
    return {"t_s": t_s, "size_px": (w, h), "vehicle_top_px": (float(tx), float(h - ty)),
            "vehicle_3d_px": (float(px), float(h - py))}
