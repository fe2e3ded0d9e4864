"""An independent, approximate shortest-path method for cross-checking the planner.

A visibility graph over the obstacles grown by the clearance with shapely's
polygonal buffer. It shares no code with ``planner/``: it only reads the scene's
value types. Its answer converges to the exact one as ``quad_segs`` grows.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
import shapely
from shapely import STRtree

from arcpath.planner.scene import CircleObstacle, Scene

__all__ = ["grown_obstacles", "visibility_length"]


def grown_obstacles(scene: Scene, quad_segs: int = 16):
    """The union of the obstacles grown by the clearance, as shapely polygons."""
    shapes = []
    for ob in scene.obstacles:
        if isinstance(ob, CircleObstacle):
            base = shapely.Point(ob.center).buffer(ob.radius, quad_segs=quad_segs * 4)
        else:
            base = shapely.Polygon(ob.vertices)
        shapes.append(base.buffer(scene.clearance, quad_segs=quad_segs) if scene.clearance > 0 else base)
    union = shapely.union_all(shapes)
    return list(getattr(union, "geoms", [union]))


def visibility_length(scene: Scene, start, goal, quad_segs: int = 16) -> float:
    """Approximate shortest length (u) from ``start`` to ``goal``; ``inf`` if none.

    Vertices are the grown outlines' vertices (holes included); an edge is a
    segment that does not enter any grown polygon's interior.
    """
    polys = grown_obstacles(scene, quad_segs)
    verts = [tuple(start), tuple(goal)]
    for p in polys:
        for ring in [p.exterior, *p.interiors]:
            verts.extend(ring.coords[:-1])
    pts = np.asarray(verts, dtype=float)
    n = len(pts)
    i, j = np.triu_indices(n, 1)
    lines = shapely.linestrings(np.stack([pts[i], pts[j]], axis=1))
    # Shrink the obstacles a hair so segments along their boundary count as free.
    shrunk = [p.buffer(-1e-7) for p in polys]
    tree = STRtree(shrunk)
    hit_line, _ = tree.query(lines, predicate="intersects")
    blocked = np.zeros(len(lines), dtype=bool)
    blocked[hit_line] = True
    xmin, ymin, xmax, ymax = scene.bounds
    inside = (pts[:, 0] >= xmin - 1e-9) & (pts[:, 0] <= xmax + 1e-9) & (pts[:, 1] >= ymin - 1e-9) & (pts[:, 1] <= ymax + 1e-9)
    ok = ~blocked & inside[i] & inside[j]
    adj: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    for a, b in zip(i[ok], j[ok]):
        w = math.dist(pts[a], pts[b])
        adj[a].append((b, w))
        adj[b].append((a, w))
    dist = [math.inf] * n
    dist[0] = 0.0
    heap = [(0.0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if u == 1:
            return d
        if d > dist[u]:
            continue
        for v, w in adj[u]:
            if d + w < dist[v]:
                dist[v] = d + w
                heapq.heappush(heap, (d + w, v))
    return math.inf
