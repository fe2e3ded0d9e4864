"""Hypothesis strategies for random scenes (shared by the property tests)."""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import strategies as st

from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene

__all__ = ["SIZE", "free_point", "random_scene", "scene_seeds"]

SIZE = 300.0


def _convex(rng: np.random.Generator, cx: float, cy: float, r: float) -> list[tuple[float, float]]:
    pts = rng.uniform(-r, r, size=(12, 2)) + (cx, cy)
    hull = shapely.MultiPoint([tuple(p) for p in pts]).convex_hull
    return [tuple(map(float, c)) for c in hull.exterior.coords[:-1]]


def _star(rng: np.random.Generator, cx: float, cy: float, r: float) -> list[tuple[float, float]]:
    k = int(rng.integers(5, 9))
    angles = np.sort(rng.uniform(0, 2 * math.pi, size=k))
    radii = rng.uniform(0.35 * r, r, size=k)
    return [(float(cx + q * math.cos(a)), float(cy + q * math.sin(a))) for a, q in zip(angles, radii)]


def random_scene(seed: int, n_obstacles: int, *, clearance: float = 10.0, size: float = SIZE,
                 allow_overlap: bool = True) -> Scene:
    """A reproducible random scene of convex polygons, star-shaped (non-convex)
    polygons in either orientation, and circles, kept off the bounds."""
    rng = np.random.default_rng(seed)
    obstacles = []
    placed = []
    margin = clearance + 25.0
    tries = 0
    while len(obstacles) < n_obstacles and tries < 200:
        tries += 1
        r = float(rng.uniform(12, 40))
        cx, cy = rng.uniform(margin + r, size - margin - r, size=2)
        kind = rng.integers(0, 3)
        name = f"ob{len(obstacles) + 1}"
        if kind == 0:
            ob = CircleObstacle(name, (float(cx), float(cy)), r * 0.8)
            geom = shapely.Point(ob.center).buffer(ob.radius)
        else:
            verts = _convex(rng, cx, cy, r) if kind == 1 else _star(rng, cx, cy, r)
            if rng.random() < 0.5:
                verts = verts[::-1]
            geom = shapely.Polygon(verts)
            if not geom.is_valid or geom.area < 50:
                continue
            ob = PolygonObstacle(name, tuple(verts))
        if not allow_overlap and any(geom.distance(g) < 1.0 for g in placed):
            continue
        placed.append(geom)
        obstacles.append(ob)
    return Scene(f"random-{seed}", (0.0, 0.0, size, size), clearance, min(clearance, 10.0), obstacles=tuple(obstacles))


def free_point(scene: Scene, rng: np.random.Generator, margin: float = 0.0):
    """A random point at least clearance + margin from every obstacle, or None."""
    xmin, ymin, xmax, ymax = scene.bounds
    geoms = [shapely.Point(o.center).buffer(o.radius, quad_segs=64) if isinstance(o, CircleObstacle)
             else shapely.Polygon(o.vertices) for o in scene.obstacles]
    for _ in range(200):
        p = (float(rng.uniform(xmin, xmax)), float(rng.uniform(ymin, ymax)))
        if all(g.distance(shapely.Point(p)) >= scene.clearance + margin for g in geoms):
            return p
    return None


scene_seeds = st.integers(min_value=0, max_value=2**31 - 1)
