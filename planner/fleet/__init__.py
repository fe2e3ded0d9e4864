"""Many robots on one floor (:mod:`planner.fleet.sipp`: conflict-free line–arc
trajectories in space and time) and, for a shift, transport tasks that arrive
while the fleet drives (:mod:`planner.fleet.shift`)."""

from .sipp import (
    Conflict,
    Dependency,
    FleetNoPlanError,
    FleetParams,
    FleetPlan,
    FleetRobot,
    LegTiming,
    PlannedLeg,
    Trajectory,
    dependencies,
    drive_timing,
    fastest_path,
    first_conflict,
    give_way_width,
    paper_timing,
    path_points,
    plan_fleet,
    separation_message,
    stop_points,
    sub_path,
)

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
    "give_way_width",
    "paper_timing",
    "path_points",
    "plan_fleet",
    "separation_message",
    "stop_points",
    "sub_path",
]
