"""Driving on a floor that changes: movers, appearing obstacles, the sensor
and the protective field, for one run of :func:`sim.run.simulate`.

:class:`OnlineGuard` is what the run loop calls: :meth:`before_step` and
:meth:`after_step` around each physics step (the movers walk, obstacles
appear, the gap to the movers is measured), and :meth:`limit` at each
control tick, which scans at the sensor's rate and caps the commanded speed
(the turn rate scaled alike, so the curvature is kept) by
:func:`~controllers.protective.protective_field` on the latest scan's hit
points. The robot stops short of what it sees and drives on when it is gone.
Without a ``[sensor]`` the movers still walk, and the robot drives blind.

With a sensor it also replans (:meth:`OnlineGuard.replan_step`, after
:meth:`limit` at each control tick). Each scan's hits that no known obstacle
explains are tracked (:func:`planner.sensed.update_tracks`); the static
tracks are its map's sensed obstacles. At each scan
:func:`controllers.replan.decide` looks at the path ahead:

* *replan*: the robot first brakes to rest within its wheels' limits (from
  the top speed 5 u/s at 20 u/s^2 that is 0.25 s and 0.63 u on the seed
  floor), then plans from its pose on the map
  (:class:`planner.sensed.MapPlanner`, the exact planner from a pose): from
  rest every turn of at least ``min_turn_radius`` is legal under ``v(rho)``,
  and the new path's drive profile (rest to rest) is exactly what the robot
  can drive. A robot that has drifted inside the clearance of an obstacle
  (tracking error on an arc that hugs it) plans from its path's point at its
  progress instead, facing along the path (within the cross-track error of
  its pose). The new path goes through the route's waypoints the robot has
  not reached yet (:meth:`OnlineGuard.remaining_via`), in order, to the old
  one's end (the goal);
* *stop*: a mover is predicted into its way: it holds, and decides again at
  the next scan;
* no path on the map: it holds and retries at each scan that changed its map (the
  same map gives the same answer) for ``patience`` s
  (:attr:`SimParams.patience`); then the run ends blocked, saying what shut
  the way.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from collections.abc import Sequence

import numpy as np

from arcpath.controllers.protective import FieldCheck, ProtectiveParams, protective_field
from arcpath.controllers.pursuit import Pose
from arcpath.controllers.replan import Decision, ReplanParams, decide
from arcpath.planner.geometry import Path, Point
from arcpath.planner.scene import Scene
from arcpath.planner.sensed import (
    MapPlanner,
    SensedParams,
    Track,
    map_distance,
    replan_radius,
    sensed_obstacles,
    unexplained,
    update_tracks,
    visit_arc_lengths,
)
from arcpath.planner.tolerances import (
    CLEARANCE_TOL,
    SENSED_CLUSTER_GAP,
    SENSED_KNOWN_TOL,
    SENSED_MARGIN,
    WAYPOINT_TOL,
)

from .dynamic import DynamicFloor
from .params import RobotParams
from .scanlog import ScanLog
from .sensor import Scan, Sensor, scan_due
from .types import Event, OnlineStats, Replan
from .world import World

__all__ = ["PATIENCE", "REPLAN_OBJECTIVE", "OnlineGuard", "default_protective", "is_online"]

#: Most time (s) the field's holds may add to a run's time limit and take off
#: its stall clock: a way shut for good ends the run (stalled or out of time)
#: instead of holding the robot for ever.
PATIENCE = 30.0

#: A robot recovering from a hold is back at speed within this fraction of its command.
RECOVERED_TOL = 0.02
#: ... and recovers for at most this many times the time to accelerate from rest
#: to the command; slower than that is no longer the hold's doing.
RECOVERY_SPAN = 1.5


#: What a replanned path minimises (:data:`planner.plan.OBJECTIVES`): its length,
#: on turns no tighter than :func:`planner.sensed.replan_radius` (the time
#: objective's search takes 0.3-1.3 s on the seed floor, far over the budget).
REPLAN_OBJECTIVE = "length"


def is_online(scene: Scene) -> bool:
    """Whether ``scene`` changes while the robot drives or has a sensor."""
    return scene.sensor is not None or bool(scene.movers) or bool(scene.appearing)


def default_protective(scene: Scene, control_rate: float) -> ProtectiveParams:
    """The field for ``scene``'s sensor: react within a sensor period plus a
    control period (s); margins of 1 u ahead and 0.5 u to each side."""
    period = scene.sensor.period if scene.sensor is not None else 0.0
    return ProtectiveParams(margin=1.0, side_margin=0.5, reaction_time=period + 1.0 / control_rate)


class OnlineGuard:
    """The changing floor, the sensor and the protective field of one run.

    Attributes
    ----------
    floor : DynamicFloor
    sensor : Sensor or None
    last_scan : the latest scan, or None
    events : stop events, in order
    time_held : s, see :class:`~sim.types.OnlineStats`
    allowance : s, the time held, at most ``patience`` (default
        :data:`PATIENCE`), plus the time waited while blocked: what the run's
        time limit and stall clock allow for
    tracks : the sensed things followed (:class:`~planner.sensed.Track`)
    replans : the paths planned while driving (:class:`~sim.types.Replan`),
        and the first failed attempt of each blocked episode (its ``path`` None)
    mode : "drive", "brake" (to rest, then replan) or "blocked" (retrying)
    holding : the command is held at zero (braking to replan, yielding to a
        mover, blocked)
    blocked_detail : the one line saying what blocked the run, once its
        patience is out ("" before)
    """

    def __init__(
        self,
        scene: Scene,
        world: World,
        robot: RobotParams,
        control_rate: float,
        stop_speed: float,
        protective: ProtectiveParams | None = None,
        patience: float = PATIENCE,
        replan: ReplanParams | None = None,
    ) -> None:
        self.world, self.robot = world, robot
        self.floor = DynamicFloor(world, scene)
        self.sensor = Sensor(scene.sensor, world.space, [world.body]) if scene.sensor is not None else None
        self.params = protective if protective is not None else default_protective(scene, control_rate)
        self.tick = 1.0 / control_rate
        self.stop_speed = stop_speed
        self.last_scan: Scan | None = None
        self._scans = 0
        self.scan_log = ScanLog(scene.sensor)  # the scans kept for the recording
        self.events: list[Event] = []
        self.time_held = 0.0
        self.last: FieldCheck | None = None
        self._points = np.empty((0, 2))
        self._stopped = False
        self._stops = 0
        self._min_gap = self.floor.min_gap()
        self._recovering, self._cut_t = False, 0.0  # back to speed after a hold or the field's cut (see :meth:`hold`)
        self._init_replan(scene, patience, replan)

    @property
    def allowance(self) -> float:
        return min(self.time_held, self.patience) + self.time_blocked

    def before_step(self, dt: float) -> None:
        self.floor.before_step(self.world.time, dt)

    def after_step(self) -> None:
        self._min_gap = min(self._min_gap, self.floor.min_gap())

    def limit(self, pose: Pose, speed: float, v: float, omega: float) -> tuple[float, float]:
        """The command (``v`` u/s, ``omega`` rad/s) capped by the field for the
        robot at ``pose`` moving forward at ``speed`` (u/s)."""
        if self.sensor is None:
            return v, omega
        t = self.world.time
        if scan_due(self.sensor.params, t, self.last_scan.t if self.last_scan is not None else None):
            scan = self.sensor.scan(t, (pose.x, pose.y), pose.heading)
            self.last_scan, self._scans = scan, self._scans + 1
            self._points = scan.hit_points()
            self.scan_log.add(scan, self._points)
        if v <= 0.0:
            return v, omega
        check = protective_field(self.params, self.robot, pose, max(speed, 0.0), omega / v, self._points)
        self.last = check
        capped = min(v, check.speed_cap)
        self.time_held += self.tick * (1.0 - capped / v)
        # One stop per episode: from the field's first stop until it lets the
        # robot drive at its commanded speed again, however it creeps between.
        if check.stop and not self._stopped:
            self._stops += 1
            details = {"free_distance": check.free_distance, "speed": speed}
            self.events.append(Event(t, "stop", (pose.x, pose.y), details))
            self._stopped = True
        elif check.speed_cap >= v:
            self._stopped = False
        return capped, omega * (capped / v)

    def stats(self, time_lost: float | None = None) -> OnlineStats:
        """The run's figures; ``time_lost`` (s) as :class:`OnlineStats` defines it."""
        contacts = self.floor.mover_contacts
        moving = sum(1 for c in contacts if c.speed > self.stop_speed)
        ms = sorted(self._replan_ms)
        return OnlineStats(
            stops=self._stops,
            mover_contacts=moving,
            contacts_at_rest=len(contacts) - moving,
            min_mover_gap=self._min_gap if math.isfinite(self._min_gap) else math.inf,
            scans=self._scans,
            time_held=self.time_held,
            replans=sum(1 for r in self.replans if r.path is not None),
            replan_attempts=len(ms),
            replan_ms={
                "p50": float(np.percentile(ms, 50)) if ms else None,
                "p99": float(np.percentile(ms, 99)) if ms else None,
                "max": ms[-1] if ms else None,
            },
            blocked=bool(self.blocked_detail),
            blocked_by=self.blocked_detail,
            time_lost=time_lost,
        )

    # --- replanning (issue 25): the map, the decision, planning from the pose ---

    def _init_replan(self, scene: Scene, patience: float, replan: ReplanParams | None) -> None:
        self.scene = scene
        self.patience = patience
        self.replan_params = replan if replan is not None else ReplanParams()
        sensor = scene.sensor
        spacing = 2.0 * math.pi * sensor.range / sensor.beams if sensor is not None else 0.0
        noise = sensor.noise if sensor is not None else 0.0
        self.sensed_params = SensedParams(
            known_tol=SENSED_KNOWN_TOL + 3.0 * noise, gap=max(SENSED_CLUSTER_GAP, 2.5 * spacing + 3.0 * noise)
        )
        self.known = scene.obstacles
        self.tracks: tuple[Track, ...] = ()
        self._movers_near: set[int] = set()  # static tracks taken for movers (see :meth:`_demote_near`)
        self._next_track = 0
        self._tracked_scans = 0
        self.map_planner = (
            MapPlanner(scene, REPLAN_OBJECTIVE, min_turn_radius=replan_radius(scene)) if sensor is not None else None
        )
        self.replans: list[Replan] = []
        self._replan_ms: list[float] = []
        self.mode = "drive"  # "drive" | "brake" (to replan) | "blocked"
        self.holding = False
        self.decision: Decision | None = None
        self._why = ""
        self._blocked_since: float | None = None
        self.time_blocked = 0.0
        self.blocked_detail = ""
        self._failed_key: tuple | None = None
        self.via: tuple[Point, ...] = ()  # the route's inner points not yet reached, in order
        self._via_s: tuple[float | None, ...] = ()  # where the path driven now visits them (u)

    def set_route(self, path: Path, waypoints: Sequence[Point]) -> None:
        """The route's inner points (its start and goal excluded), in order, that
        ``path`` (the one driven now) visits: a replanned path goes through
        those not yet reached (:meth:`remaining_via`)."""
        self.via = tuple((float(w[0]), float(w[1])) for w in waypoints)
        self._via_s = visit_arc_lengths(path, self.via)

    def remaining_via(self, progress: float, start: Point) -> tuple[Point, ...]:
        """The waypoints a path from ``start`` (u), the robot at ``progress`` (u)
        along the path driven now, must still visit: all from the first whose
        visit on that path lies ahead of ``progress`` (a waypoint is *reached*
        once the robot's progress has passed where its path visits it), less
        one ``start`` stands on (within :data:`WAYPOINT_TOL`). A waypoint the
        path does not visit (None) is never reached."""
        for k, s in enumerate(self._via_s):
            if s is None or s > progress:
                rest = self.via[k:]
                if rest and math.dist(rest[0], start) <= WAYPOINT_TOL:
                    rest = rest[1:]
                return rest
        return ()

    def sensed(self, margin: float = 0.0) -> tuple:
        """The map's sensed obstacles now (:func:`planner.sensed.sensed_obstacles`),
        grown by ``margin`` (u; planning grows them by :data:`SENSED_MARGIN`)."""
        return sensed_obstacles(self._view(), self.sensed_params, margin)

    def _view(self) -> tuple[Track, ...]:
        """The tracks as the map and the decisions see them: those of
        :meth:`_demote_near` as movers (not static)."""
        if not self._movers_near:
            return self.tracks
        near = self._movers_near
        return tuple(dataclasses.replace(tr, static=False) if tr.static and tr.id in near else tr for tr in self.tracks)

    def _demote_near(self, pose: Pose) -> None:
        """Take the static tracks whose map obstacle comes within the clearance
        of the robot at ``pose`` for movers, for as long as they are tracked.

        The robot never drives within the clearance of a static obstacle it
        knows (it replans or stops first), so such a track is something that
        came to it: a walker that stood still next to it, or one whose slow
        steps smeared its outline over the robot. Kept on the map it leaves no
        free space round the robot and no plan can start (the robot stood
        blocked until its patience ran out); as a mover it is waited for
        (:func:`~controllers.replan.decide` yields while it is predicted in
        the way) and the protective field still keeps the moving robot off it."""
        lim = self.scene.clearance - CLEARANCE_TOL
        at = (pose.x, pose.y)
        view = self._view()
        statics = [tr for tr in view if tr.static]
        for tr, ob in zip(statics, sensed_obstacles(view, self.sensed_params, SENSED_MARGIN), strict=True):
            if map_distance(at, [ob]) < lim:
                self._movers_near.add(tr.id)
        self._movers_near &= {tr.id for tr in self.tracks}  # dropped tracks are forgotten

    def _track(self) -> bool:
        """Update the tracks from a scan taken since the last call; whether there was one."""
        scan = self.last_scan
        if scan is None or self._scans == self._tracked_scans:
            return False
        self._tracked_scans = self._scans
        pts = scan.hit_points()
        pts = pts[unexplained(pts, self.known, self.sensed_params.known_tol)]
        self.tracks, self._next_track = update_tracks(
            self.tracks, pts, scan.t, scan.origin, scan.heading, scan.ranges, self.sensed_params, self._next_track
        )
        return True

    def _hold_event(self, pose: Pose, reason: str, detail: str) -> None:
        self._stops += 1
        self.events.append(Event(self.world.time, "stop", (pose.x, pose.y), {"reason": reason, "detail": detail}))

    def replan_step(self, pose: Pose, speed: float, progress: float, path: Path) -> Path | None:
        """One control tick's replanning for the robot at ``pose`` moving at
        ``speed`` (u/s) at ``progress`` (u) along ``path``: the new path when it
        replanned (the run swaps it in), else None. Sets :attr:`holding` (the
        command must be zero: braking to replan, yielding, blocked) and, when
        the robot's patience is out, :attr:`blocked_detail`."""
        if self.map_planner is None:
            return None
        scanned = self._track()
        t = self.world.time
        if self.mode == "drive":
            if self.holding and abs(speed) > self.stop_speed:
                return None  # a yield brakes to rest before it decides again
            if scanned:
                d = decide(
                    pose, max(speed, 0.0), path, progress, self.sensed(), self._view(), self.scene,
                    self.robot.radius, self.replan_params,
                )  # fmt: skip
                self.decision = d
                if d.action == "replan":
                    self.mode, self._why = "brake", d.reason
                    self._hold_event(pose, "replan", d.reason)
                elif d.action == "stop" and not self.holding:
                    self._hold_event(pose, "yield", d.reason)
                self.holding = d.action != "keep"
            return None
        self.holding = True
        if self.mode == "brake":
            if abs(speed) > self.stop_speed:
                return None
            return self._plan(pose, speed, progress, path, self._why)
        # blocked: retry at each sensor update that changed the map while the patience lasts
        assert self._blocked_since is not None
        if t - self._blocked_since >= self.patience:
            self.blocked_detail = self._blocked_line(pose)
            return None
        if scanned and self._map_key() != self._failed_key:  # the same map gives the same answer
            return self._plan(pose, speed, progress, path, self._why, retry=True)
        return None

    def _map_key(self) -> tuple:
        """What a plan from here depends on that may change while the robot stands: the sensed obstacles."""
        return tuple((ob.name, getattr(ob, "vertices", None), getattr(ob, "radius", None)) for ob in self.sensed())

    def _plan(
        self, pose: Pose, speed: float, progress: float, path: Path, why: str, retry: bool = False
    ) -> Path | None:
        """Plan from the robot's pose (or its path's point at ``progress``, see the
        module docstring) to ``path``'s end on the map."""
        assert self.map_planner is not None
        self._demote_near(pose)
        sensed = self.sensed(SENSED_MARGIN)
        start, heading = (pose.x, pose.y), pose.heading
        if self.map_planner.start_clearance(start, sensed) < self.scene.clearance - CLEARANCE_TOL:
            start, heading = path.point_at(progress), path.heading_at(progress)
        via = self.remaining_via(progress, start)
        t0 = _time.perf_counter()
        found = self.map_planner.plan(start, heading, path.end, sensed, driving=path, s_from=progress, via=via)
        ms = 1e3 * (_time.perf_counter() - t0)
        self._replan_ms.append(ms)
        t = self.world.time
        pose3 = (float(start[0]), float(start[1]), float(heading))
        if found.path is not None and found.path.length > 0.0:
            self.replans.append(Replan(t, pose3, float(speed), found.path, ms, why))
            self.mode, self.holding, self._blocked_since = "drive", False, None
            self.via, self._via_s = via, visit_arc_lengths(found.path, via)
            return found.path
        if not retry:  # the first failure of an episode is recorded; its retries are counted
            self.replans.append(Replan(t, pose3, float(speed), None, ms, f"{why}; {found.error}"))
            self._blocked_since = t
        self.mode = "blocked"
        self._failed_key = self._map_key()
        return None

    def _blocked_line(self, pose: Pose) -> str:
        """One line: where the robot stopped, what shut its way and what the planner said."""
        d = self.decision
        failed = next((r for r in reversed(self.replans) if r.path is None), None)
        error = failed.reason.split("; ", 1)[-1] if failed is not None else "no path"
        shut = ""
        if d is not None and d.obstacle is not None:
            where = f" at ({d.at[0]:.1f}, {d.at[1]:.1f})" if d.at is not None else ""
            gap = f", {math.dist((pose.x, pose.y), d.at):.1f} u ahead" if d.at is not None else ""
            shut = f"; the way is shut by {d.obstacle!r}{where}{gap}"
        return (
            f"no path to the goal on what the robot knows for {self.patience:g} s (retried at each scan "
            f"that changed its map; the same map gives the same answer), stopped at "
            f"({pose.x:.2f}, {pose.y:.2f}){shut}: {error}"
        )

    def hold(self, v_wanted: float, v: float, omega: float, speed: float) -> tuple[float, float]:
        """The command after :meth:`replan_step`: zero while :attr:`holding` (a
        protective stop: the wheels brake within their limits). ``v_wanted``
        (u/s) is the controller's own command and ``speed`` (u/s) the robot's
        forward speed, for the time held.

        Once a hold or the field has cut the command, the robot is
        *recovering* until its speed is back at the command: each tick of it
        counts ``(command - speed) / v_wanted`` of the tick as held, the time
        the re-acceleration the cut caused costs against the schedule (v/(2a)
        s after a stop from v at acceleration a). Without it, a robot yielding
        at each scan and starting again between scans lost that time on
        every cycle and stalled while it waited for a walker."""
        if not self.holding:
            if v_wanted <= 0.0:
                return v, omega
            if v < v_wanted:
                self._recovering, self._cut_t = True, self.world.time
            elif self._recovering:
                accel = min(self.robot.wheel_max_accel, self.robot.body_accel)
                late = self.world.time - self._cut_t > RECOVERY_SPAN * v_wanted / accel
                if late or speed >= v - RECOVERED_TOL * max(v, 1.0):
                    self._recovering = False  # a robot slow for other reasons is the stall monitor's
                else:
                    self.time_held += self.tick * max(min(v, v_wanted) - max(speed, 0.0), 0.0) / v_wanted
            return v, omega
        self._recovering, self._cut_t = True, self.world.time
        if v_wanted > 0.0:
            share = min(v / v_wanted, 1.0) if v > 0.0 else 0.0
            if self.mode == "blocked":
                self.time_blocked += self.tick * share
            else:
                self.time_held += self.tick * share
        return 0.0, 0.0
