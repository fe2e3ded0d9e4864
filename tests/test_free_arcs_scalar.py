"""FreeArcs.interval_at (one angle, on floats) and the one-angle paths of
interval_of and arc_ok give, bit for bit, what the per-interval NumPy test
gives: on random free arcs, wrapping ones, and angles on and a hair beside
the interval ends (ARC_SLACK)."""

from __future__ import annotations

import math

import numpy as np

from arcpath.planner.graph import ARC_SLACK, FreeArcs
from arcpath.planner.search import arc_ok, arc_ok_at
from arcpath.planner.tangents import TWO_PI


def _witness(lo: np.ndarray, hi: np.ndarray, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first interval holding each angle and the position in it, one interval at a time in NumPy."""
    idx = np.full(angles.shape, -1, dtype=int)
    pos = np.zeros(angles.shape)
    for i in range(len(lo)):
        width = np.mod(hi[i] - lo[i], TWO_PI)
        p = np.mod(angles - (lo[i] - ARC_SLACK), TWO_PI) - ARC_SLACK
        inside = (p <= width + ARC_SLACK) & (idx < 0)
        idx[inside] = i
        pos[inside] = p[inside]
    return idx, pos


def _cases(seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(400):
        k = int(rng.integers(0, 5))
        cuts = np.sort(rng.uniform(0, TWO_PI, 2 * k))
        lo, hi = cuts[0::2], cuts[1::2]
        if k and rng.random() < 0.4:  # intervals that wrap past 0
            lo, hi = np.mod(lo + 3.0, TWO_PI), np.mod(hi + 3.0, TWO_PI)
        edges = np.concatenate([lo, hi])
        angles = np.concatenate(
            [
                rng.uniform(-7, 7, 10),
                edges,
                edges - ARC_SLACK,
                edges + ARC_SLACK,
                edges - 2 * ARC_SLACK,
                edges + 2 * ARC_SLACK,
                edges + TWO_PI,
                np.nextafter(edges, 10.0),
            ]
        )
        yield FreeArcs(False, lo, hi), angles


def test_interval_at_matches_the_numpy_test_bit_for_bit():
    checked = 0
    for free, angles in _cases(1):
        idx, pos = _witness(free.lo, free.hi, angles)
        for a, i, p in zip(angles, idx, pos):
            got = free.interval_at(float(a))
            assert got[0] == i and got[1] == p, (free, a, got, (i, p))
            one = free.interval_of(np.array([a]))
            assert one[0].shape == (1,) and one[0][0] == i and one[1][0] == p
            zero = free.interval_of(np.array(a))
            assert zero[0].shape == () and zero[0] == i and zero[1] == p
            checked += 1
        many = free.interval_of(angles)
        assert np.array_equal(many[0], idx) and np.array_equal(many[1], pos)
    assert checked > 10000


def test_whole_circle_interval_at():
    free = FreeArcs(True, np.empty(0), np.empty(0))
    for a in (-7.0, -1e-12, 0.0, 3.0, TWO_PI, 20.0):
        assert free.interval_at(a) == (0, float(np.mod(a, TWO_PI)))


def test_arc_ok_with_one_start_angle_matches_the_array_form():
    rng = np.random.default_rng(2)
    hits = 0
    for free, angles in _cases(3):
        a_from = float(rng.choice(angles))
        for orient in (1.0, -1.0):
            ok1, sw1 = arc_ok(free, a_from, angles, orient)
            ok2, sw2 = arc_ok(free, np.full(len(angles), a_from), angles, orient)
            assert np.array_equal(ok1, ok2) and np.array_equal(sw1, sw2)
            hits += int(ok1.sum())
    assert hits > 1000  # feasible arcs are common, not only blocked ones
    assert math.isfinite(hits)


def test_arc_ok_at_matches_arc_ok_bit_for_bit():
    rng = np.random.default_rng(4)
    feasible = 0
    for free, angles in list(_cases(5)) + [(FreeArcs(True, np.empty(0), np.empty(0)), rng.uniform(-7, 7, 40))]:
        for a_from in rng.choice(angles, 6):
            for orient in (1.0, -1.0):
                # and a hair behind the start: a full loop, taken as none
                ends = np.concatenate([angles, a_from - orient * np.array([0.5e-8, 2e-8, 0.0])])
                ok, sweep = arc_ok(free, np.full(len(ends), a_from), ends, orient)
                for k, a_to in enumerate(ends):
                    got = arc_ok_at(free, float(a_from), float(a_to), orient)
                    assert got == (bool(ok[k]), float(sweep[k])), (free, a_from, a_to, orient)
                    feasible += int(ok[k])
    assert feasible > 10000
