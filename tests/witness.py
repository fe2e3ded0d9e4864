"""A brute-force witness for narrow passages: the best of many routes forced
through a dense row of waypoints across the gap.

Every path from one side of a wall to the other crosses the gap's mid-line.
Forcing the route through a waypoint ``w`` on that line gives a path at least
as long as the shortest one, and exactly as long when ``w`` is where the
shortest path crosses (it passes ``w`` on a line, which the waypoint's turning
circle touches with a sweep of 0). The least length over a dense row of
waypoints is thus an upper bound that converges to the optimum as the row
gets denser. Each witness path is checked by the independent checker, so it is
a drivable, collision-free path: the planner's direct query must find one at
least as short, up to a measured gap.

The witness goes through a different part of the planner than the direct
query (waypoint rings instead of the corner circles that close or open the
gap), and on the code before issue 12 it finds paths where the direct query
says there are none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arcpath.planner.checker import check_path
from arcpath.planner.errors import NoPathError
from arcpath.planner.geometry import Path, Point
from arcpath.planner.plan import Planner
from arcpath.planner.scene import PolygonObstacle, Scene

__all__ = ["Witness", "gap_row", "waypoint_witness"]


@dataclass(frozen=True, slots=True)
class Witness:
    """The best witness path: its length (u, inf if none), the waypoint it was
    forced through, and how many of the tried waypoints gave a path."""

    length: float
    waypoint: Point | None
    path: Path | None
    found: int
    tried: int


def _facing_midpoint(poly: PolygonObstacle, other: PolygonObstacle) -> np.ndarray:
    import shapely

    target = shapely.Polygon(other.vertices)
    v = np.asarray(poly.vertices, dtype=float)
    mids = 0.5 * (v + np.roll(v, -1, axis=0))
    dist = shapely.distance(shapely.points(mids), target)
    return mids[int(np.argmin(dist))]


def gap_row(scene: Scene, count: int, left: str = "wall left", right: str = "wall right") -> list[Point]:
    """``count`` waypoints evenly spread across the gap between two walls, on
    the line between the middles of their facing ends, each at least the
    clearance from both ends."""
    a, b = scene.obstacle(left), scene.obstacle(right)
    assert isinstance(a, PolygonObstacle) and isinstance(b, PolygonObstacle)
    p, q = _facing_midpoint(a, b), _facing_midpoint(b, a)
    span = float(np.hypot(*(q - p)))
    d = scene.clearance
    if span < 2 * d:
        return []
    ts = np.linspace(d / span, 1 - d / span, count)
    return [(float(p[0] + t * (q[0] - p[0])), float(p[1] + t * (q[1] - p[1]))) for t in ts]


def waypoint_witness(scene: Scene, start: Point, goal: Point, count: int = 9, polish: int = 8) -> Witness:
    """The shortest checked path from ``start`` through a waypoint on the gap's
    mid-line to ``goal``: ``count`` waypoints of :func:`gap_row`, then
    ``polish`` golden-section steps between the best one's neighbours."""
    planner = Planner(scene)
    best: tuple[float, Point | None, Path | None] = (math.inf, None, None)
    tried = found = 0

    def length(w: Point) -> float:
        nonlocal best, tried, found
        tried += 1
        try:
            res = planner.plan([start, w, goal])
        except NoPathError:
            return math.inf
        report = check_path(res.path, scene, (start, w, goal))
        assert report.ok, report.findings
        found += 1
        if res.length < best[0]:
            best = (res.length, w, res.path)
        return res.length

    row = gap_row(scene, count)
    lengths = [length(w) for w in row]
    if found and len(row) > 2:
        k = int(np.argmin(lengths))
        a, b = np.asarray(row[max(k - 1, 0)]), np.asarray(row[min(k + 1, len(row) - 1)])
        g = (math.sqrt(5) - 1) / 2
        lo, hi = 0.0, 1.0
        for _ in range(polish):
            t1, t2 = hi - g * (hi - lo), lo + g * (hi - lo)
            f1 = length(tuple((a + t1 * (b - a)).tolist()))
            f2 = length(tuple((a + t2 * (b - a)).tolist()))
            lo, hi = (lo, t2) if f1 <= f2 else (t1, hi)
    return Witness(best[0], best[1], best[2], found, tried)
