"""The range sensor, movers and appearing obstacles in the pymunk world.

Scans are checked against an independent witness: closed-form ray-circle and
ray-segment intersections with the scene's shapes (and the movers where
``mover_state`` puts them), never pymunk. Noise statistics with a seed; the
movers' bodies against their closed-form walk; appearing obstacles absent
before their time.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.robot import RobotParams
from arcpath.planner.scene import (
    AppearingObstacle,
    CircleObstacle,
    Mover,
    PolygonObstacle,
    Scene,
    SensorParams,
    mover_state,
)
from arcpath.sim.dynamic import DynamicFloor
from arcpath.sim.sensor import Sensor, beam_angles, scan_due
from arcpath.sim.world import World

ROBOT = RobotParams()
L_SHAPE = ((60.0, 10.0), (90.0, 10.0), (90.0, 20.0), (70.0, 20.0), (70.0, 40.0), (60.0, 40.0))  # not convex
SCENE = Scene(
    "sensing",
    (0.0, 0.0, 100.0, 100.0),
    3.0,
    0.0,
    obstacles=(
        CircleObstacle("disc", (30.0, 70.0), 8.0),
        PolygonObstacle("box", ((20.0, 20.0), (35.0, 20.0), (35.0, 30.0), (20.0, 30.0))),
        PolygonObstacle("ell", L_SHAPE),
        PolygonObstacle("tri", ((70.0, 70.0), (90.0, 75.0), (75.0, 90.0))),
    ),
    movers=(
        Mover("walker", 2.5, ((50.0, 90.0), (50.0, 60.0), (85.0, 55.0)), 1.5, 0.5, "pingpong"),
        Mover("looper", 1.5, ((10.0, 45.0), (40.0, 45.0), (40.0, 55.0)), 2.0, 0.0, "loop"),
    ),
    appearing=(AppearingObstacle(CircleObstacle("pallet", (50.0, 40.0), 4.0), 3.0),),
)


# --- the witness: closed-form intersections, no pymunk -------------------------


def ray_circle(o, d, c, r) -> float:
    """Least s >= 0 with |o + s d - c| = r (d a unit vector), inf if none;
    0 when o is inside."""
    fx, fy = o[0] - c[0], o[1] - c[1]
    b = fx * d[0] + fy * d[1]
    cc = fx * fx + fy * fy - r * r
    if cc <= 0:
        return 0.0
    disc = b * b - cc
    if disc < 0:
        return math.inf
    s = -b - math.sqrt(disc)
    return s if s >= 0 else math.inf


def ray_segment(o, d, a, b) -> float:
    """Least s >= 0 with o + s d on the segment a-b, inf if none."""
    ex, ey = b[0] - a[0], b[1] - a[1]
    den = d[0] * ey - d[1] * ex
    if abs(den) < 1e-15:
        return math.inf
    wx, wy = a[0] - o[0], a[1] - o[1]
    s = (wx * ey - wy * ex) / den
    u = (wx * d[1] - wy * d[0]) / den
    return s if s >= 0 and -1e-12 <= u <= 1 + 1e-12 else math.inf


def witness_ranges(scene: Scene, t: float, origin, angles, reach: float) -> np.ndarray:
    out = []
    for a in angles:
        d = (math.cos(a), math.sin(a))
        best = math.inf
        for ob in scene.obstacles_at(t):
            if isinstance(ob, CircleObstacle):
                best = min(best, ray_circle(origin, d, ob.center, ob.radius))
            else:
                v = ob.vertices
                for i in range(len(v)):
                    best = min(best, ray_segment(origin, d, v[i], v[(i + 1) % len(v)]))
        for m in scene.movers:
            best = min(best, ray_circle(origin, d, mover_state(m, t)[0], m.radius))
        out.append(best if best <= reach else math.inf)
    return np.array(out)


def _free(scene: Scene, t: float, p, margin: float) -> bool:
    x, y = p
    for ob in scene.obstacles_at(t):
        if isinstance(ob, CircleObstacle):
            if math.dist(p, ob.center) < ob.radius + margin:
                return False
        else:
            xmin, ymin, xmax, ymax = ob.bbox
            if xmin - margin <= x <= xmax + margin and ymin - margin <= y <= ymax + margin:
                return False
    return all(math.dist(p, mover_state(m, t)[0]) > m.radius + margin for m in scene.movers)


def _world_at(scene: Scene, t_end: float, start, dt: float = 1 / 240):
    world = World(scene, ROBOT, start)
    floor = DynamicFloor(world, scene)
    while world.time < t_end - 1e-12:
        floor.before_step(world.time, dt)
        world.step(dt)
    return world, floor


# --- scans against the witness -------------------------------------------------


@pytest.mark.parametrize("t_end", [1.0, 5.0])
def test_scans_match_closed_form_intersections_from_random_poses(t_end):
    # The robot rests at a free pose; the floor (movers walking, the pallet
    # appearing at 3 s) runs to t_end; scans from seeded random free poses
    # (the sensor is placed anywhere; the robot's own footprint is never seen).
    rng = np.random.default_rng(11)
    world, _floor = _world_at(SCENE, t_end, (8.0, 92.0, 0.0))
    params = SensorParams(range=60.0, beams=720)
    sensor = Sensor(params, world.space, ignore_bodies=[world.body])
    checked = hits = 0
    while checked < 12:
        p = tuple(rng.uniform(1.0, 99.0, size=2))
        if not _free(SCENE, world.time, p, 1.0):
            continue
        world.body.position = p  # the sensor is on the robot: its footprint goes along, unseen
        world.space.reindex_shapes_for_body(world.body)
        heading = float(rng.uniform(-math.pi, math.pi))
        scan = sensor.scan(world.time, p, heading)
        want = witness_ranges(SCENE, world.time, p, beam_angles(params, heading), params.range)
        assert np.array_equal(np.isfinite(scan.ranges), np.isfinite(want))
        fin = np.isfinite(want)
        assert scan.ranges[fin] == pytest.approx(want[fin], abs=1e-6)
        pts = np.column_stack(
            [p[0] + want[fin] * np.cos(scan.angles[fin]), p[1] + want[fin] * np.sin(scan.angles[fin])]
        )
        assert scan.hit_points() == pytest.approx(pts, abs=1e-6)
        checked += 1
        hits += int(fin.sum())
    assert hits > 12 * 720 // 10  # the scans did see things


def test_a_beam_sees_the_nearest_of_two_shapes_and_not_the_robot_nor_the_walls():
    scene = Scene(
        "two",
        (0.0, 0.0, 100.0, 100.0),
        3.0,
        0.0,
        obstacles=(
            CircleObstacle("near", (20.0, 50.0), 2.0),
            CircleObstacle("far", (40.0, 50.0), 2.0),
        ),
    )
    world = World(scene, ROBOT, (10.0, 50.0, 0.0))
    params = SensorParams(range=200.0, beams=4)
    scan = Sensor(params, world.space, [world.body]).scan(0.0, (10.0, 50.0), 0.0)
    assert scan.ranges[0] == pytest.approx(8.0, abs=1e-9)  # beam 0 along the heading: the near disc
    assert scan.points[0] == pytest.approx((18.0, 50.0), abs=1e-9)
    assert np.isinf(scan.ranges[1:]).all()  # up, back, down: only the floor's edge, which is not seen
    assert np.isnan(scan.points[1:]).all()
    blind = Sensor(params, world.space).scan(0.0, (10.0, 50.0), 0.0)  # not told to ignore the robot
    assert blind.ranges[1] == pytest.approx(0.0, abs=1e-9) or blind.ranges[1] <= ROBOT.radius + 1e-9


def test_scans_are_frozen():
    world = World(SCENE, ROBOT, (8.0, 92.0, 0.0))
    scan = Sensor(SensorParams(beams=8), world.space, [world.body]).scan(0.0, (8.0, 92.0), 0.0)
    with pytest.raises(ValueError):
        scan.ranges[0] = 1.0
    with pytest.raises(AttributeError):
        scan.t = 1.0  # type: ignore[misc]


# --- noise ---------------------------------------------------------------------


def test_noise_is_gaussian_with_its_standard_deviation_and_seeded():
    scene = Scene(
        "wall", (0.0, 0.0, 400.0, 400.0), 3.0, 0.0, obstacles=(CircleObstacle("ring", (200.0, 200.0), 150.0),)
    )
    # Inside the disc? No: the sensor sits outside the ring, beams toward it.
    world = World(scene, ROBOT, (20.0, 200.0, 0.0))
    sigma = 0.5
    params = SensorParams(range=300.0, beams=90, noise=sigma, seed=42)
    clean = Sensor(SensorParams(range=300.0, beams=90), world.space, [world.body]).scan(0.0, (20.0, 200.0), 0.0)
    sensor = Sensor(params, world.space, [world.body])
    hit = clean.hits & (clean.ranges > 5 * sigma) & (clean.ranges < params.range - 5 * sigma)  # no clipping
    assert hit.sum() >= 10
    res = np.concatenate([sensor.scan(k * 0.1, (20.0, 200.0), 0.0).ranges[hit] - clean.ranges[hit] for k in range(200)])
    n = res.size
    assert abs(res.mean()) < 4 * sigma / math.sqrt(n)
    assert res.std() == pytest.approx(sigma, rel=0.05)
    again = Sensor(params, world.space, [world.body]).scan(0.0, (20.0, 200.0), 0.0)
    first = Sensor(params, world.space, [world.body]).scan(0.0, (20.0, 200.0), 0.0)
    assert np.array_equal(again.ranges, first.ranges)  # same seed, same scan
    other = Sensor(SensorParams(range=300.0, beams=90, noise=sigma, seed=43), world.space, [world.body])
    assert not np.array_equal(other.scan(0.0, (20.0, 200.0), 0.0).ranges[hit], first.ranges[hit])
    assert np.array_equal(np.isfinite(first.ranges), clean.hits)  # noise never makes or loses a hit


def test_scans_fall_at_the_sensor_rate():
    p = SensorParams(rate=10.0)
    dt = 1 / 240
    times, last = [], None
    for k in range(241):
        t = k * dt
        if scan_due(p, t, last):
            times.append(t)
            last = t
    assert len(times) == 11  # 0, 0.1, ..., 1.0 s
    assert np.diff(times) == pytest.approx([0.1] * 10, abs=dt)


# --- movers and appearing obstacles in the world ----------------------------------


def test_movers_walk_their_closed_form_paths_in_the_world():
    world, floor = _world_at(SCENE, 0.0, (8.0, 92.0, 0.0))
    dt = 1 / 240
    worst = 0.0
    for _ in range(240 * 30):
        floor.before_step(world.time, dt)
        world.step(dt)
        for m, (x, y) in zip(SCENE.movers, floor.mover_positions()):
            worst = max(worst, math.dist((x, y), mover_state(m, world.time)[0]))
    assert worst < 1e-9 * 100  # 30 s of walking, turning and coming back, on the dot


def test_an_appearing_obstacle_is_absent_before_its_time_and_seen_after():
    dt = 1 / 240
    world = World(SCENE, ROBOT, (50.0, 25.0, math.pi / 2))
    floor = DynamicFloor(world, SCENE)
    sensor = Sensor(SensorParams(range=30.0, beams=4), world.space, [world.body])
    seen = []
    while world.time < 4.0:
        if scan_due(sensor.params, world.time, seen[-1][0] if seen else None):
            seen.append((world.time, sensor.scan(world.time, (50.0, 25.0), math.pi / 2).ranges[0]))
        floor.before_step(world.time, dt)
        world.step(dt)
    before = [r for t, r in seen if t < 3.0]
    after = [r for t, r in seen if t >= 3.0]
    assert len(before) in (30, 31) and np.isinf(before).all()  # the pallet at (50, 40), r 4: not there
    assert after and after == pytest.approx([11.0] * len(after), abs=1e-9)  # 40 - 4 - 25
    assert floor.appeared == ["pallet"]


def test_a_mover_walking_into_the_resting_robot_is_a_contact_at_rest():
    scene = Scene(
        "cross", (0.0, 0.0, 100.0, 100.0), 3.0, 0.0, movers=(Mover("w", 2.0, ((50.0, 10.0), (50.0, 90.0)), 2.0),)
    )
    world = World(scene, ROBOT, (50.0, 50.0, 0.0))
    floor = DynamicFloor(world, scene)
    dt = 1 / 240
    gaps = []
    while world.time < 18.5:  # it reaches the robot (gap 0) at t = (40 - 2 - 2) / 2 = 18 s
        gaps.append(floor.min_gap())
        floor.before_step(world.time, dt)
        world.step(dt)
    assert floor.mover_contacts, "the walker pushes the robot"
    c = floor.mover_contacts[0]
    assert c.mover == "w" and c.t == pytest.approx(18.0, abs=2 * dt)
    assert c.speed < 1e-6  # the robot was at rest when it began
    assert gaps[0] == pytest.approx(36.0, abs=1e-9)
    assert min(gaps[: int(17.9 / dt)]) > 0  # no contact before
