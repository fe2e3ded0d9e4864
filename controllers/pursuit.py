"""Pure pursuit with curvature feed-forward and speed regulation.

The curvature command is the path's own curvature (feed-forward: its mean
over a short window a little ahead, :func:`feed_forward_curvature`, so that a
step in curvature becomes a ramp the rate-limited wheels can follow) plus a
pursuit *correction*: the pure-pursuit curvature that
steers the robot to the lookahead point, minus the pure-pursuit curvature
that would steer a robot sitting exactly on the path (at the progress point,
with the path's heading) to the same point. On the path the correction is
zero and the robot drives the path's curvature exactly, so arcs are not cut
inward and corners are not anticipated; off the path the correction steers
it back (near a straight it is ``-2 e / L^2 - 2 psi / L`` for a lateral error
``e`` and heading error ``psi``: critically damped-like, damping ratio 0.71).

Everything here is pure except :class:`PurePursuitController`, which only
holds the path, its speed profile and the progress.

Units: u, u/s, rad, rad/s, 1/u.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from arcpath.planner.geometry import Arc, Line, Path, Point, Segment
from arcpath.planner.profile import DriveProfile
from arcpath.planner.speed import SpeedLaw

from .params import PursuitParams
from .speed_profile import (
    SpeedProfile,
    curvature_speed_limit,
    regulated_speed,
    scheduled_speed,
    slip_aware_law,
    speed_limit_profile,
)

__all__ = [
    "Command",
    "Pose",
    "Projection",
    "PurePursuitController",
    "curvature_command",
    "feed_forward_curvature",
    "find_lookahead",
    "goal_tolerance",
    "lookahead_distance",
    "path_pose",
    "project_progress",
    "project_segment",
    "pursuit_curvature",
]

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, slots=True)
class Pose:
    """A robot pose: position ``x``, ``y`` (u) and heading (rad, ccw from +x)."""

    x: float
    y: float
    heading: float


@dataclass(frozen=True, slots=True)
class Command:
    """One controller output.

    Attributes
    ----------
    v : u/s, forward speed (>= 0)
    omega : rad/s, turn rate (positive counter-clockwise)
    curvature : 1/u, the curvature command (``omega = v * curvature``)
    progress : u, arc length of the robot's projection on the path
    target : (x, y), u, the lookahead point
    speed_limit : u/s, the regulated speed before any external scaling
    cross_track : u, distance from the robot to the path at ``progress``
    done : the goal is reached (then ``v = omega = 0``)
    """

    v: float
    omega: float
    curvature: float
    progress: float
    target: Point
    speed_limit: float
    cross_track: float
    done: bool = False


@dataclass(frozen=True, slots=True)
class Projection:
    """Nearest point of a path: arc length ``s`` (u), the ``point`` (u) and its ``distance`` (u)."""

    s: float
    point: Point
    distance: float


def lookahead_distance(v: float, params: PursuitParams) -> float:
    """Lookahead (u) at speed ``v`` (u/s): ``clamp(k * |v|, L_min, L_max)``."""
    return min(max(params.lookahead_gain * abs(v), params.lookahead_min), params.lookahead_max)


def find_lookahead(path: Path, s_progress: float, distance: float) -> tuple[float, Point]:
    """The point ``distance`` (u) of arc length ahead of ``s_progress`` (u).

    Exact on the continuous path (no sampling). Past the path's end the
    path is continued straight along its final heading, so the target never
    collapses onto the robot during the final approach.

    Returns
    -------
    (s_target, point) : u, (x, y) in u; ``s_target`` may exceed ``path.length``.
    """
    s_t = max(s_progress, 0.0) + distance
    length = path.length
    if s_t <= length:
        return s_t, path.point_at(s_t)
    ex, ey = path.end
    h = path.segments[-1].end_heading
    over = s_t - length
    return s_t, (ex + over * math.cos(h), ey + over * math.sin(h))


def goal_tolerance(path: Path, params: PursuitParams) -> float:
    """How close (u) to the end of ``path`` the goal counts as reached:
    ``params.goal_tolerance``, at most a quarter of the path's length (a
    path shorter than the tolerance is still driven)."""
    return min(params.goal_tolerance, 0.25 * path.length)


def path_pose(path: Path, s: float) -> Pose:
    """The pose on ``path`` at arc length ``s`` (u): its point and heading."""
    x, y = path.point_at(s)
    return Pose(x, y, path.heading_at(s))


def project_segment(seg: Segment, point: Point, lo: float, hi: float) -> tuple[float, float]:
    """Nearest point of ``seg`` restricted to local arc lengths ``[lo, hi]`` (u).

    Closed form for lines (clamped scalar projection) and arcs (polar angle,
    or the nearer end of the allowed interval).

    Returns
    -------
    (s_local, distance) : u, u
    """
    px, py = point
    length = seg.length
    lo = min(max(lo, 0.0), length)
    hi = min(max(hi, lo), length)
    if isinstance(seg, Line):
        (x0, y0), (x1, y1) = seg.start, seg.end
        if length == 0.0:
            return lo, math.hypot(px - x0, py - y0)
        ux, uy = (x1 - x0) / length, (y1 - y0) / length
        s = min(max((px - x0) * ux + (py - y0) * uy, lo), hi)
        return s, math.hypot(px - (x0 + s * ux), py - (y0 + s * uy))
    assert isinstance(seg, Arc)
    cx, cy = seg.center
    best_s, best_d = lo, math.hypot(px - seg.point_at(lo)[0], py - seg.point_at(lo)[1])
    hx, hy = seg.point_at(hi)
    d_hi = math.hypot(px - hx, py - hy)
    if d_hi < best_d:
        best_s, best_d = hi, d_hi
    r = math.hypot(px - cx, py - cy)
    if r > 0.0:
        u = (seg.sign * (math.atan2(py - cy, px - cx) - seg.start_angle)) % _TWO_PI
        s_in = seg.radius * u
        if lo <= s_in <= hi:
            d_in = abs(r - seg.radius)
            if d_in < best_d:
                best_s, best_d = s_in, d_in
    return best_s, best_d


def project_progress(path: Path, point: Point, s_hint: float, window: float) -> Projection:
    """Nearest point of ``path`` to ``point`` among arc lengths within
    ``window`` (u) of ``s_hint`` (u).

    Restricting the search to a window around the previous progress keeps
    the progress from jumping to another part of the path that passes close
    by (a U-turn, a path revisiting a corner). Exact per segment
    (:func:`project_segment`); ties go to the smaller arc length.
    """
    length = path.length
    lo = min(max(s_hint - window, 0.0), length)
    hi = min(max(s_hint + window, 0.0), length)
    starts = path.segment_starts
    i0, _ = path.locate(lo)
    i1, _ = path.locate(hi)
    best: tuple[float, float] | None = None
    for i in range(i0, i1 + 1):
        seg = path.segments[i]
        s0 = starts[i]
        s_loc, d = project_segment(seg, point, lo - s0, hi - s0)
        if best is None or d < best[1]:
            best = (s0 + s_loc, d)
    assert best is not None
    s, d = best
    return Projection(s, path.point_at(s), d)


def pursuit_curvature(pose: Pose, target: Point) -> float:
    """Pure-pursuit curvature (1/u): the circle through ``pose``, tangent to
    its heading, through ``target``: ``2 sin(alpha) / D`` with ``alpha`` the
    bearing of the target from the heading and ``D`` its distance (u)."""
    dx, dy = target[0] - pose.x, target[1] - pose.y
    d2 = dx * dx + dy * dy
    if d2 == 0.0:
        return 0.0
    # 2 sin(alpha) / D == 2 * lateral / D^2, lateral = target's offset left of the heading.
    lateral = -math.sin(pose.heading) * dx + math.cos(pose.heading) * dy
    return 2.0 * lateral / d2


def curvature_command(pose: Pose, target: Point, reference: Pose, path_curvature: float) -> float:
    """Curvature to command (1/u): feed-forward plus pursuit correction.

    ``path_curvature + pursuit(pose -> target) - pursuit(reference -> target)``
    where ``reference`` is the path's own pose at the progress point. When
    the robot is on the path (``pose == reference``) this is exactly
    ``path_curvature``; a robot left of the path gets a right (negative)
    correction and vice versa.
    """
    return path_curvature + pursuit_curvature(pose, target) - pursuit_curvature(reference, target)


def feed_forward_curvature(path: Path, s_center: float, width: float) -> float:
    """Mean signed curvature (1/u) of ``path`` over arc lengths
    ``[s_center - width/2, s_center + width/2]`` (u); the path's curvature at
    ``s_center`` when ``width`` is 0. Outside the path the curvature is 0.

    Exact: the sum of each segment's curvature times its overlap with the
    window (its heading change there), divided by ``width``.
    """
    length = path.length
    if width <= 0.0:
        return path.curvature_at(s_center) if 0.0 <= s_center <= length else 0.0
    lo, hi = s_center - 0.5 * width, s_center + 0.5 * width
    a, b = max(lo, 0.0), min(hi, length)
    if b <= a:
        return 0.0
    starts = path.segment_starts
    i0, _ = path.locate(a)
    i1, _ = path.locate(b)
    turn = 0.0
    for i in range(i0, i1 + 1):
        seg = path.segments[i]
        if isinstance(seg, Arc):
            overlap = min(b, starts[i + 1]) - max(a, starts[i])
            if overlap > 0.0:
                turn += seg.sign / seg.radius * overlap
    return turn / width


class PurePursuitController:
    """Tracks one path: holds the path, its speed profile and the progress (u).

    Parameters
    ----------
    path : the path to drive, from its start
    speed_law : the robot's speed limits
    params : tuning
    schedule : optional; the plan's :class:`~planner.profile.DriveProfile` of
        ``path``. With it the speed follows the schedule
        (:func:`~controllers.speed_profile.scheduled_speed`, capped by the
        turn limit of the commanded curvature) and the goal is reached once
        the robot is at rest at the end; without it the speed is the
        :class:`SpeedProfile` of limits with a fixed braking rate.
    """

    def __init__(
        self,
        path: Path,
        speed_law: SpeedLaw,
        params: PursuitParams = PursuitParams(),
        schedule: DriveProfile | None = None,
    ) -> None:
        if not path.segments or path.length <= 0.0:
            raise ValueError("the controller needs a path of positive length")
        if schedule is not None and schedule.path is not path:
            raise ValueError("the speed schedule was made for another path")
        self.path = path
        # With a slip margin every turn limit is taken at the radius slip may make.
        self.speed_law = slip_aware_law(speed_law, params)
        self.params = params
        self.profile: SpeedProfile = speed_limit_profile(path, self.speed_law, params)  # type: ignore[arg-type]
        self.schedule = schedule
        self._s = 0.0

    @property
    def progress(self) -> float:
        """Arc length (u) of the last projection."""
        return self._s

    def command(self, pose: Pose, velocity: float, t: float = 0.0) -> Command:
        """Command for the robot at ``pose`` moving forward at ``velocity`` (u/s) at time ``t`` (s)."""
        p = self.params
        path = self.path
        proj = project_progress(path, (pose.x, pose.y), self._s, p.progress_window)
        self._s = s = proj.s
        ex, ey = path.end
        tol = goal_tolerance(path, p)
        at_end = s >= path.length - tol and math.hypot(pose.x - ex, pose.y - ey) <= tol
        follows_schedule = self.schedule is not None and p.slip_margin <= 0.0
        if at_end and (not follows_schedule or abs(velocity) <= p.stop_speed):
            return Command(0.0, 0.0, 0.0, s, path.end, 0.0, proj.distance, True)
        look = lookahead_distance(velocity, p)
        _, target = find_lookahead(path, s, look)
        v_pos = max(velocity, 0.0)
        k_ff = feed_forward_curvature(path, s + v_pos * p.preview_time, v_pos * p.ramp_time)
        kappa = curvature_command(pose, target, path_pose(path, s), k_ff)
        k_max = max(p.max_curvature, abs(k_ff))
        kappa = min(max(kappa, -k_max), k_max)
        if not follows_schedule:
            # Without a schedule, or allowing for wheel slip (which slows the
            # robot below any schedule): the controller's own speed profile.
            v = regulated_speed(self.profile, s, kappa, self.speed_law, p)
        else:
            v = scheduled_speed(self.schedule, s, velocity, p)
            if p.limit_turn_speed:
                v = min(v, curvature_speed_limit(kappa, self.speed_law, p.radius_margin))
        return Command(v, v * kappa, kappa, s, target, v, proj.distance, False)
