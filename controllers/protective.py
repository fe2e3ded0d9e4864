"""The protective field: a speed cap from what the sensor sees ahead.

The robot's footprint (radius ``r``), widened by ``side_margin``, swept
forward along its current curvature, is the *corridor*. For every sensed
point the *free distance* is the arc length the robot's centre can still
travel along that curvature before the widened footprint touches it (0 when
it already does; ``inf`` when it never will, going forward). The nearest one
gives ``D``. The robot brakes at ``a``, the wheels' largest deceleration on
the current arc (:meth:`RobotParams.accel_cap`), after a reaction time
``t_r`` (the sensor's and the controller's latency), so from speed ``v`` it
needs the *braking distance* ``v t_r + v^2 / (2 a)``. The field is the
corridor up to the braking distance plus ``margin``. The cap is the largest
speed ``v'`` that still stops the robot ``margin`` short of the point when
it reacts ``t_r`` later, at the faster of ``v`` and ``v'``, and brakes from ``v'``:

    inside the field (D < v t_r + v^2 / (2 a) + margin):
        v_cap = sqrt(2 a (D - margin - v t_r))           (0 when not positive): slow or stop, below v
    outside it:
        v_cap = a (sqrt(t_r^2 + 2 (D - margin) / a) - t_r)   at least v: it may speed up to that

Both give ``v`` at the field's edge. A robot whose speed never exceeds the
cap at updates at most ``t_r`` apart keeps ``v^2 / (2 a) <= D - margin``
throughout (slowing, holding or speeding up, with ``D`` shrinking by at most
the distance it drives), so it stops with at least ``margin`` left before the
nearest point it saw (``tests/test_protective.py`` drives it so, on arcs).
Pure functions of numbers: no pymunk, no state.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from arcpath.planner.params import check_range
from arcpath.planner.robot import RobotParams
from arcpath.planner.tolerances import STRAIGHT_CURVATURE

from .pursuit import Pose

__all__ = [
    "FieldCheck",
    "ProtectiveParams",
    "braking_distance",
    "free_distances",
    "protective_field",
    "stopping_speed",
]


@dataclass(frozen=True, slots=True)
class ProtectiveParams:
    """The protective field's parameters.

    Attributes
    ----------
    margin : u, >= 0
        Room left ahead of the footprint when the robot has stopped.
    side_margin : u, >= 0
        Added to the footprint's radius for the corridor's half-width.
    reaction_time : s, >= 0
        Time between a point being there and the brakes acting on it: a
        sensor period plus a control period, at least.
    """

    margin: float = 1.0
    side_margin: float = 0.5
    reaction_time: float = 0.15

    def __post_init__(self) -> None:
        check_range("ProtectiveParams", "margin", self.margin, 0.0, lo_open=False)
        check_range("ProtectiveParams", "side_margin", self.side_margin, 0.0, lo_open=False)
        check_range("ProtectiveParams", "reaction_time", self.reaction_time, 0.0, 10.0, lo_open=False)


@dataclass(frozen=True, slots=True)
class FieldCheck:
    """What the field found.

    Attributes
    ----------
    speed_cap : u/s
        Drive no faster; ``inf`` when nothing is in the corridor.
    free_distance : u
        Free distance ``D`` to the nearest point in the corridor (``inf`` for none).
    nearest : int or None
        Index of that point among the sensed points.
    field_length : u
        Braking distance at the current speed plus the margin.
    """

    speed_cap: float
    free_distance: float
    nearest: int | None
    field_length: float

    @property
    def inside(self) -> bool:
        """A sensed point lies inside the field: the robot must slow down."""
        return self.free_distance < self.field_length

    @property
    def stop(self) -> bool:
        """The robot must stop: a point is at or within the margin."""
        return self.speed_cap == 0.0


def braking_distance(speed: float, decel: float, reaction_time: float) -> float:
    """Distance (u) from ``speed`` (u/s, >= 0) to rest: ``reaction_time`` (s) at
    speed, then braking at ``decel`` (u/s^2, > 0).

    >>> braking_distance(2.0, 20.0, 0.1)
    0.30000000000000004
    """
    return speed * reaction_time + speed * speed / (2.0 * decel)


def stopping_speed(distance: float, decel: float, reaction_time: float = 0.0) -> float:
    """Largest speed (u/s) whose :func:`braking_distance` is ``distance`` (u):
    ``decel (sqrt(t^2 + 2 distance / decel) - t)``; 0 for ``distance <= 0``,
    ``inf`` for an infinite one.

    >>> round(stopping_speed(0.3, 20.0, 0.1), 12), round(stopping_speed(0.1, 20.0), 12)
    (2.0, 2.0)
    """
    if not distance > 0.0:
        return 0.0
    if math.isinf(distance):
        return math.inf
    t = reaction_time
    # written without the cancellation of the form above for small distances
    return 2.0 * distance / (math.sqrt(t * t + 2.0 * distance / decel) + t)


def free_distances(pose: Pose, curvature: float, half_width: float, points: np.ndarray) -> np.ndarray:
    """Arc length (u) the centre travels from ``pose`` along ``curvature``
    (1/u, positive turning left) before a disc of ``half_width`` (u) about it
    first touches each of ``points`` ((n, 2), u, world frame): 0 for a point
    the disc covers now, ``inf`` for one it never reaches going forward
    (within one turn, on an arc).

    Exact: on a straight, ``x - sqrt(w^2 - y^2)`` in the robot's frame; on an
    arc of radius ``R`` about ``C``, ``R (delta - alpha)``, ``delta`` the angle
    the robot turns about ``C`` to face the point and ``alpha`` the half-angle
    of the disc's contact window, written so neither loses digits as ``R`` grows.

    >>> free_distances(Pose(0.0, 0.0, 0.0), 0.0, 2.5, np.array([[10.0, 0.0], [-10.0, 0.0], [1.0, 1.0]]))
    array([7.5, inf, 0. ])
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    c, s = math.cos(pose.heading), math.sin(pose.heading)
    dx, dy = pts[:, 0] - pose.x, pts[:, 1] - pose.y
    px = c * dx + s * dy  # robot frame: x ahead, y to the left
    py = -s * dx + c * dy
    w = half_width
    covered = px * px + py * py <= w * w
    out = np.full(len(pts), math.inf)
    if abs(curvature) < STRAIGHT_CURVATURE:
        ahead = (np.abs(py) <= w) & (px > 0.0)
        out[ahead] = px[ahead] - np.sqrt(w * w - py[ahead] ** 2)
    else:
        if curvature < 0.0:  # mirror a right turn into a left one
            py = -py
        k = abs(curvature)
        big_r = 1.0 / k
        rho = np.hypot(px, big_r - py)  # distance from the turn's centre (0, R)
        gap = (px * px + py * py - 2.0 * py * big_r) / (rho + big_r)  # rho - R, without cancellation
        reach = np.abs(gap) <= w  # the swept ring reaches the point
        half = np.zeros(len(pts))
        q = np.clip((w * w - gap[reach] ** 2) / (4.0 * big_r * rho[reach]), 0.0, 1.0)
        half[reach] = 2.0 * np.arcsin(np.sqrt(q))
        delta = np.mod(np.arctan2(px, big_r - py), 2.0 * math.pi)  # turn about C to face the point
        out[reach] = big_r * np.maximum(delta[reach] - half[reach], 0.0)
    out[covered] = 0.0
    return out


def protective_field(
    params: ProtectiveParams,
    robot: RobotParams,
    pose: Pose,
    speed: float,
    curvature: float,
    points: Sequence[tuple[float, float]] | np.ndarray,
) -> FieldCheck:
    """The speed cap for a robot at ``pose`` going ``speed`` (u/s, >= 0) along
    ``curvature`` (1/u) with ``points`` sensed ((n, 2), u, world frame).

    The corridor's half-width is ``robot.radius + params.side_margin``; the
    braking deceleration is ``robot.accel_cap`` on the arc of radius
    ``1 / |curvature|``. Points with a NaN coordinate (a scan's misses) are
    skipped; ``nearest`` indexes ``points`` as given. See the module's
    docstring for the law.
    """
    if not (math.isfinite(speed) and speed >= 0.0):
        raise ValueError(f"speed must be finite and >= 0, got {speed!r}")
    if not math.isfinite(curvature):
        raise ValueError(f"curvature must be finite, got {curvature!r}")
    decel = robot.accel_cap(1.0 / abs(curvature) if curvature != 0.0 else math.inf)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    seen = np.isfinite(pts).all(axis=1)  # a scan's misses are NaN points: nothing there
    field_length = braking_distance(speed, decel, params.reaction_time) + params.margin
    if not seen.any():
        return FieldCheck(math.inf, math.inf, None, field_length)
    d = np.full(len(pts), math.inf)
    d[seen] = free_distances(pose, curvature, robot.radius + params.side_margin, pts[seen])
    k = int(np.argmin(d))
    free = float(d[k])
    if math.isinf(free):
        return FieldCheck(math.inf, math.inf, None, field_length)
    t_r, room = params.reaction_time, free - params.margin
    if free < field_length:  # inside: slow from v, reacting at v
        cap = min(stopping_speed(room - speed * t_r, decel), speed)
    else:  # outside: any speed that can still react and stop
        cap = max(stopping_speed(room, decel, t_r), speed)
    return FieldCheck(cap, free, k, field_length)
