"""A bulk proof that every segment between two discs misses the clearance
(issue 14: an eager query's waypoint rings, seen by each other and by the
static circles), against the exact clearance test.

``discs_blocked`` says True only where each segment from a point of one disc
to a point of the other crosses a convex hull inside an obstacle's clearance
(``clearance_hulls``). The witness is ``segments_clear``: for every pair it
proves, on the seed floor and random ones (discs, convex and non-convex
polygons), segments between random points of the two discs, points on their
rims, and the four tangents between the two rims must all be blocked. The
query's tangents against the rows ``tangents_between`` keeps, with the proof
left out, are tested in tests/test_query_tangents.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.graph import build_graph, clearance_hulls, discs_blocked, segments_clear
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.tangents import tangent_segments
from arcpath.planner.tolerances import CLEARANCE_TOL

from .common import seed_scene


def _points(rng, c: np.ndarray, r: np.ndarray, k: int) -> np.ndarray:
    """``k`` points per disc, inside and on the rim: shape (discs, k, 2)."""
    t = rng.uniform(0.0, 2 * math.pi, (len(c), k))
    rho = r[:, None] * np.sqrt(rng.uniform(0.0, 1.0, (len(c), k)))
    rho[:, : k // 3] = r[:, None]  # a third on the rim
    return c[:, None, :] + np.stack([rho * np.cos(t), rho * np.sin(t)], axis=2)


def _witness(scene: Scene, c1, r1, c2, r2, rng, k: int = 24) -> np.ndarray:
    """Per pair, whether every sampled segment between the two discs (and
    every tangent between their rims) is blocked by the exact test."""
    obs = build_graph(scene, lazy=False).obstacles
    n = len(c1)
    a, b = _points(rng, c1, r1, k), _points(rng, c2, r2, k)
    p1, p2 = a.reshape(-1, 2), b.reshape(-1, 2)
    blocked = ~segments_clear(obs, scene, p1, p2).reshape(n, k)
    out = blocked.all(axis=1)
    for s1 in (1.0, -1.0):
        for s2 in (1.0, -1.0):
            q1, q2, length = tangent_segments(c1, r1, np.full(n, s1), c2, r2, np.full(n, s2))
            ok = np.isfinite(length)
            tb = np.ones(n, dtype=bool)
            tb[ok] = ~segments_clear(obs, scene, q1[ok], q2[ok])
            out &= tb
    return out


def _random_pairs(scene: Scene, rng, n: int):
    x0, y0, x1, y1 = scene.bounds
    c1 = np.stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)], axis=1)
    c2 = np.stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)], axis=1)
    r1 = rng.choice([0.0, 5.0, 12.0, 26.0], n)
    r2 = rng.choice([0.0, 5.0, 12.0, 26.0], n)
    return c1, r1, c2, r2


@pytest.mark.parametrize(
    "scene",
    [
        seed_scene(),
        random_scene(RandomSceneParams(30, 1, 600.0, clearance=8.0)),
        random_scene(RandomSceneParams(60, 2, 700.0, clearance=3.0, min_turn_radius=9.0)),
        random_scene(RandomSceneParams(15, 3, 400.0, clearance=20.0, min_turn_radius=20.0)),
    ],
    ids=["seed", "random 1", "random 2", "random 3"],
)
def test_every_segment_between_discs_proved_blocked_is_blocked(scene: Scene) -> None:
    rng = np.random.default_rng(11)
    hulls = clearance_hulls(scene)
    assert len(hulls) > 0
    c1, r1, c2, r2 = _random_pairs(scene, rng, 600)
    proved = discs_blocked(hulls, c1, r1, c2, r2)
    assert 0.1 * len(proved) < proved.sum()  # not vacuous
    witness = _witness(scene, c1[proved], r1[proved], c2[proved], r2[proved], rng)
    assert witness.all(), np.flatnonzero(proved)[~witness]
    # and it is not the whole story: some pairs it leaves have a clear segment
    left = np.flatnonzero(~proved)[:200]
    assert not _witness(scene, c1[left], r1[left], c2[left], r2[left], rng).all()


def test_a_segment_a_hair_outside_the_clearance_is_not_proved() -> None:
    """Points whose segment passes a disc obstacle at the clearance (less
    CLEARANCE_TOL) and a hair more, the segment clear: not proved blocked;
    well inside it: proved."""
    d = 10.0
    scene = Scene(
        name="hair",
        bounds=(0.0, 0.0, 400.0, 400.0),
        clearance=d,
        min_turn_radius=d,
        obstacles=(CircleObstacle("disc", (200.0, 200.0), 40.0),),
    )
    hulls = clearance_hulls(scene)
    obs = build_graph(scene, lazy=False).obstacles
    for off, want in ((d - CLEARANCE_TOL + 1e-9, False), (d - CLEARANCE_TOL + 1e-6, False), (0.5 * d, True)):
        y = 200.0 + 40.0 + off  # a horizontal segment this far above the disc's top
        c1, c2 = np.array([[50.0, y]]), np.array([[350.0, y]])
        zero = np.zeros(1)
        assert discs_blocked(hulls, c1, zero, c2, zero)[0] == want
        assert segments_clear(obs, scene, c1, c2)[0] == (not want)


def test_a_segment_through_a_notch_is_not_proved() -> None:
    """A U-shaped obstacle: segments into its notch are clear, and a chord
    across the notch (the polygon is not convex) must not prove them blocked."""
    u = (
        (0.0, 0.0),
        (300.0, 0.0),
        (300.0, 300.0),
        (200.0, 300.0),
        (200.0, 100.0),
        (100.0, 100.0),
        (100.0, 300.0),
        (0.0, 300.0),
    )
    scene = Scene(
        name="notch",
        bounds=(-50.0, -50.0, 400.0, 450.0),
        clearance=10.0,
        min_turn_radius=10.0,
        obstacles=(PolygonObstacle("u", u),),
    )
    obs = build_graph(scene, lazy=False).obstacles
    rng = np.random.default_rng(3)
    n = 400
    c1 = np.stack([rng.uniform(125.0, 175.0, n), rng.uniform(320.0, 440.0, n)], axis=1)  # above the notch
    c2 = np.stack([rng.uniform(125.0, 175.0, n), rng.uniform(130.0, 280.0, n)], axis=1)  # in it
    r = np.full(n, 2.0)
    assert segments_clear(obs, scene, c1, c2).all()
    assert not discs_blocked(clearance_hulls(scene), c1, r, c2, r).any()
