"""Trips of a shift join in heading (planner.fleet.shift): the robot cannot turn on the spot, so
every trip after a robot's first leaves along the heading the one before arrived in, after a
dwell, a stay, a breakdown's brake or at its dock; each trip passes the checker from that pose;
and in physics no trip begins with a turn on the spot.

The headings are recomputed here from the segments' points and centres (not from
``Line.heading`` / ``Arc.start_heading`` or the planner's pose code)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.checker import check_path
from arcpath.planner.fleet.shift import plan_shift
from arcpath.planner.fleet.tasks import Breakdown, ShiftRobot, Task
from arcpath.planner.geometry import Arc, Path
from arcpath.planner.tolerances import HEADING_TOL
from arcpath.sim.shift import simulate_shift

from .test_shift_plan import DWELL, PLANNER, ROBOTS, SCENE, SEP, _tasks

#: rad: how far the heading may jump where two trips join (the pose planner's start heading is
#: exact to the checker's HEADING_TOL; a partial trip cut on an arc adds rounding only).
JOIN_ANGLE = 10 * HEADING_TOL


def _tangent(seg, at_end: bool) -> float:
    """rad, the direction of travel at a segment's start (or end), from its points and centre."""
    if isinstance(seg, Arc):
        p = seg.end if at_end else seg.start
        rx, ry = p[0] - seg.center[0], p[1] - seg.center[1]
        sign = 1.0 if seg.sweep > 0 else -1.0
        return math.atan2(sign * rx, -sign * ry)
    (x0, y0), (x1, y1) = seg.start, seg.end
    return math.atan2(y1 - y0, x1 - x0)


def _ends(path: Path) -> tuple[float, float] | None:
    """(start heading, end heading) rad of the segments with length, None for a stay."""
    segs = [s for s in path.segments if s.length > 0.0]
    if not segs:
        return None
    return _tangent(segs[0], False), _tangent(segs[-1], True)


def _joins(plan) -> list[tuple[str, int, float]]:
    """Every join of two consecutive moving trips of a robot (stays skipped): (robot, trip index
    departing, |heading jump| rad)."""
    out = []
    for robot, trips in zip(plan.robots, plan.trips):
        arrived = None
        for k, tr in enumerate(trips):
            ends = _ends(tr.trajectory.path)
            if ends is None:
                continue
            if arrived is not None:
                out.append((robot.name, k, abs(math.remainder(ends[0] - arrived, 2 * math.pi))))
            arrived = ends[1]
    return out


@pytest.fixture(scope="module")
def shifts():
    """Seeded shifts on the small warehouse, one with a robot broken down mid-drive, sharing
    one path cache."""
    paths: dict = {}
    out = []
    for seed in (4, 5):
        tasks = _tasks(seed, n=5, span=60.0)
        out.append(plan_shift(SCENE, ROBOTS, tasks, SEP, dwell=DWELL, planner=PLANNER, paths=paths, join_headings=True))
    first = out[0]
    name, trips = next((r.name, t) for r, t in zip(first.robots, first.trips) if len(t) >= 2)
    mid = trips[1].trajectory
    at = round(0.5 * (mid.depart + mid.arrive), 1)
    out.append(
        plan_shift(
            SCENE,
            ROBOTS,
            _tasks(4, n=5, span=60.0),
            SEP,
            dwell=DWELL,
            planner=PLANNER,
            paths=paths,
            breakdowns=(Breakdown(name, at, 20.0),),
            join_headings=True,
        )
    )
    return out


def test_every_join_keeps_the_heading(shifts):
    n = 0
    for plan in shifts:
        assert all(t.dropped is not None for t in plan.tasks)
        assert plan.extra["dead_ends"] == 0
        joins = _joins(plan)
        worst = max((j[2] for j in joins), default=0.0)
        assert worst <= JOIN_ANGLE, max(joins, key=lambda j: j[2])
        n += len(joins)
    assert n >= 20  # after dwells at pickups and drops, at docks, and at the brake


def _broken(plan) -> str:
    return plan.breakdowns[0].robot


def test_every_trip_passes_the_checker_from_its_pose(shifts):
    for plan in shifts:
        for trips in plan.trips:
            arrived = None
            for tr in trips:
                path = tr.trajectory.path
                ends = _ends(path)
                if ends is None:
                    continue
                report = check_path(path, SCENE, (path.start, path.end), start_heading=arrived)
                assert report.ok, report
                arrived = ends[1]


def test_the_broken_robot_leaves_its_brake_point_along_its_heading(shifts):
    plan = shifts[-1]
    name = _broken(plan)
    trips = plan.trips[[r.name for r in plan.robots].index(name)]
    k = next(i for i, tr in enumerate(trips) if tr.partial)
    # the braked part ends mid-path and the next trip sets out from there, on its heading
    assert trips[k + 1].trajectory.path.start == pytest.approx(trips[k].trajectory.path.end, abs=1e-9)
    jump = [j for j in _joins(plan) if j[0] == name and j[1] == k + 1]
    assert jump and jump[0][2] <= JOIN_ANGLE


def test_no_turn_on_the_spot_in_physics():
    """A shift of plan_shift driven in pymunk: no trip begins with a turn on the spot, and the
    picks and drops happen within a few control ticks of the plan."""
    robots = [ShiftRobot(f"a{k + 1}", d, SCENE.point(d)) for k, d in enumerate(("d1", "d3"))]
    faces = ("r00s", "r01n", "r10n")
    tasks = [
        Task(f"t{i}", p, s, SCENE.point(p), SCENE.point(s), 8.0 * i)
        for i, (p, s) in enumerate(zip(faces, ("st1", "st2", "st1")))
    ]
    plan = plan_shift(SCENE, robots, tasks, SEP, dwell=DWELL, planner=PLANNER, join_headings=True)
    run = simulate_shift(plan, trace_stride=6, parked_stride=60)
    assert run.completed == len(tasks) and run.clean
    assert sum(r.turns_on_spot for r in run.robots) == 0
    assert len(_joins(plan)) >= 2 * len(tasks)
    lag = np.array([[t.picked - t.planned_picked, t.dropped - t.planned_dropped] for t in run.tasks])
    assert np.abs(lag).max() < 0.5, lag
