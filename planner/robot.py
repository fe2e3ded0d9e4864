"""The robot the plan is for: a differential drive with a circular footprint.

:class:`RobotParams` is a value the planner reads (the wheels bound the
speed and the acceleration along a path, :mod:`planner.profile`) and the
simulator builds its body from (``sim.world``). A scene carries one
(:attr:`planner.scene.Scene.robot`, the ``[robot]`` table of a scene file).

How the wheels bound the motion (``b`` the track width, ``w`` the wheel top
speed, ``a_w`` the wheel acceleration, ``rho`` an arc's radius):

* on a line both wheels run at the body speed ``v``: ``v <= w`` and
  ``|dv/dt| <= a_w``;
* on an arc the outer wheel runs at ``v * (1 + b / (2 rho))``: ``v <= w / (1 + b / (2 rho))``
  and ``|dv/dt| <= a_w / (1 + b / (2 rho))`` (both wheels change speed in
  proportion, so the curvature holds);
* the body follows the wheels through force-limited drives: its acceleration
  (tangential and centripetal together) is at most ``drive_force / mass``
  and its angular acceleration at most ``drive_torque / moment``;
* where the curvature steps (a line meeting an arc) the wheels must change
  their speed difference by ``v b dkappa``, which takes time: the robot
  ramps the curvature at constant speed (:func:`planner.profile.joint_windows`).

The scene's speed law is *capped* by these bounds (not refused): a
``speed.straight`` above the wheels' top speed plans, and drives, at the
wheels' top speed. The paper's ``time`` of a plan ignores the robot;
``drive_time`` honours it.

Units: u, u/s, u/s^2, mass units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .params import check_range

__all__ = ["RobotParams", "arc_factor"]


def _check(name: str, value: float, lo: float, hi: float = math.inf, *, lo_open: bool = True) -> None:
    check_range("RobotParams", name, value, lo, hi, lo_open=lo_open)


def arc_factor(track_width: float, radius: float) -> float:
    """Outer-wheel speed per unit body speed on an arc of ``radius`` (u):
    ``1 + track_width / (2 radius)``, dimensionless (``inf`` at radius 0)."""
    if radius <= 0.0:
        return math.inf
    return 1.0 + track_width / (2.0 * radius)


@dataclass(frozen=True, slots=True)
class RobotParams:
    """A differential-drive robot.

    Attributes
    ----------
    radius : u
        Radius of the circular footprint (the collision shape).
    track_width : u
        Distance ``b`` between the wheels.
    mass : mass units
    moment : mass * u^2, or None
        Moment of inertia about the centre; None means a uniform disc,
        ``mass * radius^2 / 2``.
    wheel_max_speed : u/s
        Each wheel's ground speed is clamped to +-this.
    wheel_max_accel : u/s^2
        Each wheel's speed changes at most this fast (both wheels are slewed
        along the same line in wheel space, so a turn's curvature blends
        linearly into the next).
    drive_force : force units (mass * u / s^2)
        Traction: the largest force the wheels exert to make the body follow
        them (the limit of the linear drive joint).
    drive_torque : mass * u^2 / s^2
        The largest torque of the angular drive joint.
    friction, elasticity : dimensionless
        Contact properties of the footprint.
    """

    radius: float = 2.0
    track_width: float = 4.0
    mass: float = 10.0
    moment: float | None = None
    wheel_max_speed: float = 7.5
    wheel_max_accel: float = 20.0
    drive_force: float = 400.0
    drive_torque: float = 800.0
    friction: float = 0.5
    elasticity: float = 0.0

    def __post_init__(self) -> None:
        _check("radius", self.radius, 0.0)
        _check("track_width", self.track_width, 0.0)
        _check("mass", self.mass, 0.0)
        if self.moment is None:
            object.__setattr__(self, "moment", 0.5 * self.mass * self.radius**2)
        assert self.moment is not None, "a None moment was filled in just above"
        _check("moment", self.moment, 0.0)
        _check("wheel_max_speed", self.wheel_max_speed, 0.0)
        _check("wheel_max_accel", self.wheel_max_accel, 0.0)
        _check("drive_force", self.drive_force, 0.0)
        _check("drive_torque", self.drive_torque, 0.0)
        _check("friction", self.friction, 0.0, lo_open=False)
        _check("elasticity", self.elasticity, 0.0, 1.0, lo_open=False)

    def speed_cap(self, radius: float = math.inf) -> float:
        """Fastest body speed (u/s) the wheels allow on an arc of ``radius`` (u; inf for a line)."""
        return self.wheel_max_speed / arc_factor(self.track_width, radius)

    def accel_cap(self, radius: float = math.inf) -> float:
        """Largest body acceleration (u/s^2) the wheels allow on an arc of ``radius`` (u; inf for a line)."""
        return self.wheel_max_accel / arc_factor(self.track_width, radius)

    @property
    def body_accel(self) -> float:
        """Largest acceleration (u/s^2) the linear drive gives the body: ``drive_force / mass``."""
        return self.drive_force / self.mass

    @property
    def turn_accel(self) -> float:
        """Largest angular acceleration (rad/s^2) the angular drive gives the body: ``drive_torque / moment``."""
        assert self.moment is not None, "RobotParams.__post_init__ fills in a None moment"
        return self.drive_torque / self.moment

    @property
    def ramp_accel(self) -> float:
        """Largest angular acceleration (rad/s^2) at constant speed: the wheels
        changing their difference at ``wheel_max_accel`` each, ``2 a_w / b``,
        and the angular drive, :attr:`turn_accel`, whichever is less."""
        return min(2.0 * self.wheel_max_accel / self.track_width, self.turn_accel)
