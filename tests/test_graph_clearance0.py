"""Clearance 0: segments that run along an obstacle's edge are free (touching is allowed)."""

from __future__ import annotations

import math

import numpy as np

from arcpath.planner.graph import _obstacle_index, segments_clear
from arcpath.planner.scene import PolygonObstacle, Scene


def _ring_scene(clearance: float) -> tuple[Scene, np.ndarray]:
    # A convex 80-gon of radius 1000 (edges ~78 u, irrational directions) and its edges as segments.
    k = 80
    verts = tuple(
        (
            round(1500 + 1000 * math.cos(2 * math.pi * i / k + 0.1), 3),
            round(1500 + 1000 * math.sin(2 * math.pi * i / k + 0.1), 3),
        )
        for i in range(k)
    )
    scene = Scene("ring", (0.0, 0.0, 3000.0, 3000.0), clearance, 0.0, obstacles=(PolygonObstacle("ring", verts),))
    return scene, np.array(verts, dtype=float)


def test_edges_of_an_obstacle_are_clear_at_clearance_zero():
    # 80 long segments is enough to take the end-piece prefilter path; every one
    # lies on the obstacle's boundary, so every one is clear.
    scene, v = _ring_scene(0.0)
    ok = segments_clear(_obstacle_index(scene), scene, v, np.roll(v, -1, axis=0))
    assert ok.all(), f"{int((~ok).sum())} of {len(ok)} boundary segments culled"


def test_chords_through_the_obstacle_are_blocked_at_clearance_zero():
    scene, v = _ring_scene(0.0)
    ok = segments_clear(_obstacle_index(scene), scene, v, np.roll(v, -2, axis=0))
    assert not ok.any()


def test_edges_are_blocked_at_a_positive_clearance():
    scene, v = _ring_scene(10.0)
    ok = segments_clear(_obstacle_index(scene), scene, v, np.roll(v, -1, axis=0))
    assert not ok.any()
