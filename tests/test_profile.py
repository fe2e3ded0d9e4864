"""The drive-time profile (planner.profile): exact, against closed forms and a brute-force witness."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.geometry import Arc
from arcpath.planner.profile import drive_profile, drive_time, segment_limits
from arcpath.planner.robot import RobotParams, arc_factor
from arcpath.planner.speed import SpeedLaw, path_time
from arcpath.planner.tolerances import JOINT_DEVIATION

from .common import build_path

LAW = SpeedLaw()
ROBOT = RobotParams()


def _witness(path, law, robot, cells: int = 4000) -> float:
    """Brute force: the forward-backward pass on a fine grid of every segment
    (v^2 may grow by at most 2 a ds per cell), time summed cell by cell.

    The bounds from the robot's parameters directly: the wheels (outer wheel
    v (1 + b / 2 rho)), 0.8 of the drive force's F / m (0.8 of it at most
    centripetal at an arc's top speed, the rest tangential) and of the
    torque's T / I (rho T / I tangential on an arc); around each joint whose
    curvature steps by dk, a window of no acceleration, v^2 dk / alpha long
    (alpha = min(2 a_w / b, T / I) / 1.25), at a speed whose ramp stays within
    0.0005 u of the path (dk lam^2 / 24) and fits the shorter segment."""
    share, a_f = 0.8, 0.8 * robot.drive_force / robot.mass
    turn = robot.drive_torque / robot.moment
    alpha = min(2 * robot.wheel_max_accel / robot.track_width, turn) / 1.25
    segs = []  # (length, cap, accel, curvature)
    for seg in path.segments:
        if seg.length <= 0:
            continue
        if isinstance(seg, Arc):
            factor = arc_factor(robot.track_width, seg.radius)
            cap = min(float(law.turn_limit(seg.radius)), robot.wheel_max_speed / factor)
            cap = min(cap, math.sqrt(share * a_f * seg.radius))
            acc = min(
                robot.wheel_max_accel / factor,
                math.sqrt(a_f**2 - (cap * cap / seg.radius) ** 2),
                share * turn * seg.radius,
            )
            segs.append((seg.length, cap, acc, seg.sign / seg.radius))
        else:
            segs.append((seg.length, min(law.straight, robot.wheel_max_speed), min(robot.wheel_max_accel, a_f), 0.0))
    caps, accels, ds = [], [], []
    edges = np.concatenate([[0.0], np.cumsum([g[0] for g in segs])])
    for length, cap, acc, _ in segs:
        caps += [cap] * cells
        accels += [acc] * cells
        ds += [length / cells] * cells
    caps, accels, ds = np.array(caps), np.array(accels), np.array(ds)
    mids = np.cumsum(ds) - 0.5 * ds
    for k in range(len(segs) - 1):
        dk = abs(segs[k + 1][3] - segs[k][3])
        if dk <= 1e-12:
            continue
        v2 = min(segs[k][1], segs[k + 1][1]) ** 2
        v2 = min(v2, alpha * math.sqrt(24 * 0.0005 / dk) / dk, alpha * min(segs[k][0], segs[k + 1][0]) / dk)
        lam = v2 * dk / alpha
        inside = np.abs(mids - edges[k + 1]) < 0.5 * lam
        caps[inside] = np.minimum(caps[inside], math.sqrt(v2))
        accels[inside] = 0.0
    n = caps.size
    v2 = np.empty(n + 1)  # speed^2 at the cell boundaries
    bound = np.minimum(np.concatenate([[caps[0]], caps]), np.concatenate([caps, [caps[-1]]])) ** 2
    v2[0] = 0.0
    for k in range(n):
        v2[k + 1] = min(bound[k + 1], v2[k] + 2 * accels[k] * ds[k])
    v2[n] = 0.0
    for k in range(n - 1, -1, -1):
        v2[k] = min(v2[k], v2[k + 1] + 2 * accels[k] * ds[k])
    v = np.sqrt(v2)
    return float(np.sum(2 * ds / (v[:-1] + v[1:])))


def test_a_line_from_rest_to_rest_in_closed_form():
    a, c = ROBOT.wheel_max_accel, LAW.straight
    long = build_path((0, 0), 0.0, [("line", 100.0)])
    assert drive_time(long, LAW, ROBOT) == pytest.approx(100.0 / c + c / a, rel=1e-12)  # cruise plus one ramp
    short = build_path((0, 0), 0.0, [("line", 0.5)])  # never reaches v0: accelerate, then brake
    assert drive_time(short, LAW, ROBOT) == pytest.approx(2.0 * math.sqrt(0.5 / a), rel=1e-12)
    assert len(drive_profile(short, LAW, ROBOT).pieces) == 2


def test_wheels_cap_the_speed_law_on_lines_and_on_arcs():
    robot = RobotParams(wheel_max_speed=3.0, track_width=4.0)
    law = SpeedLaw(straight=15.0)
    path = build_path((0, 0), 0.0, [("line", 30.0), ("arc", 20.0, 1.0), ("line", 30.0)])
    line, arc, _ = segment_limits(path, law, robot)
    assert line.speed == 3.0 and line.accel == robot.wheel_max_accel
    # The outer wheel runs at v (1 + b / (2 rho)) = 1.1 v on radius 20.
    assert arc.speed == pytest.approx(min(float(law.turn_limit(20.0)), 3.0 / 1.1))
    assert arc.accel == pytest.approx(robot.wheel_max_accel / 1.1)
    assert drive_time(path, law, robot) > path_time(path, SpeedLaw(straight=3.0))


PATHS = {
    "seed-like": [("line", 40.0), ("arc", 10.0, 1.2), ("line", 25.0), ("arc", 10.0, -0.8), ("line", 60.0)],
    "short legs": [("line", 0.4), ("arc", 12.0, 0.05), ("line", 0.3)],
    "slow arcs": [("line", 5.0), ("arc", 8.5, 2.0), ("arc", 9.0, -1.0), ("line", 1.0)],
    "S-bend": [("arc", 11.0, 1.0), ("arc", 11.0, -1.0)],
    "fast arc": [("line", 2.0), ("arc", 30.0, 0.5), ("line", 2.0)],
}


@pytest.mark.parametrize("name", list(PATHS))
def test_the_exact_profile_matches_the_brute_force_witness(name):
    path = build_path((3.0, -2.0), 0.4, PATHS[name])
    exact = drive_time(path, LAW, ROBOT)
    assert exact == pytest.approx(_witness(path, LAW, ROBOT), rel=2e-4)
    assert exact >= path_time(path, LAW)  # the paper's model changes speed instantly


def test_random_paths_match_the_witness_and_keep_every_bound():
    rng = np.random.default_rng(13)
    for _ in range(12):
        pieces = []
        for _ in range(rng.integers(1, 6)):
            if rng.random() < 0.5:
                pieces.append(("line", float(rng.uniform(0.05, 30.0))))
            else:
                pieces.append(("arc", float(rng.uniform(8.0, 25.0)), float(rng.uniform(-2.0, 2.0))))
        robot = RobotParams(wheel_max_speed=float(rng.uniform(2.0, 9.0)), wheel_max_accel=float(rng.uniform(2.0, 30.0)))
        path = build_path((0.0, 0.0), 0.0, pieces)
        prof = drive_profile(path, LAW, robot)
        assert prof.time == pytest.approx(_witness(path, LAW, robot, cells=3000), rel=5e-4)
        limits = [lim for seg, lim in zip(path.segments, segment_limits(path, LAW, robot))]
        starts = path.segment_starts
        assert prof.pieces[0].v0 == 0.0 and prof.pieces[-1].v1 == pytest.approx(0.0, abs=1e-12)
        assert prof.pieces[0].s0 == 0.0 and prof.pieces[-1].s1 == pytest.approx(path.length)
        for p, q in zip(prof.pieces, prof.pieces[1:]):
            assert q.s0 == p.s1 and q.t0 == p.t1 and q.v0 == pytest.approx(p.v1, abs=1e-9)  # continuous
        for p in prof.pieces:
            i, _ = path.locate(0.5 * (p.s0 + p.s1))
            window = [
                j for j in prof.joints if j.s - 0.5 * j.length - 1e-9 <= p.s0 and p.s1 <= j.s + 0.5 * j.length + 1e-9
            ]
            if (
                window and p.s1 - p.s0 > 1e-9
            ):  # a joint window: one cruise inside it, no faster than its speed or its segments'
                j = window[0]
                assert p.accel == 0.0 and p.v0 == p.v1 <= j.speed * (1 + 1e-12)
                assert p.s1 <= j.s + 0.5 * j.length + 1e-9
                k, _ = path.locate(j.s - 1e-9)
                assert j.speed <= min(limits[k].speed, limits[k + 1].speed) * (1 + 1e-12)
                assert abs(j.step) * j.length**2 / 24 <= JOINT_DEVIATION * (1 + 1e-9)  # the ramp keeps to the path
                continue
            assert p.s1 <= starts[i + 1] + 1e-9 and p.s0 >= starts[i] - 1e-9  # inside one segment
            assert max(p.v0, p.v1) <= limits[i].speed * (1 + 1e-12)
            assert abs(p.accel) <= limits[i].accel * (1 + 1e-9)


def test_time_and_position_queries_invert_each_other():
    path = build_path((1.0, 1.0), 0.0, PATHS["seed-like"])
    prof = drive_profile(path, LAW, ROBOT)
    for s in np.linspace(0.0, path.length, 41):
        t = prof.time_at(float(s))
        assert prof.progress_at(t) == pytest.approx(s, abs=1e-7)
        assert prof.speed_at_time(t) == pytest.approx(prof.speed_at(float(s)), abs=1e-6) or s in (0.0, path.length)
        x, y = prof.point_at(t)
        assert (x, y) == pytest.approx(path.point_at(prof.progress_at(t)))
        assert prof.pose_at(t) == pytest.approx((x, y, path.heading_at(prof.progress_at(t))))
    assert prof.point_at(-1.0) == path.start and prof.point_at(prof.time + 1.0) == pytest.approx(path.end)
    assert prof.time_at(path.length) == prof.time and prof.progress_at(prof.time) == path.length
    # v = ds/dt: the speed is the slope of progress over time.
    t = np.linspace(0.01, prof.time - 0.01, 200)
    s = np.array([prof.progress_at(float(x)) for x in t])
    v = np.array([prof.speed_at_time(float(x)) for x in t])
    h = 1e-6
    slope = np.array([(prof.progress_at(float(x) + h) - prof.progress_at(float(x) - h)) / (2 * h) for x in t])
    assert slope == pytest.approx(v, abs=1e-4)
    assert np.all(np.diff(s) >= 0)


def test_a_broken_pass_fails_the_witness(monkeypatch):
    """The witness can fail: without the backward pass the robot would not stop in time."""
    import arcpath.planner.profile as profile

    path = build_path((0.0, 0.0), 0.0, PATHS["seed-like"])
    good = drive_time(path, LAW, ROBOT)
    real = profile._segment_pieces if hasattr(profile, "_segment_pieces") else None
    assert real is not None

    def no_braking(s0, length, cap, accel, v_in, v_out):
        return real(s0, length, cap, accel, v_in, cap)

    monkeypatch.setattr(profile, "_segment_pieces", no_braking)
    broken = profile.drive_time(path, LAW, ROBOT)
    assert broken != pytest.approx(_witness(path, LAW, ROBOT), rel=2e-4)
    assert broken < good


ROBOTS = {
    "slow wheels": RobotParams(wheel_max_accel=1.0),
    "wide track": RobotParams(track_width=40.0),
    "heavy": RobotParams(mass=400.0),
    "weak drive": RobotParams(drive_force=5.0),
    "weak torque": RobotParams(drive_torque=10.0),
    "wide body": RobotParams(radius=9.0),
    "all at once": RobotParams(wheel_max_accel=1.0, track_width=40.0, mass=400.0, radius=9.0),
}


@pytest.mark.parametrize("robot", list(ROBOTS))
@pytest.mark.parametrize("name", ["seed-like", "S-bend", "slow arcs"])
def test_force_torque_and_joint_windows_match_the_witness(robot, name):
    path = build_path((3.0, -2.0), 0.4, PATHS[name])
    bot = ROBOTS[robot]
    exact = drive_profile(path, LAW, bot)
    assert exact.time == pytest.approx(_witness(path, LAW, bot, cells=3000), rel=5e-4)
    # every such robot is slower than the default one, by its windows and its drives
    assert exact.time > drive_time(path, LAW, ROBOT) and len(exact.joints) == len(PATHS[name]) - 1
