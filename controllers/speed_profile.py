"""Speed regulation along a path: arc limits, braking before arcs, the final stop.

The speed the controller may command at progress ``s`` (u) is the least of

* ``v0`` (the straight speed),
* ``v(rho_i) * (1 - margin)`` on each arc ``i`` of the path (from a short lead
  before its start to its end),
* the deceleration-limited speed ``sqrt(u_i^2 + 2 a d_i)`` that still reaches
  each upcoming arc, ``d_i`` (u) ahead, at or below its limit ``u_i``,
* the goal approach ``max(sqrt(2 a_goal (length - s)), creep)``,
* the turn limit of the commanded curvature itself (:func:`regulated_speed`),
  so that a tracking correction that tightens the turn slows the robot too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arcpath.planner.geometry import Arc, Path
from arcpath.planner.profile import DriveProfile
from arcpath.planner.speed import SpeedLaw, SpeedLimits

from .params import PursuitParams

__all__ = [
    "SCHEDULE_RADIUS_MARGIN",
    "SlipAwareLaw",
    "SpeedProfile",
    "curvature_speed_limit",
    "regulated_speed",
    "scheduled_speed",
    "slip_aware_law",
    "slip_radius",
    "speed_limit_profile",
]


@dataclass(frozen=True, slots=True)
class SpeedProfile:
    """Speed limits (u/s) along one path, by arc length (u).

    Attributes
    ----------
    length : u
        The path's length.
    straight : u/s
        ``v0``.
    arc_start, arc_end : (n,) arrays, u
        Where each arc's limit holds (the arc, plus a short lead before it).
    arc_limit : (n,) array, u/s
        Each arc's speed, margin included.
    max_decel, goal_decel : u/s^2
    creep_speed : u/s
    """

    length: float
    straight: float
    arc_start: np.ndarray
    arc_end: np.ndarray
    arc_limit: np.ndarray
    max_decel: float
    goal_decel: float
    creep_speed: float

    def path_limit(self, s: float) -> float:
        """Arc and braking limit (u/s) at progress ``s`` (u), goal approach excluded."""
        v = self.straight
        if self.arc_limit.size:
            ahead = self.arc_end >= s
            if ahead.any():
                d = np.maximum(self.arc_start[ahead] - s, 0.0)
                u = self.arc_limit[ahead]
                v = min(v, float(np.sqrt(u * u + 2.0 * self.max_decel * d).min()))
        return v

    def goal_limit(self, s: float) -> float:
        """Final-approach limit (u/s) at progress ``s`` (u)."""
        d = max(self.length - s, 0.0)
        return max(math.sqrt(2.0 * self.goal_decel * d), self.creep_speed)

    def at(self, s: float) -> float:
        """Speed limit (u/s) of the path at progress ``s`` (u)."""
        return min(self.path_limit(s), self.goal_limit(s))


def speed_limit_profile(path: Path, speed_law: SpeedLimits, params: PursuitParams = PursuitParams()) -> SpeedProfile:
    """The :class:`SpeedProfile` of ``path`` under ``speed_law``.

    Each arc's limit ``u = v(radius) * (1 - params.speed_margin)`` starts
    ``u * (params.preview_time + params.ramp_time / 2)`` (u) before the arc,
    where the controller's feed-forward starts turning at that speed. With ``params.limit_turn_speed`` off
    the profile has no arc limits.
    """
    starts, ends, limits = [], [], []
    if params.limit_turn_speed:
        for seg, s0 in zip(path.segments, path.segment_starts):
            if isinstance(seg, Arc) and seg.length > 0.0:
                u = float(speed_law.turn_limit(seg.radius)) * (1.0 - params.speed_margin)
                if u < speed_law.straight:
                    starts.append(s0 - u * (params.preview_time + 0.5 * params.ramp_time))
                    ends.append(s0 + seg.length)
                    limits.append(u)
    return SpeedProfile(
        length=path.length,
        straight=speed_law.straight,
        arc_start=np.asarray(starts, dtype=float),
        arc_end=np.asarray(ends, dtype=float),
        arc_limit=np.asarray(limits, dtype=float),
        max_decel=params.max_decel,
        goal_decel=params.goal_decel,
        creep_speed=params.creep_speed,
    )


def slip_radius(radius: float, slip: float, track_width: float) -> float:
    """Radius (u) a differential-drive robot of track ``b = track_width`` (u)
    drives when commanded a turn of ``radius`` (u) and its inner wheel loses
    the fraction ``slip`` of its speed (the tightest turn such slip can make):
    with ``h = b / (2 radius)`` the wheels turn at ``v (1 -+ h)``, and

        ``rho = b (2 - slip (1 - h)) / (2 (2 h + slip (1 - h)))``.

    ``radius`` itself when ``slip`` is 0; ``inf`` stays ``inf`` when ``slip``
    is 0, else a straight becomes a turn of ``b (2 - slip) / (2 slip)``.

    >>> round(slip_radius(10.0, 0.05, 4.0), 4)
    8.9091
    """
    if slip <= 0.0:
        return radius
    h = 0.5 * track_width / radius if math.isfinite(radius) else 0.0
    if h >= 1.0:  # the inner wheel stands or turns backwards: slip cannot tighten a turn on the spot
        return radius
    return track_width * (2.0 - slip * (1.0 - h)) / (2.0 * (2.0 * h + slip * (1.0 - h)))


@dataclass(frozen=True, slots=True)
class SlipAwareLaw:
    """The speed law as a robot whose inner wheel may slip by ``slip`` must
    drive it: the limit of a turn of radius ``rho`` (u) is ``v(rho_slip)``
    (u/s), ``rho_slip = slip_radius(rho, slip, track_width)``; ``straight``
    is the law's ``v0``. Quacks like :class:`~planner.speed.SpeedLaw` for the
    drive profile and the controller; the monitors keep the true law. With
    ``radius_margin`` the limit is taken at ``rho / (1 + radius_margin)``
    first: room for the controller's corrections to tighten the turn; every
    limit is multiplied by ``speed_factor`` (slip slows the robot too)."""

    law: SpeedLaw
    slip: float
    track_width: float
    radius_margin: float = 0.0
    speed_factor: float = 1.0

    @property
    def straight(self) -> float:
        return self.law.straight * self.speed_factor

    def turn_limit(self, rho):
        """``v(slip_radius(rho))`` (u/s) for a radius (u), float or array."""
        r = np.asarray(rho, dtype=float)
        shrink = 1.0 + self.radius_margin
        tight = np.vectorize(lambda x: slip_radius(float(x) / shrink, self.slip, self.track_width), otypes=[float])(r)
        out = self.law.turn_limit(tight) * self.speed_factor
        return float(out) if np.ndim(rho) == 0 else out


#: Room (a fraction of the radius) a slip-aware *schedule* leaves for the
#: controller's corrections to tighten a turn: the controller caps its speed
#: at the turn limit of the curvature it commands, which is tighter than the
#: path's half the time.
SCHEDULE_RADIUS_MARGIN = 0.05


def slip_aware_law(law: SpeedLaw, params: PursuitParams, *, schedule: bool = False) -> SpeedLaw | SlipAwareLaw:
    """``law`` itself without a slip margin, else the :class:`SlipAwareLaw` of ``params``.

    For the drive *schedule* (what the stall monitor and the time limit judge
    the run against) the law also leaves :data:`SCHEDULE_RADIUS_MARGIN` for
    corrections and is slowed by the slip itself, ``1 - slip_margin``: a robot
    whose wheels lose up to that fraction must be expected that much later.
    The controller of such a robot drives its own slip-aware speed profile,
    not the schedule, so it keeps ahead of it.
    """
    if params.slip_margin <= 0.0:
        return law
    if schedule:
        return SlipAwareLaw(
            law, params.slip_margin, params.track_width, SCHEDULE_RADIUS_MARGIN, 1.0 - params.slip_margin
        )
    return SlipAwareLaw(law, params.slip_margin, params.track_width)


def curvature_speed_limit(curvature: float, speed_law: SpeedLimits, radius_margin: float = 0.0) -> float:
    """Turn limit (u/s) of a commanded curvature (1/u), evaluated at the radius
    ``1 / (|curvature| * (1 + radius_margin))``; ``v0`` for a straight."""
    k = abs(curvature) * (1.0 + radius_margin)
    if k == 0.0:
        return speed_law.straight
    return float(speed_law.turn_limit(1.0 / k))


def regulated_speed(
    profile: SpeedProfile,
    s: float,
    curvature: float,
    speed_law: SpeedLimits,
    params: PursuitParams = PursuitParams(),
) -> float:
    """Speed (u/s) to command at progress ``s`` (u) while turning at ``curvature`` (1/u).

    The least of the profile's limit at ``s`` and, unless
    ``params.limit_turn_speed`` is off, :func:`curvature_speed_limit` of the
    command itself.
    """
    v = profile.at(s)
    if params.limit_turn_speed:
        v = min(v, curvature_speed_limit(curvature, speed_law, params.radius_margin))
    return v


def scheduled_speed(
    schedule: DriveProfile, s: float, velocity: float = 0.0, params: PursuitParams = PursuitParams()
) -> float:
    """Speed (u/s) the plan's drive profile asks for at progress ``s`` (u),
    moving at ``velocity`` (u/s).

    The progress is taken ``params.schedule_lag`` (s) ahead, ``s + velocity * lag``.
    The schedule's speed ``params.schedule_lead`` (s) after the time it
    passes there: from rest this is the speed one controller period of full
    acceleration ahead, so the robot starts; on a cruise it is the cruise
    speed; before an arc or the goal it brakes as the schedule does. Once the
    schedule has stopped (the robot short of the end) it is
    ``min(creep_speed, sqrt(2 goal_decel (d - goal_tolerance / 2)))`` for the
    distance ``d`` (u) still to go, so a robot that falls short of the
    schedule's stop still creeps into the goal, and one that arrives on
    schedule is not pushed past the end.
    """
    s = s + max(velocity, 0.0) * params.schedule_lag
    t = schedule.time_at(s) + params.schedule_lead
    if t < schedule.time:
        return schedule.speed_at_time(t)
    d = max(schedule.length - s - 0.5 * params.goal_tolerance, 0.0)
    return min(params.creep_speed, math.sqrt(2.0 * params.goal_decel * d))
