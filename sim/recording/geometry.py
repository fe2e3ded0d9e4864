"""Scene geometry as polylines for display: no rerun calls here.

Lengths are scene units (u); every polyline is an ``(N, 2)`` array.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from shapely.geometry import Point as _ShapelyPoint
from shapely.geometry import Polygon as _ShapelyPolygon
from shapely.ops import unary_union

from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene

__all__ = ["circle_strip", "closed", "hazard_strips", "obstacle_strip", "spread_labels"]


def circle_strip(center: tuple[float, float], radius: float, step: float) -> np.ndarray:
    """Closed polyline (N+1, 2) around a circle, points at most ``step`` u apart."""
    n = max(16, math.ceil(2.0 * math.pi * radius / step))
    a = np.linspace(0.0, 2.0 * math.pi, n + 1)
    pts = np.column_stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)])
    pts[-1] = pts[0]
    return pts


def closed(vertices: Iterable[Sequence[float]]) -> np.ndarray:
    """The vertices (N, 2) with the first repeated at the end (N+1, 2)."""
    pts = np.asarray(list(vertices), dtype=float).reshape(-1, 2)
    return np.vstack([pts, pts[:1]])


def obstacle_strip(ob: Any, step: float) -> np.ndarray:
    """Closed outline of a polygon or circle obstacle, points at most ``step`` u apart on circles."""
    if isinstance(ob, PolygonObstacle):
        return closed(ob.vertices)
    if isinstance(ob, CircleObstacle):
        return circle_strip(ob.center, ob.radius, step)
    raise TypeError(f"unknown obstacle type {type(ob).__name__}")


def hazard_strips(scene: Scene, step: float) -> list[np.ndarray]:
    """Outlines of the obstacles grown by the clearance (display only, via shapely)."""
    d = scene.clearance
    if d <= 0.0 or not scene.obstacles:
        return []

    def quad_segs(radius: float) -> int:  # segments per quarter circle, at most ``step`` u long
        return max(8, math.ceil(math.pi * radius / (2.0 * step)))

    shapes = []
    for ob in scene.obstacles:
        if isinstance(ob, PolygonObstacle):
            shapes.append(_ShapelyPolygon(ob.vertices).buffer(d, quad_segs=quad_segs(d)))
        else:
            r = ob.radius + d
            shapes.append(_ShapelyPoint(ob.center).buffer(r, quad_segs=quad_segs(r)))
    merged = unary_union(shapes)
    strips: list[np.ndarray] = []
    for poly in getattr(merged, "geoms", [merged]):
        if poly.is_empty:
            continue
        strips.append(np.asarray(poly.exterior.coords, dtype=float))
        strips.extend(np.asarray(ring.coords, dtype=float) for ring in poly.interiors)
    return strips


def spread_labels(points: Sequence[Sequence[float]], gap: float, rank: Sequence[int] | None = None) -> list[bool]:
    """Which of ``points`` get a label: each one farther than ``gap`` (u) from every point
    labelled before it, so labels at one place do not pile up. Points are taken by ``rank``
    (lower first; default all equal), then in order: the first, most important one at a place
    speaks for the rest."""
    order = sorted(range(len(points)), key=lambda i: (rank[i] if rank is not None else 0, i))
    shown: list[tuple[float, float]] = []
    out = [False] * len(points)
    for i in order:
        x, y = float(points[i][0]), float(points[i][1])
        if all(math.hypot(x - a, y - b) > gap for a, b in shown):
            shown.append((x, y))
            out[i] = True
    return out
