"""Hand-built shift plans for the shift's execution tests (the shift planner is not used here).

Each trip is planned alone with :func:`planner.fleet.plan_fleet` (one robot,
so its fastest path under the robot's exact drive timing) from the earliest
departure the chain allows, and chained into :class:`Trip` objects with the
dwell. The robots' lanes are far apart or their times are, so the chained
trips are conflict-free by construction (the execution's dependency rule
refuses a plan that is not). Units: u, s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from arcpath.planner.fleet import FleetParams, FleetRobot, PlannedLeg, Trajectory, drive_timing, plan_fleet, sub_path
from arcpath.planner.fleet.tasks import Breakdown, ShiftPlan, ShiftRobot, TaskRecord, Trip
from arcpath.planner.plan import Planner
from arcpath.planner.scene import Scene

SEPARATION = 6.0
DWELL = 2.0
OPEN = Scene("open", (0.0, 0.0, 300.0, 300.0), 3.0, 3.0)
PARAMS = FleetParams(alternatives=0)

#: (kind, task, point) of a robot's stops after its dock, in order.
Stops = Sequence[tuple[str, str | None, tuple[float, float]]]


def plan_trip(planner: Planner, name: str, a: tuple[float, float], b: tuple[float, float], depart: float) -> Trajectory:
    """The fastest trajectory of robot ``name`` from ``a`` to ``b`` leaving at ``depart`` (s)."""
    plan = plan_fleet(
        planner.scene, [FleetRobot(name, ("a", "b"), (a, b), depart)], SEPARATION, params=PARAMS, planner=planner
    )
    return plan.trajectories[0]


def chain(
    planner: Planner, name: str, dock: tuple[float, float], stops: Stops, depart: float = 0.0, dwell: float = DWELL
) -> list[Trip]:
    """A robot's trips through ``stops``: each leaves at the end of the dwell before it (``dwell``
    at a pickup or drop, none at the dock)."""
    trips: list[Trip] = []
    here, t = dock, depart
    for kind, task, point in stops:
        traj = plan_trip(planner, name, here, point, t)
        until = traj.arrive + (dwell if kind != "to_dock" else 0.0)
        trips.append(Trip(name, kind, task, traj, until))
        here, t = point, until
    return trips


def truncate(trip: Trip, at: float, duration: float, scene: Scene) -> tuple[Trip, Trip]:
    """A trip cut by a breakdown at ``at`` (s) for ``duration`` (s), as a shift planner re-plans it:
    the drive braked to rest at the wheels' acceleration from ``at`` (the time-optimal profile of the
    cut path, which brakes exactly there), standing until ``at + duration``; then the rest of the path
    from there. Both trips keep the kind and task."""
    traj = trip.trajectory
    assert len(traj.legs) == 1, "truncate handles one-leg trips"
    robot = scene.robot
    h = 1e-4
    s_at, s_next = (float(x) for x in traj.progress(np.array([at, at + h])))
    v = (s_next - s_at) / h
    s_stop = s_at + v * v / (2.0 * robot.wheel_max_accel)
    timing = drive_timing(scene.speed, robot)
    first = sub_path(traj.path, 0.0, s_stop)
    rest = sub_path(traj.path, s_stop, traj.path.length)
    cut = Trajectory(traj.name, first, (PlannedLeg(0.0, s_stop, traj.depart, timing(first)),))
    on = Trajectory(traj.name, rest, (PlannedLeg(0.0, rest.length, at + duration, timing(rest)),))
    assert cut.arrive <= at + duration
    return (
        Trip(trip.robot, trip.kind, trip.task, cut, at + duration),
        Trip(trip.robot, trip.kind, trip.task, on, on.arrive + (trip.dwell_until - traj.arrive)),
    )


def shift_plan(
    docks: dict[str, tuple[float, float]],
    trips: dict[str, list[Trip]],
    releases: dict[str, float],
    *,
    breakdowns: Sequence[Breakdown] = (),
    until: float = math.inf,
    unassigned: Sequence[str] = (),
    scene: Scene = OPEN,
    dwell: float = DWELL,
    plan_ms: dict[str, float] | None = None,
) -> ShiftPlan:
    """A :class:`ShiftPlan` of the robots ``docks`` (name -> dock point) driving ``trips``; the task
    records from the trips (picked / dropped: the dwell ends of the last trips to the pickup / drop)."""
    robots = tuple(ShiftRobot(n, f"dock-{n}", p) for n, p in docks.items())
    records = []
    for task, release in releases.items():
        mine = [tr for per in trips.values() for tr in per if tr.task == task]
        picks = [tr for tr in mine if tr.kind == "to_pickup"]
        drops = [tr for tr in mine if tr.kind == "to_drop"]
        records.append(
            TaskRecord(
                task,
                mine[0].robot if mine else None,
                release,
                release if mine else None,
                picks[-1].dwell_until if picks else None,
                drops[-1].dwell_until if drops else None,
                (plan_ms or {}).get(task, 1.0),
            )
        )
    for task in unassigned:
        records.append(TaskRecord(task, None, 0.0, None, None, None, 0.0))
    return ShiftPlan(
        scene,
        SEPARATION,
        PARAMS,
        dwell,
        robots,
        tuple(tuple(trips[r.name]) for r in robots),
        tuple(records),
        tuple(breakdowns),
        until,
        0.0,
        0.0,
    )


def two_lanes(planner: Planner) -> ShiftPlan:
    """Robot ``a`` serves two tasks along y = 100 and goes back to its dock (a half turn on the
    spot at the last drop); robot ``b`` one task along y = 200, released later. No interaction."""
    a_dock, b_dock = (20.0, 100.0), (20.0, 200.0)
    a = chain(
        planner,
        "a",
        a_dock,
        [
            ("to_pickup", "t1", (80.0, 100.0)),
            ("to_drop", "t1", (140.0, 100.0)),
            ("to_pickup", "t2", (200.0, 100.0)),
            ("to_drop", "t2", (260.0, 100.0)),
            ("to_dock", None, a_dock),
        ],
    )
    b = chain(planner, "b", b_dock, [("to_pickup", "t3", (120.0, 200.0)), ("to_drop", "t3", (240.0, 200.0))], 4.0)
    return shift_plan(
        {"a": a_dock, "b": b_dock},
        {"a": a, "b": b},
        {"t1": 0.0, "t2": 0.0, "t3": 3.0},
        plan_ms={"t1": 12.0, "t2": 30.0, "t3": 7.0},
    )


#: The breakdown cases: ``a`` drives east along y = 150 and stands 3 u short of x = BREAK_X; ``b`` drives
#: north along x = BREAK_X and passes ``a``'s stand.
BREAK_X = 150.0
BREAK_FOR = 20.0


def crossing(planner: Planner, planned: bool, gap: float = 2.0) -> ShiftPlan:
    """``a``'s drop trip east along y = 150 breaks down near x = BREAK_X for BREAK_FOR s.

    ``b`` picks up at (BREAK_X, 60) and drops at (BREAK_X, 270): its drop trip crosses y = 150 where
    ``a`` stands. With ``planned`` the plan knows the breakdown (``a``'s trip cut and continued after
    the repair, :func:`truncate`) and ``b`` is scheduled to enter the stretch ``a`` stands in ``gap`` s
    after ``a`` has left it. Without, the plan has ``a`` pass the crossing on time and ``b`` after
    it, so in physics ``b`` arrives while ``a`` still stands there: it must wait at its gate.
    """
    a_dock, b_dock = (30.0, 150.0), (BREAK_X, 30.0)
    a = chain(planner, "a", a_dock, [("to_pickup", "ta", (50.0, 150.0)), ("to_drop", "ta", (270.0, 150.0))])
    drop = a[1].trajectory
    reach = PARAMS.exec_separation(SEPARATION) + PARAMS.cell
    # when a's centre is 3 u short of b's line, it breaks down: it stands where b must pass
    at = float(drop.time_at(np.array([BREAK_X - 3.0 - 50.0]))[0])
    cut, on = truncate(a[1], at, BREAK_FOR, planner.scene)
    if planned:
        a = [a[0], cut, on]
        # a is a cell beyond reach of b's line after the repair; b comes close gap s later
        x_stop = cut.trajectory.path.end[0]
        t_pass = float(on.trajectory.time_at(np.array([BREAK_X + reach + PARAMS.cell - x_stop]))[0]) + gap
    else:
        t_pass = float(drop.time_at(np.array([BREAK_X + reach + PARAMS.cell - 50.0]))[0]) + gap
    b_pick = (BREAK_X, 60.0)
    b0 = chain(planner, "b", b_dock, [("to_pickup", "tb", b_pick)])
    if not planned:
        # b sets out for its drop 1 s into the breakdown (its dependencies are found then, with a
        # standing short of the crossing): its pickup trip leaves that much later
        b0 = chain(planner, "b", b_dock, [("to_pickup", "tb", b_pick)], round(at + 1.0 - b0[0].dwell_until, 1))
    # b's drop trip leaves so that it comes within reach (and a cell) of a's line at t_pass
    probe = plan_trip(planner, "b", b_pick, (BREAK_X, 270.0), 0.0)
    lead = float(probe.time_at(np.array([150.0 - 60.0 - reach - PARAMS.cell]))[0])
    depart = max(t_pass - lead, b0[0].dwell_until)
    b1 = plan_trip(planner, "b", b_pick, (BREAK_X, 270.0), depart)
    b = [*b0, Trip("b", "to_drop", "tb", b1, b1.arrive + DWELL)]
    return shift_plan(
        {"a": a_dock, "b": b_dock},
        {"a": a, "b": b},
        {"ta": 0.0, "tb": 0.0},
        breakdowns=[Breakdown("a", at, BREAK_FOR)],
    )


def late_crosser(planner: Planner) -> ShiftPlan:
    """``a`` sets out east along y = 150 at about 6 s; ``b`` crosses its line at x = 200 going north,
    planned ahead of ``a`` (it clears the crossing about 5 s before ``a`` comes within reach), but
    ``b`` breaks down 3 u short of ``a``'s line for BREAK_FOR s. ``a``'s dependency on ``b`` was due
    when ``a`` set out, long before: ``a`` must wait for ``b`` at its gate."""
    reach = PARAMS.exec_separation(SEPARATION) + PARAMS.cell
    x_cross = 200.0
    a = chain(planner, "a", (30.0, 150.0), [("to_pickup", "ta", (50.0, 150.0)), ("to_drop", "ta", (270.0, 150.0))])
    t_a_near = float(a[1].trajectory.time_at(np.array([x_cross - reach - PARAMS.cell - 50.0]))[0])
    b0 = chain(planner, "b", (x_cross, 30.0), [("to_pickup", "tb", (x_cross, 60.0))])
    probe = plan_trip(planner, "b", (x_cross, 60.0), (x_cross, 270.0), 0.0)
    clear = float(probe.time_at(np.array([150.0 + reach + PARAMS.cell - 60.0]))[0])
    depart = max(round(t_a_near - 5.0 - clear, 1), b0[0].dwell_until)
    b1 = plan_trip(planner, "b", (x_cross, 60.0), (x_cross, 270.0), depart)
    at = float(b1.time_at(np.array([150.0 - 3.0 - 60.0]))[0])
    b = [*b0, Trip("b", "to_drop", "tb", b1, b1.arrive + DWELL)]
    return shift_plan(
        {"a": (30.0, 150.0), "b": (x_cross, 30.0)},
        {"a": a, "b": b},
        {"ta": 0.0, "tb": 0.0},
        breakdowns=[Breakdown("b", at, BREAK_FOR)],
    )
