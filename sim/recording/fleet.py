"""Writing a fleet's run to one ``.rrd`` file: :func:`record_fleet`.

The map is the one of a single run (:mod:`.writer`): the plane z = 0 of a
z-up 3D space with no transform, so the viewer's hover readout is in scene
coordinates. What it holds (entity paths), on the ``sim_time`` duration
timeline:

* static: ``world``, ``world/bounds``, ``world/obstacles/<name>``,
  ``world/hazard``, ``world/points`` (as in a single run), per robot
  ``world/robots/<name>/plan`` (its planned path, thin and translucent in the
  robot's colour), and ``fleet/summary`` (a Markdown text: makespan against
  the plan and its bound, contacts, the closest pair and when, per robot its
  arrival, waits and delays);
* per controller tick: ``world/robots/<name>`` (its centre, a disc of fixed
  screen size), ``world/robots/<name>/heading`` (an arrow labelled with its
  name, long enough to read at full-floor zoom; the label goes once it has
  arrived), ``metrics/speed/<name>`` (u/s) and ``metrics/separation`` (the
  least centre distance of any two robots, u) with
  ``metrics/separation_required``;
* ``world/robots/<name>/trail/<k>``: the path driven so far, wide and opaque
  over the plan, in pieces that grow (:class:`.writer.TrailWriter`: linear in
  the run);
* events: ``events`` (TextLog naming the robot: goal and waits INFO, delays
  and rollovers WARN, collisions and faults ERROR) and ``world/events``
  (markers, labelled where no other label is near);
* a blueprint: the floor beside the separation and speed plots (whole run,
  fixed ranges), the fleet summary and the event log.

Lengths u, times s.
"""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from arcpath.planner.fleet import FleetPlan, dependencies
from arcpath.planner.scene import Scene

from ..fleet import Delay, FleetSimResult
from ..types import Event
from .blueprint import map_view, series_view
from .geometry import spread_labels
from .names import SIM_TIMELINE, duration_ns, partial_path, unique_names
from .style import EVENT_COLORS, EVENT_DEFAULT, EVENT_RANK, FLEET_COLORS
from .writer import LABEL_GAP, PLAN_Z, TRAIL_Z, TrailWriter, fmt_xy, layer_step, log_floor

__all__ = [
    "FLEET_EVENT_LEVELS",
    "FLEET_VIEW_NAMES",
    "Wait",
    "closest_pair",
    "event_text",
    "fleet_blueprint",
    "fleet_summary",
    "floor_blueprint",
    "log_fleet_floor",
    "log_poses",
    "record_fleet",
    "robot_color",
    "waits",
    "with_z",
    "write_rrd",
]

#: Names of the views :func:`fleet_blueprint` declares.
FLEET_VIEW_NAMES = ("Floor", "Least separation (u)", "Speed (u/s)", "Fleet", "Events")

#: Layers (in :func:`.writer.layer_step` steps) of a robot's plan and trail: the wide trail over the
#: thin plan, both under the map plane.
FLEET_PLAN_Z = PLAN_Z
FLEET_TRAIL_Z = TRAIL_Z

#: A robot counts as standing still below this speed (u/s) ...
STILL_SPEED = 0.05
#: ... for at least this long (s), to be reported as waiting.
MIN_WAIT = 0.5

#: Event levels of the fleet's event log (a kind not listed is WARN).
FLEET_EVENT_LEVELS = {"goal": "INFO", "wait": "INFO", "collision": "ERROR", "fault": "ERROR"}


def robot_color(k: int) -> tuple[int, int, int, int]:
    """Display colour (RGBA) of the ``k``-th robot: :data:`.style.FLEET_COLORS`, in turn."""
    return FLEET_COLORS[k % len(FLEET_COLORS)]


@dataclass(frozen=True, slots=True)
class Wait:
    """Robot ``robot`` stood still from ``t0`` to ``t1`` (s) at ``position`` (u), waiting for
    ``reason``: another robot's name (its plan's order), ``"departure"`` (its planned start) or
    ``""`` (none of those: held by a delay or a monitor)."""

    robot: str
    t0: float
    t1: float
    position: tuple[float, float]
    reason: str


def _still_spans(t: np.ndarray, still: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of every run of True in ``still``."""
    edges = np.diff(np.concatenate([[0], still.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), ends.tolist()))


def waits(plan: FleetPlan, result: FleetSimResult, delays: Sequence[Delay] = ()) -> list[Wait]:
    """Every stretch of at least :data:`MIN_WAIT` s a robot stood still before arriving, with why.

    Read from the traces: a robot is still below :data:`STILL_SPEED`. It waits
    for robot ``b`` when a dependency of the plan (:func:`planner.fleet.dependencies`)
    stops it short of ``enter`` while ``b`` has not reached ``left``; for its
    departure when the plan starts it later; a stop inside one of ``delays``
    is not a wait (it is logged as the delay).
    """
    deps = dependencies(plan) if result.rule == "dependencies" else ()
    by_name = {r.name: r for r in result.robots}
    depart = {r.name: r.depart for r in plan.robots}
    out: list[Wait] = []
    for r in result.robots:
        tr = r.trace
        t = tr["t"]
        if t.size == 0:
            continue
        arrived = t >= r.time if r.reached_goal else np.zeros(t.size, bool)
        held = np.zeros(t.size, bool)
        for d in delays:
            if d.robot == r.name:
                held |= (t >= d.t) & (t < d.t + d.duration + MIN_WAIT)
        still = (tr["speed"] < STILL_SPEED) & ~arrived & ~held
        for i, j in _still_spans(t, still):
            if t[j] - t[i] < MIN_WAIT:
                continue
            reason = ""
            if t[i] < depart.get(r.name, 0.0):
                reason = "departure"
            else:
                s = tr["progress"][i]
                ahead = [dep for dep in deps if dep.robot == r.name and dep.enter >= s - 1e-6]
                for dep in sorted(ahead, key=lambda dep: dep.enter):
                    other = by_name.get(dep.after)
                    if other is None or other.trace["t"].size == 0:
                        continue
                    k = min(int(np.searchsorted(other.trace["t"], t[i])), other.trace["t"].size - 1)
                    if other.trace["progress"][k] < dep.left:
                        reason = dep.after
                        break
            out.append(Wait(r.name, float(t[i]), float(t[j]), (float(tr["x"][i]), float(tr["y"][i])), reason))
    return sorted(out, key=lambda w: w.t0)


def closest_pair(result: FleetSimResult) -> tuple[str, str, float, float] | None:
    """(robot a, robot b, distance u, time s) of the least centre distance over the controller
    ticks (the traces), or None with fewer than two robots."""
    robots = [r for r in result.robots if r.trace["t"].size]
    if len(robots) < 2:
        return None
    n = min(r.trace["t"].size for r in robots)
    xy = np.stack([np.column_stack([r.trace["x"][:n], r.trace["y"][:n]]) for r in robots])  # (R, n, 2)
    best = (math.inf, 0, 1, 0)
    for a in range(len(robots)):
        for b in range(a + 1, len(robots)):
            d = np.hypot(*(xy[a] - xy[b]).T)
            k = int(np.argmin(d))
            if d[k] < best[0]:
                best = (float(d[k]), a, b, k)
    dist, a, b, k = best
    return robots[a].name, robots[b].name, dist, float(robots[a].trace["t"][k])


def fleet_blueprint(bounds: tuple[float, float, float, float], separation: float, speed_max: float) -> rrb.Blueprint:
    """The floor beside the separation (0 to 4 times the required, u) and the speeds (0 to 1.25
    times the top speed, u/s) over the whole run, the fleet summary and the events."""
    return floor_blueprint(
        bounds,
        (1, 1),
        rrb.Vertical(
            series_view(
                "Least separation (u)",
                ["/metrics/separation", "/metrics/separation_required"],
                0.0,
                4.0 * separation if separation > 0 else 10.0,
            ),
            series_view("Speed (u/s)", ["/metrics/speed/**"], 0.0, 1.25 * speed_max, rrb.Corner2D.RightTop),
            rrb.Horizontal(
                rrb.TextDocumentView(name="Fleet", origin="/fleet/summary"),
                rrb.TextLogView(name="Events", origin="/events"),
                column_shares=[2, 3],
            ),
            row_shares=[2, 2, 2],
        ),
    )


def record_fleet(
    path: str | os.PathLike,
    plan: FleetPlan,
    result: FleetSimResult,
    *,
    robot_radius: float | None = None,
    delays: Sequence[Delay] = (),
    trail_stride: int = 6,
    plan_step: float = 1.0,
) -> pathlib.Path:
    """Write the fleet's run to ``path`` (an ``.rrd``); returns the path.

    ``delays`` are the holds the run was given (logged as events and in the
    summary). The trail keeps every ``trail_stride``-th controller tick; plans
    are drawn every ``plan_step`` u. The file is written under a temporary
    name and renamed when complete; a failure leaves ``<stem>.partial.rrd``.
    """
    radius = robot_radius if robot_radius is not None else plan.scene.robot.radius
    return write_rrd(
        path,
        fleet_blueprint(plan.scene.bounds, plan.separation, float(plan.scene.speed.straight)),
        lambda rec: _write(rec, plan, result, radius, tuple(delays), trail_stride, plan_step),
    )


def write_rrd(
    path: str | os.PathLike, blueprint: rrb.Blueprint, write: Callable[[rr.RecordingStream], None]
) -> pathlib.Path:
    """Write a recording to ``path`` (an ``.rrd``) with ``write`` and return the path: the
    ``blueprint`` first, under a temporary name renamed when complete; a failure leaves
    ``<stem>.partial.rrd``."""
    final = pathlib.Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    temp = final.with_name(f"{final.name}.partial-{os.getpid()}")
    rec = rr.RecordingStream("arcpath", send_properties=True)
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    rec.save(temp)
    rec.send_blueprint(blueprint, make_active=True, make_default=True)
    rec.send_recording_name(final.stem)
    try:
        write(rec)
        rec.flush()
        rec.disconnect()
    except BaseException:
        rec.disconnect()
        temp.replace(partial_path(final))
        raise
    temp.replace(final)
    return final


def floor_blueprint(
    bounds: tuple[float, float, float, float], shares: tuple[int, int], side: rrb.Container
) -> rrb.Blueprint:
    """The floor ``bounds`` (view ``Floor``) beside the views ``side``, widths in ``shares``, the
    side and time panels collapsed (the views fill the window)."""
    return rrb.Blueprint(
        rrb.Horizontal(map_view(bounds, name="Floor"), side, column_shares=list(shares)),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed"),
        collapse_panels=False,
    )


def log_fleet_floor(rec: rr.RecordingStream, scene: Scene, radius: float) -> tuple[float, float, float]:
    """Log the floor (:func:`.writer.log_floor`) and return the drawing's sizes: the floor's larger
    side (u), its layer step (:func:`.writer.layer_step`) and the heading arrows' length (u; reads at
    the zoom that shows the whole floor)."""
    log_floor(rec, scene, 0.5)
    xmin, ymin, xmax, ymax = scene.bounds
    side = max(xmax - xmin, ymax - ymin, 1.0)
    return side, layer_step(scene.bounds), max(2.0 * radius, 0.03 * side)


def log_poses(
    rec: rr.RecordingStream, base: str, trace: dict[str, np.ndarray], arrow: float
) -> tuple[np.ndarray, np.ndarray, list[rr.TimeColumn]]:
    """Send a robot's trace (``t``, ``x``, ``y``, ``heading``) as columns: its centre to ``base``
    and its heading arrow (``arrow`` u long) to ``base/heading``. Returns its ``t`` (s), centres
    (N, 2; u) and time index."""
    t = trace["t"]
    times = [rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(t))]
    xy = np.column_stack([trace["x"], trace["y"]])
    rec.send_columns(base, indexes=times, columns=rr.Points3D.columns(positions=with_z(xy, 0.0)), strict=True)
    vec = np.column_stack([arrow * np.cos(trace["heading"]), arrow * np.sin(trace["heading"]), np.zeros(t.size)])
    rec.send_columns(
        f"{base}/heading", indexes=times, columns=rr.Arrows3D.columns(origins=with_z(xy, 0.0), vectors=vec), strict=True
    )
    return t, xy, times


def event_text(robot: str, e: Event) -> str:
    """One line of the event log for robot ``robot``'s event ``e``: kind, time, place and details."""
    what = ", ".join(
        f"{key}={v:.4g}" if isinstance(v, float) else f"{key}={v}" for key, v in e.details.items() if key != "robot"
    )
    return f"{robot}: {e.kind} at t={e.t:.3f} s, {fmt_xy(*e.position)} ({what})"


def _write(
    rec: rr.RecordingStream,
    plan: FleetPlan,
    result: FleetSimResult,
    radius: float,
    delays: tuple[Delay, ...],
    stride: int,
    plan_step: float,
) -> None:
    log = rec.log
    side, step, arrow = log_fleet_floor(rec, plan.scene, radius)
    names = unique_names(r.name for r in result.robots)
    trajs = {t.name: t for t in plan.trajectories}
    events: list[tuple[float, str, tuple[float, float], str]] = []
    for k, (r, name) in enumerate(zip(result.robots, names)):
        color = robot_color(k)
        faint = (*color[:3], 110)
        base = f"world/robots/{name}"
        log(
            f"{base}/plan",
            rr.LineStrips3D(
                [with_z(trajs[r.name].path.sample(plan_step), FLEET_PLAN_Z * step)],
                colors=[faint],
                radii=rr.Radius.ui_points(1.0),
            ),
            static=True,
        )
        log(f"metrics/speed/{name}", rr.SeriesLines(names=[r.name], colors=[color], widths=[1.5]), static=True)
        log(
            base,
            rr.Points3D.from_fields(
                colors=[color], radii=rr.Radius.ui_points(6.0), point_shading=rr.components.PointShading.Flat
            ),
            static=True,
        )
        log(
            f"{base}/heading",
            rr.Arrows3D.from_fields(colors=[color], radii=rr.Radius.ui_points(2.0), labels=[r.name]),
            static=True,
        )
        tr = r.trace
        if tr["t"].size == 0:
            continue
        t, xy, times = log_poses(rec, base, tr, arrow)
        # The name shows until the robot is parked at its goal, then goes, so the goals' labels stay
        # readable (temporal rows: a static one would win over them in the viewer).
        rec.set_time(SIM_TIMELINE, duration=duration_ns(float(t[0])))
        log(f"{base}/heading", rr.Arrows3D.from_fields(show_labels=True))
        if r.reached_goal:
            rec.set_time(SIM_TIMELINE, duration=duration_ns(float(r.time)))
            log(f"{base}/heading", rr.Arrows3D.from_fields(show_labels=False))
        rec.send_columns(f"metrics/speed/{name}", indexes=times, columns=rr.Scalars.columns(scalars=tr["speed"]))
        trail = TrailWriter(
            rec,
            f"{base}/trail",
            rr.LineStrips3D.columns(colors=[color], radii=rr.Radius.ui_points(3.0)),
            FLEET_TRAIL_Z * step,
            update_points=4,
            segment_points=100,
        )
        keep = np.arange(0, t.size, stride)
        trail.add(t[keep], xy[keep])
        trail.close(float(t[-1]), (float(xy[-1, 0]), float(xy[-1, 1])))
        for e in r.events:
            events.append((e.t, e.kind, e.position, event_text(r.name, e)))
    traces = {x.name: x.trace for x in result.robots}
    for d in delays:
        held = traces.get(d.robot)
        if held is None or held["t"].size == 0:
            continue
        k = min(int(np.searchsorted(held["t"], d.t)), held["t"].size - 1)
        pos = (float(held["x"][k]), float(held["y"][k]))
        events.append(
            (d.t, "delay", pos, f"{d.robot}: delay at t={d.t:.3f} s, {fmt_xy(*pos)}: held still for {d.duration:g} s")
        )
    found = waits(plan, result, delays)
    for w in found:
        why = {"": "stopped", "departure": "waits for its planned departure"}.get(w.reason, f"waits for {w.reason}")
        events.append(
            (
                w.t0,
                "wait",
                w.position,
                f"{w.robot}: wait at t={w.t0:.3f} s, {fmt_xy(*w.position)}: {why} until t={w.t1:.3f} s "
                f"({w.t1 - w.t0:.2f} s)",
            )
        )
    sep = result.separation
    log("metrics/separation", rr.SeriesLines(names=["least separation (u)"], colors=[(40, 110, 240, 255)]), static=True)
    log("metrics/separation_required", rr.SeriesLines(names=["required (u)"], colors=[(215, 35, 70, 255)]), static=True)
    if sep["t"].size:
        finite = np.isfinite(sep["min_distance"])
        if finite.any():
            rec.send_columns(
                "metrics/separation",
                indexes=[rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(sep["t"][finite]))],
                columns=rr.Scalars.columns(scalars=sep["min_distance"][finite]),
            )
        rec.send_columns(
            "metrics/separation_required",
            indexes=[rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(np.array([sep["t"][0], sep["t"][-1]])))],
            columns=rr.Scalars.columns(scalars=np.full(2, plan.separation)),
        )
    events.sort(key=lambda e: e[0])
    marked = [e for e in events if e[1] != "goal"]
    labelled = spread_labels([e[2] for e in marked], LABEL_GAP * side, [EVENT_RANK.get(e[1], 5) for e in marked])
    shown: list[tuple[float, str, tuple[float, float], bool]] = []
    marks = iter(labelled)
    for te, kind, pos, text in events:
        rec.set_time(SIM_TIMELINE, duration=duration_ns(float(te)))
        log("events", rr.TextLog(text, level=FLEET_EVENT_LEVELS.get(kind, "WARN")))
        if kind == "goal":
            continue
        shown.append((te, kind, pos, next(marks)))
        log(
            "world/events",
            rr.Points3D(
                [(*e[2], 0.0) for e in shown],
                labels=[e[1] if e[3] else "" for e in shown],
                colors=[EVENT_COLORS.get(e[1], EVENT_DEFAULT) for e in shown],
                radii=rr.Radius.ui_points(5.0),
                show_labels=True,
                point_shading=rr.components.PointShading.Flat,
            ),
        )
    log(
        "fleet/summary",
        rr.TextDocument(fleet_summary(plan, result, delays, found), media_type="text/markdown"),
        static=True,
    )


def fleet_summary(
    plan: FleetPlan, result: FleetSimResult, delays: Sequence[Delay] = (), found: Sequence[Wait] = ()
) -> str:
    """The fleet's outcome as Markdown: makespan against the plan and its bound, contacts, the
    least separation, the closest pair and when, and one line per robot."""
    bound = plan.lower_bound
    ratio = f" (x{result.makespan / bound:.3f})" if bound > 0 else ""
    clean = "clean" if result.clean else "**not clean**"
    lines = [
        "# Fleet",
        "",
        f"* scene: `{plan.scene.name}`, {len(result.robots)} robots, rule: {result.rule}",
        f"* outcome: {clean}; robot contacts: {result.robot_contacts}",
        f"* makespan: {result.makespan:.2f} s simulated, {plan.makespan:.2f} s planned, "
        f"lower bound {bound:.2f} s{ratio}",
    ]
    sep = "inf" if not math.isfinite(result.min_separation) else f"{result.min_separation:.3f} u"
    lines.append(f"* least separation: {sep} (required {plan.separation:g} u)")
    pair = closest_pair(result)
    if pair is not None:
        a, b, d, t = pair
        lines.append(f"* closest pair: {a} and {b}, {d:.3f} u apart at t={t:.2f} s")
    for hold in delays:
        lines.append(f"* delay: {hold.robot} held still for {hold.duration:g} s from t={hold.t:g} s")
    lines += ["", "| robot | arrived | at (s) | waits (s) |", "|---|---|---:|---:|"]
    for r in result.robots:
        waited = sum(w.t1 - w.t0 for w in found if w.robot == r.name)
        lines.append(f"| {r.name} | {'yes' if r.reached_goal else '**no**'} | {r.time:.2f} | {waited:.1f} |")
    return "\n".join(lines) + "\n"


def with_z(xy: np.ndarray, z: float) -> np.ndarray:
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    return np.column_stack([xy, np.full(len(xy), z)])
