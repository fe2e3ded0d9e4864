"""Values a simulation run produces, and the recorder protocol it calls.

Units: time s, lengths u, speeds u/s, angles rad, turn rates rad/s.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import Any, Protocol, runtime_checkable

import numpy as np

from arcpath.planner.geometry import Path, Point
from arcpath.planner.scene import Scene

__all__ = [
    "END_BLOCKED",
    "END_GOAL",
    "END_INVALID",
    "END_REASONS",
    "END_ROLLOVER",
    "END_STALLED",
    "END_TIME_LIMIT",
    "END_TRACKING",
    "EVENT_KINDS",
    "STEP_KEYS",
    "Event",
    "OnlineStats",
    "Recorder",
    "Replan",
    "SensedScan",
    "SimResult",
    "Trace",
]

#: Kinds of :class:`Event`: a contact began with an obstacle or the floor's
#: edge; the speed exceeded the turn limit ``v(rho)`` of the actual turn
#: radius; the speed exceeded ``v0`` where the turn does not limit it; the
#: robot centre came closer to an obstacle than allowed; the run ended on a
#: fault; the goal was reached; the protective field stopped the robot for
#: something it sensed ahead (:mod:`sim.online`).
EVENT_KINDS = ("collision", "rollover", "overspeed", "clearance", "fault", "goal", "stop")

END_GOAL = "goal reached"
END_ROLLOVER = "rollover"
END_TRACKING = "tracking fault"
END_TIME_LIMIT = "time limit"
END_STALLED = "stalled"
END_INVALID = "invalid state"
#: No path to the goal on what the robot knows, for its whole patience (:mod:`sim.online`).
END_BLOCKED = "blocked"
#: Every value :attr:`SimResult.end_reason` takes.
END_REASONS = (END_GOAL, END_ROLLOVER, END_TRACKING, END_TIME_LIMIT, END_STALLED, END_INVALID, END_BLOCKED)

#: Keys of each chunk passed to :meth:`Recorder.log_steps`.
STEP_KEYS = (
    "t",
    "x",
    "y",
    "heading",
    "speed",
    "turn_radius",
    "speed_limit",
    "cross_track_error",
    "clearance",
    "wheel_left",
    "wheel_right",
)


@dataclass(frozen=True, slots=True)
class Event:
    """Something a monitor noticed.

    Attributes
    ----------
    t : s
    kind : one of :data:`EVENT_KINDS`
    position : (x, y), u, the robot centre
    details : read-only mapping of JSON-friendly values (numbers, strings)
    """

    t: float
    kind: str
    position: Point
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in EVENT_KINDS:
            raise ValueError(f"unknown event kind {self.kind!r}")
        object.__setattr__(self, "position", (float(self.position[0]), float(self.position[1])))
        object.__setattr__(self, "details", MappingProxyType(dict(self.details)))

    def __hash__(self) -> int:
        return hash((self.t, self.kind, self.position))

    def __reduce__(self):
        # A mappingproxy cannot be pickled; rebuild from a plain dict (results
        # travel between processes when runs are farmed out).
        return (Event, (self.t, self.kind, self.position, dict(self.details)))


@dataclass(frozen=True, slots=True)
class Trace:
    """Per-physics-step state of a run: equal-length read-only 1-D arrays.

    Attributes
    ----------
    t : s, time after the step
    x, y : u, body centre
    heading : rad, body angle (continuous, not wrapped)
    speed : u/s, magnitude of the body's velocity
    omega : rad/s, body turn rate
    turn_radius : u, ``speed / |omega|`` (inf when not turning)
    speed_limit : u/s, ``v(turn_radius)``: the limit the rollover monitor checks
    cross_track_error : u, distance to the planned path near the progress
    clearance : u, least distance from the centre to any obstacle (inf if none)
    wheel_left, wheel_right : u/s, wheel ground speeds
    progress : u, the controller's progress along the path
    command_speed : u/s, the speed the controller commanded
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    omega: np.ndarray
    turn_radius: np.ndarray
    speed_limit: np.ndarray
    cross_track_error: np.ndarray
    clearance: np.ndarray
    wheel_left: np.ndarray
    wheel_right: np.ndarray
    progress: np.ndarray
    command_speed: np.ndarray

    def __post_init__(self) -> None:
        n = None
        for f in fields(self):
            arr = np.array(getattr(self, f.name), dtype=float).reshape(-1)
            arr.setflags(write=False)
            if n is None:
                n = arr.size
            elif arr.size != n:
                raise ValueError(f"Trace.{f.name} has {arr.size} rows, expected {n}")
            object.__setattr__(self, f.name, arr)

    def __len__(self) -> int:
        return int(self.t.size)

    def as_dict(self) -> dict[str, np.ndarray]:
        """Every series by name."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def empty(cls) -> Trace:
        return cls(**{f.name: np.empty(0) for f in fields(cls)})


@dataclass(frozen=True, slots=True)
class OnlineStats:
    """How a run on a changing floor went (:mod:`sim.online`): only for a
    scene with a sensor, movers or appearing obstacles.

    Attributes
    ----------
    stops : protective stops: episodes from the field's first cap to 0 until
        it lets the robot drive at its commanded speed again
    mover_contacts : contacts with a mover that began while the robot moved
        (faster than the controller's stop speed)
    contacts_at_rest : contacts with a mover that began while it stood
    min_mover_gap : u, least surface distance between the robot's footprint
        and a mover over the run (negative for an overlap; inf without movers)
    scans : sensor scans taken
    time_held : s, time lost to the field's slowing and stopping: each control
        tick's period times the fraction of the commanded speed it took away
        (the holds to replan and to let a mover pass included, waiting while
        blocked not)
    replans : paths planned while driving (a sensor's scene only)
    replan_attempts : planning calls, those that found no path included
    replan_ms : wall milliseconds of those calls: ``{"p50", "p99", "max"}``
        (None each without any)
    blocked : the run ended because no path to the goal existed on what the
        robot knew for its whole patience
    blocked_by : one line, what blocked it ("" when not blocked)
    time_lost : s, the run's time less the plan's ``drive_time`` (the
        undisturbed run's: the robot's time on the plan, at rest to rest);
        None when the goal was not reached
    """

    stops: int
    mover_contacts: int
    contacts_at_rest: int
    min_mover_gap: float
    scans: int
    time_held: float
    replans: int = 0
    replan_attempts: int = 0
    replan_ms: Mapping[str, float | None] = field(default_factory=lambda: {"p50": None, "p99": None, "max": None})
    blocked: bool = False
    blocked_by: str = ""
    time_lost: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True, slots=True)
class Replan:
    """A path the robot planned while it drove (:mod:`sim.online`).

    Attributes
    ----------
    t : s, when the plan was made
    pose : (x u, y u, heading rad) it was planned from
    speed : u/s, the robot's forward speed then
    path : the new path to the goal, or None when none exists on what the
        robot knew (it stops, and retries while its patience lasts)
    ms : wall-clock milliseconds the planning took
    reason : one line: what made it replan (what it saw, or a mover's prediction)
    """

    t: float
    pose: tuple[float, float, float]
    speed: float
    path: Path | None = field(repr=False)
    ms: float
    reason: str


@dataclass(frozen=True, slots=True)
class SensedScan:
    """What one sensor scan hit, kept for the recording (:mod:`sim.scanlog`
    keeps one scan each :data:`~sim.scanlog.SCAN_LOG_PERIOD` s).

    Attributes
    ----------
    t : s
    origin : (x, y), u, where the sensor was
    points : (k, 2) read-only array, u, world-frame hit points (k may be 0)
    """

    t: float
    origin: Point
    points: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        pts = np.array(self.points, dtype=float).reshape(-1, 2)
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))


@dataclass(frozen=True, slots=True)
class SimResult:
    """Outcome of :func:`sim.run.simulate`.

    Attributes
    ----------
    reached_goal : bool
    time : s, simulated time at the end of the run; at the goal, the instant
        the robot came to rest, located inside the last physics step
    distance : u, distance the body travelled
    collisions, rollovers, overspeeds, clearance_violations : counts of the
        corresponding events (an episode of consecutive flagged steps counts once)
    min_clearance : u, least clearance over the run (inf without obstacles)
    max_tracking_error : u, largest cross-track error
    steps : physics steps simulated
    wall_time : s of wall-clock time
    events : every event, in time order
    end_reason : one of :data:`END_REASONS`
    end_detail : one line explaining the end
    planned_time : s, the path's time at the speed law (instant speed changes)
    drive_time : s, the plan's time for this robot (:mod:`planner.profile`):
        the schedule the controller follows, what a clean run should take
    trace : per-step series
    online : OnlineStats or None
        For a scene with a sensor, movers or appearing obstacles; None otherwise.
    replans : the paths planned while driving, in time order (empty unless
        the scene has a sensor)
    scans : some of the sensor's scans, in time order, for the recording
        (:class:`SensedScan`; empty without a sensor)
    """

    reached_goal: bool
    time: float
    distance: float
    collisions: int
    rollovers: int
    overspeeds: int
    clearance_violations: int
    min_clearance: float
    max_tracking_error: float
    steps: int
    wall_time: float
    events: tuple[Event, ...]
    end_reason: str
    end_detail: str
    planned_time: float
    drive_time: float
    trace: Trace = field(repr=False)
    online: OnlineStats | None = None
    replans: tuple[Replan, ...] = ()
    scans: tuple[SensedScan, ...] = field(default=(), repr=False)

    @property
    def clean(self) -> bool:
        """Goal reached with no collision, rollover, overspeed or clearance
        violation, and no contact with a mover while moving."""
        return (
            self.reached_goal
            and self.collisions == 0
            and self.rollovers == 0
            and self.overspeeds == 0
            and self.clearance_violations == 0
            and (self.online is None or self.online.mover_contacts == 0)
        )

    def events_of(self, kind: str) -> tuple[Event, ...]:
        """The events of one kind, in time order."""
        return tuple(e for e in self.events if e.kind == kind)

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures of the run (no trace)."""
        return {
            "reached_goal": self.reached_goal,
            "end_reason": self.end_reason,
            "end_detail": self.end_detail,
            "time": self.time,
            "planned_time": self.planned_time,
            "drive_time": self.drive_time,
            "distance": self.distance,
            "collisions": self.collisions,
            "rollovers": self.rollovers,
            "overspeeds": self.overspeeds,
            "clearance_violations": self.clearance_violations,
            "min_clearance": self.min_clearance,
            "max_tracking_error": self.max_tracking_error,
            "steps": self.steps,
            "wall_time": self.wall_time,
        }


@runtime_checkable
class Recorder(Protocol):
    """What :func:`sim.run.simulate` calls on a recorder (``sim/recording/``
    implements it). The caller of ``simulate`` opens and finishes/aborts it."""

    def log_static(self, scene: Scene, path: Path, robot_radius: float, planned_time: float) -> None:
        """Once, before any step: the world, the plan, robot radius (u), planned time (s)."""

    def log_steps(self, trace_chunk: Mapping[str, np.ndarray]) -> None:
        """A batch of consecutive physics steps: 1-D arrays keyed by :data:`STEP_KEYS`
        (``turn_radius`` capped at :attr:`SimParams.turn_radius_cap`)."""

    def log_event(self, event: Event) -> None:
        """One :class:`Event`, after the batch of steps it happened in."""
