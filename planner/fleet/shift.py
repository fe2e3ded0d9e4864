"""A shift: transport tasks released over time, assigned and planned as they come.

:func:`plan_shift` is an *online* planner run as a discrete-event loop in plan
time. A task is known only from its release, a breakdown only from its start.
Events: a release, a robot becoming free (the end of its dwell at a drop), a
breakdown starting or ending, and retries of what could not be planned yet.

* **Assignment.** At each event the *idle* robots (parked at their dock, or
  driving back to it: then from the next point where they are at rest, or from
  the dock, whichever the estimate prefers) are matched to the open tasks by
  estimated arrival time at the pickup: when the robot is free plus the drive
  time of a straight line as long as the shortest way round the obstacles
  grown by the clearance (:class:`PathLengths`, a visibility graph; planning a
  line–arc path for every pair cost 274 of 370 s on bench/shift.py's floor).
  ``assign="hungarian"`` minimises the sum of those arrival times over the
  matching (:func:`hungarian_assignment`); ``"greedy"`` takes the earliest
  pair, then the earliest of the rest (:func:`greedy_assignment`). Each pair
  is then planned for real (below), earliest estimate first; a pair that
  cannot be planned now is retried at the next event. Hungarian is the
  default: where the rules differ at all (tasks released in batches; with one
  release per event both pick the same pair), it gave a 7 % lower mean flow
  time at the same makespan (bench/shift.py ``--wave``).
* **Rolling planning.** A robot's *commitment* is its list of trips; it always
  ends with a trip to its dock, so every committed plan leaves its robot
  parked at its dock for ever after its last trip, and a trajectory planned
  against the others' commitments stays sound whatever is planned later. A
  task's trips (to the pickup, dwell, to the drop, dwell, back to the dock)
  are each planned by the fleet's safe-interval search
  (:func:`planner.fleet.sipp.search_path`) along the fastest solo path, against
  every other robot's whole commitment, starting where and when the robot's
  commitment leaves it free (on the ``dt`` grid). A trip ending at a pickup or
  drop needs that point free only for the dwell (``goal_hold``; the next trip's
  search checks the stay after it); the trip to the dock needs it for ever. If
  that chain cannot be planned it is planned again with every stay for ever.
  A task whose pickup is where the robot stands is a trip of length 0 (its
  stay checked against the others).
* **Headings** (``join_headings=True``; off by default until it completes
  bench/shift.py's shifts). The robot cannot turn on the spot, so every trip after a
  robot's first leaves along the heading it arrived in (:func:`arrival_heading`,
  the end tangent of the path before it: after a dwell, a stay, a cut at a rest
  point or a brake, or at the dock it came back to): its path is planned from
  that pose (``start_heading``, :mod:`planner.pose`) and ends in whatever
  heading it ends in (the goal heading is free). A robot's first trip leaves
  its dock in any heading: the docks have none (:mod:`planner.warehouse`
  gives points only), and the simulation sets the body on the first path's
  heading. A free end heading may leave the robot facing a wall or a rack
  with no forward way out (a dock 10 u from a wall, turn radius 12): when
  the next trip of the chain has no path from that pose, the trip before is
  planned again as the part up to its goal of the fastest path through the
  goal on to the next trip's goal (``extra["lookaheads"]`` counts them;
  ``extra["dead_ends"]``, trips with no path even so, is 0 in every test and
  bench case). The trip to the dock, whose next trip is not known yet, is
  always planned that way, on to the point it left from, so that the robot
  parks facing a way out. Paths are cached by the exact ``(from, heading,
  to, towards)``; the heading is not rounded (a rounded one would give a path
  that does not start along the robot), so a path is reused exactly where
  the path before it is: the same dock-to-pickup path is followed by the same
  pickup-to-drop one.
  No window is used: the others' commitments reach at most one task ahead, so
  each search spans a minute or two of plan time (p99 about 0.1 s on
  bench/shift.py's floor); RHCR's windowing bounds searches that span a whole
  horizon, which these do not.
* **Breakdowns.** At ``at`` the robot brakes on its path at each segment's
  acceleration bound (:func:`planner.profile.segment_limits`, the bound its
  drive profile brakes at, so it stops no later than the end of the leg it is
  on: at most ``v^2 / (2 a)`` past where it was at ``at`` and within ``v / a``
  s; :func:`brake_leg`) and stays there until ``at + duration``. A task whose
  pickup it had not reached goes back to the open tasks and another robot may
  take it at once (``reassign=True``, the default: on bench/shift.py's shift,
  a robot broken mid-drive to a pickup for 120 s, the longest flow time was
  137.6 s against 192.2 s when the robot keeps the task, for a mean 0.4 s
  higher, 83.5 s against 83.1 s; broken while waiting at a stop, the mean was
  81.3 s against 85.1 s); a
  task it reached or loaded it finishes after the repair (a dwell it was in is
  done again in full). Its trips after the repair are planned at ``at``.
  Every other robot whose commitment now conflicts with a changed one is
  re-planned from its next rest point at or after ``at`` (the end of the leg
  it is on, where it waits, or after its dwell), or, when even the leg to that
  point conflicts, it brakes at ``at`` too; this repeats until no pair
  conflicts (``extra["unresolved"]`` counts pairs left, 0 in every test and
  bench case).
* **Certification.** :func:`shift_conflict` checks two commitments as
  :func:`~planner.fleet.sipp.first_conflict` checks two trajectories, counting
  a robot's speed only where it moves within ``dt`` of a sample, as the search
  counts a wait at a stop (first_conflict counts both top speeds always, so it
  may flag a robot waiting ``separation + v dt / 2`` from a passing one, which
  the search rightly allowed).
* ``until``: the loop stops there; tasks not dropped by then have
  ``dropped=None`` (their trips stay in the plan as committed).
* **Not done**: no re-planning of committed trips to improve them (only
  breakdowns change them), no alternative paths (bands) when a trip waits
  long (the fleet's ``_plan_one`` does this for one-shot fleets), no
  pre-planning of a floor's paths (pass ``paths=`` to reuse them).

Units: u, s.
"""

from __future__ import annotations

import heapq
import math
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import InputFileError, NoPathError
from ..geometry import Arc, Line, Path, Point
from ..plan import Planner
from ..profile import segment_limits
from ..scene import Scene
from .sipp import (
    Conflict,
    FleetParams,
    FleetRobot,
    LegTiming,
    PlannedLeg,
    Trajectory,
    drive_timing,
    fastest_path,
    fixed_motion,
    search_path,
    separation_message,
    sub_path,
)
from .tasks import Breakdown, ShiftPlan, ShiftRobot, Task, TaskRecord, Trip

__all__ = [
    "ASSIGN_RULES",
    "PathLengths",
    "arrival_heading",
    "brake_leg",
    "end_heading",
    "first_pass",
    "greedy_assignment",
    "hungarian_assignment",
    "plan_shift",
    "shift_conflict",
    "shift_lower_bound",
    "shift_positions",
    "shift_trajectory",
]

#: A key of the shift's path cache: (from u, start heading rad or None for any, to u, the point
#: u it arrives towards or None; :meth:`_Shift.path`).
PathKey = tuple[Point, float | None, Point, Point | None]

#: The assignment rules of :func:`plan_shift` (the first is the default: see bench/shift.py).
ASSIGN_RULES = ("hungarian", "greedy")

#: u: a trip cut this close to a joint of its route is cut at the joint.
_SLIVER = 1e-6

#: s between retries when a task or a robot's trips could not be planned at an event.
_RETRY = 5.0


# ----------------------------------------------------------------------------
# Headings where trips join
# ----------------------------------------------------------------------------


def end_heading(path: Path) -> float | None:
    """rad, the direction of travel where ``path`` ends: the end tangent of its last segment of
    any length (an arc's tangent is defined however short it is; a line's from its end points);
    None for a path of no length (a stay)."""
    for seg in reversed(path.segments):
        if seg.length > 0.0:
            return seg.end_heading
    return None


def first_pass(path: Path, p: Point, tol: float = 1e-6) -> float | None:
    """u, the arc length where ``path`` first passes within ``tol`` (u) of ``p``, in closed form
    (the foot of ``p`` on each line, its polar angle on each arc); None when it never does."""
    for seg, s0 in zip(path.segments, path.segment_starts):
        if isinstance(seg, Arc):
            a = math.atan2(p[1] - seg.center[1], p[0] - seg.center[0])
            along = ((a - seg.start_angle) * seg.sign) % (2.0 * math.pi)
            if along > abs(seg.sweep) and along > math.pi + 0.5 * abs(seg.sweep):
                along = 0.0  # just before the start: the start is the nearest point
            local = min(along, abs(seg.sweep)) * seg.radius
        else:
            (x0, y0), (x1, y1) = seg.start, seg.end
            n2 = (x1 - x0) ** 2 + (y1 - y0) ** 2
            t = 0.0 if n2 == 0.0 else ((p[0] - x0) * (x1 - x0) + (p[1] - y0) * (y1 - y0)) / n2
            local = min(max(t, 0.0), 1.0) * seg.length
        if math.dist(seg.point_at(local), p) <= tol:
            return s0 + local
    return None


def arrival_heading(trips: Sequence[Trip], default: float | None = None) -> float | None:
    """rad, the heading a robot stands in after ``trips``: the end heading (:func:`end_heading`)
    of the last one that moves it, or ``default`` (its heading at the dock: None, any) when none does.
    The next trip leaves along it (the robot cannot turn on the spot)."""
    for tr in reversed(trips):
        h = end_heading(tr.trajectory.path)
        if h is not None:
            return h
    return default


# ----------------------------------------------------------------------------
# Assignment
# ----------------------------------------------------------------------------


def greedy_assignment(cost: np.ndarray) -> list[tuple[int, int]]:
    """Pairs (row, column): repeatedly the cheapest finite entry of rows and columns not yet used
    (ties: the lowest row, then column). ``cost`` (R, C); inf marks a pair that cannot be made."""
    cost = np.asarray(cost, dtype=float)
    out: list[tuple[int, int]] = []
    if cost.size == 0:
        return out
    c = cost.copy()
    for _ in range(min(c.shape)):
        k = int(np.argmin(c))
        i, j = divmod(k, c.shape[1])
        if not math.isfinite(c[i, j]):
            break
        out.append((i, j))
        c[i, :] = math.inf
        c[:, j] = math.inf
    return out


def hungarian_assignment(cost: np.ndarray) -> list[tuple[int, int]]:
    """Pairs (row, column) of a matching of ``min(R, C)`` pairs with the least total cost
    (:func:`scipy.optimize.linear_sum_assignment`); pairs of infinite cost are left out."""
    from scipy.optimize import linear_sum_assignment

    cost = np.asarray(cost, dtype=float)
    if cost.size == 0:
        return []
    finite = np.isfinite(cost)
    big = (np.abs(cost[finite]).max() + 1.0) * (min(cost.shape) + 1) if finite.any() else 1.0
    rows, cols = linear_sum_assignment(np.where(finite, cost, big))
    return [(int(i), int(j)) for i, j in zip(rows, cols) if finite[i, j]]


# ----------------------------------------------------------------------------
# Positions of a robot's commitment
# ----------------------------------------------------------------------------


def shift_positions(start: Point, trips: Sequence[Trip], t: np.ndarray) -> np.ndarray:
    """Positions (N, 2) in u at times ``t`` (s) of a robot parked at ``start`` that drives
    ``trips`` in order (each trip governs from its departure to the next one's; parked at the
    last trip's end for ever)."""
    t = np.asarray(t, dtype=float)
    out = np.empty((t.size, 2))
    out[:] = start
    if not trips:
        return out
    departs = np.array([tr.trajectory.depart for tr in trips])
    idx = np.searchsorted(departs, t, side="right") - 1
    for i, tr in enumerate(trips):
        mask = idx == i
        if mask.any():
            out[mask] = tr.trajectory.points(t[mask])
    return out


def shift_trajectory(robot: ShiftRobot, trips: Sequence[Trip]) -> Trajectory | None:
    """A robot's whole commitment as one :class:`Trajectory` (None with no trips): the trips'
    paths joined end to end and their legs in order, so that the fleet's tools
    (:func:`~planner.fleet.sipp.first_conflict`, :func:`~planner.fleet.sipp.dependencies`) apply to
    it; parked at its dock before the first trip, and at the last trip's end for ever. Its legs
    are rest to rest, so the joints between trips (where the heading may jump: the robot turns
    on the spot in a dwell) cost nothing in position."""
    if not trips:
        return None
    legs: list[PlannedLeg] = []
    offset = 0.0
    for tr in trips:
        traj = tr.trajectory
        legs.extend(PlannedLeg(g.s0 + offset, g.s1 + offset, g.depart, g.timing) for g in traj.legs)
        offset += traj.path.length
    return Trajectory(robot.name, Path.concat(tr.trajectory.path for tr in trips), tuple(legs))


def _moving(table: np.ndarray) -> np.ndarray:
    """Per sample ``k`` of positions at ``k dt``: whether the robot moves at some instant within
    ``dt`` of it (legs run forward along a path, so a move shows between neighbouring samples)."""
    step = np.any(table[1:] != table[:-1], axis=1)
    out = np.zeros(table.shape[0], dtype=bool)
    out[1:] |= step
    out[:-1] |= step
    return out


def shift_conflict(
    a: ShiftRobot,
    trips_a: Sequence[Trip],
    b: ShiftRobot,
    trips_b: Sequence[Trip],
    separation: float,
    dt: float = 0.1,
    t_from: float = 0.0,
    t_to: float | None = None,
) -> Conflict | None:
    """The first sample (from ``t_from`` to ``t_to``, s) at which two robots' commitments may be
    closer than ``separation`` (u), or None: certified as :func:`~planner.fleet.sipp.first_conflict`
    is, with each robot's speed bound counted only where it moves within ``dt`` of the sample (a
    robot at rest there stays on its point, as the safe-interval search counts a wait at a stop),
    so None proves the centres ``separation`` apart at every instant in the range.
    """
    end = max(_end_time(trips_a), _end_time(trips_b))
    k_from = math.floor(t_from / dt + 1e-9)
    k_to = (math.ceil(end / dt - 1e-9) + 2) if t_to is None else math.ceil(t_to / dt - 1e-9) + 1
    k_to = max(k_to, k_from + 1)
    t = np.arange(k_from - 1, k_to + 2) * dt  # one sample each side: who moves near the ends
    pa, pb = shift_positions(a.point, trips_a, t), shift_positions(b.point, trips_b, t)
    va = _v_max(trips_a) * _moving(pa)
    vb = _v_max(trips_b) * _moving(pb)
    d = np.hypot(pa[:, 0] - pb[:, 0], pa[:, 1] - pb[:, 1])
    bad = np.flatnonzero(d[1:-1] < separation + 0.5 * (va + vb)[1:-1] * dt) + 1
    if not bad.size:
        return None
    k = int(bad[0])
    return Conflict(
        a.name, b.name, float(t[k]), float(d[k]), (float(pa[k, 0]), float(pa[k, 1])), (float(pb[k, 0]), float(pb[k, 1]))
    )


def _v_max(trips: Sequence[Trip]) -> float:
    return max((tr.trajectory.v_max for tr in trips), default=0.0)


def _end_time(trips: Sequence[Trip]) -> float:
    return max((tr.trajectory.arrive for tr in trips), default=0.0)


# ----------------------------------------------------------------------------
# Braking on the path
# ----------------------------------------------------------------------------


def brake_leg(traj: Trajectory, t: float, scene: Scene) -> tuple[Trajectory, float] | None:
    """``traj`` cut at time ``t`` (s): the robot brakes on its path at each segment's acceleration
    bound from its state at ``t`` and stays where it stops. Returns (the cut trajectory, its stop
    time) or None when it is not moving at ``t`` (at rest before a leg, in a wait or after the end).

    The stop is within the leg it is on: the leg's own profile brakes at those bounds or less,
    so braking at them from the same state stops no later along the path.
    """
    for j, leg in enumerate(traj.legs):
        if not (leg.depart < t < leg.arrive):
            continue
        tm = leg.timing
        tau = t - leg.depart
        i = int(np.clip(np.searchsorted(tm.t, tau, side="right") - 1, 0, tm.a.size - 1))
        dtau = tau - tm.t[i]
        v = float(tm.v[i] + tm.a[i] * dtau)
        s = float(tm.s[i] + tm.v[i] * dtau + 0.5 * tm.a[i] * dtau * dtau)
        ts, ss, vs, acc = list(tm.t[: i + 1]) + [tau], list(tm.s[: i + 1]) + [s], list(tm.v[: i + 1]) + [v], []
        acc = list(tm.a[:i])
        acc.append(float(tm.a[i]))
        limits = segment_limits(traj.path, scene.speed, scene.robot)
        starts = traj.path.segment_starts
        s_abs = leg.s0 + s
        k = int(np.clip(np.searchsorted(np.asarray(starts[:-1]), s_abs, side="right") - 1, 0, len(limits) - 1))
        t_cur = tau
        while v > 1e-9:
            a = max(limits[k].accel, 1e-9)
            seg_end = starts[k] + traj.path.segments[k].length
            room = max(seg_end - s_abs, 0.0)
            need = v * v / (2.0 * a)
            if need <= room or k == len(limits) - 1:
                ds = min(need, room) if k == len(limits) - 1 else need
                v1 = math.sqrt(max(v * v - 2.0 * a * ds, 0.0))
                dt = (v - v1) / a
                acc.append(-a)
                t_cur += dt
                s_abs += ds
                ts.append(t_cur)
                ss.append(s_abs - leg.s0)
                vs.append(v1)
                v = 0.0
                break
            v1 = math.sqrt(max(v * v - 2.0 * a * room, 0.0))
            dt = (v - v1) / a
            acc.append(-a)
            t_cur += dt
            s_abs = seg_end
            ts.append(t_cur)
            ss.append(s_abs - leg.s0)
            vs.append(v1)
            v = v1
            k += 1
        s_stop = min(leg.s0 + ss[-1], leg.s1)
        ss[-1] = s_stop - leg.s0
        vs[-1] = 0.0
        timing = LegTiming(np.array(ts), np.array(ss), np.array(vs), np.array(acc), float(max(vs)))
        legs = (*traj.legs[:j], PlannedLeg(leg.s0, s_stop, leg.depart, timing))
        if s_stop <= 1e-9:
            return None
        path = sub_path(traj.path, 0.0, s_stop)
        return Trajectory(traj.name, path, legs), leg.depart + timing.time
    return None


# ----------------------------------------------------------------------------
# Arrival estimates for the assignment
# ----------------------------------------------------------------------------


class PathLengths:
    """Shortest distances (u) on ``scene`` around its obstacles grown by the clearance, ignoring
    the turning radius: a visibility graph over the grown outlines' vertices (Dijkstra between
    them once, then each query joins its two points to the vertices they see).

    No line–arc path is shorter (a path keeps the clearance and is a curve in the free region,
    whose shortest curves run on this graph), so the time to drive that far on a straight line
    (:meth:`drive_estimate`) under-estimates the drive; it is what the assignment ranks by,
    without planning a path for every robot and task.
    """

    def __init__(self, scene: Scene) -> None:
        import shapely
        from scipy.sparse.csgraph import shortest_path

        from ..scene import CircleObstacle

        shapes = []
        for o in scene.obstacles:
            if isinstance(o, CircleObstacle):
                shapes.append(shapely.Point(o.center).buffer(o.radius, quad_segs=4))
            else:
                shapes.append(shapely.Polygon(o.vertices))
        c = scene.clearance
        # nodes on the outline grown by the clearance; what blocks a sight line is a little inside
        # it, so lines along the outline (and the nodes' own) stay visible
        grown = shapely.union_all(shapes).buffer(c, quad_segs=2) if shapes else shapely.Polygon()
        self._block = grown.buffer(-min(0.05 * c, 0.05)) if c > 0 else grown
        shapely.prepare(self._block)
        nodes: list[tuple[float, float]] = []
        for part in shapely.get_parts(grown):
            if part.geom_type != "Polygon":
                continue
            for ring in (part.exterior, *part.interiors):
                nodes.extend((float(x), float(y)) for x, y in list(ring.coords)[:-1])
        self._nodes = np.array(nodes, dtype=float).reshape(-1, 2)
        n = len(self._nodes)
        if n:
            i, j = np.triu_indices(n, 1)
            ok = self._sees(self._nodes[i], self._nodes[j])
            w = np.full((n, n), np.inf)
            d = np.hypot(*(self._nodes[i[ok]] - self._nodes[j[ok]]).T)
            w[i[ok], j[ok]] = d
            w[j[ok], i[ok]] = d
            np.fill_diagonal(w, 0.0)
            self._between = shortest_path(np.where(np.isfinite(w), w, 0.0), method="D", directed=False)
            self._between[~np.isfinite(self._between)] = np.inf
        else:
            self._between = np.zeros((0, 0))
        self._seen: dict[Point, np.ndarray] = {}

    def _sees(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        import shapely

        a, b = np.atleast_2d(a), np.atleast_2d(b)
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        return ~shapely.intersects(self._block, lines)

    def _from(self, p: Point) -> np.ndarray:
        """Distances (u) from ``p`` to each node it sees (inf where it does not)."""
        if p not in self._seen:
            if len(self._nodes):
                ok = self._sees(np.tile(p, (len(self._nodes), 1)), self._nodes)
                self._seen[p] = np.where(ok, np.hypot(*(self._nodes - np.asarray(p)).T), np.inf)
            else:
                self._seen[p] = np.zeros(0)
        return self._seen[p]

    def length(self, p: Point, q: Point) -> float:
        """u, the shortest distance from ``p`` to ``q`` around the grown obstacles (inf: none)."""
        if bool(self._sees(np.asarray(p), np.asarray(q))[0]):
            return math.dist(p, q)
        a, b = self._from(p), self._from(q)
        ia, ib = np.flatnonzero(np.isfinite(a)), np.flatnonzero(np.isfinite(b))
        if not ia.size or not ib.size:
            return math.inf
        return float((a[ia][:, None] + self._between[np.ix_(ia, ib)] + b[ib][None, :]).min())


# ----------------------------------------------------------------------------
# The planner's state
# ----------------------------------------------------------------------------


@dataclass
class _Step:
    """One trip still to plan: ``kind`` to ``point`` for ``task`` (None: the dock)."""

    kind: str
    task: str | None
    point: Point


@dataclass
class _Cut:
    """A robot's commitment cut at a time: the trips kept, where (u) and from when (s) it is
    free, and the trips it still has to drive (in order). It stands in the heading its kept
    trips leave it in (:func:`arrival_heading`; none kept: any, at its dock)."""

    kept: list[Trip]
    point: Point
    t_free: float
    steps: list[_Step]

    @property
    def heading(self) -> float | None:
        return arrival_heading(self.kept)


@dataclass
class _Robot:
    spec: ShiftRobot
    trips: list[Trip] = field(default_factory=list)
    broken_until: float = -math.inf
    pending: _Cut | None = None  # trips that could not be planned yet, from where and when
    version: int = 0

    @property
    def name(self) -> str:
        return self.spec.name


@dataclass
class _Stats:
    searches: int = 0
    hold_fallbacks: int = 0
    failed_chains: int = 0
    breakdown_replans: int = 0
    braked: int = 0
    reopened: int = 0
    retries: int = 0
    unresolved: int = 0
    lookaheads: int = 0  # trips planned again to arrive towards the next point (a dead end)
    dead_ends: int = 0  # trips with no path from the heading the robot stands in
    search_ms: list[float] = field(default_factory=list)


class _Shift:
    """The discrete-event loop's state (see the module docstring)."""

    def __init__(
        self,
        scene: Scene,
        robots: Sequence[ShiftRobot],
        tasks: Sequence[Task],
        separation: float,
        dwell: float,
        params: FleetParams,
        timing: Callable[[Path], LegTiming],
        planner: Planner,
        paths: dict[PathKey, Path] | None = None,
        reassign: bool = True,
        join_headings: bool = False,
    ) -> None:
        self.scene = scene
        self.join = join_headings
        self.reassign = reassign
        self.params = params
        self.timing = timing
        self.planner = planner
        self.dwell = dwell
        self.sep = params.plan_separation(separation)
        self.robots = [_Robot(r) for r in robots]
        self.by_name = {r.name: r for r in self.robots}
        self.tasks = {t.name: t for t in tasks}
        self.labels = {p: n for n, p in scene.points}
        self.paths: dict[PathKey, Path] = paths if paths is not None else {}
        self.path_seconds = 0.0  # wall-clock s spent planning paths
        self._lengths: PathLengths | None = None
        self._line_times: dict[float, float] = {}
        self.record: dict[str, dict[str, Any]] = {
            t.name: {"robot": None, "assigned": None, "picked": None, "dropped": None, "plan_ms": 0.0, "path_ms": 0.0}
            for t in tasks
        }
        self.open: list[str] = []
        self.stats = _Stats()
        self._fixed_cache: dict[tuple[str, int, int], Any] = {}  # fixed_motion tables

    # -- paths -------------------------------------------------------------------

    def label(self, p: Point) -> str:
        return self.labels.get(p, f"{p[0]:.3f},{p[1]:.3f}")

    def path(self, a: Point, b: Point, heading: float | None = None, then: Point | None = None) -> Path:
        """The fastest solo path from ``a`` leaving along ``heading`` (rad; None: any) to ``b``;
        with ``then`` (u), the part up to ``b`` of the fastest path from ``a`` through ``b`` on to
        ``then``, so that it arrives at ``b`` in a heading it can leave in towards ``then`` (the
        bare path, when that route has none). Cached by the exact ``(a, heading, b, then)``: a
        heading is the end heading of the path before, so a path is reused where the one before
        it is."""
        key = (a, heading, b, then)
        if key not in self.paths:
            w0 = _time.perf_counter()
            la, lb = self.label(a), self.label(b)
            found: Path | None = None
            if then is not None and math.dist(b, then) > 1e-9:
                lc = self.label(then)
                me = FleetRobot(f"{la}->{lb}->{lc}", (la, lb, lc), (a, b, then))
                try:
                    route = fastest_path(self.planner, me, self.timing, start_heading=heading)
                except NoPathError:
                    route = None
                s_b = None if route is None else first_pass(route, b)
                if route is not None and s_b is not None:
                    # on a joint, cut there (no sliver of the next segment: the drive profile
                    # of a sliver ending at rest divides by its speeds)
                    cut_at: float = s_b
                    near = min(route.segment_starts, key=lambda x: abs(x - cut_at))
                    cut_at = near if abs(near - cut_at) <= _SLIVER else cut_at
                    if cut_at > _SLIVER:
                        found = sub_path(route, 0.0, cut_at)
            if found is None:
                me = FleetRobot(f"{la}->{lb}", (la, lb), (a, b))
                found = fastest_path(self.planner, me, self.timing, start_heading=heading)
            self.paths[key] = found
            self.path_seconds += _time.perf_counter() - w0
        return self.paths[key]

    def estimate(self, a: Point, b: Point) -> float:
        """s, the assignment's estimate of the drive from ``a`` to ``b``: the timing law on a straight
        line as long as the shortest way round the obstacles (:class:`PathLengths`)."""
        if self._lengths is None:
            self._lengths = PathLengths(self.scene)
        length = self._lengths.length(a, b)
        if not math.isfinite(length):
            return math.inf
        key = round(length, 3)
        if key < 1e-6:
            return 0.0
        if key not in self._line_times:
            self._line_times[key] = self.timing(Path((Line((0.0, 0.0), (key, 0.0)),))).time
        return self._line_times[key]

    def solo(self, a: Point, b: Point) -> float:
        """s, the fastest solo drive from ``a`` to ``b`` (0 when they coincide)."""
        if math.dist(a, b) < 1e-9:
            return 0.0
        return self.timing(self.path(a, b)).time

    # -- the others, as fixed tables --------------------------------------------

    def fixed(self, robot: _Robot, k0: int) -> Any:
        """``robot``'s commitment sampled at ``k dt`` from ``k0`` on (parked after the table)."""
        key = (robot.name, robot.version, k0)
        if key not in self._fixed_cache:
            dt = self.params.dt
            k_end = max(k0, math.ceil(_end_time(robot.trips) / dt - 1e-9) + 1)
            table = shift_positions(robot.spec.point, robot.trips, np.arange(k0, k_end + 1) * dt)
            if len(self._fixed_cache) > 8 * len(self.robots):
                self._fixed_cache.clear()
            self._fixed_cache[key] = fixed_motion(robot.name, table, _v_max(robot.trips))
        return self._fixed_cache[key]

    def conflict(self, a: _Robot, b: _Robot, k_from: int, k_to: int | None = None) -> bool:
        """Whether ``a``'s and ``b``'s commitments may come closer than the planning separation
        at some instant from step ``k_from`` (to ``k_to``), by the certified check."""
        dt = self.params.dt
        found = shift_conflict(
            a.spec, a.trips, b.spec, b.trips, self.sep, dt, k_from * dt, None if k_to is None else k_to * dt
        )
        return found is not None

    # -- planning trips -----------------------------------------------------------

    def plan_trip(
        self,
        robot: _Robot,
        a: Point,
        heading: float | None,
        b: Point,
        t_free: float,
        hold: int | None,
        then: Point | None = None,
    ) -> Trajectory | None:
        """The earliest trajectory from ``a`` (free from ``t_free``, leaving along ``heading``, rad,
        None: any) to ``b`` (arriving so as to leave towards ``then``: :meth:`path`) against every
        other robot's commitment, or None."""
        dt = self.params.dt
        k0 = math.ceil(t_free / dt - 1e-9)
        if math.dist(a, b) < 1e-9:
            return self.stay(robot, a, k0, hold)
        path = self.path(a, b, heading, then)
        w0 = _time.perf_counter()
        fixed = [self.fixed(o, k0) for o in self.robots if o is not robot]
        horizon = max((f.table.shape[0] * dt for f in fixed), default=0.0) + self.timing(path).time
        me = FleetRobot(robot.name, (self.label(a), self.label(b)), (a, b))
        traj = search_path(me, path, self.timing, fixed, self.sep, self.params, horizon, goal_hold=hold)
        self.stats.search_ms.append(1000.0 * (_time.perf_counter() - w0))
        self.stats.searches += 1
        if traj is None:
            return None
        t0 = k0 * dt
        legs = tuple(PlannedLeg(g.s0, g.s1, g.depart + t0, g.timing) for g in traj.legs)
        return Trajectory(robot.name, path, legs)

    def stay(self, robot: _Robot, p: Point, k0: int, hold: int | None) -> Trajectory | None:
        """A trip of length 0 at ``p`` from step ``k0`` (the task's point is where the robot is),
        if ``p`` is clear of every other robot for ``hold`` steps (None: for ever)."""
        dt = self.params.dt
        for o in self.robots:
            if o is robot:
                continue
            f = self.fixed(o, k0)
            table = f.table if hold is None else f.table[: hold + 1]
            d = np.hypot(table[:, 0] - p[0], table[:, 1] - p[1])
            if np.any(d < self.sep + 0.5 * f.v_max * dt):
                return None
        path = Path((Line(p, p),))
        still = LegTiming(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(1), 0.0)
        return Trajectory(robot.name, path, (PlannedLeg(0.0, 0.0, k0 * dt, still),))

    def plan_chain(self, robot: _Robot, cut: _Cut) -> list[Trip] | None:
        """Trips for ``cut.steps`` from ``cut.point`` free at ``cut.t_free``: first with each stay
        at a pickup or drop for its dwell only, then (if that fails) with every stay for ever."""
        hold = math.ceil(self.dwell / self.params.dt - 1e-9) + 1
        steps = cut.steps
        for finite in (True, False):
            trips: list[Trip] = []
            before: list[tuple[int, Point, float, float | None]] = []  # (step, at, t, heading) of each trip
            ahead: set[int] = set()  # steps planned to arrive towards the next step's point
            at, t, heading = cut.point, cut.t_free, cut.heading if self.join else None
            ok = True
            i = 0
            while i < len(steps):
                step = steps[i]
                last = step.kind == "to_dock"
                if last and math.dist(at, step.point) < 1e-9:
                    i += 1
                    continue  # already at the dock
                # to the dock: arrive so as to leave it back towards where the robot came from
                then = at if last and self.join else (steps[i + 1].point if i in ahead and i + 1 < len(steps) else None)
                try:
                    traj = self.plan_trip(robot, at, heading, step.point, t, None if last or not finite else hold, then)
                except NoPathError:
                    if before and before[-1][0] not in ahead:
                        # the trip before arrived in a heading with no way on: plan it again so that
                        # it arrives towards this step's point, and this step again from there
                        j, at, t, heading = before.pop()
                        trips.pop()
                        ahead.add(j)
                        self.stats.lookaheads += 1
                        i = j
                        continue
                    self.stats.dead_ends += 1
                    traj = None
                if traj is None:
                    ok = False
                    break
                until = traj.arrive if last else traj.arrive + self.dwell
                before.append((i, at, t, heading))
                trips.append(Trip(robot.name, step.kind, step.task, traj, until))
                at, t = step.point, until
                heading = arrival_heading(trips[-1:], heading) if self.join else None
                i += 1
            if ok:
                return trips
            if finite:
                self.stats.hold_fallbacks += 1
        self.stats.failed_chains += 1
        return None

    def commit(self, robot: _Robot, trips: list[Trip]) -> None:
        robot.trips = trips
        robot.version += 1
        for tr in trips:
            if tr.task is None or tr.partial:
                continue
            rec = self.record[tr.task]
            rec["robot"] = robot.name
            if tr.kind == "to_pickup":
                rec["picked"] = tr.dwell_until
            elif tr.kind == "to_drop":
                rec["dropped"] = tr.dwell_until

    def settle(self, robot: _Robot, cut: _Cut) -> bool:
        """Plan ``cut``'s steps and commit them after its kept trips; when that fails, commit the
        kept trips alone (parked at the cut point for ever) and keep the steps for a retry."""
        chain = self.plan_chain(robot, cut) if cut.steps else []
        if chain is None:
            self.commit(robot, cut.kept)
            robot.pending = cut
            return False
        self.commit(robot, cut.kept + chain)
        robot.pending = None
        return True

    # -- cutting a commitment -------------------------------------------------------

    def step_of(self, trip: Trip) -> _Step:
        if trip.partial and trip.task is not None:
            task = self.tasks[trip.task]
            goal = task.pickup_point if trip.kind == "to_pickup" else task.drop_point
        elif trip.partial:
            goal = self.by_name[trip.robot].spec.point
        else:
            goal = trip.trajectory.path.end
        return _Step(trip.kind, trip.task, goal)

    def cut(self, robot: _Robot, t: float, hard: bool = False) -> _Cut:
        """``robot``'s commitment cut at ``t``: at its next rest point (the end of the leg it is
        on, where it waits, or where it is parked), or, ``hard``, where it stops braking at ``t``."""
        trips = robot.trips
        for i, tr in enumerate(trips):
            traj = tr.trajectory
            rest = [self.step_of(x) for x in trips[i + 1 :]]
            if t <= traj.depart:
                prev = trips[i - 1].dwell_until if i else 0.0
                return _Cut(list(trips[:i]), traj.path.start, max(t, prev), [self.step_of(tr), *rest])
            if t >= traj.arrive:
                continue
            for j, leg in enumerate(traj.legs):
                if t >= leg.arrive and j + 1 < len(traj.legs) and t <= traj.legs[j + 1].depart:
                    part = Trajectory(traj.name, sub_path(traj.path, 0.0, leg.s1), traj.legs[: j + 1])
                    kept = [*trips[:i], replace(tr, trajectory=part, dwell_until=t, partial=True)]
                    return _Cut(kept, part.path.end, t, [self.step_of(tr), *rest])
                if not (leg.depart < t < leg.arrive):
                    continue
                if hard:
                    braked = brake_leg(traj, t, self.scene)
                    if braked is not None:
                        part, t_stop = braked
                        self.stats.braked += 1
                        kept = [*trips[:i], replace(tr, trajectory=part, dwell_until=t_stop, partial=True)]
                        return _Cut(kept, part.path.end, t_stop, [self.step_of(tr), *rest])
                if j == len(traj.legs) - 1:
                    return _Cut(list(trips[: i + 1]), traj.path.end, tr.dwell_until, rest)
                part = Trajectory(traj.name, sub_path(traj.path, 0.0, leg.s1), traj.legs[: j + 1])
                kept = [*trips[:i], replace(tr, trajectory=part, dwell_until=leg.arrive, partial=True)]
                return _Cut(kept, part.path.end, leg.arrive, [self.step_of(tr), *rest])
        end = trips[-1].trajectory.path.end if trips else robot.spec.point
        return _Cut(list(trips), end, max(t, trips[-1].dwell_until if trips else 0.0), [])

    # -- assignment -------------------------------------------------------------

    def idle(self, t: float) -> list[tuple[_Robot, list[_Cut]]]:
        """Robots free for a task at ``t`` with where they may start it: parked at the dock, or
        driving there (then from the next point where it is at rest, or from the dock)."""
        out = []
        for r in self.robots:
            if r.pending is not None or r.broken_until > t:
                continue
            cut = self.cut(r, t)
            if all(s.kind == "to_dock" for s in cut.steps) and not (
                cut.kept and cut.kept[-1].kind != "to_dock" and cut.kept[-1].dwell_until > t
            ):
                options = [replace(cut, steps=[])]
                if cut.steps and r.trips:
                    home = r.trips[-1]
                    options.append(_Cut(list(r.trips), r.spec.point, max(t, home.dwell_until), []))
                out.append((r, options))
        return out

    def assign(self, t: float, rule: str) -> int:
        """Match idle robots to open tasks at ``t`` and plan them; returns how many were committed."""
        if not self.open:
            return 0
        idle = self.idle(t)
        if not idle:
            return 0
        tasks = [self.tasks[n] for n in self.open]
        w0 = _time.perf_counter()
        est = [
            [[c.t_free + self.estimate(c.point, task.pickup_point) for c in options] for task in tasks]
            for _, options in idle
        ]
        cost = np.array([[min(row) for row in per_robot] for per_robot in est])
        pairs = hungarian_assignment(cost) if rule == "hungarian" else greedy_assignment(cost)
        share = 1000.0 * (_time.perf_counter() - w0) / max(len(pairs), 1)
        done = 0
        for i, j in sorted(pairs, key=lambda ij: cost[ij[0], ij[1]]):
            robot, options = idle[i]
            cut = replace(options[int(np.argmin(est[i][j]))])
            task = tasks[j]
            w0 = _time.perf_counter()
            p0 = self.path_seconds
            cut.steps = [
                _Step("to_pickup", task.name, task.pickup_point),
                _Step("to_drop", task.name, task.drop_point),
                _Step("to_dock", None, robot.spec.point),
            ]
            chain = self.plan_chain(robot, cut)
            self.record[task.name]["plan_ms"] += share + 1000.0 * (_time.perf_counter() - w0)
            self.record[task.name]["path_ms"] += 1000.0 * (self.path_seconds - p0)
            if chain is None:
                continue
            self.commit(robot, cut.kept + chain)
            self.record[task.name]["assigned"] = t
            self.open.remove(task.name)
            done += 1
        return done

    def free_times(self, robot: _Robot) -> list[float]:
        """When ``robot`` becomes free: the end of its last drop's dwell."""
        return [tr.dwell_until for tr in robot.trips if tr.kind == "to_drop" and not tr.partial][-1:]

    # -- breakdowns --------------------------------------------------------------

    def breakdown(self, b: Breakdown) -> list[_Robot]:
        """Apply ``b`` at ``b.at``: the robot brakes and waits for the repair; its trips after the
        repair are planned; every robot then in conflict is re-planned. Returns the robots changed."""
        x = self.by_name[b.robot]
        at, repair = b.at, b.at + b.duration
        x.broken_until = repair
        cut = self.cut(x, at, hard=True)
        if x.pending is not None:  # already stranded: it stays where it is
            cut = replace(x.pending, t_free=max(x.pending.t_free, repair))
        steps = cut.steps
        if self.reassign and steps and steps[0].kind == "to_pickup" and steps[0].task is not None:
            # not loaded yet: the task goes back to the open ones (another robot may take it)
            name = steps[0].task
            self.open.append(name)
            self.record[name].update(robot=None, assigned=None, picked=None, dropped=None)
            self.stats.reopened += 1
            steps = [s for s in steps if s.task != name]
        kept = list(cut.kept)
        t_free = max(cut.t_free, repair)
        if kept and kept[-1].kind in ("to_pickup", "to_drop") and not kept[-1].partial and kept[-1].dwell_until > at:
            # broken in a dwell: the dwell is done again in full after the repair
            t_free = repair + self.dwell
            kept[-1] = replace(kept[-1], dwell_until=t_free)
        new = _Cut(kept, cut.point, t_free, steps)
        if not steps and not kept:
            return []
        if not steps and kept == x.trips:
            return []  # parked (at its dock, its work done): nothing changes
        self.settle(x, new)
        return self.cascade(x, at)

    def cascade(self, first: _Robot, at: float) -> list[_Robot]:
        """Re-plan every robot whose commitment conflicts with a changed one, from its next rest
        point at or after ``at`` (braking at ``at`` when even the leg to it conflicts)."""
        dt = self.params.dt
        k_at = math.floor(at / dt)
        changed = [first]
        touched = [first]
        budget = 4 * len(self.robots)
        while changed and budget > 0:
            r = changed.pop(0)
            for y in self.robots:
                if y is r or y is first or not self.conflict(y, r, k_at):
                    continue
                budget -= 1
                self.stats.breakdown_replans += 1
                old = y.trips
                soft = self.cut(y, at)
                y.trips, y.version = soft.kept, y.version + 1
                k_to = math.ceil(soft.t_free / dt - 1e-9) + 1
                clash = any(o is not y and self.conflict(y, o, k_at, k_to) for o in self.robots)
                y.trips, y.version = old, y.version + 1
                cut = self.cut(y, at, hard=True) if clash else soft
                self.settle(y, cut)
                changed.append(y)
                if y not in touched:
                    touched.append(y)
        for i, y in enumerate(self.robots):  # what the budget or a stranded robot left in conflict
            for z in self.robots[i + 1 :]:
                if self.conflict(y, z, k_at):
                    self.stats.unresolved += 1
        return touched

    def retry_pending(self) -> list[_Robot]:
        out = []
        for r in self.robots:
            if r.pending is not None:
                self.stats.retries += 1
                if self.settle(r, r.pending):
                    out.append(r)
        return out


# ----------------------------------------------------------------------------
# The shift
# ----------------------------------------------------------------------------


def shift_lower_bound(solo: Sequence[float], releases: Sequence[float], dwell: float, robots: int) -> float:
    """s, the makespan bound: the larger of ``max(release + solo + 2 dwell)`` over tasks and the
    total work ``sum(solo + 2 dwell)`` divided by ``robots`` (``solo``: each task's fastest solo
    drive time from its pickup to its drop, s). 0 with no tasks."""
    if not solo:
        return 0.0
    latest = max(r + s + 2.0 * dwell for r, s in zip(releases, solo))
    work = sum(s + 2.0 * dwell for s in solo)
    return max(latest, work / max(robots, 1))


def _percentile(values: Sequence[float], q: float) -> float | None:
    return float(np.percentile(np.asarray(values), q)) if len(values) else None


def plan_shift(
    scene: Scene,
    robots: Sequence[ShiftRobot],
    tasks: Sequence[Task],
    separation: float,
    *,
    dwell: float,
    breakdowns: Sequence[Breakdown] = (),
    until: float = math.inf,
    assign: str = "hungarian",
    params: FleetParams | None = None,
    timing: Callable[[Path], LegTiming] | None = None,
    planner: Planner | None = None,
    progress: Callable[[int, int], None] | None = None,
    paths: dict[PathKey, Path] | None = None,
    reassign: bool = True,
    join_headings: bool = False,
) -> ShiftPlan:
    """Plan a shift online: tasks assigned at their release or when a robot becomes free, each
    robot's trips planned against the others' commitments, breakdowns gone round.

    Parameters
    ----------
    scene : the floor
    robots : the shift's robots, each parked at its dock at time 0 (names unique; docks at
        least ``separation`` apart)
    tasks : the transport orders (names unique); each is used only from its ``release``
    separation : u, least centre-to-centre distance; must exceed ``2 * scene.robot.radius``
    dwell : s parked at each pickup and each drop
    breakdowns : each known only from its ``at``: the robot brakes on its path and stays for
        ``duration`` s (module docstring)
    until : s, the plan's end: events after it are not handled, and tasks not dropped by then
        have ``dropped=None``
    assign : ``"hungarian"`` (least total estimated arrival at the pickups) or ``"greedy"``
        (:data:`ASSIGN_RULES`; bench/shift.py compares them)
    params, timing, planner : as for :func:`planner.fleet.plan_fleet`
    progress : called with (tasks dropped, tasks) after each event
    paths : a cache of fastest solo paths by (from point u, start heading rad or None for any,
        to point u), filled as paths are planned; pass the same dict to plans of the same floor
        to plan each path once
    join_headings : every trip after a robot's first leaves along the heading the trip before
        arrived in (module docstring, "Headings"); False (the default for now): each trip's path
        has a free start heading and the simulation turns on the spot where they join (with
        True, on tests/test_shift_plan.py's breakdown cases chains fail and robots are stranded,
        and on scenes/warehouse-3x5.fleet.toml 57 of 60 tasks are done: see the branch report)
    reassign : a broken robot's task it has not reached the pickup of goes back to the open tasks
        (True, the default: bench/shift.py measures both) or waits for the repair (False)

    Returns
    -------
    ShiftPlan : ``extra`` holds ``assign``, ``window`` (None: the whole commitments are searched),
        ``searches``, ``search_ms`` / ``plan_ms`` {p50, p99}, ``breakdown_replans``,
        ``braked``, ``reopened``, ``hold_fallbacks``, ``failed_chains``, ``unresolved``

    Raises
    ------
    InputFileError : ``separation`` not above ``2 * scene.robot.radius`` (exit code 2)
    ValueError : duplicate names, an unknown assignment rule, a negative dwell, a breakdown of an
        unknown robot
    NoPathError : a pickup or drop that no path reaches
    """
    wall0 = _time.perf_counter()
    params = params if params is not None else FleetParams()
    timing = timing if timing is not None else drive_timing(scene.speed, scene.robot)
    planner = planner if planner is not None else Planner(scene)
    if assign not in ASSIGN_RULES:
        raise ValueError(f"plan_shift: unknown assignment rule {assign!r} (choose from {', '.join(ASSIGN_RULES)})")
    if len({r.name for r in robots}) != len(robots) or len({t.name for t in tasks}) != len(tasks):
        raise ValueError("plan_shift: robot names and task names must be unique")
    if not (math.isfinite(dwell) and dwell >= 0):
        raise ValueError(f"plan_shift: dwell must be finite and >= 0, got {dwell}")
    if not separation > 2.0 * scene.robot.radius:
        raise InputFileError(scene.name, "separation", separation_message(separation, scene.robot.radius))
    names = {r.name for r in robots}
    for b in breakdowns:
        if b.robot not in names:
            raise ValueError(f"plan_shift: breakdown of unknown robot {b.robot!r}")
    state = _Shift(scene, robots, tasks, separation, dwell, params, timing, planner, paths, reassign, join_headings)
    try:
        solo = [state.solo(t.pickup_point, t.drop_point) for t in tasks]
    except NoPathError as err:
        raise NoPathError(f"a task's pickup-to-drop route: {err}") from None
    bound = shift_lower_bound(solo, [t.release for t in tasks], dwell, len(robots))
    if robots:  # the estimate's graph, once per shift (not in the first task's planning time)
        state.estimate(robots[0].point, robots[0].point)

    events: list[tuple[float, int, int, str, Any]] = []
    seq = 0

    def push(t: float, prio: int, kind: str, data: Any = None) -> None:
        nonlocal seq
        heapq.heappush(events, (t, prio, seq, kind, data))
        seq += 1

    for b in breakdowns:
        push(b.at, 0, "breakdown", b)
        push(b.at + b.duration, 2, "repair", b)
    for t in tasks:
        push(t.release, 1, "release", t.name)
    idle_retries = 0
    while events:
        now = events[0][0]
        if now > until:
            break
        kinds = []
        while events and events[0][0] <= now:
            _, _, _, kind, data = heapq.heappop(events)
            kinds.append(kind)
            if kind == "breakdown":
                for r in state.breakdown(data):
                    for f in state.free_times(r):
                        push(f, 3, "free")
            elif kind == "release":
                state.open.append(data)
        settled = state.retry_pending()
        for r in settled:
            for f in state.free_times(r):
                push(f, 3, "free")
        before = {r.name: r.version for r in state.robots}
        n = state.assign(now, assign)
        for r in state.robots:
            if r.version != before[r.name]:
                for f in state.free_times(r):
                    push(f, 3, "free")
        if progress is not None:
            progress(sum(rec["dropped"] is not None for rec in state.record.values()), len(tasks))
        stuck = state.open or any(r.pending is not None for r in state.robots)
        if n or settled or any(k != "retry" for k in kinds):
            idle_retries = 0
        else:
            idle_retries += 1
        if stuck and idle_retries < 100 and not any(e[3] == "retry" for e in events):
            push(now + _RETRY, 4, "retry")

    def cap(x: float | None) -> float | None:
        return x if x is not None and x <= until else None

    records = []
    for t in tasks:
        rec = state.record[t.name]
        records.append(
            TaskRecord(
                t.name,
                rec["robot"],
                t.release,
                cap(rec["assigned"]),
                cap(rec["picked"]),
                cap(rec["dropped"]),
                rec["plan_ms"],
                rec["path_ms"],
            )
        )
    plan_ms = [r.plan_ms for r in records if r.assigned is not None]
    search_only = [r.plan_ms - r.path_ms for r in records if r.assigned is not None]
    st = state.stats
    extra = {
        "assign": assign,
        "reassign": reassign,
        "window": None,
        "searches": st.searches,
        "search_ms": {"p50": _percentile(st.search_ms, 50), "p99": _percentile(st.search_ms, 99)},
        "plan_ms": {"p50": _percentile(plan_ms, 50), "p99": _percentile(plan_ms, 99)},
        "plan_ms_without_paths": {"p50": _percentile(search_only, 50), "p99": _percentile(search_only, 99)},
        "path_s": state.path_seconds,
        "breakdown_replans": st.breakdown_replans,
        "braked": st.braked,
        "reopened": st.reopened,
        "hold_fallbacks": st.hold_fallbacks,
        "failed_chains": st.failed_chains,
        "retries": st.retries,
        "unresolved": st.unresolved,
        "lookaheads": st.lookaheads,
        "dead_ends": st.dead_ends,
        "stranded": [r.name for r in state.robots if r.pending is not None],
    }
    return ShiftPlan(
        scene,
        separation,
        params,
        dwell,
        tuple(robots),
        tuple(tuple(r.trips) for r in state.robots),
        tuple(records),
        tuple(breakdowns),
        until,
        bound,
        _time.perf_counter() - wall0,
        extra,
    )
