"""The protective field (controllers/protective.py), with numbers and no pymunk.

The free distance along an arc is checked against hand values and against a
brute-force witness that walks the footprint along the arc's parametric
equation; the cap against the braking distance worked out in closed form (a
point just inside and just outside the field); and a kinematic run that
obeys the cap is shown to stop short of every point it is sent at.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.controllers.protective import (
    FieldCheck,
    ProtectiveParams,
    braking_distance,
    free_distances,
    protective_field,
    stopping_speed,
)
from arcpath.controllers.pursuit import Pose
from arcpath.planner.robot import RobotParams

ROBOT = RobotParams()  # radius 2, track 4, wheels 20 u/s^2
PARAMS = ProtectiveParams(margin=1.0, side_margin=0.5, reaction_time=0.1)
W = ROBOT.radius + PARAMS.side_margin  # 2.5, the corridor's half-width


def arc_points(pose: Pose, k: float, s: np.ndarray) -> np.ndarray:
    """Centre positions (n, 2) after each of ``s`` (u) along ``k`` from ``pose``."""
    if k == 0.0:
        lx, ly = s, np.zeros_like(s)
    else:
        lx, ly = np.sin(k * s) / k, (1.0 - np.cos(k * s)) / k
    c, si = math.cos(pose.heading), math.sin(pose.heading)
    return np.column_stack([pose.x + c * lx - si * ly, pose.y + si * lx + c * ly])


def arc_point(pose: Pose, k: float, s: float, lateral: float = 0.0) -> tuple[float, float]:
    """Where the centre is after ``s`` (u) along curvature ``k`` from ``pose``,
    plus ``lateral`` (u) to its left: the arc's parametric equation."""
    if k == 0.0:
        lx, ly, th = s, 0.0, 0.0
    else:
        lx, ly, th = math.sin(k * s) / k, (1.0 - math.cos(k * s)) / k, k * s
    lx -= lateral * math.sin(th)
    ly += lateral * math.cos(th)
    c, si = math.cos(pose.heading), math.sin(pose.heading)
    return (pose.x + c * lx - si * ly, pose.y + si * lx + c * ly)


# --- free distances -----------------------------------------------------------


def test_free_distance_hand_values():
    o = Pose(0.0, 0.0, 0.0)
    pts = np.array([[10.0, 0.0], [10.0, 1.5], [10.0, 2.6], [-10.0, 0.0], [1.0, 1.0]])
    # straight: 10 - 2.5; 10 - sqrt(2.5^2 - 1.5^2) = 8; outside the corridor; behind; under the footprint
    assert free_distances(o, 0.0, W, pts).tolist() == pytest.approx([7.5, 8.0, math.inf, math.inf, 0.0])
    # a left turn of radius 10 (centre (0, 10)): a point on the circle a quarter turn on,
    # reached when the centre is w away along the circle: 10 (pi/2 - 2 asin(w / 20))
    quarter = 10.0 * (math.pi / 2 - 2 * math.asin(W / 20.0))
    assert free_distances(o, 0.1, W, np.array([[10.0, 10.0]]))[0] == pytest.approx(quarter, rel=1e-12)
    assert free_distances(o, -0.1, W, np.array([[10.0, -10.0]]))[0] == pytest.approx(quarter, rel=1e-12)  # mirrored
    assert free_distances(o, -0.1, W, np.array([[10.0, 10.0]]))[0] == math.inf  # the other way: never reached
    assert free_distances(o, 0.1, W, np.array([[0.0, 10.0]]))[0] == math.inf  # the turn's centre: 10 > w away
    # a point straight ahead that the left turn leaves behind: 10 ahead is 10 sqrt(2) from the centre
    assert free_distances(o, 0.1, W, np.array([[10.0, 0.0]]))[0] == math.inf
    # on the far side of the circle, reached after half a turn less the window
    half = 10.0 * (math.pi - 2 * math.asin(W / 20.0))
    assert free_distances(o, 0.1, W, np.array([[0.0, 20.0]]))[0] == pytest.approx(half, rel=1e-12)


def test_free_distance_is_the_first_touch_along_the_arc_brute_force():
    # Independent witness: walk the centre along the arc's parametric equation
    # in 0.002 u steps; the closed-form distance must be where the widened
    # footprint first reaches the point (distance w there, more before).
    rng = np.random.default_rng(5)
    h = 0.002
    checked = {"finite": 0, "never": 0, "covered": 0}
    for k in [0.0, 1e-13, 1e-6, 0.01, -0.01, 0.05, -0.2, 0.3]:
        for _ in range(25):
            pose = Pose(*rng.uniform(-50, 50, size=2), float(rng.uniform(-math.pi, math.pi)))
            reach = min(2 * math.pi / abs(k), 60.0) if k else 60.0
            s_true = float(rng.uniform(0, reach))
            lateral = float(rng.uniform(-1.3 * W, 1.3 * W))
            p = np.array([arc_point(pose, k, s_true, lateral)])
            got = float(free_distances(pose, k, W, p)[0])
            ss = np.arange(0.0, reach + h, h)
            dist = np.hypot(*(arc_points(pose, k, ss) - p[0]).T)
            if got == 0.0:
                assert dist[0] <= W + 1e-12
                checked["covered"] += 1
            elif math.isinf(got):
                assert dist.min() > W - 1e-9, (k, s_true, lateral)
                checked["never"] += 1
            else:
                assert math.dist(arc_point(pose, k, got), p[0]) == pytest.approx(W, abs=1e-7)
                assert dist[ss < got - 1e-9].min(initial=math.inf) > W - 1e-9  # nothing earlier
                if got + h <= reach:
                    assert dist[(ss >= got) & (ss <= got + 3 * h)].min() <= W + 1e-9 + h  # and it does touch
                checked["finite"] += 1
    assert min(checked.values()) >= 10, checked


# --- the braking law ------------------------------------------------------------


def test_braking_distance_and_stopping_speed_agree():
    for a in (0.5, 20.0, 300.0):
        for t in (0.0, 0.1, 1.0):
            for v in (0.0, 1e-6, 0.7, 7.5, 40.0):
                d = braking_distance(v, a, t)
                assert stopping_speed(d, a, t) == pytest.approx(v, rel=1e-12, abs=1e-15)
                assert stopping_speed(d - v * t, a) == pytest.approx(v, rel=1e-7, abs=1e-12)  # after the reaction
    assert stopping_speed(0.0, 20.0, 0.1) == 0.0
    assert stopping_speed(-1.0, 20.0) == 0.0
    assert stopping_speed(math.inf, 20.0, 0.1) == math.inf


def _ahead(x: float, y: float = 0.0) -> np.ndarray:
    return np.array([[x, y]])


def test_a_point_just_inside_the_field_slows_the_robot_and_one_just_outside_does_not():
    # Straight, v = 2 u/s, brakes at 20 u/s^2 after 0.1 s: 0.2 + 4 / 40 = 0.3 u,
    # plus the 1 u margin: the field reaches 1.3 u past the footprint's edge (2.5 u).
    o, v = Pose(0.0, 0.0, 0.0), 2.0
    bd = 2.0 * 0.1 + 2.0**2 / (2 * 20.0)
    edge = W + bd + PARAMS.margin  # 3.8 u
    inside = protective_field(PARAMS, ROBOT, o, v, 0.0, _ahead(edge - 1e-6))
    outside = protective_field(PARAMS, ROBOT, o, v, 0.0, _ahead(edge + 1e-6))
    assert inside.field_length == pytest.approx(1.3, rel=1e-12)
    assert inside.inside and not inside.stop and 1.99 < inside.speed_cap < v
    assert not outside.inside and outside.speed_cap > v
    at = protective_field(PARAMS, ROBOT, o, v, 0.0, _ahead(edge))
    assert at.speed_cap == pytest.approx(v, rel=1e-9)  # on the edge: exactly the speed it has
    stop = protective_field(PARAMS, ROBOT, o, v, 0.0, _ahead(W + PARAMS.margin + v * PARAMS.reaction_time - 1e-9))
    assert stop.stop and stop.speed_cap == 0.0
    side = protective_field(PARAMS, ROBOT, o, v, 0.0, _ahead(3.0, W + 1e-6))  # beside the corridor
    assert side == FieldCheck(math.inf, math.inf, None, pytest.approx(1.3))
    none = protective_field(PARAMS, ROBOT, o, v, 0.0, np.empty((0, 2)))
    assert none.speed_cap == math.inf and none.nearest is None


def test_on_an_arc_the_field_follows_the_curvature_and_brakes_at_the_wheels_limit():
    # Left turn of radius 20: the wheels brake the body at 20 / (1 + 4 / 40) u/s^2.
    o, v, k = Pose(0.0, 0.0, 0.0), 3.0, 0.05
    a = ROBOT.wheel_max_accel / (1.0 + ROBOT.track_width / (2 * 20.0))
    reach = braking_distance(v, a, PARAMS.reaction_time) + PARAMS.margin

    def on_arc(free: float) -> list[tuple[float, float]]:
        # a point on the centre's arc, S along: the footprint touches it when
        # the chord to it is w long, 2 asin(w k / 2) / k before S
        return [arc_point(o, k, free + 2.0 * math.asin(W * k / 2.0) / k)]

    check = protective_field(PARAMS, ROBOT, o, v, k, on_arc(reach - 1e-6))
    assert check.field_length == pytest.approx(reach, rel=1e-12)
    assert check.free_distance == pytest.approx(reach - 1e-6, abs=1e-9)
    assert check.inside and check.speed_cap < v
    later = protective_field(PARAMS, ROBOT, o, v, k, on_arc(reach + 1e-6))
    assert not later.inside and later.speed_cap > v
    # a quarter turn on: in the arc's corridor, far outside a straight one
    quarter = on_arc(10 * math.pi)
    assert protective_field(PARAMS, ROBOT, o, v, k, quarter).free_distance == pytest.approx(10 * math.pi, rel=1e-12)
    assert protective_field(PARAMS, ROBOT, o, v, 0.0, quarter).speed_cap == math.inf


def test_nearest_skips_nan_misses_and_indexes_the_given_points():
    pts = np.array([[math.nan, math.nan], [20.0, 0.0], [5.0, 0.0], [math.nan, 1.0]])
    check = protective_field(PARAMS, ROBOT, Pose(0.0, 0.0, 0.0), 1.0, 0.0, pts)
    assert check.nearest == 2 and check.free_distance == pytest.approx(2.5)


def test_params_and_inputs_are_checked():
    for bad in ({"margin": -1.0}, {"side_margin": math.nan}, {"reaction_time": -0.1}, {"reaction_time": 11.0}):
        with pytest.raises(ValueError, match="ProtectiveParams"):
            ProtectiveParams(**bad)
    with pytest.raises(ValueError, match="speed"):
        protective_field(PARAMS, ROBOT, Pose(0, 0, 0), -1.0, 0.0, _ahead(5.0))
    with pytest.raises(ValueError, match="curvature"):
        protective_field(PARAMS, ROBOT, Pose(0, 0, 0), 1.0, math.inf, _ahead(5.0))


# --- obeying the cap stops the robot short -----------------------------------------


def test_a_robot_obeying_the_cap_stops_short_of_every_point_across_a_seeded_sweep():
    # Kinematics only: every control tick (1/60 s, the reaction time) the field
    # caps the command; the speed slews toward it at the wheels' limit on the
    # arc. From any speed up to the wheels' top, at a point anywhere in the
    # corridor ahead, first seen outside the field, the robot stops with at
    # least the margin left, and no later than it must.
    rng = np.random.default_rng(17)
    tick = 1.0 / 60.0
    params = ProtectiveParams(margin=0.5, side_margin=0.5, reaction_time=tick)
    w = ROBOT.radius + params.side_margin
    worst = math.inf
    for _ in range(120):
        k = float(rng.choice([0.0, 0.02, -0.02, 0.1, -0.1]))
        a = ROBOT.accel_cap(1.0 / abs(k) if k else math.inf)
        v = float(rng.uniform(0.3, ROBOT.wheel_max_speed))
        cruise = v
        pose = Pose(*rng.uniform(-20, 20, size=2), float(rng.uniform(-math.pi, math.pi)))
        s_hit = braking_distance(v, a, params.reaction_time) + params.margin + float(rng.uniform(0.01, 8.0))
        s_hit = min(s_hit, 0.45 * 2 * math.pi / abs(k)) if k else s_hit
        point = np.array([arc_point(pose, k, s_hit + w * 0.999, lateral=float(rng.uniform(-0.9, 0.9)) * w)])
        s = 0.0
        for _ in range(60 * 30):
            here = Pose(*arc_point(pose, k, s), pose.heading + k * s)
            check = protective_field(params, ROBOT, here, v, k, point)
            worst = min(worst, check.free_distance)
            cmd = min(cruise, check.speed_cap)
            v_next = max(v - a * tick, cmd) if cmd < v else min(v + a * tick, cmd)
            ramp = abs(v_next - v) / a  # slew at the wheels' limit, then hold
            s += 0.5 * (v + v_next) * ramp + v_next * (tick - ramp)
            v = v_next
            if v < 1e-9:
                break
        assert v < 1e-9, "it stopped (or creeps at under 1e-9 u/s toward the margin's edge)"
        final = float(free_distances(Pose(*arc_point(pose, k, s), pose.heading + k * s), k, w, point)[0])
        assert final >= params.margin - 1e-9
        assert final <= params.margin + cruise * tick + 1e-6  # and did not stop needlessly early
    assert worst >= params.margin - 1e-9
