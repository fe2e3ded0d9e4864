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
"""

from __future__ import annotations

import math

import numpy as np

from arcpath.controllers.protective import FieldCheck, ProtectiveParams, protective_field
from arcpath.controllers.pursuit import Pose
from arcpath.planner.scene import Scene

from .dynamic import DynamicFloor
from .params import RobotParams
from .scanlog import ScanLog
from .sensor import Scan, Sensor, scan_due
from .types import Event, OnlineStats
from .world import World

__all__ = ["PATIENCE", "OnlineGuard", "default_protective", "is_online"]

#: Most time (s) the field's holds may add to a run's time limit and take off
#: its stall clock: a way shut for good ends the run (stalled or out of time)
#: instead of holding the robot for ever.
PATIENCE = 30.0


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
    allowance : s, the time held, at most :data:`PATIENCE`: what the run's
        time limit and stall clock allow for
    """

    def __init__(
        self,
        scene: Scene,
        world: World,
        robot: RobotParams,
        control_rate: float,
        stop_speed: float,
        protective: ProtectiveParams | None = None,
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

    @property
    def allowance(self) -> float:
        return min(self.time_held, PATIENCE)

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

    def stats(self) -> OnlineStats:
        contacts = self.floor.mover_contacts
        moving = sum(1 for c in contacts if c.speed > self.stop_speed)
        return OnlineStats(
            stops=self._stops,
            mover_contacts=moving,
            contacts_at_rest=len(contacts) - moving,
            min_mover_gap=self._min_gap if math.isfinite(self._min_gap) else math.inf,
            scans=self._scans,
            time_held=self.time_held,
        )
