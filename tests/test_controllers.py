"""Pure pursuit, projection, speed regulation and wheel kinematics (no physics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.controllers import (
    Pose,
    PurePursuitController,
    PursuitParams,
    body_speeds,
    curvature_command,
    curvature_speed_limit,
    feed_forward_curvature,
    find_lookahead,
    lookahead_distance,
    path_pose,
    project_progress,
    project_segment,
    pursuit_curvature,
    regulated_speed,
    speed_limit_profile,
    wheel_speeds,
)
from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.speed import SpeedLaw
from tests.common import build_path

LAW = SpeedLaw()
P = PursuitParams()


def _brute_projection(path: Path, point, lo: float, hi: float, n: int = 400_001):
    """Nearest of ``n`` points evenly spread by arc length over [lo, hi] (vectorised)."""
    s = np.linspace(lo, hi, n)
    starts = np.asarray(path.segment_starts)
    idx = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(path.segments) - 1)
    pts = np.empty((n, 2))
    for i, seg in enumerate(path.segments):
        m = idx == i
        loc = s[m] - starts[i]
        if isinstance(seg, Line):
            u = loc / seg.length
            pts[m, 0] = seg.start[0] + u * (seg.end[0] - seg.start[0])
            pts[m, 1] = seg.start[1] + u * (seg.end[1] - seg.start[1])
        else:
            ang = seg.start_angle + seg.sign * loc / seg.radius
            pts[m, 0] = seg.center[0] + seg.radius * np.cos(ang)
            pts[m, 1] = seg.center[1] + seg.radius * np.sin(ang)
    d = np.hypot(pts[:, 0] - point[0], pts[:, 1] - point[1])
    i = int(np.argmin(d))
    return s[i], d[i]


# -- parameters -----------------------------------------------------------------


@pytest.mark.parametrize(
    "bad",
    [
        {"lookahead_min": 0.0},
        {"lookahead_min": 3.0, "lookahead_max": 2.0},
        {"lookahead_gain": -1.0},
        {"speed_margin": 0.6},
        {"speed_margin": math.nan},
        {"max_decel": 0.0},
        {"goal_tolerance": -0.1},
        {"max_curvature": 0.0},
        {"limit_turn_speed": "yes"},
    ],
)
def test_pursuit_params_reject_bad_values(bad):
    with pytest.raises(ValueError, match="PursuitParams"):
        PursuitParams(**bad)


# -- lookahead ----------------------------------------------------------------------


def test_lookahead_distance_is_clamped_gain_times_speed():
    p = PursuitParams(lookahead_gain=0.6, lookahead_min=2.0, lookahead_max=5.0)
    assert lookahead_distance(0.0, p) == 2.0
    assert lookahead_distance(1.0, p) == 2.0
    assert lookahead_distance(5.0, p) == pytest.approx(3.0)
    assert lookahead_distance(-5.0, p) == pytest.approx(3.0)
    assert lookahead_distance(50.0, p) == 5.0


def test_find_lookahead_on_a_line_is_by_arc_length():
    path = Path((Line((0.0, 0.0), (10.0, 0.0)),))
    s, pt = find_lookahead(path, 2.0, 3.0)
    assert s == 5.0
    assert pt == pytest.approx((5.0, 0.0))


def test_find_lookahead_crosses_onto_an_arc_exactly():
    # 10 u of line, then a left arc of radius 10 about (10, 10).
    path = Path((Line((0.0, 0.0), (10.0, 0.0)), Arc((10.0, 10.0), 10.0, -math.pi / 2, math.pi / 2)))
    s, pt = find_lookahead(path, 8.0, 5.0)
    assert s == 13.0
    # 3 u along the arc: polar angle -pi/2 + 0.3 rad about the centre.
    assert pt == pytest.approx((10.0 + 10.0 * math.sin(0.3), 10.0 - 10.0 * math.cos(0.3)), abs=1e-12)
    # Arc length, not chord: the chord to the target is shorter than 5.
    assert math.hypot(pt[0] - 8.0, pt[1]) < 5.0


def test_find_lookahead_continues_straight_past_the_end():
    path = Path((Line((0.0, 0.0), (10.0, 0.0)), Arc((10.0, 10.0), 10.0, -math.pi / 2, math.pi / 2)))
    s, pt = find_lookahead(path, path.length - 1.0, 3.0)
    assert s == pytest.approx(path.length + 2.0)
    assert pt == pytest.approx((20.0, 12.0), abs=1e-9)  # the arc ends at (20, 10) heading +y


# -- projection ---------------------------------------------------------------------


def test_project_segment_line_and_arc_closed_form():
    line = Line((0.0, 0.0), (10.0, 0.0))
    assert project_segment(line, (3.0, 2.0), 0.0, 10.0) == pytest.approx((3.0, 2.0))
    assert project_segment(line, (3.0, 2.0), 5.0, 10.0) == pytest.approx((5.0, math.hypot(2.0, 2.0)))
    arc = Arc((0.0, 0.0), 10.0, 0.0, math.pi)  # ccw from (10, 0) to (-10, 0)
    s, d = project_segment(arc, (0.0, 12.0), 0.0, arc.length)
    assert s == pytest.approx(5.0 * math.pi) and d == pytest.approx(2.0)
    s, d = project_segment(arc, (5.0, -1.0), 0.0, arc.length)  # below the arc: nearest end (10, 0)
    assert s == 0.0 and d == pytest.approx(math.hypot(5.0, 1.0))
    cw = Arc((0.0, 0.0), 10.0, 0.0, -math.pi / 2)  # cw from (10, 0) to (0, -10)
    s, d = project_segment(cw, (3.0, -3.0), 0.0, cw.length)
    assert s == pytest.approx(10.0 * math.pi / 4) and d == pytest.approx(10.0 - math.hypot(3.0, 3.0))


@pytest.mark.parametrize("seed", range(5))
def test_project_progress_matches_dense_search(seed):
    rng = np.random.default_rng(seed)
    path = build_path((0.0, 0.0), 0.3, [("line", 7.0), ("arc", 10.0, 1.2), ("arc", 12.0, -2.0), ("line", 5.0)])
    for _ in range(20):
        hint = float(rng.uniform(0.0, path.length))
        window = float(rng.uniform(1.0, 6.0))
        base = path.point_at(hint)
        point = (base[0] + rng.normal(0.0, 1.0), base[1] + rng.normal(0.0, 1.0))
        proj = project_progress(path, point, hint, window)
        lo, hi = max(hint - window, 0.0), min(hint + window, path.length)
        _, d_b = _brute_projection(path, point, lo, hi)
        assert lo - 1e-12 <= proj.s <= hi + 1e-12
        assert proj.distance <= d_b + 1e-9
        assert proj.distance == pytest.approx(d_b, abs=1e-6)
        assert math.dist(proj.point, point) == pytest.approx(proj.distance, abs=1e-9)


def test_project_progress_window_stays_on_the_current_leg_of_a_u_turn():
    path = build_path((0.0, 0.0), 0.0, [("line", 50.0), ("arc", 10.0, math.pi), ("line", 50.0)])
    # A point 9 u above the outgoing leg at x=20 is nearer the return leg (y=20).
    point = (20.0, 11.0)
    on_out = project_progress(path, point, 20.0, 3.0)
    assert on_out.s == pytest.approx(20.0) and on_out.distance == pytest.approx(11.0)
    # The unrestricted nearest point is on the return leg.
    anywhere = project_progress(path, point, path.length / 2, path.length)
    assert anywhere.distance == pytest.approx(9.0)


# -- curvature -----------------------------------------------------------------------


def test_pursuit_curvature_is_the_tangent_circle_through_the_target():
    pose = Pose(1.0, 2.0, 0.7)
    target = (4.0, 5.5)
    k = pursuit_curvature(pose, target)
    # Centre of the circle: 1/k to the left of the heading.
    cx = pose.x - math.sin(pose.heading) / k
    cy = pose.y + math.cos(pose.heading) / k
    assert math.hypot(target[0] - cx, target[1] - cy) == pytest.approx(abs(1.0 / k))
    alpha = math.atan2(target[1] - pose.y, target[0] - pose.x) - pose.heading
    assert k == pytest.approx(2.0 * math.sin(alpha) / math.dist(target, (pose.x, pose.y)))


def test_curvature_command_on_the_path_is_the_feed_forward():
    path = build_path((0.0, 0.0), 0.0, [("line", 20.0), ("arc", 10.0, math.pi / 2)])
    s = 25.0
    pose = path_pose(path, s)
    _, target = find_lookahead(path, s, 3.0)
    assert pursuit_curvature(pose, target) == pytest.approx(0.1)  # plain pursuit tracks an arc too
    assert curvature_command(pose, target, pose, path.curvature_at(s)) == pytest.approx(0.1, abs=1e-15)


@pytest.mark.parametrize("e", [0.05, 0.3, -0.2])
def test_curvature_command_corrects_lateral_error_with_the_right_sign(e):
    # Straight path along +x; robot e to the left, heading along the path.
    ref = Pose(0.0, 0.0, 0.0)
    pose = Pose(0.0, e, 0.0)
    L = 3.0
    k = curvature_command(pose, (L, 0.0), ref, 0.0)
    assert k == pytest.approx(-2.0 * e / (L * L + e * e))
    assert math.copysign(1.0, k) == -math.copysign(1.0, e)


def test_curvature_command_outside_an_arc_turns_tighter():
    path = build_path((0.0, 0.0), 0.0, [("line", 20.0), ("arc", 10.0, math.pi)])
    s = 30.0
    ref = path_pose(path, s)
    cx, cy = 20.0, 10.0  # the arc's centre
    out = Pose(cx + (ref.x - cx) * 1.01, cy + (ref.y - cy) * 1.01, ref.heading)  # 0.1 u outside
    inn = Pose(cx + (ref.x - cx) * 0.99, cy + (ref.y - cy) * 0.99, ref.heading)
    _, target = find_lookahead(path, s, 3.0)
    assert curvature_command(out, target, ref, 0.1) > 0.1
    assert curvature_command(inn, target, ref, 0.1) < 0.1


def test_feed_forward_is_the_mean_curvature_over_the_window():
    path = build_path((0.0, 0.0), 0.0, [("line", 20.0), ("arc", 10.0, 1.0), ("arc", 12.0, -1.0), ("line", 5.0)])
    j1 = 20.0  # line -> left arc of radius 10
    j2 = 30.0  # -> right arc of radius 12
    assert feed_forward_curvature(path, 25.0, 0.0) == pytest.approx(0.1)
    assert feed_forward_curvature(path, 25.0, 2.0) == pytest.approx(0.1)
    assert feed_forward_curvature(path, 10.0, 2.0) == 0.0
    # Centred on a joint: the mean of the two sides; a quarter in, a linear blend.
    assert feed_forward_curvature(path, j1, 1.0) == pytest.approx(0.05)
    assert feed_forward_curvature(path, j1 - 0.25, 1.0) == pytest.approx(0.025)
    assert feed_forward_curvature(path, j2, 1.0) == pytest.approx(0.5 * (0.1 - 1.0 / 12.0))
    # Past the end the path is straight.
    assert feed_forward_curvature(path, path.length + 1.0, 1.0) == 0.0
    # It equals the heading change across the window divided by its width.
    h = lambda s: 1.0 * min(max(s - j1, 0.0), 10.0) / 10.0 - min(max(s - j2, 0.0), 12.0) / 12.0  # noqa: E731
    for c in (19.6, 29.9, 30.3):
        assert feed_forward_curvature(path, c, 0.8) == pytest.approx((h(c + 0.4) - h(c - 0.4)) / 0.8)


# -- wheels --------------------------------------------------------------------------


def test_wheel_speeds_without_saturation():
    assert wheel_speeds(2.5, 0.25, 4.0, 10.0) == pytest.approx((2.0, 3.0))
    assert body_speeds(2.0, 3.0, 4.0) == pytest.approx((2.5, 0.25))


@pytest.mark.parametrize("v, omega", [(5.0, 0.5), (5.0, -0.5), (1.0, 3.0), (7.0, 0.0)])
def test_wheel_speeds_saturation_keeps_the_curvature(v, omega):
    vl, vr = wheel_speeds(v, omega, 4.0, 3.0)
    assert max(abs(vl), abs(vr)) == pytest.approx(3.0)
    v2, w2 = body_speeds(vl, vr, 4.0)
    assert w2 / v2 == pytest.approx(omega / v)
    assert v2 < v


# -- speed regulation -------------------------------------------------------------------


def _one_arc_path():
    return build_path((0.0, 0.0), 0.0, [("line", 100.0), ("arc", 10.0, math.pi / 2), ("line", 100.0)])


def test_profile_holds_each_arc_at_its_margin_limit():
    path = _one_arc_path()
    prof = speed_limit_profile(path, LAW, P)
    u = LAW.turn_limit(10.0) * (1.0 - P.speed_margin)
    assert u == pytest.approx(2.475)
    for s in (100.0, 105.0, 115.0):
        assert prof.path_limit(s) == pytest.approx(u)
    assert prof.path_limit(50.0) == LAW.straight
    assert prof.path_limit(150.0) == LAW.straight


def test_profile_deceleration_reaches_the_arc_at_its_limit():
    path = _one_arc_path()
    prof = speed_limit_profile(path, LAW, P)
    u = float(prof.arc_limit[0])
    start = float(prof.arc_start[0])
    assert start == pytest.approx(100.0 - u * (P.preview_time + 0.5 * P.ramp_time))
    for d in (0.1, 0.5, 0.9):
        assert prof.path_limit(start - d) == pytest.approx(math.sqrt(u * u + 2.0 * P.max_decel * d))
    # Braking along the profile never needs more than max_decel: v dv/ds >= -a.
    s = np.linspace(90.0, start, 4001)
    v = np.array([prof.path_limit(x) for x in s])
    decel = -np.diff(v * v) / (2.0 * np.diff(s))
    assert decel.max() <= P.max_decel * (1 + 1e-9)
    assert v[-1] == pytest.approx(u)


def test_profile_goal_approach_and_creep():
    path = _one_arc_path()
    prof = speed_limit_profile(path, LAW, P)
    assert prof.at(path.length - 0.2) == pytest.approx(math.sqrt(2.0 * P.goal_decel * 0.2))
    assert prof.at(path.length) == P.creep_speed


def test_regulated_speed_follows_the_commanded_curvature():
    path = _one_arc_path()
    prof = speed_limit_profile(path, LAW, P)
    # On a straight, a tiny correction costs nothing.
    assert regulated_speed(prof, 50.0, 1e-3, LAW, P) == LAW.straight
    # A correction tightening the turn to radius 9.8 slows the robot to v(9.8).
    v = regulated_speed(prof, 110.0, 1.0 / 9.8, LAW, P)
    assert v == pytest.approx(curvature_speed_limit(1.0 / 9.8, LAW, P.radius_margin))
    assert v < LAW.turn_limit(9.8)
    # Without the limiter the arc is driven at v0.
    off = PursuitParams(limit_turn_speed=False)
    assert regulated_speed(speed_limit_profile(path, LAW, off), 110.0, 0.1, LAW, off) == LAW.straight


# -- controller (closed loop on ideal unicycle kinematics) -------------------------------------


def test_controller_on_an_arc_commands_its_curvature_and_speed():
    path = _one_arc_path()
    c = PurePursuitController(path, LAW, P)
    s = 107.0
    c._s = s - 0.5  # progress from the previous tick
    cmd = c.command(path_pose(path, s), 2.475)
    assert cmd.progress == pytest.approx(s)
    assert cmd.curvature == pytest.approx(0.1)
    assert cmd.v == pytest.approx(2.475, abs=1e-3)
    assert cmd.omega == pytest.approx(cmd.v * 0.1)
    assert not cmd.done


def test_controller_reports_the_goal():
    path = _one_arc_path()
    c = PurePursuitController(path, LAW, P)
    c._s = path.length - 0.5
    ex, ey = path.end
    cmd = c.command(Pose(ex, ey - 0.05, math.pi / 2), 1.0)
    assert cmd.done and cmd.v == 0.0 and cmd.omega == 0.0


@pytest.mark.parametrize("offset", [0.5, -0.5])
def test_controller_converges_from_a_lateral_offset(offset):
    """Ideal unicycle, exact commands at 60 Hz: the error dies out without overshoot beyond 20%."""
    path = build_path((0.0, 0.0), 0.0, [("line", 60.0), ("arc", 12.0, math.pi / 2), ("line", 40.0)])
    c = PurePursuitController(path, LAW, P)
    x, y, h, v = 0.0, offset, 0.0, 0.0
    dt = 1.0 / 60.0
    errors = []
    for _ in range(60 * 40):
        cmd = c.command(Pose(x, y, h), v)
        if cmd.done:
            break
        v, w = cmd.v, cmd.omega
        hm = h + 0.5 * w * dt
        x += v * dt * math.cos(hm)
        y += v * dt * math.sin(hm)
        h += w * dt
        errors.append((c.progress, cmd.cross_track, y))
    assert cmd.done
    late = [e for s, e, _ in errors if s > 15.0]
    assert max(late) < 0.05  # what remains is the preview anticipating the curvature steps
    overshoot = [-math.copysign(1.0, offset) * yy for s, _, yy in errors if s < 60.0]
    assert max(overshoot) < 0.2 * abs(offset)
