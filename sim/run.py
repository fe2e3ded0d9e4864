"""Run a simulation: a robot in a pymunk world tracking a planned path.

The loop: every ``1 / control_rate`` s the controller reads the body's pose
and forward speed and commands a speed and turn rate; these become wheel
set-points (saturated to keep the curvature); every physics step the wheels
slew toward them and the physics advances. Every ``batch_steps`` steps the
monitors check the batch, events go to the result (and the recorder), and
a stopping finding (rollover, tracking fault, invalid state) ends the run
at the step it happened: later steps of that batch are dropped.

The pieces, each small: :class:`StepLog` holds one batch of raw per-step
columns; :func:`check_batch` runs the monitors over a batch and says where
(and why) it must stop; :class:`Run` owns one run's state and advances it
one control tick (:meth:`Run.control`) and one physics step
(:meth:`Run.physics_step`) at a time; :func:`end_of_run` names how the run
ended; :func:`build_result` assembles the :class:`~sim.types.SimResult`.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from arcpath.controllers.drive import wheel_speeds
from arcpath.controllers.params import MAX_SLIP_MARGIN, PursuitParams
from arcpath.controllers.protective import ProtectiveParams
from arcpath.controllers.pursuit import Pose, PurePursuitController, goal_tolerance
from arcpath.controllers.speed_profile import slip_aware_law
from arcpath.planner.errors import UnsupportedError
from arcpath.planner.geometry import Path, Point
from arcpath.planner.profile import drive_profile
from arcpath.planner.scene import Scene
from arcpath.planner.scene_io import check_robot_fits
from arcpath.planner.speed import path_time

from .disturb import Disturbance, Disturber
from .monitors import (
    ClearanceMonitor,
    ObstacleIndex,
    RolloverMonitor,
    StallMonitor,
    TrackingMonitor,
    invalid_state,
)
from .online import OnlineGuard, is_online
from .params import RobotParams, SimParams
from .types import (
    END_BLOCKED,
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

__all__ = [
    "KINK_ANGLE",
    "MAX_STEPS",
    "BatchFindings",
    "Run",
    "StepLog",
    "build_result",
    "check_batch",
    "check_followable",
    "end_of_run",
    "expected_slip",
    "follow_problem",
    "simulate",
    "time_limit",
]

#: Raw per-step columns recorded by the loop.
RAW_KEYS = ("t", "x", "y", "heading", "vx", "vy", "omega", "wheel_left", "wheel_right", "progress", "command_speed")

#: Trace fields, in :class:`~sim.types.Trace` order, and the chunk column each comes from.
_TRACE_KEYS = (
    "t",
    "x",
    "y",
    "heading",
    "speed",
    "omega",
    "turn_radius",
    "speed_limit",
    "cross_track_error",
    "clearance",
    "wheel_left",
    "wheel_right",
    "progress",
    "command_speed",
)


def expected_slip(pursuit: PursuitParams, disturbance: Disturbance | None) -> float:
    """Wheel slip (fraction) the run's schedule allows for.

    A controller with a ``slip_margin`` drives every turn at the slip-aware
    limit from the start; one with a ``slip_allowance`` does so once it has
    measured slip, which a run whose wheels slip (``disturbance.slip`` > 0)
    shows it within a few control ticks. Such a run is judged (stall monitor,
    time limit) against the drive profile of a robot that allows for
    ``max(allowance, disturbance.slip)``, slowed by as much
    (:func:`~controllers.speed_profile.slip_aware_law`): the schedule the
    controller then keeps ahead of. 0 otherwise: the plan's own schedule.

    Raises
    ------
    UnsupportedError : the wheels may slip more than the turn-speed limits can
        allow for (:data:`~controllers.params.MAX_SLIP_MARGIN`; exit code 2),
        one line naming the limit; before any work, not as a crash in the run
    """
    if pursuit.slip_margin > 0.0:
        return pursuit.slip_margin
    if disturbance is None or not disturbance.slip or not pursuit.limit_turn_speed:
        return 0.0
    if disturbance.slip > MAX_SLIP_MARGIN:
        raise UnsupportedError(
            f"wheel slip {disturbance.slip:g} is above {MAX_SLIP_MARGIN:g}, the most the controller's turn-speed "
            "limits can allow for (PursuitParams.slip_margin); lower slip= or drive without the limits "
            "(--no-turn-limit)"
        )
    return max(pursuit.slip_allowance, disturbance.slip)


#: A heading change (rad) at a joint above this is a kink the robot cannot
#: drive through (far above the planner's G1 tolerance, 1e-6 rad).
KINK_ANGLE = 1e-3

#: Most physics steps a run may need (its time limit over ``dt``): about 48 days of
#: robot time at 240 Hz. A plan slower than that (an arc at 1e-300 u/s under a
#: steep speed law) is refused, not simulated for ever.
MAX_STEPS = 1_000_000_000


def follow_problem(path: Path, scene: Scene, robot: RobotParams, sim: SimParams = SimParams()) -> str | None:
    """Why the controller cannot follow ``path`` at all with ``robot`` (one
    line), or None when it can.

    * a heading kink at a joint (a plan with ``min_turn_radius = 0`` turns on
      the spot at a waypoint or a corner): pure pursuit drives through a
      kink at speed, and the drive profile has no stop for it;
    * a drive time that is not finite, or a run that would take more than
      :data:`MAX_STEPS` physics steps (an arc so slow under the speed law
      that it would be driven for ever).
    """
    segs = [seg for seg in path.segments if seg.length > 0]
    for a, b in itertools.pairwise(segs):
        turn = math.remainder(b.start_heading - a.end_heading, 2.0 * math.pi)
        if abs(turn) > KINK_ANGLE:
            x, y = b.start
            return (
                f"the path turns on the spot by {math.degrees(abs(turn)):.1f} deg at ({x:g}, {y:g}): the "
                "controller cannot follow a kink (plan with min_turn_radius > 0 to simulate)"
            )
    prof = drive_profile(path, scene.speed, robot)
    steps = time_limit(sim, prof.time) / sim.dt
    if not math.isfinite(prof.time) or steps > MAX_STEPS:
        slow = min(prof.pieces, key=lambda p: max(p.v0, p.v1), default=None)
        where = "" if slow is None else f", {max(slow.v0, slow.v1):.3g} u/s at {slow.s0:.2f} u"
        return (
            f"the plan's drive time is {prof.time:.3g} s{where}: more than {MAX_STEPS:.0e} physics steps "
            f"of {sim.dt:g} s, a run that would not end"
        )
    return None


def check_followable(path: Path, scene: Scene, robot: RobotParams | None = None, sim: SimParams = SimParams()) -> None:
    """Raise :class:`~planner.errors.UnsupportedError` (exit 2) with
    :func:`follow_problem`'s reason where the controller cannot follow ``path``."""
    problem = follow_problem(path, scene, scene.robot if robot is None else robot, sim)
    if problem is not None:
        raise UnsupportedError(f"cannot simulate: {problem}")


def time_limit(sim: SimParams, planned: float) -> float:
    """The run's time limit (s): ``sim.time_limit``, else ``factor * planned + slack``."""
    return sim.time_limit if sim.time_limit is not None else sim.time_limit_factor * planned + sim.time_limit_slack


class StepLog:
    """Preallocated raw per-step columns (:data:`RAW_KEYS`) for one batch of ``size`` steps."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.cols = {k: np.empty(size) for k in RAW_KEYS}
        self._order = tuple(self.cols[k] for k in RAW_KEYS)
        self.n = 0

    @property
    def full(self) -> bool:
        return self.n == self.size

    def append(self, *values: float) -> None:
        """One step's values, in :data:`RAW_KEYS` order."""
        i = self.n
        for col, v in zip(self._order, values, strict=True):
            col[i] = v
        self.n = i + 1

    def take(self) -> dict[str, np.ndarray]:
        """Copies of the filled rows; the log is empty afterwards."""
        out = {k: v[: self.n].copy() for k, v in self.cols.items()}
        self.n = 0
        return out


def _last_finite(
    x: np.ndarray, y: np.ndarray, earlier: list[dict[str, np.ndarray]], start: Point
) -> tuple[float, float]:
    """The last finite (x, y) of a batch's rows, else of the earlier chunks, else ``start`` (u)."""
    for xs, ys in [(x, y)] + [(ch["x"], ch["y"]) for ch in reversed(earlier)]:
        ok = np.flatnonzero(np.isfinite(xs) & np.isfinite(ys))
        if ok.size:
            return float(xs[ok[-1]]), float(ys[ok[-1]])
    return start


@dataclass(frozen=True, slots=True)
class BatchFindings:
    """What the monitors found in one batch.

    Attributes
    ----------
    rows : the batch's columns (raw plus ``speed``, ``turn_radius``,
        ``speed_limit``, ``cross_track_error``, ``clearance``), cut after the stopping step
    events : rollover, overspeed and clearance events up to the last kept step
    stop : (reason, detail, t) of the earliest stopping finding, or None
    """

    rows: dict[str, np.ndarray]
    events: tuple[Event, ...]
    stop: tuple[str, str, float] | None


def check_batch(
    raw: dict[str, np.ndarray],
    rollover: RolloverMonitor,
    clearance: ClearanceMonitor,
    tracking: TrackingMonitor,
    sim: SimParams,
) -> BatchFindings:
    """Run the monitors over one batch of raw columns and find where it must stop."""
    t, x, y = raw["t"], raw["x"], raw["y"]
    n = t.size
    speed = np.hypot(raw["vx"], raw["vy"])
    roll = rollover.check(t, x, y, speed, raw["omega"])
    clr = clearance.check(t, x, y)
    trk = tracking.check(x, y, raw["progress"])
    bad = np.flatnonzero(invalid_state(x, y, speed, raw["omega"], sim.max_speed))
    stops: list[tuple[int, str, str]] = []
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
    keep, stop = n, None
    if stops:
        i, reason, detail = min(stops, key=lambda item: item[0])
        keep, stop = i + 1, (reason, detail, float(t[i]))
    rows = {k: v[:keep] for k, v in raw.items()}
    rows["speed"] = speed[:keep]
    rows["turn_radius"] = roll.turn_radius[:keep]
    rows["speed_limit"] = roll.speed_limit[:keep]
    rows["cross_track_error"] = trk.error[:keep]
    rows["clearance"] = clr.clearance[:keep]
    t_last = float(t[keep - 1])
    events = tuple(e for e in roll.events + clr.events if e.t <= t_last)
    return BatchFindings(rows, events, stop)


class Run:
    """One run's state: the world, the controller, the monitors, the kept rows and events.

    :func:`simulate` drives it: :meth:`control` every controller tick,
    :meth:`physics_step` every physics step, :meth:`flush` every full batch.
    """

    def __init__(
        self,
        scene: Scene,
        path: Path,
        robot: RobotParams,
        sim: SimParams,
        pursuit: PursuitParams,
        recorder: Recorder | None,
        progress: Callable[[float], None] | None,
        disturbance: Disturbance | None = None,
        protective: ProtectiveParams | None = None,
        waypoints: Sequence[Point] = (),
    ) -> None:
        if not path.segments or path.length <= 0.0:
            raise ValueError("simulate needs a path of positive length")
        self.scene, self.path, self.robot, self.sim = scene, path, robot, sim
        self.recorder, self.progress_callback = recorder, progress
        self.planned_time = path_time(path, scene.speed)
        # The controller's slip allowance and detection are for this robot's
        # track and wheels, whatever the params say.
        # The wheel rate the slip detection allows for is the rate the body follows the
        # wheels at: the drives' (force / mass, and the torque's at the wheels) where they are slower.
        follow = min(robot.wheel_max_accel, robot.body_accel, 0.5 * robot.track_width * robot.turn_accel)
        pursuit = dataclasses.replace(pursuit, track_width=robot.track_width, wheel_accel=follow)
        # The plan's schedule, which the controller follows while it trusts its wheels.
        plan_schedule = drive_profile(path, scene.speed, robot)
        # The schedule the stall monitor and the time limit judge the run against:
        # the plan's, or a slip-aware one where the robot allows for slip (expected_slip).
        margin = expected_slip(pursuit, disturbance)
        if margin > 0.0:
            drive_law = slip_aware_law(scene.speed, dataclasses.replace(pursuit, slip_margin=margin), schedule=True)
            self.schedule = drive_profile(path, drive_law, robot)
        else:
            self.schedule = plan_schedule
        self.t_limit = time_limit(sim, self.schedule.time)
        self.max_steps = math.ceil(self.t_limit / sim.dt - 1e-9)
        self.start: Point = path.start
        self.world = World(scene, robot, (path.start[0], path.start[1], path.segments[0].start_heading))
        # Without turn limits (a test of the rollover monitor) the robot has no schedule to slow it.
        schedule = plan_schedule if pursuit.limit_turn_speed else None
        self.controller = PurePursuitController(path, scene.speed, pursuit, schedule, bounds=scene.bounds)
        self.pursuit = pursuit
        self.rollover = RolloverMonitor(scene.speed)
        self.clearance = ClearanceMonitor(scene, sim.clearance_tol)
        self.tracking = TrackingMonitor(path, pursuit.progress_window, sim.max_cross_track)
        self.stall = StallMonitor(self.schedule, sim.stall_time)
        self.log = StepLog(sim.batch_steps)
        self.chunks: list[dict[str, np.ndarray]] = []
        self.events: list[Event] = []
        self.end_reason, self.end_detail = "", ""
        self.end_t: float | None = None  # set when a batch finding ends the run early
        self.steps = 0
        self.s_progress = 0.0
        self.v_command = 0.0
        self.reached = False
        self.goal_time: float | None = None
        self._wheels_before = (0.0, 0.0)
        self._contacts_done = 0
        self._last_report = -math.inf
        # Seeded slip, pushes and pose noise (sim.disturb); the monitors judge the true state.
        self.disturber = Disturber(disturbance) if disturbance is not None and disturbance.active else None
        # A floor that changes (movers, appearing obstacles) and the sensor with its protective field.
        self.online: OnlineGuard | None = None
        self._base_steps, self._base_t_limit = self.max_steps, self.t_limit
        self._margin = margin  # the slip the schedules allow for, for a replanned path's
        self._clock0 = 0.0  # s: when the path driven now began, on the stall clock
        if is_online(scene):
            self.online = OnlineGuard(
                scene, self.world, robot, sim.control_rate, pursuit.stop_speed, protective, patience=sim.patience
            )
            self.online.set_route(path, waypoints)  # a replan goes through those not yet reached

    def control(self) -> bool:
        """One controller tick: read the body, command the wheels. False when the
        loop must end (goal reached, stalled, or a non-finite pose)."""
        world, body = self.world, self.world.body
        p = body.position
        px, py, heading = p.x, p.y, body.angle
        if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(heading)):
            return False  # the last batch's monitors name the step and the reason
        vel = body.velocity
        v_fwd = vel.x * math.cos(heading) + vel.y * math.sin(heading)
        v_lat = -vel.x * math.sin(heading) + vel.y * math.cos(heading)
        if self.disturber is not None:
            px, py, heading = self.disturber.observe(px, py, heading)
        cmd = self.controller.command(Pose(px, py, heading), v_fwd, world.time, body.angular_velocity, v_lat)
        self.s_progress = cmd.progress
        if cmd.done:
            self.reached = True
            return False
        held = self.online.allowance if self.online is not None else 0.0  # time the field held is no stall
        stalled = self.stall.update(world.time - held - self._clock0, cmd.progress)
        if stalled:
            self.end_reason = END_STALLED
            where = f"at {cmd.progress:.2f} of {self.path.length:.2f} u, t={world.time:.3f} s"
            self.end_detail = f"{stalled} (stuck {where})"
            return False
        scale = self.sim.speed_scale
        v_cmd, omega_cmd = cmd.v, cmd.omega
        if self.online is not None:
            v_cmd, omega_cmd = self.online.limit(Pose(p.x, p.y, body.angle), v_fwd, v_cmd, omega_cmd)
            new_path = self.online.replan_step(Pose(p.x, p.y, body.angle), v_fwd, cmd.progress, self.path)
            if self.online.blocked_detail:
                self.end_reason, self.end_detail = END_BLOCKED, self.online.blocked_detail
                return False
            if new_path is not None and not self.swap_path(new_path):
                return False
            v_cmd, omega_cmd = self.online.hold(cmd.v, v_cmd, omega_cmd, v_fwd)
            if (v_cmd, omega_cmd) != (cmd.v, cmd.omega):
                self.controller.applied(v_cmd, omega_cmd)  # no slip seen in a command it did not give
            extra = math.ceil(self.online.allowance / self.sim.dt - 1e-9)
            self.max_steps = self._base_steps + extra  # the time limit grows by the time held
            self.t_limit = self._base_t_limit + self.online.allowance
        self.v_command = v_cmd * scale
        vl, vr = wheel_speeds(self.v_command, omega_cmd * scale, self.robot.track_width, self.robot.wheel_max_speed)
        if self.disturber is not None:
            vl, vr = self.disturber.wheels(world.time, vl, vr)
        world.set_wheel_targets(vl, vr)
        self._report_progress()
        return True

    def swap_path(self, path: Path) -> bool:
        """Drive ``path`` (replanned from the robot's pose through the waypoints
        not yet reached to the goal) from the
        next control tick: its controller, schedule, tracking and stall
        monitors, and a time limit that allows for it. The steps logged so far
        are monitored against the old path first; False when they end the run."""
        if self.flush():
            return False
        world, sim, scene = self.world, self.sim, self.scene
        plan_schedule = drive_profile(path, scene.speed, self.robot)
        if self._margin > 0.0:
            law = slip_aware_law(
                scene.speed, dataclasses.replace(self.pursuit, slip_margin=self._margin), schedule=True
            )
            schedule = drive_profile(path, law, self.robot)
        else:
            schedule = plan_schedule
        self.path = path
        self.controller = PurePursuitController(
            path,
            scene.speed,
            self.pursuit,
            plan_schedule if self.pursuit.limit_turn_speed else None,
            bounds=scene.bounds,
        )
        self.tracking = TrackingMonitor(path, self.pursuit.progress_window, sim.max_cross_track)
        self.stall = StallMonitor(schedule, sim.stall_time)
        held = self.online.allowance if self.online is not None else 0.0
        self._clock0 = world.time - held
        self._base_t_limit = max(self._base_t_limit, world.time - held + time_limit(sim, schedule.time))
        self._base_steps = math.ceil(self._base_t_limit / sim.dt - 1e-9)
        self.s_progress = 0.0
        return True

    def _report_progress(self) -> None:
        if self.progress_callback is None:
            return
        now = _time.perf_counter()
        if now - self._last_report >= self.sim.progress_interval:
            self._last_report = now
            self.progress_callback(min(max(self.s_progress / self.path.length, 0.0), 1.0))

    def physics_step(self) -> None:
        """Advance the world one physics step and log the body's state."""
        world, body = self.world, self.world.body
        if self.disturber is not None:
            self.disturber.before_step(body, self.sim.dt)
        self._wheels_before = (world.wheel_left, world.wheel_right)
        if self.online is not None:
            self.online.before_step(self.sim.dt)
        world.step(self.sim.dt)
        if self.online is not None:
            self.online.after_step()
        self.steps += 1
        p, vel = body.position, body.velocity
        self.log.append(
            world.time,
            p.x,
            p.y,
            body.angle,
            vel.x,
            vel.y,
            body.angular_velocity,
            world.wheel_left,
            world.wheel_right,
            self.s_progress,
            self.v_command,
        )
        self._check_goal()

    def _check_goal(self) -> None:
        """The goal is reached at the first physics step that leaves the robot at
        rest (slower than ``stop_speed``) within ``goal_tolerance`` of the end
        (its progress there too, the tolerance at most a quarter of the path).

        :attr:`goal_time` is the instant the wheels came to rest, located
        inside that step: they brake at ``wheel_max_accel``, so from their
        speed ``w`` before the step they stop ``w / wheel_max_accel`` later
        (clamped to the step's ends): event location, so that a run's time
        is not rounded up to a whole physics step; no faster than the drive
        force lets them, and never past the step's end."""
        p = self.pursuit
        tol = goal_tolerance(self.path, p)
        if self.s_progress < self.path.length - tol:
            return
        world = self.world
        body = world.body
        ex, ey = self.path.end
        pos, vel = body.position, body.velocity
        if math.hypot(pos.x - ex, pos.y - ey) <= tol and math.hypot(vel.x, vel.y) <= p.stop_speed:
            self.reached = True
            dt = self.sim.dt
            w = max(abs(self._wheels_before[0]), abs(self._wheels_before[1]))
            t0 = world.time - dt
            brake = min(self.robot.wheel_max_accel, self.robot.body_accel)  # sim.world's traction control
            self.goal_time = t0 + min(max(w / brake, 0.0), dt)

    def _contact_events(self, t_last: float) -> list[Event]:
        """Collision events for the contacts that began up to ``t_last`` (s) not yet reported."""
        out = []
        contacts = self.world.contacts
        while self._contacts_done < len(contacts) and contacts[self._contacts_done].t <= t_last + 1e-12:
            c = contacts[self._contacts_done]
            self._contacts_done += 1
            details = {"obstacle": c.obstacle, "contact_x": c.point[0], "contact_y": c.point[1]}
            out.append(Event(c.t, "collision", c.position, details))
        return out

    def _online_events(self, t_last: float) -> list[Event]:
        """The protective stops up to ``t_last`` (s) not yet reported."""
        if self.online is None:
            return []
        out = [e for e in self.online.events if e.t <= t_last + 1e-12]
        del self.online.events[: len(out)]
        return out

    def flush(self) -> bool:
        """Monitor the logged batch, keep its rows and events; True when the run must stop."""
        if self.log.n == 0:
            return False
        found = check_batch(self.log.take(), self.rollover, self.clearance, self.tracking, self.sim)
        rows = found.rows
        if found.stop is not None:
            self.end_reason, self.end_detail, self.end_t = found.stop
        self.chunks.append(rows)
        t_last = float(rows["t"][-1])
        new_events = list(found.events) + self._contact_events(t_last) + self._online_events(t_last)
        if self.end_reason in (END_INVALID, END_TRACKING):
            where = _last_finite(rows["x"], rows["y"], self.chunks[:-1], self.start)
            new_events.append(Event(t_last, "fault", where, {"reason": self.end_reason, "detail": self.end_detail}))
        new_events.sort(key=lambda e: e.t)
        self.events.extend(new_events)
        self._record(rows, new_events)
        return found.stop is not None

    def _record(self, rows: dict[str, np.ndarray], events: list[Event]) -> None:
        if self.recorder is None:
            return
        chunk = {k: rows[k] for k in STEP_KEYS}
        drawable = np.isfinite(chunk["x"]) & np.isfinite(chunk["y"]) & np.isfinite(chunk["heading"])
        if not drawable.all():  # a blown-up state cannot be drawn: the recording ends at the last sane one
            chunk = {k: v[drawable] for k, v in chunk.items()}
        chunk["turn_radius"] = np.minimum(chunk["turn_radius"], self.sim.turn_radius_cap)
        self.recorder.log_steps(chunk)
        for e in events:
            self.recorder.log_event(e)

    def add_event(self, event: Event) -> None:
        """An end-of-run event (fault or goal): kept and recorded."""
        self.events.append(event)
        if self.recorder is not None:
            self.recorder.log_event(event)


def end_of_run(run: Run) -> tuple[bool, float, str, str]:
    """How ``run`` ended: (reached, t_end s, end_reason, end_detail)."""
    reached = run.reached and run.end_t is None  # a monitor stopping the run beats the goal
    t_end = run.world.time if run.end_t is None else run.end_t
    if reached and run.goal_time is not None:
        t_end = run.goal_time
    reason, detail = run.end_reason, run.end_detail
    if not reason:
        if reached:
            reason, detail = END_GOAL, f"goal reached at t={t_end:.3f} s"
        elif run.steps >= run.max_steps:
            reason, detail = END_TIME_LIMIT, f"goal not reached within the time limit of {run.t_limit:.3f} s"
        else:  # a non-finite pose seen by the controller before the monitors
            reason, detail = END_INVALID, f"non-finite state at t={t_end:.3f} s"
    return reached, t_end, reason, detail


def _trace(chunks: list[dict[str, np.ndarray]]) -> Trace:
    if not chunks:
        return Trace.empty()
    return Trace(**{k: np.concatenate([ch[k] for ch in chunks]) for k in _TRACE_KEYS})


def _distance(trace: Trace, start: Point) -> float:
    """Length (u) of the polyline through ``start`` and the trace's finite positions."""
    xs = np.concatenate([[start[0]], trace.x])
    ys = np.concatenate([[start[1]], trace.y])
    finite = np.isfinite(xs) & np.isfinite(ys)
    return float(np.hypot(np.diff(xs[finite]), np.diff(ys[finite])).sum()) if finite.sum() > 1 else 0.0


def build_result(run: Run, reached: bool, t_end: float, reason: str, detail: str, wall_time: float) -> SimResult:
    """The :class:`SimResult` of a finished run."""
    trace = _trace(run.chunks)
    events = sorted(run.events, key=lambda e: e.t)

    def count(kind: str) -> int:
        return sum(1 for e in events if e.kind == kind)

    return SimResult(
        reached_goal=reached,
        time=t_end,
        distance=_distance(trace, run.start),
        collisions=count("collision"),
        rollovers=count("rollover"),
        overspeeds=count("overspeed"),
        clearance_violations=count("clearance"),
        min_clearance=float(np.nanmin(trace.clearance)) if np.isfinite(trace.clearance).any() else math.inf,
        max_tracking_error=float(np.nanmax(trace.cross_track_error)) if len(trace) else 0.0,
        steps=len(trace),
        wall_time=wall_time,
        events=tuple(events),
        scans=tuple(run.online.scan_log.kept) if run.online is not None else (),
        end_reason=reason,
        end_detail=detail,
        planned_time=run.planned_time,
        drive_time=run.schedule.time,
        trace=trace,
        online=run.online.stats(t_end - run.schedule.time if reached else None) if run.online is not None else None,
        replans=tuple(run.online.replans) if run.online is not None else (),
    )


def _finite_or_zero(v: float) -> float:
    return v if math.isfinite(v) else 0.0


def _at_the_goal(scene: Scene, path: Path, robot: RobotParams, recorder: Recorder | None, wall: float) -> SimResult:
    """The run of a zero-length path: the robot is at rest at its goal at t = 0."""
    if recorder is not None:
        recorder.log_static(scene, path, robot.radius, 0.0)
    goal = Event(0.0, "goal", path.end, {"distance_to_end": 0.0})
    if recorder is not None:
        recorder.log_event(goal)
    clearance, _ = ObstacleIndex(scene).distances(np.array([path.end[0]]), np.array([path.end[1]]))
    return SimResult(
        reached_goal=True,
        time=0.0,
        distance=0.0,
        collisions=0,
        rollovers=0,
        overspeeds=0,
        clearance_violations=0,
        min_clearance=float(clearance[0]),
        max_tracking_error=0.0,
        steps=0,
        wall_time=wall,
        events=(goal,),
        end_reason=END_GOAL,
        end_detail="goal reached at t=0.000 s: the route starts at its goal",
        planned_time=0.0,
        drive_time=0.0,
        trace=Trace.empty(),
    )


def simulate(
    scene: Scene,
    path: Path,
    robot: RobotParams | None = None,
    sim: SimParams = SimParams(),
    pursuit: PursuitParams = PursuitParams(),
    recorder: Recorder | None = None,
    progress: Callable[[float], None] | None = None,
    disturbance: Disturbance | None = None,
    protective: ProtectiveParams | None = None,
    waypoints: Sequence[Point] = (),
) -> SimResult:
    """Simulate the robot driving ``path`` through ``scene``.

    Parameters
    ----------
    scene : obstacles, bounds, clearance and speed law
    path : the planned path; the robot starts at rest at its start, facing along it.
        A path of length 0 (a route that starts at its goal) is a run that
        reaches the goal at t = 0 without a step
    robot : the robot; None means ``scene.robot``
    sim, pursuit : parameters of the run and of the controller
    recorder : optional; receives ``log_static`` once, ``log_steps`` per batch
        and ``log_event`` per event. The caller finishes or aborts it.
    progress : optional ``callable(fraction)``: the fraction (0..1) of the
        path's length driven, at most every ``sim.progress_interval`` s of wall time
    disturbance : optional seeded wheel slip, lateral pushes and pose noise
        (:class:`~sim.disturb.Disturbance`); the monitors judge the true state
    protective : the protective field's parameters where the scene has a
        ``[sensor]``; None means :func:`~sim.online.default_protective`.
        A scene with a sensor, movers or appearing obstacles runs them
        (:mod:`sim.online`) and its result has ``online`` figures
    waypoints : the route's inner points (u; its start and goal excluded) that
        ``path`` visits in order: a path replanned while driving goes through
        those the robot has not reached yet (:meth:`~sim.online.OnlineGuard.remaining_via`)

    Returns
    -------
    SimResult

    Raises
    ------
    SceneError : the scene's clearance is not above the robot's radius (exit 2)
    UnsupportedError : the controller cannot follow the path at all
        (:func:`follow_problem`: a kink, a run that would not end; exit 2)
    """
    wall0 = _time.perf_counter()
    robot = scene.robot if robot is None else robot
    check_robot_fits(scene, robot=robot)
    if path.segments and path.length <= 0.0:  # a route that starts at its goal: nothing to drive
        return _at_the_goal(scene, path, robot, recorder, _time.perf_counter() - wall0)
    check_followable(path, scene, robot, sim)
    run = Run(scene, path, robot, sim, pursuit, recorder, progress, disturbance, protective, waypoints)
    if recorder is not None:
        recorder.log_static(scene, path, robot.radius, run.planned_time)
    sub = sim.substeps
    stop = False
    while run.steps < run.max_steps and not stop:
        if run.steps % sub == 0 and not run.control():
            break
        run.physics_step()
        if run.reached:
            break
        if run.log.full:
            stop = run.flush()
    if not stop:
        run.flush()
    reached, t_end, reason, detail = end_of_run(run)
    body = run.world.body
    end_xy = (_finite_or_zero(float(body.position.x)), _finite_or_zero(float(body.position.y)))
    if reason in (END_TIME_LIMIT, END_STALLED, END_BLOCKED) or (reason == END_INVALID and run.end_t is None):
        run.add_event(Event(t_end, "fault", end_xy, {"reason": reason, "detail": detail}))
    if reached:
        d_end = math.hypot(end_xy[0] - path.end[0], end_xy[1] - path.end[1])
        run.add_event(Event(t_end, "goal", end_xy, {"distance_to_end": d_end}))
    return build_result(run, reached, t_end, reason, detail, _time.perf_counter() - wall0)
