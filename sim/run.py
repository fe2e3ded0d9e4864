"""Run a simulation: a robot in a pymunk world tracking a planned path.

The loop: every ``1 / control_rate`` s the controller reads the body's pose
and forward speed and commands a speed and turn rate; these become wheel
set-points (saturated to keep the curvature); every physics step the wheels
slew toward them and the physics advances. Every ``batch_steps`` steps the
monitors check the batch, events go to the result (and the recorder), and
a stopping finding (rollover, tracking fault, invalid state) ends the run
at the step it happened: later steps of that batch are dropped.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable

import numpy as np

from arcpath.controllers.drive import wheel_speeds
from arcpath.controllers.params import PursuitParams
from arcpath.controllers.pursuit import Pose, PurePursuitController
from arcpath.planner.geometry import Path
from arcpath.planner.scene import Scene
from arcpath.planner.speed import SpeedLaw

from .monitors import ClearanceMonitor, RolloverMonitor, TrackingMonitor, invalid_state
from .params import RobotParams, SimParams
from .types import (
    END_GOAL,
    END_INVALID,
    END_ROLLOVER,
    END_STALLED,
    END_TIME_LIMIT,
    END_TRACKING,
    STEP_KEYS,
    Event,
    Recorder,
    SimResult,
    Trace,
)
from .world import World

__all__ = ["planned_time", "simulate"]

# Raw per-step columns recorded by the loop.
_RAW = ("t", "x", "y", "heading", "vx", "vy", "omega", "wheel_left", "wheel_right", "progress", "command_speed")


def planned_time(path: Path, law: SpeedLaw) -> float:
    """Time (s) to drive ``path`` at ``v0`` on lines and ``v(radius)`` on arcs,
    with instantaneous speed changes (the planner's figure)."""
    return float(sum(path.segment_times(law.turn_limit, law.straight)))


class _Batch:
    """Preallocated per-step columns for one batch."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.cols = {k: np.empty(size) for k in _RAW}
        self.n = 0

    def view(self, n: int | None = None) -> dict[str, np.ndarray]:
        n = self.n if n is None else n
        return {k: v[:n].copy() for k, v in self.cols.items()}


def _last_finite(
    x: np.ndarray, y: np.ndarray, earlier: list[dict[str, np.ndarray]], start: tuple[float, float]
) -> tuple[float, float]:
    """The last finite (x, y) of a batch's rows, else of the earlier chunks, else ``start`` (u)."""
    for xs, ys in [(x, y)] + [(ch["x"], ch["y"]) for ch in reversed(earlier)]:
        ok = np.flatnonzero(np.isfinite(xs) & np.isfinite(ys))
        if ok.size:
            return float(xs[ok[-1]]), float(ys[ok[-1]])
    return start


def simulate(
    scene: Scene,
    path: Path,
    robot: RobotParams = RobotParams(),
    sim: SimParams = SimParams(),
    pursuit: PursuitParams = PursuitParams(),
    recorder: Recorder | None = None,
    progress: Callable[[float], None] | None = None,
) -> SimResult:
    """Simulate the robot driving ``path`` through ``scene``.

    Parameters
    ----------
    scene : obstacles, bounds, clearance and speed law
    path : the planned path; the robot starts at rest at its start, facing along it
    robot, sim, pursuit : parameters of the robot, the run and the controller
    recorder : optional; receives ``log_static`` once, ``log_steps`` per batch
        and ``log_event`` per event. The caller finishes or aborts it.
    progress : optional ``callable(fraction)``: the fraction (0..1) of the
        path's length driven, at most every ``sim.progress_interval`` s of wall time

    Returns
    -------
    SimResult
    """
    wall0 = _time.perf_counter()
    if not path.segments or path.length <= 0.0:
        raise ValueError("simulate needs a path of positive length")
    law = scene.speed
    t_plan = planned_time(path, law)
    t_limit = sim.time_limit if sim.time_limit is not None else sim.time_limit_factor * t_plan + sim.time_limit_slack
    dt = sim.dt
    sub = sim.substeps
    max_steps = math.ceil(t_limit / dt - 1e-9)

    x0, y0 = path.start
    world = World(scene, robot, (x0, y0, path.segments[0].start_heading))
    body = world.body
    controller = PurePursuitController(path, law, pursuit)
    rollover = RolloverMonitor(law)
    clearance = ClearanceMonitor(scene, sim.clearance_tol)
    tracking = TrackingMonitor(path, pursuit.progress_window, sim.max_cross_track)

    if recorder is not None:
        recorder.log_static(scene, path, robot.radius, t_plan)

    chunks: list[dict[str, np.ndarray]] = []
    events: list[Event] = []
    end_reason, end_detail = "", ""
    end_t: float | None = None  # set when a batch finding ends the run early

    batch = _Batch(sim.batch_steps)
    cols = batch.cols
    c_t, c_x, c_y, c_h = cols["t"], cols["x"], cols["y"], cols["heading"]
    c_vx, c_vy, c_w = cols["vx"], cols["vy"], cols["omega"]
    c_wl, c_wr, c_s, c_vc = cols["wheel_left"], cols["wheel_right"], cols["progress"], cols["command_speed"]

    scale = sim.speed_scale
    b = robot.track_width
    wmax = robot.wheel_max_speed
    length = path.length
    last_report = -math.inf
    stall_ref_t, stall_ref_s = 0.0, 0.0
    s_prog, v_cmd = 0.0, 0.0
    step = 0
    contacts_done = [0]
    reached = False
    stop = False

    def flush() -> bool:
        """Monitor the batch, keep its rows and events; True when the run must stop."""
        nonlocal end_reason, end_detail, end_t
        n = batch.n
        if n == 0:
            return False
        raw = batch.view(n)
        t, x, y = raw["t"], raw["x"], raw["y"]
        speed = np.hypot(raw["vx"], raw["vy"])
        roll = rollover.check(t, x, y, speed, raw["omega"])
        clr = clearance.check(t, x, y)
        trk = tracking.check(x, y, raw["progress"])
        bad = np.flatnonzero(invalid_state(x, y, speed, raw["omega"], sim.max_speed))
        stops = []
        if bad.size:
            i = int(bad[0])
            stops.append((i, END_INVALID, f"non-finite or exploding state at t={t[i]:.3f} s (speed {speed[i]:.3g} u/s)"))
        if sim.stop_on_rollover and roll.first_rollover is not None:
            i = roll.first_rollover
            stops.append(
                (
                    i,
                    END_ROLLOVER,
                    (
                        f"rollover at t={t[i]:.3f} s: speed {speed[i]:.4f} u/s above "
                        f"v(rho)={roll.speed_limit[i]:.4f} u/s at turn radius {roll.turn_radius[i]:.3f} u"
                    ),
                )
            )
        if trk.first_fault is not None:
            i = trk.first_fault
            stops.append(
                (
                    i,
                    END_TRACKING,
                    f"cross-track error {trk.error[i]:.3f} u above {sim.max_cross_track:g} u at t={t[i]:.3f} s",
                )
            )
        keep = n
        if stops:
            i, reason, detail = min(stops, key=lambda item: item[0])
            keep = i + 1
            end_reason, end_detail, end_t = reason, detail, float(t[i])
        rows = {k: v[:keep] for k, v in raw.items()}
        rows["speed"] = speed[:keep]
        rows["turn_radius"] = roll.turn_radius[:keep]
        rows["speed_limit"] = roll.speed_limit[:keep]
        rows["cross_track_error"] = trk.error[:keep]
        rows["clearance"] = clr.clearance[:keep]
        chunks.append(rows)
        t_last = float(t[keep - 1])
        new_events = [e for e in roll.events + clr.events if e.t <= t_last]
        while contacts_done[0] < len(world.contacts) and world.contacts[contacts_done[0]].t <= t_last + 1e-12:
            c = world.contacts[contacts_done[0]]
            contacts_done[0] += 1
            new_events.append(
                Event(c.t, "collision", c.position, {"obstacle": c.obstacle, "contact_x": c.point[0], "contact_y": c.point[1]})
            )
        if end_reason in (END_INVALID, END_TRACKING):
            i = keep - 1
            where = _last_finite(x[:keep], y[:keep], chunks[:-1], (x0, y0))
            new_events.append(Event(t_last, "fault", where, {"reason": end_reason, "detail": end_detail}))
        new_events.sort(key=lambda e: e.t)
        events.extend(new_events)
        if recorder is not None:
            chunk = {k: rows[k] for k in STEP_KEYS}
            drawable = np.isfinite(chunk["x"]) & np.isfinite(chunk["y"]) & np.isfinite(chunk["heading"])
            if not drawable.all():  # a blown-up state cannot be drawn: the recording ends at the last sane one
                chunk = {k: v[drawable] for k, v in chunk.items()}
            chunk["turn_radius"] = np.minimum(chunk["turn_radius"], sim.turn_radius_cap)
            recorder.log_steps(chunk)
            for e in new_events:
                recorder.log_event(e)
        batch.n = 0
        return bool(stops)

    while step < max_steps and not stop:
        if step % sub == 0:
            p = body.position
            px, py, heading = p.x, p.y, body.angle
            vel = body.velocity
            if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(heading)):
                break  # the last batch's monitors name the step and the reason
            v_fwd = vel.x * math.cos(heading) + vel.y * math.sin(heading)
            cmd = controller.command(Pose(px, py, heading), v_fwd, world.time)
            s_prog = cmd.progress
            if cmd.done:
                reached = True
                break
            if s_prog > stall_ref_s + sim.stall_distance:
                stall_ref_t, stall_ref_s = world.time, s_prog
            elif world.time - stall_ref_t >= sim.stall_time:
                end_reason = END_STALLED
                end_detail = (
                    f"no progress for {sim.stall_time:g} s (stuck at {s_prog:.2f} of {length:.2f} u, "
                    f"t={world.time:.3f} s)"
                )
                break
            v_cmd = cmd.v * scale
            vl, vr = wheel_speeds(v_cmd, cmd.omega * scale, b, wmax)
            world.set_wheel_targets(vl, vr)
            if progress is not None:
                now = _time.perf_counter()
                if now - last_report >= sim.progress_interval:
                    last_report = now
                    progress(min(max(s_prog / length, 0.0), 1.0))
        world.step(dt)
        step += 1
        i = batch.n
        p = body.position
        vel = body.velocity
        c_t[i] = world.time
        c_x[i] = p.x
        c_y[i] = p.y
        c_h[i] = body.angle
        c_vx[i] = vel.x
        c_vy[i] = vel.y
        c_w[i] = body.angular_velocity
        c_wl[i] = world.wheel_left
        c_wr[i] = world.wheel_right
        c_s[i] = s_prog
        c_vc[i] = v_cmd
        batch.n = i + 1
        if batch.n == batch.size:
            stop = flush()
    if not stop:
        stop = flush()

    t_end = world.time if end_t is None else end_t
    if end_t is not None:
        reached = False  # a monitor stopped the run before the goal
    if not end_reason:
        if reached:
            end_reason, end_detail = END_GOAL, f"goal reached at t={t_end:.3f} s"
        elif step >= max_steps:
            end_reason = END_TIME_LIMIT
            end_detail = f"goal not reached within the time limit of {t_limit:.3f} s"
        else:  # a non-finite pose seen by the controller before the monitors
            end_reason, end_detail = END_INVALID, f"non-finite state at t={t_end:.3f} s"
    if end_reason in (END_TIME_LIMIT, END_STALLED) or (end_reason == END_INVALID and end_t is None):
        x_e, y_e = (float(body.position.x), float(body.position.y))
        fault = Event(t_end, "fault", (x_e if math.isfinite(x_e) else 0.0, y_e if math.isfinite(y_e) else 0.0),
                      {"reason": end_reason, "detail": end_detail})
        events.append(fault)
        if recorder is not None:
            recorder.log_event(fault)
    if reached:
        x_e, y_e = float(body.position.x), float(body.position.y)
        goal = Event(t_end, "goal", (x_e, y_e), {"distance_to_end": math.hypot(x_e - path.end[0], y_e - path.end[1])})
        events.append(goal)
        if recorder is not None:
            recorder.log_event(goal)

    events.sort(key=lambda e: e.t)

    if chunks:
        trace = Trace(
            **{
                name: np.concatenate([ch[key] for ch in chunks])
                for name, key in (
                    ("t", "t"),
                    ("x", "x"),
                    ("y", "y"),
                    ("heading", "heading"),
                    ("speed", "speed"),
                    ("omega", "omega"),
                    ("turn_radius", "turn_radius"),
                    ("speed_limit", "speed_limit"),
                    ("cross_track_error", "cross_track_error"),
                    ("clearance", "clearance"),
                    ("wheel_left", "wheel_left"),
                    ("wheel_right", "wheel_right"),
                    ("progress", "progress"),
                    ("command_speed", "command_speed"),
                )
            }
        )
    else:
        trace = Trace.empty()
    xs = np.concatenate([[x0], trace.x])
    ys = np.concatenate([[y0], trace.y])
    finite = np.isfinite(xs) & np.isfinite(ys)
    distance = float(np.hypot(np.diff(xs[finite]), np.diff(ys[finite])).sum()) if finite.sum() > 1 else 0.0

    def _count(kind: str) -> int:
        return sum(1 for e in events if e.kind == kind)

    return SimResult(
        reached_goal=reached,
        time=t_end,
        distance=distance,
        collisions=_count("collision"),
        rollovers=_count("rollover"),
        overspeeds=_count("overspeed"),
        clearance_violations=_count("clearance"),
        min_clearance=float(np.nanmin(trace.clearance)) if np.isfinite(trace.clearance).any() else math.inf,
        max_tracking_error=float(np.nanmax(trace.cross_track_error)) if len(trace) else 0.0,
        steps=len(trace),
        wall_time=_time.perf_counter() - wall0,
        events=tuple(events),
        end_reason=end_reason,
        end_detail=end_detail,
        planned_time=t_plan,
        trace=trace,
    )
