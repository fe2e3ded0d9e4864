"""The controller's pose filter (PursuitParams.pose_filter) and its goal moved off the floor's edge.

* The filter's estimate of a robot seen through Gaussian noise has the error
  the steady-state scalar Kalman filter predicts (closed form), and is the
  pose seen itself when the poses agree with the measured motion.
* In the physics it cuts the tracking error under pose noise, and leaves an
  undisturbed run exactly as it was.
* ``edge_goal_shift`` and its split along and across the path's last heading.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.controllers import Pose, PurePursuitController, PursuitParams
from arcpath.controllers.pursuit import edge_goal_shift
from arcpath.planner.scene import Scene
from arcpath.planner.speed import SpeedLaw
from arcpath.sim import Disturbance, simulate

from .common import build_path

LAW = SpeedLaw()
EMPTY = Scene("empty", (-1000.0, -1000.0, 1000.0, 1000.0), 10.0, 10.0)
RAW = PursuitParams(pose_filter=False)


def _one_arc():
    return build_path((0.0, 0.0), 0.0, [("line", 60.0), ("arc", 10.0, math.pi / 2), ("line", 40.0)])


def _steady_rms(q: float, r: float) -> float:
    """RMS error of the filter's estimate of a robot its motion predicts
    exactly (no process noise in truth), seen through white noise ``r``, in
    the steady state: the fixed point of the scalar Kalman recursion with
    process noise ``q``, whose noise estimate (the mean squared innovation,
    ``var + r^2``, less the prior ``P + q^2``) is fed back into the gain ``K``,
    and the error variance ``var = K r^2 / (2 - K)`` of ``e' = (1 - K) e + K n``."""
    var, P = 0.0, 0.0
    for _ in range(10_000):
        prior = P + q * q
        noise = max(var + r * r - prior, 0.0)
        K = prior / (prior + noise)
        P = (1.0 - K) * prior
        var = K * r * r / (2.0 - K)
    return math.sqrt(var)


def _watch(ctrl: PurePursuitController, sigma: float, sigma_h: float, ticks: int, seed: int = 0):
    """A robot driving straight along +x at 2 u/s, seen with noise; the estimate's errors."""
    rng = np.random.default_rng(seed)
    errs = []
    for k in range(ticks):
        t = k / 60.0
        x = 2.0 * t
        nx, ny, nh = rng.standard_normal(3)
        ctrl.command(Pose(x + sigma * nx, sigma * ny, sigma_h * nh), 2.0, t, 0.0)
        est = ctrl.pose_estimate
        assert est is not None
        errs.append((est.x - x, est.y, est.heading))
    return np.array(errs)


def _controller(params: PursuitParams = PursuitParams()) -> PurePursuitController:
    return PurePursuitController(build_path((0.0, 0.0), 0.0, [("line", 500.0)]), LAW, params)


def test_the_estimate_has_the_steady_state_kalman_error():
    p = PursuitParams()
    sigma, sigma_h = 0.05, math.radians(0.5)
    ctrl = _controller(PursuitParams(slip_allowance=0.0))  # the toy robot ignores the speed commanded
    errs = _watch(ctrl, sigma, sigma_h, 6000)[600:]  # past the noise estimate's warm-up
    assert ctrl.disturbed and not ctrl.slip_detected  # noise seen: a goal on the floor's edge would be moved
    pos_rms = math.sqrt(np.mean(errs[:, :2] ** 2))
    head_rms = math.sqrt(np.mean(errs[:, 2] ** 2))
    assert pos_rms == pytest.approx(_steady_rms(p.pose_process_noise, sigma), rel=0.1)
    assert head_rms == pytest.approx(_steady_rms(p.heading_process_noise, sigma_h), rel=0.1)
    assert pos_rms < 0.35 * sigma and head_rms < 0.3 * sigma_h  # the figures in PursuitParams' docstring


def test_poses_that_agree_with_the_motion_are_taken_as_they_are():
    ctrl = _controller(PursuitParams(slip_allowance=0.0))
    errs = _watch(ctrl, 0.0, 0.0, 200)
    assert np.abs(errs).max() < 1e-12
    assert not ctrl.disturbed


def test_without_a_yaw_rate_or_with_the_filter_off_the_pose_seen_is_steered_by():
    for ctrl, kwargs in ((_controller(), {}), (_controller(RAW), {"yaw_rate": 0.0})):
        for k in range(5):
            ctrl.command(Pose(0.1 * k, 0.05 * (-1) ** k, 0.0), 2.0, k / 60.0, **kwargs)
        assert ctrl.pose_estimate is None


def test_pose_noise_tracks_closer_with_the_filter_and_an_undisturbed_run_is_unchanged():
    noisy = Disturbance(pose_sigma=0.05, heading_sigma=math.radians(0.5), seed=3)
    filtered = simulate(EMPTY, _one_arc(), disturbance=noisy)
    raw = simulate(EMPTY, _one_arc(), pursuit=RAW, disturbance=noisy)
    assert filtered.clean and raw.clean
    assert filtered.max_tracking_error < 0.6 * raw.max_tracking_error
    a, b = simulate(EMPTY, _one_arc()), simulate(EMPTY, _one_arc(), pursuit=RAW)
    assert a.time == b.time and a.trace.x.tolist() == b.trace.x.tolist() and a.trace.y.tolist() == b.trace.y.tolist()


# --------------------------------------------------------------------------- a goal on the floor's edge


@pytest.mark.parametrize(
    ("end", "shift"),
    [
        ((0.0, 0.0), (0.035, 0.035)),
        ((800.0, 0.0), (-0.035, 0.035)),
        ((0.0, 400.0), (0.035, 0.0)),
        ((400.0, 799.99), (0.0, -0.025)),
        ((400.0, 400.0), (0.0, 0.0)),
    ],
)
def test_edge_goal_shift_moves_the_end_inside_by_the_margin(end, shift):
    assert edge_goal_shift(end, (0.0, 0.0, 800.0, 800.0), 0.035) == pytest.approx(shift, abs=1e-12)
    assert edge_goal_shift(end, None, 0.035) == (0.0, 0.0)
    assert edge_goal_shift(end, (0.0, 0.0, 800.0, 800.0), 0.0) == (0.0, 0.0)


def test_the_move_splits_into_stopping_short_and_steering_aside():
    # the seed tour's last line, into the corner O at 12.2 deg above the bottom edge
    h = math.atan2(-50.226, -232.115)
    path = build_path((232.115, 50.226), h, [("line", math.hypot(232.115, 50.226))])
    p = PursuitParams()
    ctrl = PurePursuitController(path, LAW, p, bounds=(0.0, 0.0, 800.0, 800.0))
    assert ctrl.goal_shift == pytest.approx((0.05, 0.05))
    d = (math.cos(h), math.sin(h))
    along = 0.05 * d[0] + 0.05 * d[1]
    assert -along == pytest.approx(0.0594, abs=1e-4)  # more than the cap: stop short by the cap
    assert ctrl.goal_short == pytest.approx(0.4 * p.goal_tolerance)
    aside = ctrl.goal_aside
    assert aside[0] * d[0] + aside[1] * d[1] == pytest.approx(0.0, abs=1e-15)
    assert aside == pytest.approx((0.05 - along * d[0], 0.05 - along * d[1]))
    # where the robot is steered to stop: inside both edges, within the goal tolerance of O
    gx = path.end[0] - ctrl.goal_short * d[0] + aside[0]
    gy = path.end[1] - ctrl.goal_short * d[1] + aside[1]
    assert min(gx, gy) > 0.03 and math.hypot(gx, gy) < 0.6 * p.goal_tolerance
    # a path ending in the middle of the floor is not moved
    inside = PurePursuitController(path, LAW, p, bounds=(-800.0, -800.0, 800.0, 800.0))
    assert (inside.goal_shift, inside.goal_short, inside.goal_aside) == ((0.0, 0.0), 0.0, (0.0, 0.0))


def test_the_goal_move_keeps_a_noisy_robot_off_the_floor_corner():
    """Driven into the floor's corner under pose noise, the robot's centre
    stays inside the floor with the goal moved; driven to the corner itself
    it crosses the edge (and touches the wall) in some of the same runs."""
    corner = Scene("corner", (0.0, 0.0, 100.0, 100.0), 2.5, 0.0)
    h = math.atan2(-10.0, -46.0)  # 12.3 deg above the bottom edge, as the seed tour comes in
    path = build_path((46.0, 10.0), h, [("line", math.hypot(46.0, 10.0))])
    moved, exact = [], []
    for seed in range(6):
        d = Disturbance(slip=0.05, pose_sigma=0.05, heading_sigma=math.radians(0.5), seed=seed)
        moved.append(simulate(corner, path, disturbance=d))
        exact.append(simulate(corner, path, pursuit=PursuitParams(edge_margin=0.0), disturbance=d))
    assert all(r.clean for r in moved)
    assert min(min(r.trace.x.min(), r.trace.y.min()) for r in moved) > 0.0
    assert min(min(r.trace.x.min(), r.trace.y.min()) for r in exact) < 0.0


def test_the_estimate_is_carried_sideways_by_the_lateral_speed():
    """A robot pushed sideways at 1 u/s (heading along +x): with the lateral
    speed the estimate is unbiased; without it, it lags the robot by about
    (1 - K) / K ticks of that motion (K the gain, 0.18 here: 0.07 u)."""

    def mean_lateral_error(tell: bool) -> float:
        ctrl = _controller(PursuitParams(slip_allowance=0.0))
        rng = np.random.default_rng(5)
        errs = []
        for k in range(3000):
            t = k / 60.0
            nx, ny, nh = rng.standard_normal(3)
            seen = Pose(2.0 * t + 0.05 * nx, 1.0 * t + 0.05 * ny, math.radians(0.5) * nh)
            ctrl.command(seen, 2.0, t, 0.0, 1.0 if tell else 0.0)
            est = ctrl.pose_estimate
            assert est is not None
            errs.append(est.y - 1.0 * t)
        return float(np.mean(errs[600:]))

    assert abs(mean_lateral_error(True)) < 0.005
    assert mean_lateral_error(False) < -0.04
