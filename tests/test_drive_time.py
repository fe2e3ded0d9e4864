"""The physics run takes what the plan says: sim time against ``drive_time``.

The five seed tasks (|sim / drive_time - 1| <= 0.2 %) are checked by
tests/test_demo.py, which simulates them anyway; here: random floors, very
slow arcs and short legs (<= 0.5 %), the stall check that knows the plan,
the wheels capping the speed law, the robot's footprint against the
clearance, and ``--objective drive-time``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.controllers import PursuitParams
from arcpath.planner.errors import EXIT_INPUT, EXIT_OK
from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.plan import Planner
from arcpath.planner.profile import drive_time
from arcpath.planner.robot import RobotParams
from arcpath.planner.scene import Scene
from arcpath.planner.speed import SpeedLaw
from arcpath.sim import SimParams, simulate
from arcpath.sim.monitors import StallMonitor
from arcpath.sim.types import END_GOAL

from .common import SEED_SCENE, build_path, run_arcpath, seed_scene, strict_json

EMPTY = Scene("empty", (-500.0, -500.0, 500.0, 500.0), 2.5, 0.0)

#: The goal on random floors, slow arcs and short legs.
GOAL = 0.005


def _agrees(scene: Scene, path) -> float:
    r = simulate(scene, path)
    assert r.clean and r.end_reason == END_GOAL, r.end_detail
    assert r.drive_time == pytest.approx(drive_time(path, scene.speed, scene.robot))
    return r.time / r.drive_time - 1.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_floors_take_their_drive_time(seed):
    floor = random_scene(RandomSceneParams(obstacles=12, seed=seed, size=300.0))
    plan = Planner(floor).plan([floor.point("O"), floor.point("Z")], labels=("O", "Z"))
    assert any(getattr(s, "radius", None) for s in plan.path.segments)  # the path turns
    assert abs(_agrees(floor, plan.path)) <= GOAL


SLOW = {
    # v(8.5) = 0.25 u/s, v(9) = 0.65 u/s: the paper's model is 1-4 % off on these
    "slow arc r8.5": [("line", 2.0), ("arc", 8.5, 0.6), ("line", 2.0)],
    "slow S r9": [("line", 3.0), ("arc", 9.0, 0.5), ("arc", 9.0, -0.5), ("line", 3.0)],
    "r10 U-turn": [("line", 10.0), ("arc", 10.0, math.pi), ("line", 10.0)],
}
SHORT = {
    "leg 0.5 u": [("line", 0.5)],
    "leg 2.6 u": [("line", 2.6)],
    "leg 1 u with a bend": [("line", 0.5), ("arc", 12.0, 0.04)],
}


@pytest.mark.parametrize("name", list(SLOW) + list(SHORT))
def test_slow_arcs_and_short_legs_take_their_drive_time(name):
    path = build_path((0.0, 0.0), 0.3, {**SLOW, **SHORT}[name])
    assert abs(_agrees(EMPTY, path)) <= GOAL


def test_a_crawling_arc_is_not_a_stall():
    # v(6) = 0.0083 u/s: 0.04 u in 5 s, which a "0.05 u in 5 s" rule called stuck. (At this speed a
    # millimetre of tracking error is a tenth of a second: the run keeps to its plan within 10 %.)
    path = build_path((0.0, 0.0), 0.0, [("line", 0.5), ("arc", 6.0, 0.04), ("line", 0.5)])
    r = simulate(EMPTY, path)
    assert r.clean and r.end_reason == END_GOAL
    assert abs(r.time / r.drive_time - 1.0) <= 0.1
    on_arc = (r.trace.progress > 0.52) & (r.trace.progress < 0.72)
    t, s = r.trace.t[on_arc], r.trace.progress[on_arc]
    assert t[-1] - t[0] > 20.0
    five = np.searchsorted(t, t + 5.0)
    ok = five < t.size
    assert (s[five[ok]] - s[ok]).max() < 0.05  # never 0.05 u of progress in any 5 s


def test_the_stall_check_measures_the_lag_behind_the_schedule():
    path = build_path((0.0, 0.0), 0.0, [("line", 40.0)])
    from arcpath.planner.profile import drive_profile

    prof = drive_profile(path, EMPTY.speed, RobotParams())
    watch = StallMonitor(prof, 5.0)
    assert watch.lag(prof.time_at(20.0), 20.0) == pytest.approx(0.0)
    assert watch.update(prof.time_at(20.0) + 4.9, 20.0) is None
    found = watch.update(prof.time_at(20.0) + 5.1, 20.0)
    assert found == "5.1 s behind the plan's drive profile (allowed 5 s)"


def test_wheels_slower_than_the_straight_speed_cap_the_plan_and_the_run():
    scene = seed_scene().with_changes(speed=SpeedLaw(straight=15.0))
    plan = Planner(scene).plan([scene.point("O"), scene.point("A")], labels=("O", "A"))
    assert plan.time == pytest.approx(plan.length / 15.0, rel=0.05)  # the paper's model: 15 u/s
    # The wheels top out at 7.5 u/s: the drive time is for 7.5 u/s on the lines.
    assert plan.drive_time > plan.length / 7.5
    r = simulate(scene, plan.path, sim=SimParams())
    assert r.clean and abs(r.time / plan.drive_time - 1.0) <= GOAL
    assert r.trace.wheel_left.max() <= 7.5 + 1e-9 and r.trace.speed.max() <= 7.5 + 1e-6


def test_objective_drive_time_picks_the_geometry_the_robot_drives_fastest():
    scene = seed_scene()
    planner = Planner(scene)
    pts = [scene.point("O"), scene.point("A")]
    chosen = planner.plan(pts, objective="drive-time")
    shortest, fastest = planner.plan(pts, objective="length"), planner.plan(pts, objective="time")
    for other in (shortest, fastest):
        assert chosen.drive_time <= drive_time(other.path, scene.speed, scene.robot) + 1e-12
    assert chosen.drive_time == pytest.approx(drive_time(chosen.path, scene.speed, scene.robot))
    assert chosen.objective == "drive-time" and chosen.to_json()["drive_time"] == chosen.drive_time
    # Slow, weak wheels: the choice is made for them (their joint windows, their caps), and it holds.
    crawler = scene.with_changes(robot=RobotParams(wheel_max_speed=2.0, wheel_max_accel=1.0))
    slow = Planner(crawler).plan(pts, objective="drive-time")
    for objective in ("length", "time"):
        other = Planner(crawler).plan(pts, objective=objective)
        assert slow.drive_time <= drive_time(other.path, crawler.speed, crawler.robot) + 1e-12


def _scene_file(tmp_path, extra: str) -> str:
    text = SEED_SCENE.read_text(encoding="utf-8").replace("[points]", extra + "\n[points]", 1)
    path = tmp_path / "robot.toml"
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_a_footprint_wider_than_the_clearance_plans_but_does_not_simulate(tmp_path):
    scene = _scene_file(tmp_path, "[robot]\nradius = 10.5\n")  # the seed's clearance is 10
    rc, out, err = run_arcpath(["plan", "--scene", scene, "--route", "O", "A", "--json"])
    assert rc == EXIT_OK and strict_json(out)["length"] == pytest.approx(471.0372, abs=1e-3)
    rc, out, err = run_arcpath(["simulate", "--scene", scene, "--route", "O", "A", "--no-rrd"])
    assert rc == EXIT_INPUT and out == ""
    assert err == (
        f"arcpath simulate: {scene}: clearance: 10 is not above robot.radius 10.5: the robot's footprint "
        "would reach the obstacles (raise clearance or lower robot.radius to simulate)\n"
    )


def test_plan_json_carries_drive_time_next_to_time(tmp_path):
    scene = _scene_file(tmp_path, "[robot]\nwheel_max_accel = 5\n")
    _, out, _ = run_arcpath(["plan", "--scene", scene, "--route", "O", "A", "--json"])
    data = strict_json(out)
    assert data["time"] == pytest.approx(96.0176, abs=1e-3)  # the paper's model is the robot's no matter
    # Start and stop at 5 u/s^2 (0.5 s each over a ramp) and brake for the arc: 5/2/5 + ... > 0.5 s more.
    assert data["drive_time"] == pytest.approx(
        drive_time(
            Planner(seed_scene()).plan([seed_scene().point("O"), seed_scene().point("A")]).path,
            SpeedLaw(),
            RobotParams(wheel_max_accel=5.0),
        )
    )
    assert data["drive_time"] > data["time"] + 0.5


def test_a_robot_that_stops_on_the_floor_corner_touches_no_wall():
    # The seed tour ends at O = (0, 0), the corner of the bounds: the robot stops on the boundary.
    scene = Scene("corner", (0.0, 0.0, 100.0, 100.0), 2.5, 0.0)
    path = build_path((30.0, 40.0), math.atan2(-40.0, -30.0), [("line", 50.0)])
    assert path.end == pytest.approx((0.0, 0.0))
    r = simulate(scene, path)
    assert r.clean and r.collisions == 0
    assert math.hypot(*r.events_of("goal")[0].position) <= 1e-3
    # undisturbed, the goal is not moved off the corner (tests/test_pose_filter.py moves it)
    assert r.trace.x.tolist() == simulate(scene, path, pursuit=PursuitParams(edge_margin=0.0)).trace.x.tolist()


def test_the_sweep_drives_the_scene_robot_with_the_case_overrides_on_top(tmp_path):
    from arcpath.sweep.cases import Case
    from arcpath.sweep.rows import run_case

    scene_file = _scene_file(tmp_path, "[robot]\nwheel_max_speed = 4.0\nradius = 1.5\n")
    plain = run_case(Case(scene=scene_file, route=("O", "30,20")))
    tuned = run_case(Case(scene=scene_file, route=("O", "30,20"), robot={"wheel_max_accel": 5.0}))
    scene = seed_scene()
    path = Planner(scene).plan([scene.point("O"), (30.0, 20.0)]).path
    assert plain["status"] == tuned["status"] == "ok" and plain["clean"] and tuned["clean"]
    assert plain["drive_time"] == pytest.approx(drive_time(path, SpeedLaw(), RobotParams(wheel_max_speed=4.0)))
    assert tuned["drive_time"] == pytest.approx(
        drive_time(path, SpeedLaw(), RobotParams(wheel_max_speed=4.0, wheel_max_accel=5.0))
    )
    for row in (plain, tuned):
        assert abs(row["sim_time"] / row["drive_time"] - 1.0) <= GOAL


#: Robots of the sweep (issue 22, item 8): the extremes of wheel_max_accel 1-50, track_width 1-40 and
#: of the drives (F / m from 400 down to 0.25 u/s^2, a footprint of radius 9 whose moment is 20 times
#: the default), alone and together.
SWEEP = {
    "a_w 1": RobotParams(wheel_max_accel=1.0),
    "a_w 50": RobotParams(wheel_max_accel=50.0),
    "b 1": RobotParams(track_width=1.0),
    "b 40": RobotParams(track_width=40.0),
    "mass 1": RobotParams(mass=1.0),
    "mass 1600": RobotParams(mass=1600.0),
    "force 5": RobotParams(drive_force=5.0),
    "radius 9": RobotParams(radius=9.0),
    "torque 10": RobotParams(drive_torque=10.0),
    "a_w 1, b 40, mass 400, radius 9": RobotParams(wheel_max_accel=1.0, track_width=40.0, mass=400.0, radius=9.0),
    "a_w 50, b 1, mass 400": RobotParams(wheel_max_accel=50.0, track_width=1.0, mass=400.0),
}

#: A line into a radius-10 arc, an S-bend out of it and a line: every kind of curvature step.
SWEEP_PATH = [("line", 10.0), ("arc", 10.0, 1.5), ("arc", 10.0, -1.5), ("line", 10.0)]


@pytest.mark.parametrize("name", list(SWEEP))
def test_every_robot_of_the_sweep_takes_its_drive_time(name):
    robot = SWEEP[name]
    scene = EMPTY.with_changes(clearance=10.0, robot=robot)
    path = build_path((0.0, 0.0), 0.3, SWEEP_PATH)
    r = simulate(scene, path)
    assert r.clean and r.end_reason == END_GOAL, r.end_detail
    assert r.drive_time == pytest.approx(drive_time(path, scene.speed, robot))
    assert abs(r.time / r.drive_time - 1.0) <= GOAL, (name, r.time, r.drive_time)


def test_a_robot_slow_to_accelerate_drives_a_plan_round_a_box_in_its_drive_time():
    # the floor: with wheel_max_accel = 2 the run stalled at 213.8 of 401.8 u
    from arcpath.planner.scene import PolygonObstacle

    box = Scene(
        "box",
        (0.0, 0.0, 300.0, 300.0),
        10.0,
        10.0,
        points=(("O", (20.0, 20.0)), ("Z", (280.0, 260.0))),
        obstacles=(PolygonObstacle("box", ((100.0, 80.0), (200.0, 80.0), (200.0, 180.0), (100.0, 180.0))),),
        robot=RobotParams(wheel_max_accel=2.0),
    )
    plan = Planner(box).plan([box.point("O"), box.point("Z")], labels=("O", "Z"))
    assert abs(_agrees(box, plan.path)) <= GOAL


def test_simulate_refuses_what_the_controller_cannot_follow_at_all(tmp_path):
    from arcpath.planner.errors import UnsupportedError

    # a kink: min_turn_radius 0 turns on the spot at the waypoint (the run was a tracking fault at 47.5 s)
    kink = tmp_path / "kink.toml"
    kink.write_text(
        "bounds=[0,0,300,300]\nclearance=10.0\nmin_turn_radius=0.0\npoints={O=[20,20],Z=[280,260]}\n"
        'obstacles=[{name="box",polygon=[[100,80],[200,80],[200,180],[100,180]]}]\n',
        encoding="utf-8",
    )
    rc, out, err = run_arcpath(["simulate", "--scene", str(kink), "--route", "O", "250,40", "Z", "--no-rrd"])
    assert rc == EXIT_INPUT and out == ""
    assert err == (
        "arcpath simulate: cannot simulate: the path turns on the spot by 77.3 deg at (250, 40): the controller "
        "cannot follow a kink (plan with min_turn_radius > 0 to simulate)\n"
    )
    # an arc at 5e-304 u/s (turn_a = 1000 on the shortest path): a run that would not end
    slow = seed_scene().with_changes(speed=SpeedLaw(turn_a=1000.0))
    plan = Planner(slow).plan([slow.point("O"), slow.point("A")])
    with pytest.raises(UnsupportedError, match=r"drive time is 1\.\d+e\+30\d s, .* a run that would not end"):
        simulate(slow, plan.path)
    # the same floor at the time objective is driven round a wide arc: it simulates
    assert Planner(slow).plan([slow.point("O"), slow.point("A")], objective="time").time < 100.0
