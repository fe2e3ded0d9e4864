"""Fleet planning (planner.fleet, planner.fleet_io): certified conflicts, the loader, no-plan errors.

The conflict check is compared with a brute-force witness (the exact
trajectories sampled 50 times finer); the dependency rule's effect on a run
lives in tests/test_fleet_sim.py.
"""

from __future__ import annotations

import itertools
import math
import pathlib
from collections.abc import Sequence

import numpy as np
import pytest

from arcpath.planner.errors import EXIT_INPUT, EXIT_NO_PATH, NoPathError
from arcpath.planner.fleet import (
    FleetNoPlanError,
    FleetParams,
    FleetRobot,
    PlannedLeg,
    Trajectory,
    dependencies,
    drive_timing,
    first_conflict,
    give_way_width,
    paper_timing,
    path_points,
    plan_fleet,
    stop_points,
    sub_path,
)
from arcpath.planner.fleet_io import FleetError, load_fleet, parse_fleet
from arcpath.planner.geometry import Line, Path
from arcpath.planner.plan import Planner
from arcpath.planner.profile import drive_profile, drive_time
from arcpath.planner.robot import RobotParams
from arcpath.planner.scene import PolygonObstacle, Scene
from arcpath.planner.speed import SpeedLaw

from .common import build_path

SEED_FLEET = pathlib.Path(__file__).resolve().parent.parent / "scenes" / "cumcm2012.fleet.toml"
OPEN = Scene("open", (0.0, 0.0, 300.0, 300.0), 1.0, 1.0)


def _traj(name: str, path: Path, depart: float = 0.0) -> Trajectory:
    timing = paper_timing(OPEN.speed)
    return Trajectory(name, path, (PlannedLeg(0.0, path.length, depart, timing(path)),))


def _brute_min(a: Trajectory, b: Trajectory, step: float) -> float:
    t = np.arange(0.0, max(a.arrive, b.arrive) + 1.0, step)
    pa, pb = a.points(t), b.points(t)
    return float(np.hypot(pa[:, 0] - pb[:, 0], pa[:, 1] - pb[:, 1]).min())


def test_path_points_and_sub_path_match_the_path():
    p = build_path((5.0, 5.0), 0.3, [("line", 20.0), ("arc", 12.0, 1.2), ("line", 7.0), ("arc", 5.0, -2.0)])
    s = np.linspace(0.0, p.length, 97)
    got = path_points(p, s)
    want = np.array([p.point_at(x) for x in s])
    assert np.abs(got - want).max() < 1e-9
    part = sub_path(p, 13.0, 40.0)
    assert part.length == pytest.approx(27.0, abs=1e-9)
    for x in (0.0, 5.0, 27.0):
        assert part.point_at(x) == pytest.approx(p.point_at(13.0 + x), abs=1e-9)
    stops = stop_points(p, 10.0)
    assert stops[0] == 0.0 and stops[-1] == p.length and all(b - a <= 10.0 + 1e-9 for a, b in itertools.pairwise(stops))


def test_leg_timing_progress_and_time_at_are_inverse():
    p = build_path((0.0, 0.0), 0.0, [("line", 30.0), ("arc", 11.0, 1.0), ("line", 10.0)])
    tm = paper_timing(SpeedLaw())(p)
    assert tm.time == pytest.approx(30 / 5 + 11.0 / SpeedLaw().turn_limit(11.0) + 10 / 5)
    s = np.linspace(0.0, p.length, 50)
    assert np.abs(tm.progress(tm.time_at(s)) - s).max() < 1e-9


def test_drive_timing_is_the_robot_profile():
    p = build_path((0.0, 0.0), 0.0, [("line", 30.0), ("arc", 11.0, 1.0), ("line", 10.0)])
    law, robot = SpeedLaw(), RobotParams()
    tm = drive_timing(law, robot)(p)
    assert tm.time == pytest.approx(drive_time(p, law, robot), abs=1e-12)
    s = np.linspace(0.0, p.length, 50)
    assert np.abs(tm.progress(tm.time_at(s)) - s).max() < 1e-9
    prof = drive_profile(p, law, robot)
    t = np.linspace(0.0, tm.time, 40)
    assert np.abs(tm.progress(t) - np.array([prof.progress_at(x) for x in t])).max() < 1e-9


@pytest.mark.parametrize("seed", range(6))
def test_certified_check_never_misses_against_brute_force(seed):
    rng = np.random.default_rng(seed)
    hits = misses = 0
    for _ in range(25):
        a0, a1 = rng.uniform(20, 280, 2), rng.uniform(20, 280, 2)
        b0, b1 = rng.uniform(20, 280, 2), rng.uniform(20, 280, 2)
        a = _traj("a", Path((Line(tuple(a0), tuple(a1)),)), float(rng.uniform(0, 20)))
        b = _traj("b", Path((Line(tuple(b0), tuple(b1)),)), float(rng.uniform(0, 20)))
        sep = float(rng.uniform(3, 30))
        found = first_conflict(a, b, sep, dt=0.5)
        witness = _brute_min(a, b, 0.01)
        if found is None:
            misses += 1
            assert witness >= sep - 1e-9  # certified: no violation anywhere
        else:
            hits += 1
            assert found.distance < sep + 0.5 * (a.v_max + b.v_max) * 0.5 + 1e-9
        if witness < sep:
            assert found is not None
    assert hits and misses  # both outcomes exercised


def test_sample_gap_hides_a_violation_without_the_margin():
    # Two robots cross at right angles, closest at t = 10.25 s, between samples 0.5 s apart.
    a = _traj("a", Path((Line((98.75, 150.0), (200.0, 150.0)),)), 0.0)
    b = _traj("b", Path((Line((150.0, 98.75), (150.0, 200.0)),)), 0.0)
    # both reach (150, 150) at t = 10.25: a real collision between the samples 10.0 and 10.5
    assert _brute_min(a, b, 0.001) < 0.01
    t = np.arange(0, 30, 0.5)
    pa, pb = a.points(t), b.points(t)
    naive = np.hypot(pa[:, 0] - pb[:, 0], pa[:, 1] - pb[:, 1]).min()
    assert naive > 1.5  # sampling alone would pass a 1.5 u separation...
    assert first_conflict(a, b, 1.5, dt=0.5) is not None  # ...the certified check does not


def test_swap_on_the_seed_floor_takes_a_detour_and_keeps_the_separation(seed):
    o, a = seed.point("O"), seed.point("A")
    robots = [FleetRobot("r1", ("O", "A"), (o, a)), FleetRobot("r2", ("A", "O"), (a, o))]
    plan = plan_fleet(seed, robots, 6.0)
    t1, t2 = plan.trajectories
    assert first_conflict(t1, t2, 6.0, plan.params.dt) is None
    assert _brute_min(t1, t2, 0.05) >= 6.0
    assert t2.path.length > t1.path.length + 1.0 or t1.path.length > t2.path.length + 1.0  # one detours
    shortest = Planner(seed).plan([o, a]).path  # the shortest O->A, 471.0372 u
    assert shortest.length == pytest.approx(471.0372, abs=1e-4)
    fastest = Planner(seed).plan([o, a], objective="drive-time")  # a little longer, wider arcs, faster
    assert fastest.drive_time < drive_time(shortest, seed.speed, seed.robot) - 1.0
    assert plan.lower_bound == pytest.approx(fastest.drive_time, abs=1e-9)
    assert plan.lower_bound <= plan.makespan <= 1.25 * plan.lower_bound
    deps = dependencies(plan)
    assert {d.robot for d in deps} <= {"r1", "r2"}


def test_lower_bound_is_at_most_every_robots_solo_drive_time_plan():
    # The bound is each robot's fastest solo drive: no robot alone, planned for drive time, beats it.
    # (It used to be each robot's shortest path at its drive time: 231.12 s here, against 227.24 s
    # for agv3 alone on its drive-time path.)
    fleet = load_fleet(SEED_FLEET)
    planner = Planner(fleet.scene)
    plan = plan_fleet(fleet.scene, fleet.robots, fleet.separation, planner=planner)
    alone = [r.depart + planner.plan(r.points, objective="drive-time").drive_time for r in fleet.robots]
    for robot, solo, t in zip(fleet.robots, plan.solo, alone):
        assert robot.depart + solo <= t + 1e-9, robot.name
    assert plan.lower_bound <= max(alone) + 1e-9
    assert plan.sum_lower_bound <= sum(alone) + 1e-9
    assert plan.lower_bound <= plan.makespan and plan.sum_lower_bound <= plan.sum_of_times


@pytest.mark.parametrize(("route", "depart"), [(("A", "B"), 0.0), (("O", "C"), 7.5), (("B", "A"), 0.0)])
def test_one_robot_fleet_makespan_is_its_bound_and_its_drive_time_plan(seed, planner, route, depart):
    pts = tuple(seed.point(n) for n in route)
    plan = plan_fleet(seed, [FleetRobot("solo", route, pts, depart)], 6.0, planner=planner)
    alone = planner.plan(pts, objective="drive-time").drive_time  # A->B: 93.21 s (shortest path: 95.94 s)
    assert plan.makespan == pytest.approx(plan.lower_bound, abs=1e-9)
    assert plan.lower_bound == pytest.approx(depart + alone, abs=1e-9)
    assert plan.makespan <= plan.params.dt * math.ceil(depart / plan.params.dt - 1e-9) + alone + 1e-9


def test_crossing_robots_wait_rather_than_collide():
    robots = [
        FleetRobot("a", ("w", "e"), ((20.0, 150.0), (280.0, 150.0))),
        FleetRobot("b", ("s", "n"), ((150.0, 20.0), (150.0, 280.0))),
    ]
    plan = plan_fleet(OPEN, robots, 6.0, params=FleetParams(alternatives=0))
    a, b = plan.trajectories
    assert _brute_min(a, b, 0.02) >= 6.0
    # one of them waits (no alternatives allowed) and arrives later than alone
    assert max(a.arrive, b.arrive) > plan.lower_bound + 1.0
    deps = dependencies(plan)
    assert deps and all(d.left > 0 for d in deps)


def _corridor() -> Scene:
    # A dead-end corridor 5 u wide (clearance 2: one lane of centres), closed at x = 0 by the floor's edge.
    return Scene(
        "corridor",
        (0.0, 0.0, 200.0, 100.0),
        2.0,
        2.0,
        obstacles=(
            PolygonObstacle("below", ((0.0, 0.0), (120.0, 0.0), (120.0, 47.5), (0.0, 47.5))),
            PolygonObstacle("above", ((0.0, 52.5), (120.0, 52.5), (120.0, 100.0), (0.0, 100.0))),
        ),
    )


def test_dead_end_swap_has_no_plan_and_names_both_robots():
    robots = [
        FleetRobot("inner", ("i", "m"), ((10.0, 50.0), (60.0, 50.0))),
        FleetRobot("outer", ("m", "i"), ((60.0, 50.0), (10.0, 50.0))),
    ]
    with pytest.raises(FleetNoPlanError) as err:
        plan_fleet(_corridor(), robots, 6.0, params=FleetParams(max_wait=60.0, alternatives=1, restarts=2))
    assert err.value.exit_code == EXIT_NO_PATH
    assert set(err.value.robots) == {"inner", "outer"}
    assert "'inner'" in str(err.value) and "'outer'" in str(err.value)
    # it says what was searched, not that no plan exists
    assert "found by prioritised planning or its fallback search" in str(err.value)
    assert "one may still exist" in str(err.value) and "cannot reach" not in str(err.value)


def test_dead_end_with_one_robot_only_plans():
    robots = [FleetRobot("inner", ("i", "m"), ((10.0, 50.0), (60.0, 50.0)))]
    plan = plan_fleet(_corridor(), robots, 6.0)
    assert plan.makespan == pytest.approx(50.0 / 5.0 + 5.0 / 20.0, abs=1e-6)  # cruise, plus v / a to start and stop


GOOD = (
    'scene = "cumcm2012"\n[[robots]]\nname = "a"\nroute = ["O", "A"]\n'
    '[[robots]]\nname = "b"\nroute = [[100, 700], "O"]\ndepart = 2.5\n'
)


def test_loader_reads_a_good_file():
    fleet = parse_fleet(GOOD)
    assert fleet.separation == 6.0  # 2 * radius 2 + 2
    assert [r.name for r in fleet.robots] == ["a", "b"]
    assert fleet.robots[1].points[0] == (100.0, 700.0) and fleet.robots[1].depart == 2.5
    assert fleet.robots[1].route == ("100,700", "O")


BAD = [
    ("scene = 3\n", "scene", "expected a scene file"),
    ('scene = "nowhere.toml"\n', "scene", "no scene file"),
    ('robots = []\nscene = "cumcm2012"\n', "robots", "one or more"),
    ('scene = "cumcm2012"\ncolour = 1\n[[robots]]\nname="a"\nroute=["O","A"]\n', "colour", "unknown key"),
    ('scene = "cumcm2012"\nseparation = -1\n[[robots]]\nname="a"\nroute=["O","A"]\n', "separation", "> 0"),
    ('scene = "cumcm2012"\nseparation = true\n[[robots]]\nname="a"\nroute=["O","A"]\n', "separation", "number"),
    ('scene = "cumcm2012"\n[[robots]]\nname="a b"\nroute=["O","A"]\n', "robots[1].name", "letters"),
    ('scene = "cumcm2012"\n[[robots]]\nname="a"\nroute=["O"]\n', "robots[1].route", "2 to"),
    ('scene = "cumcm2012"\n[[robots]]\nname="a"\nroute=["O","Z"]\n', "robots[1].route[2]", "unknown point"),
    ('scene = "cumcm2012"\n[[robots]]\nname="a"\nroute=["O",[400,500]]\n', "robots[1].route[2]", "inside obstacle"),
    ('scene = "cumcm2012"\n[[robots]]\nname="a"\nroute=["O",[1,2,3]]\n', "robots[1].route[2]", "[x, y]"),
    ('scene = "cumcm2012"\n[[robots]]\nname="a"\nroute=["O","A"]\ndepart=-1\n', "robots[1].depart", ">= 0"),
    ('scene = "cumcm2012"\n[[robots]]\nname="a"\nroute=["O","A"]\nspeed=1\n', "robots[1].speed", "unknown key"),
    (
        'scene = "cumcm2012"\n[[robots]]\nname="a"\nroute=["O","A"]\n[[robots]]\nname="a"\nroute=["B","C"]\n',
        "robots[2].name",
        "duplicate",
    ),
    (
        'scene = "cumcm2012"\n[[robots]]\nname="a"\nroute=["O","A"]\n[[robots]]\nname="b"\nroute=[[3,3],"B"]\n',
        "robots[2].route",
        "start 4.243 apart",
    ),
    (
        'scene = "cumcm2012"\n[[robots]]\nname="a"\nroute=["O","A"]\n[[robots]]\nname="b"\nroute=["B",[302,300]]\n',
        "robots[2].route",
        "goal 2 apart",
    ),
    ('scene = "cumcm2012"\n[[robots]]\nname="a"\nroute=["O","O"]\n', "robots[1].route[2]", "repeats"),
    ('scene = "cumcm2012"\nseparation = 1.0\n[[robots]]\nname="a"\nroute=["O","A"]\n', "separation", "robot.radius"),
    ('scene = "cumcm2012"\nseparation = 4\n[[robots]]\nname="a"\nroute=["O","A"]\n', "separation", "overlap"),
    ('scene = "cumcm2012"\n[[robots]\n', "", "invalid TOML"),
    ('scene = "cumcm2012"\nrobots = [1]\n', "robots[1]", "expected a table"),
]


@pytest.mark.parametrize(("text", "field", "detail"), BAD)
def test_loader_rejects_bad_files_in_one_line(text, field, detail):
    with pytest.raises(FleetError) as err:
        parse_fleet(text, "f.toml")
    msg = str(err.value)
    assert "\n" not in msg and err.value.exit_code == EXIT_INPUT
    assert err.value.field == field and detail in msg, msg


def test_loader_survives_fuzzed_files():
    rng = np.random.default_rng(7)
    alphabet = list('[]{}=",.\n 0123456789abcnamerouteschdpt-') + ['"O"', '"A"', "[[robots]]", "scene", "route"]
    for _ in range(300):
        text = GOOD if rng.random() < 0.5 else ""
        cut = int(rng.integers(0, len(text) + 1)) if text else 0
        noise = "".join(rng.choice(alphabet) for _ in range(int(rng.integers(0, 30))))
        try:
            parse_fleet(text[:cut] + noise + text[cut:], "f.toml")
        except FleetError as err:
            assert "\n" not in str(err)
        except Exception as err:  # the scene's own loader error is fine too
            from arcpath.planner.errors import SceneError

            assert isinstance(err, SceneError), repr(err)


def test_params_are_checked():
    with pytest.raises(ValueError, match="FleetParams.dt"):
        FleetParams(dt=0.0)
    with pytest.raises(ValueError, match="FleetParams.restarts"):
        FleetParams(restarts=-1)
    with pytest.raises(ValueError, match="FleetParams.fallback_nodes"):
        FleetParams(fallback_nodes=-1)
    with pytest.raises(ValueError, match="FleetParams.fallback_seconds"):
        FleetParams(fallback_seconds=0.0)
    assert FleetParams().plan_separation(6.0) == pytest.approx(6.0 + 0.4 + 0.75)


def test_a_separation_inside_the_robot_body_is_refused_naming_both_fields(seed, tmp_path, capsys):
    # Radius 2: a separation of 1 used to be planned "conflict-free", and the bodies then collided.
    from arcpath.cli import main

    assert seed.robot.radius == 2.0
    robots = [FleetRobot("a", ("O", "A"), (seed.point("O"), seed.point("A")))]
    for sep in (1.0, 4.0):
        with pytest.raises(Exception) as err:
            plan_fleet(seed, robots, sep)
        assert err.value.exit_code == EXIT_INPUT  # type: ignore[attr-defined]
        assert "separation" in str(err.value) and "robot.radius" in str(err.value)
    assert parse_fleet(GOOD.replace("[[robots]]", "separation = 4.001\n[[robots]]", 1)).separation == 4.001
    (tmp_path / "f.toml").write_text(GOOD.replace("[[robots]]", "separation = 1.0\n[[robots]]", 1))
    assert main(["fleet", str(tmp_path / "f.toml"), "--no-rrd"]) == EXIT_INPUT
    out = capsys.readouterr().err.strip()
    assert "\n" not in out and "separation" in out and "robot.radius" in out, out


def _boxed() -> Scene:
    ring = (
        PolygonObstacle("w", ((100.0, 100.0), (110.0, 100.0), (110.0, 200.0), (100.0, 200.0))),
        PolygonObstacle("e", ((190.0, 100.0), (200.0, 100.0), (200.0, 200.0), (190.0, 200.0))),
        PolygonObstacle("s", ((100.0, 100.0), (200.0, 100.0), (200.0, 110.0), (100.0, 110.0))),
        PolygonObstacle("n", ((100.0, 190.0), (200.0, 190.0), (200.0, 200.0), (100.0, 200.0))),
    )
    return Scene("box", (0.0, 0.0, 300.0, 300.0), 2.0, 2.0, obstacles=ring)


def test_an_unreachable_goal_names_the_robot():
    robots = [
        FleetRobot("free", ("a", "b"), ((20.0, 20.0), (280.0, 20.0))),
        FleetRobot("boxed", ("c", "in"), ((20.0, 280.0), (150.0, 150.0))),
    ]
    with pytest.raises(NoPathError) as err:
        plan_fleet(_boxed(), robots, 6.0)
    assert err.value.exit_code == EXIT_NO_PATH
    assert str(err.value).startswith("robot 'boxed': ") and "in" in str(err.value)


# ----------------------------------------------------------------------------
# Instances prioritised planning used to give up on (exit 3), with hand-made lanes as witnesses
# ----------------------------------------------------------------------------


def _rect(name: str, x0: float, y0: float, x1: float, y1: float) -> PolygonObstacle:
    return PolygonObstacle(name, ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def _bay_corridor() -> Scene:
    """A corridor closed at both ends (the floor's edges), one lane wide (centres at y = 50 +- 0.5),
    with a passing bay on its north side: 7.5 u deeper for x in [100, 140], sloping back to the
    corridor's wall at x = 70 and 170. Room beside the lane: 8 u (centres up to y = 58)."""
    above = ((0.0, 53.5), (70.0, 53.5), (100.0, 61.0), (140.0, 61.0), (170.0, 53.5), (240.0, 53.5), (240.0, 100.0))
    return Scene(
        "bay",
        (0.0, 0.0, 240.0, 100.0),
        3.0,
        12.0,
        obstacles=(_rect("below", 0, 0, 240, 46.5), PolygonObstacle("above", (*above, (0.0, 100.0)))),
    )


def _two_lane_corridor() -> Scene:
    """A corridor closed at both ends, 14 u wide: centres in y in [46, 54], two lanes 8 u apart."""
    return Scene(
        "corridor",
        (0.0, 0.0, 240.0, 100.0),
        3.0,
        12.0,
        obstacles=(_rect("below", 0, 0, 240, 43), _rect("above", 0, 57, 240, 100)),
    )


def _robot(name: str, *pts: tuple[float, float]) -> FleetRobot:
    return FleetRobot(name, tuple(f"{name}{k}" for k in range(len(pts))), pts)


def _swap(hand: bool) -> list[FleetRobot]:
    west, east = (10.0, 50.0), (230.0, 50.0)
    via = ((135.0, 58.0), (105.0, 58.0)) if hand else ()
    return [_robot("west", west, east), _robot("east", east, *via, west)]


def _head_on(hand: bool) -> list[FleetRobot]:
    west, east = (10.0, 50.0), (230.0, 50.0)
    if not hand:
        return [_robot("west", west, east), _robot("east", east, west)]
    return [
        _robot("west", west, (60.0, 46.0), (180.0, 46.0), east),
        _robot("east", east, (180.0, 54.0), (60.0, 54.0), west),
    ]


def _jam(hand: bool) -> list[FleetRobot]:
    """Three robots at each end of the two-lane corridor, on its centre line 12 u apart; each
    drives to the place of the robot facing it at the other end."""
    xs = (10.0, 22.0, 34.0)
    out = []
    for k, x in enumerate(xs):
        a, b = (x, 50.0), (x + 196.0, 50.0)
        out.append(
            _robot(f"w{k + 1}", a, (x + 40.0, 46.0), (x + 156.0, 46.0), b) if hand else _robot(f"w{k + 1}", a, b)
        )
    for k, x in enumerate(xs):
        a, b = (x + 196.0, 50.0), (x, 50.0)
        out.append(
            _robot(f"e{k + 1}", a, (x + 156.0, 54.0), (x + 40.0, 54.0), b) if hand else _robot(f"e{k + 1}", a, b)
        )
    return out


def _brute_pairs_min(trajs: Sequence[Trajectory], step: float) -> float:
    """The least centre distance (u) of any two trajectories sampled every ``step`` s to the last arrival."""
    t = np.arange(0.0, max(tr.arrive for tr in trajs) + 1.0, step)
    pts = [tr.points(t) for tr in trajs]
    return min(float(np.hypot(*(pts[i] - pts[j]).T).min()) for i in range(len(pts)) for j in range(i + 1, len(pts)))


def _witness(planner: Planner, robots: Sequence[FleetRobot]) -> tuple[float, float]:
    """The hand-made plan: every robot on its lane-waypoint route's drive-time path, leaving at 0, no
    waits. Returns (its makespan s, its least centre distance u, brute force)."""
    scene = planner.scene
    timing = drive_timing(scene.speed, scene.robot)
    trajs = []
    for r in robots:
        path = planner.plan(r.points, objective="drive-time").path
        trajs.append(Trajectory(r.name, path, (PlannedLeg(0.0, path.length, 0.0, timing(path)),)))
    return max(t.arrive for t in trajs), _brute_pairs_min(trajs, 0.01)


INSTANCES = {
    # name: (the scene, the robots with or without the hand-made lanes)
    "swap with a passing bay": (_bay_corridor, _swap),
    "head-on in a two-lane corridor": (_two_lane_corridor, _head_on),
    "3+3 jam in a two-lane corridor": (_two_lane_corridor, _jam),
}


@pytest.mark.parametrize("name", list(INSTANCES))
def test_instances_prioritised_planning_gave_up_on_now_plan_apart_and_match_the_hand_lanes(name):
    # Each used to exit 3 ("robot 'east' cannot reach its goal without meeting 'west'"). Hand-made
    # lanes 8 u apart plan and pass; the planner now finds a plan as fast, within one departure step.
    make_scene, make_robots = INSTANCES[name]
    scene = make_scene()
    planner = Planner(scene)
    witness_makespan, witness_min = _witness(planner, make_robots(True))
    assert witness_min >= 8.0 - 1e-6  # the witness keeps its lanes 8 u apart
    plan = plan_fleet(scene, make_robots(False), 6.0, planner=planner)
    assert _brute_pairs_min(plan.trajectories, 0.01) >= plan.params.plan_separation(6.0) - 1e-9
    for a, b in itertools.combinations(plan.trajectories, 2):
        assert first_conflict(a, b, plan.params.plan_separation(6.0), plan.params.dt) is None
    assert plan.lower_bound <= plan.makespan <= witness_makespan + plan.params.wait_step
    if name.startswith("head-on"):  # the fallback's lanes: west keeps to the south, east to the north
        ys = [tr.points(np.linspace(0.0, tr.arrive, 200))[:, 1] for tr in plan.trajectories]
        assert min(ys[0]) < 46.5 and max(ys[1]) > 53.5
    print(
        f"{name}: makespan {plan.makespan:.2f} s, hand lanes {witness_makespan:.2f} s, bound {plan.lower_bound:.2f} s"
    )


def test_the_bay_swap_needs_only_the_room_the_separation_asks_for():
    # The give-way band is derived from the separation (the certified threshold 7.65 u + 0.1 u):
    # the bay's 8 u is enough without the fallback. With a bay 0.5 u shallower (7.5 u of room,
    # below the threshold) there is no plan.
    plan = plan_fleet(_bay_corridor(), _swap(False), 6.0, params=FleetParams(fallback_nodes=0))
    assert _brute_pairs_min(plan.trajectories, 0.01) >= plan.params.plan_separation(6.0)
    assert give_way_width(plan.params.plan_separation(6.0), 5.0, 5.0, 0.1) == pytest.approx(7.75)
    shallow = _bay_corridor()
    above = shallow.obstacles[1]
    shallow = shallow.with_changes(
        obstacles=(
            shallow.obstacles[0],
            PolygonObstacle("above", tuple((x, y - 0.5 if y == 61.0 else y) for x, y in above.vertices)),
        )
    )
    with pytest.raises(FleetNoPlanError):
        plan_fleet(shallow, _swap(False), 6.0, params=FleetParams(fallback_nodes=0))


def test_the_head_on_needs_the_fallback_and_giving_up_says_what_was_searched():
    scene = _two_lane_corridor()
    with pytest.raises(FleetNoPlanError) as err:
        plan_fleet(scene, _head_on(False), 6.0, params=FleetParams(fallback_nodes=0))
    msg = str(err.value)
    assert "found by prioritised planning" in msg and "fallback" not in msg and "one may still exist" in msg
    assert set(err.value.robots) == {"west", "east"}
