"""Pictures of simulated runs (matplotlib, Agg). Imported only when plotting.

The scene and the plan are drawn with :mod:`planner.plot`; this module adds
what the simulation knows: the driven trajectory, the events, and the speed
against the limit of the actual turn radius.
"""

from __future__ import annotations

import math
import os

import numpy as np

from arcpath.planner.geometry import Path
from arcpath.planner.plot import draw_path, draw_scene
from arcpath.planner.scene import Scene
from arcpath.planner.tolerances import SPEED_TOL

from .types import SimResult

__all__ = ["EVENT_STYLE", "draw_events", "draw_speed", "draw_tracking", "draw_trajectory", "plot_run"]

#: Marker, colour and legend label per event kind.
EVENT_STYLE = {
    "collision": ("X", "red", "collision"),
    "rollover": ("v", "magenta", "rollover"),
    "overspeed": ("^", "darkorange", "overspeed"),
    "clearance": ("D", "orange", "clearance violation"),
    "fault": ("s", "purple", "fault"),
    "goal": ("*", "gold", "goal reached"),
}


def draw_trajectory(ax, result: SimResult, *, colour: str = "tab:green", label: str | None = "driven") -> None:
    """The robot centre's path (from the trace) as a line."""
    tr = result.trace
    ok = np.isfinite(tr.x) & np.isfinite(tr.y)
    ax.plot(tr.x[ok], tr.y[ok], color=colour, lw=1.2, ls="--", label=label, zorder=6)


def draw_events(ax, result: SimResult, *, time_axis: bool = False, ymax: float | None = None) -> None:
    """Mark each event: at its position (``time_axis=False``) or at its time
    on a speed-time panel (a marker at ``ymax`` and a faint vertical line).
    One legend entry per kind."""
    for kind, (marker, colour, label) in EVENT_STYLE.items():
        events = result.events_of(kind)
        if not events:
            continue
        n = len(events)
        text = label if n == 1 else f"{label} ({n})"
        if time_axis:
            ts = [e.t for e in events]
            for t in ts:
                ax.axvline(t, color=colour, lw=0.8, alpha=0.5, zorder=1)
            y = ymax if ymax is not None else ax.get_ylim()[1]
            ax.plot(
                ts,
                [y] * n,
                marker,
                color=colour,
                ms=8,
                mec="black",
                mew=0.5,
                ls="none",
                label=text,
                zorder=7,
                clip_on=False,
            )
        else:
            xs = [e.position[0] for e in events]
            ys = [e.position[1] for e in events]
            ax.plot(
                xs,
                ys,
                marker,
                color=colour,
                ms=11 if kind == "goal" else 9,
                mec="black",
                mew=0.6,
                ls="none",
                label=text,
                zorder=8,
            )


def draw_speed(ax, result: SimResult, *, straight_speed: float | None = None) -> None:
    """Speed against time: the actual speed, the limit ``v(rho)`` of the actual
    turn radius and, if given, the straight-line speed ``v0`` (u/s)."""
    tr = result.trace
    if straight_speed is not None:
        ax.axhline(straight_speed, color="grey", lw=0.8, ls=":", label=f"v0 = {straight_speed:g} u/s", zorder=2)
    ax.plot(
        tr.t,
        tr.speed_limit,
        color="tab:red",
        lw=2.6,
        alpha=0.45,
        label="limit v(ρ) at the actual turn radius",
        zorder=3,
    )
    ax.plot(tr.t, tr.speed, color="tab:blue", lw=1.1, label="actual speed", zorder=4)
    over = tr.speed > tr.speed_limit + SPEED_TOL
    if over.any():
        ax.fill_between(
            tr.t,
            tr.speed_limit,
            tr.speed,
            where=over,
            color="magenta",
            alpha=0.5,
            lw=0,
            label="above the limit",
            zorder=5,
        )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("speed (u/s)")
    ax.grid(True, alpha=0.3)


def draw_tracking(ax, result: SimResult) -> None:
    """Cross-track error (u) against time."""
    tr = result.trace
    ax.plot(tr.t, tr.cross_track_error, color="tab:purple", lw=1.0, label="cross-track error")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("cross-track error (u)")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)


def _zoom(ax, result: SimResult, path: Path, scene: Scene) -> None:
    """Frame the plan and the trajectory (with a margin) instead of the whole floor."""
    pts = [path.sample(1.0)]
    tr = result.trace
    ok = np.isfinite(tr.x) & np.isfinite(tr.y)
    if ok.any():
        pts.append(np.column_stack([tr.x[ok], tr.y[ok]]))
    xy = np.vstack(pts)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    span = float(max(hi[0] - lo[0], hi[1] - lo[1], 4.0 * scene.clearance))
    margin = 0.08 * span + scene.clearance
    cx, cy = 0.5 * (lo + hi)
    half = 0.5 * span + margin
    xmin, ymin, xmax, ymax = scene.bounds
    pad = 0.02 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(max(cx - half, xmin - pad), min(cx + half, xmax + pad))
    ax.set_ylim(max(cy - half, ymin - pad), min(cy + half, ymax + pad))


def plot_run(
    scene: Scene,
    path: Path,
    result: SimResult,
    out_png: str | os.PathLike,
    *,
    title: str | None = None,
    zoom: bool = True,
) -> None:
    """Draw a run to ``out_png``: left the scene, the plan, the driven
    trajectory and the events; right the speed against time with the limit.

    Parameters
    ----------
    scene, path : the world and the planned path
    result : the run (its trace gives the trajectory and the speeds)
    out_png : file to write
    title : figure title (default: scene name, planned and simulated times)
    zoom : frame the route rather than the whole floor
    """
    from matplotlib.figure import Figure  # not pyplot: no global backend switch (see planner.plot)

    fig = Figure(figsize=(15.0, 7.5))
    grid = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.25], height_ratios=[3.0, 1.0])
    ax_map = fig.add_subplot(grid[:, 0])
    ax_speed = fig.add_subplot(grid[0, 1])
    ax_track = fig.add_subplot(grid[1, 1], sharex=ax_speed)
    draw_scene(ax_map, scene)
    draw_path(ax_map, path, colour="tab:red", label=f"plan: {path.length:.2f} u, {result.planned_time:.2f} s")
    draw_trajectory(ax_map, result, label=f"driven: {result.distance:.2f} u, {result.time:.2f} s")
    draw_events(ax_map, result)
    if zoom:
        _zoom(ax_map, result, path, scene)
    ax_map.set_xlabel("x (u)")
    ax_map.set_ylabel("y (u)")
    ax_map.legend(loc="upper left", fontsize=8, framealpha=0.9)
    ax_map.set_title("trajectory over the plan")

    draw_speed(ax_speed, result, straight_speed=scene.speed.straight)
    top = max(
        scene.speed.straight,
        float(np.nanmax(result.trace.speed)) if len(result.trace) else 0.0,
    )
    ax_speed.set_ylim(0.0, 1.12 * top)
    ax_speed.set_xlim(0.0, 1.02 * max(result.time, 1e-9))
    draw_events(ax_speed, result, time_axis=True, ymax=1.06 * top)
    ax_speed.legend(loc="lower center", fontsize=8, framealpha=0.9, ncol=2)
    ax_speed.set_xlabel("")
    ax_speed.tick_params(labelbottom=False)
    draw_tracking(ax_track, result)
    ax_track.set_title(
        f"max cross-track error {result.max_tracking_error:.4f} u, min clearance "
        f"{_fmt(result.min_clearance)} u (required {scene.clearance:g} u)",
        fontsize=9,
    )
    ax_speed.set_title(
        f"speed: max {_fmt(np.nanmax(result.trace.speed) if len(result.trace) else math.nan)} u/s, "
        f"{result.rollovers} rollover(s), {result.overspeeds} overspeed(s)"
    )
    diff = (result.time - result.planned_time) / result.planned_time if result.planned_time > 0 else math.nan
    outcome = "goal reached" if result.reached_goal else result.end_reason
    fig.suptitle(
        title
        or (
            f"{scene.name}: planned {result.planned_time:.2f} s, simulated {result.time:.2f} s "
            f"({100.0 * diff:+.2f} %), {outcome}"
        )
    )
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)


def _fmt(value: float) -> str:
    return f"{value:.3f}" if math.isfinite(value) else "n/a"
