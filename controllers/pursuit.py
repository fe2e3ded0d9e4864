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
from dataclasses import dataclass, replace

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
    "edge_goal_shift",
    "feed_forward_curvature",
    "find_lookahead",
    "goal_tolerance",
    "lookahead_distance",
    "measured_slip",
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


def measured_slip(
    commanded: tuple[float, float], velocity: float, yaw_rate: float, track_width: float, least: float
) -> float | None:
    """Differential wheel slip (fraction) measured against a wheel command.

    The wheels' ground speeds are ``velocity -+ yaw_rate * track_width / 2``
    (u/s, from the measured forward speed and yaw rate); each divided by its
    commanded speed (``commanded`` = (left, right), u/s) is the fraction of the
    command the ground took. Returns the difference of the two fractions
    (what bends the robot's turn away from the commanded one; slip common to
    both wheels, or a command scaled down as a whole, only slows it), or None
    when a commanded wheel speed is below ``least`` (u/s) and the ratio means
    nothing.

    >>> measured_slip((2.0, 3.0), 2.4, 0.3, 4.0, 0.2)  # the left wheel took 1.8 of 2.0
    0.1
    """
    left, right = commanded
    if min(abs(left), abs(right)) < least:
        return None
    half = 0.5 * yaw_rate * track_width
    return round(abs((velocity - half) / left - (velocity + half) / right), 15)


def edge_goal_shift(end: Point, bounds: tuple[float, float, float, float] | None, margin: float) -> Point:
    """How far (u) to move a path's ``end`` so it lies at least ``margin`` (u)
    inside the floor ``bounds`` (xmin, ymin, xmax, ymax): (0, 0) when it already
    does, or without bounds. The end clamped into the bounds shrunk by
    ``margin``, minus the end (a corner moves along its bisector).

    >>> edge_goal_shift((0.0, 0.0), (0.0, 0.0, 800.0, 800.0), 0.05)
    (0.05, 0.05)
    >>> edge_goal_shift((400.0, 800.0), (0.0, 0.0, 800.0, 800.0), 0.05)
    (0.0, -0.05)
    >>> edge_goal_shift((400.0, 400.0), (0.0, 0.0, 800.0, 800.0), 0.05)
    (0.0, 0.0)
    """
    if bounds is None or margin <= 0.0:
        return (0.0, 0.0)
    xmin, ymin, xmax, ymax = bounds
    x, y = end
    cx = min(max(x, xmin + margin), xmax - margin) if xmax - xmin > 2.0 * margin else x
    cy = min(max(y, ymin + margin), ymax - margin) if ymax - ymin > 2.0 * margin else y
    return (round(cx - x, 12), round(cy - y, 12))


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
    bounds : optional; the floor (xmin, ymin, xmax, ymax), u. A path ending
        on its edge is driven to a goal ``params.edge_margin`` inside it
        (:func:`edge_goal_shift`), blended in over the last ``params.edge_ramp``,
        once the robot is :attr:`disturbed`.

    Slip detection: given the measured yaw rate (:meth:`command`'s
    ``yaw_rate``), the controller compares the wheels' ground speeds with its
    previous command (:func:`measured_slip`, only after two steady ticks: see
    :class:`PursuitParams` ``slip_detect``). From the first tick that shows
    slip it takes every turn limit at the radius ``params.slip_allowance`` of
    slip may make (:class:`~controllers.speed_profile.SlipAwareLaw`) and
    drives its own speed profile instead of the schedule (which slip makes it
    fall behind of anyway): :attr:`slip_detected`, :attr:`slip_detected_at`.
    """

    def __init__(
        self,
        path: Path,
        speed_law: SpeedLaw,
        params: PursuitParams = PursuitParams(),
        schedule: DriveProfile | None = None,
        bounds: tuple[float, float, float, float] | None = None,
    ) -> None:
        if not path.segments or path.length <= 0.0:
            raise ValueError("the controller needs a path of positive length")
        if schedule is not None and schedule.path is not path:
            raise ValueError("the speed schedule was made for another path")
        self.path = path
        # With a slip margin every turn limit is taken at the radius slip may make.
        self.speed_law = slip_aware_law(speed_law, params)
        self.params = params
        self.profile: SpeedProfile = speed_limit_profile(path, self.speed_law, params)
        self.schedule = schedule
        self._s = 0.0
        self._law = speed_law
        self.goal_shift = edge_goal_shift(path.end, bounds, params.edge_margin)
        # The shift split along the path's final heading: the robot stops
        # ``goal_short`` (u) before the end, steered ``goal_aside`` (u, x and y) off it.
        h_end = path.segments[-1].end_heading
        along = self.goal_shift[0] * math.cos(h_end) + self.goal_shift[1] * math.sin(h_end)
        self.goal_short = min(max(-along, 0.0), 0.4 * params.goal_tolerance)
        self.goal_aside = (self.goal_shift[0] - along * math.cos(h_end), self.goal_shift[1] - along * math.sin(h_end))
        # The pose estimate (pose_filter), the time (s) and measured motion of its last update
        # (forward speed u/s, yaw rate rad/s, lateral speed u/s).
        self._est: Pose | None = None
        self._est_at = (0.0, 0.0, 0.0, 0.0)
        # Per channel (position, heading): the estimate's variance and the running mean of squared innovations.
        self._var = [0.0, 0.0]
        self._innov2 = [0.0, 0.0]
        self._noisy = False
        self.slip_detected = params.slip_margin > 0.0
        self.slip_detected_at: float | None = None
        # The last tick's wheel command (u/s) and its time (s); where the
        # wheels are (u/s) if they do what they are told (at rest at first).
        self._wheels: tuple[float, float] | None = None
        self._t_last = 0.0
        self._pred = (0.0, 0.0)

    def _watch_slip(self, velocity: float, yaw_rate: float | None, t: float) -> None:
        """Compare the measured motion with the last command once the wheels
        must have reached it; switch to the slip allowance the first time the
        two differ by more than ``slip_detect``."""
        p = self.params
        if self._wheels is None:
            return
        # The wheels slew toward the last command at wheel_accel, both by the
        # same factor (sim.world.World.step): where they are now without slip.
        lim = p.wheel_accel * max(t - self._t_last, 0.0)
        gap = (self._wheels[0] - self._pred[0], self._wheels[1] - self._pred[1])
        big = max(abs(gap[0]), abs(gap[1]))
        steady = big <= 0.5 * lim  # reached half a tick ago or earlier
        if steady:
            self._pred = self._wheels
        else:
            f = lim / big
            self._pred = (self._pred[0] + f * gap[0], self._pred[1] + f * gap[1])
        if self.slip_detected or p.slip_allowance <= 0.0 or yaw_rate is None or not steady:
            return
        slip = measured_slip(self._wheels, velocity, yaw_rate, p.track_width, p.creep_speed)
        if slip is not None and slip > p.slip_detect:
            self.slip_detected = True
            self.slip_detected_at = t
            self.speed_law = slip_aware_law(self._law, replace(p, slip_margin=p.slip_allowance))
            self.profile = speed_limit_profile(self.path, self.speed_law, p)

    def _estimate(self, seen: Pose, velocity: float, yaw_rate: float | None, t: float, lateral: float) -> Pose:
        """The pose to steer by (``params.pose_filter``): the estimate carried
        forward by the measured motion (forward and ``lateral`` speed, u/s;
        yaw rate), moved toward the pose ``seen`` by each channel's Kalman
        gain; ``seen`` itself without a yaw rate or with the filter off."""
        p = self.params
        if yaw_rate is None or not p.pose_filter:
            return seen
        est = self._est
        t0, v0, w0, u0 = self._est_at
        self._est_at = (t, velocity, yaw_rate, lateral)
        if est is None:
            self._est = seen
            return seen
        dt = max(t - t0, 0.0)
        turn = 0.5 * (w0 + yaw_rate) * dt
        step = 0.5 * (v0 + velocity) * dt
        side = 0.5 * (u0 + lateral) * dt
        mid = est.heading + 0.5 * turn
        c, s_ = math.cos(mid), math.sin(mid)
        x, y, h = est.x + step * c - side * s_, est.y + step * s_ + side * c, est.heading + turn
        dx, dy, dh = seen.x - x, seen.y - y, math.remainder(seen.heading - h, _TWO_PI)
        k_pos = self._gain(0, 0.5 * (dx * dx + dy * dy), p.pose_process_noise)
        k_head = self._gain(1, dh * dh, p.heading_process_noise)
        # a gain of 1 takes the pose seen as it is (x + 1.0 * (seen - x) may round differently)
        ex, ey = (seen.x, seen.y) if k_pos == 1.0 else (x + k_pos * dx, y + k_pos * dy)
        eh = seen.heading if k_head == 1.0 else h + k_head * dh
        self._est = Pose(ex, ey, eh)
        return self._est

    def _gain(self, channel: int, innovation2: float, process_noise: float) -> float:
        """Kalman gain of one channel for an innovation of ``innovation2`` (squared);
        updates that channel's variance and running mean of squared innovations."""
        prior = self._var[channel] + process_noise * process_noise
        beta = 1.0 / self.params.noise_window
        self._innov2[channel] += beta * (innovation2 - self._innov2[channel])
        noise = max(self._innov2[channel] - prior, 0.0)
        self._noisy = self._noisy or noise > 0.0
        gain = prior / (prior + noise)
        self._var[channel] = (1.0 - gain) * prior
        return gain

    def _blend(self, s: float) -> float:
        """Share (0..1) of the goal's move blended in at arc length ``s`` (u):
        0 before the last ``edge_ramp``, rising linearly to 1 at the end."""
        ramp = self.params.edge_ramp
        return min(max((s - (self.path.length - ramp)) / ramp, 0.0), 1.0)

    def _shifted(self, where, s: float):
        """A point (x, y) or :class:`Pose` at arc length ``s`` (u) moved aside
        by the share of :attr:`goal_aside` blended in there."""
        w = self._blend(s)
        dx, dy = w * self.goal_aside[0], w * self.goal_aside[1]
        if isinstance(where, Pose):
            return Pose(where.x + dx, where.y + dy, where.heading)
        return (where[0] + dx, where[1] + dy)

    @property
    def disturbed(self) -> bool:
        """True from the first tick that showed slip or pose noise (the pose
        filter's noise estimate above 0): then a goal on the floor's edge is
        moved inside it. A robot that tracks to a hair (an undisturbed run)
        drives to the end itself."""
        return self.slip_detected or self._noisy

    @property
    def pose_estimate(self) -> Pose | None:
        """The filter's pose estimate after the last command (None before the
        first one, or when it steers by the pose seen)."""
        return self._est

    @property
    def progress(self) -> float:
        """Arc length (u) of the last projection."""
        return self._s

    def command(
        self,
        pose: Pose,
        velocity: float,
        t: float = 0.0,
        yaw_rate: float | None = None,
        lateral_velocity: float = 0.0,
    ) -> Command:
        """Command for the robot at ``pose`` moving forward at ``velocity`` (u/s)
        and turning at ``yaw_rate`` (rad/s; None when not measured: no slip
        detection, no pose filter) at time ``t`` (s); ``lateral_velocity``
        (u/s, to the left of the heading: a push) carries the pose filter's
        estimate sideways."""
        self._watch_slip(velocity, yaw_rate, t)
        cmd = self._command(self._estimate(pose, velocity, yaw_rate, t, lateral_velocity), velocity)
        half = 0.5 * cmd.omega * self.params.track_width
        self._wheels, self._t_last = (cmd.v - half, cmd.v + half), t
        return cmd

    def applied(self, v: float, omega: float) -> None:
        """The command (``v`` u/s, ``omega`` rad/s) the wheels were really given
        after :meth:`command`, where something outside the controller cut it
        (a protective field, a hold for a mover): the slip detection compares
        the motion with this, not with the controller's own command, so a
        robot held still is not taken for one whose wheels slip."""
        half = 0.5 * omega * self.params.track_width
        self._wheels = (v - half, v + half)

    def _command(self, pose: Pose, velocity: float) -> Command:
        p = self.params
        path = self.path
        proj = project_progress(path, (pose.x, pose.y), self._s, p.progress_window)
        self._s = s = proj.s
        ex, ey = path.end
        tol = goal_tolerance(path, p)
        at_end = s >= path.length - tol and math.hypot(pose.x - ex, pose.y - ey) <= tol
        schedule = None if self.slip_detected else self.schedule  # the schedule it follows, if any
        if at_end and (schedule is None or abs(velocity) <= p.stop_speed):
            return Command(0.0, 0.0, 0.0, s, path.end, 0.0, proj.distance, True)
        look = lookahead_distance(velocity, p)
        s_target, target = find_lookahead(path, s, look)
        reference = path_pose(path, s)
        s_speed = s
        if self.goal_shift != (0.0, 0.0) and self.disturbed:
            target, reference = self._shifted(target, s_target), self._shifted(reference, s)
            s_speed = s + self._blend(s) * self.goal_short
        v_pos = max(velocity, 0.0)
        centre, width = s + v_pos * p.preview_time, v_pos * p.ramp_time
        if self.schedule is not None:
            # Where the curvature steps, ramp it over the schedule's joint window at least:
            # the stretch the robot's wheels and angular drive need for the step at its speed there.
            width = max(width, self.schedule.ramp_length(centre))
        k_ff = feed_forward_curvature(path, centre, width)
        kappa = curvature_command(pose, target, reference, k_ff)
        k_max = max(p.max_curvature, abs(k_ff))
        kappa = min(max(kappa, -k_max), k_max)
        if schedule is None:
            # Without a schedule, or allowing for wheel slip (which slows the
            # robot below any schedule): the controller's own speed profile.
            v = regulated_speed(self.profile, s_speed, kappa, self.speed_law, p)
        else:
            v = scheduled_speed(schedule, s_speed, velocity, p)
            if p.limit_turn_speed:
                v = min(v, curvature_speed_limit(kappa, self.speed_law, p.radius_margin))
        return Command(v, v * kappa, kappa, s, target, v, proj.distance, False)
