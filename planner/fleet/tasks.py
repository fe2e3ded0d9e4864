"""The data of a shift: transport tasks, breakdowns, and the plan that serves them.

A shift's robots each start parked at a dock. Tasks (pick up at one named
point, drop at another) are released over time and are unknown before their
release. Each robot serves its tasks one after another: a *trip* to the
pickup, a dwell there, a trip to the drop, a dwell, and then either the next
task or a trip back to its dock. A :class:`ShiftPlan` holds, per robot, its
trips in time order; each trip is a :class:`~planner.fleet.sipp.Trajectory`
in absolute time, conflict-free against every other robot's trips.

These are frozen data classes only; :mod:`planner.fleet.shift` plans them and
:mod:`sim.fleet` drives them. Units: u, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ..geometry import Point
from ..scene import Scene
from .sipp import FleetParams, Trajectory

__all__ = ["TRIP_KINDS", "Breakdown", "ShiftPlan", "ShiftRobot", "Task", "TaskRecord", "Trip"]

#: What a trip is for.
TRIP_KINDS = ("to_pickup", "to_drop", "to_dock")


@dataclass(frozen=True, slots=True)
class Task:
    """A transport order.

    Attributes
    ----------
    name : unique in the shift
    pickup, drop : labels of the scene's named points
    pickup_point, drop_point : their coordinates (u)
    release : s, when the task becomes known (no plan may use it before)
    """

    name: str
    pickup: str
    drop: str
    pickup_point: Point
    drop_point: Point
    release: float = 0.0


@dataclass(frozen=True, slots=True)
class ShiftRobot:
    """A robot of a shift: parked at its dock ``start`` (label) = ``point`` (u) at time 0."""

    name: str
    start: str
    point: Point


@dataclass(frozen=True, slots=True)
class Breakdown:
    """Robot ``robot`` stops at ``at`` (s) for ``duration`` (s); unknown to every plan before ``at``."""

    robot: str
    at: float
    duration: float


@dataclass(frozen=True, slots=True)
class Trip:
    """One drive of one robot.

    Attributes
    ----------
    robot : the robot's name
    kind : one of :data:`TRIP_KINDS`
    task : the task's name, or None for a trip to the dock
    trajectory : the drive, in absolute time (its ``name`` is the robot's)
    dwell_until : s, the robot stays parked at the trip's end until then
        (``>= trajectory.arrive``; the dwell at a pickup or drop)
    partial : the trip stops short of its goal (cut where a robot was re-planned from,
        or where it braked for a breakdown); the robot's next trip goes on from there, and
        its end counts as no pickup or drop (``dwell_until`` is then its arrival, or the
        end of the breakdown)
    """

    robot: str
    kind: str
    task: str | None
    trajectory: Trajectory = field(repr=False)
    dwell_until: float
    partial: bool = False

    def __post_init__(self) -> None:
        if self.kind not in TRIP_KINDS:
            raise ValueError(f"unknown trip kind {self.kind!r}")


@dataclass(frozen=True, slots=True)
class TaskRecord:
    """What became of a task in the plan (times in s; None: not reached by the plan's end).

    Attributes
    ----------
    name, robot : the task and the robot it was given to (None: never assigned)
    release : s
    assigned : s, when the robot was given it
    picked : s, end of the dwell at the pickup
    dropped : s, end of the dwell at the drop
    plan_ms : wall-clock ms spent planning its trips (its share of the assignment, its
        safe-interval searches, and any solo paths planned for them)
    path_ms : the part of ``plan_ms`` spent planning solo paths not planned before (the
        shift's path cache: a floor's paths between named points can be planned once, ahead)
    """

    name: str
    robot: str | None
    release: float
    assigned: float | None
    picked: float | None
    dropped: float | None
    plan_ms: float
    path_ms: float = 0.0


@dataclass(frozen=True, slots=True)
class ShiftPlan:
    """A shift, planned: every robot's trips and what became of every task.

    Attributes
    ----------
    scene, separation (u, centre to centre), params : as for :class:`~planner.fleet.sipp.FleetPlan`
    dwell : s at each pickup and drop
    robots : the robots, in the fleet file's order
    trips : per robot (same order), its trips in time order
    tasks : per task (the file's order), its :class:`TaskRecord`
    breakdowns : the breakdowns the plan went round
    until : s, the shift's end (inf: until every task is dropped)
    lower_bound : s, the makespan bound: the larger of the latest
        ``release + solo pickup-to-drop drive time + 2 dwell`` and the total of
        that work divided by the number of robots
    wall_time : s of wall-clock planning
    extra : JSON-friendly figures of the planner (assignment rule, windows, ...)
    """

    scene: Scene = field(repr=False)
    separation: float
    params: FleetParams
    dwell: float
    robots: tuple[ShiftRobot, ...]
    trips: tuple[tuple[Trip, ...], ...] = field(repr=False)
    tasks: tuple[TaskRecord, ...]
    breakdowns: tuple[Breakdown, ...]
    until: float
    lower_bound: float
    wall_time: float
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def makespan(self) -> float:
        """s, the last task's drop (end of its dwell); inf when a task was not dropped, 0 with no tasks."""
        if any(r.dropped is None for r in self.tasks):
            return math.inf
        return max((r.dropped for r in self.tasks if r.dropped is not None), default=0.0)

    @property
    def completed(self) -> int:
        """Tasks dropped within the plan."""
        return sum(r.dropped is not None for r in self.tasks)
