"""The tangent graph of a scene and exact shortest paths over it.

Grow every obstacle by the clearance ``d``. A shortest path for a point robot
then hugs the grown obstacles: it is made of common tangents between
*corner circles* (radius ``d`` about each convex polygon corner), *disc
circles* (radius ``R + d`` about each circular obstacle), and the route
points, joined by arcs on those circles. Reflex corners never carry an arc.

The graph's states are tangent segments; moving from one to the next costs
the arc on the circle they share, in the orientation both were built with,
plus the next segment. The arc must stay in the circle's *free* angular
range, computed exactly from where the circle crosses the boundaries of the
other grown obstacles and the floor. Search is A* with the straight-line
distance to the goal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import shapely
from shapely import STRtree

from .geometry import Point
from .merge import merged_scene
from .scene import CircleObstacle, PolygonObstacle, Scene, polygon_shapes
from .tangents import (
    TWO_PI,
    ccw_gap,
    circle_circle_angles,
    circle_line_angles,
    point_segment_distance,
    tangent_segments,
)
from .tolerances import ANGLE_TOL, CLEARANCE_TOL, GEOMETRY_TOL, HULL_MARGIN

__all__ = [
    "ARC_SLACK",
    "BLOCKER_REACH",
    "LAZY_CIRCLES",
    "RING_STEP",
    "Blockers",
    "Circle",
    "CircleGrid",
    "FreeArcs",
    "FreeArcsByIndex",
    "FreeArcsTable",
    "LazyCache",
    "NearBlockers",
    "TangentGraph",
    "TangentTable",
    "blocked_directions",
    "blocker_samples",
    "build_graph",
    "certainly_blocked",
    "circle_grid",
    "clearance_hulls",
    "concat_tangents",
    "corner_circle",
    "directions_covered",
    "discs_blocked",
    "free_arcs",
    "free_arcs_bulk",
    "grid_members",
    "near_blockers",
    "on_free_arcs",
    "point_contact_circles",
    "polygon_crossed",
    "polygon_distances",
    "ring_circles",
    "scene_contacts",
    "segments_clear",
    "simple_free_arcs",
    "squeezed_circles",
    "tangents_between",
    "two_contact_circles",
    "waypoint_contact_circles",
]

#: Arc end angles may fall this far (rad) outside a free interval: tangent
#: points on a corner circle sit exactly on the edge of its free range.
ARC_SLACK = 1e-8


@dataclass(frozen=True, slots=True)
class Circle:
    """A circle the path may wrap: centre and radius in u.

    ``kind`` is ``"corner"``, ``"disc"``, ``"waypoint"`` or ``"point"``;
    ``obstacle`` the index of the obstacle it belongs to (-1 otherwise).
    ``anchor`` is what the circle is built around (the corner vertex, the disc's
    centre, the waypoint) and ``core`` the radius (u) of what it wraps there
    (0 for a corner, R for a disc). A circle of radius ``rho`` keeps the
    clearance ``d`` from its core while ``|center - anchor| <= rho - core - d``.
    """

    center: Point
    radius: float
    kind: str
    obstacle: int = -1
    anchor: Point | None = None
    core: float = 0.0


@dataclass(frozen=True, slots=True)
class FreeArcs:
    """Free angular intervals of one circle: ``lo[i]`` ccw to ``hi[i]`` (rad), or the whole circle."""

    whole: bool
    lo: np.ndarray
    hi: np.ndarray

    def interval_of(self, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Index of the interval holding each angle (-1 if blocked) and the ccw
        position (rad) of the angle from that interval's start."""
        angles = np.asarray(angles, dtype=float)
        if self.whole:
            return np.zeros(angles.shape, dtype=int), np.mod(angles, TWO_PI)
        if angles.size == 1:  # one angle (most calls): without NumPy's per-call overhead
            i, p = self.interval_at(float(angles.reshape(-1)[0]))
            return np.full(angles.shape, i, dtype=int), np.full(angles.shape, p)
        idx = np.full(angles.shape, -1, dtype=int)
        pos = np.zeros(angles.shape)
        for i, (lo, hi) in enumerate(zip(self.lo, self.hi)):
            width = ccw_gap(lo, hi)
            p = ccw_gap(lo - ARC_SLACK, angles) - ARC_SLACK
            inside = (p <= width + ARC_SLACK) & (idx < 0)
            idx[inside] = i
            pos[inside] = p[inside]
        return idx, pos

    def interval_at(self, angle: float) -> tuple[int, float]:
        """:meth:`interval_of` for one angle (rad): the same operations on
        floats (Python's ``%`` and ``np.mod`` round alike)."""
        if self.whole:
            return 0, angle % TWO_PI
        for i, (lo, hi) in enumerate(zip(self.lo.tolist(), self.hi.tolist())):
            p = (angle - (lo - ARC_SLACK)) % TWO_PI - ARC_SLACK
            if p <= (hi - lo) % TWO_PI + ARC_SLACK:
                return i, p
        return -1, 0.0


def _polygon_corners(poly: PolygonObstacle) -> list[tuple[Point, float, float]]:
    """Convex corners of a CCW polygon: (vertex, angle of incoming edge's
    outward normal, angle of outgoing edge's outward normal)."""
    v = poly.vertices
    n = len(v)
    out = []
    for i in range(n):
        a, b, c = v[i - 1], v[i], v[(i + 1) % n]
        e1 = (b[0] - a[0], b[1] - a[1])
        e2 = (c[0] - b[0], c[1] - b[1])
        cross = e1[0] * e2[1] - e1[1] * e2[0]
        scale = math.hypot(*e1) * math.hypot(*e2)
        if cross <= ANGLE_TOL * scale:
            continue  # reflex or straight: the taut path never bends here
        # Outward normal of a CCW edge (dx, dy) is (dy, -dx).
        out.append((b, math.atan2(-e1[0], e1[1]), math.atan2(-e2[0], e2[1])))
    return out


@dataclass(frozen=True, slots=True)
class _Obstacles:
    """Shapely view of the scene's obstacles for exact distance queries."""

    geoms: np.ndarray  # shapely geometries; circles as their centre Point
    is_circle: np.ndarray  # bool
    radius: np.ndarray  # circle radius, 0 for polygons
    centres: np.ndarray  # (n, 2) circle centres (NaN for polygons)
    tree: STRtree  # over ``geoms``
    boxes: STRtree  # over each obstacle's bounding box grown by the clearance
    #: polygon edges, all polygons' in a row: edge ``i`` runs from
    #: ``edge_a[i]`` to ``edge_b[i]`` (u); obstacle ``k``'s are
    #: ``edge_first[k] : edge_first[k] + edge_count[k]`` (none for circles)
    edge_a: np.ndarray
    edge_b: np.ndarray
    edge_first: np.ndarray
    edge_count: np.ndarray
    #: each obstacle within ``bound_r[k]`` (u) of ``bound_c[k]`` (u): a disc itself, a polygon's vertices
    bound_c: np.ndarray
    bound_r: np.ndarray


def _obstacle_index(scene: Scene) -> _Obstacles:
    d = scene.clearance
    obstacles = scene.obstacles
    is_circle = np.array([isinstance(ob, CircleObstacle) for ob in obstacles], dtype=bool)
    geoms = np.empty(len(obstacles), dtype=object)
    radius = np.zeros(len(obstacles))
    centres = np.full((len(obstacles), 2), math.nan)
    circ = np.flatnonzero(is_circle)
    if len(circ):
        centres[circ] = [obstacles[k].center for k in circ]  # type: ignore[union-attr]
        radius[circ] = [obstacles[k].radius for k in circ]  # type: ignore[union-attr]
        geoms[circ] = shapely.points(centres[circ])
    poly = np.flatnonzero(~is_circle)
    if len(poly):
        geoms[poly] = polygon_shapes([obstacles[k].vertices for k in poly])  # type: ignore[union-attr]
    bbox = np.array([ob.bbox for ob in obstacles], dtype=float).reshape(-1, 4)
    boxes = shapely.box(bbox[:, 0] - d, bbox[:, 1] - d, bbox[:, 2] + d, bbox[:, 3] + d)
    count = np.array([len(ob.vertices) if isinstance(ob, PolygonObstacle) else 0 for ob in obstacles], dtype=np.int64)
    edge_a = np.array([v for ob in obstacles if isinstance(ob, PolygonObstacle) for v in ob.vertices], dtype=float)
    edge_a = edge_a.reshape(-1, 2)
    first = np.cumsum(count) - count
    nxt = np.arange(len(edge_a)) + 1
    ends = (first + count - 1)[count > 0]
    nxt[ends] = first[count > 0]
    bound_c, bound_r = centres.copy(), radius.copy()
    if len(poly):
        bound_c[poly] = 0.5 * (bbox[poly, :2] + bbox[poly, 2:])
        owner = np.repeat(np.arange(len(obstacles)), count)
        far = np.hypot(*(edge_a - bound_c[owner]).T)
        bound_r[poly] = np.maximum.reduceat(far, first[poly])
    return _Obstacles(
        geoms,
        is_circle,
        radius,
        centres,
        STRtree(geoms),
        STRtree(np.asarray(boxes, dtype=object)),
        edge_a,
        edge_a[nxt],
        first,
        count,
        bound_c,
        bound_r,
    )


#: Long segments are first tested by their ends, this long (in clearances)
#: and growing: most blocked tangents are blocked near a circle, and a short
#: piece is far cheaper to test than the whole segment.
_END_PIECES = (4.0, 16.0, 64.0)


def segments_clear(obs: _Obstacles, scene: Scene, p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """True where segment p1[i]-p2[i] keeps the clearance from every obstacle and stays in bounds."""
    n = len(p1)
    ok = np.ones(n, dtype=bool)
    xmin, ymin, xmax, ymax = scene.bounds
    for p in (p1, p2):
        ok &= (p[:, 0] >= xmin - GEOMETRY_TOL) & (p[:, 0] <= xmax + GEOMETRY_TOL)
        ok &= (p[:, 1] >= ymin - GEOMETRY_TOL) & (p[:, 1] <= ymax + GEOMETRY_TOL)
    if n == 0 or len(obs.geoms) == 0:
        return ok
    idx = np.flatnonzero(ok)
    length = np.hypot(*(p2 - p1).T)
    unit = (p2 - p1) / np.where(length > 0, length, 1.0)[:, None]
    piece_scale = max(scene.clearance, 1.0)
    # At clearance 0 the test is exact (interior contact), and a piece's cut
    # end, rounded, can fall a hair inside an obstacle whose edge the segment
    # runs along: such segments would be wrongly culled. Test them whole.
    # Few obstacles are paired with every segment anyway: pieces would only add tests.
    pieces = scene.clearance > CLEARANCE_TOL and len(obs.geoms) > _DENSE_OBSTACLES
    for piece in _END_PIECES if pieces else ():
        cut = piece * piece_scale
        long = idx[length[idx] > 2 * cut]
        if len(long) == 0:
            break
        head = _pieces_clear(obs, scene, p1[long], p1[long] + unit[long] * cut)
        tail = _pieces_clear(obs, scene, p2[long] - unit[long] * cut, p2[long])
        ok[long[~(head & tail)]] = False
        idx = np.flatnonzero(ok)
    ok[idx] = _pieces_clear(obs, scene, p1[idx], p2[idx])
    return ok


#: On a floor of few obstacles (:data:`_DENSE_OBSTACLES`), the most
#: (segment, polygon edge) pairs :func:`_pieces_clear` measures in one NumPy
#: pass (a batch of more segments is cut into chunks): bounds the temporary
#: arrays to some tens of MB.
_BULK_EDGE_PAIRS = 1 << 18

#: Up to this many obstacles :func:`_pieces_clear` pairs every segment with
#: every obstacle (NumPy); past it, through the bounding-box tree.
_DENSE_OBSTACLES = 32


def _pieces_clear(obs: _Obstacles, scene: Scene, p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """Exact clearance test of segments against the obstacles (bounds not checked).

    A segment fails when it comes closer than ``d - CLEARANCE_TOL`` to an
    obstacle. Discs are measured in closed form; polygons within ``d`` of
    their bounding circle (:attr:`_Obstacles.bound_r`) are tested for a proper
    edge crossing (:func:`polygon_crossed`), then measured in NumPy, edge by
    edge (:func:`polygon_distances`), and the pairs that come out within
    GEOMETRY_TOL of the threshold, where round-off could tell, by shapely.
    That is on a floor of few obstacles (:data:`_DENSE_OBSTACLES`), each
    paired with every segment; on a larger one, :func:`_tree_clear`.
    At a clearance within CLEARANCE_TOL of 0 polygons are tested for a
    segment entering their interior (shapely), since touching is allowed.
    """
    d = scene.clearance
    ok = np.ones(len(p1), dtype=bool)
    if len(p1) == 0:
        return ok
    if len(obs.geoms) > _DENSE_OBSTACLES:
        return _tree_clear(obs, scene, p1, p2)
    # Few obstacles: every segment meets every one of them, in chunks.
    step = max(1, _BULK_EDGE_PAIRS // max(len(obs.edge_a), len(obs.geoms), 1))
    if len(p1) > step:
        for k in range(0, len(p1), step):
            ok[k : k + step] = _pieces_clear(obs, scene, p1[k : k + step], p2[k : k + step])
        return ok
    # Distances from the bounding circles, in closed form: exact for discs;
    # a polygon beyond d from its bounding circle is beyond d.
    gap = _bound_gaps(obs.bound_c[None, :, :], obs.bound_r[None, :], p1[:, None, :], p2[:, None, :])
    circ = np.broadcast_to(obs.is_circle, gap.shape)
    ok[np.flatnonzero((circ & (gap < d - CLEARANCE_TOL)).any(axis=1))] = False
    si, oi = np.nonzero(~circ & (gap < d + GEOMETRY_TOL))
    if len(si):
        live = ok[si]
        si, oi = si[live], oi[live]
        if d > CLEARANCE_TOL:
            limit = d - CLEARANCE_TOL
            # Most blocked segments cross an edge: cheaper than measuring them.
            ok[si[polygon_crossed(obs, p1[si], p2[si], oi)]] = False
            live = ok[si]
            si, oi = si[live], oi[live]
            dist = polygon_distances(obs, p1[si], p2[si], oi)
            bad = dist < limit - GEOMETRY_TOL
            close = np.flatnonzero(~bad & (dist <= limit + GEOMETRY_TOL))
            if len(close):
                lines_close = shapely.linestrings(np.stack([p1[si[close]], p2[si[close]]], axis=1))
                bad[close] = shapely.distance(lines_close, obs.geoms[oi[close]]) < limit
        else:
            # Clearance (within the tolerance of) 0: the distance of a segment
            # that crosses an obstacle is 0 too. Touching is allowed, entering
            # the interior is not.
            lines_si = shapely.linestrings(np.stack([p1[si], p2[si]], axis=1))
            bad = shapely.relate_pattern(lines_si, obs.geoms[oi], "T********")
        ok[si[bad]] = False
    return ok


def _tree_clear(obs: _Obstacles, scene: Scene, p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """:func:`_pieces_clear` on a floor of many obstacles: the obstacles whose
    grown bounding boxes each segment meets (the tree), discs in closed form,
    polygons by shapely's distance (or, at clearance 0, interior contact)."""
    d = scene.clearance
    ok = np.ones(len(p1), dtype=bool)
    lines = shapely.linestrings(np.stack([p1, p2], axis=1))
    seg_idx, ob_idx = obs.boxes.query(lines, predicate="intersects")
    if len(seg_idx) == 0:
        return ok
    circ = obs.is_circle[ob_idx]
    if circ.any():  # closed-form distance from the centre to the segment
        si, oi = seg_idx[circ], ob_idx[circ]
        dist = point_segment_distance(obs.centres[oi], p1[si], p2[si]) - obs.radius[oi]
        ok[si[dist < d - CLEARANCE_TOL]] = False
    poly = ~circ
    if poly.any():
        si, oi = seg_idx[poly], ob_idx[poly]
        live = ok[si]
        si, oi = si[live], oi[live]
        if d > CLEARANCE_TOL:
            bad = shapely.distance(lines[si], obs.geoms[oi]) < d - CLEARANCE_TOL
        else:
            bad = shapely.relate_pattern(lines[si], obs.geoms[oi], "T********")
        ok[si[bad]] = False
    return ok


def _bound_gaps(c: np.ndarray, r: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance (u) from segments ``a``-``b`` to the circles (centre ``c``, radius ``r``), broadcasting:
    :func:`planner.tangents.point_segment_distance` less ``r``, the same operations in the same order."""
    ax, ay = a[..., 0], a[..., 1]
    ux, uy = b[..., 0] - ax, b[..., 1] - ay
    cx, cy = c[..., 0], c[..., 1]
    den = ux * ux + uy * uy
    t = np.clip((((cx - ax) * ux) + ((cy - ay) * uy)) / np.where(den > 0, den, 1.0), 0.0, 1.0)
    return np.hypot(cx - (ax + t * ux), cy - (ay + t * uy)) - r


def _edge_pairs(obs: _Obstacles, ob: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each pair's polygon edges in a row: (pair of each, edge of each, first row of each pair)."""
    count = obs.edge_count[ob]
    start = np.cumsum(count) - count
    pair = np.repeat(np.arange(len(ob)), count)
    edge = np.repeat(obs.edge_first[ob] - start, count) + np.arange(int(count.sum()))
    return pair, edge, start


def polygon_crossed(obs: _Obstacles, a: np.ndarray, b: np.ndarray, ob: np.ndarray) -> np.ndarray:
    """True where segment ``a[i]``-``b[i]`` properly crosses an edge of polygon
    obstacle ``ob[i]`` (each end strictly on its own side of the other): then
    it enters the polygon, at distance 0. To round-off (a wrong answer means
    the segment passes within round-off of an edge's end)."""
    if len(a) == 0:
        return np.zeros(0, dtype=bool)
    pair, edge, start = _edge_pairs(obs, ob)
    u = b - a
    ax, ay, ux, uy = a[pair, 0], a[pair, 1], u[pair, 0], u[pair, 1]
    # The side of the segment's line each vertex lies on, once per vertex: an
    # edge's ends are its own vertex and the next one (the polygon's rows wrap).
    side = ux * (obs.edge_a[edge, 1] - ay) - uy * (obs.edge_a[edge, 0] - ax)
    nxt = np.arange(1, len(side) + 1)
    nxt[start + obs.edge_count[ob] - 1] = start
    rows = np.flatnonzero(side * side[nxt] < 0)  # edges whose ends straddle the line
    p, e = pair[rows], edge[rows]
    ex, ey, fx, fy = obs.edge_a[e, 0], obs.edge_a[e, 1], obs.edge_b[e, 0], obs.edge_b[e, 1]
    vx, vy = fx - ex, fy - ey
    s1 = vx * (a[p, 1] - ey) - vy * (a[p, 0] - ex)
    s2 = vx * (b[p, 1] - ey) - vy * (b[p, 0] - ex)
    out = np.zeros(len(a), dtype=bool)
    out[p[s1 * s2 < 0]] = True
    return out


def polygon_distances(obs: _Obstacles, a: np.ndarray, b: np.ndarray, ob: np.ndarray) -> np.ndarray:
    """Distance (u) from segment ``a[i]``-``b[i]`` to polygon obstacle ``ob[i]``
    (its area: 0 for a segment that crosses or lies in it), in closed form:
    the least distance to its edges, each that of two segments (0 where they
    cross properly, else the least of the four end-to-segment distances),
    and 0 where ``a[i]`` lies inside (ray crossings). To round-off; the exact
    test leaves results near its threshold to shapely (:func:`_pieces_clear`)."""
    m = len(a)
    if m == 0:
        return np.empty(0)
    pair, edge, start = _edge_pairs(obs, ob)
    ax, ay, bx, by = a[pair, 0], a[pair, 1], b[pair, 0], b[pair, 1]
    ex, ey, fx, fy = obs.edge_a[edge, 0], obs.edge_a[edge, 1], obs.edge_b[edge, 0], obs.edge_b[edge, 1]
    ux, uy = bx - ax, by - ay  # the segment
    vx, vy = fx - ex, fy - ey  # the edge

    def to_segment(px, py, qx, qy, dx, dy):
        # distance from p to the segment from q along (dx, dy)
        den = dx * dx + dy * dy
        t = np.clip(((px - qx) * dx + (py - qy) * dy) / np.where(den > 0, den, 1.0), 0.0, 1.0)
        return np.hypot(px - qx - t * dx, py - qy - t * dy)

    dist = np.minimum(
        np.minimum(to_segment(ax, ay, ex, ey, vx, vy), to_segment(bx, by, ex, ey, vx, vy)),
        np.minimum(to_segment(ex, ey, ax, ay, ux, uy), to_segment(fx, fy, ax, ay, ux, uy)),
    )
    s1 = vx * (ay - ey) - vy * (ax - ex)
    s2 = vx * (by - ey) - vy * (bx - ex)
    s3 = ux * (ey - ay) - uy * (ex - ax)
    s4 = ux * (fy - ay) - uy * (fx - ax)
    dist[(s1 * s2 < 0) & (s3 * s4 < 0)] = 0.0
    # A horizontal ray from a crosses the edges an odd number of times when a is inside.
    up = (ey > ay) != (fy > ay)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = ex + (ay - ey) * vx / np.where(up, vy, 1.0)
    crossings = np.add.reduceat((up & (ax < x_at)).astype(np.int64), start)
    out = np.minimum.reduceat(dist, start)
    out[crossings % 2 == 1] = 0.0
    return out


@dataclass(frozen=True, slots=True)
class Blockers:
    """Discs that lie inside the grown obstacles: a segment that passes closer
    than ``radius[i]`` (u) to ``xy[i]`` (u) does not keep the clearance.

    Built by :func:`blocker_samples`; :func:`certainly_blocked` tests many
    candidate segments against them at once.
    """

    xy: np.ndarray  # (m, 2) sample points, u
    radius: np.ndarray  # (m,) u
    tree: STRtree  # over the sample points


#: How far (in clearances, at least 1 u each) from a circle's centre a lazy
#: graph looks for blockers (:attr:`TangentGraph.prune_reach`). Most
#: candidate tangents on a crowded floor are blocked within a few obstacles
#: of where they leave.
BLOCKER_REACH = 64.0

#: Most sample points :func:`blocker_samples` puts on one polygon edge.
_MAX_EDGE_SAMPLES = 64


def blocker_samples(scene: Scene) -> Blockers:
    """Points on the obstacles, each the centre of a disc inside the grown obstacle.

    A disc obstacle gives its centre, radius ``R + d - 2 CLEARANCE_TOL``; a
    polygon gives points along its edges (its vertices included), spaced at
    most the disc radius ``d - 2 CLEARANCE_TOL`` apart, so that a segment
    crossing the polygon passes within half a spacing of one of them. A
    segment closer than that radius to a sample is closer than
    ``d - CLEARANCE_TOL`` to the obstacle, which :func:`segments_clear`
    rejects; the margin of one more ``CLEARANCE_TOL`` covers round-off. At a
    clearance within ``2 CLEARANCE_TOL`` of 0 polygons give no samples.
    """
    rho = scene.clearance - 2.0 * CLEARANCE_TOL
    discs = [ob for ob in scene.obstacles if isinstance(ob, CircleObstacle) and ob.radius + rho > 0]
    xy = [np.array([ob.center for ob in discs], dtype=float).reshape(-1, 2)]
    radius = [np.array([ob.radius + rho for ob in discs], dtype=float)]
    polys = [ob for ob in scene.obstacles if isinstance(ob, PolygonObstacle)] if rho > 0 else []
    if polys:
        # Every edge of every polygon at once: a from its vertex, b the next one.
        counts = np.array([len(ob.vertices) for ob in polys], dtype=np.int64)
        a = np.array([v for ob in polys for v in ob.vertices], dtype=float)
        first = np.repeat(np.cumsum(counts) - counts, counts)
        nxt = np.arange(len(a)) + 1
        nxt[np.cumsum(counts) - 1] = first[np.cumsum(counts) - 1]
        b = a[nxt]
        count = np.clip(np.ceil(np.hypot(*(b - a).T) / rho), 1, _MAX_EDGE_SAMPLES).astype(int)
        edge = np.repeat(np.arange(len(a)), count)
        t = (np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)) / np.repeat(count, count)
        xy.append(a[edge] + t[:, None] * (b - a)[edge])
        radius.append(np.full(len(edge), rho))
    points = np.concatenate(xy)
    return Blockers(points, np.concatenate(radius), STRtree(shapely.points(points)))


@dataclass(frozen=True, slots=True)
class CircleGrid:
    """Circles bucketed by their centres in square cells of side ``size`` (u).

    For each non-empty cell: its centre (u), the largest radius (u) of its
    circles, and its circles ``order[start:start + count]`` (ascending).
    Every centre lies within ``half`` (u, half the cell's diagonal) of its
    cell's centre. A search tests cells first and only the circles of the
    cells that pass (:func:`grid_members`).
    """

    size: float
    half: float
    centre: np.ndarray  # (m, 2)
    rmax: np.ndarray  # (m,)
    start: np.ndarray  # (m,)
    count: np.ndarray  # (m,)
    order: np.ndarray  # circle indices grouped by cell


def circle_grid(centres: np.ndarray, radii: np.ndarray, size: float) -> CircleGrid:
    """Bucket circles (centres and radii in u) in cells of side ``size`` (u)."""
    if len(centres) == 0:
        e = np.empty(0, dtype=np.int64)
        return CircleGrid(size, size * math.sqrt(0.5), np.empty((0, 2)), np.empty(0), e, e, e)
    ij = np.floor(centres / size).astype(np.int64)
    ij -= ij.min(axis=0)
    key = ij[:, 0] * (int(ij[:, 1].max()) + 1) + ij[:, 1]
    order = np.argsort(key, kind="stable")
    _, start, count = np.unique(key[order], return_index=True, return_counts=True)
    centre = (np.floor(centres[order[start]] / size) + 0.5) * size
    rmax = np.maximum.reduceat(radii[order], start)
    return CircleGrid(size, size * math.sqrt(0.5), centre, rmax, start, count, order)


def grid_members(grid: CircleGrid, cells: np.ndarray) -> np.ndarray:
    """The circles of ``cells`` (indices into the grid's cells), ascending."""
    count = grid.count[cells]
    total = int(count.sum())
    if total == 0:
        return np.empty(0, dtype=np.int64)
    first = np.cumsum(count) - count
    rows = np.repeat(grid.start[cells] - first, count) + np.arange(total)
    return np.sort(grid.order[rows])


@dataclass(frozen=True, slots=True)
class NearBlockers:
    """The :class:`Blockers` within some reach of a circle's centre: their
    points ``xy`` (m, 2) and radii (u), distances ``dist`` (u) and polar
    angles ``theta`` (rad) about the centre."""

    xy: np.ndarray
    radius: np.ndarray
    dist: np.ndarray
    theta: np.ndarray


def near_blockers(blockers: Blockers, centre: np.ndarray, reach: float) -> NearBlockers:
    """The blockers within ``reach`` (u) of ``centre`` (u), for
    :func:`certainly_blocked` and :func:`blocked_directions` (one query serves
    both orientations of a circle)."""
    idx = blockers.tree.query(shapely.Point(float(centre[0]), float(centre[1])), predicate="dwithin", distance=reach)
    xy = blockers.xy[idx]
    w = xy - centre
    return NearBlockers(xy, blockers.radius[idx], np.hypot(w[:, 0], w[:, 1]), np.arctan2(w[:, 1], w[:, 0]))


def certainly_blocked(near: NearBlockers, scene: Scene, radius: float, p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """True where segment ``p1[i]``-``p2[i]`` (u), leaving the circle of
    ``radius`` (u) about the centre of ``near`` tangentially, certainly misses
    the clearance.

    A sound, incomplete, bulk form of :func:`segments_clear`: an end out of
    the floor, or a pass closer than a blocker's radius (:class:`Blockers`)
    to one of the ``near`` blockers. False says nothing. Each blocker is only
    tested against the segments whose direction lies in its angular shadow,
    found by sorting the directions, and the blockers are taken nearest first,
    in rings, each against the segments no nearer ring has blocked; so the
    cost grows with the segments and the blockers near the circle.
    """
    n = len(p1)
    xmin, ymin, xmax, ymax = scene.bounds
    out = np.zeros(n, dtype=bool)
    for p in (p1, p2):
        out |= (p[:, 0] < xmin - GEOMETRY_TOL) | (p[:, 0] > xmax + GEOMETRY_TOL)
        out |= (p[:, 1] < ymin - GEOMETRY_TOL) | (p[:, 1] > ymax + GEOMETRY_TOL)
    if n == 0 or len(near.radius) == 0:
        return out
    scale = max(scene.clearance, 1.0)
    s, rho, dist, theta = near.xy, near.radius, near.dist, near.theta
    # A segment leaving the circle tangentially at p1 in direction phi passes
    # within rho of s ahead of p1 only if |dist * sin(theta - phi)| < rho + radius
    # (the line is at distance radius from the centre) and cos(theta - phi) >= 0.
    with np.errstate(divide="ignore", invalid="ignore"):
        half = np.where(dist > radius + rho, np.arcsin(np.minimum((radius + rho) / dist, 1.0)), math.pi)
    half = half + ANGLE_TOL
    whole = half >= math.pi
    lo = np.where(whole, -math.pi, np.mod(theta - half + math.pi, TWO_PI) - math.pi)
    hi = np.where(whole, math.pi, lo + 2 * half)
    dx, dy = p2[:, 0] - p1[:, 0], p2[:, 1] - p1[:, 1]
    len2 = np.where(dx * dx + dy * dy > 0, dx * dx + dy * dy, 1.0)
    phi = np.arctan2(dy, dx)
    inner = 0.0
    for outer in [r * scale for r in _BLOCKER_RINGS] + [math.inf]:
        ring = np.flatnonzero((dist >= inner) & (dist < outer))
        inner = outer
        alive = np.flatnonzero(~out)
        if len(ring) == 0 or len(alive) == 0:
            continue
        order = alive[np.argsort(phi[alive], kind="stable")]
        sphi = phi[order]
        # Shadows that wrap past pi are split in two.
        wrap = ring[hi[ring] > math.pi]
        owner = np.concatenate([ring, wrap])
        lo_r = np.concatenate([lo[ring], np.full(len(wrap), -math.pi)])
        hi_r = np.concatenate([np.minimum(hi[ring], math.pi), hi[wrap] - TWO_PI])
        start = np.searchsorted(sphi, lo_r, side="left")
        count = np.maximum(np.searchsorted(sphi, hi_r, side="right") - start, 0)
        total = int(count.sum())
        if total == 0:
            continue
        first = np.cumsum(count) - count
        bi = np.repeat(owner, count)
        ci = order[np.repeat(start - first, count) + np.arange(total)]
        # Closest point of each segment to its blocker, in closed form.
        px, py = s[bi, 0] - p1[ci, 0], s[bi, 1] - p1[ci, 1]
        ex, ey = dx[ci], dy[ci]
        t = np.clip((px * ex + py * ey) / len2[ci], 0.0, 1.0)
        px -= t * ex
        py -= t * ey
        r2 = rho[bi]
        out[ci[px * px + py * py < r2 * r2]] = True
    return out


def blocked_directions(near: NearBlockers, radius: float, orient: float) -> tuple[np.ndarray, np.ndarray]:
    """Directions (rad) in which every tangent longer than the ``near``
    blockers' reach (u) is blocked.

    A segment leaving the circle of ``radius`` (u) about the centre, driven in
    ``orient`` (+1 ccw), tangentially in direction ``phi`` starts at
    ``centre - orient * radius * (-sin phi, cos phi)``; a blocker at distance
    ``dist`` and polar angle ``theta`` lies ``dist sin(theta - phi) + orient *
    radius`` to its left, ``dist cos(theta - phi)`` along it. Where that offset
    is under the blocker's radius and the blocker is ahead, the segment passes
    too close before it has gone ``dist``. The union of these closed intervals
    (shrunk by ``ANGLE_TOL`` against round-off), over the ``near`` blockers, is
    returned merged and sorted: starts and ends in [-pi, pi] (an interval
    across pi comes in two pieces).
    """
    empty = (np.empty(0), np.empty(0))
    live = near.dist > 0
    if not live.any():
        return empty
    rho, dist, theta = near.radius[live], near.dist[live], near.theta[live]
    lo = np.clip((-rho - orient * radius) / dist, -1.0, 1.0)
    hi = np.clip((rho - orient * radius) / dist, -1.0, 1.0)
    start = theta - np.arcsin(hi) + ANGLE_TOL
    width = (theta - np.arcsin(lo) - ANGLE_TOL) - start
    ok = width > 0
    start, width = np.mod(start[ok] + math.pi, TWO_PI) - math.pi, width[ok]
    end = start + width
    wrap = end > math.pi
    a = np.concatenate([start, np.full(int(wrap.sum()), -math.pi)])
    b = np.concatenate([np.minimum(end, math.pi), end[wrap] - TWO_PI])
    if len(a) == 0:
        return empty
    order = np.argsort(a, kind="stable")
    a, b = a[order], b[order]
    reach_so_far = np.maximum.accumulate(b)
    new_run = np.ones(len(a), dtype=bool)
    new_run[1:] = a[1:] > reach_so_far[:-1]
    run = np.cumsum(new_run) - 1
    starts = a[new_run]
    ends = np.full(len(starts), -np.inf)
    np.maximum.at(ends, run, b)
    return starts, ends


def directions_covered(starts: np.ndarray, ends: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """True where the direction interval ``lo[i]`` ccw to ``hi[i]`` (rad, at
    most pi wide) lies inside one of the merged intervals of
    :func:`blocked_directions`."""
    width = np.asarray(hi) - np.asarray(lo)
    lo = np.mod(lo + math.pi, TWO_PI) - math.pi
    hi = lo + width
    if len(starts) == 0:
        return np.zeros(len(lo), dtype=bool)

    def inside(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        k = np.searchsorted(starts, a, side="right") - 1
        return (k >= 0) & (ends[np.maximum(k, 0)] >= b)

    wrap = hi > math.pi
    out = inside(lo, np.minimum(hi, math.pi))
    if wrap.any():
        out[wrap] &= inside(np.full(int(wrap.sum()), -math.pi), hi[wrap] - TWO_PI)
    return out


#: Outer radii (in clearances) of the first rings of blockers that
#: :func:`certainly_blocked` takes in turn; the last ring ends at its reach.
_BLOCKER_RINGS = (4.0, 16.0)


def free_arcs(
    circle: Circle, scene: Scene, obs: _Obstacles, corners_of: dict[int, list], cache: dict | None = None
) -> FreeArcs:
    """Exact free angular intervals of ``circle``: where its points keep the
    clearance from every obstacle and stay in bounds.

    ``cache`` (optional, the caller's: :class:`planner.sensed.MapPlanner`
    keeps one across the scenes it plans on) maps everything the answer
    depends on -- the circle's centre and radius, the corner normals it
    keeps, the clearance, the bounds and the obstacles near it, in the
    order they are met -- to the answer, which is then the same bit for bit.
    """
    c, r, d = circle.center, circle.radius, scene.clearance
    if r == 0:
        return FreeArcs(True, np.empty(0), np.empty(0))
    near = obs.tree.query(shapely.Point(c), predicate="dwithin", distance=r + d + float(obs.radius.max(initial=0.0)))
    own: tuple = ()
    if circle.kind == "corner" and circle.center == circle.anchor:
        own = tuple((n_in, n_out) for vtx, n_in, n_out in corners_of.get(circle.obstacle, []) if vtx == circle.center)
    if cache is None:
        return _free_arcs(c, r, scene, obs, near, own)
    key = (c, r, own, d, scene.bounds, tuple(scene.obstacles[oi] for oi in near))
    found = cache.get(key)
    if found is None:
        found = cache[key] = _free_arcs(c, r, scene, obs, near, own)
    return found


def _free_arcs(c: Point, r: float, scene: Scene, obs: _Obstacles, near, own: tuple) -> FreeArcs:
    """:func:`free_arcs` of the circle of centre ``c`` and radius ``r`` (u) with
    the obstacles ``near`` it (indices) and the corner normals ``own`` it keeps."""
    d = scene.clearance
    # Cut the circle where it meets the obstacles grown by a hair less than the
    # clearance (CLEARANCE_TOL / 2, within what a path may come closer): a
    # circle that only touches the clearance boundary (a waypoint in a gap of
    # exactly 2 d) keeps the touching point as a short free arc instead of a
    # free set of zero width, which no interval midpoint would ever find.
    # It is cut at the checker's limit d - CLEARANCE_TOL too, so that each
    # piece between cuts lies wholly on one side of that limit and its
    # midpoint's test holds for all of it: a circle a hair off a corner (in a
    # gap a hair narrower than 2 d, squeezed_circles) runs inside the first
    # cut from the corner's edge into its vertex's reach, with no cut between.
    cuts = (d - 0.5 * CLEARANCE_TOL, d - CLEARANCE_TOL) if d > CLEARANCE_TOL else (d,)
    crit: list[float] = []
    for cut in cuts:
        for oi in near:
            ob = scene.obstacles[oi]
            if isinstance(ob, CircleObstacle):
                crit += circle_circle_angles(c, r, ob.center, ob.radius + cut)
                continue
            v = ob.vertices
            for i in range(len(v)):
                a, b = v[i], v[(i + 1) % len(v)]
                ex, ey = b[0] - a[0], b[1] - a[1]
                el = math.hypot(ex, ey)
                nx, ny = ey / el * cut, -ex / el * cut
                for sgn in (1.0, -1.0):
                    pa = (a[0] + sgn * nx, a[1] + sgn * ny)
                    pb = (b[0] + sgn * nx, b[1] + sgn * ny)
                    crit += circle_line_angles(c, r, pa, pb)
                crit += circle_circle_angles(c, r, a, cut)
    for n_in, n_out in own:
        crit += [n_in, n_out]
    xmin, ymin, xmax, ymax = scene.bounds
    for a, b in (((xmin, 0), (xmin, 1)), ((xmax, 0), (xmax, 1)), ((0, ymin), (1, ymin)), ((0, ymax), (1, ymax))):
        crit += circle_line_angles(c, r, a, b)
    if not crit:
        crit = [0.0]
    ang = np.unique(np.mod(np.asarray(crit), TWO_PI))
    nxt = np.append(ang[1:], ang[0] + TWO_PI)
    mids = 0.5 * (ang + nxt)
    free = _points_clear(c, r, mids, scene, obs, near)
    if free.all():
        return FreeArcs(True, np.empty(0), np.empty(0))
    if not free.any():
        return FreeArcs(False, np.empty(0), np.empty(0))
    # Merge runs of free gaps into intervals [ang[i], nxt[j]].
    k = int(np.argmin(free))  # start just after a blocked gap so runs don't wrap
    order = [(k + 1 + i) % len(ang) for i in range(len(ang))]
    lo, hi = [], []
    run_start = None
    for i in order:
        if free[i]:
            if run_start is None:
                run_start = ang[i]
            run_end = nxt[i]
        elif run_start is not None:
            lo.append(run_start)
            hi.append(run_end)
            run_start = None
    if run_start is not None:
        lo.append(run_start)
        hi.append(run_end)
    return FreeArcs(False, np.mod(np.array(lo), TWO_PI), np.mod(np.array(hi), TWO_PI))


def _points_clear(c, r, angles, scene: Scene, obs: _Obstacles, near) -> np.ndarray:
    px = c[0] + r * np.cos(angles)
    py = c[1] + r * np.sin(angles)
    xmin, ymin, xmax, ymax = scene.bounds
    ok = (
        (px >= xmin - GEOMETRY_TOL)
        & (px <= xmax + GEOMETRY_TOL)
        & (py >= ymin - GEOMETRY_TOL)
        & (py <= ymax + GEOMETRY_TOL)
    )
    pts = shapely.points(px, py)
    d = scene.clearance
    for oi in near:
        ob = scene.obstacles[oi]
        if isinstance(ob, CircleObstacle):
            dist = np.hypot(px - ob.center[0], py - ob.center[1]) - ob.radius
        else:
            dist = shapely.distance(pts, obs.geoms[oi])
            if d <= CLEARANCE_TOL:  # unsigned distance: points inside are at 0 too
                dist = np.where(shapely.contains_xy(obs.geoms[oi], px, py), -1.0, dist)
        ok &= dist >= d - CLEARANCE_TOL
    return ok


@dataclass(frozen=True, slots=True)
class TangentTable:
    """Valid directed tangent segments (all arrays indexed by tangent)."""

    frm: np.ndarray  # circle index left
    to: np.ndarray  # circle index joined
    s_from: np.ndarray  # orientation on the circle left
    s_to: np.ndarray  # orientation on the circle joined
    p1: np.ndarray
    p2: np.ndarray
    length: np.ndarray
    a1: np.ndarray  # polar angle of p1 about its circle
    a2: np.ndarray  # polar angle of p2 about its circle


def _orient(radius: np.ndarray, s: np.ndarray) -> np.ndarray:
    # A point has no orientation: store +1 so its states are not duplicated.
    return np.where(radius == 0, 1.0, s)


class FreeArcsByIndex(Protocol):
    """Free arcs by circle index: a list, a :class:`FreeArcsTable`, a query's circles'."""

    def __getitem__(self, k: int, /) -> FreeArcs: ...


#: Sides of the regular polygon that stands in for a disc obstacle grown by
#: the clearance (:func:`clearance_hulls`).
_HULL_SIDES = 16


def clearance_hulls(scene: Scene) -> np.ndarray:
    """Convex polygons (u), one per convex obstacle, every point of each
    closer than ``clearance - CLEARANCE_TOL`` (by :data:`HULL_MARGIN`) to its
    obstacle: a segment that meets one does not keep the clearance. A convex
    polygon grown by that much, its corners cut (each edge moved out along
    its normal); a disc, a regular polygon inscribed in the grown disc.
    Shape (obstacles, vertices, 2), short ones padded with their last vertex;
    non-convex polygons are left out, and every obstacle at a clearance
    within the margins of 0 (shape (0, 0, 2))."""
    delta = scene.clearance - CLEARANCE_TOL - HULL_MARGIN
    hulls = []
    for ob in scene.obstacles if delta > HULL_MARGIN else ():
        if isinstance(ob, CircleObstacle):
            t = TWO_PI * np.arange(_HULL_SIDES) / _HULL_SIDES
            r = ob.radius + delta
            hulls.append(np.stack([ob.center[0] + r * np.cos(t), ob.center[1] + r * np.sin(t)], axis=1))
            continue
        v = np.array(ob.vertices, dtype=float)
        e = np.roll(v, -1, axis=0) - v
        turn = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
        if (turn < 0).any():  # not convex (CCW vertices)
            continue
        normal = np.stack([e[:, 1], -e[:, 0]], axis=1) / np.hypot(e[:, 0], e[:, 1])[:, None]
        hulls.append(np.concatenate([v + delta * normal, np.roll(v, -1, axis=0) + delta * normal]))
    if not hulls:
        return np.empty((0, 0, 2))
    m = max(len(h) for h in hulls)
    return np.array([np.concatenate([h, np.repeat(h[-1:], m - len(h), axis=0)]) for h in hulls])


def discs_blocked(hulls: np.ndarray, c1: np.ndarray, r1: np.ndarray, c2: np.ndarray, r2: np.ndarray) -> np.ndarray:
    """True where every segment from a point of disc ``c1[i], r1[i]`` to one
    of disc ``c2[i], r2[i]`` (u) meets one of the ``hulls``
    (:func:`clearance_hulls`), so misses the clearance; False says nothing.

    Such segments lie in the strip of half-width ``max(r1, r2)`` about the
    line through the centres. Of each hull take the vertices X and Y farthest
    either side of that line: where both lie beyond the strip and the discs
    lie strictly either side of the line XY, each segment crosses that line
    inside the strip, which is inside the chord XY, which is inside the hull
    (convex). Every comparison keeps a margin of :data:`HULL_MARGIN`."""
    n = len(c1)
    if n == 0 or len(hulls) == 0:
        return np.zeros(n, dtype=bool)
    u = c2 - c1
    dist = np.hypot(u[:, 0], u[:, 1])
    nx, ny = -u[:, 1] / np.where(dist > 0, dist, 1.0), u[:, 0] / np.where(dist > 0, dist, 1.0)
    hx, hy = hulls[None, :, :, 0], hulls[None, :, :, 1]
    side = (hx - c1[:, None, None, 0]) * nx[:, None, None] + (hy - c1[:, None, None, 1]) * ny[:, None, None]
    ix, iy = side.argmax(axis=2), side.argmin(axis=2)
    rows = np.arange(n)[:, None]
    obst = np.arange(len(hulls))[None, :]
    half = np.maximum(r1, r2)[:, None] + HULL_MARGIN
    across = (side[rows, obst, ix] > half) & (side[rows, obst, iy] < -half)
    x, y = hulls[obst, ix], hulls[obst, iy]
    wx, wy = y[..., 0] - x[..., 0], y[..., 1] - x[..., 1]
    wl = np.hypot(wx, wy)
    wl = np.where(wl > 0, wl, np.inf)
    s1 = (wx * (c1[:, None, 1] - x[..., 1]) - wy * (c1[:, None, 0] - x[..., 0])) / wl
    s2 = (wx * (c2[:, None, 1] - x[..., 1]) - wy * (c2[:, None, 0] - x[..., 0])) / wl
    m1, m2 = r1[:, None] + HULL_MARGIN, r2[:, None] + HULL_MARGIN
    split = ((s1 > m1) & (s2 < -m2)) | ((s1 < -m1) & (s2 > m2))
    return (dist > 0) & (across & split).any(axis=1)


def on_free_arcs(free: FreeArcsByIndex, circle: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """True where polar angle ``angle[i]`` (rad) lies on a free arc of circle
    ``circle[i]`` (an index into ``free``; whole circles: always), as
    :meth:`FreeArcs.interval_of` tells it. For circles of radius > 0 (the
    free arcs of a point, radius 0, may be empty: a search never asks them)."""
    ok = np.ones(len(angle), dtype=bool)
    if len(angle) == 0:
        return ok
    order = np.argsort(circle, kind="stable")
    cuts = np.flatnonzero(np.diff(circle[order])) + 1
    for rows in np.split(order, cuts):
        f = free[int(circle[rows[0]])]
        if not f.whole:
            ok[rows] = f.interval_of(angle[rows])[0] >= 0
    return ok


def tangents_between(
    circles: list[Circle],
    pairs: np.ndarray,
    scene: Scene,
    obs: _Obstacles,
    free: FreeArcsByIndex | None = None,
) -> TangentTable:
    """All valid directed tangents for unordered circle pairs, both directions.

    With ``free`` (the free arcs of ``circles``, by index) the tangents with
    an end off its circle's free arcs (:func:`on_free_arcs`; circles of
    radius > 0) are left out before the clearance test: no search can drive one (the arc into or out
    of such an end is never feasible, :func:`planner.search.arc_ok`), and most
    are blocked anyway. The others are the same rows, in the same order.
    """
    if len(pairs) == 0:
        e = np.empty(0)
        ei = np.empty(0, dtype=int)
        e2 = np.empty((0, 2))
        return TangentTable(ei, ei, e, e, e2, e2, e, e, e)
    centers = np.array([c.center for c in circles], dtype=float).reshape(-1, 2)
    radii = np.array([c.radius for c in circles], dtype=float)
    combos = np.array([(1, 1), (1, -1), (-1, 1), (-1, -1)], dtype=float)
    i = np.repeat(pairs[:, 0], 4)
    j = np.repeat(pairs[:, 1], 4)
    s1 = np.tile(combos[:, 0], len(pairs))
    s2 = np.tile(combos[:, 1], len(pairs))
    # Drop the duplicate orientations of points.
    keep = ~((radii[i] == 0) & (s1 < 0)) & ~((radii[j] == 0) & (s2 < 0))
    i, j, s1, s2 = i[keep], j[keep], s1[keep], s2[keep]
    p1, p2, L = tangent_segments(centers[i], radii[i], s1, centers[j], radii[j], s2)
    ok = np.isfinite(L)
    if free is not None:  # the ends on circles (points have no arcs to drive)
        ends = np.flatnonzero(ok & (radii[i] > 0))
        ok[ends] = on_free_arcs(
            free, i[ends], np.arctan2(p1[ends, 1] - centers[i[ends], 1], p1[ends, 0] - centers[i[ends], 0])
        )
        ends = np.flatnonzero(ok & (radii[j] > 0))
        ok[ends] = on_free_arcs(
            free, j[ends], np.arctan2(p2[ends, 1] - centers[j[ends], 1], p2[ends, 0] - centers[j[ends], 0])
        )
    i, j, s1, s2, p1, p2, L = i[ok], j[ok], s1[ok], s2[ok], p1[ok], p2[ok], L[ok]
    clear = segments_clear(obs, scene, p1, p2)
    i, j, s1, s2, p1, p2, L = i[clear], j[clear], s1[clear], s2[clear], p1[clear], p2[clear], L[clear]
    # Each segment also serves the reverse direction with flipped orientations.
    frm = np.concatenate([i, j])
    to = np.concatenate([j, i])
    sf = _orient(radii[frm], np.concatenate([s1, -s2]))
    st = _orient(radii[to], np.concatenate([s2, -s1]))
    q1 = np.concatenate([p1, p2])
    q2 = np.concatenate([p2, p1])
    length = np.concatenate([L, L])
    a1 = np.arctan2(q1[:, 1] - centers[frm, 1], q1[:, 0] - centers[frm, 0])
    a2 = np.arctan2(q2[:, 1] - centers[to, 1], q2[:, 0] - centers[to, 0])
    return TangentTable(frm, to, sf, st, q1, q2, length, a1, a2)


def concat_tangents(parts: list[TangentTable]) -> TangentTable:
    return TangentTable(*(np.concatenate([getattr(p, f) for p in parts]) for f in TangentTable.__slots__))


class FreeArcsTable:
    """Free arcs of a graph's circles, worked out when first asked for.

    A lazy graph asks for the free arcs of the circles a search reaches only;
    a batch (:meth:`prepare`) is worked out in bulk, the circles with empty
    surroundings in one vectorised pass (:func:`simple_free_arcs`). Indexing
    and iteration give :class:`FreeArcs` as a tuple would.
    """

    def __init__(
        self, circles: tuple[Circle, ...], scene: Scene, obs: _Obstacles, corners_of: dict, cache: dict | None = None
    ) -> None:
        self._circles = circles
        self._scene = scene
        self._obs = obs
        self._corners_of = corners_of
        self._cache = cache  # free_arcs's, kept by the caller across graphs
        self._arcs: list[FreeArcs | None] = [None] * len(circles)

    def __len__(self) -> int:
        return len(self._arcs)

    def __getitem__(self, k: int) -> FreeArcs:
        f = self._arcs[k]
        if f is None:
            f = self._arcs[k] = free_arcs(self._circles[k], self._scene, self._obs, self._corners_of, self._cache)
        return f

    def __iter__(self):
        self.prepare(range(len(self._arcs)))
        return iter(self._arcs)

    def known(self, k: int) -> bool:
        """Whether circle ``k``'s free arcs are already worked out."""
        return self._arcs[k] is not None

    def prepare(self, ks) -> None:
        """Work out the free arcs of circles ``ks`` that are not known yet, in bulk."""
        todo = [int(k) for k in ks if self._arcs[int(k)] is None]
        if not todo:
            return
        found = free_arcs_bulk([self._circles[k] for k in todo], self._scene, self._obs, self._corners_of, self._cache)
        for k, f in zip(todo, found):
            self._arcs[k] = f


class LazyCache:
    """What searches over a lazy graph have worked out, kept for later queries.

    ``expanded[(circle, orient)]`` is ``(tangents, first)``: the candidate
    tangents leaving a static circle for every other static circle (geometry
    and the free arc where they leave checked, clearance not yet), and the
    index of their first row in ``status``, which holds per candidate 0
    (clearance not tested yet), 1 (clear) or -1 (blocked).
    """

    def __init__(self) -> None:
        self.expanded: dict[tuple[int, float], tuple[TangentTable, int]] = {}
        #: expansions toward a search window only, keyed by circle, orientation and window
        self.windowed: dict[tuple, tuple[TangentTable, int]] = {}
        #: the same by circle and orientation: (the window's circles, tangents, first) per window
        self.windows: dict[tuple, list[tuple[np.ndarray, TangentTable, int]]] = {}
        self.status = np.zeros(0, dtype=np.int8)
        self.n = 0
        # The static circles as arrays, and an id per distinct anchor
        # (circles built around the same point share one), once per graph.
        self.anchor_ids: np.ndarray | None = None
        self.anchor_index: dict = {}
        self.centres = np.empty((0, 2))
        self.radii = np.empty(0)
        #: the scene's blockers (:func:`blocker_samples`), made on first use
        self.blockers: Blockers | None = None
        #: the static circles in cells (:func:`circle_grid`), made on first use
        self.grid: CircleGrid | None = None
        #: eager graphs: per query circle, its valid tangents to the static
        #: circles and from them (see :func:`planner.search.query_tangents`)
        self.query_tangents: dict[Circle, tuple[TangentTable, TangentTable]] = {}
        #: eager graphs: the valid tangents between a query's source and
        #: target circles, by the query's (sources, targets, their circles)
        #: (the last few queries; a route's redone leg asks again)
        self.query_across: dict[tuple, TangentTable] = {}
        #: the scene's :func:`clearance_hulls`, made on first use
        self.hulls: np.ndarray | None = None

    def add(self, block: TangentTable) -> int:
        """Room for ``block``'s statuses (all untested); the first row's index."""
        m = len(block.length)
        if self.n + m > len(self.status):
            grown = np.zeros(max(2 * len(self.status), self.n + m, 1024), dtype=np.int8)
            grown[: self.n] = self.status[: self.n]
            self.status = grown
        first = self.n
        self.n += m
        return first


@dataclass(frozen=True)
class TangentGraph:
    """The static part of a scene's tangent graph: obstacle circles, their free
    arcs and the tangents between them. Build once, query many times."""

    scene: Scene
    circles: tuple[Circle, ...]
    free: FreeArcsTable
    tangents: TangentTable
    obstacles: _Obstacles = field(repr=False)
    corners_of: dict = field(repr=False)
    #: Large scenes skip the all-pairs tangents and the free arcs: searches
    #: work out a circle's free arcs and candidate tangents when they first
    #: reach it, test a tangent's clearance when they first take it, and keep
    #: all that in ``cache`` for later queries.
    lazy: bool = False
    cache: LazyCache = field(default_factory=LazyCache, repr=False, compare=False)
    #: Route points (u) whose contact circles the graph holds (see
    #: :func:`point_contact_circles`); only used when turns are wider than
    #: the clearance.
    points: tuple[Point, ...] = ()
    #: Lazy searches drop, in bulk, the candidate tangents that
    #: :func:`certainly_blocked` proves blocked before they reach the heap;
    #: eager queries drop their circles' tangents with an end off the free
    #: arcs before the clearance test, and the circle pairs
    #: :func:`discs_blocked` proves blocked before their tangents are worked
    #: out (:func:`planner.search.query_tangents`); the all-pairs tangents of
    #: an eager graph are built with the former only.
    #: The search's answer is the same either way; False: the slow path, for tests.
    prune: bool = True
    #: How far (in clearances, at least 1 u each) pruning looks for blockers.
    prune_reach: float = BLOCKER_REACH

    def blockers(self) -> Blockers:
        """The scene's :class:`Blockers`, made on first use and kept in :attr:`cache`."""
        if self.cache.blockers is None:
            self.cache.blockers = blocker_samples(self.scene)
        return self.cache.blockers

    def hulls(self) -> np.ndarray:
        """The scene's :func:`clearance_hulls`, made on first use and kept in :attr:`cache`."""
        if self.cache.hulls is None:
            self.cache.hulls = clearance_hulls(self.scene)
        return self.cache.hulls

    def grid(self) -> CircleGrid:
        """The static circles in cells a quarter of the pruning reach wide
        (:func:`circle_grid`), made on first use and kept in :attr:`cache`."""
        if self.cache.grid is None:
            centres = np.array([c.center for c in self.circles], dtype=float).reshape(-1, 2)
            radii = np.array([c.radius for c in self.circles], dtype=float)
            size = 0.25 * self.prune_reach * max(self.scene.clearance, 1.0)
            self.cache.grid = circle_grid(centres, radii, size)
        return self.cache.grid

    @property
    def rings(self) -> bool:
        """True when corners carry rings of turning circles (``min_turn_radius`` above the clearance)."""
        return self.scene.min_turn_radius > self.scene.clearance + GEOMETRY_TOL


#: Above this many circles a graph is built lazily (all pairs would cost more
#: than the handful of circles a query actually reaches).
LAZY_CIRCLES = 200


def free_arcs_bulk(
    circles: list[Circle], scene: Scene, obs: _Obstacles, corners_of: dict, cache: dict | None = None
) -> list[FreeArcs]:
    """:func:`free_arcs` of every circle: those with empty surroundings in one
    vectorised pass (:func:`simple_free_arcs`), the others one by one (through ``cache``)."""
    simple = simple_free_arcs(circles, scene, obs, corners_of)
    return [f if f is not None else free_arcs(c, scene, obs, corners_of, cache) for c, f in zip(circles, simple)]


def simple_free_arcs(circles: list[Circle], scene: Scene, obs: _Obstacles, corners_of: dict) -> list[FreeArcs | None]:
    """Free arcs of the circles whose surroundings are empty, in bulk; None for the rest.

    A corner circle of radius ``d`` centred on its vertex is free over the
    vertex's normal cone, widened on each side to where the circle comes
    ``d - CLEARANCE_TOL`` from the edge (as :func:`free_arcs` cuts it), when
    nothing else (another obstacle, a non-adjacent edge of its own polygon,
    the floor's edge) lies within ``2 d`` of the vertex; a disc circle is wholly free when nothing else lies
    within ``d`` of it; so is a waypoint's turning circle (of any radius) when
    nothing lies within ``d`` of it, a hair more against round-off.
    """
    d = scene.clearance
    out: list[FreeArcs | None] = [None] * len(circles)
    if not circles:
        return out
    centres = np.array([c.center for c in circles], dtype=float)
    radii = np.array([c.radius for c in circles], dtype=float)
    reach = np.where(radii > 0, radii, 0.0) + d  # how far a circle point's clearance disc reaches
    xmin, ymin, xmax, ymax = scene.bounds
    inside = (
        (centres[:, 0] - radii >= xmin)
        & (centres[:, 0] + radii <= xmax)
        & (centres[:, 1] - radii >= ymin)
        & (centres[:, 1] + radii <= ymax)
    )
    near = np.zeros(len(circles), dtype=bool)
    close = np.zeros(len(circles), dtype=bool)  # near, or within GEOMETRY_TOL of it
    pts = shapely.points(centres)
    ci, oi = obs.tree.query(pts, predicate="dwithin", distance=float(reach.max()) + float(obs.radius.max(initial=0.0)))
    own = np.array([circles[i].obstacle for i in ci], dtype=int) == oi
    other = ~own
    if other.any():
        a, b = ci[other], oi[other]
        dist = np.where(obs.is_circle[b], 0.0, shapely.distance(pts[a], obs.geoms[b]))
        circ = obs.is_circle[b]
        if circ.any():
            dist[circ] = np.hypot(*(centres[a[circ]] - obs.centres[b[circ]]).T) - obs.radius[b[circ]]
        near[a[dist < reach[a] - CLEARANCE_TOL]] = True
        close[a[dist < reach[a] - CLEARANCE_TOL + GEOMETRY_TOL]] = True
    # The cone widened to where the circle meets the edges grown by the
    # checker's limit d - CLEARANCE_TOL (d cos(slack)), as free_arcs cuts it.
    slack = math.acos(1.0 - CLEARANCE_TOL / d) if d > CLEARANCE_TOL else 0.0
    for k, c in enumerate(circles):
        if near[k] or not inside[k]:
            continue
        if c.kind == "disc" and c.center == c.anchor:
            out[k] = FreeArcs(True, np.empty(0), np.empty(0))
        elif c.kind == "waypoint" and c.radius > 0 and not close[k]:
            out[k] = FreeArcs(True, np.empty(0), np.empty(0))
        elif c.kind == "corner" and c.center == c.anchor and abs(c.radius - d) <= GEOMETRY_TOL:
            poly = scene.obstacles[c.obstacle]
            assert isinstance(poly, PolygonObstacle), "corner circles belong to polygons"
            for vtx, n_in, n_out in corners_of[c.obstacle]:
                if vtx == c.center:
                    if _own_far(poly.vertices, vtx, 2 * d):
                        out[k] = FreeArcs(
                            False, np.array([(n_in - slack) % TWO_PI]), np.array([(n_out + slack) % TWO_PI])
                        )
                    break
    return out


def _own_far(vertices, vtx: Point, distance: float) -> bool:
    """True when every edge of the polygon not touching ``vtx`` is farther than ``distance``."""
    v = np.asarray(vertices, dtype=float)
    a, b = v, np.roll(v, -1, axis=0)
    touching = np.all(a == vtx, axis=1) | np.all(b == vtx, axis=1)
    if touching.all():
        return True
    dist = point_segment_distance(np.asarray(vtx, dtype=float), a[~touching], b[~touching])
    return bool(np.min(dist) >= distance)


#: Directions (rad) tried for the centre of a disc circle pushed off its
#: disc, from the direction of :func:`_disc_frame`.
_DISC_OFFSET_DIRECTIONS = tuple(k * math.pi / 4 for k in range(8))


def _disc_frame(scene: Scene, oi: int) -> float:
    """The direction (rad) from disc obstacle ``oi``'s centre to the nearest
    corner or disc centre of another obstacle (0 on a floor of one disc): the
    disc's candidate set-backs start there, so they turn with the floor."""
    ob = scene.obstacles[oi]
    assert isinstance(ob, CircleObstacle), "a disc frame belongs to a disc"
    best, angle = math.inf, 0.0
    for k, other in enumerate(scene.obstacles):
        if k == oi:
            continue
        pts = (other.center,) if isinstance(other, CircleObstacle) else other.vertices
        for p in pts:
            dist = math.hypot(p[0] - ob.center[0], p[1] - ob.center[1])
            if GEOMETRY_TOL < dist < best:
                best, angle = dist, math.atan2(p[1] - ob.center[1], p[0] - ob.center[0])
    return angle


#: Largest angle (rad) between neighbouring candidate centres on a corner's
#: ring when the turning radius exceeds the clearance: the corner's normal
#: cone (at most pi wide) gets ``ceil(width / RING_STEP) + 1`` centres, its
#: two edges included.
RING_STEP = math.pi / 4


def corner_circle(vertex: Point, n_in: float, n_out: float, radius: float, clearance: float, oi: int) -> Circle:
    """The circle of ``radius`` (u) wrapping a convex corner at the clearance:
    centre set back from the vertex by ``radius - clearance`` along the inward
    bisector, so the arc passes the vertex at exactly the clearance."""
    bis = math.atan2(math.sin(n_in) + math.sin(n_out), math.cos(n_in) + math.cos(n_out))
    back = radius - clearance
    centre = (vertex[0] - back * math.cos(bis), vertex[1] - back * math.sin(bis))
    return Circle(centre if back > 0 else vertex, radius, "corner", oi, vertex, 0.0)


def ring_circles(vertex: Point, n_in: float, n_out: float, radius: float, clearance: float, oi: int) -> list[Circle]:
    """Candidate turning circles of ``radius`` (u) round a convex corner when
    ``radius`` exceeds the ``clearance`` (u).

    The tightest legal turn round a corner is an arc of ``radius`` passing at
    exactly the clearance from the vertex, so its centre lies on the ring of
    radius ``radius - clearance`` about the vertex. The arc touches the
    clearance at the point ``clearance`` from the vertex opposite its centre;
    that point is on the grown obstacle's boundary while its direction lies in
    the corner's normal cone (``n_in`` ccw to ``n_out``, rad). The candidates
    put it at ``ceil(width / RING_STEP) + 1`` evenly spaced directions of the
    cone, both edges included (an arc leaving along either edge's offset
    line) and, for an odd count, the bisector (the set-back of
    :func:`corner_circle`). Every circle is driven in both directions by the
    tangent graph; the route refinement moves each centre along its ring.

    >>> circles = ring_circles((0.0, 0.0), 0.0, math.pi / 2, 10.0, 3.0, 0)
    >>> [tuple(round(v, 4) + 0.0 for v in c.center) for c in circles]
    [(-7.0, 0.0), (-4.9497, -4.9497), (0.0, -7.0)]
    """
    width = float(ccw_gap(n_in, n_out))
    count = max(math.ceil(width / RING_STEP - ANGLE_TOL), 1) + 1
    back = radius - clearance
    out = []
    for k in range(count):
        touch = n_in + width * k / (count - 1)
        centre = (vertex[0] - back * math.cos(touch), vertex[1] - back * math.sin(touch))
        out.append(Circle(centre, radius, "corner", oi, vertex, 0.0))
    return out


@dataclass(frozen=True, slots=True)
class _Contact:
    """A clearance boundary a turning circle can touch, and on which side.

    Point contacts (``kind`` ``"corner"`` or ``"disc"``): ``anchor`` is the
    vertex or the disc's centre and ``core`` what it wraps there (0 or the
    disc's radius R). An *inner* contact lies inside the circle (the turn
    wraps it: centre ``radius - core - clearance`` from the anchor); an
    ``outer`` one outside (the turn swings past it: centre ``radius + core +
    clearance`` away). A corner counts only where the touching point is on
    the grown obstacle's boundary: its direction from the anchor within the
    normal cone ``n_in`` ccw over ``width`` rad (None: any direction).

    Line contacts (``kind`` ``"edge"``, a polygon edge grown by the
    clearance, or ``"bound"``, the floor's edge): the line through
    ``anchor`` along the unit vector ``along``, the free side towards the
    unit ``normal``; the circle's centre lies ``radius + offset`` from the
    line on that side (``offset`` the clearance for an edge, 0 for the floor's
    edge), its foot within ``length`` of the anchor (inf: anywhere).
    """

    anchor: Point
    core: float
    n_in: float
    width: float | None
    obstacle: int
    kind: str
    outer: bool = False
    along: Point = (1.0, 0.0)
    normal: Point = (0.0, 1.0)
    length: float = math.inf
    offset: float = 0.0

    @property
    def is_line(self) -> bool:
        return self.kind in ("edge", "bound")

    def reach(self, radius: float, clearance: float) -> float:
        """Distance (u) of the centre of a circle of ``radius`` touching this
        contact from its anchor (a point) or its line (a line)."""
        if self.is_line:
            return radius + self.offset
        return radius + self.core + clearance if self.outer else radius - self.core - clearance

    def touches(self, centre: Point) -> bool:
        """True when a circle about ``centre`` touches this contact on the
        grown obstacle's boundary (within the normal cone, or the edge)."""
        ax, ay = self.anchor
        if self.is_line:
            t = (centre[0] - ax) * self.along[0] + (centre[1] - ay) * self.along[1]
            return -GEOMETRY_TOL <= t <= self.length + GEOMETRY_TOL
        if self.width is None:
            return True
        sgn = -1.0 if self.outer else 1.0
        touch = math.atan2(sgn * (ay - centre[1]), sgn * (ax - centre[0]))
        return float(ccw_gap(self.n_in - ANGLE_TOL, touch)) <= self.width + 2 * ANGLE_TOL

    def circle(self, centre: Point, radius: float, clearance: float) -> Circle:
        """The turning circle about ``centre`` that touches this contact: an
        inner contact anchors it (the refinement may move the centre within
        the ring, :mod:`planner.refine`); any other leaves it anchored at its
        own centre, with the core that holds it there (``"touch"``)."""
        if not self.is_line and not self.outer:
            return Circle(centre, radius, self.kind, self.obstacle, self.anchor, self.core)
        return Circle(centre, radius, "touch", self.obstacle, centre, radius - clearance)


def scene_contacts(scene: Scene, radius: float) -> list[_Contact]:
    """Every clearance boundary a turning circle of ``radius`` (u) can touch:
    each convex corner and disc from inside (where ``radius`` exceeds its
    core plus the clearance) and from outside, each polygon edge grown by the
    clearance and each edge of the floor. Each is defined by the obstacles
    alone, so the contacts (and the circles built on them) turn with the floor."""
    d = scene.clearance
    out: list[_Contact] = []
    for oi, ob in enumerate(scene.obstacles):
        if isinstance(ob, CircleObstacle):
            if radius - ob.radius - d > GEOMETRY_TOL:
                out.append(_Contact(ob.center, ob.radius, 0.0, None, oi, "disc"))
            out.append(_Contact(ob.center, ob.radius, 0.0, None, oi, "disc", outer=True))
            continue
        for vtx, n_in, n_out in _polygon_corners(ob):
            width = float(ccw_gap(n_in, n_out))
            if radius - d > GEOMETRY_TOL:
                out.append(_Contact(vtx, 0.0, n_in, width, oi, "corner"))
            out.append(_Contact(vtx, 0.0, n_in, width, oi, "corner", outer=True))
        v = ob.vertices
        for i in range(len(v)):
            a, b = v[i], v[(i + 1) % len(v)]
            ex, ey = b[0] - a[0], b[1] - a[1]
            el = math.hypot(ex, ey)
            if el <= GEOMETRY_TOL:
                continue
            u = (ex / el, ey / el)
            # Outward normal of a CCW edge.
            out.append(_Contact(a, 0.0, 0.0, None, oi, "edge", along=u, normal=(u[1], -u[0]), length=el, offset=d))
    xmin, ymin, xmax, ymax = scene.bounds
    for a, u, n in (
        ((xmin, ymin), (1.0, 0.0), (0.0, 1.0)),
        ((xmin, ymax), (1.0, 0.0), (0.0, -1.0)),
        ((xmin, ymin), (0.0, 1.0), (1.0, 0.0)),
        ((xmax, ymin), (0.0, 1.0), (-1.0, 0.0)),
    ):
        out.append(_Contact(a, 0.0, 0.0, None, -1, "bound", along=u, normal=n))
    return out


def _contact_geometry(c: _Contact):
    """The contact's shape for the pair query: its anchor or its edge (the floor's edge: the whole line)."""
    if not c.is_line:
        return shapely.Point(c.anchor)
    if math.isinf(c.length):
        big = 1e12
        a = (c.anchor[0] - big * c.along[0], c.anchor[1] - big * c.along[1])
        b = (c.anchor[0] + big * c.along[0], c.anchor[1] + big * c.along[1])
        return shapely.LineString([a, b])
    a = c.anchor
    return shapely.LineString([a, (a[0] + c.length * c.along[0], a[1] + c.length * c.along[1])])


def _centres_touching(a: _Contact, qa: float, b: _Contact, qb: float) -> list[Point]:
    """Centres (u) at ``qa`` from contact ``a`` (its anchor, or its line on
    the free side) and ``qb`` from ``b``, in closed form: two circles' or a
    line's and a circle's crossings, or two lines' crossing."""
    if a.is_line and not b.is_line:
        a, qa, b, qb = b, qb, a, qa
    if not a.is_line and not b.is_line:
        (ax, ay), (bx, by) = a.anchor, b.anchor
        dist = math.hypot(bx - ax, by - ay)
        if dist <= GEOMETRY_TOL or dist > qa + qb or dist < abs(qa - qb):
            return []
        along = (qa * qa - qb * qb + dist * dist) / (2 * dist)
        h = math.sqrt(max(qa * qa - along * along, 0.0))
        ux, uy = (bx - ax) / dist, (by - ay) / dist
        return [
            (ax + along * ux - sgn * h * uy, ay + along * uy + sgn * h * ux)
            for sgn in ((1.0, -1.0) if h > GEOMETRY_TOL else (1.0,))
        ]
    if not a.is_line:
        # A point contact and a line: the centre runs along the line shifted by qb.
        (px, py), (lx, ly) = a.anchor, b.anchor
        (ux, uy), (nx, ny) = b.along, b.normal
        t0 = (px - lx) * ux + (py - ly) * uy
        s0 = (px - lx) * nx + (py - ly) * ny
        h2 = qa * qa - (qb - s0) ** 2
        if h2 < 0:
            if h2 < -GEOMETRY_TOL * max(qa, 1.0):
                return []
            h2 = 0.0
        h = math.sqrt(h2)
        return [
            (lx + (t0 + sgn * h) * ux + qb * nx, ly + (t0 + sgn * h) * uy + qb * ny)
            for sgn in ((1.0, -1.0) if h > GEOMETRY_TOL else (1.0,))
        ]
    # Two lines, each shifted to the free side: where the shifted lines cross.
    (ax, ay), (bx, by) = a.anchor, b.anchor
    (u1x, u1y), (n1x, n1y) = a.along, a.normal
    (u2x, u2y), (n2x, n2y) = b.along, b.normal
    det = u1x * (-u2y) - u1y * (-u2x)
    if abs(det) <= ANGLE_TOL:
        return []
    px, py = ax + qa * n1x, ay + qa * n1y
    rx, ry = bx + qb * n2x - px, by + qb * n2y - py
    t = (rx * (-u2y) - ry * (-u2x)) / det
    return [(px + t * u1x, py + t * u1y)]


def _anchored(a: _Contact, b: _Contact) -> _Contact:
    """Which of two contacts anchors a circle touching both: an inner point contact if either is one."""
    if not a.is_line and not a.outer:
        return a
    return b


def two_contact_circles(contacts: list[_Contact], radius: float, clearance: float) -> list[Circle]:
    """Turning circles of ``radius`` (u) that touch two contacts at once
    (:class:`_Contact`: a corner or a disc from inside or outside, a grown
    edge, the floor's edge), kept where both touching points lie on the
    boundaries they belong to. These are exact, in closed form: a wide turn
    squeezed between two corners, wedged into the corner between two walls,
    or swung through a gap past one obstacle while wrapping the other, bends
    at exactly the clearance from both, where no sample of one ring lies.
    Each is anchored as :meth:`_Contact.circle` says (by the first inner
    point contact of its pair)."""
    q = np.array([c.reach(radius, clearance) for c in contacts], dtype=float)
    live = [k for k in range(len(contacts)) if q[k] > GEOMETRY_TOL]
    if len(live) < 2:
        return []
    geoms = np.array([_contact_geometry(contacts[k]) for k in live], dtype=object)
    ia, ib = STRtree(geoms).query(geoms, predicate="dwithin", distance=2.0 * float(q[live].max()))
    out = []
    for i, j in sorted(zip(ia.tolist(), ib.tolist())):
        if i >= j:
            continue
        ca, cb = contacts[live[i]], contacts[live[j]]
        if ca.obstacle == cb.obstacle and ca.obstacle >= 0 and ca.anchor == cb.anchor and not ca.is_line:
            continue  # one corner from inside and outside
        for centre in _centres_touching(ca, q[live[i]], cb, q[live[j]]):
            if ca.touches(centre) and cb.touches(centre):
                out.append(_anchored(ca, cb).circle(centre, radius, clearance))
    return out


def point_contact_circles(
    contacts: list[_Contact], points: tuple[Point, ...], radius: float, clearance: float
) -> list[Circle]:
    """Turning circles of ``radius`` (u) that pass through a route point and
    touch a contact (:class:`_Contact`), in closed form. A route that must
    turn tightly right after its start (or just before its end), within a
    turning radius of a corner or a wall, starts on such a circle: no circle
    it could join on a tangent is both legal and outside the point."""
    return [c.circle(centre, radius, clearance) for c, centre in _through_point(contacts, points, radius, clearance)]


def _through_point(
    contacts: list[_Contact], points: tuple[Point, ...], radius: float, clearance: float
) -> list[tuple[_Contact, Point]]:
    """(contact, centre) of each circle of ``radius`` (u) through one of
    ``points`` (u) that touches a contact."""
    q = np.array([c.reach(radius, clearance) for c in contacts], dtype=float)
    live = [k for k in range(len(contacts)) if q[k] > GEOMETRY_TOL]
    if not live or not points or radius <= GEOMETRY_TOL:
        return []
    geoms = np.array([_contact_geometry(contacts[k]) for k in live], dtype=object)
    ip, ij = STRtree(geoms).query(
        shapely.points(np.array(points, dtype=float)), predicate="dwithin", distance=radius + float(q[live].max())
    )
    out = []
    for pi, j in sorted(zip(ip.tolist(), ij.tolist())):
        c = contacts[live[j]]
        at = _Contact(points[pi], 0.0, 0.0, None, -1, "point")
        for centre in _centres_touching(at, radius, c, float(q[live[j]])):
            if c.touches(centre):
                out.append((c, centre))
    return out


def waypoint_contact_circles(scene: Scene, w: Point, radius: float) -> list[Circle]:
    """The turning circles of ``radius`` (u) through waypoint ``w`` (u) that
    touch a contact of the scene (:func:`scene_contacts`), as waypoint
    circles: where a waypoint sits in a bay or a passage no wider than a
    turn, the circles of a fixed ring of centre angles all cut a wall, and
    these are the ones that fit (exact, and turning with the floor)."""
    contacts = scene_contacts(scene, radius)
    return [
        Circle(centre, radius, "waypoint", -1, w)
        for _, centre in _through_point(contacts, (w,), radius, scene.clearance)
    ]


def squeezed_circles(scene: Scene, radius: float) -> list[Circle]:
    """Turning circles through gaps a hair narrower than ``2 clearance``: one
    per corner or disc wrapped through each such gap, passing both of its ends
    at half the gap, as a straight route through its middle does.

    A gap ``g`` between two corners or discs (``g`` from ``2 (clearance -
    CLEARANCE_TOL)`` to ``2 clearance``) is open to a straight route, which
    passes both ends at ``g / 2``, within what the checker allows. A turn
    that wraps one end on its own circle (the corner circle, or one of
    :func:`two_contact_circles`) passes it at the clearance and the other end
    at ``g - clearance``: it would need twice the tolerance. The circle here
    wraps end ``a`` and swings past end ``b`` with its centre on the line from
    ``b`` through ``a``, ``radius - core_a - g / 2`` (u) beyond ``a``: it
    passes both at exactly ``g / 2``, so the same test decides the curved route
    and the straight one (both open down to ``g = 2 (clearance -
    CLEARANCE_TOL)``; the circle, GEOMETRY_TOL short of that, so that
    round-off never puts its arc a hair inside the checker's limit). Kept where the touching directions lie in both ends'
    normal cones (the ends, not their edges, are the nearest points). Its
    radius is ``max(radius, core_a + clearance)``; it is anchored at its own
    centre (``"touch"``, see :meth:`_Contact.circle`). Exact, in closed form,
    and turning with the floor.
    """
    d = scene.clearance
    if d <= CLEARANCE_TOL:
        return []
    feats: list[tuple[Point, float, float, float | None, int]] = []
    for oi, ob in enumerate(scene.obstacles):
        if isinstance(ob, CircleObstacle):
            feats.append((ob.center, ob.radius, 0.0, None, oi))
        else:
            feats += [(v, 0.0, n_in, float(ccw_gap(n_in, n_out)), oi) for v, n_in, n_out in _polygon_corners(ob)]
    if len(feats) < 2:
        return []
    # Each feature finds the others no bigger than itself (every pair within
    # 2 d + core_i + core_j is found from its bigger end), so one large disc
    # does not make every corner query the whole floor.
    cores = np.array([f[1] for f in feats], dtype=float)
    pts = shapely.points(np.array([f[0] for f in feats], dtype=float))
    qa, qb = STRtree(pts).query(pts, predicate="dwithin", distance=2.0 * (d + cores))
    ia, ib = np.minimum(qa, qb), np.maximum(qa, qb)
    ia, ib = np.unique(np.stack([ia, ib], axis=1), axis=0).T.reshape(2, -1)

    def in_cone(f: tuple[Point, float, float, float | None, int], angle: float) -> bool:
        width = f[3]
        return width is None or float(ccw_gap(f[2] - ANGLE_TOL, angle)) <= width + 2 * ANGLE_TOL

    out = []
    for i, j in sorted(zip(ia.tolist(), ib.tolist())):
        if i >= j:
            continue
        fi, fj = feats[i], feats[j]
        dist = math.dist(fi[0], fj[0])
        gap = dist - fi[1] - fj[1]
        if not 2.0 * (d - CLEARANCE_TOL + GEOMETRY_TOL) <= gap < 2.0 * d or dist <= GEOMETRY_TOL:
            continue
        for a, b in ((fi, fj), (fj, fi)):
            ux, uy = (a[0][0] - b[0][0]) / dist, (a[0][1] - b[0][1]) / dist  # from b through a
            toward_b, toward_a = math.atan2(-uy, -ux), math.atan2(uy, ux)
            if not (in_cone(a, toward_b) and in_cone(b, toward_a)):
                continue
            rho = max(radius, a[1] + d)
            reach = rho - a[1] - 0.5 * gap
            centre = (a[0][0] + reach * ux, a[0][1] + reach * uy)
            out.append(Circle(centre, rho, "touch", a[4], centre, rho - d))
    return out


def build_graph(
    scene: Scene,
    radii: tuple[float, ...] | None = None,
    *,
    lazy: bool | None = None,
    points: tuple[Point, ...] = (),
    prune: bool = True,
    prune_reach: float = BLOCKER_REACH,
    merge: bool = True,
    arc_cache: dict | None = None,
) -> TangentGraph:
    """Build the tangent graph of ``scene``: corner and disc circles, their
    free arcs and the valid tangents between them.

    ``arc_cache``: the caller's cache of :func:`free_arcs` (the same answers).

    ``merge``: first replace polygons that touch or overlap by their union
    (:func:`planner.merge.merged_scene`, the same free space); the graph's
    ``scene`` is then the merged one. False plans on the obstacles as
    written (for measuring).

    ``radii`` lists the turning radii (u) offered at each corner; the default
    is the smallest allowed, ``max(clearance, min_turn_radius)``. A radius
    above the clearance sets the centre back from the corner. ``lazy`` skips
    the all-pairs tangents (default: when there are over ``LAZY_CIRCLES``).

    When ``min_turn_radius`` exceeds the clearance, each corner gets the
    circles of :func:`ring_circles` at the smallest radius (larger radii, for
    the time objective, keep one circle set back along the bisector), and
    every pair of corners and discs the circles of
    :func:`two_contact_circles`; route ``points`` (u) that the graph will be
    queried with add the circles of :func:`point_contact_circles`. Otherwise
    ``points`` changes nothing. ``prune`` and ``prune_reach`` (the latter
    lazy graphs only): see :attr:`TangentGraph.prune`.
    """
    if merge:
        scene = merged_scene(scene)
    d = scene.clearance
    base = max(d, scene.min_turn_radius)
    radii = tuple(sorted(set(radii))) if radii else (base,)
    if min(radii) < base - GEOMETRY_TOL:
        raise ValueError(f"corner radii must be >= {base:g}, got {min(radii):g}")
    # Turns wider than the clearance: each corner gets a ring of candidate
    # centres (see ring_circles). Where min_turn_radius <= clearance the
    # corner circles are centred on their vertices (the time objective's
    # larger radii set back along the bisector), as the seed results need.
    ring = scene.min_turn_radius > d + GEOMETRY_TOL
    circles: list[Circle] = []
    corners_of: dict[int, list] = {}
    for oi, ob in enumerate(scene.obstacles):
        if isinstance(ob, CircleObstacle):
            rho = max(ob.radius + d, scene.min_turn_radius)
            back = rho - ob.radius - d
            if back <= GEOMETRY_TOL:
                circles.append(Circle(ob.center, ob.radius + d, "disc", oi, ob.center, ob.radius))
            else:
                start = _disc_frame(scene, oi)
                for a in _DISC_OFFSET_DIRECTIONS:
                    c = (ob.center[0] + back * math.cos(start + a), ob.center[1] + back * math.sin(start + a))
                    circles.append(Circle(c, rho, "disc", oi, ob.center, ob.radius))
        else:
            corners = _polygon_corners(ob)
            corners_of[oi] = corners
            for vtx, n_in, n_out in corners:
                for rho in radii:
                    if ring and rho == radii[0]:
                        circles += ring_circles(vtx, n_in, n_out, rho, d, oi)
                    else:
                        circles.append(corner_circle(vtx, n_in, n_out, rho, d, oi))
    if ring:
        contacts = scene_contacts(scene, radii[0])
        circles += two_contact_circles(contacts, radii[0], d)
        circles += point_contact_circles(contacts, tuple(points), radii[0], d)
    circles += squeezed_circles(scene, radii[0])
    obs = _obstacle_index(scene)
    # The exact contact circles anchored at their own centres ("touch", see
    # _Contact.circle) do not count towards going lazy: they roughly double
    # a small floor's circles with turns wider than the clearance, and the
    # lazy search costs such a floor's tours far more than the eager pairs
    # (seed floor at clearance 5, radius 30, tour O A B C O: 5.7 s lazy,
    # 0.8 s eager, CPU).
    if lazy is None:
        lazy = sum(c.kind != "touch" for c in circles) > LAZY_CIRCLES
    free = FreeArcsTable(tuple(circles), scene, obs, corners_of, arc_cache)
    if lazy:
        e = np.empty(0)
        ei = np.empty(0, dtype=int)
        e2 = np.empty((0, 2))
        empty = TangentTable(ei, ei, e, e, e2, e2, e, e, e)
        return TangentGraph(
            scene,
            tuple(circles),
            free,
            empty,
            obs,
            corners_of,
            True,
            points=tuple(points),
            prune=prune,
            prune_reach=prune_reach,
        )
    free.prepare(range(len(circles)))
    usable = [k for k in range(len(circles)) if free[k].whole or len(free[k].lo)]
    anchors = [circles[k].anchor for k in usable]
    pairs = np.array(
        [
            (a, b)
            for ai, a in enumerate(usable)
            for bi, b in enumerate(usable[ai + 1 :], ai + 1)
            if anchors[ai] != anchors[bi]
        ],
        dtype=int,
    ).reshape(-1, 2)
    # Pruning: no tangent with an end off its circle's free arcs (no search drives one).
    tangents = tangents_between(circles, pairs, scene, obs, free if prune else None)
    return TangentGraph(scene, tuple(circles), free, tangents, obs, corners_of, points=tuple(points), prune=prune)
