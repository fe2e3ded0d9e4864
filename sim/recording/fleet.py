"""Writing a fleet's run to one ``.rrd`` file: :func:`record_fleet`.

What it holds (entity paths), on the ``sim_time`` duration timeline:

* static: ``world`` (the y-flip), ``world/bounds``, ``world/obstacles/<name>``,
  ``world/hazard``, ``world/points`` (as in a single run) and, per robot,
  ``world/robots/<name>/plan`` (its planned path);
* per controller tick: ``world/robots/<name>`` (centre, radius, label),
  ``world/robots/<name>/trail`` (the path driven so far, every
  ``trail_stride`` ticks), ``metrics/speed/<name>`` (u/s) and
  ``metrics/separation`` (the least centre distance of any two robots, u)
  with ``metrics/separation_required``;
* events: ``events`` (TextLog naming the robot) and ``world/events`` (markers);
* a blueprint: the floor with every robot beside the separation plot, the
  speeds and the event log.

Lengths u, times s.
"""

from __future__ import annotations

import os
import pathlib

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from arcpath.planner.fleet import FleetPlan

from ..fleet import FleetSimResult
from .geometry import closed, hazard_strips, obstacle_strip
from .names import SIM_TIMELINE, duration_ns, partial_path, sanitize_name, unique_names
from .style import BOUNDS, EVENT_COLORS, EVENT_DEFAULT, GREY, HAZARD, POINT

__all__ = ["fleet_blueprint", "record_fleet", "robot_color"]


def robot_color(k: int) -> tuple[int, int, int, int]:
    """A distinct display colour (RGBA) for the ``k``-th robot (golden-angle hues)."""
    import colorsys

    r, g, b = colorsys.hsv_to_rgb((k * 0.618034) % 1.0, 0.75, 0.85)
    return (int(r * 255), int(g * 255), int(b * 255), 255)


def fleet_blueprint() -> rrb.Blueprint:
    """The floor with every robot beside the separation, the speeds and the events."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(name="Floor", origin="/", contents=["/world/**"]),
            rrb.Vertical(
                rrb.TimeSeriesView(
                    name="Least separation (u)",
                    origin="/metrics",
                    contents=["/metrics/separation", "/metrics/separation_required"],
                ),
                rrb.TimeSeriesView(name="Speed (u/s)", origin="/metrics/speed"),
                rrb.TextLogView(name="Events", origin="/events"),
                row_shares=[2, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=False,
    )


def record_fleet(
    path: str | os.PathLike,
    plan: FleetPlan,
    result: FleetSimResult,
    *,
    robot_radius: float | None = None,
    trail_stride: int = 6,
    plan_step: float = 1.0,
) -> pathlib.Path:
    """Write the fleet's run to ``path`` (an ``.rrd``); returns the path.

    The file is written under a temporary name and renamed when complete; a
    failure leaves ``<stem>.partial.rrd``.
    """
    final = pathlib.Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    temp = final.with_name(f"{final.name}.partial-{os.getpid()}")
    radius = robot_radius if robot_radius is not None else 2.0
    rec = rr.RecordingStream("arcpath", send_properties=True)
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    rec.save(temp, default_blueprint=fleet_blueprint())
    rec.send_recording_name(final.stem)
    try:
        _write(rec, plan, result, radius, trail_stride, plan_step)
        rec.flush()
        rec.disconnect()
    except BaseException:
        rec.disconnect()
        temp.replace(partial_path(final))
        raise
    temp.replace(final)
    return final


def _write(
    rec: rr.RecordingStream, plan: FleetPlan, result: FleetSimResult, radius: float, stride: int, plan_step: float
) -> None:
    scene = plan.scene
    log = rec.log
    log("world", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
    xmin, ymin, xmax, ymax = scene.bounds
    log(
        "world/bounds",
        rr.LineStrips2D(
            [closed([(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)])],
            colors=[BOUNDS],
            radii=rr.Radius.ui_points(1.0),
            draw_order=5.0,
        ),
        static=True,
    )
    for ob, name in zip(scene.obstacles, unique_names(ob.name for ob in scene.obstacles)):
        log(
            f"world/obstacles/{name}",
            rr.LineStrips2D([obstacle_strip(ob, 0.5)], colors=[GREY], radii=rr.Radius.ui_points(1.5), draw_order=20.0),
            static=True,
        )
    hazard = hazard_strips(scene, 0.5)
    if hazard:
        log(
            "world/hazard",
            rr.LineStrips2D(hazard, colors=[HAZARD] * len(hazard), radii=rr.Radius.ui_points(1.0), draw_order=10.0),
            static=True,
        )
    if scene.points:
        log(
            "world/points",
            rr.Points2D(
                [p for _, p in scene.points],
                labels=[n for n, _ in scene.points],
                colors=[POINT] * len(scene.points),
                radii=rr.Radius.ui_points(4.0),
                show_labels=True,
                draw_order=50.0,
            ),
            static=True,
        )
    names = unique_names(r.name for r in result.robots)
    trajs = {t.name: t for t in plan.trajectories}
    events: list[tuple[float, str, tuple[float, float], str]] = []
    for k, (r, name) in enumerate(zip(result.robots, names)):
        color = robot_color(k)
        base = f"world/robots/{name}"
        log(
            f"{base}/plan",
            rr.LineStrips2D(
                [trajs[r.name].path.sample(plan_step)], colors=[color], radii=rr.Radius.ui_points(1.0), draw_order=30.0
            ),
            static=True,
        )
        log(f"metrics/speed/{name}", rr.SeriesLines(names=[r.name], colors=[color], widths=[1.5]), static=True)
        tr = r.trace
        if tr["t"].size == 0:
            continue
        times = [rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(tr["t"]))]
        xy = np.column_stack([tr["x"], tr["y"]])
        n = xy.shape[0]
        log(
            base,
            rr.Points2D.from_fields(colors=[color], labels=[r.name], show_labels=True, draw_order=60.0),
            static=True,
        )
        rec.send_columns(
            base, indexes=times, columns=rr.Points2D.columns(positions=xy, radii=np.full(n, radius, dtype=np.float32))
        )
        rec.send_columns(f"metrics/speed/{name}", indexes=times, columns=rr.Scalars.columns(scalars=tr["speed"]))
        log(
            f"{base}/trail",
            rr.LineStrips2D.from_fields(colors=[color], radii=rr.Radius.ui_points(1.0), draw_order=40.0),
            static=True,
        )
        for i in range(stride, n + stride, stride):
            j = min(i, n)
            rec.set_time(SIM_TIMELINE, duration=float(tr["t"][j - 1]))
            log(f"{base}/trail", rr.LineStrips2D([xy[: j : max(1, stride // 2)]]))
        for e in r.events:
            what = ", ".join(
                f"{key}={v:.4g}" if isinstance(v, float) else f"{key}={v}"
                for key, v in e.details.items()
                if key != "robot"
            )
            events.append((e.t, e.kind, e.position, f"{r.name}: {e.kind} at t={e.t:.3f} s ({what})"))
    sep = result.separation
    if sep["t"].size:
        finite = np.isfinite(sep["min_distance"])
        times = [rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(sep["t"][finite]))]
        log(
            "metrics/separation",
            rr.SeriesLines(names=["least separation (u)"], colors=[(40, 110, 230, 255)]),
            static=True,
        )
        log(
            "metrics/separation_required",
            rr.SeriesLines(names=["required (u)"], colors=[(220, 40, 40, 255)]),
            static=True,
        )
        rec.send_columns(
            "metrics/separation", indexes=times, columns=rr.Scalars.columns(scalars=sep["min_distance"][finite])
        )
        rec.send_columns(
            "metrics/separation_required",
            indexes=times,
            columns=rr.Scalars.columns(scalars=np.full(int(finite.sum()), plan.separation)),
        )
    events.sort(key=lambda e: e[0])
    for t, kind, pos, text in events:
        rec.set_time(SIM_TIMELINE, duration=float(t))
        level = rr.TextLogLevel.INFO if kind == "goal" else rr.TextLogLevel.WARN
        log("events", rr.TextLog(text, level=level))
        log(
            f"world/events/{sanitize_name(kind)}",
            rr.Points2D(
                [pos], colors=[EVENT_COLORS.get(kind, EVENT_DEFAULT)], radii=rr.Radius.ui_points(5.0), draw_order=70.0
            ),
        )
