"""Writing one simulated run to an ``.rrd`` file: :class:`RunRecorder`."""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np
import pyarrow as pa
import rerun as rr

from arcpath.planner.geometry import Arc, Path
from arcpath.planner.profile import drive_time
from arcpath.planner.scene import Scene, mover_state
from arcpath.planner.tolerances import TRACKING_TOL

from ..types import STEP_KEYS
from .blueprint import PlotRanges, run_blueprint
from .geometry import closed, hazard_strips, obstacle_strip, spread_labels
from .names import SIM_TIMELINE, duration_ns, partial_path, sanitize_name, unique_names
from .style import (
    APPEARED,
    BOUNDS,
    EVENT_COLORS,
    EVENT_DEFAULT,
    EVENT_LEVELS,
    EVENT_RANK,
    GREY,
    HAZARD,
    HEADING,
    LIMIT_STYLE,
    MOVER,
    MOVER_TRAIL,
    PLAN,
    PLAN_DIM,
    POINT,
    REPLAN,
    ROBOT,
    SCAN,
    SERIES_STYLE,
    TRAIL,
    TURN_RADIUS_STYLE,
)

__all__ = [
    "FLOOR_EVENTS",
    "HAZARD_Z",
    "LABEL_GAP",
    "MOVER_MIN_SIZE",
    "PLAN_Z",
    "POSE_KEYS",
    "REPLAN_Z",
    "TRAIL_Z",
    "UNMARKED_EVENTS",
    "RecordingParams",
    "RunRecorder",
    "TrailWriter",
    "fmt_xy",
    "layer_step",
    "log_floor",
    "point_labels",
    "validate_chunk",
]

#: Arrow type of a ``LineStrip3D`` batch (a list of 3D points per strip), as rerun builds it.
_LINE_STRIP_TYPE = rr.components.LineStrip3DBatch([]).as_arrow_array().type

#: Descriptor of the ``Scalars`` archetype's one component (see :func:`_scalars`).
_SCALARS = rr.Scalars.descriptor_scalars()

#: STEP_KEYS (from sim.types) are the keys RunRecorder.log_steps requires; all
#: but these become metrics/<key> scalar series.
POSE_KEYS = ("t", "x", "y", "heading")

#: Layers under the map plane z = 0 (where the robot, its heading arrow, the route points, the
#: obstacles and the event markers are), in steps of :func:`layer_step`: the driven trail one step
#: down, over the plan two steps down, over the hazard outlines three steps down. A 3D view has no
#: draw order (Rerun's ``draw_order`` is for 2D views, whose y axis points down), so the layers are
#: heights, spaced in proportion to the floor (a path planned while driving, half a step over the
#: plan it supersedes); and since the web viewer (WebGL) does not resolve
#: such heights, the order is also the one it falls back to, the entity paths' (``world/plan``
#: before ``world/trail``): the opaque trail over the plan either way (a translucent halo under
#: the plan was drawn over it in the web viewer, and hid what lay under it in the native one).
TRAIL_Z = -1.0
REPLAN_Z = -1.5
PLAN_Z = -2.0
HAZARD_Z = -3.0


def layer_step(bounds: Sequence[float]) -> float:
    """Height (u) of one layer step under the map plane: 0.1 % of the floor's larger side (the
    camera looks from 1.12 times that), at least 0.25 u. A layer ``k`` steps down is at most
    ``3 * 0.001 * side / 1.12 * 0.5`` off in x, y at the floor's edge: under 0.2 % of the floor."""
    xmin, ymin, xmax, ymax = (float(b) for b in bounds)
    return max(0.25, 1e-3 * max(xmax - xmin, ymax - ymin))


#: Entity of the event log's lines that :meth:`RunRecorder.log_online` writes after the run
#: (replans, appearances, a blocked end), under ``events`` so the Events view shows them with
#: the rest. Not ``events`` itself: rows logged there before their time (after the goal's) make
#: the viewer (rerun 0.41) show the run's last line with another row's level.
FLOOR_EVENTS = "events/floor"

#: Least radius of a mover's disc on the map, as a fraction of the floor's larger side: a walker
#: of 3 u on the 800 u seed floor is drawn 6 u wide (about 5 screen pixels at the default zoom).
MOVER_MIN_SIZE = 0.0075

#: Events with no marker on the map: the goal and the waypoints are labelled route points already.
UNMARKED_EVENTS = ("goal", "waypoint")

#: An event marker is labelled only farther than this fraction of the floor's larger side from
#: every earlier labelled one (:func:`.geometry.spread_labels`), so labels do not pile up.
LABEL_GAP = 0.04


def fmt_xy(x: float, y: float) -> str:
    """``(x, y)`` to 3 decimals, with no negative zero: ``(-0.0001, 2)`` reads ``(0.000, 2.000)``."""
    return "(" + ", ".join(f"{v:.3f}".replace("-0.000", "0.000") for v in (x, y)) + ")"


@dataclass(frozen=True, slots=True)
class _Note:
    """An event the recorder makes itself (a waypoint passed): what :meth:`RunRecorder.log_event` reads."""

    t: float
    kind: str
    position: tuple[float, float]
    details: dict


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
    heading_stride : steps
        Log the heading arrow every this many physics steps, and at the last
        one (the default 4 is the 60 Hz control rate at 240 Hz physics: the
        viewer draws the latest arrow, and the file stays small).
    trail_update_points : points
        A trail entity gets a new (longer) row every this many trail points.
    trail_segment_points : points
        Trail points per ``world/trail/<k>`` entity; bounds the size of a row.
    block_seconds : s
        The recorder buffers the steps it is given and writes them every
        this many simulated seconds (one chunk per entity), and the rest when
        the recording is finished or aborted: a few large chunks cost far
        less to write than one per simulator batch.
    heading_length : robot radii
        Length of the heading arrow, but at least 6 % of the floor's larger
        side, so it shows at the zoom that shows the whole floor.
    robot_marker : UI points
        Radius of the robot's marker on the map (a screen size, so the robot
        stays visible at any zoom; its true radius is in the plan summary).
    cross_track_max : u
        Top of the cross-track error plot (the default is the simulator's
        tracking-fault limit, ``SimParams.max_cross_track``).
    mover_rate : Hz
        Positions of the movers (walkers) logged per second of simulated time.
    mover_trail_seconds : s
        Length in time of each mover's trail: the tail of where it walked.
    mover_trail_rate : Hz
        Trail rows (and points) per second.
    """

    plan_step: float = 0.5
    circle_step: float = 0.5
    trail_stride: int = 10
    heading_stride: int = 4
    trail_update_points: int = 8
    trail_segment_points: int = 100
    heading_length: float = 2.0
    robot_marker: float = 7.0
    cross_track_max: float = 2.0
    block_seconds: float = 10.0
    mover_rate: float = 10.0
    mover_trail_seconds: float = 10.0
    mover_trail_rate: float = 2.0

    def __post_init__(self) -> None:
        for name in (
            "plan_step",
            "circle_step",
            "heading_length",
            "robot_marker",
            "cross_track_max",
            "block_seconds",
            "mover_rate",
            "mover_trail_seconds",
            "mover_trail_rate",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"RecordingParams.{name} must be finite and > 0, got {value}")
        for name in ("trail_stride", "heading_stride", "trail_update_points", "trail_segment_points"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"RecordingParams.{name} must be an integer >= 1, got {value!r}")
        if self.trail_update_points > self.trail_segment_points:
            raise ValueError(
                "RecordingParams.trail_update_points must be <= trail_segment_points, got "
                f"{self.trail_update_points} > {self.trail_segment_points}"
            )


class TrailWriter:
    """A driven path written as it grows, so the file grows linearly with the run.

    The points P[0], P[1], ... given to :meth:`add` are cut into pieces:
    ``<prefix>/<k>`` (``k`` zero-padded to 5 digits) holds P[kS .. (k+1)S]
    (S = ``segment_points``; a piece starts where the previous one ends) and
    gets a row, the piece so far, at every point P[g] with g a multiple of
    ``update_points`` or of S. A row holds at most S + 1 points, so a run of N
    points writes fewer than N (S / U / 2 + 2) points (U = ``update_points``)
    however long it is: size linear in the run, never the whole trail again.

    Parameters
    ----------
    rec : the recording stream
    prefix : entity path of the pieces' parent
    style : static columns of every piece (colour, width), written before its first row
    z : u, height of the points
    update_points, segment_points : points, 1 <= U <= S
    """

    def __init__(
        self,
        rec: rr.RecordingStream,
        prefix: str,
        style: Any,
        z: float,
        update_points: int,
        segment_points: int,
    ) -> None:
        if not (1 <= update_points <= segment_points):
            raise ValueError(f"need 1 <= update_points <= segment_points, got {update_points}, {segment_points}")
        self._rec, self.prefix, self._style, self.z = rec, prefix, style, float(z)
        self.update_points, self.segment_points = update_points, segment_points
        self.n = 0  # points so far
        self._base = 0  # global index of self._open[0]
        self._open = np.empty((0, 2))  # the open piece's points
        self._t_last = 0.0  # time of the last point (s)
        self._rowed = 0  # global index of the last point a row ends at
        self._styled = -1  # last piece given its style

    def entity(self, k: int) -> str:
        """Entity path of piece ``k``."""
        return f"{self.prefix}/{k:05d}"

    def add(self, t: np.ndarray, xy: np.ndarray) -> None:
        """Append points ``xy`` (M, 2) u at times ``t`` (M,) s and write the rows they complete."""
        t = np.asarray(t, dtype=float).reshape(-1)
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if t.size == 0:
            return
        g = self.n + np.arange(t.size)  # global point indices
        self._open = np.vstack([self._open, xy])
        self.n += t.size
        self._t_last = float(t[-1])
        rows = (g > 0) & ((g % self.update_points == 0) | (g % self.segment_points == 0))
        self._send_rows(g[rows], t[rows])

    def close(self, t_last: float, last: tuple[float, float] | None) -> None:
        """End the trail at ``last`` (the run's last position, at ``t_last`` s; added if it is not
        the last point) and write the open piece's last row."""
        if self.n == 0:
            return
        if last is not None and (self._open[-1, 0] != last[0] or self._open[-1, 1] != last[1]):
            self._open = np.vstack([self._open, [last]])
            self.n += 1
            self._t_last = float(t_last)
        end = self.n - 1
        if end > self._rowed:
            self._send_rows(np.array([end]), np.array([self._t_last]))

    def _send_rows(self, ends: np.ndarray, times: np.ndarray) -> None:
        """Rows ending at the global points ``ends`` (at ``times``, s), grouped by piece; then drop
        the points no later row needs."""
        s = self.segment_points
        base = self._base
        seg = (ends - 1) // s
        for k in np.unique(seg).tolist():
            mine = seg == k
            entity = self.entity(k)
            if k > self._styled:  # its style first (a static chunk, written in order), then its rows
                self._rec.send_columns(entity, indexes=[], columns=self._style, strict=True)
                self._styled = k
            self._rec.send_columns(
                entity,
                indexes=[rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(times[mine]))],
                columns=rr.LineStrips3D.columns(
                    strips=_prefix_strips(self._open[k * s - base :], ends[mine] - k * s, self.z)
                ),
                strict=True,
            )
        if ends.size:
            self._rowed = int(ends[-1])
        # the open piece (the one the next point joins) starts at P[((n - 1) // S) * S]
        keep_from = max(self.n - 1, 0) // s * s
        self._open = self._open[keep_from - base :]
        self._base = keep_from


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
        self._rec.save(self.temp_path)  # the blueprint follows in log_static(): it is built for the run
        self._rec.send_recording_name(recording_name or self.final_path.stem)
        self._closed: pathlib.Path | None = None
        self._robot_radius: float | None = None
        self._heading_length = 0.0
        self._last_heading: tuple[float, np.ndarray, np.ndarray] | None = None  # (t, origin, vector) if not yet logged
        self._clearance: float | None = None
        self._steps = 0
        self._t_first: float | None = None
        self._t_last: float | None = None
        self._last_pose: tuple[float, float] | None = None
        # steps given to log_steps() and not yet written, and the time of the first of them
        self._pending: list[dict[str, np.ndarray]] = []
        self._block_t0: float | None = None
        self._trail: TrailWriter | None = None  # made in log_static()
        self._ranges: PlotRanges | None = None  # the plots' ranges, made in log_static(), fitted at the end
        self._plan_facts = ""
        self._scene_name = ""
        self._route: tuple[tuple[str, tuple[float, float]], ...] = ()
        self._objective: str | None = None
        self._disturbance: str | None = None
        self._outcome: str | None = None
        self._next_waypoint = 1  # index in the route of the next waypoint to pass
        self._wp_best: tuple[float, float, float, float] | None = None  # (distance u, t s, x, y) nearest so far
        # extremes seen over the run: speed, clearance (min and max), cross-track error (u/s, u)
        self._seen = {
            "speed": -math.inf,
            "clearance_min": math.inf,
            "clearance_max": -math.inf,
            "cross": 0.0,
            "wheel_min": math.inf,
            "wheel_max": -math.inf,
        }
        self._limit_last: tuple[float, float] | None = None  # (t, value) of the last speed-limit step seen
        self._events: list[tuple[float, str, tuple[float, float]]] = []
        self._bounds = (0.0, 0.0, 1.0, 1.0)
        self._scene: Scene | None = None  # set in log_static()
        self._plan_temporal = False  # the plan logged at t = 0 (a scene with a sensor), not statically

    # -- context manager ------------------------------------------------------

    def __enter__(self) -> RunRecorder:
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
        self._bounds = tuple(float(b) for b in scene.bounds)  # type: ignore[assignment]
        p = self.params
        rec = self._rec
        log = rec.log

        xmin, ymin, xmax, ymax = scene.bounds
        self._heading_length = max(p.heading_length * self._robot_radius, 0.06 * max(xmax - xmin, ymax - ymin))
        arcs = [abs(seg.radius) for seg in path.segments if isinstance(seg, Arc) and seg.radius]
        lo = math.floor(math.log10(min(arcs))) if arcs else 0.0
        self._ranges = PlotRanges(
            bounds=scene.bounds,
            speed_max=float(scene.speed.straight),
            clearance=float(scene.clearance),
            cross_track_max=p.cross_track_max,
            radius_log10=(min(0.0, lo), 3.25),
            cross_track_tolerance=TRACKING_TOL,
        )
        rec.send_blueprint(run_blueprint(self._ranges), make_active=True, make_default=True)

        log_floor(rec, scene, p.circle_step)
        self._scene = scene
        # With a sensor the robot may replan (sim.online): the plan is then logged at t = 0, not
        # statically, so that it can dim when a new path supersedes it (log_online).
        self._plan_temporal = scene.sensor is not None
        if path.segments:
            if self._plan_temporal:
                rec.set_time(SIM_TIMELINE, duration=duration_ns(0.0))
            log(
                "world/plan",
                rr.LineStrips3D(
                    [_z0(path.sample(p.plan_step), PLAN_Z * layer_step(scene.bounds))],
                    colors=[PLAN],
                    radii=rr.Radius.ui_points(1.5),
                ),
                static=not self._plan_temporal,
            )
        log("plan/time", rr.Scalars([float(planned_time)]), static=True)
        drive = drive_time(path, scene.speed, scene.robot) if path.segments else 0.0
        log("plan/drive_time", rr.Scalars([float(drive)]), static=True)
        self._plan_facts = (
            f"* planned time: {planned_time:.4f} s (the speed law)\n"
            f"* drive time: {drive:.4f} s (the robot, rest to rest)\n"
            f"* path length: {path.length:.4f} u in {len(path.segments)} segments\n"
            f"* clearance: {scene.clearance:g} u, min turn radius: {scene.min_turn_radius:g} u\n"
            f"* top speed: {scene.speed.straight:g} u/s, robot radius: {robot_radius:g} u\n"
        ) + _changing_floor_facts(scene)
        self._scene_name = scene.name
        self._log_summary()
        for key, (label, color) in SERIES_STYLE.items():
            log(f"metrics/{key}", rr.SeriesLines(names=[label], colors=[color], widths=[1.5]), static=True)
        label, color = TURN_RADIUS_STYLE
        log("plots/turn_radius_log10", rr.SeriesLines(names=[label], colors=[color], widths=[1.5]), static=True)
        # The viewer draws a plot's series in entity-path order, the last on top: the limit lines
        # live under ``limits/`` (before ``metrics/``), so a series equal to its limit shows over it.
        for key, (label, color) in LIMIT_STYLE.items():
            # no aggregation: a sparse line must not be averaged into the pixel column of a dense stretch
            log(
                f"limits/{key}",
                rr.SeriesLines(names=[label], colors=[color], widths=[2.5], aggregation_policy="Off"),
                static=True,
            )
        self._log_robot_style()
        self._trail = TrailWriter(
            rec,
            "world/trail",
            rr.LineStrips3D.columns(colors=[TRAIL], radii=rr.Radius.ui_points(2.5)),
            TRAIL_Z * layer_step(scene.bounds),
            p.trail_update_points,
            p.trail_segment_points,
        )
        # log() batches, send_columns() writes at once: flush, so the static scene comes first in
        # the file and a viewer reading it as it streams in shows the upright map from the start.
        rec.flush()

    # -- per-step trace -------------------------------------------------------

    def log_steps(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Log a batch of physics steps (one row per step, on ``sim_time``).

        The steps are buffered and written in blocks of at least
        ``block_seconds`` of simulated time (one chunk per entity and block),
        and whatever is buffered is written by :meth:`finish` and :meth:`abort`.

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
        cols = validate_chunk(chunk, self._t_last)
        t = cols["t"]
        if t.size == 0:
            return
        if self._pending and cols.keys() != self._pending[0].keys():  # other series: a block of their own
            self._write_block()
        self._pending.append(cols)
        if self._t_first is None:
            self._t_first = float(t[0])
        if self._block_t0 is None:
            self._block_t0 = float(t[0])
        self._t_last = float(t[-1])
        self._last_pose = (float(cols["x"][-1]), float(cols["y"][-1]))
        if self._t_last - self._block_t0 >= self.params.block_seconds:
            self._write_block()

    def _write_block(self) -> None:
        """Write the buffered steps: one ``send_columns`` per entity."""
        if not self._pending:
            return
        pending, self._pending, self._block_t0 = self._pending, [], None
        cols = pending[0] if len(pending) == 1 else {k: np.concatenate([c[k] for c in pending]) for k in pending[0]}
        t = cols["t"]
        n = t.size
        rec = self._rec
        times = [rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(t))]
        xy = np.column_stack([cols["x"], cols["y"]])
        xyz = _z0(xy)
        rec.send_columns("world/robot", indexes=times, columns=rr.Points3D.columns(positions=xyz), strict=True)
        length = self._heading_length
        heading = cols["heading"]
        vec = np.column_stack([length * np.cos(heading), length * np.sin(heading), np.zeros(n)])
        keep = np.flatnonzero((self._steps + np.arange(n)) % self.params.heading_stride == 0)
        if keep.size:
            self._send_heading(t[keep], xyz[keep], vec[keep])
        self._last_heading = None if keep.size and keep[-1] == n - 1 else (float(t[-1]), xyz[-1:], vec[-1:])
        radius = cols["turn_radius"]
        with np.errstate(divide="ignore", invalid="ignore"):
            log_radius = np.where(np.isfinite(radius) & (radius > 0), np.log10(np.abs(radius)), np.nan)
        rows = np.arange(n + 1, dtype=np.int32)  # one scalar per row
        rec.send_columns("plots/turn_radius_log10", indexes=times, columns=_scalars(log_radius, rows), strict=True)
        for key, values in cols.items():
            if key not in POSE_KEYS:
                rec.send_columns(
                    f"metrics/{sanitize_name(key)}", indexes=times, columns=_scalars(values, rows), strict=True
                )
        self._add_trail(t, xy)
        self._speed_limit_line(t, cols["speed_limit"])
        self._observe(cols)
        self._waypoints(t, xy)
        self._steps += n

    def _send_heading(self, t: np.ndarray, origins: np.ndarray, vectors: np.ndarray) -> None:
        self._rec.send_columns(
            "world/robot/heading",
            indexes=[rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(np.asarray(t, dtype=float)))],
            columns=rr.Arrows3D.columns(origins=origins, vectors=vectors),
            strict=True,
        )

    def _log_robot_style(self) -> None:
        self._rec.log(
            "world/robot",
            rr.Points3D.from_fields(
                colors=[ROBOT],
                radii=rr.Radius.ui_points(self.params.robot_marker),
                point_shading=rr.components.PointShading.Flat,
            ),
            static=True,
        )
        self._rec.log(
            "world/robot/heading",
            rr.Arrows3D.from_fields(colors=[HEADING], radii=rr.Radius.ui_points(2.0)),
            static=True,
        )

    def _add_trail(self, t: np.ndarray, xy: np.ndarray) -> None:
        """Add the block's trail points: every ``trail_stride``-th step of the run."""
        assert self._trail is not None
        first = (-self._steps) % self.params.trail_stride  # index in this block of the next strided step
        idx = np.arange(first, t.size, self.params.trail_stride)
        self._trail.add(t[idx], xy[idx])

    # -- what the run is -------------------------------------------------------

    def describe(
        self,
        *,
        route: Sequence[tuple[str, tuple[float, float]]] = (),
        objective: str | None = None,
        disturbance: str | None = None,
    ) -> None:
        """Say what the run is, for the plan summary and the waypoint events.

        Call it before :meth:`log_static` (or at least before the steps).

        Parameters
        ----------
        route : (label, (x, y) u) of each route point in order; the robot
            passing each one between the first and the last logs a
            ``waypoint`` event (INFO) at its nearest approach
        objective : what the plan minimised (``length``, ``time``...)
        disturbance : how the run was disturbed, in words (None: it was not)
        """
        self._require_open()
        self._route = tuple((str(n), (float(p[0]), float(p[1]))) for n, p in route)
        self._objective = objective
        self._disturbance = disturbance
        if self._robot_radius is not None:
            self._log_summary()

    def log_outcome(self, reached: bool, clean: bool, t: float, text: str) -> None:
        """How the run ended, at ``t`` (s): ``text`` in the plan summary and in the event log,
        ``run complete`` when ``reached`` (INFO if ``clean``, else WARN), else ``run stopped`` (ERROR)."""
        self._require_open()
        head = "run complete" if reached else "run stopped"
        self._outcome = f"{head} at t={t:.3f} s: {text}"
        self._rec.set_time(SIM_TIMELINE, duration=duration_ns(float(t)))
        level = "INFO" if reached and clean else ("WARN" if reached else "ERROR")
        self._rec.log("events", rr.TextLog(self._outcome, level=level), strict=True)

    def _log_summary(self) -> None:
        lines = ["# Plan", "", f"* scene: `{self._scene_name}`"]
        if self._route:
            lines.append("* route: " + " -> ".join(n for n, _ in self._route))
        if self._objective:
            lines.append(f"* objective: {self._objective}")
        text = "\n".join(lines) + "\n" + self._plan_facts
        text += f"* disturbed: {self._disturbance}\n" if self._disturbance else "* disturbed: no\n"
        if self._outcome:
            text += f"* outcome: {self._outcome}\n"
        self._rec.log("plan/summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)

    def _speed_limit_line(self, t: np.ndarray, limit: np.ndarray) -> None:
        """The speed limit's display line ``limits/speed``: only its steps where it changes (the
        step before and the step after each change, the first and the last), so it costs little."""
        prev = None if self._limit_last is None else self._limit_last[1]
        # changes below 1e-9 u/s are float noise of the speed law, not steps of the limit
        quantised = np.round(limit, 9)
        values = np.concatenate([[quantised[0] if prev is None else round(prev, 9)], quantised])
        change = values[1:] != values[:-1]
        keep = change | np.concatenate([change[1:], [True]])
        if prev is None:
            keep[0] = True
        keep[-1] = True
        idx = np.flatnonzero(keep & np.isfinite(limit))
        if idx.size:
            self._rec.send_columns(
                "limits/speed",
                indexes=[rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(t[idx]))],
                columns=_scalars(limit[idx], np.arange(idx.size + 1, dtype=np.int32)),
                strict=True,
            )
        self._limit_last = (float(t[-1]), float(limit[-1]))

    def _observe(self, cols: Mapping[str, np.ndarray]) -> None:
        """Keep the extremes the plots' ranges are fitted to at the end."""
        seen = self._seen
        for key, col, fn in (
            ("speed", "speed", np.nanmax),
            ("clearance_min", "clearance", np.nanmin),
            ("clearance_max", "clearance", np.nanmax),
            ("cross", "cross_track_error", np.nanmax),
            ("wheel_min", "wheel_left", np.nanmin),
            ("wheel_min", "wheel_right", np.nanmin),
            ("wheel_max", "wheel_left", np.nanmax),
            ("wheel_max", "wheel_right", np.nanmax),
        ):
            values = cols[col][np.isfinite(cols[col])]
            if values.size:
                pick = max if fn is np.nanmax else min
                seen[key] = pick(seen[key], float(fn(values)))

    def _waypoints(self, t: np.ndarray, xy: np.ndarray) -> None:
        """Log a ``waypoint`` event at the nearest approach to each route point between the first
        and the last, in order: once the robot has come within ``cross_track_max`` of it and then
        moves away again (or the run ends)."""
        reach = self.params.cross_track_max
        start = 0
        while self._next_waypoint < len(self._route) - 1 and start < t.size:
            name, (wx, wy) = self._route[self._next_waypoint]
            d = np.hypot(xy[start:, 0] - wx, xy[start:, 1] - wy)
            inside = np.flatnonzero(d <= reach)
            if self._wp_best is None:
                if inside.size == 0:
                    return
                first = int(inside[0])
            else:
                first = 0
            # the nearest approach: the minimum of d until it leaves the reach again
            rest = d[first:]
            out = np.flatnonzero(rest > reach)
            stop = int(out[0]) if out.size else rest.size
            k = first + int(np.argmin(rest[:stop])) if stop else first
            cand = (float(d[k]), float(t[start + k]), float(xy[start + k, 0]), float(xy[start + k, 1]))
            if self._wp_best is None or cand[0] < self._wp_best[0]:
                self._wp_best = cand
            if not out.size:  # still near it at the block's end: decide in a later block
                return
            self._emit_waypoint(name)
            start += first + stop

    def _emit_waypoint(self, name: str) -> None:
        assert self._wp_best is not None
        dist, tw, x, y = self._wp_best
        self._wp_best = None
        self._next_waypoint += 1
        self.log_event(_Note(tw, "waypoint", (x, y), {"point": name, "distance": dist}))

    # -- events ---------------------------------------------------------------

    def log_event(self, event: Any) -> None:
        """Log a monitor event: a TextLog on ``events`` and, unless it is the goal, a marker on ``world/events``.

        ``event`` needs ``t`` (s), ``kind`` (str), ``position`` (x, y in u) and
        ``details`` (mapping). The level is :data:`style.EVENT_LEVELS` of the
        kind (goal INFO, collision and fault ERROR, the rest WARN). The marker
        row at ``t`` shows every problem event so far (the goal is a route
        point, already labelled on the map).
        """
        self._require_open()
        t = float(event.t)
        if not math.isfinite(t):
            raise ValueError(f"event time must be finite, got {event.t}")
        kind = str(event.kind)
        x, y = (float(v) for v in event.position)
        details = dict(getattr(event, "details", {}) or {})
        detail_text = ", ".join(f"{k}={_fmt(v)}" for k, v in details.items())
        text = f"{kind} at t={t:.3f} s, {fmt_xy(x, y)}" + (f": {detail_text}" if detail_text else "")
        rec = self._rec
        rec.set_time(SIM_TIMELINE, duration=duration_ns(t))
        rec.log("events", rr.TextLog(text, level=EVENT_LEVELS.get(kind, "WARN")), strict=True)
        if kind in UNMARKED_EVENTS:
            return
        self._events.append((t, kind, (x, y)))
        shown = sorted((e for e in self._events if e[0] <= t), key=lambda e: e[0])
        xmin, ymin, xmax, ymax = self._bounds
        labelled = spread_labels(
            [e[2] for e in shown], LABEL_GAP * max(xmax - xmin, ymax - ymin), [EVENT_RANK.get(e[1], 5) for e in shown]
        )
        rec.log(
            "world/events",
            rr.Points3D(
                [(*e[2], 0.0) for e in shown],
                labels=[e[1] if keep else "" for e, keep in zip(shown, labelled)],
                colors=[EVENT_COLORS.get(e[1], EVENT_DEFAULT) for e in shown],
                radii=rr.Radius.ui_points(7.0),
                point_shading=rr.components.PointShading.Flat,
            ),
            strict=True,
        )

    # -- a floor that changes ---------------------------------------------------

    def log_online(self, result: Any) -> None:
        """Log what changed on the floor during a run (:mod:`sim.online`), after the run.

        ``result`` is the run's :class:`~sim.types.SimResult`; the scene is the
        one given to :meth:`log_static`. Logged on ``sim_time``:

        * each mover as a disc of its radius, but at least :data:`MOVER_MIN_SIZE`
          of the floor's larger side so that it shows when the whole floor does
          (``world/movers/<name>``, every
          ``1 / mover_rate`` s, exactly where :func:`~planner.scene.mover_state`
          puts it) with the tail of where it walked over the last
          ``mover_trail_seconds`` (``world/movers/<name>/trail``);
        * each obstacle that appeared, from its time on (``world/appeared/<name>``;
          absent before);
        * the sensor's hits of the scans the run kept (``world/scan``, one row
          per scan, :data:`~sim.scanlog.SCAN_LOG_PERIOD` apart);
        * each path planned while driving, from the moment it was made
          (``world/replans/<k>``), the one it superseded dimmed and the one
          before that cleared (the plan first: ``world/plan``);
        * replans, failed replans, appearances and a blocked end as lines of the
          event log (:data:`FLOOR_EVENTS`; protective stops are events of the
          run, logged on ``events`` with the steps).
        """
        self._require_open()
        scene = self._scene
        if scene is None:
            raise RuntimeError("log_static() must be called before log_online()")
        t_end = max(float(result.time), 0.0)
        self._log_movers(scene, t_end)
        self._log_appeared(scene, t_end)
        self._log_scans(tuple(getattr(result, "scans", ()) or ()))
        self._log_replans(tuple(getattr(result, "replans", ()) or ()))
        online = getattr(result, "online", None)
        if online is not None and getattr(online, "blocked", False):
            self._rec.set_time(SIM_TIMELINE, duration=duration_ns(t_end))
            text = f"blocked at t={t_end:.3f} s: {getattr(result, 'end_detail', '')}".rstrip(": ")
            self._rec.log(FLOOR_EVENTS, rr.TextLog(text, level=EVENT_LEVELS["blocked"]), strict=True)

    def _log_movers(self, scene: Scene, t_end: float) -> None:
        if not scene.movers:
            return
        p, rec = self.params, self._rec
        times = _sample_times(t_end, p.mover_rate)
        trail_times = _sample_times(t_end, p.mover_trail_rate)
        window = max(1, round(p.mover_trail_seconds * p.mover_trail_rate))
        z_trail = TRAIL_Z * layer_step(self._bounds)
        xmin, ymin, xmax, ymax = self._bounds
        least = MOVER_MIN_SIZE * max(xmax - xmin, ymax - ymin)
        for m, name in zip(scene.movers, unique_names(m.name for m in scene.movers)):
            entity = f"world/movers/{name}"
            rec.log(
                entity,
                rr.Points3D.from_fields(
                    colors=[MOVER],
                    radii=[max(float(m.radius), least)],
                    labels=[f"{m.name} (radius {m.radius:g} u)"],
                    show_labels=False,
                    point_shading=rr.components.PointShading.Flat,
                ),
                static=True,
            )
            xy = np.array([mover_state(m, float(t))[0] for t in times])
            rec.send_columns(
                entity,
                indexes=[rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(times))],
                columns=rr.Points3D.columns(positions=_z0(xy)),
                strict=True,
            )
            tail = np.array([mover_state(m, float(t))[0] for t in trail_times])
            strips = [_z0(tail[max(0, j - window) : j + 1], z_trail) for j in range(1, len(trail_times))]
            if strips:
                rec.log(
                    f"{entity}/trail",
                    rr.LineStrips3D.from_fields(colors=[MOVER_TRAIL], radii=rr.Radius.ui_points(2.0)),
                    static=True,
                )
                rec.send_columns(
                    f"{entity}/trail",
                    indexes=[rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(trail_times[1:]))],
                    columns=rr.LineStrips3D.columns(strips=strips),
                    strict=True,
                )

    def _log_appeared(self, scene: Scene, t_end: float) -> None:
        rec = self._rec
        names = unique_names(a.name for a in scene.appearing)
        for a, name in zip(scene.appearing, names):
            if a.appears > t_end:
                continue  # the run ended before it came
            rec.set_time(SIM_TIMELINE, duration=duration_ns(a.appears))
            rec.log(
                f"world/appeared/{name}",
                rr.LineStrips3D(
                    [_z0(obstacle_strip(a.obstacle, self.params.circle_step))],
                    colors=[APPEARED],
                    radii=rr.Radius.ui_points(2.0),
                    labels=[f"{a.name} (appeared at {a.appears:g} s)"],
                    show_labels=False,
                ),
                strict=True,
            )
            rec.log(FLOOR_EVENTS, rr.TextLog(f"{a.name} appeared at t={a.appears:.3f} s", level="INFO"), strict=True)

    def _log_scans(self, scans: Sequence[Any]) -> None:
        if not scans:
            return
        rec = self._rec
        rec.log(
            "world/scan",
            rr.Points3D.from_fields(
                colors=[SCAN], radii=rr.Radius.ui_points(2.5), point_shading=rr.components.PointShading.Flat
            ),
            static=True,
        )
        t = np.array([float(s.t) for s in scans])
        lengths = [len(s.points) for s in scans]
        flat = np.vstack([np.asarray(s.points, dtype=float).reshape(-1, 2) for s in scans])
        rec.send_columns(
            "world/scan",
            indexes=[rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(t))],
            columns=rr.Points3D.columns(positions=_z0(flat)).partition(lengths),
            strict=True,
        )

    def _log_replans(self, replans: Sequence[Any]) -> None:
        rec = self._rec
        z = REPLAN_Z * layer_step(self._bounds)  # over the (dimmed) plan, under the driven trail
        superseded = "world/plan" if self._plan_temporal else None  # the path shown now
        older: str | None = None  # the one before it, shown dimmed
        k = 0
        for r in replans:
            t = float(r.t)
            x, y, heading = (float(v) for v in r.pose)
            rec.set_time(SIM_TIMELINE, duration=duration_ns(t))
            where = f"from {fmt_xy(x, y)} heading {math.degrees(heading):.1f} deg at {float(r.speed):.2f} u/s"
            if r.path is None or not r.path.segments:
                text = f"no path at t={t:.3f} s {where} ({float(r.ms):.1f} ms): {r.reason}"
                rec.log(FLOOR_EVENTS, rr.TextLog(text, level=EVENT_LEVELS["no path"]), strict=True)
                continue
            text = (
                f"replan at t={t:.3f} s {where}: {r.path.length:.2f} u to the goal in {float(r.ms):.1f} ms; {r.reason}"
            )
            rec.log(FLOOR_EVENTS, rr.TextLog(text, level=EVENT_LEVELS["replan"]), strict=True)
            entity = f"world/replans/{k:03d}"
            k += 1
            rec.log(
                entity,
                rr.LineStrips3D(
                    [_z0(r.path.sample(self.params.plan_step), z)], colors=[REPLAN], radii=rr.Radius.ui_points(2.0)
                ),
                strict=True,
            )
            if older is not None:
                rec.log(older, rr.Clear(recursive=False), strict=True)
            if superseded is not None:
                rec.log(superseded, rr.LineStrips3D.from_fields(colors=[PLAN_DIM]), strict=True)
            older, superseded = superseded, entity

    # -- closing --------------------------------------------------------------

    def _close_trail(self) -> None:
        """Write the open trail piece's last row, ending at the last written step."""
        if self._trail is not None and self._t_last is not None:
            self._trail.close(self._t_last, self._last_pose)

    def _close(self, target: pathlib.Path) -> pathlib.Path:
        self._write_block()
        if self._wp_best is not None:  # the run ended near a waypoint
            self._emit_waypoint(self._route[self._next_waypoint][0])
        self._close_trail()
        if self._last_heading is not None:  # the arrow at the last step, if the stride skipped it
            t_end, origin, vector = self._last_heading
            self._send_heading(np.array([t_end]), origin, vector)
            self._last_heading = None
        if self._t_first is not None and self._t_last is not None and self._clearance is not None:
            span = [rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(np.array([self._t_first, self._t_last])))]
            for entity, value in (
                ("metrics/clearance_required", self._clearance),
                ("limits/clearance", self._clearance),
                ("limits/cross_track", TRACKING_TOL),
            ):
                self._rec.send_columns(
                    entity, indexes=span, columns=rr.Scalars.columns(scalars=np.full(2, value)), strict=True
                )
        if self._ranges is not None and self._steps:  # the plots' ranges fitted to what the run did
            seen = self._seen
            fitted = replace(
                self._ranges,
                speed_seen=seen["speed"],
                clearance_seen=(seen["clearance_min"], seen["clearance_max"]),
                cross_track_seen=seen["cross"],
                wheels_seen=(seen["wheel_min"], seen["wheel_max"]),
            )
            self._rec.send_blueprint(run_blueprint(fitted), make_active=True, make_default=True)
        if self._robot_radius is not None:
            self._log_summary()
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
        self._rec.set_time(SIM_TIMELINE, duration=duration_ns(self._t_last if self._t_last is not None else 0.0))
        self._rec.log("events", rr.TextLog(f"run aborted: {reason}", level=rr.TextLogLevel.ERROR))
        return self._close(partial_path(self.final_path))


def point_labels(scene: Scene) -> list[str]:
    """The label of each of ``scene``'s named points on the map: its name, or "" where it would
    pile onto a label before it (closer than :data:`LABEL_GAP` of the floor's larger side; a row of
    docks 12 u apart on a 404 u floor shows every other name, the seed's O, A, B, C all theirs).
    Every point is drawn either way."""
    side = max(scene.bounds[2] - scene.bounds[0], scene.bounds[3] - scene.bounds[1])
    keep = spread_labels([pt for _, pt in scene.points], LABEL_GAP * side)
    return [name if k else "" for (name, _), k in zip(scene.points, keep)]


def log_floor(rec: rr.RecordingStream, scene: Scene, circle_step: float) -> None:
    """Log the floor, all static: the z-up frame ``world`` (no transform: positions are scene
    coordinates), ``world/bounds``, ``world/obstacles/<name>``, ``world/hazard`` (at
    :data:`HAZARD_Z` steps of :func:`layer_step`) and the labelled ``world/points``. Circles are drawn every ``circle_step`` u."""
    log = rec.log
    xmin, ymin, xmax, ymax = scene.bounds
    # The map is the z = 0 plane of a right-handed, z-up 3D space seen from above.
    log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    log(
        "world/bounds",
        rr.LineStrips3D(
            [_z0(closed([(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)]))],
            colors=[BOUNDS],
            radii=rr.Radius.ui_points(1.0),
        ),
        static=True,
    )
    names = unique_names(ob.name for ob in scene.obstacles)
    for ob, name in zip(scene.obstacles, names):
        log(
            f"world/obstacles/{name}",
            rr.LineStrips3D(
                [_z0(obstacle_strip(ob, circle_step))],
                colors=[GREY],
                radii=rr.Radius.ui_points(1.5),
                labels=[ob.name],
                show_labels=False,
            ),
            static=True,
        )
    hazard = hazard_strips(scene, circle_step)
    if hazard:
        log(
            "world/hazard",
            rr.LineStrips3D(
                [_z0(h, HAZARD_Z * layer_step(scene.bounds)) for h in hazard],
                colors=[HAZARD] * len(hazard),
                radii=rr.Radius.ui_points(0.75),
            ),
            static=True,
        )
    if scene.points:
        log(
            "world/points",
            rr.Points3D(
                [(*pt, 0.0) for _, pt in scene.points],
                labels=point_labels(scene),
                colors=[POINT] * len(scene.points),
                radii=rr.Radius.ui_points(4.0),
                show_labels=True,
                point_shading=rr.components.PointShading.Flat,
            ),
            static=True,
        )


def _sample_times(t_end: float, rate: float) -> np.ndarray:
    """0, 1/rate, 2/rate, ... up to ``t_end`` (s), and ``t_end`` itself."""
    times = np.arange(0.0, t_end, 1.0 / rate)
    return np.append(times, t_end) if times.size == 0 or times[-1] < t_end else times


def _changing_floor_facts(scene: Scene) -> str:
    """The plan summary's lines on a floor that changes: movers, appearing obstacles, the sensor."""
    out = ""
    if scene.movers or scene.appearing:
        out += f"* changing floor: {len(scene.movers)} movers, {len(scene.appearing)} obstacles that appear\n"
    if scene.sensor is not None:
        s = scene.sensor
        out += f"* sensor: {s.beams} beams, {s.range:g} u, {s.rate:g} Hz, noise {s.noise:g} u\n"
    return out


def _z0(xy: np.ndarray, z: float = 0.0) -> np.ndarray:
    """(N, 2) points in the plane to (N, 3) points at height ``z`` (u, default the map's z = 0)."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    return np.column_stack([xy, np.full(len(xy), z)])


def _scalars(values: np.ndarray, offsets: np.ndarray) -> list[rr.ComponentColumn]:
    """The ``Scalars`` column of ``values`` (float64), rows cut at ``offsets`` (int32, from 0 to
    ``len(values)``), built straight from the array: what ``rr.Scalars.columns`` makes, at a third
    of its cost."""
    batch = rr.components.ScalarBatch(pa.array(np.asarray(values, dtype=np.float64)))
    return [rr.ComponentColumn(_SCALARS, batch, offsets=offsets)]


def _prefix_strips(points: np.ndarray, ends: np.ndarray, z: float) -> pa.Array:
    """The polylines ``points[: e + 1]`` (at height ``z``, u) for each ``e`` of ``ends``, as one
    ``LineStrip3D`` arrow array (built at once: rerun's own conversion goes strip by strip)."""
    lengths = ends.astype(np.int64) + 1
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    idx = np.arange(offsets[-1]) - np.repeat(offsets[:-1], lengths)  # 0..e for each strip, end to end
    flat = np.empty((idx.size, 3), dtype=np.float32)
    flat[:, :2] = points[idx]
    flat[:, 2] = z
    inner = pa.FixedSizeListArray.from_arrays(pa.array(flat.ravel()), type=_LINE_STRIP_TYPE.value_type)
    return pa.ListArray.from_arrays(pa.array(offsets.astype(np.int32)), inner, type=_LINE_STRIP_TYPE)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def validate_chunk(chunk: Mapping[str, Any], t_prev: float | None) -> dict[str, np.ndarray]:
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
    for key in POSE_KEYS:
        if not np.all(np.isfinite(cols[key])):
            raise ValueError(f"log_steps: {key!r} must be finite")
    if t.size:
        if np.any(np.diff(t) < 0):
            raise ValueError("log_steps: 't' must be non-decreasing")
        if t_prev is not None and t[0] < t_prev:
            raise ValueError(f"log_steps: batch starts at t={t[0]} s, before the previous batch's end {t_prev} s")
    return cols
