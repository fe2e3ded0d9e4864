"""Writing a shift's run to one ``.rrd`` file: :func:`record_shift`.

The map of a single run and a fleet (:mod:`.writer`, :mod:`.fleet`): the
plane z = 0 of a z-up 3D space, scene coordinates. What it holds, on the
``sim_time`` duration timeline:

* static: the floor (``world``, ``world/bounds``, ``world/obstacles/<name>``,
  ``world/hazard``, the labelled ``world/points``: docks, pick faces, stations)
  and ``shift/summary`` (Markdown: tasks done, throughput, flow time,
  utilisation, contacts, least separation, what was left undone, one line per
  robot);
* per controller tick (the run's trace): ``world/robots/<name>`` (its centre,
  a disc of fixed screen size) and ``world/robots/<name>/heading`` (an arrow in
  the robot's own colour);
* at every change of a robot's state: the disc's colour (:data:`.style.LOADED`
  from the end of the dwell at a pickup to the end of the one at the drop,
  :data:`.style.EMPTY` otherwise, :data:`.style.BROKEN` while broken down) and
  its label (drawn under it), ``name: task`` (``name`` when on no task, ``name: BROKEN
  (task)`` while broken down); ``world/robots/<name>/plan``, the trip it is on
  (thin, translucent, in its colour), from the trip's start;
* the queue: ``metrics/queue/open`` (tasks released, not yet picked up) and
  ``metrics/queue/carried`` (picked up, not yet dropped), step series, and
  ``shift/queue``, a Markdown text naming the open tasks at every change;
* events: ``events`` (TextLog: each pickup and drop INFO, breakdowns WARN,
  repairs INFO, collisions and faults ERROR) and ``world/events`` (markers of
  the breakdowns, collisions and faults, labelled where no worse one is near);
* a blueprint: the floor beside the queue plot (up to the largest count), the
  queue, the summary and the event log.

Lengths u, times s.
"""

from __future__ import annotations

import math
import os
import pathlib

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from arcpath.planner.fleet.tasks import ShiftPlan

from ..shift import ShiftSimResult
from .blueprint import series_view
from .fleet import FLEET_PLAN_Z, event_text, floor_blueprint, log_fleet_floor, log_poses, robot_color, with_z, write_rrd
from .geometry import spread_labels
from .names import SIM_TIMELINE, duration_ns, unique_names
from .style import BROKEN, EMPTY, EVENT_COLORS, EVENT_DEFAULT, EVENT_RANK, LOADED, QUEUE_STYLE, SHIFT_EVENT_LEVELS
from .writer import LABEL_GAP, fmt_xy

__all__ = ["SHIFT_VIEW_NAMES", "queue_counts", "record_shift", "robot_states", "shift_blueprint", "shift_summary"]

#: Names of the views :func:`shift_blueprint` declares.
SHIFT_VIEW_NAMES = ("Floor", "Task queue", "Open tasks", "Shift", "Events")


def robot_states(result: ShiftSimResult, k: int) -> list[tuple[float, str, str | None]]:
    """``(t, state, task)`` of robot ``k`` at every change: ``state`` is ``loaded``, ``empty`` or
    ``broken``; ``task`` the task of the trip it is on or dwells after (None: none, e.g. going home)."""
    r = result.robots[k]
    out: list[tuple[float, str, str | None]] = []
    loaded, broken, task = False, False, None
    out.append((0.0, "empty", None))
    for m in r.milestones:
        if m.kind == "trip":
            task = m.task
        elif m.kind == "picked":
            loaded = True
        elif m.kind == "dropped":
            loaded = False
        elif m.kind in ("breakdown", "repaired"):
            broken = m.kind == "breakdown"
        else:
            continue
        state = "broken" if broken else "loaded" if loaded else "empty"
        if out[-1][0] == m.t:
            out.pop()
        out.append((m.t, state, task))
    return out


def queue_counts(result: ShiftSimResult) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[list[str]]]:
    """``t`` (s) of every change, the open and carried counts just after it, and the open tasks'
    names: a task is open from its release until its pickup's dwell ends, carried until its drop's."""
    changes: list[tuple[float, int, str, str]] = []  # (t, order, task, what): releases first at a tie
    for task in result.tasks:
        changes.append((task.release, 0, task.name, "release"))
        if task.picked is not None:
            changes.append((task.picked, 1, task.name, "picked"))
        if task.dropped is not None:
            changes.append((task.dropped, 2, task.name, "dropped"))
    changes.sort()
    open_now: list[str] = []
    carried = 0
    ts: list[float] = []
    opens: list[int] = []
    carries: list[int] = []
    names: list[list[str]] = []
    for t, _, name, what in changes:
        if what == "release":
            open_now.append(name)
        elif what == "picked":
            if name in open_now:
                open_now.remove(name)
            carried += 1
        else:
            carried -= 1
        if ts and ts[-1] == t:
            ts.pop(), opens.pop(), carries.pop(), names.pop()
        ts.append(t)
        opens.append(len(open_now))
        carries.append(carried)
        names.append(list(open_now))
    return np.array(ts), np.array(opens), np.array(carries), names


def shift_blueprint(bounds: tuple[float, float, float, float], peak: int) -> rrb.Blueprint:
    """The floor beside the queue counts (0 to a little above ``peak``, the largest count, over the
    whole run), the open tasks, the shift's summary and the events."""
    return floor_blueprint(
        bounds,
        (3, 2),
        rrb.Vertical(
            series_view("Task queue", ["/metrics/queue/**"], 0.0, max(float(peak), 1.0) * 1.1),
            rrb.Horizontal(
                rrb.TextDocumentView(name="Open tasks", origin="/shift/queue"),
                rrb.TextDocumentView(name="Shift", origin="/shift/summary"),
                column_shares=[1, 2],
            ),
            rrb.TextLogView(name="Events", origin="/events"),
            row_shares=[2, 3, 2],
        ),
    )


def record_shift(
    path: str | os.PathLike,
    plan: ShiftPlan,
    result: ShiftSimResult,
    *,
    plan_step: float = 1.0,
    robot_radius: float | None = None,
) -> pathlib.Path:
    """Write the shift's run to ``path`` (an ``.rrd``); returns the path. Trips are drawn every
    ``plan_step`` u. Written under a temporary name and renamed when complete; a failure leaves
    ``<stem>.partial.rrd``."""
    radius = robot_radius if robot_radius is not None else plan.scene.robot.radius
    _, opens, carried, _ = queue_counts(result)
    peak = int(max(opens.max(initial=0), carried.max(initial=0)))
    return write_rrd(
        path,
        shift_blueprint(plan.scene.bounds, peak),
        lambda rec: _write(rec, plan, result, radius, plan_step),
    )


_STATE_COLORS = {"loaded": LOADED, "empty": EMPTY, "broken": BROKEN}


def _label(name: str, state: str, task: str | None) -> str:
    if state == "broken":
        return f"{name}: BROKEN ({task})" if task else f"{name}: BROKEN"
    return f"{name}: {task}" if task else name


def _write(rec: rr.RecordingStream, plan: ShiftPlan, result: ShiftSimResult, radius: float, plan_step: float) -> None:
    log = rec.log
    side, step, arrow = log_fleet_floor(rec, plan.scene, radius)
    names = unique_names(r.name for r in result.robots)
    events: list[tuple[float, str, tuple[float, float], str]] = []
    for k, (r, name, trips) in enumerate(zip(result.robots, names, plan.trips)):
        color = robot_color(k)
        base = f"world/robots/{name}"
        log(
            base,
            rr.Points3D.from_fields(
                radii=rr.Radius.ui_points(9.0), point_shading=rr.components.PointShading.Flat, show_labels=True
            ),
            static=True,
        )
        log(
            f"{base}/heading",
            rr.Arrows3D.from_fields(colors=[color], radii=rr.Radius.ui_points(2.5)),
            static=True,
        )
        if r.trace["t"].size == 0:
            continue
        log_poses(rec, base, r.trace, arrow)
        # state: the disc's colour and the arrow's label, temporal rows at every change
        for ts, state, task in robot_states(result, k):
            rec.set_time(SIM_TIMELINE, duration=duration_ns(float(ts)))
            log(base, rr.Points3D.from_fields(colors=[_STATE_COLORS[state]], labels=[_label(r.name, state, task)]))
        # the trip it is on, from its start
        faint = (*color[:3], 110)
        for m in r.milestones:
            if m.kind == "trip":
                rec.set_time(SIM_TIMELINE, duration=duration_ns(float(m.t)))
                path = trips[m.trip].trajectory.path
                log(
                    f"{base}/plan",
                    rr.LineStrips3D(
                        [with_z(path.sample(plan_step), FLEET_PLAN_Z * step)],
                        colors=[faint],
                        radii=rr.Radius.ui_points(1.0),
                    ),
                )
            elif m.kind in ("picked", "dropped"):
                where = fmt_xy(*m.position)
                events.append((m.t, m.kind, m.position, f"{r.name}: {m.kind} {m.task} at t={m.t:.2f} s, {where}"))
            elif m.kind == "breakdown":
                until = next((b for a, b in r.breakdowns if a <= m.t < b), m.t)
                text = f"{r.name}: breakdown at t={m.t:.2f} s, {fmt_xy(*m.position)}: stands until t={until:.2f} s"
                events.append((m.t, "breakdown", m.position, text))
            elif m.kind == "repaired":
                events.append((m.t, "repaired", m.position, f"{r.name}: repaired at t={m.t:.2f} s, goes on"))
        if r.trips_done == r.trips and r.trip_times:
            rec.set_time(SIM_TIMELINE, duration=duration_ns(float(r.trip_times[-1][2])))
            log(f"{base}/plan", rr.Clear(recursive=False))  # parked for good: no trip drawn
        for e in r.events:
            events.append((e.t, e.kind, e.position, event_text(r.name, e)))
    _write_queue(rec, result)
    events.sort(key=lambda e: e[0])
    marked = [e for e in events if e[1] not in ("picked", "dropped", "repaired")]
    labelled = spread_labels([e[2] for e in marked], LABEL_GAP * side, [EVENT_RANK.get(e[1], 1) for e in marked])
    shown: list[tuple[tuple[float, float], str, bool]] = []
    marks = iter(labelled)
    for te, kind, pos, text in events:
        rec.set_time(SIM_TIMELINE, duration=duration_ns(float(te)))
        log("events", rr.TextLog(text, level=SHIFT_EVENT_LEVELS.get(kind, "WARN")))
        if kind in ("picked", "dropped", "repaired"):
            continue
        shown.append((pos, kind, next(marks)))
        log(
            "world/events",
            rr.Points3D(
                [(*p, 0.0) for p, _, _ in shown],
                labels=[kd if lab else "" for _, kd, lab in shown],
                colors=[BROKEN if kd == "breakdown" else EVENT_COLORS.get(kd, EVENT_DEFAULT) for _, kd, _ in shown],
                radii=rr.Radius.ui_points(6.0),
                show_labels=True,
                point_shading=rr.components.PointShading.Flat,
            ),
        )
    log("shift/summary", rr.TextDocument(shift_summary(plan, result), media_type="text/markdown"), static=True)


def _write_queue(rec: rr.RecordingStream, result: ShiftSimResult) -> None:
    """The queue's step series and the open tasks' text at every change."""
    for key, (label, color) in QUEUE_STYLE.items():
        rec.log(
            f"metrics/queue/{key}",
            rr.SeriesLines(
                names=[label],
                colors=[color],
                widths=[2.0],
                interpolation_mode=rr.components.InterpolationMode.StepAfter,
                aggregation_policy=rr.components.AggregationPolicy.Max,
            ),
            static=True,
        )
    t, opens, carried, names = queue_counts(result)
    if t.size == 0:
        return
    # a step series: each count holds until the next change, the last to the run's end
    ts = np.append(t, max(result.end, float(t[-1])))
    index = [rr.TimeColumn(SIM_TIMELINE, duration=duration_ns(ts))]
    for key, counts in (("open", opens), ("carried", carried)):
        values = np.append(counts, counts[-1]).astype(float)
        rec.send_columns(f"metrics/queue/{key}", indexes=index, columns=rr.Scalars.columns(scalars=values))
    for ti, n_open, n_car, open_names in zip(t, opens, carried, names):
        rec.set_time(SIM_TIMELINE, duration=duration_ns(float(ti)))
        shown = ", ".join(open_names[:40]) + (f" and {len(open_names) - 40} more" if len(open_names) > 40 else "")
        text = f"# Open tasks: {n_open}\n\n{shown or '(none)'}\n\ncarried: {n_car}\n"
        rec.log("shift/queue", rr.TextDocument(text, media_type="text/markdown"))


def shift_summary(plan: ShiftPlan, result: ShiftSimResult) -> str:
    """The shift's outcome as Markdown: tasks done, throughput, flow time, utilisation, contacts, the
    least separation, what was left undone, and one line per robot."""
    clean = "clean" if result.clean else "**not clean**"
    flow = result.flow_time
    lines = [
        "# Shift",
        "",
        f"* scene: `{plan.scene.name}`, {len(result.robots)} robots, {len(result.tasks)} tasks, dwell {plan.dwell:g} s",
        f"* outcome: {clean}; robot contacts {result.robot_contacts}, collisions {result.collisions}",
        f"* done: {result.completed} of {len(result.tasks)} by t={result.makespan:.1f} s "
        f"(bound {plan.lower_bound:.1f} s); {result.throughput_per_hour:.1f} tasks/h",
    ]
    if flow["mean"] is not None:
        lines.append(f"* flow time (release to drop): mean {flow['mean']:.1f} s, p95 {flow['p95']:.1f} s")
    lines.append(f"* utilisation: {100.0 * result.utilisation:.1f} %")
    lines.append("* robot discs: amber loaded, slate empty, magenta broken down; labels `robot: task`")
    sep = "inf" if not math.isfinite(result.min_separation) else f"{result.min_separation:.3f} u"
    lines.append(f"* least separation: {sep} (required {plan.separation:g} u)")
    for b in plan.breakdowns:
        lines.append(f"* breakdown: {b.robot} from t={b.at:g} s for {b.duration:g} s")
    undone = result.left_undone
    if undone:
        named = ", ".join(f"{t.name} ({t.state})" for t in undone[:20])
        lines.append(f"* **left undone** at t={result.end:.1f} s: {named}" + (" ..." if len(undone) > 20 else ""))
    lines += ["", "| robot | trips | tasks | busy (s) |", "|---|---:|---:|---:|"]
    for r in result.robots:
        tasks = sum(1 for m in r.milestones if m.kind == "dropped")
        lines.append(f"| {r.name} | {r.trips_done}/{r.trips} | {tasks} | {r.busy:.1f} |")
    return "\n".join(lines) + "\n"
