"""Hypothesis strategies for random scenes (shared by the property tests)."""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import strategies as st

from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene

__all__ = ["SIZE", "free_point", "random_scene", "scene_seeds", "waypoint_turn", "with_gapped_wall"]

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


def random_scene(
    seed: int, n_obstacles: int, *, clearance: float = 10.0, size: float = SIZE, allow_overlap: bool = True
) -> Scene:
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
    geoms = [
        shapely.Point(o.center).buffer(o.radius, quad_segs=64)
        if isinstance(o, CircleObstacle)
        else shapely.Polygon(o.vertices)
        for o in scene.obstacles
    ]
    for _ in range(200):
        p = (float(rng.uniform(xmin, xmax)), float(rng.uniform(ymin, ymax)))
        if all(g.distance(shapely.Point(p)) >= scene.clearance + margin for g in geoms):
            return p
    return None


def with_gapped_wall(
    scene: Scene,
    rng: np.random.Generator,
    x: float = SIZE / 2,
    width: float = 10.0,
    gaps: tuple[float, float] = (1.5, 2.5),
) -> tuple[Scene, float]:
    """``scene`` with a wall across the whole floor at ``x`` (u) holding one gap,
    and the gap's width (u): between ``gaps`` times the clearance, never
    within 0.1 of twice it, so it is open or closed by a clear margin. The
    wall's pieces end flat, so grown by the clearance the passage is exactly
    ``gap - 2 d`` wide (any polygonal buffer of a box is exact there)."""
    _, ymin, _, ymax = scene.bounds
    d = scene.clearance
    gap = float(rng.uniform(gaps[0] * d, gaps[1] * d))
    if abs(gap - 2.0 * d) < 0.1:
        gap = 2.0 * d + (0.1 if gap >= 2.0 * d else -0.1)
    y0 = float(rng.uniform(ymin + 0.3 * (ymax - ymin), ymax - 0.3 * (ymax - ymin)))
    lo = PolygonObstacle("wall low", ((x, ymin), (x + width, ymin), (x + width, y0), (x, y0)))
    hi = PolygonObstacle("wall high", ((x, y0 + gap), (x + width, y0 + gap), (x + width, ymax), (x, ymax)))
    return scene.with_changes(obstacles=scene.obstacles + (lo, hi)), gap


def waypoint_turn(path, w: tuple[float, float], tol: float = 1e-6) -> float:
    """Total |sweep| (rad) of the path's arcs whose circle passes within ``tol`` (u) of ``w``:
    more than pi when the path loops round a waypoint to leave the way it came."""
    total = 0.0
    for seg in path.segments:
        if hasattr(seg, "sweep"):
            rho = math.hypot(w[0] - seg.center[0], w[1] - seg.center[1])
            if abs(rho - abs(seg.radius)) <= tol:
                total += abs(seg.sweep)
    return total


scene_seeds = st.integers(min_value=0, max_value=2**31 - 1)
