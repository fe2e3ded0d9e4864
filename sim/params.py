"""Parameters of a simulation run; the robot's own (:class:`RobotParams`) live in
:mod:`planner.robot`, since the plan is made for it, and are re-exported here."""

from __future__ import annotations

import math
from dataclasses import dataclass

from arcpath.planner.params import check_range
from arcpath.planner.robot import RobotParams
from arcpath.planner.tolerances import TRACKING_TOL

__all__ = ["RobotParams", "SimParams"]


def _check(owner: str, name: str, value: float, lo: float, hi: float = math.inf, *, lo_open: bool = True) -> None:
    check_range(owner, name, value, lo, hi, lo_open=lo_open)


@dataclass(frozen=True, slots=True)
class SimParams:
    """How a run is simulated and judged.

    Attributes
    ----------
    dt : s
        Physics step (default 1/240 s).
    control_rate : Hz
        Controller updates per second; ``1 / (dt * control_rate)`` must be a
        whole number of physics steps.
    time_limit : s, or None
        The run ends with a fault when the goal is not reached by then. None
        means ``time_limit_factor * drive_time + time_limit_slack`` (the plan's drive time).
    time_limit_factor : dimensionless
    time_limit_slack : s
    max_cross_track : u
        A cross-track error above this ends the run (tracking fault).
    clearance_tol : u
        The clearance monitor flags a robot centre closer than
        ``scene.clearance - clearance_tol`` to an obstacle.
    stop_on_rollover : bool
        End the run at the first rollover.
    speed_scale : dimensionless
        The controller's speed and turn-rate commands are multiplied by this
        (curvature unchanged) before they reach the wheels: 1 normally; above
        1 in tests that show the rollover monitor firing.
    stall_time : s
        The run ends (stalled) when the robot falls more than this behind the
        plan's drive profile (:class:`~sim.monitors.StallMonitor`): it is stuck
        or cannot follow its plan.
    max_speed : u/s
        A body faster than this (or a non-finite state) ends the run.
    batch_steps : steps
        Monitors run on (and the recorder receives) batches of this many
        physics steps.
    progress_interval : s of wall time
        Least time between two calls of the ``progress`` callback.
    turn_radius_cap : u
        ``turn_radius`` sent to the recorder is capped at this (straights are
        infinite in the trace).
    patience : s
        On a changing floor (:mod:`sim.online`): how long the robot, stopped
        with no path to the goal on what it knows, retries at each sensor
        update before the run ends blocked; and the most time the protective
        field's holds may add to the time limit and take off the stall clock.
    """

    dt: float = 1.0 / 240.0
    control_rate: float = 60.0
    time_limit: float | None = None
    time_limit_factor: float = 1.5
    time_limit_slack: float = 20.0
    max_cross_track: float = 2.0
    clearance_tol: float = TRACKING_TOL
    stop_on_rollover: bool = True
    speed_scale: float = 1.0
    stall_time: float = 5.0
    max_speed: float = 100.0
    batch_steps: int = 960
    progress_interval: float = 0.1
    turn_radius_cap: float = 1000.0
    patience: float = 30.0

    def __post_init__(self) -> None:
        o = "SimParams"
        _check(o, "dt", self.dt, 0.0, 0.1)
        _check(o, "control_rate", self.control_rate, 0.0)
        ratio = 1.0 / (self.dt * self.control_rate)
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ValueError(
                f"SimParams: 1 / (dt * control_rate) must be a whole number of physics steps, got {ratio:g}"
            )
        if self.time_limit is not None:
            _check(o, "time_limit", self.time_limit, 0.0)
        _check(o, "time_limit_factor", self.time_limit_factor, 0.0)
        _check(o, "time_limit_slack", self.time_limit_slack, 0.0, lo_open=False)
        _check(o, "max_cross_track", self.max_cross_track, 0.0)
        _check(o, "clearance_tol", self.clearance_tol, 0.0, lo_open=False)
        if not isinstance(self.stop_on_rollover, bool):
            raise ValueError(f"SimParams.stop_on_rollover must be a bool, got {self.stop_on_rollover!r}")
        _check(o, "speed_scale", self.speed_scale, 0.0, 100.0)
        _check(o, "stall_time", self.stall_time, 0.0)
        _check(o, "max_speed", self.max_speed, 0.0)
        if not (isinstance(self.batch_steps, int) and self.batch_steps >= 1):
            raise ValueError(f"SimParams.batch_steps must be an int >= 1, got {self.batch_steps!r}")
        _check(o, "progress_interval", self.progress_interval, 0.0, lo_open=False)
        _check(o, "turn_radius_cap", self.turn_radius_cap, 0.0)
        _check(o, "patience", self.patience, 0.0, 1e6, lo_open=False)

    @property
    def substeps(self) -> int:
        """Physics steps per controller update."""
        return round(1.0 / (self.dt * self.control_rate))
