"""Rerun recordings of simulated runs: the one module in arcpath that calls rerun.

A run is written headless to an ``.rrd`` file that the Rerun viewer (``rerun
FILE.rrd``) replays. Lengths are scene units (u), times seconds (s) on the
``sim_time`` duration timeline, angles radians.

What a recording holds (entity paths):

* static: ``world`` (a y-flip so +y points up in the 2D view),
  ``world/bounds``, ``world/obstacles/<name>``, ``world/hazard`` (obstacles
  grown by the clearance, display only), ``world/points``, ``world/plan``,
  ``plan/time`` (planned time, s, a static scalar) and ``plan/summary``;
* per physics step on ``sim_time``: ``world/robot`` (centre, radius),
  ``world/robot/heading``, ``metrics/<name>`` for every trace series;
* ``world/trail/<k>``: the driven path as polylines, one entity per
  :attr:`RecordingParams.trail_segment_points` trail points, each growing
  every :attr:`RecordingParams.trail_update_points` points (the file grows
  linearly with the run);
* events: ``events`` (TextLog, WARN) and ``world/events`` (markers);
* a default blueprint: the world beside the time series and the event log.

:class:`RunRecorder` writes under a temporary name and renames the file when
the run ends: ``finish()`` gives the final name, ``abort()`` a
``<stem>.partial.rrd`` one. :func:`read_recording` reads a file back (from the
file, not from memory) for tests and reports.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import pathlib
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Iterable, Literal, Mapping, Sequence, overload

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader
from shapely.geometry import Point as _ShapelyPoint
from shapely.geometry import Polygon as _ShapelyPolygon
from shapely.ops import unary_union

from arcpath.planner.errors import EXIT_INPUT, ArcpathError
from arcpath.planner.geometry import Path
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene

from .types import STEP_KEYS

__all__ = [
    "SIM_TIMELINE",
    "STEP_KEYS",
    "RecordingParams",
    "RecordingSummary",
    "ReplayError",
    "RunRecorder",
    "TextRow",
    "default_recording_path",
    "read_recording",
    "replay",
    "sanitize_name",
    "viewer_command",
]

#: Name of the duration timeline every per-step row is logged on.
SIM_TIMELINE = "sim_time"

# STEP_KEYS (from sim.types) are the keys RunRecorder.log_steps requires; all
# but t, x, y and heading become metrics/<key> scalar series.
_POSE_KEYS = ("t", "x", "y", "heading")

_SAFE_CHARS = re.compile(r"[^A-Za-z0-9_.-]")

# Display colours (RGBA) and 2D draw orders (higher is drawn on top).
_GREY = (110, 110, 110, 255)
_BOUNDS = (60, 60, 60, 255)
_HAZARD = (255, 150, 40, 200)
_PLAN = (40, 110, 230, 255)
_TRAIL = (30, 160, 80, 255)
_ROBOT = (220, 40, 40, 255)
_POINT = (20, 20, 20, 255)
_EVENT_COLORS = {
    "rollover": (200, 0, 200, 255),
    "collision": (230, 0, 0, 255),
    "clearance": (255, 120, 0, 255),
    "fault": (120, 0, 200, 255),
}
_EVENT_DEFAULT = (230, 190, 0, 255)
_SERIES_STYLE = {
    "speed": ("speed (u/s)", (40, 110, 230, 255)),
    "speed_limit": ("speed limit (u/s)", (220, 40, 40, 255)),
    "turn_radius": ("turn radius (u)", (90, 90, 90, 255)),
    "cross_track_error": ("cross-track error (u)", (150, 60, 200, 255)),
    "clearance": ("clearance (u)", (30, 160, 80, 255)),
    "clearance_required": ("required clearance (u)", (220, 40, 40, 255)),
    "wheel_left": ("left wheel (u/s)", (0, 150, 150, 255)),
    "wheel_right": ("right wheel (u/s)", (200, 120, 0, 255)),
}


class ReplayError(ArcpathError):
    """A recording cannot be shown here (missing file, no display, no viewer)."""

    exit_code = EXIT_INPUT


@dataclass(frozen=True, slots=True)
class RecordingParams:
    """How densely a recording samples what it draws.

    Attributes
    ----------
    plan_step : u
        Spacing of the points drawn along the planned path (arcs are polylines).
    circle_step : u
        Spacing of the points drawn around circular obstacles and hazard zones.
    trail_stride : steps
        Keep one trail point every this many physics steps (the robot marker
        itself is logged at every step).
    trail_update_points : points
        A trail entity gets a new (longer) row every this many trail points.
    trail_segment_points : points
        Trail points per ``world/trail/<k>`` entity; bounds the size of a row.
    heading_length : robot radii
        Length of the heading arrow.
    """

    plan_step: float = 0.5
    circle_step: float = 0.5
    trail_stride: int = 10
    trail_update_points: int = 8
    trail_segment_points: int = 100
    heading_length: float = 2.0

    def __post_init__(self) -> None:
        for name in ("plan_step", "circle_step", "heading_length"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"RecordingParams.{name} must be finite and > 0, got {value}")
        for name in ("trail_stride", "trail_update_points", "trail_segment_points"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"RecordingParams.{name} must be an integer >= 1, got {value!r}")
        if self.trail_update_points > self.trail_segment_points:
            raise ValueError(
                "RecordingParams.trail_update_points must be <= trail_segment_points, got "
                f"{self.trail_update_points} > {self.trail_segment_points}"
            )


# --------------------------------------------------------------------------- names


def sanitize_name(name: str) -> str:
    """``name`` with every character outside ``[A-Za-z0-9_.-]`` replaced by ``_``.

    Never empty and never only dots, so it is safe as one file-name or
    entity-path part (it can hold no path separator).
    """
    safe = _SAFE_CHARS.sub("_", str(name))
    if not safe.strip("."):
        safe = safe.replace(".", "_") or "_"
    return safe


def default_recording_path(
    logs_dir: str | os.PathLike,
    scene_name: str,
    route_labels: Sequence[str],
    objective: str,
    now: _dt.datetime | None = None,
) -> pathlib.Path:
    """``<logs_dir>/<scene>-<route>-<objective>-<YYYYmmddTHHMMSSZ>.rrd``.

    Parameters
    ----------
    logs_dir : directory (not created here)
    scene_name, objective : str
        Sanitised with :func:`sanitize_name`.
    route_labels : sequence of str
        Route point labels, joined with no separator, then sanitised.
    now : datetime, optional
        The run's time; naive values are taken as UTC. Defaults to now.
    """
    if now is None:
        now = _dt.datetime.now(_dt.timezone.utc)
    elif now.tzinfo is None:
        now = now.replace(tzinfo=_dt.timezone.utc)
    stamp = now.astimezone(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    route = "".join(str(label) for label in route_labels)
    parts = [sanitize_name(scene_name), sanitize_name(route), sanitize_name(objective), stamp]
    return pathlib.Path(logs_dir) / ("-".join(parts) + ".rrd")


def _partial_path(final_path: pathlib.Path) -> pathlib.Path:
    """Where an aborted run ends up: ``<stem>.partial.rrd`` next to ``final_path``."""
    stem = final_path.name[: -len(".rrd")] if final_path.name.endswith(".rrd") else final_path.name
    return final_path.with_name(stem + ".partial.rrd")


# --------------------------------------------------------------------------- geometry for display


def _circle_strip(center: tuple[float, float], radius: float, step: float) -> np.ndarray:
    """Closed polyline (N+1, 2) around a circle, points at most ``step`` u apart."""
    n = max(16, math.ceil(2.0 * math.pi * radius / step))
    a = np.linspace(0.0, 2.0 * math.pi, n + 1)
    pts = np.column_stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)])
    pts[-1] = pts[0]
    return pts


def _closed(vertices: Iterable[Sequence[float]]) -> np.ndarray:
    pts = np.asarray(list(vertices), dtype=float).reshape(-1, 2)
    return np.vstack([pts, pts[:1]])


def _obstacle_strip(ob: Any, step: float) -> np.ndarray:
    if isinstance(ob, PolygonObstacle):
        return _closed(ob.vertices)
    if isinstance(ob, CircleObstacle):
        return _circle_strip(ob.center, ob.radius, step)
    raise TypeError(f"unknown obstacle type {type(ob).__name__}")


def _hazard_strips(scene: Scene, step: float) -> list[np.ndarray]:
    """Outlines of the obstacles grown by the clearance (display only, via shapely)."""
    d = scene.clearance
    if d <= 0.0 or not scene.obstacles:
        return []

    def quad_segs(radius: float) -> int:  # segments per quarter circle, at most ``step`` u long
        return max(8, math.ceil(math.pi * radius / (2.0 * step)))

    shapes = []
    for ob in scene.obstacles:
        if isinstance(ob, PolygonObstacle):
            shapes.append(_ShapelyPolygon(ob.vertices).buffer(d, quad_segs=quad_segs(d)))
        else:
            r = ob.radius + d
            shapes.append(_ShapelyPoint(ob.center).buffer(r, quad_segs=quad_segs(r)))
    merged = unary_union(shapes)
    strips: list[np.ndarray] = []
    for poly in getattr(merged, "geoms", [merged]):
        if poly.is_empty:
            continue
        strips.append(np.asarray(poly.exterior.coords, dtype=float))
        strips.extend(np.asarray(ring.coords, dtype=float) for ring in poly.interiors)
    return strips


def _unique_names(names: Iterable[str]) -> list[str]:
    """Sanitised names, made distinct with ``-2``, ``-3``... suffixes."""
    out: list[str] = []
    seen: set[str] = set()
    for name in names:
        base = sanitize_name(name)
        candidate, k = base, 2
        while candidate in seen:
            candidate, k = f"{base}-{k}", k + 1
        seen.add(candidate)
        out.append(candidate)
    return out


def _blueprint() -> rrb.Blueprint:
    def series(name: str, *keys: str) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(name=name, origin="/metrics", contents=[f"/metrics/{k}" for k in keys])

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(name="World", origin="/", contents=["/world/**"]),
            rrb.Vertical(
                series("Speed vs limit (u/s)", "speed", "speed_limit"),
                series("Clearance (u)", "clearance", "clearance_required"),
                series("Cross-track error (u)", "cross_track_error"),
                rrb.Tabs(
                    series("Wheels (u/s)", "wheel_left", "wheel_right"),
                    series("Turn radius (u)", "turn_radius"),
                ),
                rrb.TextLogView(name="Events", origin="/events"),
                row_shares=[3, 2, 2, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=False,
    )


@overload
def _ns(t: float) -> np.timedelta64: ...
@overload
def _ns(t: np.ndarray) -> np.ndarray: ...
def _ns(t: np.ndarray | float) -> np.ndarray | np.timedelta64:
    """Seconds to integer nanoseconds (rounded), as timedelta64[ns]
    (a numpy scalar for a float, an array for an array)."""
    return np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64).astype("timedelta64[ns]")


# --------------------------------------------------------------------------- recorder


class RunRecorder:
    """Write one simulated run to an ``.rrd`` file, headless.

    Parameters
    ----------
    final_path : path
        Where the finished recording goes. Until :meth:`finish` the data is
        written to ``<final_path>.partial-<pid>`` in the same directory (the
        directory is created if missing).
    application_id : str
        Rerun application id (the viewer groups recordings and blueprints by it).
    recording_name : str, optional
        Shown by the viewer; defaults to the final file's stem.
    params : RecordingParams, optional

    Use :meth:`log_static` once, then :meth:`log_steps` and :meth:`log_event`
    in time order, then :meth:`finish` (or :meth:`abort`). As a context manager
    an exception inside the block aborts the recording and propagates; a clean
    exit finishes it if nothing else did.
    """

    def __init__(
        self,
        final_path: str | os.PathLike,
        *,
        application_id: str = "arcpath",
        recording_name: str | None = None,
        params: RecordingParams | None = None,
    ) -> None:
        self.final_path = pathlib.Path(final_path)
        self.params = params if params is not None else RecordingParams()
        self.final_path.parent.mkdir(parents=True, exist_ok=True)
        self.temp_path = self.final_path.with_name(f"{self.final_path.name}.partial-{os.getpid()}")
        self._rec = rr.RecordingStream(application_id, send_properties=True)
        self._rec.set_log_time_enabled(False)
        self._rec.set_log_tick_enabled(False)
        self._rec.save(self.temp_path, default_blueprint=_blueprint())
        self._rec.send_recording_name(recording_name or self.final_path.stem)
        self._closed: pathlib.Path | None = None
        self._robot_radius: float | None = None
        self._clearance: float | None = None
        self._steps = 0
        self._t_first: float | None = None
        self._t_last: float | None = None
        self._last_pose: tuple[float, float] | None = None
        # trail state: the points of the open trail entity and its index
        self._trail_seg = 0
        self._trail_pts: list[tuple[float, float]] = []
        self._trail_logged = 0  # points of the open entity already written in a row
        self._trail_seg_styled = -1  # last trail entity given its static style
        self._events: list[tuple[float, str, tuple[float, float]]] = []

    # -- context manager ------------------------------------------------------

    def __enter__(self) -> "RunRecorder":
        return self

    def __exit__(self, exc_type, exc, tb) -> Literal[False]:
        if self._closed is None:
            if exc_type is None:
                self.finish()
            else:
                self.abort(f"{exc_type.__name__}: {exc}")
        return False

    # -- properties -----------------------------------------------------------

    @property
    def steps_logged(self) -> int:
        """Physics steps logged so far."""
        return self._steps

    @property
    def closed_path(self) -> pathlib.Path | None:
        """The file's name after :meth:`finish`/:meth:`abort`, else ``None``."""
        return self._closed

    def _require_open(self) -> None:
        if self._closed is not None:
            raise RuntimeError(f"recording already closed ({self._closed})")

    # -- static content -------------------------------------------------------

    def log_static(self, scene: Scene, path: Path, robot_radius: float, planned_time: float) -> None:
        """Log the scene, the planned path and the planned time (s), all static.

        Parameters
        ----------
        scene : Scene
        path : Path
            The planned path; arcs are drawn as polylines every ``plan_step`` u.
        robot_radius : u, > 0
        planned_time : s, >= 0
        """
        self._require_open()
        if not (math.isfinite(robot_radius) and robot_radius > 0):
            raise ValueError(f"robot_radius must be finite and > 0, got {robot_radius}")
        if not (math.isfinite(planned_time) and planned_time >= 0):
            raise ValueError(f"planned_time must be finite and >= 0, got {planned_time}")
        self._robot_radius = float(robot_radius)
        self._clearance = float(scene.clearance)
        p = self.params
        rec = self._rec
        log = rec.log

        # The 2D view draws +y downwards; mirror the world so +y points up.
        log("world", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
        xmin, ymin, xmax, ymax = scene.bounds
        log(
            "world/bounds",
            rr.LineStrips2D([_closed([(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)])],
                            colors=[_BOUNDS], radii=rr.Radius.ui_points(1.0), draw_order=5.0),
            static=True,
        )
        names = _unique_names(ob.name for ob in scene.obstacles)
        for ob, name in zip(scene.obstacles, names):
            log(
                f"world/obstacles/{name}",
                rr.LineStrips2D([_obstacle_strip(ob, p.circle_step)], colors=[_GREY],
                                radii=rr.Radius.ui_points(1.5), labels=[ob.name], show_labels=False,
                                draw_order=20.0),
                static=True,
            )
        hazard = _hazard_strips(scene, p.circle_step)
        if hazard:
            log(
                "world/hazard",
                rr.LineStrips2D(hazard, colors=[_HAZARD] * len(hazard), radii=rr.Radius.ui_points(1.0),
                                draw_order=10.0),
                static=True,
            )
        if scene.points:
            log(
                "world/points",
                rr.Points2D([pt for _, pt in scene.points], labels=[n for n, _ in scene.points],
                            colors=[_POINT] * len(scene.points), radii=rr.Radius.ui_points(4.0),
                            show_labels=True, draw_order=50.0),
                static=True,
            )
        if path.segments:
            log(
                "world/plan",
                rr.LineStrips2D([path.sample(p.plan_step)], colors=[_PLAN], radii=rr.Radius.ui_points(1.5),
                                draw_order=30.0),
                static=True,
            )
        log("plan/time", rr.Scalars([float(planned_time)]), static=True)
        summary = (
            f"# Plan\n\n"
            f"* scene: `{scene.name}`\n"
            f"* planned time: {planned_time:.4f} s\n"
            f"* path length: {path.length:.4f} u in {len(path.segments)} segments\n"
            f"* clearance: {scene.clearance:g} u, min turn radius: {scene.min_turn_radius:g} u\n"
            f"* robot radius: {robot_radius:g} u\n"
        )
        log("plan/summary", rr.TextDocument(summary, media_type=rr.MediaType.MARKDOWN), static=True)
        for key, (label, color) in _SERIES_STYLE.items():
            log(f"metrics/{key}", rr.SeriesLines(names=[label], colors=[color], widths=[1.5]), static=True)

    # -- per-step trace -------------------------------------------------------

    def log_steps(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Log a batch of physics steps (one row per step, on ``sim_time``).

        Parameters
        ----------
        chunk : mapping of 1-D arrays, all the same length
            Every key of :data:`STEP_KEYS`: ``t`` (s, non-decreasing, not before
            the previous batch), ``x``, ``y`` (u), ``heading`` (rad), ``speed``,
            ``speed_limit``, ``wheel_left``, ``wheel_right`` (u/s),
            ``turn_radius`` (u, capped by the caller), ``cross_track_error``,
            ``clearance`` (u). Extra numeric keys are logged as
            ``metrics/<key>`` as well.
        """
        self._require_open()
        if self._robot_radius is None:
            raise RuntimeError("log_static() must be called before log_steps()")
        cols = _validate_chunk(chunk, self._t_last)
        t = cols["t"]
        n = t.size
        if n == 0:
            return
        rec = self._rec
        times = [rr.TimeColumn(SIM_TIMELINE, duration=_ns(t))]
        xy = np.column_stack([cols["x"], cols["y"]])
        rec.send_columns(
            "world/robot",
            indexes=times,
            columns=rr.Points2D.columns(positions=xy, radii=np.full(n, self._robot_radius, dtype=np.float32)),
            strict=True,
        )
        length = self.params.heading_length * self._robot_radius
        vec = length * np.column_stack([np.cos(cols["heading"]), np.sin(cols["heading"])])
        rec.send_columns(
            "world/robot/heading",
            indexes=times,
            columns=rr.Arrows2D.columns(origins=xy, vectors=vec),
            strict=True,
        )
        for key, values in cols.items():
            if key in _POSE_KEYS:
                continue
            rec.send_columns(
                f"metrics/{sanitize_name(key)}",
                indexes=times,
                columns=rr.Scalars.columns(scalars=values),
                strict=True,
            )
        if self._t_first is None:
            self._t_first = float(t[0])
            self._log_robot_style()
        self._trail(t, xy)
        self._steps += n
        self._t_last = float(t[-1])
        self._last_pose = (float(xy[-1, 0]), float(xy[-1, 1]))

    def _log_robot_style(self) -> None:
        self._rec.log("world/robot", rr.Points2D.from_fields(colors=[_ROBOT], draw_order=60.0), static=True)
        self._rec.log(
            "world/robot/heading",
            rr.Arrows2D.from_fields(colors=[_ROBOT], radii=rr.Radius.ui_points(1.5), draw_order=61.0),
            static=True,
        )

    def _trail(self, t: np.ndarray, xy: np.ndarray) -> None:
        """Append trail points (every ``trail_stride`` global steps) and log grown rows."""
        p = self.params
        first = (-self._steps) % p.trail_stride  # index in this batch of the next strided step
        idx = np.arange(first, t.size, p.trail_stride)
        rows_t: list[float] = []
        rows: list[np.ndarray] = []
        for i in idx:
            self._trail_pts.append((float(xy[i, 0]), float(xy[i, 1])))
            full = len(self._trail_pts) >= p.trail_segment_points + 1
            if full or (len(self._trail_pts) - self._trail_logged) >= p.trail_update_points:
                rows_t.append(float(t[i]))
                rows.append(np.asarray(self._trail_pts))
                self._trail_logged = len(self._trail_pts)
            if full:
                self._send_trail_rows(rows_t, rows)
                rows_t, rows = [], []
                self._trail_seg += 1
                self._trail_pts = [self._trail_pts[-1]]
                self._trail_logged = 1
        self._send_trail_rows(rows_t, rows)

    def _send_trail_rows(self, rows_t: list[float], rows: list[np.ndarray]) -> None:
        if not rows:
            return
        entity = f"world/trail/{self._trail_seg:05d}"
        self._rec.send_columns(
            entity,
            indexes=[rr.TimeColumn(SIM_TIMELINE, duration=_ns(np.asarray(rows_t)))],
            columns=rr.LineStrips2D.columns(strips=rows),
            strict=True,
        )
        if self._trail_seg_styled != self._trail_seg:
            self._rec.log(
                entity,
                rr.LineStrips2D.from_fields(colors=[_TRAIL], radii=rr.Radius.ui_points(1.5), draw_order=40.0),
                static=True,
            )
            self._trail_seg_styled = self._trail_seg

    # -- events ---------------------------------------------------------------

    def log_event(self, event: Any) -> None:
        """Log a monitor event: a WARN TextLog on ``events`` and a marker on ``world/events``.

        ``event`` needs ``t`` (s), ``kind`` (str), ``position`` (x, y in u) and
        ``details`` (mapping). The marker row at ``t`` shows every event so far.
        """
        self._require_open()
        t = float(event.t)
        if not math.isfinite(t):
            raise ValueError(f"event time must be finite, got {event.t}")
        kind = str(event.kind)
        x, y = (float(v) for v in event.position)
        details = dict(getattr(event, "details", {}) or {})
        detail_text = ", ".join(f"{k}={_fmt(v)}" for k, v in details.items())
        text = f"{kind} at t={t:.3f} s, ({x:.3f}, {y:.3f})" + (f": {detail_text}" if detail_text else "")
        self._events.append((t, kind, (x, y)))
        shown = sorted((e for e in self._events if e[0] <= t), key=lambda e: e[0])
        rec = self._rec
        rec.set_time(SIM_TIMELINE, duration=_ns(t))
        rec.log("events", rr.TextLog(text, level=rr.TextLogLevel.WARN), strict=True)
        rec.log(
            "world/events",
            rr.Points2D(
                [e[2] for e in shown],
                labels=[e[1] for e in shown],
                colors=[_EVENT_COLORS.get(e[1], _EVENT_DEFAULT) for e in shown],
                radii=rr.Radius.ui_points(6.0),
                draw_order=70.0,
            ),
            strict=True,
        )

    # -- closing --------------------------------------------------------------

    def _close_trail(self) -> None:
        """Write the open trail entity's last row, ending at the last logged step."""
        if self._last_pose is None or self._t_last is None:
            return
        if not self._trail_pts or self._trail_pts[-1] != self._last_pose:
            if len(self._trail_pts) >= self.params.trail_segment_points + 1:  # open entity is full
                self._trail_seg += 1
                self._trail_pts = [self._trail_pts[-1]]
                self._trail_logged = 1
            self._trail_pts.append(self._last_pose)
        if len(self._trail_pts) > self._trail_logged and len(self._trail_pts) >= 2:
            self._send_trail_rows([self._t_last], [np.asarray(self._trail_pts)])
            self._trail_logged = len(self._trail_pts)

    def _close(self, target: pathlib.Path) -> pathlib.Path:
        self._close_trail()
        if self._t_first is not None and self._t_last is not None and self._clearance is not None:
            self._rec.send_columns(
                "metrics/clearance_required",
                indexes=[rr.TimeColumn(SIM_TIMELINE, duration=_ns(np.array([self._t_first, self._t_last])))],
                columns=rr.Scalars.columns(scalars=np.full(2, self._clearance)),
                strict=True,
            )
        self._rec.flush()
        self._rec.disconnect()  # finalises the file sink: footer written, file closed
        os.replace(self.temp_path, target)
        self._closed = target
        return target

    def finish(self) -> pathlib.Path:
        """Flush, close and rename to ``final_path``; returns it (again if already finished)."""
        if self._closed is not None:
            if self._closed == self.final_path:
                return self._closed
            raise RuntimeError(f"recording was aborted ({self._closed}); cannot finish it")
        return self._close(self.final_path)

    def abort(self, reason: str) -> pathlib.Path:
        """Log ``reason`` (ERROR), close and rename to ``<stem>.partial.rrd``; returns that path."""
        if self._closed is not None:
            raise RuntimeError(f"recording already closed ({self._closed})")
        self._rec.set_time(SIM_TIMELINE, duration=_ns(self._t_last if self._t_last is not None else 0.0))
        self._rec.log("events", rr.TextLog(f"run aborted: {reason}", level=rr.TextLogLevel.ERROR))
        return self._close(_partial_path(self.final_path))


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _validate_chunk(chunk: Mapping[str, Any], t_prev: float | None) -> dict[str, np.ndarray]:
    missing = [k for k in STEP_KEYS if k not in chunk]
    if missing:
        raise ValueError(f"log_steps: missing keys {missing} (need {list(STEP_KEYS)})")
    cols: dict[str, np.ndarray] = {}
    n = None
    for key in list(STEP_KEYS) + [k for k in chunk if k not in STEP_KEYS]:
        arr = np.asarray(chunk[key], dtype=float)
        if arr.ndim != 1:
            raise ValueError(f"log_steps: {key!r} must be 1-D, got shape {arr.shape}")
        if n is None:
            n = arr.size
        elif arr.size != n:
            raise ValueError(f"log_steps: {key!r} has {arr.size} values, 't' has {n}")
        cols[key] = arr
    t = cols["t"]
    for key in _POSE_KEYS:
        if not np.all(np.isfinite(cols[key])):
            raise ValueError(f"log_steps: {key!r} must be finite")
    if t.size:
        if np.any(np.diff(t) < 0):
            raise ValueError("log_steps: 't' must be non-decreasing")
        if t_prev is not None and t[0] < t_prev:
            raise ValueError(f"log_steps: batch starts at t={t[0]} s, before the previous batch's end {t_prev} s")
    return cols


# --------------------------------------------------------------------------- reading back


@dataclass(frozen=True, slots=True)
class TextRow:
    """One TextLog row: time (s, ``nan`` if static), level and text."""

    t: float
    level: str
    text: str


def _entity(path: str) -> str:
    """Canonical entity path: a leading ``/``, no trailing one."""
    return "/" + str(path).strip("/")


@dataclass(frozen=True, slots=True)
class RecordingSummary:
    """What an ``.rrd`` file holds, read back with :class:`rerun.chunk.RrdReader`.

    Attributes
    ----------
    path : file read
    application_id, recording_id : str
        Of the (first) recording store.
    blueprints : int
        Blueprint stores in the file.
    entities : tuple of str
        Entity paths (``/world/robot``...), sorted.
    components : mapping entity -> tuple of component ids (``Points2D:positions``...)
    rows : mapping entity -> int
        Rows on the ``sim_time`` timeline (static rows not counted).
    time_points : mapping entity -> int
        Distinct ``sim_time`` values.
    static_entities : frozenset of str
        Entities with any static row.
    views : tuple of (kind, name, origin)
        Views of the (first) blueprint, e.g. ``("2D", "World", "/")``.
    """

    path: pathlib.Path
    application_id: str
    recording_id: str
    blueprints: int
    entities: tuple[str, ...]
    components: Mapping[str, tuple[str, ...]]
    rows: Mapping[str, int]
    time_points: Mapping[str, int]
    static_entities: frozenset[str]
    views: tuple[tuple[str, str, str], ...]
    _batches: Mapping[str, tuple[pa.RecordBatch, ...]] = field(repr=False, compare=False)

    def has(self, entity: str) -> bool:
        """Whether ``entity`` (with or without the leading ``/``) is in the file."""
        return _entity(entity) in self.components

    def column(self, entity: str, component: str) -> tuple[np.ndarray, np.ndarray, pa.Array]:
        """One component of one entity over time.

        Returns
        -------
        t : (R,) s, ``nan`` for static rows; rows sorted by time (static first)
        lengths : (R,) int, instances in each row
        values : pyarrow array of all instances, row after row
        """
        ent = _entity(entity)
        if ent not in self._batches:
            raise KeyError(f"{ent}: not in {self.path} (entities: {', '.join(self.entities)})")
        ts, lens, vals = [], [], []
        for batch in self._batches[ent]:
            names = batch.schema.names
            if component not in names:
                continue
            col = batch.column(names.index(component))
            keep = np.asarray(col.is_valid())
            if not keep.any():
                continue
            if SIM_TIMELINE in names:
                tcol = batch.column(names.index(SIM_TIMELINE)).cast(pa.int64())
                t = tcol.to_numpy(zero_copy_only=False).astype(float) / 1e9
            else:
                t = np.full(batch.num_rows, np.nan)
            col = col.filter(pa.array(keep))
            ts.append(t[keep])
            lens.append(np.asarray(pc.list_value_length(col).to_numpy(zero_copy_only=False), dtype=int))
            vals.append(col.flatten())
        if not ts:
            raise KeyError(f"{ent}: no {component!r} (has {', '.join(self.components[ent])})")
        t = np.concatenate(ts)
        lengths = np.concatenate(lens)
        values = pa.concat_arrays(vals)
        order = np.argsort(np.where(np.isnan(t), -np.inf, t), kind="stable")
        if np.any(order != np.arange(order.size)):
            starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
            take: np.ndarray | list[int] = np.concatenate([np.arange(starts[i], starts[i] + lengths[i]) for i in order]) if order.size else []
            values = values.take(pa.array(take, type=pa.int64()))
            t, lengths = t[order], lengths[order]
        return t, lengths, values

    def scalars(self, entity: str) -> tuple[np.ndarray, np.ndarray]:
        """Temporal ``Scalars`` rows of ``entity``: (t in s, values), sorted by time."""
        t, lengths, values = self.column(entity, "Scalars:scalars")
        temporal = ~np.isnan(t)
        if np.any(lengths != 1):
            raise ValueError(f"{_entity(entity)}: expected one scalar per row")
        v = values.to_numpy(zero_copy_only=False).astype(float)
        return t[temporal], v[temporal]

    def static_scalar(self, entity: str) -> float:
        """The static ``Scalars`` value of ``entity`` (e.g. ``plan/time``)."""
        t, lengths, values = self.column(entity, "Scalars:scalars")
        static = np.flatnonzero(np.isnan(t))
        if static.size == 0:
            raise KeyError(f"{_entity(entity)}: no static scalar")
        starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
        return float(values[int(starts[static[-1]])].as_py())

    def positions(self, entity: str = "world/robot", component: str = "Points2D:positions") -> tuple[np.ndarray, np.ndarray]:
        """One-point-per-row temporal positions: (t in s, (R, 2) u)."""
        t, lengths, values = self.column(entity, component)
        temporal = ~np.isnan(t)
        if np.any(lengths[temporal] != 1):
            raise ValueError(f"{_entity(entity)}: expected one position per row")
        starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(int)
        xy = values.flatten().to_numpy(zero_copy_only=False).astype(float).reshape(-1, 2)
        return t[temporal], xy[starts[temporal]]

    def strips(self, entity: str) -> tuple[np.ndarray, list[list[np.ndarray]]]:
        """``LineStrips2D`` rows of ``entity``: (t in s, per row a list of (N, 2) polylines)."""
        t, lengths, values = self.column(entity, "LineStrips2D:strips")
        flat = values.flatten().flatten().to_numpy(zero_copy_only=False).astype(float).reshape(-1, 2)
        per_strip = np.asarray(pc.list_value_length(values).to_numpy(zero_copy_only=False), dtype=int)
        strip_ends = np.cumsum(per_strip)
        out, k = [], 0
        for n in lengths:
            row = []
            for j in range(k, k + int(n)):
                row.append(flat[strip_ends[j] - per_strip[j]: strip_ends[j]])
            out.append(row)
            k += int(n)
        return t, out

    def texts(self, entity: str = "events") -> list[TextRow]:
        """``TextLog`` rows of ``entity`` in time order (static rows first)."""
        ent = _entity(entity)
        if ent not in self._batches:
            raise KeyError(f"{ent}: not in {self.path} (entities: {', '.join(self.entities)})")
        out: list[TextRow] = []
        for batch in self._batches[ent]:
            names = batch.schema.names
            if "TextLog:text" not in names:
                continue
            texts = batch.column(names.index("TextLog:text")).to_pylist()
            levels = (
                batch.column(names.index("TextLog:level")).to_pylist()
                if "TextLog:level" in names
                else [None] * batch.num_rows
            )
            if SIM_TIMELINE in names:
                tcol = batch.column(names.index(SIM_TIMELINE)).cast(pa.int64())
                t = tcol.to_numpy(zero_copy_only=False).astype(float) / 1e9
            else:
                t = np.full(batch.num_rows, np.nan)
            for ti, tx, lv in zip(t, texts, levels):
                for k, text in enumerate(tx or []):
                    level = lv[k] if lv and k < len(lv) else (lv[0] if lv else "")
                    out.append(TextRow(float(ti), str(level), str(text)))
        out.sort(key=lambda r: -math.inf if math.isnan(r.t) else r.t)
        return out


def _blueprint_views(reader: RrdReader) -> tuple[tuple[str, str, str], ...]:
    blueprints = reader.blueprints()
    if not blueprints:
        return ()
    views = []
    for chunk in reader.stream(store=blueprints[0]):
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if "ViewBlueprint:class_identifier" not in names:
            continue

        def first(name: str) -> str:
            if name not in names:
                return ""
            value = batch.column(names.index(name)).to_pylist()[-1]
            return str(value[0]) if value else ""

        views.append((first("ViewBlueprint:class_identifier"), first("ViewBlueprint:display_name"),
                      first("ViewBlueprint:space_origin")))
    return tuple(sorted(views))


def read_recording(path: str | os.PathLike) -> RecordingSummary:
    """Read an ``.rrd`` file's first recording store into a :class:`RecordingSummary`."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such recording")
    reader = RrdReader(path)
    stores = reader.recordings()
    if not stores:
        raise ValueError(f"{path}: no recording store")
    batches: dict[str, list[pa.RecordBatch]] = {}
    components: dict[str, set[str]] = {}
    rows: dict[str, int] = {}
    times: dict[str, set[int]] = {}
    static: set[str] = set()
    for chunk in reader.stream(store=stores[0]):
        ent = _entity(chunk.entity_path)
        batch = chunk.to_record_batch()
        batches.setdefault(ent, []).append(batch)
        comp = components.setdefault(ent, set())
        for f in batch.schema:
            md = f.metadata or {}
            if md.get(b"rerun:kind") == b"data":
                comp.add(f.name)
        rows.setdefault(ent, 0)
        times.setdefault(ent, set())
        if chunk.is_static:
            static.add(ent)
        elif SIM_TIMELINE in batch.schema.names:
            rows[ent] += batch.num_rows
            tcol = batch.column(batch.schema.names.index(SIM_TIMELINE)).cast(pa.int64())
            times[ent].update(tcol.to_numpy(zero_copy_only=False).tolist())
    return RecordingSummary(
        path=path,
        views=_blueprint_views(reader),
        application_id=stores[0].application_id,
        recording_id=stores[0].recording_id,
        blueprints=len(reader.blueprints()),
        entities=tuple(sorted(batches)),
        components=MappingProxyType({e: tuple(sorted(c)) for e, c in components.items()}),
        rows=MappingProxyType(rows),
        time_points=MappingProxyType({e: len(s) for e, s in times.items()}),
        static_entities=frozenset(static),
        _batches=MappingProxyType({e: tuple(b) for e, b in batches.items()}),
    )


# --------------------------------------------------------------------------- replay


def _rerun_executable() -> str | None:
    """The ``rerun`` CLI next to this Python (a venv), else on ``PATH``."""
    beside = pathlib.Path(sys.executable).parent / ("rerun.exe" if os.name == "nt" else "rerun")
    if beside.is_file():
        return str(beside)
    return shutil.which("rerun")


def _has_display(env: Mapping[str, str] | None = None) -> bool:
    """False on Linux without ``DISPLAY``/``WAYLAND_DISPLAY``; assumed True elsewhere."""
    env = os.environ if env is None else env
    if sys.platform.startswith("linux"):
        return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))
    return True


def viewer_command(path: str | os.PathLike, *, web: bool = False, executable: str | None = None) -> list[str]:
    """The command line that opens ``path`` in the Rerun viewer (native, or web with ``web``)."""
    exe = executable or _rerun_executable()
    if exe is None:
        raise ReplayError("the `rerun` viewer is not installed here (pip install 'rerun-sdk>=0.41,<0.42')")
    cmd = [exe, str(path)]
    if web:
        cmd.append("--web-viewer")
    return cmd


def replay(path: str | os.PathLike, *, web: bool = False) -> int:
    """Open a recording in the Rerun viewer and wait for it; returns the viewer's exit code.

    The native viewer needs a display: without one (Linux with neither
    ``DISPLAY`` nor ``WAYLAND_DISPLAY``) nothing is started and
    :class:`ReplayError` says how to view the file instead. ``web=True``
    serves the web viewer (it runs until interrupted).
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise ReplayError(f"{path}: no such recording")
    if not web and not _has_display():
        raise ReplayError(
            f"no display here (DISPLAY and WAYLAND_DISPLAY are unset): run `rerun {path}` on a machine "
            f"with a display, or `arcpath replay {path} --web-viewer`"
        )
    return subprocess.call(viewer_command(path, web=web))
