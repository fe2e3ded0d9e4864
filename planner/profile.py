"""The robot's time along a line–arc path: an exact forward–backward speed profile.

``drive_time`` is the time the robot of :mod:`planner.robot` takes to drive a
path from rest to rest under the scene's speed law (the time-optimal path
parameterisation, TOPP, on a line–arc path). Along the path the speed ``v(s)``
is bounded above by

* ``min(v0, w)`` on a line (``v0`` the speed law's straight speed, ``w`` the
  wheels' top speed), and
* ``min(v(rho), w / (1 + b / (2 rho)), sqrt(c F rho / m))`` on an arc of
  radius ``rho`` (the outer wheel's speed, ``b`` the track width; the
  centripetal acceleration at most the share ``c`` =
  :data:`CENTRIPETAL_SHARE` of ``A``, what the drive force ``F`` gives the
  mass ``m`` as planned, below),

and its rate of change by ``min(a_w, A)`` on a line and on an arc by
``a_w / (1 + b / (2 rho))`` (the outer wheel), ``sqrt(A^2 - (v_cap^2 /
rho)^2)`` (what the drive force leaves beside the centripetal force at the
arc's top speed ``v_cap``) and ``s rho T / I`` (the angular drive: ``omega = v
/ rho``), whichever is least (``a_w`` the wheel acceleration; ``A = s F / m``
with the share ``s`` = :data:`DRIVE_SHARE` of the drives planned with).

Where the curvature steps by ``dk`` (a line meeting an arc, an S-bend) the
wheels cannot change their speed difference ``v b k`` at once: the robot
ramps the curvature linearly over a *joint window* of arc length
``lam = v^2 |dk| / alpha`` centred on the joint, at constant speed, turning
no faster than ``alpha`` = :attr:`RobotParams.ramp_accel` /
:data:`RAMP_MARGIN` (rad/s^2: the wheels' ``2 a_w / b`` and the angular
drive's ``T / I``). The ramp puts the robot ``|dk| lam^2 / 24`` inside the
turn, so the window's speed is also held to keep that within
:data:`~planner.tolerances.JOINT_DEVIATION`, and the window within its two
segments (:func:`joint_windows`). The controller ramps its feed-forward
curvature over the same windows (:attr:`DriveProfile.joints`).

Every bound is constant on a stretch (a segment less its windows, or a
window), so the profile is exact in closed form: a forward pass from rest
(``v^2`` grows linearly at ``2 a`` per u of arc length), a backward pass from
rest at the end, and the least of the two and the cap on each stretch. Each
stretch becomes at most three :class:`ProfilePiece` s of constant
acceleration (accelerate, cruise, brake; a window one cruise); a piece of
length ``d`` from ``v_a`` to ``v_b`` takes ``2 d / (v_a + v_b)``. No sampling.

Everything here is pure: :func:`drive_profile` returns a
:class:`DriveProfile` whose queries (speed and time at an arc length, arc
length, speed and position at a time) are closed form too.

Units: u, s, u/s, u/s^2, rad/s^2.
"""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass, field

from .geometry import Arc, Path, Point
from .robot import RobotParams
from .speed import SpeedLimits
from .tolerances import JOINT_DEVIATION

__all__ = [
    "CENTRIPETAL_SHARE",
    "DRIVE_SHARE",
    "RAMP_MARGIN",
    "DriveProfile",
    "JointWindow",
    "ProfilePiece",
    "SegmentLimit",
    "drive_profile",
    "drive_time",
    "joint_windows",
    "segment_limits",
]

#: Share of the drives' accelerations (``F / m``, and the torque's ``T / I``)
#: the profile plans with: the drive joints match the wheels' motion exactly
#: only while they are not at their limit; at it, the body lags the wheels and
#: turns tighter than they do, which on the steep part of the speed law is a
#: rollover.
DRIVE_SHARE = 0.8

#: Share of the drive force's planned acceleration (:data:`DRIVE_SHARE` ``F / m``) an arc's centripetal
#: acceleration may take at the arc's top speed; the rest is for braking and
#: accelerating on the arc.
CENTRIPETAL_SHARE = 0.8

#: A joint window's curvature ramp turns the robot this much more slowly than
#: it could (:attr:`RobotParams.ramp_accel`): room for the controller's
#: corrections during the ramp.
RAMP_MARGIN = 1.25


@dataclass(frozen=True, slots=True)
class SegmentLimit:
    """The bounds on one segment: top speed ``speed`` (u/s) and acceleration ``accel`` (u/s^2)."""

    speed: float
    accel: float


@dataclass(frozen=True, slots=True)
class ProfilePiece:
    """A stretch of constant acceleration.

    Attributes
    ----------
    s0, s1 : u, arc lengths where it begins and ends
    t0, t1 : s, times where it begins and ends
    v0, v1 : u/s, speeds at its ends
    accel : u/s^2, ``(v1^2 - v0^2) / (2 (s1 - s0))``: the segment's bound, 0 or minus the bound
    """

    s0: float
    s1: float
    t0: float
    t1: float
    v0: float
    v1: float
    accel: float

    def speed_at(self, s: float) -> float:
        """Speed (u/s) at arc length ``s`` (u) inside the piece."""
        v2 = self.v0 * self.v0 + 2.0 * self.accel * (s - self.s0)
        return math.sqrt(max(v2, 0.0))

    def time_at(self, s: float) -> float:
        """Time (s) at arc length ``s`` (u) inside the piece."""
        v = self.speed_at(s)
        total = self.v0 + v
        return self.t0 if total <= 0.0 else self.t0 + 2.0 * (s - self.s0) / total

    def progress_at(self, t: float) -> float:
        """Arc length (u) at time ``t`` (s) inside the piece."""
        dt = t - self.t0
        return min(self.s0 + self.v0 * dt + 0.5 * self.accel * dt * dt, self.s1)

    def speed_at_time(self, t: float) -> float:
        """Speed (u/s) at time ``t`` (s) inside the piece."""
        return max(self.v0 + self.accel * (t - self.t0), 0.0)


@dataclass(frozen=True, slots=True)
class JointWindow:
    """Where the robot ramps its curvature across a joint of the path.

    Attributes
    ----------
    s : u, arc length of the joint (the window is centred on it)
    length : u, the window's arc length ``lam``, over which the curvature ramps linearly
    speed : u/s, the window's top speed (the robot keeps its speed inside it)
    step : 1/u, the signed change of curvature at the joint
    """

    s: float
    length: float
    speed: float
    step: float


def _curvature(seg) -> float:
    return seg.sign / seg.radius if isinstance(seg, Arc) else 0.0


def segment_limits(path: Path, law: SpeedLimits, robot: RobotParams) -> list[SegmentLimit]:
    """The speed and acceleration bounds of each segment of ``path`` (module docstring)."""
    out = []
    a_body = DRIVE_SHARE * robot.body_accel
    for seg in path.segments:
        if isinstance(seg, Arc):
            rho = seg.radius
            cap = min(float(law.turn_limit(rho)), robot.speed_cap(rho), math.sqrt(CENTRIPETAL_SHARE * a_body * rho))
            a_n = cap * cap / rho
            a_turn = DRIVE_SHARE * robot.turn_accel * rho
            accel = min(robot.accel_cap(rho), math.sqrt(max(a_body * a_body - a_n * a_n, 0.0)), a_turn)
            out.append(SegmentLimit(cap, accel))
        else:
            out.append(SegmentLimit(min(law.straight, robot.speed_cap()), min(robot.accel_cap(), a_body)))
    return out


def joint_windows(
    path: Path, law: SpeedLimits, robot: RobotParams, limits: list[SegmentLimit] | None = None
) -> list[JointWindow]:
    """The joint windows of ``path`` (module docstring), one per joint of two
    segments of positive length whose curvatures differ.

    At a step ``dk`` (1/u) with ``alpha = robot.ramp_accel / RAMP_MARGIN``
    (rad/s^2) the window's speed ``v`` is the least of the two segments'
    caps, ``sqrt(alpha sqrt(24 JOINT_DEVIATION / |dk|) / |dk|)`` (the ramp
    keeps within :data:`~planner.tolerances.JOINT_DEVIATION` of the path)
    and ``sqrt(alpha L / |dk|)`` for the shorter segment's length ``L`` (the
    window fits: half of it in each segment, at most half of each), and its
    length ``v^2 |dk| / alpha``.
    """
    limits = segment_limits(path, law, robot) if limits is None else limits
    alpha = robot.ramp_accel / RAMP_MARGIN
    segs = [
        (s0, seg.length, lim, _curvature(seg))
        for seg, s0, lim in zip(path.segments, path.segment_starts, limits)
        if seg.length > 0
    ]
    out = []
    for (s0, length, lim, k1), (_, length2, lim2, k2) in itertools.pairwise(segs):
        dk = k2 - k1
        if abs(dk) <= 1e-12:
            continue
        step = abs(dk)
        cap = min(lim.speed, lim2.speed)
        v2 = min(
            cap * cap, alpha * math.sqrt(24.0 * JOINT_DEVIATION / step) / step, alpha * min(length, length2) / step
        )
        out.append(JointWindow(s0 + length, v2 * step / alpha, math.sqrt(v2), dk))
    return out


def _segment_pieces(
    s0: float, length: float, cap: float, accel: float, v_in: float, v_out: float
) -> list[tuple[float, float, float, float, int]]:
    """Pieces (s_a, s_b, v_a, v_b, sign) of one segment: the least of the cap,
    the forward bound ``sqrt(v_in^2 + 2 a x)`` and the backward bound
    ``sqrt(v_out^2 + 2 a (length - x))`` (``v_in, v_out <= cap``); ``sign``
    is +1 accelerating, 0 cruising, -1 braking. A stretch of no acceleration
    (a joint window) is one cruise at ``min(v_in, v_out)``."""
    if accel <= 0.0:
        v = min(v_in, v_out, cap)
        return [(s0, s0 + length, v, v, 0)] if length > 0 else []
    two_a = 2.0 * accel
    c2, e2, x2 = cap * cap, v_in * v_in, v_out * v_out
    reach = (c2 - e2) / two_a  # where the forward bound meets the cap
    leave = length - (c2 - x2) / two_a  # where the backward bound leaves it
    if reach <= leave:
        cuts = [(0.0, reach, v_in, cap, 1), (reach, leave, cap, cap, 0), (leave, length, cap, v_out, -1)]
    else:
        cross = min(max(0.5 * length + (x2 - e2) / (2.0 * two_a), 0.0), length)
        v_top = math.sqrt(max(min(e2 + two_a * cross, x2 + two_a * (length - cross), c2), 0.0))
        cuts = [(0.0, cross, v_in, v_top, 1), (cross, length, v_top, v_out, -1)]
    out = [(s0 + a, s0 + b, va, vb, sign) for a, b, va, vb, sign in cuts]
    return [c for c in out if c[1] > c[0]]


@dataclass(frozen=True, slots=True)
class DriveProfile:
    """The time-optimal speed profile of a path, from rest to rest.

    Attributes
    ----------
    path : the path
    pieces : the constant-acceleration pieces, in order, covering ``[0, length]``
    length : u
    time : s, the ``drive_time``
    joints : the :class:`JointWindow` s, in order: where the curvature ramps
    """

    path: Path
    pieces: tuple[ProfilePiece, ...]
    length: float
    time: float
    joints: tuple[JointWindow, ...] = ()
    _s_starts: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _t_starts: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # Where each piece begins, for the bisections (a query costs O(log n), not O(n)).
        object.__setattr__(self, "_s_starts", tuple(p.s0 for p in self.pieces))
        object.__setattr__(self, "_t_starts", tuple(p.t0 for p in self.pieces))

    def _piece_at_s(self, s: float) -> ProfilePiece:
        i = max(bisect.bisect_right(self._s_starts, s) - 1, 0)
        return self.pieces[min(i, len(self.pieces) - 1)]

    def _piece_at_t(self, t: float) -> ProfilePiece:
        i = max(bisect.bisect_right(self._t_starts, t) - 1, 0)
        return self.pieces[min(i, len(self.pieces) - 1)]

    def speed_at(self, s: float) -> float:
        """Planned speed (u/s) at arc length ``s`` (u); 0 outside the path."""
        if not self.pieces or s <= 0.0 or s >= self.length:
            return 0.0
        return self._piece_at_s(s).speed_at(s)

    def time_at(self, s: float) -> float:
        """Planned time (s) at which the robot passes arc length ``s`` (u), clamped to the path."""
        if not self.pieces or s <= 0.0:
            return 0.0
        if s >= self.length:
            return self.time
        return self._piece_at_s(s).time_at(s)

    def progress_at(self, t: float) -> float:
        """Planned arc length (u) at time ``t`` (s): 0 before the start, ``length`` after the end."""
        if not self.pieces or t <= 0.0:
            return 0.0
        if t >= self.time:
            return self.length
        return self._piece_at_t(t).progress_at(t)

    def speed_at_time(self, t: float) -> float:
        """Planned speed (u/s) at time ``t`` (s); 0 before the start and after the end."""
        if not self.pieces or t <= 0.0 or t >= self.time:
            return 0.0
        return self._piece_at_t(t).speed_at_time(t)

    def point_at(self, t: float) -> Point:
        """Planned position (u) at time ``t`` (s): the start before it, the end after it."""
        return self.path.point_at(self.progress_at(t))

    def ramp_length(self, s: float) -> float:
        """Length (u) of the joint window whose curvature ramp a feed-forward
        window centred at arc length ``s`` (u) must span: the window's, when
        ``s`` is within its length of its joint, else 0."""
        best = 0.0
        for j in self.joints:  # a handful per path; the controller asks once a tick
            if abs(s - j.s) <= j.length:
                best = max(best, j.length)
        return best

    def pose_at(self, t: float) -> tuple[float, float, float]:
        """Planned pose at time ``t`` (s): position (u) and heading (rad)."""
        s = self.progress_at(t)
        x, y = self.path.point_at(s)
        return x, y, self.path.heading_at(s)


def drive_profile(path: Path, law: SpeedLimits, robot: RobotParams) -> DriveProfile:
    """The exact time-optimal profile of ``path`` for ``robot`` under ``law``, rest to rest."""
    limits = segment_limits(path, law, robot)
    joints = joint_windows(path, law, robot, limits)
    at_end = {round(j.s, 12): j for j in joints}
    # Stretches (start, length, limit): each segment less the halves of its windows, and the
    # windows; each stretch starts exactly where the one before ends.
    segs: list[tuple[float, float, SegmentLimit]] = []
    at = 0.0
    for seg, s0, lim in zip(path.segments, path.segment_starts, limits):
        if seg.length <= 0:
            continue
        j = at_end.get(round(s0 + seg.length, 12))
        cut = j.s - 0.5 * j.length if j is not None and j.length > 0 else s0 + seg.length
        if cut > at:
            segs.append((at, cut - at, lim))
            at = cut
        if j is not None and j.length > 0:
            end = j.s + 0.5 * j.length
            segs.append((at, end - at, SegmentLimit(j.speed, 0.0)))
            at = end
    n = len(segs)
    # Forward pass: the speed reachable from rest at each stretch's start.
    v_in = [0.0] * n
    v = 0.0
    for i, (_, length, lim) in enumerate(segs):
        v_in[i] = v = min(v, lim.speed)
        v = min(math.sqrt(v * v + 2.0 * lim.accel * length), lim.speed)
    # Backward pass: the speed from which each stretch's end can still brake to rest at the path's end.
    v_out = [0.0] * n
    v = 0.0
    for i in range(n - 1, -1, -1):
        _, length, lim = segs[i]
        v_out[i] = v = min(v, lim.speed)
        v = min(math.sqrt(v * v + 2.0 * lim.accel * length), lim.speed)
    pieces: list[ProfilePiece] = []
    t = 0.0
    for i, (s0, length, lim) in enumerate(segs):
        # Continuity at the joint: the speed entering a stretch is the least of both passes there.
        entry = min(v_in[i], v_out[i - 1]) if i else 0.0
        exit_ = min(v_out[i], v_in[i + 1]) if i + 1 < n else 0.0
        for sa, sb, va, vb, sign in _segment_pieces(s0, length, lim.speed, lim.accel, entry, exit_):
            dt = 2.0 * (sb - sa) / (va + vb)
            pieces.append(ProfilePiece(sa, sb, t, t + dt, va, vb, sign * lim.accel))
            t += dt
    return DriveProfile(path, tuple(pieces), path.length, t, tuple(joints))


def drive_time(path: Path, law: SpeedLimits, robot: RobotParams) -> float:
    """Time (s) ``robot`` takes to drive ``path`` from rest to rest (:func:`drive_profile`)."""
    return drive_profile(path, law, robot).time
