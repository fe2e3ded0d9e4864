"""The shift planner (planner/fleet/shift.py): separation, task order, assignment, breakdowns, the bound."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from arcpath.planner.fleet.shift import (
    PathLengths,
    greedy_assignment,
    hungarian_assignment,
    plan_shift,
    shift_conflict,
    shift_lower_bound,
    shift_trajectory,
)
from arcpath.planner.fleet.sipp import (
    FleetParams,
    FleetRobot,
    PlannedLeg,
    Trajectory,
    drive_timing,
    first_conflict,
    fixed_motion,
    search_path,
)
from arcpath.planner.fleet.tasks import Breakdown, ShiftRobot, Task, Trip
from arcpath.planner.geometry import Line, Path
from arcpath.planner.plan import Planner
from arcpath.planner.profile import segment_limits
from arcpath.planner.scene import PolygonObstacle, Scene

SEP = 6.0
DWELL = 5.0


def _floor() -> tuple[Scene, list[str], list[str], list[str]]:
    """A small warehouse: 2 x 2 racks 40 x 10 u with a pick face north and south of each, two
    stations on the top wall, three docks on the side walls (clearance 3, turn radius 12)."""
    obstacles, points, faces = [], [], []
    for r in range(2):
        for c in range(2):
            x0, y0 = 50.0 + 70.0 * c, 45.0 + 50.0 * r
            obstacles.append(
                PolygonObstacle(f"rack{r}{c}", ((x0, y0), (x0 + 40, y0), (x0 + 40, y0 + 10), (x0, y0 + 10)))
            )
            for side, y in (("s", y0 - 6.0), ("n", y0 + 16.0)):
                points.append((f"r{r}{c}{side}", (x0 + 20.0, y)))
                faces.append(f"r{r}{c}{side}")
    stations = ["st1", "st2"]
    points += [("st1", (80.0, 150.0)), ("st2", (150.0, 150.0))]
    docks = ["d1", "d2", "d3"]
    points += [("d1", (10.0, 40.0)), ("d2", (10.0, 80.0)), ("d3", (200.0, 40.0))]
    scene = Scene(
        "small warehouse", (0.0, 0.0, 210.0, 165.0), 3.0, 12.0, points=tuple(points), obstacles=tuple(obstacles)
    )
    return scene, docks, faces, stations


SCENE, DOCKS, FACES, STATIONS = _floor()
PLANNER = Planner(SCENE)
ROBOTS = [ShiftRobot(f"a{k + 1}", d, SCENE.point(d)) for k, d in enumerate(DOCKS)]


def _tasks(seed: int, n: int = 6, span: float = 90.0) -> list[Task]:
    rng = np.random.default_rng(seed)
    rel = np.sort(rng.uniform(0.0, span, size=n))
    out = []
    for i in range(n):
        p = FACES[int(rng.integers(len(FACES)))]
        d = STATIONS[int(rng.integers(len(STATIONS)))]
        out.append(Task(f"t{i}", p, d, SCENE.point(p), SCENE.point(d), float(rel[i])))
    return out


@pytest.fixture(scope="module")
def plans():
    out = []
    for seed, assign in ((1, "hungarian"), (2, "greedy"), (3, "hungarian")):
        tasks = _tasks(seed)
        out.append((tasks, plan_shift(SCENE, ROBOTS, tasks, SEP, dwell=DWELL, assign=assign, planner=PLANNER)))
    return out


def _timeline(robot: ShiftRobot, trips, t: np.ndarray) -> np.ndarray:
    """Independent of shift_positions: each trip from its departure to the next one's, by a loop."""
    out = np.tile(np.asarray(robot.point, dtype=float), (t.size, 1))
    for k, tr in enumerate(trips):
        lo = tr.trajectory.depart
        hi = trips[k + 1].trajectory.depart if k + 1 < len(trips) else math.inf
        mask = (t >= lo) & (t < hi)
        out[mask] = tr.trajectory.points(t[mask])
    return out


def _least_distance(plan, step: float = 0.02, skip: str | None = None) -> float:
    """Least centre distance (u) over every pair of robots, sampled every ``step`` s (witness)."""
    end = max((tr.trajectory.arrive for trips in plan.trips for tr in trips), default=0.0) + 1.0
    t = np.arange(0.0, end, step)
    pos = [_timeline(r, trips, t) for r, trips in zip(plan.robots, plan.trips)]
    best = math.inf
    for i, j in itertools.combinations(range(len(pos)), 2):
        best = min(best, float(np.hypot(*(pos[i] - pos[j]).T).min()))
    return best


def _certified_pairs(plan) -> int:
    """Every pair of robots through first_conflict at the planning separation, each robot's trips
    joined into one trajectory (parked at its dock before them, at the last end after). Returns
    the pairs checked."""
    sep = plan.params.plan_separation(plan.separation)
    trajs = [shift_trajectory(r, trips) for r, trips in zip(plan.robots, plan.trips)]
    n = 0
    for a, b in itertools.combinations([t for t in trajs if t is not None], 2):
        assert first_conflict(a, b, sep, plan.params.dt) is None, (a.name, b.name)
        n += 1
    for (ra, ta), (rb, tb) in itertools.combinations(list(zip(plan.robots, plan.trips)), 2):
        assert shift_conflict(ra, ta, rb, tb, sep, plan.params.dt) is None
    return n


def test_every_pair_keeps_the_separation(plans):
    for _, plan in plans:
        sep = plan.params.plan_separation(SEP)
        assert _least_distance(plan) >= sep - 1e-6
        assert _certified_pairs(plan) == 3
        assert plan.extra["unresolved"] == 0


def _drive(robot: ShiftRobot, a, b, depart: float) -> Trip:
    path = Path((Line(a, b),))
    timing = drive_timing(OPEN.speed, OPEN.robot)(path)
    return Trip(
        robot.name,
        "to_dock",
        None,
        Trajectory(robot.name, path, (PlannedLeg(0.0, path.length, depart, timing),)),
        depart + timing.time,
    )


@pytest.mark.parametrize("gap", [0.3, -0.01])
def test_shift_conflict_counts_a_parked_robot_at_rest(gap):
    # b drives past a, parked, at a closest distance of sep + gap (between two samples); a leaves later
    sep, dt = 7.15, 0.1
    a = ShiftRobot("a", "pa", (100.0, 50.0 + sep + gap))
    b = ShiftRobot("b", "pb", (20.0, 50.0))
    ta = [_drive(a, a.point, (100.0, 95.0), 60.0)]
    tb = [_drive(b, b.point, (180.0, 50.0), 0.03)]  # passes x = 100 between samples
    found = shift_conflict(a, ta, b, tb, sep, dt)
    # a at rest: only b's 5 u/s count (sep + 0.25 u); sipp's first_conflict counts both (sep + 0.5 u)
    assert (found is None) == (gap > 0)
    whole = [Trajectory(r.name, t[0].trajectory.path, t[0].trajectory.legs) for r, t in ((a, ta), (b, tb))]
    assert first_conflict(whole[0], whole[1], sep, dt) is not None
    t = np.arange(0.0, 60.0, 0.001)
    witness = np.hypot(*(_timeline(a, ta, t) - _timeline(b, tb, t)).T).min()
    assert witness == pytest.approx(sep + gap, abs=1e-3)


@pytest.mark.parametrize("b_depart", [32.0, 15.0])
def test_goal_hold_asks_the_goal_free_only_for_the_stay(b_depart):
    # b crosses a's goal at b_depart + 8 s; a alone arrives in 20.25 s. Parked at its goal for ever
    # (the fleet's rule) a must wait until b has passed; asked to stay 5 s only, it goes at once
    # when b passes after the stay (40 s), and waits for b when b passes during it (23 s).
    params = FleetParams()
    goal = (120.0, 50.0)
    b = ShiftRobot("b", "pb", (120.0, 10.0))
    tb = [_drive(b, b.point, (120.0, 90.0), b_depart)]
    t = np.arange(0.0, 80.0, params.dt)
    table = _timeline(b, tb, t)
    fixed = [fixed_motion("b", table, 5.0)]
    me = FleetRobot("a", ("p", "g"), ((20.0, 50.0), goal))
    path = Path((Line((20.0, 50.0), goal),))
    timing = drive_timing(OPEN.speed, OPEN.robot)
    sep = params.plan_separation(SEP)
    forever = search_path(me, path, timing, fixed, sep, params, 100.0)
    brief = search_path(me, path, timing, fixed, sep, params, 100.0, goal_hold=50)
    assert forever is not None and brief is not None
    assert forever.arrive > b_depart + 8.0
    if b_depart > 30.0:
        assert brief.arrive == pytest.approx(20.25, abs=params.dt)
    # and the stay it was asked for is free: b is more than sep away for 5 s after the arrival
    during = (t >= brief.arrive) & (t <= brief.arrive + 5.0)
    assert np.hypot(*(table[during] - np.asarray(goal)).T).min() > sep


def test_trips_respect_release_order_dwell_and_chain(plans):
    for tasks, plan in plans:
        by_name = {t.name: t for t in tasks}
        assert plan.completed == len(tasks)
        for robot, trips in zip(plan.robots, plan.trips):
            assert trips and trips[-1].kind == "to_dock" and not trips[-1].partial
            assert math.dist(trips[-1].trajectory.path.end, robot.point) < 1e-6
            prev_end, prev_until, prev_arrive = robot.point, 0.0, 0.0
            for tr in trips:
                traj = tr.trajectory
                assert math.dist(traj.path.start, prev_end) < 1e-6  # chains in space
                assert traj.depart >= prev_until - 1e-9 and traj.depart >= prev_arrive - 1e-9  # and in time
                assert tr.dwell_until >= traj.arrive - 1e-9
                if tr.task is not None:
                    assert traj.depart >= by_name[tr.task].release - 1e-9
                if tr.kind != "to_dock" and not tr.partial:
                    assert tr.dwell_until == pytest.approx(traj.arrive + DWELL)
                prev_end, prev_until, prev_arrive = traj.path.end, tr.dwell_until, traj.arrive
        for rec in plan.tasks:
            trips = [tr for trips in plan.trips for tr in trips if tr.task == rec.name and not tr.partial]
            pick = [tr for tr in trips if tr.kind == "to_pickup"]
            drop = [tr for tr in trips if tr.kind == "to_drop"]
            assert len(pick) == 1 and len(drop) == 1
            assert math.dist(pick[0].trajectory.path.end, by_name[rec.name].pickup_point) < 1e-6
            assert math.dist(drop[0].trajectory.path.end, by_name[rec.name].drop_point) < 1e-6
            assert pick[0].robot == drop[0].robot == rec.robot
            assert rec.release <= rec.assigned <= pick[0].trajectory.depart + 1e-9
            assert rec.picked == pick[0].dwell_until <= drop[0].trajectory.depart + 1e-9
            assert rec.dropped == drop[0].dwell_until


def test_hungarian_matches_brute_force_and_greedy_is_no_better():
    rng = np.random.default_rng(7)
    worse = 0
    for _ in range(200):
        r, c = int(rng.integers(1, 5)), int(rng.integers(1, 5))
        cost = rng.uniform(0.0, 100.0, size=(r, c)).round(1)
        if rng.random() < 0.3:
            cost[rng.random((r, c)) < 0.2] = math.inf
        k = min(r, c)
        best = math.inf
        best_n = 0
        for rows in itertools.permutations(range(r), k):
            for cols in itertools.permutations(range(c), k):
                pairs = [(i, j) for i, j in zip(rows, cols) if math.isfinite(cost[i, j])]
                n = len(pairs)
                total = sum(cost[i, j] for i, j in pairs)
                if n > best_n or (n == best_n and total < best - 1e-9):
                    best, best_n = total, n
        hung = hungarian_assignment(cost)
        greedy = greedy_assignment(cost)
        for pairs in (hung, greedy):
            assert len({i for i, _ in pairs}) == len(pairs) == len({j for _, j in pairs})
            assert all(math.isfinite(cost[i, j]) for i, j in pairs)
        assert len(hung) == best_n
        assert sum(cost[i, j] for i, j in hung) == pytest.approx(best if best_n else 0.0)
        if len(greedy) == best_n:
            g = sum(cost[i, j] for i, j in greedy)
            assert g >= best - 1e-9
            worse += g > best + 1e-9
    assert worse > 0  # the instances tell them apart


def _moving_point(plan, robot: int):
    """A time (s) in the middle of the robot's first drive, its position then and its speed bound."""
    tr = next(tr for tr in plan.trips[robot] if tr.kind == "to_pickup")
    leg = tr.trajectory.legs[0]
    at = leg.depart + 0.5 * leg.timing.time
    return at, tr


def test_breakdown_robot_stays_others_keep_clear_all_done():
    tasks = _tasks(4, n=6, span=40.0)
    base = plan_shift(SCENE, ROBOTS, tasks, SEP, dwell=DWELL, planner=PLANNER)
    # a time when a1 is moving and another robot's commitment then (the trips of tasks assigned by
    # then) passes near where it is within 30 s
    t = np.arange(0.0, base.makespan, 0.5)
    pos = [_timeline(r, trips, t) for r, trips in zip(base.robots, base.trips)]
    sep = base.params.plan_separation(SEP)
    assigned = {r.name: r.assigned for r in base.tasks}

    def committed_by(j: int, when: float) -> float:
        """Until when (s) robot j's plan was committed at ``when``."""
        end = 0.0
        for tr in base.trips[j]:
            if tr.task is not None and assigned[tr.task] > when:
                break
            end = tr.dwell_until if tr.kind != "to_dock" else math.inf
        return end

    at = None
    for k in range(len(t) - 2):
        if np.hypot(*(pos[0][k + 1] - pos[0][k])) < 0.5:
            continue  # not moving
        for j in (1, 2):
            later = (t > t[k]) & (t < min(t[k] + 30.0, committed_by(j, t[k])))
            if later.any() and np.hypot(*(pos[j][later] - pos[0][k]).T).min() < sep - 0.5:
                at = float(t[k]) + 0.25
                break
        if at is not None:
            break
    assert at is not None
    duration = 30.0
    plan = plan_shift(
        SCENE, ROBOTS, tasks, SEP, dwell=DWELL, planner=PLANNER, breakdowns=[Breakdown("a1", at, duration)]
    )
    assert plan.extra["braked"] >= 1 and plan.extra["breakdown_replans"] >= 1
    # it brakes at each segment's acceleration bound: stopped within v / a s and v^2 / (2 a) u of
    # where it was at ``at`` (the documented bound), then does not move until the repair
    where = _timeline(base.robots[0], base.trips[0], np.array([at]))[0]
    tr = next(tr for tr in base.trips[0] if tr.trajectory.depart <= at < tr.trajectory.arrive)
    v = tr.trajectory.v_max
    a_min = min(lim.accel for lim in segment_limits(tr.trajectory.path, SCENE.speed, SCENE.robot))
    ts = np.arange(at + v / a_min, at + duration, 0.05)
    still = _timeline(plan.robots[0], plan.trips[0], ts)
    assert np.abs(still - still[0]).max() < 1e-9
    assert 0.0 < math.dist(where, still[0]) <= v * v / (2.0 * a_min) + 1e-6
    assert _least_distance(plan) >= sep - 1e-6
    assert _certified_pairs(plan) == 3
    assert plan.extra["unresolved"] == 0
    assert plan.completed == len(tasks)
    assert plan.makespan >= plan.lower_bound


@pytest.mark.parametrize("reassign", [True, False])
def test_breakdown_before_the_pickup_gives_the_task_away_or_keeps_it(reassign):
    tasks = _tasks(4, n=6, span=40.0)
    base = plan_shift(SCENE, ROBOTS, tasks, SEP, dwell=DWELL, planner=PLANNER)
    trip = next(tr for tr in base.trips[0] if tr.kind == "to_pickup" and tr.trajectory.legs[0].timing.time > 2.0)
    leg = trip.trajectory.legs[0]
    at = leg.depart + 0.5 * leg.timing.time  # a1 is driving to the pickup of trip.task
    plan = plan_shift(
        SCENE,
        ROBOTS,
        tasks,
        SEP,
        dwell=DWELL,
        planner=PLANNER,
        breakdowns=[Breakdown("a1", at, 20.0)],
        reassign=reassign,
    )
    assert plan.extra["braked"] >= 1 and plan.extra["reopened"] == int(reassign)
    rec = next(r for r in plan.tasks if r.name == trip.task)
    if not reassign:
        assert rec.robot == "a1" and rec.picked > at + 20.0  # picked after the repair
    assert plan.completed == len(tasks) and plan.extra["unresolved"] == 0
    assert _least_distance(plan) >= plan.params.plan_separation(SEP) - 1e-6
    assert _certified_pairs(plan) == 3
    # the broken robot's cut trip is partial and nothing counts it as the pickup
    cut = [tr for tr in plan.trips[0] if tr.partial and tr.task == trip.task]
    assert cut and cut[0].trajectory.depart <= at <= cut[0].dwell_until
    assert rec.picked is not None and rec.picked >= rec.release


OPEN = Scene(
    "open", (0.0, 0.0, 300.0, 100.0), 1.0, 1.0, points=(("p", (20.0, 50.0)), ("q", (220.0, 50.0)), ("r", (120.0, 50.0)))
)


def _straight_time(length: float) -> float:
    """Rest to rest on a line by hand: the robot's 5 u/s, the wheels' 20 u/s^2 (below 0.8 * 400 / 10)."""
    v, a = 5.0, 20.0
    return length / v + v / a


def test_lower_bound_against_a_hand_computation():
    p, q, r = OPEN.point("p"), OPEN.point("q"), OPEN.point("r")
    tasks = [Task("x", "p", "q", p, q, 10.0), Task("y", "q", "r", q, r, 3.0), Task("z", "r", "p", r, p, 0.0)]
    t = [_straight_time(200.0), _straight_time(100.0), _straight_time(100.0)]
    assert t == [40.25, 20.25, 20.25]
    latest = max(10.0 + 40.25, 3.0 + 20.25, 0.0 + 20.25) + 2 * DWELL  # 60.25
    work = sum(t) + 6 * DWELL  # 110.75
    robots = [ShiftRobot("o", "r", r)]  # parked at task z's pickup: a trip of length 0 and its dwell
    plan = plan_shift(OPEN, robots, tasks, SEP, dwell=DWELL)
    assert plan.lower_bound == pytest.approx(max(latest, work / 1), abs=1e-6)  # 110.75: the work wins
    assert plan.makespan >= plan.lower_bound
    two = [ShiftRobot("o", "r", r), ShiftRobot("o2", "p", (20.0, 80.0))]
    assert shift_lower_bound(t, [10.0, 3.0, 0.0], DWELL, 2) == pytest.approx(60.25)  # latest: 60.25 > 55.375
    assert shift_lower_bound(t, [10.0, 3.0, 0.0], DWELL, 1) == pytest.approx(110.75)
    plan2 = plan_shift(OPEN, two, tasks, SEP, dwell=DWELL)
    assert plan2.lower_bound == pytest.approx(60.25, abs=1e-6)
    assert plan2.makespan >= plan2.lower_bound


def test_assignment_estimate_is_below_every_planned_path(plans):
    # PathLengths claims no line-arc path keeping the clearance is shorter: every planned trip's path
    lengths = PathLengths(SCENE)
    n = 0
    for _, plan in plans:
        for trips in plan.trips:
            for tr in trips:
                path = tr.trajectory.path
                if path.length > 0:
                    est = lengths.length(path.start, path.end)
                    assert est <= path.length + 1e-6
                    assert est >= 0.8 * path.length  # and close to it on this floor
                    n += 1
    assert n > 20
    assert PathLengths(OPEN).length((0.0, 0.0), (30.0, 40.0)) == pytest.approx(50.0)


def test_makespan_is_never_below_the_bound(plans):
    for _, plan in plans:
        assert plan.completed == len(plan.tasks)
        assert plan.makespan >= plan.lower_bound - 1e-9
        assert plan.lower_bound > 0


def test_until_leaves_tasks_undone():
    tasks = _tasks(5, n=4, span=10.0)
    plan = plan_shift(SCENE, ROBOTS[:1], tasks, SEP, dwell=DWELL, until=40.0, planner=PLANNER)
    assert any(r.dropped is None for r in plan.tasks)
    assert all(r.dropped is None or r.dropped <= 40.0 for r in plan.tasks)
    assert plan.makespan == math.inf


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="assignment rule"):
        plan_shift(SCENE, ROBOTS, [], SEP, dwell=DWELL, assign="nope", planner=PLANNER)
    with pytest.raises(ValueError, match="unknown robot"):
        plan_shift(SCENE, ROBOTS, [], SEP, dwell=DWELL, breakdowns=[Breakdown("zz", 1.0, 1.0)], planner=PLANNER)
    assert plan_shift(SCENE, ROBOTS, [], SEP, dwell=DWELL, planner=PLANNER, params=FleetParams()).lower_bound == 0.0
