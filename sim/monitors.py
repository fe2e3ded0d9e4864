"""Monitors: checks on the robot body's actual state at every physics step.

Each monitor takes a batch of consecutive steps (numpy arrays, one row per
step) and returns data: per-step values and the :class:`~sim.types.Event` s
that start in the batch. A run of consecutive flagged steps is one episode
and one event; a monitor remembers only whether the previous batch ended
inside an episode. Callers decide what an event means for the run.

Units: s, u, u/s, rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.profile import DriveProfile
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.speed import SpeedLaw
from arcpath.planner.tolerances import SPEED_TOL

from .types import Event

__all__ = [
    "ClearanceFindings",
    "ClearanceMonitor",
    "ObstacleIndex",
    "RolloverFindings",
    "RolloverMonitor",
    "StallMonitor",
    "TrackingFindings",
    "TrackingMonitor",
    "cross_track_errors",
    "episode_starts",
    "invalid_state",
    "turn_overspeed",
    "turn_radius",
]

_TWO_PI = 2.0 * math.pi

#: Turn rates below this (rad/s) count as driving straight.
_OMEGA_EPS = 1e-12


def turn_radius(speed: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``|speed / omega|`` (u) per step; inf where the body is not turning."""
    speed = np.asarray(speed, dtype=float)
    omega = np.abs(np.asarray(omega, dtype=float))
    out = np.full(speed.shape, np.inf)
    turning = omega > _OMEGA_EPS
    out[turning] = np.abs(speed[turning]) / omega[turning]
    return out


def turn_overspeed(
    speed: np.ndarray, omega: np.ndarray, law: SpeedLaw, tol: float = SPEED_TOL
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Compare each step's speed with the speed law at its actual turn radius.

    Returns
    -------
    rho : u, actual turn radius ``|v / omega|``
    limit : u/s, ``v(rho)`` (``v0`` when straight)
    rollover : bool, ``speed > v(rho) + tol`` where the turn lowers the limit
        below ``v0 - tol`` (a turn taken too fast)
    overspeed : bool, ``speed > v0 + tol`` where the turn does not matter
        (too fast on a straight or a wide turn)
    """
    speed = np.asarray(speed, dtype=float)
    rho = turn_radius(speed, omega)
    limit = np.asarray(law.turn_limit(rho), dtype=float).reshape(speed.shape)
    over = speed > limit + tol
    turning = limit < law.straight - tol
    return rho, limit, over & turning, over & ~turning


def episode_starts(flags: np.ndarray, previous: bool) -> np.ndarray:
    """Indices where a run of True in ``flags`` begins; ``previous`` is the
    flag of the step before the batch."""
    flags = np.asarray(flags, dtype=bool)
    if flags.size == 0:
        return np.empty(0, dtype=int)
    before = np.empty_like(flags)
    before[0] = previous
    before[1:] = flags[:-1]
    return np.flatnonzero(flags & ~before)


class ObstacleIndex:
    """Exact least distance (u) from points to a scene's obstacles.

    Polygons go in a shapely STRtree (``query_nearest``: exact point-polygon
    distance, 0 inside); circles are ``|p - c| - r`` (0 inside). Vectorised
    over a batch of points.
    """

    def __init__(self, scene: Scene) -> None:
        self.names: list[str] = []
        polys: list[shapely.Polygon] = []
        poly_ids: list[int] = []
        circ: list[tuple[float, float, float]] = []
        circ_ids: list[int] = []
        for i, ob in enumerate(scene.obstacles):
            self.names.append(ob.name)
            if isinstance(ob, PolygonObstacle):
                polys.append(shapely.Polygon(ob.vertices))
                poly_ids.append(i)
            elif isinstance(ob, CircleObstacle):
                circ.append((ob.center[0], ob.center[1], ob.radius))
                circ_ids.append(i)
        self._tree = shapely.STRtree(polys) if polys else None
        self._poly_ids = np.asarray(poly_ids, dtype=int)
        self._circ = np.asarray(circ, dtype=float).reshape(-1, 3)
        self._circ_ids = np.asarray(circ_ids, dtype=int)

    def distances(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Least distance (u) from each point to any obstacle, and that
        obstacle's index in ``scene.obstacles`` (-1 and inf without obstacles)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        n = x.size
        best = np.full(n, np.inf)
        who = np.full(n, -1, dtype=int)
        if n == 0:
            return best, who
        if self._tree is not None:
            pts = shapely.points(x, y)
            (src, idx), dist = self._tree.query_nearest(pts, return_distance=True, all_matches=False)
            best[src] = dist
            who[src] = self._poly_ids[idx]
        if self._circ.size:
            d = np.hypot(x[:, None] - self._circ[None, :, 0], y[:, None] - self._circ[None, :, 1])
            d = np.maximum(d - self._circ[None, :, 2], 0.0)
            j = np.argmin(d, axis=1)
            dc = d[np.arange(n), j]
            closer = dc < best
            best[closer] = dc[closer]
            who[closer] = self._circ_ids[j[closer]]
        return best, who


def _arc_point_distance(arc: Arc, s_local: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Distance (u) from each point to the arc's point at local arc length ``s_local`` (u)."""
    ang = arc.start_angle + arc.sign * s_local / arc.radius
    return np.hypot(x - (arc.center[0] + arc.radius * np.cos(ang)), y - (arc.center[1] + arc.radius * np.sin(ang)))


def cross_track_errors(
    path: Path, x: np.ndarray, y: np.ndarray, s_hint: np.ndarray, window: float
) -> tuple[np.ndarray, np.ndarray]:
    """Distance (u) from each point to ``path`` restricted to arc lengths
    within ``window`` (u) of that point's ``s_hint`` (u), and the arc length
    of the nearest point.

    Exact: a clamped scalar projection on lines; on arcs the polar angle when
    it falls inside the allowed interval, else the nearer end of it.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    s_hint = np.asarray(s_hint, dtype=float)
    n = x.size
    best = np.full(n, np.inf)
    best_s = np.zeros(n)
    if n == 0:
        return best, best_s
    length = path.length
    lo_all = np.clip(s_hint - window, 0.0, length)
    hi_all = np.clip(s_hint + window, 0.0, length)
    starts = path.segment_starts
    i0, _ = path.locate(float(lo_all.min()))
    i1, _ = path.locate(float(hi_all.max()))
    for i in range(i0, i1 + 1):
        seg = path.segments[i]
        s0, seg_len = starts[i], seg.length
        lo = np.clip(lo_all - s0, 0.0, seg_len)
        hi = np.clip(hi_all - s0, 0.0, seg_len)
        ok = (hi_all >= s0) & (lo_all <= s0 + seg_len)
        if not ok.any():
            continue
        if isinstance(seg, Line):
            x0, y0 = seg.start
            if seg_len == 0.0:
                s_loc = lo
                d = np.hypot(x - x0, y - y0)
            else:
                ux = (seg.end[0] - x0) / seg_len
                uy = (seg.end[1] - y0) / seg_len
                s_loc = np.clip((x - x0) * ux + (y - y0) * uy, lo, hi)
                d = np.hypot(x - (x0 + s_loc * ux), y - (y0 + s_loc * uy))
        else:
            assert isinstance(seg, Arc)
            cx, cy = seg.center
            rad, a0, sg = seg.radius, seg.start_angle, seg.sign
            d_lo, d_hi = (_arc_point_distance(seg, sl, x, y) for sl in (lo, hi))
            s_loc = np.where(d_hi < d_lo, hi, lo)
            d = np.minimum(d_lo, d_hi)
            r = np.hypot(x - cx, y - cy)
            u = np.mod(sg * (np.arctan2(y - cy, x - cx) - a0), _TWO_PI)
            s_in = rad * u
            inside = (r > 0.0) & (s_in >= lo) & (s_in <= hi)
            d_in = np.abs(r - rad)
            take = inside & (d_in < d)
            s_loc = np.where(take, s_in, s_loc)
            d = np.where(take, d_in, d)
        d = np.where(ok, d, np.inf)
        closer = d < best
        best = np.where(closer, d, best)
        best_s = np.where(closer, s0 + s_loc, best_s)
    return best, best_s


def invalid_state(x: np.ndarray, y: np.ndarray, speed: np.ndarray, omega: np.ndarray, max_speed: float) -> np.ndarray:
    """Steps whose state is non-finite or faster than ``max_speed`` (u/s)."""
    finite = np.isfinite(x) & np.isfinite(y) & np.isfinite(speed) & np.isfinite(omega)
    return ~finite | (np.abs(speed) > max_speed)


@dataclass(frozen=True, slots=True)
class RolloverFindings:
    """Per-step turn radius (u) and limit (u/s), and the events that began."""

    turn_radius: np.ndarray
    speed_limit: np.ndarray
    events: tuple[Event, ...]
    first_rollover: int | None


class RolloverMonitor:
    """Flags steps driven faster than the speed law allows at the actual turn radius.

    A ``rollover`` event when a turn is taken above ``v(rho)`` (rho = |v/omega|
    from the body), an ``overspeed`` event when the speed is above ``v0``
    where the turn does not lower the limit.
    """

    def __init__(self, law: SpeedLaw, tol: float = SPEED_TOL) -> None:
        self.law = law
        self.tol = tol
        self._prev_roll = False
        self._prev_over = False

    def check(self, t, x, y, speed, omega) -> RolloverFindings:
        rho, limit, roll, over = turn_overspeed(speed, omega, self.law, self.tol)
        events = []
        for kind, flags, prev in (("rollover", roll, self._prev_roll), ("overspeed", over, self._prev_over)):
            for i in episode_starts(flags, prev):
                events.append(
                    Event(
                        float(t[i]),
                        kind,
                        (x[i], y[i]),
                        {
                            "speed": float(speed[i]),
                            "turn_radius": float(rho[i]),
                            "speed_limit": float(limit[i]),
                        },
                    )
                )
        if roll.size:
            self._prev_roll = bool(roll[-1])
            self._prev_over = bool(over[-1])
        hits = np.flatnonzero(roll)
        first = int(hits[0]) if hits.size else None
        events.sort(key=lambda e: e.t)
        return RolloverFindings(rho, limit, tuple(events), first)


@dataclass(frozen=True, slots=True)
class ClearanceFindings:
    """Per-step clearance (u) and nearest obstacle index, and the events that began."""

    clearance: np.ndarray
    nearest: np.ndarray
    events: tuple[Event, ...]


class ClearanceMonitor:
    """Flags steps whose centre is closer than ``scene.clearance - tol`` (u) to an obstacle."""

    def __init__(self, scene: Scene, tol: float) -> None:
        self.index = ObstacleIndex(scene)
        self.required = scene.clearance
        self.tol = tol
        self._prev = False

    def check(self, t, x, y) -> ClearanceFindings:
        dist, who = self.index.distances(x, y)
        low = dist < self.required - self.tol
        events = []
        for i in episode_starts(low, self._prev):
            events.append(
                Event(
                    float(t[i]),
                    "clearance",
                    (x[i], y[i]),
                    {
                        "obstacle": self.index.names[who[i]],
                        "clearance": float(dist[i]),
                        "required": self.required,
                    },
                )
            )
        if low.size:
            self._prev = bool(low[-1])
        return ClearanceFindings(dist, who, tuple(events))


@dataclass(frozen=True, slots=True)
class TrackingFindings:
    """Per-step cross-track error (u) and the first step above the bound (or None)."""

    error: np.ndarray
    first_fault: int | None


class TrackingMonitor:
    """Cross-track error against the planned path, near the controller's progress."""

    def __init__(self, path: Path, window: float, bound: float) -> None:
        self.path = path
        self.window = window
        self.bound = bound

    def check(self, x, y, s_hint) -> TrackingFindings:
        err, _ = cross_track_errors(self.path, x, y, s_hint, self.window)
        bad = np.flatnonzero(~(err <= self.bound))
        return TrackingFindings(err, int(bad[0]) if bad.size else None)


class StallMonitor:
    """Flags a robot that falls behind the plan's drive profile.

    At time ``t`` (s) with progress ``s`` (u) the robot is
    ``t - schedule.time_at(s)`` (s) behind its schedule (the time the profile
    passes ``s``). More than ``allowance`` (s) behind is a stall: the robot is
    stuck, or cannot follow its plan. A robot on schedule is never flagged,
    however slowly the schedule moves (arcs at a fraction of a u/s).
    """

    def __init__(self, schedule: DriveProfile, allowance: float) -> None:
        self.schedule = schedule
        self.allowance = allowance

    def lag(self, t: float, s: float) -> float:
        """How far (s) the robot at progress ``s`` (u) at time ``t`` (s) is behind the schedule."""
        return t - self.schedule.time_at(s)

    def update(self, t: float, s: float) -> str | None:
        """Progress ``s`` (u) at time ``t`` (s); a one-line finding when stalled, else None."""
        behind = self.lag(t, s)
        if behind > self.allowance:
            return f"{behind:.3g} s behind the plan's drive profile (allowed {self.allowance:g} s)"
        return None
