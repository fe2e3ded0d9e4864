"""Exact corridors: how far a vehicle may leave a line or an arc and keep the clearance.

A VDA 5050 edge's ``corridor`` gives a width to the left and to the right of
its trajectory within which the vehicle's kinematic centre may deviate. Here
the corridor of a segment on one side, of width ``w``, is the set

* ``P(s) + d N(s)`` for ``s`` along the segment and ``0 <= d <= w``, with
  ``N`` the unit normal towards that side: a rectangle on a line, an annular
  sector on an arc (towards the centre at most the radius, where it reaches
  the centre).

:func:`corridor_side` returns the largest ``w`` for which every point of that
set keeps at least the scene's clearance from every obstacle and stays
inside ``scene.bounds``. It is computed exactly, not sampled: for one
obstacle point ``q``, the least ``w`` at which the set comes within the
clearance ``c`` of ``q`` is closed form (:func:`first_contact`):

* where ``q`` projects onto the segment (between the end normals of a line,
  within the sweep of an arc) the set's nearest point is on its far edge:
  ``w = nu - c`` with ``nu`` the distance of ``q`` from the segment towards
  that side;
* elsewhere the nearest point is on one of the two end normals (a point of
  an arc's set, at any radius, is nearest ``q`` at an end angle): ``w = t -
  sqrt(c^2 - p^2)`` with ``t`` the distance along that end normal and ``p``
  across it, when ``|p| <= c`` and ``t >= 0``.

A point the corridor only moves away from (behind the segment, or behind an
end normal's foot) never limits it, even one the segment itself touches at
exactly the clearance.

Over an obstacle the least ``w`` is reached on its boundary, and along a
polygon edge each branch is linear or convex in the edge parameter, so its
minimum lies at an edge end, where the edge crosses an end normal (or an
arc's end ray), at the foot of the perpendicular from an arc's centre, at
``|p| = c``, at ``t = 0`` or at the one stationary point of ``t - sqrt(c^2 - p^2)``:
:func:`corridor_side` evaluates exactly those candidates. A disc of radius
``R`` is its centre at clearance ``c + R``; the floor's bounds are four
half-planes at clearance 0 (the boundary itself is allowed, as for a path).

Units: u (scene units), rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from arcpath.planner.geometry import Arc, Line, Segment
from arcpath.planner.scene import CircleObstacle, Scene, polygon_shapes
from arcpath.planner.tolerances import GEOMETRY_TOL

__all__ = [
    "BOUNDS",
    "RADIUS",
    "CorridorSide",
    "ObstacleIndex",
    "Side",
    "corridor_side",
    "first_contact",
    "obstacle_index",
    "segment_side",
]

#: :attr:`CorridorSide.limit` when the floor's edge stops the corridor.
BOUNDS = "bounds"
#: :attr:`CorridorSide.limit` when the corridor reaches an arc's centre (its width is the radius).
RADIUS = "radius"

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, slots=True)
class CorridorSide:
    """How far the kinematic centre may deviate to one side of a segment.

    Attributes
    ----------
    width : u, >= 0
    limit : what stops it widening: an obstacle's name, :data:`BOUNDS` or :data:`RADIUS`
    """

    width: float
    limit: str


@dataclass(frozen=True, slots=True)
class Side:
    """One side of a segment, as the corridor computation sees it.

    ``kind`` is ``"line"``, ``"inner"`` (an arc's side towards its centre) or
    ``"outer"``. ``origin`` and ``direction`` (unit) are a line's start and
    direction, ``normal`` the unit normal towards the side; for an arc
    ``origin`` is the centre, ``radius``, ``start_angle`` and ``sweep`` as in
    :class:`~arcpath.planner.geometry.Arc`. ``ends`` holds each end normal as
    ``(ex, ey, ax, ay, px, py)``: its foot on the segment, its unit direction
    towards the side, and the unit vector across it. ``cap`` is the widest the
    corridor can be (an arc's radius towards the centre, else inf).
    """

    kind: str
    origin: tuple[float, float]
    direction: tuple[float, float]
    normal: tuple[float, float]
    length: float
    radius: float
    start_angle: float
    sweep: float
    ends: tuple[tuple[float, float, float, float, float, float], ...]
    cap: float


def segment_side(seg: Segment, left: bool) -> Side:
    """The left (``left=True``) or right side of ``seg``, seen in its direction of travel."""
    if isinstance(seg, Arc):
        inner = (seg.sweep >= 0.0) == left  # a left turn's centre is on its left
        cx, cy = seg.center
        arc_ends: list[tuple[float, float, float, float, float, float]] = []
        for angle in (seg.start_angle, seg.end_angle):
            ux, uy = math.cos(angle), math.sin(angle)
            ax, ay = (-ux, -uy) if inner else (ux, uy)
            arc_ends.append((cx + seg.radius * ux, cy + seg.radius * uy, ax, ay, -ay, ax))
        return Side(
            "inner" if inner else "outer",
            (cx, cy),
            (0.0, 0.0),
            (0.0, 0.0),
            seg.length,
            seg.radius,
            seg.start_angle,
            seg.sweep,
            tuple(arc_ends),
            seg.radius if inner else math.inf,
        )
    length = seg.length
    if length > 0.0:
        dx, dy = (seg.end[0] - seg.start[0]) / length, (seg.end[1] - seg.start[1]) / length
    else:
        dx, dy = 1.0, 0.0
    nx, ny = (-dy, dx) if left else (dy, -dx)
    line_ends = tuple((px, py, nx, ny, dx, dy) for px, py in (seg.start, seg.end))
    return Side("line", seg.start, (dx, dy), (nx, ny), length, 0.0, 0.0, 0.0, line_ends, math.inf)


def _in_sweep(side: Side, x: float, y: float) -> bool:
    if abs(side.sweep) >= _TWO_PI:
        return True
    angle = math.atan2(y - side.origin[1], x - side.origin[0])
    sign = 1.0 if side.sweep >= 0.0 else -1.0
    return ((angle - side.start_angle) * sign) % _TWO_PI <= abs(side.sweep)


def _projects(side: Side, x: float, y: float) -> tuple[bool, float]:
    """Does ``(x, y)`` project onto the segment, and its distance from it towards the side (u, signed)."""
    ox, oy = side.origin
    rx, ry = x - ox, y - oy
    if side.kind == "line":
        along = rx * side.direction[0] + ry * side.direction[1]
        return 0.0 <= along <= side.length, rx * side.normal[0] + ry * side.normal[1]
    rho = math.hypot(rx, ry)
    nu = side.radius - rho if side.kind == "inner" else rho - side.radius
    return _in_sweep(side, x, y), nu


def first_contact(side: Side, x: float, y: float, clearance: float, tol: float = GEOMETRY_TOL) -> float:
    """The least corridor width (u, >= 0; inf if none) at which the corridor on
    ``side`` comes within ``clearance`` (u) of the point ``(x, y)``.

    ``tol`` (u) widens the test ``|p| <= clearance`` of the end normals, so a
    point on an end normal's line counts at a clearance of 0 despite round-off
    (it can only make the width smaller, by at most ``tol``).
    """
    inside, nu = _projects(side, x, y)
    if inside:
        # Its nearest point of the corridor is on the far edge, ``nu - w`` away; a point on the
        # other side stays as far from the corridor as from the segment itself, however wide.
        return min(max(nu - clearance, 0.0), side.cap) if nu >= 0.0 else math.inf
    best = math.inf
    reach = clearance + tol
    for ex, ey, ax, ay, px, py in side.ends:
        rx, ry = x - ex, y - ey
        p = rx * px + ry * py
        t = rx * ax + ry * ay
        if abs(p) > reach or t < 0.0:
            continue  # never within the clearance of this end normal, or nearest its foot whatever the width
        s = math.sqrt(max(clearance * clearance - p * p, 0.0))
        best = min(best, max(t - s, 0.0))
    return min(best, side.cap) if best < math.inf else math.inf


def _edge_candidates(side: Side, a: tuple[float, float], b: tuple[float, float], clearance: float) -> list[float]:
    """Parameters in [0, 1] along the polygon edge ``a -> b`` where :func:`first_contact` may be least."""
    lams = [0.0, 1.0]
    ex_, ey_ = b[0] - a[0], b[1] - a[1]
    ox, oy = side.origin
    if side.kind == "line":
        dx, dy = side.direction
        sa = (a[0] - ox) * dx + (a[1] - oy) * dy
        sb = (b[0] - ox) * dx + (b[1] - oy) * dy
        if sb != sa:
            lams.extend((e - sa) / (sb - sa) for e in (0.0, side.length))
    else:
        for angle in (side.start_angle, side.start_angle + side.sweep):
            ux, uy = math.cos(angle), math.sin(angle)
            ca = ux * (a[1] - oy) - uy * (a[0] - ox)
            cb = ux * (b[1] - oy) - uy * (b[0] - ox)
            if ca != cb:
                lams.append(ca / (ca - cb))
        if side.kind == "outer":
            e2 = ex_ * ex_ + ey_ * ey_
            if e2 > 0.0:
                lams.append(((ox - a[0]) * ex_ + (oy - a[1]) * ey_) / e2)
    for fx, fy, ax, ay, px, py in side.ends:
        ta = (a[0] - fx) * ax + (a[1] - fy) * ay
        pa = (a[0] - fx) * px + (a[1] - fy) * py
        dt = ex_ * ax + ey_ * ay
        dp = ex_ * px + ey_ * py
        if dt != 0.0:
            lams.append(-ta / dt)  # where the edge crosses the end normal's foot line (t = 0)
        if dp == 0.0:
            continue
        stationary = -clearance * dt * math.copysign(1.0, dp) / math.hypot(dt, dp)
        lams.extend((target - pa) / dp for target in (clearance, -clearance, stationary))
    return [lam for lam in lams if 0.0 <= lam <= 1.0]


def _polygon_contact(side: Side, vertices: tuple[tuple[float, float], ...], clearance: float) -> float:
    best = math.inf
    n = len(vertices)
    for i in range(n):
        a, b = vertices[i], vertices[(i + 1) % n]
        for lam in _edge_candidates(side, a, b, clearance):
            x = a[0] + lam * (b[0] - a[0])
            y = a[1] + lam * (b[1] - a[1])
            best = min(best, first_contact(side, x, y, clearance))
    return best


@dataclass(frozen=True)
class ObstacleIndex:
    """A scene's obstacles as shapely geometries, for lower bounds on their distance
    to a segment: ``shapes`` (polygons, and discs' centres as points), ``radii``
    (u; 0 for polygons)."""

    shapes: np.ndarray
    radii: np.ndarray


def obstacle_index(scene: Scene) -> ObstacleIndex:
    """The :class:`ObstacleIndex` of ``scene`` (build it once for many segments)."""
    shapes = np.empty(len(scene.obstacles), dtype=object)
    radii = np.zeros(len(scene.obstacles))
    polys = [k for k, ob in enumerate(scene.obstacles) if not isinstance(ob, CircleObstacle)]
    if polys:
        shapes[polys] = polygon_shapes([scene.obstacles[k].vertices for k in polys])  # type: ignore[union-attr]
    for k, ob in enumerate(scene.obstacles):
        if isinstance(ob, CircleObstacle):
            shapes[k] = shapely.Point(ob.center)
            radii[k] = ob.radius
    return ObstacleIndex(shapes, radii)


def _lower_gaps(seg: Segment, index: ObstacleIndex) -> np.ndarray:
    """A lower bound (u) on each obstacle's distance to ``seg``: the exact distance to a
    line; to an arc, the distance to an inscribed polyline less its largest gap to the arc."""
    if not index.shapes.size:
        return np.empty(0)
    if isinstance(seg, Line):
        geom = shapely.LineString([seg.start, seg.end]) if seg.length > 0 else shapely.Point(seg.start)
        slack = 0.0
    else:
        n = max(2, math.ceil(abs(seg.sweep) / 0.05))
        angles = seg.start_angle + np.linspace(0.0, seg.sweep, n + 1)
        pts = np.stack([seg.center[0] + seg.radius * np.cos(angles), seg.center[1] + seg.radius * np.sin(angles)], 1)
        geom = shapely.LineString(pts)
        slack = seg.radius * (1.0 - math.cos(abs(seg.sweep) / n / 2.0)) + GEOMETRY_TOL
    return shapely.distance(geom, index.shapes) - index.radii - slack


def _outside_bounds(scene: Scene) -> list[tuple[tuple[float, float], ...]]:
    """The four half-planes outside ``scene.bounds``, as rectangles far larger than the floor."""
    x0, y0, x1, y1 = scene.bounds
    m = 4.0 * max(x1 - x0, y1 - y0, 1.0)
    return [
        ((x0 - m, y0 - m), (x0, y0 - m), (x0, y1 + m), (x0 - m, y1 + m)),  # left of the floor
        ((x1, y0 - m), (x1 + m, y0 - m), (x1 + m, y1 + m), (x1, y1 + m)),  # right
        ((x0 - m, y0 - m), (x1 + m, y0 - m), (x1 + m, y0), (x0 - m, y0)),  # below
        ((x0 - m, y1), (x1 + m, y1), (x1 + m, y1 + m), (x0 - m, y1 + m)),  # above
    ]


def corridor_side(seg: Segment, scene: Scene, left: bool, index: ObstacleIndex | None = None) -> CorridorSide:
    """The widest corridor (u) on the left or right of ``seg`` that keeps
    ``scene.clearance`` from every obstacle and stays inside ``scene.bounds``
    (module docstring), and what limits it. ``index``: :func:`obstacle_index`
    of ``scene``, made here when not given.

    Obstacles are visited nearest first and the search stops once the next
    one cannot limit the width found: a point at distance ``g`` from the
    segment needs a width of at least ``g - c``.
    """
    side = segment_side(seg, left)
    width, limit = side.cap, RADIUS
    for rect in _outside_bounds(scene):
        w = _polygon_contact(side, rect, 0.0)
        if w < width:
            width, limit = w, BOUNDS
    c = scene.clearance
    gaps = _lower_gaps(seg, index if index is not None else obstacle_index(scene))
    for k in np.argsort(gaps, kind="stable"):
        if gaps[k] - c >= width:
            break
        ob = scene.obstacles[int(k)]
        if isinstance(ob, CircleObstacle):
            w = first_contact(side, ob.center[0], ob.center[1], c + ob.radius)
        else:
            w = _polygon_contact(side, ob.vertices, c)
        if w < width:
            width, limit = w, ob.name
    return CorridorSide(width if width > GEOMETRY_TOL else 0.0, limit)  # round-off of a touching side is 0
