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

__all__ = ["grown_obstacles", "sampled_clearance", "visibility_length"]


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
    inside = (
        (pts[:, 0] >= xmin - 1e-9)
        & (pts[:, 0] <= xmax + 1e-9)
        & (pts[:, 1] >= ymin - 1e-9)
        & (pts[:, 1] <= ymax + 1e-9)
    )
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


def sampled_clearance(path, scene: Scene, step: float) -> float:
    """Least distance (u) from points every ``step`` u (or closer) along ``path``
    to the scene's obstacles, by brute force: the points come straight from the
    segments' raw fields (``Line.start/end``, ``Arc.center/radius/start_angle/
    sweep``; a negative radius traces the circle shifted by pi, as it is
    driven), distances from shapely for polygons and ``|p - c| - r`` for discs.
    Shares no code with ``planner/``. Overestimates the true minimum by at most
    ``step / 2``; ``inf`` without obstacles.
    """
    pts = []
    for seg in path.segments:
        if hasattr(seg, "sweep"):
            n = max(1, math.ceil(abs(seg.radius * seg.sweep) / step))
            ang = seg.start_angle + seg.sweep * np.linspace(0.0, 1.0, n + 1)
            cx, cy = seg.center
            pts.append(np.column_stack((cx + seg.radius * np.cos(ang), cy + seg.radius * np.sin(ang))))
        else:
            (x0, y0), (x1, y1) = seg.start, seg.end
            n = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / step))
            t = np.linspace(0.0, 1.0, n + 1)
            pts.append(np.column_stack((x0 + t * (x1 - x0), y0 + t * (y1 - y0))))
    if not pts or not scene.obstacles:
        return math.inf
    xy = np.vstack(pts)
    best = math.inf
    for ob in scene.obstacles:
        if isinstance(ob, CircleObstacle):
            d = np.maximum(np.hypot(xy[:, 0] - ob.center[0], xy[:, 1] - ob.center[1]) - ob.radius, 0.0)
        else:
            d = shapely.distance(shapely.points(xy), shapely.Polygon(ob.vertices))
        best = min(best, float(np.min(d)))
    return best
