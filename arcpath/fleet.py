"""A fleet on one floor, end to end: load the fleet file, plan, drive, record, report.

What ``arcpath fleet`` and :func:`arcpath.plan_fleet` / :func:`arcpath.simulate_fleet`
call. Units: u, s.
"""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from arcpath.planner.fleet import FleetParams, FleetPlan, plan_fleet
from arcpath.planner.fleet_io import Fleet, load_fleet
from arcpath.planner.speed import path_time

if TYPE_CHECKING:
    from arcpath.controllers.params import PursuitParams
    from arcpath.sim.fleet import Delay, FleetSimResult
    from arcpath.sim.params import RobotParams, SimParams

__all__ = ["FleetRun", "fleet_json", "plan_fleet_file", "run_fleet", "separation_line"]


def plan_fleet_file(source: str | os.PathLike | Fleet, params: FleetParams | None = None) -> FleetPlan:
    """Plan the fleet of a fleet file (path) or a loaded :class:`Fleet`.

    Raises
    ------
    FleetError, SceneError : a bad file (exit code 2)
    NoPathError : a robot has no path even alone (named); FleetNoPlanError: no conflict-free plan found (exit code 3)
    """
    fleet = source if isinstance(source, Fleet) else load_fleet(source)
    return plan_fleet(fleet.scene, fleet.robots, fleet.separation, params=params)


@dataclass(frozen=True)
class FleetRun:
    """A planned and simulated fleet: ``plan``, ``sim`` and the recording's path (or None)."""

    plan: FleetPlan = field(repr=False)
    sim: FleetSimResult = field(repr=False)
    recording: pathlib.Path | None = None

    def failure_reason(self) -> str | None:
        """Why the run is not clean (one line), or None."""
        bad = []
        for r in self.sim.robots:
            parts = []
            if not r.reached_goal:
                parts.append("did not arrive")
            if r.collisions:
                parts.append(f"{r.collisions} collisions")
            if r.robot_contacts:
                parts.append(f"{r.robot_contacts} robot contacts")
            if r.rollovers:
                parts.append(f"{r.rollovers} rollovers")
            if parts:
                bad.append(f"{r.name}: {', '.join(parts)}")
        if self.sim.separation_broken:
            bad.append(f"separation broken: {separation_line(self.sim)}")
        return "run not clean: " + "; ".join(bad) if bad else None


def separation_line(sim: FleetSimResult) -> str:
    """The least separation of a run in words: which pair, how close, when, and the required one
    (``"no other robot"`` for a fleet of one)."""
    if sim.closest_pair is None:
        return "no other robot"
    a, b = sim.closest_pair
    return (
        f"{sim.min_separation:.3f} u ({a} and {b} at t={sim.t_min_separation:.2f} s; "
        f"required {sim.required_separation:g} u)"
    )


def _num(x: float) -> float | None:
    return x if math.isfinite(x) else None


def fleet_json(plan: FleetPlan, sim: FleetSimResult | None, rrd: pathlib.Path | None) -> dict[str, Any]:
    """The JSON object ``arcpath fleet --json`` prints."""
    robots = []
    sims = {r.name: r for r in sim.robots} if sim is not None else {}
    for robot, traj, solo in zip(plan.robots, plan.trajectories, plan.solo):
        row: dict[str, Any] = {
            "name": robot.name,
            "route": list(robot.route),
            "planned": {
                "length": traj.path.length,
                "time": path_time(traj.path, plan.scene.speed),
                "drive_time": solo,
                "depart": traj.depart,
                "arrive": traj.arrive,
                "waits": [[s, t0, t1] for s, t0, t1 in traj.waits],
            },
        }
        if robot.name in sims:
            r = sims[robot.name]
            row["sim"] = {
                "reached_goal": r.reached_goal,
                "time": _num(r.time),
                "collisions": r.collisions,
                "robot_contacts": r.robot_contacts,
                "rollovers": r.rollovers,
                "min_clearance": _num(r.min_clearance),
                "max_tracking_error": r.max_tracking_error,
            }
        robots.append(row)
    out: dict[str, Any] = {
        "scene": plan.scene.name,
        "separation": plan.separation,
        "robots": robots,
        "robot_contacts": sim.robot_contacts if sim is not None else None,
        "min_separation": _num(sim.min_separation) if sim is not None else None,
        "closest_pair": list(sim.closest_pair) if sim is not None and sim.closest_pair is not None else None,
        "t_min_separation": _num(sim.t_min_separation) if sim is not None else None,
        "separation_broken": sim.separation_broken if sim is not None else None,
        "makespan": _num(sim.makespan) if sim is not None else None,
        "planned_makespan": plan.makespan,
        "lower_bound": plan.lower_bound,
        "sum_of_times": sum(r.time for r in sim.robots) if sim is not None else None,
        "planned_sum_of_times": plan.sum_of_times,
        "sum_lower_bound": plan.sum_lower_bound,
        "plan_wall_time": plan.wall_time,
        "order": list(plan.order),
        "rule": sim.rule if sim is not None else None,
        "rrd": str(rrd) if rrd is not None else None,
    }
    return out


def run_fleet(
    plan: FleetPlan,
    *,
    delays: Sequence[Delay] = (),
    rule: str = "dependencies",
    rrd: str | os.PathLike | None = None,
    robot: RobotParams | None = None,
    sim: SimParams | None = None,
    pursuit: PursuitParams | None = None,
) -> FleetRun:
    """Drive ``plan`` in one pymunk world (:func:`arcpath.sim.fleet.simulate_fleet`) and
    record it to ``rrd`` (a ``.rrd`` path) when given.

    Raises
    ------
    RecordingPathError : ``rrd`` cannot be written (exit code 2), checked before the run
    """
    from arcpath.session import check_recording_path
    from arcpath.sim.fleet import simulate_fleet

    path = check_recording_path(rrd) if rrd is not None else None
    result = simulate_fleet(plan, robot=robot, sim=sim, pursuit=pursuit, rule=rule, delays=delays)
    if path is not None:
        from arcpath.sim.recording.fleet import record_fleet

        record_fleet(
            path, plan, result, robot_radius=(robot if robot is not None else plan.scene.robot).radius, delays=delays
        )
    return FleetRun(plan, result, path)
