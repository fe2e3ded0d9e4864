"""The drive profile at its joints: continuous, within every segment's bounds, on paths of
short pieces where braking for the end reaches back over several segments."""

from __future__ import annotations

import itertools
import math

import numpy as np

from arcpath.planner.geometry import Arc
from arcpath.planner.profile import drive_profile
from arcpath.planner.robot import RobotParams
from arcpath.planner.speed import SpeedLaw

from .common import build_path

LAW = SpeedLaw()
ROBOT = RobotParams()


def _pieces(seed: int) -> list[tuple]:
    """A seeded path: 3-8 pieces, lines of 0.05-1.5 u and arcs of radius 10-16 u (v = 2.5-4.9 u/s)
    sweeping up to 0.3 rad: most pieces are shorter than the 0.6 u a robot at 5 u/s needs to
    stop, or than it needs to get from an arc's speed back to 5 u/s."""
    rng = np.random.default_rng(seed)
    out: list[tuple] = [("line", float(rng.uniform(5.0, 30.0)))]  # room to get up to speed
    for _ in range(int(rng.integers(3, 9))):
        if rng.random() < 0.5:
            out.append(("line", float(rng.uniform(0.05, 1.5))))
        else:
            out.append(("arc", float(rng.uniform(10.0, 16.0)), float(rng.choice([-1, 1]) * rng.uniform(0.002, 0.3))))
    return out


def test_the_profile_is_continuous_and_within_each_segments_bounds():
    checked_joints = 0
    for seed in range(60):
        path = build_path((0.0, 0.0), 0.0, _pieces(seed))
        prof = drive_profile(path, LAW, ROBOT)
        p = prof.pieces
        assert p[0].v0 == 0.0 and p[-1].v1 == 0.0 and p[0].s0 == 0.0  # rest to rest
        assert math.isclose(p[-1].s1, path.length, rel_tol=0, abs_tol=1e-9)
        for a, b in itertools.pairwise(p):  # no jump in position, time or speed from one piece to the next
            assert math.isclose(a.s1, b.s0, abs_tol=1e-9) and math.isclose(a.t1, b.t0, abs_tol=1e-9)
            assert math.isclose(a.v1, b.v0, rel_tol=1e-9, abs_tol=1e-9), (seed, a, b)
            checked_joints += 1
        starts = path.segment_starts
        for q in p:
            if q.s1 - q.s0 < 1e-9:
                continue  # a sliver at a joint (round-off): which segment it is in is moot
            # the piece lies in one segment; its speeds and acceleration keep that segment's bounds
            mid = 0.5 * (q.s0 + q.s1)
            k = max(i for i, s0 in enumerate(starts[:-1]) if s0 <= mid)
            seg = path.segments[k]
            rho = seg.radius if isinstance(seg, Arc) else math.inf
            cap = min(float(LAW.turn_limit(rho)) if isinstance(seg, Arc) else LAW.straight, ROBOT.speed_cap(rho))
            assert max(q.v0, q.v1) <= cap * (1 + 1e-9), (seed, q, cap)
            assert abs(q.accel) <= ROBOT.accel_cap(rho) * (1 + 1e-9)
            assert math.isclose(q.v1**2 - q.v0**2, 2.0 * q.accel * (q.s1 - q.s0), rel_tol=1e-9, abs_tol=1e-9)
            assert math.isclose(q.t1 - q.t0, 2.0 * (q.s1 - q.s0) / (q.v0 + q.v1), rel_tol=1e-9, abs_tol=1e-9)
    assert checked_joints > 200
