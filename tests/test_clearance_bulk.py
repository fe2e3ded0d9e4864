"""The bulk clearance test (``segments_clear``: discs in closed form, polygons
in NumPy edge by edge, shapely only near the threshold) against shapely pair
by pair, on hard small floors: segments that run along an edge at the
clearance, a hair inside or outside it, through vertices, inside polygons,
of zero length; convex and non-convex polygons; few obstacles (every segment
paired with every obstacle) and many (through the box tree and end pieces);
clearances 10, a hair above CLEARANCE_TOL and 0."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from arcpath.planner.graph import build_graph, polygon_distances, segments_clear
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.tangents import point_segment_distance
from arcpath.planner.tolerances import CLEARANCE_TOL


def _floor(seed: int, n: int, clearance: float, size: float = 1000.0) -> Scene:
    """``n`` obstacles: discs, convex polygons and non-convex stars, apart or touching."""
    rng = np.random.default_rng(seed)
    obstacles = []
    for k in range(n):
        cx, cy = rng.uniform(0.1 * size, 0.9 * size, 2)
        kind = k % 3
        if kind == 0:
            obstacles.append(CircleObstacle(f"disc {k}", (float(cx), float(cy)), float(rng.uniform(5, 40))))
            continue
        m = int(rng.integers(3, 9))
        ang = np.sort(rng.uniform(0, 2 * math.pi, m))
        if kind == 1:  # convex: on a circle
            rad = np.full(m, rng.uniform(10, 60))
        else:  # star-shaped, non-convex
            rad = rng.uniform(8, 70, m)
        verts = tuple(
            (round(float(cx + r * math.cos(a)), 3), round(float(cy + r * math.sin(a)), 3)) for a, r in zip(ang, rad)
        )
        if abs(shapely.Polygon(verts).area) > 1.0 and shapely.Polygon(verts).is_valid:
            obstacles.append(PolygonObstacle(f"poly {k}", verts))
    return Scene("bulk", (0.0, 0.0, size, size), clearance, 0.0, obstacles=tuple(obstacles))


def _segments(scene: Scene, seed: int, n_random: int) -> tuple[np.ndarray, np.ndarray]:
    """Random segments, and for every polygon edge and vertex the hard ones."""
    rng = np.random.default_rng(seed + 1000)
    lo, hi = scene.bounds[0], scene.bounds[2]
    a = [rng.uniform(lo, hi, (n_random, 2))]
    b = [a[0] + rng.normal(0, 300, (n_random, 2))]
    limit = scene.clearance - CLEARANCE_TOL
    offsets = [scene.clearance, limit, limit + 1e-9, limit - 1e-9, limit + 1e-7, limit - 1e-7, limit + 3e-7, 0.0]
    for ob in scene.obstacles:
        if isinstance(ob, CircleObstacle):
            # Tangent lines at the clearance and around it.
            for off in offsets:
                phi = rng.uniform(0, 2 * math.pi)
                n = np.array([math.cos(phi), math.sin(phi)])
                t = np.array([-n[1], n[0]])
                p = np.array(ob.center) + (ob.radius + off) * n
                a.append((p - 50 * t)[None])
                b.append((p + 50 * t)[None])
            continue
        v = np.array(ob.vertices)
        w = np.roll(v, -1, axis=0)
        e = w - v
        length = np.hypot(*e.T)[:, None]
        out = np.stack([e[:, 1], -e[:, 0]], axis=1) / length  # outward normal of a CCW edge
        for off in offsets:
            # Along each edge, shifted out by off, a little longer than the edge.
            a.append(v + off * out - 5 * e / length)
            b.append(w + off * out + 5 * e / length)
        a.append(v)  # vertex to vertex: edges, diagonals (through vertices, inside or out)
        b.append(np.roll(v, -2, axis=0))
        centre = v.mean(axis=0)
        a.append(0.8 * centre + 0.2 * v)  # short segments near the middle (inside a star, mostly)
        b.append(0.9 * centre + 0.1 * w)
        a.append(v + 2 * out)  # zero length, near a vertex
        b.append(v + 2 * out)
    return np.concatenate(a), np.concatenate(b)


def _reference(scene: Scene, p1: np.ndarray, p2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """segments_clear's contract, one segment and one obstacle at a time (shapely
    for polygons); and each segment's least margin (u) to the threshold."""
    d = scene.clearance
    xmin, ymin, xmax, ymax = scene.bounds
    out = np.ones(len(p1), dtype=bool)
    margin = np.full(len(p1), np.inf)
    for i, (a, b) in enumerate(zip(p1, p2)):
        if not all(xmin - 1e-7 <= p[0] <= xmax + 1e-7 and ymin - 1e-7 <= p[1] <= ymax + 1e-7 for p in (a, b)):
            out[i] = False
            continue
        line = shapely.LineString([a, b])
        for ob in scene.obstacles:
            if isinstance(ob, CircleObstacle):
                dist = point_segment_distance(np.array(ob.center), a, b) - ob.radius
                bad = dist < d - CLEARANCE_TOL
            elif d > CLEARANCE_TOL:
                dist = shapely.distance(line, shapely.Polygon(ob.vertices))
                bad = dist < d - CLEARANCE_TOL
            else:
                dist = math.inf
                bad = shapely.relate_pattern(line, shapely.Polygon(ob.vertices), "T********")
            margin[i] = min(margin[i], abs(dist - (d - CLEARANCE_TOL)))
            out[i] &= not bad
    return out, margin


@pytest.mark.parametrize(
    ("seed", "n", "clearance"),
    [(1, 12, 10.0), (2, 12, 10.0), (3, 20, 2e-6), (4, 12, 0.0), (5, 45, 10.0), (6, 45, 0.0)],
)
def test_bulk_clearance_matches_shapely_pair_by_pair(seed, n, clearance):
    scene = _floor(seed, n, clearance)
    p1, p2 = _segments(scene, seed, 300)
    got = segments_clear(build_graph(scene, lazy=True).obstacles, scene, p1, p2)
    want, margin = _reference(scene, p1, p2)
    bad = np.flatnonzero(got != want)
    if n > 32:
        # Many obstacles: long segments are first tested by their end pieces,
        # whose cut ends are rounded; a segment within round-off of the
        # threshold may go either way (as before the bulk test).
        bad = bad[margin[bad] > 1e-12]
    assert len(bad) == 0, f"{len(bad)} of {len(p1)} differ, first {p1[bad[0]]} -> {p2[bad[0]]}: got {got[bad[0]]}"
    # The floors are hard: both answers are common, and many segments lie near the threshold.
    assert 0.1 < want.mean() < 0.9


def test_polygon_distances_match_shapely():
    scene = _floor(7, 30, 10.0)
    obs = build_graph(scene, lazy=True, merge=False).obstacles  # indexed as the scene's obstacles
    p1, p2 = _segments(scene, 7, 200)
    poly = [k for k, ob in enumerate(scene.obstacles) if isinstance(ob, PolygonObstacle)]
    si, oi = np.divmod(np.arange(len(p1) * len(poly)), len(poly))
    oi = np.array(poly)[oi]
    got = polygon_distances(obs, p1[si], p2[si], oi)
    lines = shapely.linestrings(np.stack([p1[si], p2[si]], axis=1))
    want = shapely.distance(lines, np.array([shapely.Polygon(scene.obstacles[k].vertices) for k in oi]))
    assert np.max(np.abs(got - want)) < 1e-9
    assert (want == 0).sum() > 100 and (want > 0).sum() > 100  # crossing, inside and apart all occur
