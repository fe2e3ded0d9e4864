"""Physics simulation: world, monitors and whole runs (pymunk)."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
import shapely

from arcpath.controllers import PursuitParams, project_progress
from arcpath.planner.geometry import Line, Path
from arcpath.planner.profile import drive_time
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.speed import SpeedLaw, path_time
from arcpath.planner.tolerances import SPEED_TOL
from arcpath.sim import STEP_KEYS, RobotParams, SimParams, simulate
from arcpath.sim.monitors import (
    ObstacleIndex,
    cross_track_errors,
    episode_starts,
    invalid_state,
    turn_overspeed,
)
from arcpath.sim.types import END_GOAL, END_ROLLOVER, END_STALLED, END_TIME_LIMIT, END_TRACKING, Event
from arcpath.sim.world import WALL_NAME, World, convex_pieces
from tests.common import build_path, seed_scene, square_wrap_path

LAW = SpeedLaw()
FLOOR = (-1000.0, -1000.0, 1000.0, 1000.0)
EMPTY = Scene("empty", FLOOR, 10.0, 10.0)


def _s_curve():
    return build_path(
        (0.0, 0.0),
        0.0,
        [("line", 50.0)] + [("arc", 12.0, (-1) ** i * math.pi / 2) for i in range(10)] + [("line", 50.0)],
    )


def _one_arc():
    return build_path((0.0, 0.0), 0.0, [("line", 100.0), ("arc", 10.0, math.pi / 2), ("line", 100.0)])


def _square_scene():
    return Scene(
        "square",
        (0.0, 0.0, 300.0, 300.0),
        10.0,
        10.0,
        obstacles=(PolygonObstacle("square", ((100, 100), (120, 100), (120, 120), (100, 120))),),
    )


def _arc_mask(trace, path: Path, radius: float) -> np.ndarray:
    """Steps whose progress lies on an arc of ``radius``."""
    mask = np.zeros(len(trace), dtype=bool)
    for seg, s0 in zip(path.segments, path.segment_starts):
        if getattr(seg, "radius", None) == radius:
            mask |= (trace.progress >= s0) & (trace.progress <= s0 + seg.length)
    return mask


# -- parameters ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "cls, bad",
    [
        (RobotParams, {"radius": 0.0}),
        (RobotParams, {"track_width": -4.0}),
        (RobotParams, {"wheel_max_speed": math.inf}),
        (RobotParams, {"elasticity": 2.0}),
        (SimParams, {"dt": 0.0}),
        (SimParams, {"dt": 1 / 240, "control_rate": 70.0}),
        (SimParams, {"speed_scale": 0.0}),
        (SimParams, {"batch_steps": 0}),
        (SimParams, {"time_limit": -1.0}),
    ],
)
def test_params_reject_bad_values(cls, bad):
    with pytest.raises(ValueError, match=cls.__name__):
        cls(**bad)


def test_robot_moment_defaults_to_a_disc():
    assert RobotParams(radius=2.0, mass=10.0).moment == pytest.approx(20.0)
    assert SimParams().substeps == 4


# -- world ----------------------------------------------------------------------------


@pytest.mark.parametrize("wheels", [(2.0, 3.0), (4.0, 1.5), (-1.0, 1.0)])
def test_constant_wheel_speeds_drive_the_closed_form_arc(wheels):
    vl, vr = wheels
    b = 4.0
    world = World(EMPTY, RobotParams(track_width=b), (3.0, -2.0, 0.3))
    world.set_wheel_targets(vl, vr)
    dt = 1.0 / 240.0
    for _ in range(240):  # ramp up to the set-points
        world.step(dt)
    assert (world.wheel_left, world.wheel_right) == (vl, vr)
    x0, y0, th0 = world.pose()
    n = 2400
    for _ in range(n):
        world.step(dt)
    T = n * dt
    v, om = 0.5 * (vl + vr), (vr - vl) / b
    if v == 0.0:
        xe, ye = x0, y0
    else:
        R = v / om
        xe = x0 + R * (math.sin(th0 + om * T) - math.sin(th0))
        ye = y0 - R * (math.cos(th0 + om * T) - math.cos(th0))
    x, y, th = world.pose()
    assert math.hypot(x - xe, y - ye) < 1e-5
    assert th == pytest.approx(th0 + om * T, abs=1e-9)
    assert world.body.velocity.length == pytest.approx(abs(v), abs=1e-9)
    assert world.body.angular_velocity == pytest.approx(om, abs=1e-12)


def test_wheel_slew_is_rate_limited():
    robot = RobotParams(wheel_max_accel=20.0)
    world = World(EMPTY, robot, (0.0, 0.0, 0.0))
    world.set_wheel_targets(5.0, 3.0)
    dt = 1.0 / 240.0
    world.step(dt)
    # The larger change (5 u/s) moves at the limit; the other in proportion.
    assert world.wheel_left == pytest.approx(20.0 * dt)
    assert world.wheel_right == pytest.approx(20.0 * dt * 3.0 / 5.0)
    world.set_wheel_targets(100.0, 100.0)  # clamped to the top speed
    for _ in range(240):
        world.step(dt)
    assert world.wheel_left == world.wheel_right == robot.wheel_max_speed


def test_non_convex_polygon_is_tiled_by_convex_pieces():
    u_shape = ((0, 0), (30, 0), (30, 30), (20, 30), (20, 10), (10, 10), (10, 30), (0, 30))
    pieces = convex_pieces(u_shape)
    assert len(pieces) > 1
    union = shapely.union_all([shapely.Polygon(p) for p in pieces])
    assert union.symmetric_difference(shapely.Polygon(u_shape)).area < 1e-9
    assert sum(shapely.Polygon(p).area for p in pieces) == pytest.approx(shapely.Polygon(u_shape).area)
    for p in pieces:
        assert shapely.Polygon(p).convex_hull.area == pytest.approx(shapely.Polygon(p).area)
    square = ((0, 0), (1, 0), (1, 1), (0, 1))
    assert convex_pieces(square) == [tuple((float(x), float(y)) for x, y in square)]


def test_robot_drives_into_the_notch_of_a_non_convex_obstacle():
    """The U's cavity is free space: a convex hull there would block the robot."""
    u_shape = ((100, -40), (160, -40), (160, 40), (100, 40), (100, 15), (140, 15), (140, -15), (100, -15))
    scene = Scene("u", FLOOR, 10.0, 10.0, obstacles=(PolygonObstacle("U", u_shape),))
    world = World(scene, RobotParams(), (0.0, 0.0, 0.0))
    assert sum(1 for name in world.shape_names.values() if name == "U") > 1
    r = simulate(scene, Path((Line((50.0, 0.0), (125.0, 0.0)),)), sim=SimParams(clearance_tol=10.0))
    assert r.reached_goal and r.collisions == 0


# -- monitors ---------------------------------------------------------------------------


def test_turn_overspeed_classifies_rollovers_and_straight_overspeed():
    speed = np.array([2.5, 2.4, 2.4, 5.0, 5.2, 5.0, 0.0])
    omega = np.array([0.25, 0.24, 0.25, 0.0, 0.0, 0.5, 0.0])
    rho, limit, roll, over = turn_overspeed(speed, omega, LAW)
    assert rho[:3] == pytest.approx([10.0, 10.0, 9.6])
    assert np.isinf(rho[3]) and np.isinf(rho[6])
    assert limit[0] == pytest.approx(2.5) and limit[3] == LAW.straight
    assert roll.tolist() == [False, False, True, False, False, True, False]
    assert over.tolist() == [False, False, False, False, True, False, False]
    # At radius 10 exactly: within the tolerance is allowed, beyond it is not.
    v = np.array([2.5 + 0.5 * SPEED_TOL, 2.5 + 2.0 * SPEED_TOL])
    _, lim, r2, o2 = turn_overspeed(v, v / 10.0, LAW)
    assert lim == pytest.approx([2.5, 2.5], abs=1e-12)
    assert r2.tolist() == [False, True] and not o2.any()


def test_episode_starts_spans_batches():
    flags = np.array([True, True, False, True, False, False, True])
    assert episode_starts(flags, previous=False).tolist() == [0, 3, 6]
    assert episode_starts(flags, previous=True).tolist() == [3, 6]


def test_obstacle_index_is_exact_for_polygons_and_circles():
    tri = PolygonObstacle("tri", ((0, 0), (10, 0), (5, 8)))
    disc = CircleObstacle("disc", (30.0, 0.0), 4.0)
    scene = Scene("m", FLOOR, 10.0, 10.0, obstacles=(tri, disc))
    idx = ObstacleIndex(scene)
    rng = np.random.default_rng(1)
    x = rng.uniform(-20, 50, 300)
    y = rng.uniform(-20, 20, 300)
    d, who = idx.distances(x, y)
    poly = shapely.Polygon(tri.vertices)
    exact_tri = np.array([poly.distance(shapely.Point(a, b)) for a, b in zip(x, y)])
    exact_disc = np.maximum(np.hypot(x - 30.0, y) - 4.0, 0.0)
    assert d == pytest.approx(np.minimum(exact_tri, exact_disc), abs=1e-12)
    assert (who == np.where(exact_tri <= exact_disc, 0, 1)).all()
    d_in, _ = idx.distances(np.array([5.0, 30.0]), np.array([2.0, 1.0]))
    assert d_in.tolist() == [0.0, 0.0]


def test_cross_track_errors_match_the_scalar_projection():
    path = build_path((0.0, 0.0), 0.2, [("line", 10.0), ("arc", 10.0, 2.0), ("arc", 15.0, -1.5), ("line", 8.0)])
    rng = np.random.default_rng(7)
    s = rng.uniform(0.0, path.length, 200)
    base = np.array([path.point_at(v) for v in s])
    x = base[:, 0] + rng.normal(0, 0.8, s.size)
    y = base[:, 1] + rng.normal(0, 0.8, s.size)
    err, _ = cross_track_errors(path, x, y, s, 3.0)
    for i in range(s.size):
        proj = project_progress(path, (x[i], y[i]), s[i], 3.0)
        assert err[i] == pytest.approx(proj.distance, abs=1e-9)


def test_invalid_state_flags_nan_and_runaway_speed():
    x = np.array([0.0, np.nan, 0.0, 0.0])
    bad = invalid_state(x, np.zeros(4), np.array([1.0, 1.0, 1e3, 1.0]), np.array([0.0, 0.0, 0.0, np.inf]), 100.0)
    assert bad.tolist() == [False, True, True, True]


def test_event_details_are_read_only_and_kinds_checked():
    e = Event(1.0, "collision", (1, 2), {"obstacle": "a"})
    with pytest.raises(TypeError):
        e.details["obstacle"] = "b"  # type: ignore[index]
    with pytest.raises(ValueError):
        Event(1.0, "explosion", (0, 0))


# -- clean runs on hand-made paths --------------------------------------------------------

CLEAN_CASES = {
    "straight": lambda: (EMPTY, build_path((0.0, 0.0), 0.0, [("line", 200.0)])),
    "single arc": lambda: (EMPTY, _one_arc()),
    "u-turn": lambda: (EMPTY, build_path((0.0, 0.0), 0.0, [("line", 100.0), ("arc", 10.0, math.pi), ("line", 100.0)])),
    "s-curve r12": lambda: (EMPTY, _s_curve()),
    "square wrap": lambda: (_square_scene(), square_wrap_path()),
}


@pytest.fixture(scope="module")
def clean_runs():
    return {name: (case(), simulate(*case())) for name, case in CLEAN_CASES.items()}


@pytest.mark.parametrize("name", list(CLEAN_CASES))
def test_hand_made_paths_run_clean(clean_runs, name):
    (_, path), r = clean_runs[name]
    assert r.end_reason == END_GOAL and r.reached_goal
    assert r.clean
    assert r.collisions == r.rollovers == r.overspeeds == r.clearance_violations == 0
    assert r.max_tracking_error <= 0.2
    assert r.planned_time == pytest.approx(path_time(path, LAW))
    assert abs(r.time - r.planned_time) <= 0.02 * r.planned_time
    assert r.time > r.planned_time  # starting from rest and stopping cost time
    assert r.drive_time == pytest.approx(drive_time(path, LAW, RobotParams()))
    assert abs(r.time / r.drive_time - 1.0) <= 5e-3  # the run takes what the plan's schedule says
    assert math.hypot(r.trace.x[-1] - path.end[0], r.trace.y[-1] - path.end[1]) <= PursuitParams().goal_tolerance


@pytest.mark.parametrize("name", ["single arc", "u-turn", "square wrap"])
def test_radius_10_arcs_are_tracked_within_0_2_at_their_speed_limit(clean_runs, name):
    (_, path), r = clean_runs[name]
    on_arc = _arc_mask(r.trace, path, 10.0)
    assert on_arc.sum() > 100
    assert r.trace.cross_track_error[on_arc].max() <= 0.2
    # Driven at the arc's limit v(10) = 2.5 u/s (the plan's schedule), never above it.
    steady = on_arc & (r.trace.turn_radius < 10.5)
    assert np.median(r.trace.speed[steady]) == pytest.approx(2.5, rel=2e-3)
    assert (r.trace.speed[on_arc] <= r.trace.speed_limit[on_arc] + SPEED_TOL).all()


def test_square_wrap_keeps_the_clearance(clean_runs):
    _, r = clean_runs["square wrap"]
    assert r.min_clearance >= 9.8
    assert r.min_clearance <= 10.0 + 0.01  # it does hug the corners


def test_result_pickles(clean_runs):
    import pickle

    _, r = clean_runs["single arc"]
    back = pickle.loads(pickle.dumps(r))
    assert back.summary() == r.summary()
    assert back.events == r.events
    assert np.array_equal(back.trace.x, r.trace.x)


def test_trace_is_consistent(clean_runs):
    _, r = clean_runs["single arc"]
    tr = r.trace
    assert len(tr) == r.steps
    assert np.diff(tr.t) == pytest.approx(np.full(len(tr) - 1, 1.0 / 240.0))
    # The goal's instant is located inside the last physics step (the wheels' stop).
    assert tr.t[-1] - 1.0 / 240.0 <= r.time <= tr.t[-1] + 1e-12
    assert r.distance == pytest.approx(np.hypot(np.diff(tr.x), np.diff(tr.y)).sum(), abs=0.1)
    assert r.distance == pytest.approx(_one_arc().length, abs=0.2)
    assert (np.abs(tr.wheel_left) <= RobotParams().wheel_max_speed).all()
    assert not tr.x.flags.writeable
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.time = 0.0  # type: ignore[misc]
    assert [e.kind for e in r.events] == ["goal"]


# -- the checks can fail -------------------------------------------------------------------


def _first_arc_start(path: Path) -> float:
    for seg, s0 in zip(path.segments, path.segment_starts):
        if getattr(seg, "radius", None) is not None:
            return s0
    raise AssertionError("no arc")


@pytest.mark.parametrize(
    "sim, pursuit",
    [
        (SimParams(), PursuitParams(limit_turn_speed=False)),
        # a controller that trusts its wheels (the default one takes wheels
        # that do not do what they are told for slip, and slows down)
        (SimParams(speed_scale=1.5), PursuitParams(slip_allowance=0.0)),
    ],
    ids=["limiter off", "speed x1.5"],
)
def test_rollover_fires_at_the_first_arc(sim, pursuit):
    path = _one_arc()
    r = simulate(EMPTY, path, sim=sim, pursuit=pursuit)
    assert r.end_reason == END_ROLLOVER and not r.reached_goal
    assert r.rollovers == 1
    ev = r.events_of("rollover")[0]
    s_event = project_progress(path, ev.position, 100.0, 5.0).s
    assert abs(s_event - _first_arc_start(path)) < 1.0
    assert ev.details["speed"] > ev.details["speed_limit"]
    assert r.time == pytest.approx(ev.t)  # the run stops there
    assert r.trace.t[-1] == pytest.approx(ev.t)


def test_rollover_without_stopping_counts_every_arc():
    path = build_path(
        (0.0, 0.0),
        0.0,
        [("line", 60.0), ("arc", 10.0, math.pi / 2), ("line", 40.0), ("arc", 10.0, -math.pi / 2), ("line", 60.0)],
    )
    r = simulate(EMPTY, path, sim=SimParams(stop_on_rollover=False), pursuit=PursuitParams(limit_turn_speed=False))
    assert r.reached_goal
    assert r.rollovers == 2
    assert r.time < r.planned_time  # it took the arcs at v0


def test_speed_scale_flags_straight_overspeed():
    r = simulate(EMPTY, _one_arc(), sim=SimParams(speed_scale=1.5))
    ev = r.events_of("overspeed")[0]
    assert ev.position[0] < 5.0  # on the first straight, right after the start
    assert ev.details["speed"] > LAW.straight


def test_unknown_obstacle_on_the_path_is_hit_and_not_passed():
    path = _one_arc()
    wall = PolygonObstacle("surprise", ((60, -10), (70, -10), (70, 10), (60, 10)))
    scene = Scene("blocked", FLOOR, 10.0, 10.0, obstacles=(wall,))
    r = simulate(scene, path)
    assert not r.reached_goal and r.end_reason == END_STALLED
    hits = r.events_of("collision")
    assert hits and hits[0].details["obstacle"] == "surprise"
    assert hits[0].position[0] == pytest.approx(58.0, abs=0.05)
    radius = RobotParams().radius
    assert r.trace.x.max() <= 60.0 - radius + 0.05  # never through the face at x=60
    assert r.trace.x[-1] < 60.0
    assert r.clearance_violations >= 1


def test_path_cutting_the_clearance_is_flagged():
    scene = Scene("post", FLOOR, 10.0, 10.0, obstacles=(CircleObstacle("post", (50.0, 13.0), 5.0),))
    r = simulate(scene, _one_arc())
    assert r.reached_goal and r.collisions == 0
    assert r.clearance_violations == 1
    ev = r.events_of("clearance")[0]
    assert ev.details["obstacle"] == "post" and ev.details["clearance"] < 9.8
    assert r.min_clearance == pytest.approx(8.0, abs=0.02)
    assert not r.clean


def test_a_run_longer_than_its_time_limit_ends_with_a_time_fault():
    r = simulate(EMPTY, _one_arc(), sim=SimParams(time_limit=20.0))
    assert r.end_reason == END_TIME_LIMIT and not r.reached_goal
    assert r.time == pytest.approx(20.0, abs=1.0 / 240.0)
    assert r.events[-1].kind == "fault"


def test_wheels_slower_than_the_speed_law_cap_the_plan_and_the_run():
    # v0 = 5 u/s but the wheels top out at 0.5 u/s: the plan's drive time is for 0.5 u/s
    # (the outer wheel's limit on the arc), and the run takes that time, clean.
    slow = RobotParams(wheel_max_speed=0.5)
    path = _one_arc()
    expected = drive_time(path, LAW, slow)
    r = simulate(EMPTY, path, robot=slow)
    assert r.clean and r.end_reason == END_GOAL
    assert r.time == pytest.approx(expected, rel=5e-3)
    assert expected > path.length / 0.5  # slower than the wheels' top speed throughout
    assert r.trace.speed.max() <= 0.5 + 1e-9


def test_untrackable_corner_ends_with_a_tracking_fault(monkeypatch):
    kink = Path((Line((0.0, 0.0), (50.0, 0.0)), Line((50.0, 0.0), (50.0, 50.0))))
    from arcpath.planner.errors import UnsupportedError

    with pytest.raises(UnsupportedError, match="turns on the spot by 90.0 deg at \\(50, 0\\)"):
        simulate(EMPTY, kink)  # refused up front (issue 22); past that check the tracking monitor ends it
    monkeypatch.setattr("arcpath.sim.run.check_followable", lambda *args: None)
    r = simulate(EMPTY, kink)
    assert r.end_reason == END_TRACKING
    assert r.max_tracking_error > SimParams().max_cross_track
    assert r.events_of("fault")[0].details["reason"] == END_TRACKING


def test_floor_edge_stops_the_centre_at_the_boundary():
    scene = Scene("edge", (0.0, 0.0, 100.0, 100.0), 10.0, 10.0)
    path = build_path((0.0, 0.0), math.pi / 4, [("line", 50.0), ("arc", 20.0, -math.pi / 4), ("line", 80.0)])
    r = simulate(scene, path)
    assert r.events_of("collision")[0].details["obstacle"] == WALL_NAME
    assert r.trace.x.max() <= 100.0 + 0.05
    # Starting on the corner O=(0, 0) touches nothing.
    assert r.events_of("collision")[0].t > 10.0


# -- recorder and progress callbacks ---------------------------------------------------------


class _FakeRecorder:
    def __init__(self):
        self.static = []
        self.chunks = []
        self.events = []

    def log_static(self, scene, path, robot_radius, planned_time):
        self.static.append((scene, path, robot_radius, planned_time))

    def log_steps(self, trace_chunk):
        self.chunks.append({k: np.array(v) for k, v in trace_chunk.items()})

    def log_event(self, event):
        self.events.append(event)


def test_recorder_receives_static_batches_and_events():
    scene = Scene("post", FLOOR, 10.0, 10.0, obstacles=(CircleObstacle("post", (50.0, 13.0), 5.0),))
    path = _one_arc()
    rec = _FakeRecorder()
    r = simulate(scene, path, sim=SimParams(batch_steps=1000), recorder=rec)
    assert len(rec.static) == 1 and rec.static[0][2] == RobotParams().radius
    assert rec.static[0][3] == pytest.approx(r.planned_time)
    assert all(set(c) == set(STEP_KEYS) for c in rec.chunks)
    assert [len(c["t"]) for c in rec.chunks[:-1]] == [1000] * (len(rec.chunks) - 1)
    t = np.concatenate([c["t"] for c in rec.chunks])
    assert t.size == r.steps and (np.diff(t) > 0).all()
    assert np.isfinite(np.concatenate([c["turn_radius"] for c in rec.chunks])).all()
    assert sorted(rec.events, key=lambda e: e.t) == list(r.events)


def test_real_recorder_writes_the_run(tmp_path):
    from arcpath.sim.recording import RunRecorder, read_recording

    rec = RunRecorder(tmp_path / "run.rrd")
    r = simulate(EMPTY, build_path((0.0, 0.0), 0.0, [("line", 20.0)]), recorder=rec)
    out = rec.finish()
    summary = read_recording(out)
    assert summary.rows["/world/robot"] == r.steps


def test_progress_callback_reports_fractions():
    seen = []
    simulate(EMPTY, _one_arc(), sim=SimParams(progress_interval=0.0), progress=seen.append)
    assert len(seen) > 100
    assert seen[0] == 0.0 and 0.99 < seen[-1] <= 1.0
    assert all(b >= a - 1e-6 for a, b in itertools.pairwise(seen))
    once = []
    simulate(EMPTY, _one_arc(), sim=SimParams(progress_interval=1e9), progress=once.append)
    assert once == [0.0]


# -- the seed scene -------------------------------------------------------------------------------

import arcpath.planner.plan as _plan


@pytest.mark.parametrize("goal", ["A", "B", "C"])
def test_seed_tasks_run_clean(goal):
    scene = seed_scene()
    plan = _plan.plan_route(scene, [scene.point("O"), scene.point(goal)], labels=["O", goal], objective="length")
    r = simulate(scene, plan.path)
    assert r.reached_goal and r.end_reason == END_GOAL
    assert r.collisions == 0 and r.rollovers == 0 and r.overspeeds == 0
    assert r.clearance_violations == 0
    assert r.min_clearance >= 9.8
    assert r.max_tracking_error <= 0.2
    assert r.planned_time == pytest.approx(plan.time)
    assert abs(r.time - plan.time) <= 0.02 * plan.time
