"""Many robots on one floor: conflict-free line–arc trajectories in space and time.

Method: **prioritised planning over safe intervals** (SIPP along each
robot's fastest path, :func:`fastest_path`), with alternative line–arc
topologies and priority restarts, then a bounded fallback search over lanes
and orders of the robots involved.

* A robot's *trajectory* is its checked line–arc path driven in *legs*
  between stop points (the path's joints and points along long lines); each
  leg is driven rest to rest under a timing law (:class:`LegTiming`), and the
  robot may wait at a stop before the next leg. Before its first leg it is
  parked at its start, after its last at its goal, for ever.
* Robots are planned one at a time, in priority order, against the
  trajectories fixed before them: a Dijkstra search over (stop, safe
  interval) states on a time grid of ``dt`` finds the earliest arrival,
  waiting at stops where that helps. Where waiting cannot help (a swap in one
  corridor), alternative paths are planned with a band around the conflicting
  robot's path near the conflict added as an obstacle, as wide as the
  separation needs (:func:`give_way_width`) and in shrinking windows.
* A robot that finds no trajectory moves to the front of the order and the
  fleet is planned again (at most ``restarts`` times, no order twice).
* When that fails, the robots involved are searched jointly (:func:`_fallback`):
  each on its fastest path or a lane half the passing width to its right or
  left, in every order (up to three robots), within a node and time budget.
  When that fails too, :class:`FleetNoPlanError` names the robots and says what
  was searched (a plan may still exist).

Conflict detection is **certified sampling**: two trajectories are sampled at
the same instants ``k dt`` (positions in closed form); their distance changes
by at most ``(v_a + v_b) |t - t_k|`` between samples (``v`` the speed bound of
each), so samples ``>= sep + (v_a + v_b) dt / 2`` apart prove the distance
``>= sep`` at every instant. A sampling gap cannot hide a violation; the check
is conservative by at most ``(v_a + v_b) dt / 2``.

Execution keeps the plan's order at every shared stretch
(:func:`dependencies`): each path is cut into cells of ``cell`` u, and for
every two cells of two robots within ``exec_separation + cell`` of each other
the one planned to leave first must have left before the other enters.

Units: u, s, u/s.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputFileError, NoPathError
from ..geometry import Arc, Line, Path, Point, Segment
from ..params import check_range
from ..plan import DRIVE_TIME_CANDIDATES, Planner
from ..profile import drive_profile
from ..robot import RobotParams
from ..scene import PolygonObstacle, Scene
from ..speed import SpeedLaw
from ..tolerances import FLEET_LANE_MARGIN

__all__ = [
    "Conflict",
    "Dependency",
    "FleetNoPlanError",
    "FleetParams",
    "FleetPlan",
    "FleetRobot",
    "LegTiming",
    "PlannedLeg",
    "Trajectory",
    "dependencies",
    "drive_timing",
    "fastest_path",
    "first_conflict",
    "fixed_motion",
    "give_way_width",
    "paper_timing",
    "path_points",
    "plan_fleet",
    "search_path",
    "separation_message",
    "stop_points",
    "sub_path",
]


class FleetNoPlanError(NoPathError):
    """No conflict-free plan was found; the message names the robots (exit code 3)."""

    def __init__(self, message: str, robots: Sequence[str]) -> None:
        super().__init__(message)
        self.robots = tuple(robots)


def separation_message(separation: float, radius: float) -> str:
    """Why ``separation`` (u) is refused for robots of radius ``radius`` (u): it must exceed
    the diameter ``2 radius``, or two robots kept exactly ``separation`` apart overlap."""
    return (
        f"{separation:g} is not above twice robot.radius ({2.0 * radius:g} = 2 * {radius:g}, the scene's [robot] "
        "table): robots that far apart would overlap (raise separation or lower robot.radius)"
    )


@dataclass(frozen=True, slots=True)
class FleetRobot:
    """One robot of a fleet.

    Attributes
    ----------
    name : unique in the fleet
    route : labels of its route points
    points : their coordinates (u), start first; waypoints between
    depart : s, earliest departure from the start
    """

    name: str
    route: tuple[str, ...]
    points: tuple[Point, ...]
    depart: float = 0.0


@dataclass(frozen=True, slots=True)
class FleetParams:
    """How a fleet is planned.

    Attributes
    ----------
    dt : s
        Time grid of the search and of the certified conflict check.
    cell : u
        Length of the cells the execution's dependency rule works on.
    track_tol : u
        How far a simulated robot may be from its plan (both robots of a pair
        count it): the execution separation is ``separation + 2 track_tol``.
    stop_spacing : u
        Lines longer than this get extra stop points every ``stop_spacing``.
    wait_step : s
        Departure times tried at a stop are this far apart.
    max_wait : s
        Longest total wait searched beyond the robot's solo arrival.
    alternatives : count
        Alternative paths tried per robot when waiting is not enough.
    band : u
        Half-length of the other robot's path (each side of its point nearest
        this robot's path) turned into an obstacle band when planning an
        alternative (the last alternative blocks the whole path).
    restarts : count
        Priority restarts before the fallback search.
    fallback_robots : count
        Most robots the fallback search (:func:`plan_fleet`) re-plans jointly.
    fallback_nodes : count
        Most nodes (whole prioritised plans, each a lane assignment and an
        order) the fallback search tries before giving up (0: no fallback).
    fallback_seconds : s
        Wall-time budget of the fallback search (checked between nodes).
    """

    dt: float = 0.1
    cell: float = 0.25
    track_tol: float = 0.2
    stop_spacing: float = 80.0
    wait_step: float = 0.5
    max_wait: float = 300.0
    alternatives: int = 4
    band: float = 60.0
    restarts: int = 8
    fallback_robots: int = 6
    fallback_nodes: int = 64
    fallback_seconds: float = 120.0

    def __post_init__(self) -> None:
        for name, lo in (
            ("dt", 0.0),
            ("cell", 0.0),
            ("stop_spacing", 0.0),
            ("wait_step", 0.0),
            ("max_wait", 0.0),
            ("band", 0.0),
            ("fallback_seconds", 0.0),
        ):
            check_range("FleetParams", name, getattr(self, name), lo, lo_open=True)
        check_range("FleetParams", "track_tol", self.track_tol, 0.0, lo_open=False)
        for name in ("alternatives", "restarts", "fallback_robots", "fallback_nodes"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 0 <= value <= 1000):
                raise ValueError(f"FleetParams.{name} must be an int in [0, 1000], got {value!r}")

    def exec_separation(self, separation: float) -> float:
        """Centre distance (u) the plan's paths keep apart: ``separation + 2 track_tol``."""
        return separation + 2.0 * self.track_tol

    def plan_separation(self, separation: float) -> float:
        """Centre distance (u) the planned trajectories keep at every instant: the
        execution separation plus three cells, so that two robots in cells
        closer than ``exec_separation + cell`` are never there at the same time."""
        return self.exec_separation(separation) + 3.0 * self.cell


# ----------------------------------------------------------------------------
# Paths as arrays
# ----------------------------------------------------------------------------


#: u: a piece of a segment this short at a cut (a cut a rounding error past a joint) is left
#: out of a sub-path, unless it is all there is: a drive profile of it ending at rest divides by 0.
SLIVER = 1e-9


def sub_path(path: Path, s0: float, s1: float) -> Path:
    """The part of ``path`` between arc lengths ``s0 < s1`` (u), cut exactly (a piece of a
    segment no longer than :data:`SLIVER` at either end left out)."""
    out: list[Segment] = []
    for seg, a in zip(path.segments, path.segment_starts):
        b = a + seg.length
        lo, hi = max(s0, a), min(s1, b)
        if hi <= lo:
            continue
        if hi - lo <= SLIVER and s1 - s0 > 2.0 * SLIVER and (lo == s0 or hi == s1):
            continue
        if isinstance(seg, Arc):
            start = seg.start_angle + seg.sign * (lo - a) / seg.radius
            out.append(Arc(seg.center, seg.radius, start, seg.sign * (hi - lo) / seg.radius))
        else:
            out.append(Line(seg.point_at(lo - a), seg.point_at(hi - a)))
    if not out:
        raise ValueError(f"empty sub-path [{s0}, {s1}] of a path of length {path.length}")
    return Path(tuple(out))


def path_points(path: Path, s: np.ndarray) -> np.ndarray:
    """Points (N, 2) in u at arc lengths ``s`` (u, clamped to the path), in closed form."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, path.length)
    starts = np.asarray(path.segment_starts[:-1])
    idx = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(path.segments) - 1)
    out = np.empty((s.size, 2))
    for i, seg in enumerate(path.segments):
        mask = idx == i
        if not mask.any():
            continue
        local = np.clip(s[mask] - starts[i], 0.0, seg.length)
        if isinstance(seg, Arc):
            ang = seg.start_angle + seg.sign * local / seg.radius
            out[mask, 0] = seg.center[0] + seg.radius * np.cos(ang)
            out[mask, 1] = seg.center[1] + seg.radius * np.sin(ang)
        else:
            f = local / seg.length if seg.length > 0 else np.zeros_like(local)
            out[mask, 0] = seg.start[0] + f * (seg.end[0] - seg.start[0])
            out[mask, 1] = seg.start[1] + f * (seg.end[1] - seg.start[1])
    return out


def stop_points(path: Path, spacing: float) -> tuple[float, ...]:
    """Arc lengths (u) where a robot may stop and wait: the start, every joint,
    points at most ``spacing`` apart along long segments, and the end."""
    out = [0.0]
    for seg, a in zip(path.segments, path.segment_starts):
        n = max(1, math.ceil(seg.length / spacing - 1e-9))
        out.extend(a + seg.length * k / n for k in range(1, n + 1))
    keep = [out[0]]
    for s in out[1:]:
        if s - keep[-1] > 1e-6:
            keep.append(s)
    keep[-1] = path.length
    return tuple(keep)


# ----------------------------------------------------------------------------
# Timing along a leg
# ----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class LegTiming:
    """Arc length along a leg against time: pieces of constant acceleration.

    ``t``, ``s``, ``v`` : (n + 1) knots of time (s), arc length (u) and speed
    (u/s); ``a`` : (n) accelerations (u/s^2). Starts at ``t = 0, s = 0``.
    ``v_max`` : u/s, the largest speed on the leg.
    """

    t: np.ndarray
    s: np.ndarray
    v: np.ndarray
    a: np.ndarray
    v_max: float

    @property
    def time(self) -> float:
        """Duration (s)."""
        return float(self.t[-1])

    @property
    def length(self) -> float:
        """Length (u)."""
        return float(self.s[-1])

    def progress(self, t: np.ndarray) -> np.ndarray:
        """Arc length (u) at times ``t`` (s from the leg's start), clamped to the leg."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.time)
        i = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.a.size - 1)
        dt = t - self.t[i]
        return np.minimum(self.s[i] + self.v[i] * dt + 0.5 * self.a[i] * dt * dt, self.s[i + 1])

    def time_at(self, s: np.ndarray) -> np.ndarray:
        """First time (s from the leg's start) at which arc length ``s`` (u) is reached."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, self.a.size - 1)
        ds = s - self.s[i]
        v0, a = self.v[i], self.a[i]
        v1 = np.sqrt(np.maximum(v0 * v0 + 2.0 * a * ds, 0.0))
        total = v0 + v1
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.where(total > 0, 2.0 * ds / np.where(total > 0, total, 1.0), 0.0)
        return np.minimum(self.t[i] + tau, self.t[i + 1])


def drive_timing(law: SpeedLaw, robot: RobotParams) -> Callable[[Path], LegTiming]:
    """The robot's own timing: the exact time-optimal profile of each leg, rest to rest
    (:func:`planner.profile.drive_profile`: the speed law capped by the wheels' top speed,
    the wheels' acceleration), so a leg takes its ``drive_time``."""

    def timing(path: Path) -> LegTiming:
        pieces = drive_profile(path, law, robot).pieces
        if not pieces:
            return LegTiming(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(0), 0.0)
        t = np.array([p.t0 for p in pieces] + [pieces[-1].t1])
        s = np.array([p.s0 for p in pieces] + [pieces[-1].s1])
        v = np.array([p.v0 for p in pieces] + [pieces[-1].v1])
        a = np.array([p.accel for p in pieces])
        return LegTiming(t - t[0], s - s[0], v, a, float(v.max()))

    return timing


def paper_timing(law: SpeedLaw) -> Callable[[Path], LegTiming]:
    """The seed paper's timing: ``v0`` on lines, ``v(rho)`` on arcs, speed
    changes instantaneous (the timing of :func:`planner.speed.path_time`)."""

    def timing(path: Path) -> LegTiming:
        times = path.segment_times(law.turn_limit, law.straight)
        segs = [(seg.length, dt) for seg, dt in zip(path.segments, times) if seg.length > 0 and dt > 0]
        t = np.concatenate([[0.0], np.cumsum([dt for _, dt in segs])])
        s = np.concatenate([[0.0], np.cumsum([ln for ln, _ in segs])])
        v = np.array([ln / dt for ln, dt in segs] + [0.0])
        return LegTiming(t, s, v, np.zeros(len(segs)), float(v.max()) if len(segs) else 0.0)

    return timing


# ----------------------------------------------------------------------------
# Trajectories
# ----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class PlannedLeg:
    """One leg: arc lengths ``s0``..``s1`` (u) of the path, leaving at ``depart`` (s)."""

    s0: float
    s1: float
    depart: float
    timing: LegTiming = field(repr=False)

    @property
    def arrive(self) -> float:
        """s."""
        return self.depart + self.timing.time


@dataclass(frozen=True, slots=True)
class Trajectory:
    """A robot's planned motion: its path and the legs it drives, with waits between.

    Parked at ``path.start`` before the first leg and at ``path.end`` after the last.
    """

    name: str
    path: Path = field(repr=False)
    legs: tuple[PlannedLeg, ...]

    @property
    def depart(self) -> float:
        """s, when the robot leaves its start."""
        return self.legs[0].depart

    @property
    def arrive(self) -> float:
        """s, when it reaches its goal."""
        return self.legs[-1].arrive

    @property
    def waits(self) -> tuple[tuple[float, float, float], ...]:
        """(s u, from s, to s) of each wait at a stop between legs."""
        return tuple((a.s1, a.arrive, b.depart) for a, b in zip(self.legs, self.legs[1:]) if b.depart > a.arrive)

    @property
    def v_max(self) -> float:
        """u/s, its largest speed."""
        return max(leg.timing.v_max for leg in self.legs)

    def progress(self, t: np.ndarray) -> np.ndarray:
        """Arc length (u) along the path at times ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape)
        for leg in self.legs:
            after = t >= leg.depart
            out[after] = leg.s0 + leg.timing.progress(t[after] - leg.depart)
        return out

    def time_at(self, s: np.ndarray) -> np.ndarray:
        """First time (s) at which the robot reaches arc length ``s`` (u); 0 at the start."""
        s = np.asarray(s, dtype=float)
        out = np.zeros(s.shape)
        for leg in self.legs:
            inside = s > leg.s0
            out[inside] = leg.depart + leg.timing.time_at(np.minimum(s[inside], leg.s1) - leg.s0)
        return out

    def points(self, t: np.ndarray) -> np.ndarray:
        """Positions (N, 2) in u at times ``t`` (s)."""
        return path_points(self.path, self.progress(t))

    def table(self, dt: float, steps: int | None = None) -> np.ndarray:
        """Positions at ``k dt`` for ``k = 0 .. steps - 1`` (default: through the arrival)."""
        n = steps if steps is not None else math.ceil(self.arrive / dt - 1e-9) + 1
        return self.points(np.arange(n) * dt)


# ----------------------------------------------------------------------------
# Certified conflict detection
# ----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Conflict:
    """Two robots closer than the separation: at time ``t`` (s), distance ``distance`` (u)."""

    a: str
    b: str
    t: float
    distance: float
    point_a: Point
    point_b: Point


def first_conflict(a: Trajectory, b: Trajectory, separation: float, dt: float = 0.1) -> Conflict | None:
    """The first sample at which ``a`` and ``b`` may be closer than ``separation`` (u), or None.

    Certified: None proves the centres at least ``separation`` apart at every
    instant (both parked for ever after their arrivals). A returned conflict is
    a sample closer than ``separation + (v_a + v_b) dt / 2``: a real violation
    or one within that margin of it.
    """
    n = math.ceil(max(a.arrive, b.arrive) / dt - 1e-9) + 2
    pa, pb = a.table(dt, n), b.table(dt, n)
    d = np.hypot(pa[:, 0] - pb[:, 0], pa[:, 1] - pb[:, 1])
    bad = np.flatnonzero(d < separation + 0.5 * (a.v_max + b.v_max) * dt)
    if not bad.size:
        return None
    k = int(bad[0])
    return Conflict(
        a.name, b.name, k * dt, float(d[k]), (float(pa[k, 0]), float(pa[k, 1])), (float(pb[k, 0]), float(pb[k, 1]))
    )


# ----------------------------------------------------------------------------
# One robot against the fixed ones: SIPP along its path
# ----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Fixed:
    name: str
    table: np.ndarray  # positions at k dt through the arrival; parked after
    v_max: float
    lo: np.ndarray  # bounding box of the whole motion
    hi: np.ndarray
    tree: Any = field(repr=False)  # scipy cKDTree of the table


def _fixed(traj: Trajectory, dt: float) -> _Fixed:
    from scipy.spatial import cKDTree

    table = traj.table(dt)
    return _Fixed(traj.name, table, traj.v_max, table.min(axis=0), table.max(axis=0), cKDTree(table))


def fixed_motion(name: str, table: np.ndarray, v_max: float) -> _Fixed:
    """A fixed robot's motion for :func:`search_path`: its positions (N, 2) in u at ``k dt`` for
    ``k = 0 .. N - 1`` (parked at the last for ever after) and its speed bound ``v_max`` (u/s)."""
    from scipy.spatial import cKDTree

    table = np.asarray(table, dtype=float)
    return _Fixed(name, table, float(v_max), table.min(axis=0), table.max(axis=0), cKDTree(table))


def search_path(
    robot: FleetRobot,
    path: Path,
    timing: Callable[[Path], LegTiming],
    fixed: Sequence[_Fixed],
    separation: float,
    params: FleetParams,
    horizon: float,
    goal_hold: int | None = None,
) -> Trajectory | None:
    """The earliest conflict-free trajectory of ``robot`` along ``path`` against ``fixed``
    (:func:`fixed_motion`), by the safe-interval search :func:`plan_fleet` runs for each robot,
    or None. ``separation`` (u) is the planning separation (:meth:`FleetParams.plan_separation`);
    ``horizon`` (s) bounds the search, which departs no earlier than ``robot.depart``.
    ``goal_hold``: steps of ``params.dt`` the robot must be able to stay at the goal (None: for
    ever, as in a fleet)."""
    return _Search(robot, path, timing, list(fixed), separation, params, goal_hold=goal_hold).run(horizon)


def _bad_steps(xy: np.ndarray, tree: Any, f: _Fixed, thresh: float, n_steps: int) -> np.ndarray:
    """Steps ``k`` (bool, length ``n_steps``) at which starting the motion ``xy`` (its sample
    ``i`` at step ``k + i``; ``tree`` its cKDTree) comes within ``thresh`` (u) of ``f`` at some
    sample, ``f`` parked at its last position after its table ends."""
    bad = np.zeros(n_steps, dtype=bool)
    last = f.table.shape[0] - 1
    if np.any(xy.min(axis=0) > f.hi + thresh) or np.any(xy.max(axis=0) < f.lo - thresh):
        return bad
    pairs = tree.sparse_distance_matrix(f.tree, thresh, output_type="ndarray")
    if pairs.size:
        i, kj = pairs["i"].astype(np.int64), pairs["j"].astype(np.int64)
        moving = kj < last
        k = kj[moving] - i[moving]
        k = k[(k >= 0) & (k < n_steps)]
        bad[k] = True
        # the parked goal: sample i near it is bad for every start k with k + i >= last
        near_goal = i[~moving]
        if near_goal.size:
            bad[max(0, last - int(near_goal.max())) :] = True
    return bad


def _targets(a: int, m: int) -> list[int]:
    """Stops a leg from stop ``a`` may end at: the goal ``m``, then ``a + 1, a + 2, a + 4, ...``
    (farthest first): express legs and short hops without every pair of stops."""
    out = {m}
    d = 1
    while a + d < m:
        out.add(a + d)
        d *= 2
    return sorted(out, reverse=True)


@dataclass
class _Search:
    """The SIPP search of one robot on one candidate path."""

    robot: FleetRobot
    path: Path
    timing: Callable[[Path], LegTiming]
    fixed: list[_Fixed]
    sep: float
    params: FleetParams
    blockers: dict[str, int] = field(default_factory=dict)
    #: Steps the robot must be able to stay parked at the goal after arriving (None: for ever, the
    #: fleet's rule). A shift's trips end at a pickup or drop it leaves after its dwell; the next
    #: trip's search checks the stay from then on.
    goal_hold: int | None = None

    def run(self, horizon: float) -> Trajectory | None:
        from scipy.spatial import cKDTree

        p, dt = self.params, self.params.dt
        stops = stop_points(self.path, p.stop_spacing)
        m = len(stops) - 1
        pts = path_points(self.path, np.asarray(stops))
        solo_leg = self.timing(self.path)
        v_top = max(solo_leg.v_max, 1e-9)
        n_steps = math.ceil((horizon + solo_leg.time + p.max_wait) / dt) + 2
        line = path_points(self.path, np.linspace(0.0, self.path.length, max(2, math.ceil(self.path.length) + 1)))
        lo, hi = line.min(axis=0), line.max(axis=0)
        # only the fixed robots whose motion comes near this path's box matter
        fixed = [f for f in self.fixed if np.all(f.lo <= hi + 2 * self.sep) and np.all(f.hi >= lo - 2 * self.sep)]
        thresh = [self.sep + 0.5 * (f.v_max + v_top) * dt for f in fixed]
        park = [self.sep + 0.5 * f.v_max * dt for f in fixed]
        legs: dict[tuple[int, int], tuple[LegTiming, int, np.ndarray]] = {}

        def leg(a: int, b: int) -> tuple[LegTiming, int, np.ndarray]:
            """Timing, samples and bad departure steps of the leg from stop a to stop b."""
            if (a, b) not in legs:
                tm = solo_leg if (a, b) == (0, m) else self.timing(sub_path(self.path, stops[a], stops[b]))
                n = math.ceil(tm.time / dt - 1e-9) + 1
                xy = path_points(self.path, stops[a] + tm.progress(np.arange(n) * dt))
                bad = np.zeros(n_steps, dtype=bool)
                tree = cKDTree(xy)
                for f, th in zip(fixed, thresh):
                    hit = _bad_steps(xy, tree, f, th, n_steps)
                    if a == 0 and b == m:
                        self.blockers[f.name] = self.blockers.get(f.name, 0) + int(hit.sum())
                    bad |= hit
                bad[max(0, n_steps - n + 1) :] = True  # would run past the horizon
                legs[(a, b)] = (tm, n, bad)
            return legs[(a, b)]

        safe = []
        for b in range(m + 1):
            ok = np.ones(n_steps, dtype=bool)
            tree = cKDTree(pts[b : b + 1])
            for f, th in zip(fixed, park):
                ok &= ~_bad_steps(pts[b : b + 1], tree, f, th, n_steps)
            safe.append(ok)
        leg(0, m)
        if not safe[0][0]:
            for f, th in zip(fixed, park):
                if _bad_steps(pts[0:1], cKDTree(pts[0:1]), f, th, 1)[0]:
                    self.blockers[f.name] = self.blockers.get(f.name, 0) + 1
            return None

        unsafe_goal = np.flatnonzero(~safe[m])
        hold = self.goal_hold
        goal_run_end = np.zeros(0, dtype=np.int64)
        if hold is not None:
            # last step of the safe run at the goal holding each step (a finite stay, checked per arrival)
            nxt = np.searchsorted(unsafe_goal, np.arange(n_steps))
            goal_run_end = np.append(unsafe_goal, n_steps)[nxt] - 1
            unsafe_goal = unsafe_goal[:0]
        if unsafe_goal.size and unsafe_goal[-1] == n_steps - 1:
            for f, th in zip(fixed, park):  # someone is at the goal at the horizon: it can never park there
                if math.hypot(f.table[-1, 0] - pts[m, 0], f.table[-1, 1] - pts[m, 1]) <= th:
                    self.blockers[f.name] = self.blockers.get(f.name, 0) + 1
            return None
        final_start = int(unsafe_goal[-1]) + 1 if unsafe_goal.size else 0

        def interval_end(b: int, k: int) -> int:
            """Last step of the safe run at stop b holding step k."""
            rest = np.flatnonzero(~safe[b][k:])
            return n_steps - 1 if not rest.size else k + int(rest[0]) - 1

        k_dep0 = math.ceil(self.robot.depart / dt - 1e-9)
        step = max(1, round(p.wait_step / dt))
        best: dict[tuple[int, int], int] = {}  # (stop, interval end) -> earliest arrival step
        parent: dict[tuple[int, int], tuple[tuple[int, int] | None, int]] = {}
        start_key = (0, interval_end(0, 0))
        best[start_key] = 0
        parent[start_key] = (None, 0)
        heap = [(0, start_key)]
        done: set[tuple[int, int]] = set()
        goal_key = None
        while heap:
            k_arr, key = heapq.heappop(heap)
            if key in done:
                continue
            done.add(key)
            a, end = key
            if a == m:
                if end == n_steps - 1 or (hold is not None and end >= k_arr + hold):
                    goal_key = key
                    break
                continue
            k_first = max(k_arr, k_dep0) if a == 0 else k_arr
            if k_first > end:
                continue
            for b in _targets(a, m):
                _, n, bad = leg(a, b)
                ks = np.arange(k_first, end + 1, step)
                ks = ks[ks + n - 1 < n_steps]
                good = ks[~bad[ks] & safe[b][ks + n - 1]]
                if b == m and hold is not None:
                    arr = good + n - 1
                    good = good[(arr + hold < n_steps) & (goal_run_end[np.minimum(arr, n_steps - 1)] >= arr + hold)]
                elif b == m:
                    good = good[good + n - 1 >= final_start]  # parked at the goal for ever from then on
                if not good.size:
                    continue
                k = int(good[0])
                if b == m and k == k_first:
                    # Straight to the goal without waiting: no hop through other stops (rest to
                    # rest, each at least as slow) arrives earlier, so the other targets can wait.
                    nkey = (b, interval_end(b, k + n - 1))
                    if k + n - 1 < best.get(nkey, n_steps + 1):
                        best[nkey] = k + n - 1
                        parent[nkey] = (key, k)
                        heapq.heappush(heap, (k + n - 1, nkey))
                    break
                k_new = k + n - 1
                nkey = (b, interval_end(b, k_new))
                if k_new < best.get(nkey, n_steps + 1):
                    best[nkey] = k_new
                    parent[nkey] = (key, k)
                    heapq.heappush(heap, (k_new, nkey))
        if goal_key is None:
            return None
        chain = []
        key2: tuple[int, int] | None = goal_key
        while key2 is not None:
            prev, k_dep = parent[key2]
            if prev is not None:
                chain.append((prev[0], key2[0], k_dep))
            key2 = prev
        chain.reverse()
        out = [PlannedLeg(stops[a], stops[b], k_dep * dt, leg(a, b)[0]) for a, b, k_dep in chain]
        return Trajectory(self.robot.name, self.path, tuple(out))


# ----------------------------------------------------------------------------
# The fleet
# ----------------------------------------------------------------------------


@dataclass(frozen=True)
class FleetPlan:
    """A conflict-free plan.

    Attributes
    ----------
    scene : the floor
    separation : u, the least centre distance asked for
    robots : the robots, in file order
    trajectories : one per robot, in file order
    solo : s, each robot's fastest solo drive time under the plan's timing, no
        waits: the fastest of the planner's candidate geometries (for the default
        timing, the ``drive-time`` objective's answer; :func:`fastest_path`), or
        the robot's planned path if that is faster still
    order : robot names in the priority order that succeeded
    wall_time : s, planning time
    """

    scene: Scene = field(repr=False)
    separation: float
    params: FleetParams
    robots: tuple[FleetRobot, ...]
    trajectories: tuple[Trajectory, ...] = field(repr=False)
    solo: tuple[float, ...]
    order: tuple[str, ...]
    wall_time: float

    @property
    def makespan(self) -> float:
        """s, the last planned arrival."""
        return max(t.arrive for t in self.trajectories)

    @property
    def sum_of_times(self) -> float:
        """s, the sum of planned arrivals."""
        return sum(t.arrive for t in self.trajectories)

    @property
    def lower_bound(self) -> float:
        """s, max over robots of depart + fastest solo drive time: no plan on the
        planner's paths finishes sooner (a robot cannot beat its own fastest
        drive, whatever the others do)."""
        return max(r.depart + s for r, s in zip(self.robots, self.solo))

    @property
    def sum_lower_bound(self) -> float:
        """s, sum over robots of depart + fastest solo drive time."""
        return sum(r.depart + s for r, s in zip(self.robots, self.solo))


def fastest_path(
    planner: Planner,
    robot: FleetRobot,
    timing: Callable[[Path], LegTiming] | None = None,
    start_heading: float | None = None,
) -> Path:
    """The robot's fastest solo path under ``timing``: of the planner's candidate
    geometries (:data:`planner.plan.DRIVE_TIME_CANDIDATES`, the shortest and the
    time objective's), the one ``timing`` drives in the least time (ties: the first).
    With ``start_heading`` (rad, None: any) every candidate leaves the start
    along it (planning from a pose, :mod:`planner.pose`).

    For the default :func:`drive_timing` this is the ``drive-time`` objective's
    answer (the same candidates, the same measure); for :func:`paper_timing`, the
    ``time`` objective's.

    Raises
    ------
    NoPathError : no path for the route; the message names the robot
    """
    timing = timing if timing is not None else drive_timing(planner.scene.speed, planner.scene.robot)
    best: tuple[float, Path] | None = None
    for objective in DRIVE_TIME_CANDIDATES:
        try:
            path = planner.plan(robot.points, labels=robot.route, objective=objective, start_heading=start_heading).path
        except NoPathError as err:
            if best is None:  # the shortest route's search found none: the others search the same floor
                raise NoPathError(f"robot {robot.name!r}: {err}") from None
            continue
        t = timing(path).time
        if best is None or t < best[0]:
            best = (t, path)
    assert best is not None
    return best[1]


def _band(
    scene: Scene, other: Trajectory, at_s: float, half: float, keep: Sequence[Point], params: FleetParams, width: float
) -> list[PolygonObstacle]:
    """Obstacles: ``other``'s path within ``half`` u of ``at_s``, widened to ``width`` u each side,
    minus discs around the points in ``keep`` (so they keep their clearance)."""
    import shapely

    lo, hi = max(0.0, at_s - half), min(other.path.length, at_s + half)
    if hi - lo < 1e-6:
        lo, hi = max(0.0, lo - 1.0), min(other.path.length, hi + 1.0)
    s = np.linspace(lo, hi, max(2, math.ceil((hi - lo) / 2.0) + 1))
    # The buffer's polygon lies inside the exact band (chords of its round parts): widen by the
    # worst chord gap so the band is never thinner than ``width``.
    band = shapely.LineString(path_points(other.path, s)).buffer(
        width + _chord_gap(width) + _SIMPLIFY, quad_segs=_QUAD_SEGS
    )
    for p in keep:
        band = band.difference(shapely.Point(p).buffer(scene.clearance + width + 1.0, quad_segs=4))
    return _obstacles(band, f"fleet band {other.name}")


#: Segments per quarter circle of the band polygons.
_QUAD_SEGS = 4
#: How far (u) the simplified band polygons may lie inside the exact ones (few vertices, small graphs).
_SIMPLIFY = 0.05


def _chord_gap(width: float) -> float:
    """How far (u) inside a circle of radius ``width`` the chords of its ``_QUAD_SEGS`` polygon
    come at most, over the circle's radius: ``width (1 / cos(pi / (4 q)) - 1)``."""
    return width * (1.0 / math.cos(math.pi / (4 * _QUAD_SEGS)) - 1.0)


def _obstacles(region: Any, name: str) -> list[PolygonObstacle]:
    """Shapely ``region`` as polygon obstacles (holes ignored: the bands have none that matter)."""
    import shapely

    out = []
    for k, poly in enumerate(shapely.get_parts(region.simplify(_SIMPLIFY))):
        if poly.is_empty or poly.area < 1e-3 or poly.geom_type != "Polygon":
            continue
        coords = tuple((float(x), float(y)) for x, y in list(poly.exterior.coords)[:-1])
        if len(coords) >= 3:
            out.append(PolygonObstacle(f"{name} {k}", coords))
    return out


def give_way_width(separation: float, v_a: float, v_b: float, dt: float) -> float:
    """Centre distance (u) two robots' paths need so that the certified check passes them at any
    timing: the check's threshold ``separation + (v_a + v_b) dt / 2`` plus :data:`FLEET_LANE_MARGIN`
    (``separation`` the planning separation, ``v`` the speed bounds in u/s, ``dt`` in s).

    This is all the sideways room passing needs: a robot giving way keeps this far from the other's
    path (:func:`_band`), and two robots keeping to their own sides each keep half of it from their
    own paths (:func:`_lane_path`)."""
    return separation + 0.5 * (v_a + v_b) * dt + FLEET_LANE_MARGIN


def _lane_path(
    planner: Planner, robot: FleetRobot, base: Path, shift: float, side: int, timing: Callable[[Path], LegTiming]
) -> Path | None:
    """The robot's fastest path kept at least ``shift`` (u) to one ``side`` of ``base`` (+1 right,
    -1 left, looking along the path) away from its route points, or None when there is no room:
    the other side of ``base``, and a strip ``shift`` wide on this side, become obstacles."""
    import shapely

    scene = planner.scene
    c = scene.clearance
    line = shapely.LineString(path_points(base, np.linspace(0.0, base.length, max(2, math.ceil(base.length) + 1))))
    far = 4.0 * (shift + c)
    away = side  # the side blocked, in shapely's sign: a positive single-sided buffer lies on the left
    region = line.buffer(away * far, single_sided=True, quad_segs=_QUAD_SEGS)
    edge = shift - c  # the region's edge this far on the robot's side of ``base``
    edge += _chord_gap(abs(edge)) + _SIMPLIFY
    if edge > 0:
        region = region.union(line.buffer(-away * edge, single_sided=True, quad_segs=_QUAD_SEGS))
    elif edge < 0:
        region = region.difference(line.buffer(away * -edge, single_sided=True, quad_segs=_QUAD_SEGS))
    for p in robot.points:
        # room to leave the point and turn into the lane: a disc of the lane's width plus an S-bend
        # of two arcs of the least turning radius
        turn = max(scene.min_turn_radius, 1.0)
        region = region.difference(shapely.Point(p).buffer(c + shift + 4.0 * turn, quad_segs=_QUAD_SEGS))
    extra = _obstacles(region, f"fleet lane {robot.name}")
    try:
        alt = Planner(scene.with_changes(obstacles=scene.obstacles + tuple(extra)), planner.params)
        return fastest_path(alt, robot, timing)
    except NoPathError:
        return None


def _plan_one(
    robot: FleetRobot,
    base_path: Path,
    planner: Planner,
    fixed: list[_Fixed],
    trajs: dict[str, Trajectory],
    sep: float,
    timing: Callable[[Path], LegTiming],
    params: FleetParams,
    blockers: dict[str, int],
    cache: dict[Any, Path | None] | None = None,
) -> Trajectory | None:
    """The earliest-arriving trajectory for ``robot`` against ``fixed``, trying
    alternative paths when its base path cannot be made conflict-free (``cache``
    keeps the alternative paths found, by robot and bands, across calls)."""
    cache = cache if cache is not None else {}
    scene = planner.scene
    best: Trajectory | None = None
    path = base_path
    extra: dict[str, list[PolygonObstacle]] = {}  # per other robot: the band around its path
    solo = timing(base_path).time
    horizon = robot.depart + solo
    windows = [params.band / 2.0**k for k in range(max(params.alternatives - 1, 0))] + [math.inf]
    next_window = 0
    for attempt in range(params.alternatives + 1):
        search = _Search(robot, path, timing, fixed, sep, params)
        traj = search.run(max((f.table.shape[0] * params.dt for f in fixed), default=0.0) + horizon)
        for name, n in search.blockers.items():
            blockers[name] = blockers.get(name, 0) + n
        if traj is not None and (best is None or traj.arrive < best.arrive):
            best = traj
        if best is not None and best.arrive <= robot.depart + 1.05 * solo + params.wait_step:
            break
        if attempt == params.alternatives or not search.blockers:
            break
        # Block the other robot's path where this one's express run (no waits) first meets it, and plan
        # around it; the last alternative blocks the whole of the other's path.
        express = Trajectory(robot.name, path, (PlannedLeg(0.0, path.length, robot.depart, timing(path)),))
        hits = [c for c in (first_conflict(express, trajs[f.name], sep, params.dt) for f in fixed) if c is not None]
        if hits:
            hit = min(hits, key=lambda c: c.t)
            other = trajs[hit.b]
            at_s = float(other.progress(np.array([hit.t]))[0])
        else:
            other = trajs[max(search.blockers, key=lambda n: search.blockers[n])]
            at_s = 0.5 * other.path.length
        # Windows of band, band / 2, band / 4, ... u each side, the next tried when one leaves no path
        # (a shorter window fits a passing place a longer one walls in); the last blocks the whole path.
        width = give_way_width(sep, timing(path).v_max, other.v_max, params.dt) - scene.clearance
        found = None
        while found is None and next_window < len(windows):
            half = windows[next_window]
            next_window += 1
            bands = dict(extra)
            bands[other.name] = _band(scene, other, at_s, half, robot.points, params, max(width, 0.5))
            key = (robot.name, tuple(sorted((n, tuple(g)) for n, g in bands.items())))
            if key not in cache:
                obstacles = scene.obstacles + tuple(o for group in bands.values() for o in group)
                try:
                    alt = Planner(scene.with_changes(obstacles=obstacles), planner.params)
                    cache[key] = fastest_path(alt, robot, timing)
                except NoPathError:
                    cache[key] = None
            found = cache[key]
            if found is not None:
                extra = bands
        if found is None:
            break
        path = found
    return best


def plan_fleet(
    scene: Scene,
    robots: Sequence[FleetRobot],
    separation: float,
    *,
    timing: Callable[[Path], LegTiming] | None = None,
    params: FleetParams | None = None,
    planner: Planner | None = None,
) -> FleetPlan:
    """Plan conflict-free trajectories for ``robots`` on ``scene``.

    Parameters
    ----------
    scene : the floor
    robots : the fleet (names unique)
    separation : u, least centre-to-centre distance between any two robots; must
        exceed the robots' diameter ``2 * scene.robot.radius``
    timing : how a leg is driven (default: :func:`drive_timing`, the scene's robot's
        exact time-optimal profile under the scene's law; :func:`paper_timing` for the
        paper's instantaneous speed changes)
    params : :class:`FleetParams`
    planner : a :class:`Planner` for ``scene`` to reuse

    Raises
    ------
    InputFileError : ``separation`` not above ``2 * scene.robot.radius`` (exit code 2)
    NoPathError : a robot's route has no collision-free path on its own; the message names the robot
    FleetNoPlanError : no conflict-free plan was found; names the robots
    """
    wall0 = _time.perf_counter()
    params = params if params is not None else FleetParams()
    timing = timing if timing is not None else drive_timing(scene.speed, scene.robot)
    planner = planner if planner is not None else Planner(scene)
    if len({r.name for r in robots}) != len(robots):
        raise ValueError("plan_fleet: robot names must be unique")
    if not separation > 2.0 * scene.robot.radius:
        raise InputFileError(scene.name, "separation", separation_message(separation, scene.robot.radius))
    sep = params.plan_separation(separation)
    paths = {r.name: fastest_path(planner, r, timing) for r in robots}
    solo = {r.name: timing(paths[r.name]).time for r in robots}
    order = sorted(robots, key=lambda r: -(r.depart + solo[r.name]))

    def done(trajs: dict[str, Trajectory], used: Sequence[FleetRobot]) -> FleetPlan:
        for r in robots:  # an alternative path may drive faster still: the bound stays a bound
            solo[r.name] = min(solo[r.name], timing(trajs[r.name].path).time)
        return FleetPlan(
            scene,
            separation,
            params,
            tuple(robots),
            tuple(trajs[r.name] for r in robots),
            tuple(solo[r.name] for r in robots),
            tuple(r.name for r in used),
            _time.perf_counter() - wall0,
        )

    cache: dict[Any, Path | None] = {}
    trajs, used, failed = _prioritised(order, paths, planner, sep, timing, params, params.restarts, cache)
    if trajs is not None:
        return done(trajs, used)
    assert failed is not None
    trajs, used, failed, nodes, involved = _fallback(
        robots,
        order,
        paths,
        failed,
        planner,
        sep,
        timing,
        params,
        _time.perf_counter() + params.fallback_seconds,
        cache,
    )
    if trajs is not None:
        return done(trajs, used)
    name, blockers = failed
    others = sorted(blockers, key=lambda n: -blockers[n])[:3]
    how = (
        f"by prioritised planning or its fallback search ({nodes} nodes over {', '.join(map(repr, involved))})"
        if nodes
        else "by prioritised planning"
    )
    if others:
        raise FleetNoPlanError(
            f"no conflict-free plan found {how}: robot {name!r} could not reach its goal without meeting "
            + ", ".join(repr(o) for o in others)
            + f" (separation {separation:g}; one may still exist)",
            (name, *others),
        )
    raise FleetNoPlanError(
        f"no conflict-free plan found {how} for robot {name!r} (separation {separation:g}; one may still exist)",
        (name,),
    )


_Failure = tuple[str, dict[str, int]]


def _prioritised(
    order: Sequence[FleetRobot],
    paths: dict[str, Path],
    planner: Planner,
    sep: float,
    timing: Callable[[Path], LegTiming],
    params: FleetParams,
    restarts: int,
    cache: dict[Any, Path | None],
) -> tuple[dict[str, Trajectory] | None, list[FleetRobot], _Failure | None]:
    """Prioritised planning of every robot in ``order`` on its base path ``paths``; a robot
    that finds no trajectory moves to the front and the fleet is planned again, at most
    ``restarts`` times. Returns (trajectories, the order that worked, None) or (None, the
    last order, (the robot that failed, its blockers))."""
    order = list(order)
    last_fail: _Failure | None = None
    seen: set[tuple[str, ...]] = set()
    for _ in range(restarts + 1):
        seen.add(tuple(r.name for r in order))
        trajs: dict[str, Trajectory] = {}
        fixed: list[_Fixed] = []
        failed = None
        for robot in order:
            blockers: dict[str, int] = {}
            traj = _plan_one(robot, paths[robot.name], planner, fixed, trajs, sep, timing, params, blockers, cache)
            if traj is None:
                failed = (robot.name, blockers)
                break
            trajs[robot.name] = traj
            fixed.append(_fixed(traj, params.dt))
        if failed is None:
            return trajs, order, None
        last_fail = failed
        name = failed[0]
        if order[0].name == name:
            break  # it failed first in line: the order cannot help
        order = [r for r in order if r.name == name] + [r for r in order if r.name != name]
        if tuple(r.name for r in order) in seen:
            break  # that order failed already
    return None, order, last_fail


def _fallback(
    robots: Sequence[FleetRobot],
    order: Sequence[FleetRobot],
    paths: dict[str, Path],
    failed: _Failure,
    planner: Planner,
    sep: float,
    timing: Callable[[Path], LegTiming],
    params: FleetParams,
    deadline: float,
    cache: dict[Any, Path | None],
) -> tuple[dict[str, Trajectory] | None, list[FleetRobot], _Failure, int, list[str]]:
    """The fallback when prioritised planning fails: a search over *lanes* and *orders* of the
    robots involved (the robot that failed and the robots it could not get past, growing with
    each failure up to ``params.fallback_robots``).

    A node gives each involved robot a lane (its fastest path, or that path kept
    :func:`give_way_width` / 2 to its right or to its left: two robots meeting head-on that
    keep to their own sides pass ``give_way_width`` apart) and puts them first in a given order;
    it is evaluated by prioritised planning (the other robots after them). Up to three robots,
    every lane assignment and every order is tried (fewest lanes changed first, after the
    uniform ones: all right, all left); more robots, the uniform assignments with priority
    restarts. At most ``params.fallback_nodes`` nodes, until ``deadline`` (perf_counter s).

    Returns (trajectories or None, order, the last failure, nodes tried, the involved robots).
    """
    by_name = {r.name: r for r in robots}
    v_top = max((timing(p).v_max for p in paths.values()), default=0.0)
    shift = 0.5 * give_way_width(sep, v_top, v_top, params.dt)
    lanes: dict[tuple[str, int], Path | None] = {}

    def lane(name: str, side: int) -> Path | None:
        if side == 0:
            return paths[name]
        if (name, side) not in lanes:
            lanes[(name, side)] = _lane_path(planner, by_name[name], paths[name], shift, side, timing)
        return lanes[(name, side)]

    import shapely

    lines = {
        n: shapely.LineString(path_points(p, np.linspace(0.0, p.length, max(2, math.ceil(p.length / 2.0) + 1))))
        for n, p in paths.items()
    }
    reach = 2.0 * shift

    def grow(involved: list[str], fail: _Failure) -> bool:
        """Add the robot that failed, the robots it could not get past, then the robots whose paths
        share a stretch with theirs (closer than the width two lanes need)."""
        name, blockers = fail
        first = [name, *sorted(blockers, key=lambda n: -blockers[n])]
        near = sorted(
            (n for n in paths if n not in first and any(lines[n].distance(lines[m]) < reach for m in first)),
            key=lambda n: min(lines[n].distance(lines[m]) for m in first),
        )
        new = [n for n in first + near if n not in involved]
        room = params.fallback_robots - len(involved)
        involved.extend(new[: max(room, 0)])
        return bool(new[: max(room, 0)])

    def candidates(involved: list[str]):
        k = len(involved)
        uniform = [(1,) * k, (-1,) * k]
        if k > 3:
            for sides in uniform:
                yield sides, tuple(involved), params.restarts
            return
        rest = sorted(
            (sides for sides in itertools.product((0, 1, -1), repeat=k) if sides not in uniform),
            key=lambda sides: sum(x != 0 for x in sides),
        )
        for sides in uniform + rest:
            for perm in itertools.permutations(involved):
                yield sides, perm, 0

    involved: list[str] = []
    grow(involved, failed)
    tried: set[tuple[tuple[str, int], ...]] = set()
    nodes = 0
    last = failed
    while nodes < params.fallback_nodes and _time.perf_counter() < deadline:
        grew = False
        for sides, perm, restarts in candidates(involved):
            if nodes >= params.fallback_nodes or _time.perf_counter() >= deadline:
                break
            assign = dict(zip(involved, sides))
            key = tuple((n, assign[n]) for n in perm) + (("", restarts),)
            if key in tried:
                continue
            tried.add(key)
            base = {n: lane(n, assign.get(n, 0)) for n in paths}
            if any(p is None for p in base.values()):
                continue  # no room for that lane
            nodes += 1
            first = [by_name[n] for n in perm]
            node_order = first + [r for r in order if r.name not in perm]
            node_paths = {n: p for n, p in base.items() if p is not None}
            trajs, used, fail = _prioritised(node_order, node_paths, planner, sep, timing, params, restarts, cache)
            if trajs is not None:
                return trajs, used, last, nodes, involved
            assert fail is not None
            last = fail
            if grow(involved, fail):
                grew = True
                break
        if not grew:
            break
    return None, list(order), last, nodes, involved


# ----------------------------------------------------------------------------
# Execution order: the action-dependency rule
# ----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Dependency:
    """Robot ``robot`` may not pass arc length ``enter`` (u) of its path until
    robot ``after`` has reached arc length ``left`` (u) of its own."""

    robot: str
    enter: float
    after: str
    left: float


def dependencies(plan: FleetPlan) -> tuple[Dependency, ...]:
    """The plan's order at every shared stretch, as dependencies (see module docstring).

    Each path is cut into cells of ``plan.params.cell`` u; two cells of two
    robots are *shared* when their midpoints are closer than
    ``exec_separation + cell``. For each shared pair the robot the plan has
    leaving its cell first must have left it before the other enters its own.
    Per pair of robots and entering cell, only the furthest ``left`` is kept.
    """
    from scipy.spatial import cKDTree

    c = plan.params.cell
    reach = plan.params.exec_separation(plan.separation) + c
    cells = []
    for traj in plan.trajectories:
        n = max(1, math.ceil(traj.path.length / c))
        edges = np.linspace(0.0, traj.path.length, n + 1)
        mids = path_points(traj.path, 0.5 * (edges[:-1] + edges[1:]))
        t_edge = traj.time_at(edges)
        enter = t_edge[:-1].copy()
        leave = t_edge[1:].copy()
        enter[0] = -math.inf  # parked at the start from the beginning
        leave[-1] = math.inf  # and at the goal for ever
        cells.append((edges, cKDTree(mids), enter, leave))
    out: list[Dependency] = []
    names = [t.name for t in plan.trajectories]
    for i in range(len(cells)):
        for j in range(i + 1, len(cells)):
            ei, ti, en_i, lv_i = cells[i]
            ej, tj, en_j, lv_j = cells[j]
            pairs = ti.query_ball_tree(tj, reach)
            need_j: dict[int, float] = {}  # i's entering cell -> j's s it must wait for
            need_i: dict[int, float] = {}
            for a, bs in enumerate(pairs):
                for b in bs:
                    if lv_i[a] <= en_j[b]:
                        need_i[b] = max(need_i.get(b, 0.0), ei[a + 1])
                    elif lv_j[b] <= en_i[a]:
                        need_j[a] = max(need_j.get(a, 0.0), ej[b + 1])
                    else:
                        raise ValueError(
                            f"internal error: robots {names[i]!r} and {names[j]!r} share a stretch at the same time"
                        )
            out.extend(_pareto(names[i], ei, need_j, names[j]))
            out.extend(_pareto(names[j], ej, need_i, names[i]))
    return tuple(out)


def _pareto(robot: str, edges: np.ndarray, need: dict[int, float], after: str) -> list[Dependency]:
    """Dependencies of ``robot`` on ``after``, keeping only those that ask for more than an earlier one."""
    out = []
    top = -math.inf
    for a in sorted(need):
        if need[a] > top:
            top = need[a]
            out.append(Dependency(robot, float(edges[a]), after, float(need[a])))
    return out
