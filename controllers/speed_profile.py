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
from arcpath.planner.speed import SpeedLaw

from .params import PursuitParams

__all__ = ["SpeedProfile", "curvature_speed_limit", "regulated_speed", "scheduled_speed", "speed_limit_profile"]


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


def speed_limit_profile(path: Path, speed_law: SpeedLaw, params: PursuitParams = PursuitParams()) -> SpeedProfile:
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


def curvature_speed_limit(curvature: float, speed_law: SpeedLaw, radius_margin: float = 0.0) -> float:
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
    speed_law: SpeedLaw,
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
