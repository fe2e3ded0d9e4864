"""A shift driven in one pymunk world: every robot drives its trips in turn, dwells, breaks down.

A :class:`~planner.fleet.tasks.ShiftPlan` gives each robot its trips in time
order (to a pickup, to a drop, to its dock). :func:`simulate_shift` drives them
in the world of :mod:`sim.fleet` (the same bodies, pure pursuit, monitors,
contact counting, separation measure and skip-ahead, :func:`sim.fleet.drive_loop`):

* **Trips in turn.** A robot leaves on a trip no earlier than the trip's
  planned departure. When the controller says it has arrived it parks for its
  *dwell*: until ``max(arrival + service, trip.dwell_until)`` (s), where the
  service is ``plan.dwell`` at a pickup or a drop and 0 at the dock. The end of
  that dwell is the task's executed ``picked`` (or ``dropped``) time. The
  robot cannot turn on the spot, and a plan of
  :func:`~planner.fleet.shift.plan_shift` with ``join_headings=True`` never
  asks it to: every trip after a robot's first leaves along the heading the
  trip before arrived in. A plan without it (the default for now), or built
  otherwise (by hand, trips planned alone: tests/shift_cases.py), may have a trip start more than :data:`TURN_TOL` off the robot's heading;
  such a trip begins with a turn on the spot (wheels opposite, within their
  speed and acceleration), counted in ``ShiftRobotResult.turns_on_spot``.
* **The plan's order across trips** (the action-dependency rule of
  :mod:`sim.fleet`): a robot's trips are one path in *shift arc length* ``S``
  (its trips' lengths added up), cut into cells of ``plan.params.cell``. A
  cell is occupied from the first time the robot reaches its start to the first
  time it reaches its end; a robot dwelling at a trip's end is in the next
  trip's first cell (from its arrival to when it leaves that cell), the first
  trip's first cell from the start and the last trip's last cell for ever. For
  two cells of two robots closer than ``exec_separation + cell`` the one the
  plan has leaving first must have left before the other enters (a robot may not
  pass ``S = enter`` until the other has reached ``S = left``).

  *Cost and pruning.* All pairs over a shift grow with the square of its
  trips. They are found lazily instead: when robot ``j`` sets out on trip ``k``
  (and at the start, for the first), the dependencies of the cells it enters on
  that trip (its first cell excepted, plus the first cell of trip ``k + 1``,
  where it dwells at the trip's end) are computed against the cells of the other
  robots that (a) they have not left yet and (b) the plan has them leave no later
  than the last of those entries. This is sound: a dependency on a cell the
  other robot has already left is met for ever (arc length only grows); one on a
  cell the plan has it leave after ``j`` enters is the other robot's to keep,
  found when *it* sets out on that trip, when ``j``'s cells are still ahead and
  so among its candidates; and the first cell of a trip is computed with the
  trip before, before the robot can reach it. A dependency between two cells
  that are planned at overlapping times (a plan that is not conflict-free) is
  an error. The candidates span the trip's own time plus how far the others
  lag the plan, not the shift.
* **Breakdowns.** Robot ``b`` of a :class:`~planner.fleet.tasks.Breakdown`
  ``(b, at, duration)`` is held from ``at`` (physics time, s): its wheels brake
  to rest at their acceleration limit and it stands until ``at + duration``,
  wherever it is (mid-trip, dwelling or turning), then goes on with its trips
  (re-planned around the breakdown by the plan). The gates cannot deadlock on
  it: every dependency waits for a cell the plan has left *earlier*, so a chain
  of waits runs back in planned time and ends at a robot that is moving, parked
  by a finite clock time or broken down for a finite time.
* **Skip-ahead.** While every robot is at rest and held (dwelling, waiting
  for a departure, broken down, behind a gate, or done), the clock jumps to the
  next time one of them may be released (:func:`sim.fleet.drive_loop`). A
  robot parked at rest logs no monitor rows (nothing it does can be judged) and
  its trace a row every ``parked_stride`` controller ticks (a moving one every
  ``trace_stride``).

The run ends when every robot has driven its trips, at ``plan.until`` (the
shift's end; tasks not dropped by then are left undone) or at the time limit.

Units: u, s, u/s.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arcpath.controllers.params import PursuitParams
from arcpath.planner.fleet import Trajectory, path_points
from arcpath.planner.fleet.tasks import Breakdown, ShiftPlan, Trip
from arcpath.planner.tolerances import GEOMETRY_TOL

from .fleet import REST_SPEED, FleetBody, FleetWorld, check_monitors, drive_loop, gate_limit, pursue, run_params
from .params import RobotParams, SimParams
from .types import Event

__all__ = [
    "MILESTONE_KINDS",
    "TURN_TOL",
    "Milestone",
    "ShiftGates",
    "ShiftRobotResult",
    "ShiftSimResult",
    "TaskRun",
    "cell_table",
    "simulate_shift",
]

#: rad: a trip whose path starts more than this off the robot's heading begins with a turn on the spot.
TURN_TOL = 0.02

#: Fraction of the wheels' top speed and acceleration a turn on the spot uses.
_TURN_SHARE = 0.5

#: Trip kinds whose end is a service stop (the dwell of ``plan.dwell``) and the task time it ends.
_SERVICE = {"to_pickup": "picked", "to_drop": "dropped"}


#: Kinds of :class:`Milestone`: set out on a trip, arrived at its end, the dwell at a pickup or a
#: drop ended (the task's ``picked`` / ``dropped`` time), a breakdown began, it ended.
MILESTONE_KINDS = ("trip", "arrive", "picked", "dropped", "breakdown", "repaired")


@dataclass(frozen=True, slots=True)
class Milestone:
    """A step of a robot's shift at time ``t`` (s), at ``position`` (u): ``kind`` one of
    :data:`MILESTONE_KINDS`; ``trip`` its index, ``trip_kind`` and ``task`` (None: none) of the trip."""

    t: float
    kind: str
    robot: str
    position: tuple[float, float]
    trip: int
    trip_kind: str
    task: str | None

    def __post_init__(self) -> None:
        if self.kind not in MILESTONE_KINDS:
            raise ValueError(f"unknown milestone kind {self.kind!r}")


@dataclass(frozen=True, slots=True)
class TaskRun:
    """A task as executed (times in s; None: not reached by the run's end).

    Attributes
    ----------
    name, robot : the task and the robot the plan gave it to (None: never assigned)
    release : s
    picked, dropped : s, end of the dwell at the pickup / drop in physics
    planned_picked, planned_dropped : the same in the plan (the trips' ``dwell_until``)
    """

    name: str
    robot: str | None
    release: float
    picked: float | None
    dropped: float | None
    planned_picked: float | None
    planned_dropped: float | None

    @property
    def done(self) -> bool:
        return self.dropped is not None

    @property
    def state(self) -> str:
        """``dropped``, ``picked`` (not yet dropped), ``assigned`` (not yet picked) or ``unassigned``."""
        if self.dropped is not None:
            return "dropped"
        if self.picked is not None:
            return "picked"
        return "assigned" if self.robot is not None else "unassigned"


@dataclass(frozen=True)
class ShiftRobotResult:
    """One robot's shift.

    Attributes
    ----------
    name : str
    trips, trips_done : its planned trips and how many it finished (dwell included)
    collisions, robot_contacts, rollovers, min_clearance (u), max_tracking_error (u) : as in
        :class:`~sim.fleet.FleetRobotResult`
    busy : s driving a task's trips (to a pickup or drop: from setting out at or after the
        trip's departure, turn, gates and breakdowns included, to arrival) or dwelling after them
    trip_times : per finished trip (start, arrive, leave), s: when it set out (its dwell before
        ended), arrived, and its dwell ended
    breakdowns : (at, end) of each breakdown, s
    milestones : its :class:`Milestone` s, in time order
    events : its monitors' events (``details["robot"]`` names it)
    trace : ``t``, ``x``, ``y``, ``heading``, ``speed``, ``progress`` (u, along the shift: the trips'
        lengths added up) and ``trip`` (index of the trip it drives or dwells after; ``trips`` when
        done) at every ``trace_stride``-th controller tick while it moves, every
        ``parked_stride``-th while parked at rest (none over a skip-ahead)
    stopped : a monitor ended its run
    turns_on_spot : trips begun with a turn on the spot (0 on a plan of
        :func:`~planner.fleet.shift.plan_shift` with ``join_headings=True``: its trips join in heading)
    """

    name: str
    trips: int
    trips_done: int
    collisions: int
    robot_contacts: int
    rollovers: int
    min_clearance: float
    max_tracking_error: float
    busy: float
    trip_times: tuple[tuple[float, float, float], ...]
    breakdowns: tuple[tuple[float, float], ...]
    milestones: tuple[Milestone, ...] = field(repr=False)
    events: tuple[Event, ...] = field(repr=False)
    trace: dict[str, np.ndarray] = field(repr=False)
    stopped: bool = False
    turns_on_spot: int = 0

    @property
    def clean(self) -> bool:
        """No collision, robot contact, rollover, and not stopped by a monitor."""
        return not self.stopped and self.collisions == 0 and self.robot_contacts == 0 and self.rollovers == 0


@dataclass(frozen=True)
class ShiftSimResult:
    """A shift's run.

    Attributes
    ----------
    robots : per robot, in plan order
    tasks : per task, in the plan's order
    robot_contacts : robot–robot contacts that began (each pair once per contact)
    collisions : robot–obstacle (and floor edge) contacts that began
    separation : ``t`` (s) and ``min_distance`` (u) at every controller tick
    min_separation : u, least centre distance of any two robots (inf with one)
    required_separation : u, the plan's separation
    closest_pair, t_min_separation : who came closest and when (s)
    end : s, when the run ended (every trip driven, the shift's end, or the time limit)
    until : s, the shift's end (inf: until every task is dropped)
    wall_time : s
    physics_steps : physics steps taken (skipped ones not counted)
    dependencies : dependencies the gates kept (after pruning)
    """

    robots: tuple[ShiftRobotResult, ...]
    tasks: tuple[TaskRun, ...]
    robot_contacts: int
    collisions: int
    separation: dict[str, np.ndarray] = field(repr=False)
    min_separation: float
    required_separation: float
    closest_pair: tuple[str, str] | None
    t_min_separation: float
    end: float = 0.0
    until: float = math.inf
    wall_time: float = 0.0
    physics_steps: int = 0
    dependencies: int = 0

    @property
    def completed(self) -> int:
        """Tasks dropped."""
        return sum(1 for t in self.tasks if t.done)

    @property
    def left_undone(self) -> tuple[TaskRun, ...]:
        """Tasks not dropped by the end of the run."""
        return tuple(t for t in self.tasks if not t.done)

    @property
    def makespan(self) -> float:
        """s, the last drop (the end of the run when a task is left undone; 0 with no task)."""
        if self.left_undone:
            return self.end
        return max((t.dropped for t in self.tasks if t.dropped is not None), default=0.0)

    @property
    def throughput_per_hour(self) -> float:
        """Tasks dropped per hour of the run: ``completed / (makespan / 3600)`` (0 for an empty run)."""
        return 3600.0 * self.completed / self.makespan if self.makespan > 0 else 0.0

    @property
    def flow_times(self) -> np.ndarray:
        """s, release to drop of every dropped task (plan order)."""
        return np.array([t.dropped - t.release for t in self.tasks if t.dropped is not None])

    @property
    def flow_time(self) -> dict[str, float | None]:
        """``mean`` and ``p95`` (linear interpolation) of :attr:`flow_times`, s (None: no task dropped)."""
        f = self.flow_times
        if f.size == 0:
            return {"mean": None, "p95": None}
        return {"mean": float(f.mean()), "p95": float(np.percentile(f, 95))}

    @property
    def utilisation(self) -> float:
        """Fraction of robot time spent on tasks: the robots' :attr:`ShiftRobotResult.busy`
        over ``robots * makespan`` (0 for an empty run)."""
        span = self.makespan * len(self.robots)
        return sum(r.busy for r in self.robots) / span if span > 0 else 0.0

    @property
    def separation_broken(self) -> bool:
        return self.min_separation < self.required_separation

    @property
    def clean(self) -> bool:
        """No contact of any kind, the separation kept and no robot stopped by a monitor."""
        return (
            self.robot_contacts == 0
            and self.collisions == 0
            and not self.separation_broken
            and all(r.clean for r in self.robots)
        )


# ----------------------------------------------------------------------------
# The dependency rule across trips
# ----------------------------------------------------------------------------


@dataclass(frozen=True)
class CellTable:
    """A robot's shift cut into cells, in shift arc length ``S`` (u).

    ``s0``, ``s1`` : (n) start and end of each cell; ``mid`` : (n, 2) its midpoint (u);
    ``enter``, ``leave`` : (n) planned occupancy, s (see the module docstring);
    ``trip`` : (n) its trip's index; ``offsets`` : (trips + 1) each trip's start in ``S``, then the total.
    """

    s0: np.ndarray
    s1: np.ndarray
    mid: np.ndarray
    enter: np.ndarray
    leave: np.ndarray
    trip: np.ndarray
    offsets: np.ndarray


def cell_table(trips: Sequence[Trip], cell: float) -> CellTable:
    """The cells of a robot's trips (the module docstring's occupancy rule)."""
    parts = []
    offsets = [0.0]
    for k, trip in enumerate(trips):
        traj = trip.trajectory
        n = max(1, math.ceil(traj.path.length / cell))
        edges = np.linspace(0.0, traj.path.length, n + 1)
        mids = path_points(traj.path, 0.5 * (edges[:-1] + edges[1:]))
        t_edge = traj.time_at(edges)
        enter, leave = t_edge[:-1].copy(), t_edge[1:].copy()
        # its first cell from the arrival at its start (the previous trip's end; the start of the shift)
        enter[0] = trips[k - 1].trajectory.arrive if k else -math.inf
        parts.append((edges[:-1] + offsets[-1], edges[1:] + offsets[-1], mids, enter, leave, np.full(n, k)))
        offsets.append(offsets[-1] + traj.path.length)
    if not parts:
        empty = np.zeros(0)
        return CellTable(empty, empty, np.zeros((0, 2)), empty, empty, np.zeros(0, int), np.zeros(1))
    s0, s1, mid, enter, leave, index = (np.concatenate([p[j] for p in parts]) for j in range(6))
    leave[-1] = math.inf  # parked at the last trip's end for ever
    return CellTable(s0, s1, mid, enter, leave, index.astype(int), np.array(offsets))


class ShiftGates:
    """Where each robot must stop for now, by the dependency rule across its trips (module docstring).

    ``tables`` : per robot its :class:`CellTable`; ``reach`` : u, cells closer than this are shared.
    """

    def __init__(self, names: Sequence[str], tables: Sequence[CellTable], reach: float) -> None:
        self.names = list(names)
        self.tables = list(tables)
        self.reach = reach
        n = len(tables)
        #: per robot, per robot it waits for: (enter, left) in S, enter ascending
        self.deps: list[dict[int, list[tuple[float, float]]]] = [{} for _ in range(n)]
        self.pointer: list[dict[int, int]] = [{} for _ in range(n)]
        self.count = 0

    def add_trip(self, j: int, k: int, progress: Sequence[float]) -> None:
        """Robot ``j`` sets out on trip ``k`` (``k = 0``: the start) with the robots at shift arc
        lengths ``progress`` (u): add the dependencies of the cells it enters on that trip."""
        from scipy.spatial import cKDTree

        tab = self.tables[j]
        idx = np.flatnonzero(tab.trip == k)
        if idx.size == 0:
            return
        nxt = np.flatnonzero(tab.trip == k + 1)
        group = np.concatenate([idx[1:], nxt[:1]])
        if group.size == 0:
            return
        t_hi = float(tab.enter[group].max())
        blocks = []
        for i, other in enumerate(self.tables):
            if i == j or other.s0.size == 0:
                continue
            lo = int(np.searchsorted(other.s1, progress[i], side="right"))  # first cell not yet left
            hi = int(np.searchsorted(other.leave, t_hi, side="right"))  # planned to leave by t_hi
            if hi > lo:
                blocks.append((i, slice(lo, hi)))
        if not blocks:
            return
        robots = np.concatenate([np.full(sl.stop - sl.start, i) for i, sl in blocks])
        mids = np.concatenate([self.tables[i].mid[sl] for i, sl in blocks])
        leave = np.concatenate([self.tables[i].leave[sl] for i, sl in blocks])
        enter_o = np.concatenate([self.tables[i].enter[sl] for i, sl in blocks])
        left = np.concatenate([self.tables[i].s1[sl] for i, sl in blocks])
        near = cKDTree(tab.mid[group]).sparse_distance_matrix(cKDTree(mids), self.reach, output_type="ndarray")
        if near.size == 0:
            return
        g, c = near["i"], near["j"]
        en_b, lv_b = tab.enter[group][g], tab.leave[group][g]
        first = leave[c] <= en_b  # the other leaves first: j waits
        clash = ~first & ~(lv_b <= enter_o[c])
        if clash.any():
            q = int(np.flatnonzero(clash)[0])
            raise ValueError(
                f"the plan is not conflict-free: {self.names[j]!r} (trip {k}) and "
                f"{self.names[int(robots[c[q]])]!r} are planned near "
                f"({tab.mid[group][g[q]][0]:.2f}, {tab.mid[group][g[q]][1]:.2f}) at overlapping times "
                f"[{en_b[q]:.2f}, {lv_b[q]:.2f}] and [{enter_o[c[q]]:.2f}, {leave[c[q]]:.2f}] s"
            )
        if not first.any():
            return
        after = robots[c[first]]
        enter = tab.s0[group][g[first]]
        need = left[c[first]]
        # per (robot waited for, entering S) the furthest left, then per robot the Pareto front in enter
        order = np.lexsort((-need, enter, after))
        after, enter, need = after[order], enter[order], need[order]
        keep = np.ones(after.size, bool)
        keep[1:] = (after[1:] != after[:-1]) | (enter[1:] != enter[:-1])
        for i, e, lv in zip(after[keep].tolist(), enter[keep].tolist(), need[keep].tolist()):
            lst = self.deps[j].setdefault(i, [])
            if lst and lv <= lst[-1][1]:
                continue  # asks for no more than an earlier one
            lst.append((e, lv))
            self.pointer[j].setdefault(i, 0)
            self.count += 1

    def gate(self, j: int, progress: Sequence[float]) -> float:
        """Shift arc length (u) robot ``j`` may not reach now (inf: none), the others at ``progress``."""
        return gate_limit(self.deps[j], self.pointer[j], progress)


# ----------------------------------------------------------------------------
# The robots
# ----------------------------------------------------------------------------


class _ShiftRobot(FleetBody):
    """A fleet robot that drives a list of trips, dwells between them and may break down."""

    def __init__(self, *args: Any) -> None:
        super().__init__(*args)
        self.trips: tuple[Trip, ...] = ()
        self.offsets = np.zeros(1)
        self.k = 0  # the trip it drives, or dwells after
        self.phase = "drive"  # drive | dwell | done
        self.turning = False
        self.turns_on_spot = 0
        self.dwell_end = math.nan
        self.t_start = 0.0
        self.t_arrive = math.nan
        self.trip_times: list[tuple[float, float, float]] = []
        self.breaks: list[Breakdown] = []
        self.service: list[bool] = []  # per trip: it ends at its task's pickup or drop (a service dwell)
        self.milestones: list[Milestone] = []
        self.was_broken = False
        self.wake = 0.0  # s: while quiet, nothing to do before then
        self.quiet = False  # parked at rest: no monitor rows, a sparse trace
        self.tick_count = 0
        self.trace_stride = self.parked_stride = 1

    @property
    def idle(self) -> bool:
        return self.stopped or self.held

    def milestone(self, t: float, kind: str) -> None:
        p = self.body.position
        k = min(self.k, len(self.trips) - 1)
        trip = self.trips[k] if self.trips else None
        self.milestones.append(
            Milestone(
                t,
                kind,
                self.name,
                (float(p.x), float(p.y)),
                self.k,
                trip.kind if trip else "",
                trip.task if trip else None,
            )
        )

    @property
    def shift_progress(self) -> float:
        """u along the shift: the trips before plus the progress on this one (its length once arrived)."""
        if self.phase == "done":
            return float(self.offsets[-1])
        if self.phase == "dwell":
            return float(self.offsets[self.k + 1])
        return float(self.offsets[self.k]) + self.progress

    def log_step(self, t: float, x: float, y: float, tick: bool) -> None:
        if not self.quiet:
            super().log_step(t, x, y, False)
        if tick:
            self.tick_count += 1
            stride = self.parked_stride if self.quiet else self.trace_stride
            if self.tick_count % stride == 0:
                b = self.body
                speed = math.hypot(b.velocity.x, b.velocity.y)
                self.trace.append((t, x, y, b.angle, speed, self.shift_progress, float(self.k)))


@dataclass(frozen=True)
class _Rules:
    """What every robot's tick of a run shares: the gates (None: no dependency rule), the service
    dwell (s), the gate braking (u/s^2) and margin (u), the robots' body and the run's parameters."""

    gates: ShiftGates | None
    service: float
    brake: float
    stop_margin: float
    robot: RobotParams
    sim: SimParams


def _next_clock(r: _ShiftRobot, t: float) -> float:
    """The next time (s) after ``t`` at which robot ``r``, held, may be released by the clock (at or
    before ``t``: on the next tick; inf: never)."""
    out = math.inf
    if r.phase == "dwell":
        out = r.dwell_end  # at or before t: it leaves on the next tick (unless broken down)
    elif r.phase == "drive":
        depart = r.trips[r.k].trajectory.depart
        if depart > t:
            out = depart
    for d in r.breaks:
        for c in (d.at, d.at + d.duration):
            if c > t:
                out = min(out, c)
    return out


def _turn(r: _ShiftRobot, robot: RobotParams) -> bool:
    """A tick of the turn on the spot to the path's start heading: sets the wheel targets; False once
    the robot faces the path and its wheels have stopped (the pursuit takes over)."""
    b = r.body
    err = math.remainder(r.path.segments[0].start_heading - b.angle, 2.0 * math.pi)
    half = 0.5 * robot.track_width
    w_max = _TURN_SHARE * robot.wheel_max_speed / half
    alpha = _TURN_SHARE * robot.wheel_max_accel / half
    if abs(err) <= 0.25 * TURN_TOL:
        r.target_left = r.target_right = 0.0
        return not (r.wheel_left == 0.0 and r.wheel_right == 0.0 and abs(b.angular_velocity) < 1e-3)
    w = math.copysign(min(w_max, math.sqrt(2.0 * alpha * abs(err))), err)
    r.target_left, r.target_right = -w * half, w * half
    return True


def _begin_trip(
    r: _ShiftRobot, j: int, t: float, gates: ShiftGates | None, progress: list[float], service: float
) -> None:
    """Robot ``r`` sets out on trip ``r.k``: its path, dependencies and whether it first turns. A
    trip of no length (it is there already) is arrived at once, at its departure: its dwell begins."""
    trip = r.trips[r.k]
    if gates is not None:
        gates.add_trip(j, r.k, progress)
    if trip.trajectory.path.length <= GEOMETRY_TOL:
        r.milestone(t, "trip")
        r.phase = "dwell"
        r.t_start = r.t_arrive = max(t, trip.trajectory.depart)
        r.dwell_end = max(r.t_arrive + (service if r.service[r.k] else 0.0), trip.dwell_until)
        r.milestone(r.t_arrive, "arrive")
        return
    r.follow(trip.trajectory)
    r.phase, r.t_start = "drive", math.nan
    err = math.remainder(trip.trajectory.path.segments[0].start_heading - r.body.angle, 2.0 * math.pi)
    r.turning = abs(err) > TURN_TOL
    r.turns_on_spot += int(r.turning)
    r.milestone(t, "trip")


def _shift_control(r: _ShiftRobot, j: int, t: float, progress: list[float], rules: _Rules) -> None:
    """One controller tick of ``r``: its dwell, trip changes, breakdowns, turn and pursuit."""
    if r.quiet and t < r.wake:
        return  # parked at rest until a clock time: held, wheels stopped, nothing can change
    r.held = False
    broken = any(d.at <= t < d.at + d.duration for d in r.breaks)
    if broken != r.was_broken:
        r.was_broken = broken
        r.milestone(t, "breakdown" if broken else "repaired")
    if r.stopped or r.phase == "done":
        r.target_left = r.target_right = 0.0
        r.held = True
    elif r.phase == "dwell":
        if t >= r.dwell_end and not broken:
            trip = r.trips[r.k]
            r.trip_times.append((r.t_start, r.t_arrive, t))
            if r.service[r.k]:
                r.milestone(t, _SERVICE[trip.kind])
            r.k += 1
            check_monitors(r, rules.sim)  # the batch's progress is along the old path
            if r.k == len(r.trips):
                r.phase = "done"
                r.target_left = r.target_right = 0.0
                r.held = True
            else:
                _begin_trip(r, j, t, rules.gates, progress, rules.service)
        else:
            r.target_left = r.target_right = 0.0
            r.held = True
    if r.phase == "drive" and not r.stopped:
        trip = r.trips[r.k]
        if broken or t < trip.trajectory.depart:
            r.target_left = r.target_right = 0.0
            r.held = True
        else:
            if math.isnan(r.t_start):
                r.t_start = t  # it sets out
            _drive(r, j, t, progress, rules)
    b = r.body
    r.quiet = r.parked = (
        r.held
        and (r.wheel_left, r.wheel_right, r.target_left, r.target_right) == (0.0, 0.0, 0.0, 0.0)
        and math.hypot(b.velocity.x, b.velocity.y) <= REST_SPEED
        and abs(b.angular_velocity) <= REST_SPEED
    )
    # held by the clock (a dwell, a departure, a breakdown, done) rather than by a gate: it sleeps
    # until the next clock time; behind a gate it looks again every tick (others' motion opens it)
    by_clock = r.phase in ("dwell", "done") or broken or (r.phase == "drive" and t < r.trips[r.k].trajectory.depart)
    r.wake = _next_clock(r, t) if r.quiet and by_clock else t


def _drive(r: _ShiftRobot, j: int, t: float, progress: list[float], rules: _Rules) -> None:
    """A tick of robot ``r`` on its way: the turn on the spot, then pursuit behind its gate; on
    arrival its dwell begins."""
    if r.turning:
        r.turning = _turn(r, rules.robot)
        return
    trip = r.trips[r.k]
    offset = float(r.offsets[r.k])
    gates = rules.gates
    gate = (lambda: gates.gate(j, progress) - offset) if gates is not None else (lambda: math.inf)
    if pursue(r, t, gate, False, rules.brake, rules.stop_margin, rules.robot, goal_event=False):
        r.t_arrive = t
        r.phase = "dwell"
        r.dwell_end = max(t + (rules.service if r.service[r.k] else 0.0), trip.dwell_until)
        r.milestone(t, "arrive")
        r.held = True


def simulate_shift(
    plan: ShiftPlan,
    *,
    rule: str = "dependencies",
    robot: RobotParams | None = None,
    sim: SimParams | None = None,
    pursuit: PursuitParams | None = None,
    brake: float = 4.0,
    stop_margin: float = 0.05,
    skip_rest: bool = True,
    trace_stride: int = 1,
    parked_stride: int = 1,
) -> ShiftSimResult:
    """Drive every robot's trips of ``plan`` in one world (see the module docstring).

    Parameters
    ----------
    plan : a conflict-free shift plan (:class:`~planner.fleet.tasks.ShiftPlan`)
    robot, sim, pursuit : the robots' body (default: the scene's ``[robot]``), the run and the controller
    rule : ``"dependencies"`` (the plan's order) or ``"none"`` (trip departures and dwells only:
        the baseline the rule is tested against)
    brake : u/s^2, the deceleration used to stop short of a gate
    stop_margin : u, how far short of a gate a robot stops
    skip_rest : skip ahead while every robot is held at rest (False: the witness)
    trace_stride, parked_stride : controller ticks between two trace rows of a moving robot and of
        one parked at rest (1: every tick; more for long shifts of many robots: the traces are
        kept in memory)

    Returns
    -------
    ShiftSimResult
    """
    if rule not in ("dependencies", "none"):
        raise ValueError(f"unknown execution rule {rule!r} (choose from dependencies, none)")
    for what, stride in (("trace_stride", trace_stride), ("parked_stride", parked_stride)):
        if not (isinstance(stride, int) and stride >= 1):
            raise ValueError(f"{what} must be an int >= 1, got {stride!r}")
    robot, sim, pursuit = run_params(plan.scene, robot, sim, pursuit)
    names = [r.name for r in plan.robots]
    if len(plan.trips) != len(names):
        raise ValueError(f"the plan has trips for {len(plan.trips)} robots, not {len(names)}")
    for d in plan.breakdowns:
        if d.robot not in names:
            raise ValueError(f"breakdown of unknown robot {d.robot!r} (robots: {', '.join(names)})")
    wall0 = _time.perf_counter()
    # each body starts where the first trip it drives starts (a trip of no length has no path to
    # follow); a robot with no such trip stays parked at its start: a stand-in trajectory
    firsts = [
        next((tr.trajectory for tr in trips if tr.trajectory.path.length > GEOMETRY_TOL), _parked(sr.name, sr.point))
        for sr, trips in zip(plan.robots, plan.trips)
    ]
    world = FleetWorld(plan.scene, firsts, robot, sim, pursuit, robot_type=_ShiftRobot)
    robots: list[_ShiftRobot] = world.robots  # type: ignore[assignment]
    tables = [cell_table(trips, plan.params.cell) for trips in plan.trips]
    reach = plan.params.exec_separation(plan.separation) + plan.params.cell
    gates = ShiftGates(names, tables, reach) if rule == "dependencies" else None
    for r, trips, tab in zip(robots, plan.trips, tables):
        r.trips, r.offsets = tuple(trips), tab.offsets
        r.trace_stride, r.parked_stride = trace_stride, parked_stride
        r.breaks = [d for d in plan.breakdowns if d.robot == r.name]
        r.service = [False] * len(trips)
        if not trips:
            r.phase = "done"
    for j, k in _service_trips(plan.trips):
        robots[j].service[k] = True
    progress = [r.shift_progress for r in robots]
    for j, r in enumerate(robots):
        if r.trips:
            _begin_trip(r, j, 0.0, gates, progress, plan.dwell)
    plan_end = max((trips[-1].dwell_until for trips in plan.trips if trips), default=0.0)
    total_break = sum(d.duration for d in plan.breakdowns)
    t_limit = (
        sim.time_limit
        if sim.time_limit is not None
        else sim.time_limit_factor * plan_end + sim.time_limit_slack + total_break
    )
    t_limit = min(t_limit, plan.until)
    max_steps = math.ceil(t_limit / sim.dt - 1e-9)
    rules = _Rules(gates, plan.dwell, brake, stop_margin, robot, sim)

    def tick(t: float) -> None:
        progress[:] = [r.shift_progress for r in robots]
        for j, r in enumerate(robots):
            _shift_control(r, j, t, progress, rules)

    loop = drive_loop(
        world,
        sim,
        max_steps,
        tick,
        lambda t: min((_next_clock(r, t) for r in robots), default=math.inf),
        lambda: all(r.phase == "done" or r.stopped for r in robots),
        skip_rest,
    )
    end = world.time
    for r in robots:
        check_monitors(r, sim)
        if r.phase != "done" and not r.stopped:
            why = "the shift's end" if end >= plan.until - 1e-9 else "the time limit"
            r.event(end, "fault", {"reason": why, "detail": f"{r.name} did not finish its trips by t={end:.3f} s"})
    return ShiftSimResult(
        tuple(_robot_result(r, end) for r in robots),
        _task_runs(plan, robots),
        len(world.contacts),
        sum(r.collisions for r in robots),
        loop.separation,
        loop.min_separation,
        plan.separation,
        loop.closest_pair,
        loop.t_min_separation,
        end,
        plan.until,
        _time.perf_counter() - wall0,
        loop.physics_steps,
        gates.count if gates is not None else 0,
    )


def _parked(name: str, point: tuple[float, float]) -> Trajectory:
    """A stand-in trajectory for a robot with no trip: a tiny path at its start (never driven)."""
    from arcpath.planner.fleet import PlannedLeg
    from arcpath.planner.fleet.sipp import LegTiming
    from arcpath.planner.geometry import Line, Path

    x, y = point
    path = Path((Line((x, y), (x + 1e-3, y)),))
    timing = LegTiming(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(0), 0.0)
    return Trajectory(name, path, (PlannedLeg(0.0, 0.0, 0.0, timing),))


def _service_trips(trips: Sequence[Sequence[Trip]]) -> list[tuple[int, int]]:
    """(robot index, trip index) of the trip that ends at each task's pickup and at its drop: of the
    trips of that task and kind (a trip cut short by a breakdown or a re-plan and its continuation,
    or a task handed to another robot), the one that arrives last; a trip marked ``partial`` (cut
    short, where a shift planner marks it so) never."""
    best: dict[tuple[str, str], tuple[float, int, int]] = {}
    for j, per in enumerate(trips):
        for k, trip in enumerate(per):
            if trip.kind in _SERVICE and trip.task is not None and not getattr(trip, "partial", False):
                key = (trip.task, trip.kind)
                if key not in best or trip.trajectory.arrive >= best[key][0]:
                    best[key] = (trip.trajectory.arrive, j, k)
    return [(j, k) for _, j, k in best.values()]


def _robot_result(r: _ShiftRobot, end: float) -> ShiftRobotResult:
    busy = 0.0
    for k, (t0, _, t1) in enumerate(r.trip_times):
        if r.trips[k].kind in _SERVICE:
            busy += t1 - t0
    if r.phase in ("drive", "dwell") and r.trips[r.k].kind in _SERVICE and not math.isnan(r.t_start):
        busy += max(end - r.t_start, 0.0)  # the trip it was on when the run ended
    keys = ("t", "x", "y", "heading", "speed", "progress", "trip")
    trace = {k: np.array([row[j] for row in r.trace]) for j, k in enumerate(keys)}
    return ShiftRobotResult(
        r.name,
        len(r.trips),
        len(r.trip_times),
        r.collisions,
        r.robot_contacts,
        sum(1 for e in r.events if e.kind == "rollover"),
        r.min_clearance,
        r.max_track,
        busy,
        tuple(r.trip_times),
        tuple((d.at, d.at + d.duration) for d in r.breaks),
        tuple(r.milestones),
        tuple(sorted(r.events, key=lambda e: e.t)),
        trace,
        r.stopped,
        r.turns_on_spot,
    )


def _task_runs(plan: ShiftPlan, robots: Sequence[_ShiftRobot]) -> tuple[TaskRun, ...]:
    """Per task: the end of the dwell at its pickup and at its drop (in physics and in the plan)."""
    done: dict[tuple[str, str], float] = {}
    planned: dict[tuple[str, str], float] = {}
    for r in robots:
        for k, trip in enumerate(r.trips):
            if r.service[k] and trip.task is not None:
                key = (trip.task, _SERVICE[trip.kind])
                planned[key] = trip.dwell_until
                if k < len(r.trip_times):
                    done[key] = r.trip_times[k][2]
    return tuple(
        TaskRun(
            rec.name,
            rec.robot,
            rec.release,
            done.get((rec.name, "picked")),
            done.get((rec.name, "dropped")),
            planned.get((rec.name, "picked")),
            planned.get((rec.name, "dropped")),
        )
        for rec in plan.tasks
    )
