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
    from arcpath.planner.fleet.tasks import ShiftPlan
    from arcpath.sim.fleet import Delay, FleetSimResult
    from arcpath.sim.params import RobotParams, SimParams
    from arcpath.sim.shift import ShiftSimResult

__all__ = [
    "FleetRun",
    "ShiftRun",
    "fleet_json",
    "left_undone_line",
    "plan_fleet_file",
    "run_fleet",
    "run_shift",
    "separation_line",
    "shift_json",
]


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
        bad = [_faults(r, "did not arrive" if not r.reached_goal else "") for r in self.sim.robots]
        return _not_clean(bad, self.sim)


def _faults(r: Any, first: str) -> str:
    """``"name: first, N collisions, ..."`` for a robot's run (``r``: a fleet or shift robot
    result), or ``""`` when there is nothing to say."""
    parts = [first] if first else []
    for n, what in ((r.collisions, "collisions"), (r.robot_contacts, "robot contacts"), (r.rollovers, "rollovers")):
        if n:
            parts.append(f"{n} {what}")
    return f"{r.name}: {', '.join(parts)}" if parts else ""


def _not_clean(bad: Sequence[str], sim: FleetSimResult | ShiftSimResult) -> str | None:
    """The one line of a run that is not clean (``bad``: its findings, ``""`` for none), or None."""
    found = [b for b in bad if b]
    if sim.separation_broken:
        found.append(f"separation broken: {separation_line(sim)}")
    return "run not clean: " + "; ".join(found) if found else None


def separation_line(sim: FleetSimResult | ShiftSimResult) -> str:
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


@dataclass(frozen=True)
class ShiftRun:
    """A planned and simulated shift: ``plan``, ``sim`` and the recording's path (or None)."""

    plan: ShiftPlan = field(repr=False)
    sim: ShiftSimResult = field(repr=False)
    recording: pathlib.Path | None = None

    def failure_reason(self) -> str | None:
        """Why the run is not clean (one line: tasks left undone, contacts, the separation, a robot
        stopped), or None. ``arcpath fleet`` exits 4 with it."""
        undone = left_undone_line(self.sim)
        bad = [undone or ""] + [_faults(r, "stopped by a monitor" if r.stopped else "") for r in self.sim.robots]
        return _not_clean(bad, self.sim)


def left_undone_line(sim: ShiftSimResult, most: int = 8) -> str | None:
    """The tasks not dropped by the end of the run, in words (at most ``most`` named), or None."""
    undone = sim.left_undone
    if not undone:
        return None
    what = {"picked": "picked, not dropped", "assigned": "not picked", "unassigned": "never assigned"}
    named = ", ".join(f"{t.name} ({what[t.state]}{', ' + t.robot if t.robot else ''})" for t in undone[:most])
    more = f" and {len(undone) - most} more" if len(undone) > most else ""
    return f"{len(undone)} of {len(sim.tasks)} tasks left undone at t={sim.end:.2f} s: {named}{more}"


def _percentiles(values: Sequence[float], qs: Sequence[int]) -> dict[str, float | None]:
    import numpy as np

    if not values:
        return {f"p{q}": None for q in qs}
    return {f"p{q}": float(np.percentile(np.asarray(values, dtype=float), q)) for q in qs}


def shift_json(plan: ShiftPlan, sim: ShiftSimResult | None, rrd: pathlib.Path | None) -> dict[str, Any]:
    """The JSON object ``arcpath fleet --json`` prints for a shift.

    ``tasks`` are as executed (``picked`` / ``dropped``: the end of the dwell in physics, None when
    not reached; the plan's times without a run); ``throughput_per_hour`` is ``completed / (makespan
    / 3600)``; ``flow_time`` release to drop, s; ``replan_ms`` the tasks' planning times
    (``plan.tasks[].plan_ms``); ``utilisation`` the robots' busy share
    (:attr:`arcpath.sim.shift.ShiftSimResult.utilisation`)."""
    runs = {t.name: t for t in sim.tasks} if sim is not None else {}
    tasks = []
    for rec in plan.tasks:
        run = runs.get(rec.name)
        picked = run.picked if run is not None else rec.picked
        dropped = run.dropped if run is not None else rec.dropped
        tasks.append(
            {
                "name": rec.name,
                "robot": rec.robot,
                "release": rec.release,
                "picked": picked,
                "dropped": dropped,
                "planned_picked": rec.picked,
                "planned_dropped": rec.dropped,
            }
        )
    out: dict[str, Any] = {
        "scene": plan.scene.name,
        "robots": [r.name for r in plan.robots],
        "tasks": tasks,
        "completed": sim.completed if sim is not None else sum(1 for r in plan.tasks if r.dropped is not None),
        "throughput_per_hour": sim.throughput_per_hour if sim is not None else None,
        "flow_time": sim.flow_time if sim is not None else {"mean": None, "p95": None},
        "replan_ms": _percentiles([r.plan_ms for r in plan.tasks], (50, 99)),
        "utilisation": sim.utilisation if sim is not None else None,
        "robot_contacts": sim.robot_contacts if sim is not None else None,
        "collisions": sim.collisions if sim is not None else None,
        "min_separation": _num(sim.min_separation) if sim is not None else None,
        "separation": plan.separation,
        "separation_broken": sim.separation_broken if sim is not None else None,
        "closest_pair": list(sim.closest_pair) if sim is not None and sim.closest_pair is not None else None,
        "lower_bound": plan.lower_bound,
        "makespan": sim.makespan if sim is not None else None,
        "left_undone": [{"name": t.name, "state": t.state} for t in sim.left_undone] if sim is not None else None,
        "breakdowns": [{"robot": b.robot, "at": b.at, "duration": b.duration} for b in plan.breakdowns],
        "until": _num(plan.until),
        "end": sim.end if sim is not None else None,
        "plan_wall_time": plan.wall_time,
        "sim_wall_time": sim.wall_time if sim is not None else None,
        "dependencies": sim.dependencies if sim is not None else None,
        "rrd": str(rrd) if rrd is not None else None,
    }
    return out


def run_shift(
    plan: ShiftPlan,
    *,
    rrd: str | os.PathLike | None = None,
    rule: str = "dependencies",
    robot: RobotParams | None = None,
    sim: SimParams | None = None,
    pursuit: PursuitParams | None = None,
) -> ShiftRun:
    """Drive the shift ``plan`` in one pymunk world (:func:`arcpath.sim.shift.simulate_shift`) and
    record it to ``rrd`` (a ``.rrd`` path) when given. :meth:`ShiftRun.failure_reason` says why the
    run is not clean (tasks left undone at the shift's end included): exit 4.

    Raises
    ------
    RecordingPathError : ``rrd`` cannot be written (exit code 2), checked before the run
    """
    from arcpath.session import check_recording_path
    from arcpath.sim.shift import simulate_shift

    path = check_recording_path(rrd) if rrd is not None else None
    result = simulate_shift(plan, robot=robot, sim=sim, pursuit=pursuit, rule=rule)
    if path is not None:
        from arcpath.sim.recording.shift import record_shift

        record_shift(path, plan, result, robot_radius=(robot if robot is not None else plan.scene.robot).radius)
    return ShiftRun(plan, result, path)
