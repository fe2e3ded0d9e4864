"""The robot's map of a floor that changes: what it knows plus what it sensed.

A range sensor's hits (world frame, u) are sorted into three kinds:

* hits within :data:`~planner.tolerances.SENSED_KNOWN_TOL` of a known
  obstacle's boundary are that obstacle (:func:`unexplained` says which are not);
* the others are grouped by single linkage, hits closer than a gap (u) in one
  *cluster* (:func:`cluster_indices`);
* clusters are followed from scan to scan as :class:`Track` s
  (:func:`update_tracks`): nearest centroid within a gate, velocity by least
  squares over the last second of centroids, predicted at constant velocity
  (:meth:`Track.predict`). A track slower than
  :data:`~planner.tolerances.SENSED_STATIC_SPEED` is *static*.

Static tracks join the map as obstacles the exact planner takes
(:func:`cluster_obstacle`: the convex hull of the hits and of their shadows,
:data:`~planner.tolerances.SENSED_DEPTH` behind each along its beam; a disc
when that is too thin to be a polygon); the planner grows them by the scene's
clearance as it grows the known ones. Moving tracks are not planned round:
they are waited for (the protective field, and the replanning decision's
yield in :mod:`controllers.replan`), since a plan round a walker is stale
within seconds. A static track is forgotten once the sensor sees through
where it was.

:class:`MapPlanner` plans from a pose to the goal on that map with the exact
planner (:mod:`planner.pose`), on the known obstacles near the path only, and
proves the answer is the whole map's (see its docstring).

Units: u, s, u/s, rad. Pure functions and frozen dataclasses except
:class:`MapPlanner`, which caches the known floor's obstacle index.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import NoPathError
from .geometry import Arc, Path, Point
from .merge import components
from .params import check_range
from .route import RouteParams
from .scene import CircleObstacle, Obstacle, PolygonObstacle, Scene
from .tolerances import (
    GEOMETRY_TOL,
    SENSED_CLUSTER_GAP,
    SENSED_DEPTH,
    SENSED_KNOWN_TOL,
    SENSED_POINT_RADIUS,
    SENSED_STATIC_SPEED,
    WAYPOINT_TOL,
)

__all__ = [
    "MapPlan",
    "MapPlanner",
    "SensedParams",
    "Track",
    "boundary_distances",
    "cluster_indices",
    "cluster_obstacle",
    "convex_hull",
    "inflate",
    "map_distance",
    "obstacle_distances",
    "replan_radius",
    "sample_from",
    "sensed_obstacles",
    "shadows",
    "surface_distances",
    "unexplained",
    "update_tracks",
    "visit_arc_lengths",
]


@dataclass(frozen=True, slots=True)
class SensedParams:
    """How sensor hits become the robot's map.

    Attributes
    ----------
    known_tol : u, >= 0
        A hit this close to a known obstacle's boundary is that obstacle.
    gap : u, > 0
        Hits closer than this are one cluster.
    depth : u, >= 0
        Assumed depth of a sensed obstacle behind the hits (their shadows).
    point_radius : u, > 0
        Added round a cluster too thin for a polygon (a disc).
    static_speed : u/s, > 0
        A track slower than this is static (planned round); twice as fast
        makes a static track move again.
    window : s, > 0
        Centroids this recent give a track's velocity.
    min_age : s, >= 0
        A track needs centroids this far apart before it can be static.
    gate_speed : u/s, > 0
        Fastest a tracked thing may move between two scans and stay one track.
    forget : s, >= 0
        A moving track not seen for this long is dropped.
    """

    known_tol: float = SENSED_KNOWN_TOL
    gap: float = SENSED_CLUSTER_GAP
    depth: float = SENSED_DEPTH
    point_radius: float = SENSED_POINT_RADIUS
    static_speed: float = SENSED_STATIC_SPEED
    window: float = 1.0
    min_age: float = 0.25
    gate_speed: float = 4.0
    forget: float = 0.5

    def __post_init__(self) -> None:
        o = "SensedParams"
        check_range(o, "known_tol", self.known_tol, 0.0, lo_open=False)
        check_range(o, "gap", self.gap, 0.0, lo_open=True)
        check_range(o, "depth", self.depth, 0.0, lo_open=False)
        check_range(o, "point_radius", self.point_radius, 0.0, lo_open=True)
        check_range(o, "static_speed", self.static_speed, 0.0, lo_open=True)
        check_range(o, "window", self.window, 0.0, lo_open=True)
        check_range(o, "min_age", self.min_age, 0.0, lo_open=False)
        check_range(o, "gate_speed", self.gate_speed, 0.0, lo_open=True)
        check_range(o, "forget", self.forget, 0.0, lo_open=False)


# --- distances to known obstacles ---------------------------------------------------------------


def _segment_distances(pts: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance (u) from each of ``pts`` (n, 2) to the nearest of the segments ``a[k] -> b[k]`` (m, 2)."""
    d = b - a  # (m, 2)
    dd = np.einsum("ij,ij->i", d, d)
    dd = np.where(dd > 0.0, dd, 1.0)
    rel = pts[:, None, :] - a[None, :, :]  # (n, m, 2)
    f = np.clip(np.einsum("nmj,mj->nm", rel, d) / dd, 0.0, 1.0)
    near = rel - f[:, :, None] * d[None, :, :]
    return np.sqrt(np.einsum("nmj,nmj->nm", near, near)).min(axis=1)


def _inside_polygon(pts: np.ndarray, verts: np.ndarray) -> np.ndarray:
    """Whether each point lies inside the polygon (crossing number; the boundary either way)."""
    x, y = pts[:, 0][:, None], pts[:, 1][:, None]
    x0, y0 = verts[:, 0][None, :], verts[:, 1][None, :]
    x1, y1 = np.roll(verts[:, 0], -1)[None, :], np.roll(verts[:, 1], -1)[None, :]
    straddle = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return (straddle & (x < xc)).sum(axis=1) % 2 == 1


def boundary_distances(points: np.ndarray, obstacle: Obstacle) -> np.ndarray:
    """Distance (u) from each of ``points`` ((n, 2), u) to ``obstacle``'s boundary, inside or out.

    >>> sq = PolygonObstacle("sq", ((0, 0), (2, 0), (2, 2), (0, 2)))
    >>> boundary_distances(np.array([[1.0, 1.0], [3.0, 1.0], [1.0, 0.0]]), sq).tolist()
    [1.0, 1.0, 0.0]
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if isinstance(obstacle, CircleObstacle):
        c = np.asarray(obstacle.center, dtype=float)
        return np.abs(np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1]) - obstacle.radius)
    v = np.asarray(obstacle.vertices, dtype=float)
    return _segment_distances(pts, v, np.roll(v, -1, axis=0))


def obstacle_distances(points: np.ndarray, obstacle: Obstacle) -> np.ndarray:
    """Distance (u) from each of ``points`` ((n, 2), u) to ``obstacle``: 0 inside it.

    >>> disc = CircleObstacle("d", (0.0, 0.0), 1.0)
    >>> obstacle_distances(np.array([[3.0, 0.0], [0.5, 0.0]]), disc).tolist()
    [2.0, 0.0]
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if isinstance(obstacle, CircleObstacle):
        c = np.asarray(obstacle.center, dtype=float)
        return np.maximum(np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1]) - obstacle.radius, 0.0)
    d = boundary_distances(pts, obstacle)
    return np.where(_inside_polygon(pts, np.asarray(obstacle.vertices, dtype=float)), 0.0, d)


def _near(points: np.ndarray, obstacles: Sequence[Obstacle], reach: float) -> list[Obstacle]:
    """The obstacles whose bounding box comes within ``reach`` (u) of the points' bounding box."""
    if not len(points):
        return []
    x0, y0 = points.min(axis=0) - reach
    x1, y1 = points.max(axis=0) + reach
    return [ob for ob in obstacles if ob.bbox[0] <= x1 and ob.bbox[2] >= x0 and ob.bbox[1] <= y1 and ob.bbox[3] >= y0]


def unexplained(points: np.ndarray, obstacles: Sequence[Obstacle], tol: float = SENSED_KNOWN_TOL) -> np.ndarray:
    """Which of ``points`` ((n, 2), u) no known obstacle explains: farther than
    ``tol`` (u) from every one of ``obstacles``' boundaries (bool, (n,)).

    >>> sq = PolygonObstacle("sq", ((0, 0), (2, 0), (2, 2), (0, 2)))
    >>> unexplained(np.array([[2.01, 1.0], [2.5, 1.0]]), [sq], tol=0.05).tolist()
    [False, True]
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    out = np.ones(len(pts), dtype=bool)
    for ob in _near(pts, obstacles, tol):
        out &= boundary_distances(pts, ob) > tol
    return out


def map_distance(point: Point, obstacles: Sequence[Obstacle]) -> float:
    """Least distance (u) from ``point`` (u) to any of ``obstacles`` (0 inside one; inf for none)."""
    pts = np.array([point], dtype=float)
    best = math.inf
    for ob in obstacles:
        best = min(best, float(obstacle_distances(pts, ob)[0]))
    return best


# --- clusters and their shapes -------------------------------------------------------------------


def cluster_indices(points: np.ndarray, gap: float = SENSED_CLUSTER_GAP) -> list[np.ndarray]:
    """Single-linkage clusters of ``points`` ((n, 2), u): two points closer
    than ``gap`` (u) are in one cluster, and so are chains of such pairs.
    Each cluster is its points' indices, ascending; clusters in the order of
    their first index.

    >>> [c.tolist() for c in cluster_indices(np.array([[0, 0], [1, 0], [5, 0], [2, 0]]), 1.5)]
    [[0, 1, 3], [2]]
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    n = len(pts)
    diff = pts[:, None, :] - pts[None, :, :]
    close = np.einsum("ijk,ijk->ij", diff, diff) < gap * gap
    ii, jj = np.nonzero(np.triu(close, 1))
    groups: dict[int, list[int]] = {}
    for i, label in enumerate(components(n, ii, jj)):
        groups.setdefault(label, []).append(i)
    return [np.array(g, dtype=int) for g in groups.values()]


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Vertices ((k, 2), u) of the convex hull of ``points`` ((n, 2), u),
    counter-clockwise, with no repeated or collinear vertex (Andrew's
    monotone chain); fewer than 3 rows when the points lie on a line.

    >>> convex_hull(np.array([[0, 0], [1, 0], [2, 0], [1, 1], [1, 0.5]])).tolist()
    [[0.0, 0.0], [2.0, 0.0], [1.0, 1.0]]
    """
    pts = np.unique(np.asarray(points, dtype=float).reshape(-1, 2), axis=0)  # sorted by x, then y
    if len(pts) < 3:
        return pts
    scale = float(np.abs(pts).max()) + float(np.ptp(pts, axis=0).max())
    eps = GEOMETRY_TOL * scale * scale * 1e-3

    def chain(seq: np.ndarray) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2:
                a, b = out[-2], out[-1]
                if (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) > eps:
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(pts), chain(pts[::-1])
    hull = np.array(lower[:-1] + upper[:-1])
    if len(hull) < 3:
        return np.array([pts[0], pts[-1]])
    return hull


def shadows(points: np.ndarray, origin: Point, depth: float = SENSED_DEPTH) -> np.ndarray:
    """Each hit of ``points`` ((n, 2), u) moved ``depth`` (u) farther along its
    beam from ``origin`` (u): where the unseen back of the obstacle is assumed.

    >>> shadows(np.array([[3.0, 4.0]]), (0.0, 0.0), 5.0).tolist()
    [[6.0, 8.0]]
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    rel = pts - np.asarray(origin, dtype=float)
    r = np.hypot(rel[:, 0], rel[:, 1])
    u = rel / np.where(r > 0.0, r, 1.0)[:, None]
    return pts + depth * u


def cluster_obstacle(name: str, outline: np.ndarray, point_radius: float = SENSED_POINT_RADIUS) -> Obstacle:
    """The obstacle the planner takes for the points ``outline`` ((n >= 1, 2),
    u: hits and their shadows): their convex hull, or where that has fewer
    than 3 vertices (one point, or points on a line) the disc through the two
    farthest apart, widened by ``point_radius`` (u). Every point lies in it.

    >>> cluster_obstacle("s", np.array([[0.0, 0.0], [4.0, 0.0]]), 0.5)
    CircleObstacle(name='s', center=(2.0, 0.0), radius=2.5)
    """
    hull = convex_hull(outline)
    if len(hull) >= 3:
        return PolygonObstacle(name, tuple((float(x), float(y)) for x, y in hull))
    a, b = hull[0], hull[-1]
    c = (float(0.5 * (a[0] + b[0])), float(0.5 * (a[1] + b[1])))
    return CircleObstacle(name, c, float(0.5 * math.dist(a, b)) + point_radius)


# --- tracks ---------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, eq=False)
class Track:
    """One sensed thing followed from scan to scan.

    Attributes
    ----------
    id : int, unique within a run
    t_first, t_last : s, first and latest scan it was seen in
    times : s, the scans of the recent centroids (the last ``window``)
    centroids : (x, y), u, of its hits in those scans
    outline : (k, 2) array, u: hull vertices of its hits and their shadows,
        accumulated while static; the latest scan's while it moves
    radius : u, farthest hit of the latest scan from its centroid
    velocity : (vx, vy), u/s, least squares over ``times``
    static : bool
    clouds : the hits ((m, 2) arrays, u) of the scans at ``times``
    surface_speed : u/s, how fast its surface moves (:func:`surface_speed`);
        nan until it has been seen ``min_age`` apart
    """

    id: int
    t_first: float
    t_last: float
    times: tuple[float, ...]
    centroids: tuple[Point, ...]
    outline: np.ndarray = field(repr=False)
    radius: float
    velocity: Point
    static: bool
    clouds: tuple[np.ndarray, ...] = field(default=(), repr=False)
    surface_speed: float = math.nan

    @property
    def position(self) -> Point:
        """The latest centroid (u)."""
        return self.centroids[-1]

    @property
    def speed(self) -> float:
        """|velocity| (u/s)."""
        return math.hypot(*self.velocity)

    def predict(self, dt: float) -> Point:
        """Where it is ``dt`` (s) after its latest scan, at constant velocity (u)."""
        x, y = self.position
        return (x + self.velocity[0] * dt, y + self.velocity[1] * dt)

    def obstacle(self, point_radius: float = SENSED_POINT_RADIUS) -> Obstacle:
        """Its shape for the planner (:func:`cluster_obstacle`), named by its id and place."""
        cx, cy = self.outline.mean(axis=0)
        return cluster_obstacle(f"sensed {self.id} near ({cx:.1f}, {cy:.1f})", self.outline, point_radius)


def _velocity(times: Sequence[float], centroids: Sequence[Point]) -> Point:
    """Least-squares velocity (u/s) of ``centroids`` (u) at ``times`` (s); 0 for fewer than two."""
    if len(times) < 2:
        return (0.0, 0.0)
    t = np.asarray(times) - times[-1]
    c = np.asarray(centroids)
    tc = t - t.mean()
    den = float(tc @ tc)
    if den <= 0.0:
        return (0.0, 0.0)
    return (float(tc @ (c[:, 0] - c[:, 0].mean()) / den), float(tc @ (c[:, 1] - c[:, 1].mean()) / den))


def surface_distances(new: np.ndarray, old: np.ndarray, gap: float) -> np.ndarray:
    """Distance (u) from each of the hits ``new`` ((n, 2), u) to the surface
    the hits ``old`` ((m, 2), u) sampled: the segments from each old hit to
    its two nearest (the samples beside it on the surface) when closer than
    ``gap`` (u), and the old hits themselves; only for the new hits within
    ``gap`` of an old one (where both saw the same surface), the others are
    left out.

    A static surface seen again, from anywhere, is at distance ~0 (exactly 0
    on a flat face); one that moved by ``d`` along its normal, at ``d``.

    >>> old = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    >>> surface_distances(np.array([[0.5, 0.0], [1.5, 0.2], [9.0, 0.0]]), old, 1.5).round(12).tolist()
    [0.0, 0.2]
    """
    new = np.asarray(new, dtype=float).reshape(-1, 2)
    old = np.asarray(old, dtype=float).reshape(-1, 2)
    if not len(new) or not len(old):
        return np.empty(0)
    diff = new[:, None, :] - old[None, :, :]
    near = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff)).min(axis=1)
    keep = near <= gap
    if not keep.any():
        return np.empty(0)
    pair = old[:, None, :] - old[None, :, :]
    d2 = np.einsum("ijk,ijk->ij", pair, pair)
    np.fill_diagonal(d2, np.inf)
    k = min(2, len(old) - 1)
    ii = np.repeat(np.arange(len(old)), k)
    jj = np.argsort(d2, axis=1)[:, :k].reshape(-1) if k > 0 else np.empty(0, dtype=int)
    linked = d2[ii, jj] < gap * gap if k > 0 else np.zeros(0, dtype=bool)
    ii, jj = ii[linked], jj[linked]
    d = near[keep]
    if len(ii):
        d = np.minimum(d, _segment_distances(new[keep], old[ii], old[jj]))
    return d


def _seen_through(outline: np.ndarray, origin: Point, heading: float, ranges: np.ndarray, params: SensedParams) -> bool:
    """Whether the scan (beams from ``origin``, the first along ``heading``, measured
    ``ranges``) sees past most of ``outline``'s points within its reach."""
    n = len(ranges)
    rel = outline - np.asarray(origin, dtype=float)
    dist = np.hypot(rel[:, 0], rel[:, 1])
    finite = ranges[np.isfinite(ranges)]
    reach = float(finite.max()) if finite.size else math.inf
    bearing = np.arctan2(rel[:, 1], rel[:, 0]) - heading
    k = np.mod(np.round(bearing / (2.0 * math.pi / n)).astype(int), n)
    measured = np.where(np.isfinite(ranges[k]), ranges[k], math.inf)
    seen = dist < reach
    if not seen.any():
        return False
    through = measured[seen] > dist[seen] + params.gap
    return bool(through.mean() > 0.5)


def update_tracks(
    tracks: Sequence[Track],
    points: np.ndarray,
    t: float,
    origin: Point,
    heading: float,
    ranges: np.ndarray,
    params: SensedParams = SensedParams(),
    next_id: int = 0,
) -> tuple[tuple[Track, ...], int]:
    """The tracks after a scan at ``t`` (s) from ``origin`` (u), the robot heading
    ``heading`` (rad), whose unexplained hits are ``points`` ((n, 2), u) and
    whose beams measured ``ranges`` ((beams,), u, inf for no hit; the first
    beam along the heading, evenly over 360 degrees).

    Clusters (:func:`cluster_indices`) are matched to tracks greedily, nearest
    first, within a gate of both radii plus the gap plus ``gate_speed`` times
    the time since the track was seen; an unmatched cluster starts a track
    numbered from ``next_id``. An unmatched moving track is dropped after
    ``forget`` s; an unmatched static one when the scan sees through it.
    Returns the tracks (by id) and the next free id.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    # Hits on (or within half a gap of) a static track's outline are that track's.
    claimed: dict[int, np.ndarray] = {}
    for i, tr in enumerate(tracks):
        if tr.static and len(pts):
            on = obstacle_distances(pts, cluster_obstacle("", tr.outline, params.point_radius)) <= 0.5 * params.gap
            if on.any():
                claimed[i], pts = pts[on], pts[~on]
    groups = [pts[g] for g in cluster_indices(pts, params.gap)] if len(pts) else []
    cents = [g.mean(axis=0) for g in groups]
    radii = [float(np.hypot(*(g - c).T).max()) for g, c in zip(groups, cents)]
    pairs = []
    for i, tr in enumerate(tracks):
        dt = max(t - tr.t_last, 0.0)
        px, py = tr.predict(dt)
        for j, c in enumerate(cents):
            d = math.hypot(c[0] - px, c[1] - py)
            if d <= tr.radius + radii[j] + params.gap + params.gate_speed * dt:
                pairs.append((d, i, j))
    pairs.sort()
    match: dict[int, int] = {}
    used: set[int] = set()
    for _, i, j in pairs:
        if i not in match and j not in used:
            match[i] = j
            used.add(j)
    out: list[Track] = []
    for i, tr in enumerate(tracks):
        if i not in match and i not in claimed:
            if tr.static:
                if not _seen_through(tr.outline, origin, heading, np.asarray(ranges, dtype=float), params):
                    out.append(tr)
            elif t - tr.t_last <= params.forget:
                out.append(tr)
            continue
        parts = ([claimed[i]] if i in claimed else []) + ([groups[match[i]]] if i in match else [])
        g = np.vstack(parts)
        mid = g.mean(axis=0)
        c = (float(mid[0]), float(mid[1]))
        radius = float(np.hypot(*(g - mid).T).max())
        keep = [k for k, tk in enumerate(tr.times) if t - tk <= params.window]
        times = tuple(tr.times[k] for k in keep) + (float(t),)
        centroids = tuple(tr.centroids[k] for k in keep) + (c,)
        clouds = tuple(tr.clouds[k] for k in keep if k < len(tr.clouds)) + (g,)
        vel = _velocity(times, centroids)
        surface = tr.surface_speed
        if len(clouds) == len(times) and times[-1] - times[0] >= params.min_age:
            moved = surface_distances(g, clouds[0], params.gap)
            if moved.size:
                surface = float(np.median(moved)) / (times[-1] - times[0])
        if math.isnan(surface):
            static = False
        elif tr.static:
            static = surface < 2.0 * params.static_speed
        else:
            static = surface < params.static_speed
        if static:
            vel = (0.0, 0.0)
        new_outline = np.vstack([g, shadows(g, origin, params.depth)])
        outline = (
            convex_hull(np.vstack([tr.outline, new_outline])) if static and tr.static else convex_hull(new_outline)
        )
        out.append(Track(tr.id, tr.t_first, float(t), times, centroids, outline, radius, vel, static, clouds, surface))
    for j, g in enumerate(groups):
        if j in used:
            continue
        c = (float(cents[j][0]), float(cents[j][1]))
        outline = convex_hull(np.vstack([g, shadows(g, origin, params.depth)]))
        out.append(Track(next_id, float(t), float(t), (float(t),), (c,), outline, radii[j], (0.0, 0.0), False, (g,)))
        next_id += 1
    out.sort(key=lambda tr: tr.id)
    return tuple(out), next_id


def _octagon() -> np.ndarray:
    """The octagon whose inscribed circle is the unit circle: vertices at 1 / cos(pi / 8)."""
    k = np.arange(8) * (math.pi / 4)
    return np.column_stack([np.cos(k), np.sin(k)]) / math.cos(math.pi / 8)


def inflate(obstacle: Obstacle, margin: float) -> Obstacle:
    """``obstacle`` grown so that it holds every point within ``margin`` (u) of
    it: a disc's radius plus ``margin``; a polygon's convex hull with every
    vertex widened to an octagon whose inscribed circle has radius ``margin``
    (that hull holds the polygon's hull grown by ``margin``, and at most
    ``margin (1 / cos(pi / 8) - 1)``, 8 %, more). Same name.

    >>> inflate(CircleObstacle("d", (0.0, 0.0), 1.0), 0.5).radius
    1.5
    """
    if margin <= 0.0:
        return obstacle
    if isinstance(obstacle, CircleObstacle):
        return CircleObstacle(obstacle.name, obstacle.center, obstacle.radius + margin)
    v = np.asarray(obstacle.vertices, dtype=float)
    hull = convex_hull((v[:, None, :] + margin * _octagon()[None, :, :]).reshape(-1, 2))
    return PolygonObstacle(obstacle.name, tuple((float(x), float(y)) for x, y in hull))


def sensed_obstacles(
    tracks: Sequence[Track], params: SensedParams = SensedParams(), margin: float = 0.0
) -> tuple[Obstacle, ...]:
    """The static tracks' obstacles (:meth:`Track.obstacle`), by track id, each
    :func:`inflate` d by ``margin`` (u): what the map adds to the known floor."""
    return tuple(inflate(tr.obstacle(params.point_radius), margin) for tr in tracks if tr.static)


# --- planning on the map ----------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class MapPlan:
    """What :meth:`MapPlanner.plan` found.

    Attributes
    ----------
    path : the path, or None when none exists on the map
    error : the planner's one line when there is none ("" otherwise)
    known_used : known obstacles planned on (of the floor's)
    rounds : plans made before the answer was proved the whole map's
    """

    path: Path | None
    error: str
    known_used: int
    rounds: int


def sample_from(path: Path, s_from: float = 0.0, step: float = 1.0) -> np.ndarray:
    """Points ((n, 2), u) of ``path`` from arc length ``s_from`` (u) to its end,
    at most ``step`` (u) apart along it, each segment's ends included; in
    closed form per segment (lines: linear; arcs: their angles).

    >>> from arcpath.planner.geometry import Line
    >>> sample_from(Path((Line((0.0, 0.0), (4.0, 0.0)),)), 1.0, 1.5).tolist()
    [[1.0, 0.0], [2.5, 0.0], [4.0, 0.0]]
    """
    out = []
    for seg, start in zip(path.segments, path.segment_starts):
        a, b = max(s_from - start, 0.0), seg.length
        if b <= a:
            continue
        n = max(math.ceil((b - a) / step), 1)
        t = np.linspace(a, b, n + 1)
        if isinstance(seg, Arc):
            sign = 1.0 if seg.sweep >= 0 else -1.0
            ang = seg.start_angle + sign * t / seg.radius
            out.append(
                np.column_stack([seg.center[0] + seg.radius * np.cos(ang), seg.center[1] + seg.radius * np.sin(ang)])
            )
        else:
            f = t / seg.length
            (x0, y0), (x1, y1) = seg.start, seg.end
            out.append(np.column_stack([x0 + f * (x1 - x0), y0 + f * (y1 - y0)]))
    return np.vstack(out) if out else np.empty((0, 2))


def visit_arc_lengths(path: Path, points: Sequence[Point], tol: float = WAYPOINT_TOL) -> tuple[float | None, ...]:
    """The arc length (u) at which ``path`` first passes within ``tol`` (u) of
    each of ``points`` in order, each at or after the previous one's visit
    (None for a point it does not pass there; the next is looked for after
    the last visit found); in closed form per segment, as the checker tests
    waypoints (:func:`planner.checker.check_path`, kind ``waypoint``).

    >>> from arcpath.planner.geometry import Line
    >>> p = Path((Line((0.0, 0.0), (4.0, 0.0)), Line((4.0, 0.0), (4.0, 3.0))))
    >>> visit_arc_lengths(p, [(4.0, 1.0), (2.0, 0.0)], 0.0)
    (5.0, None)
    """
    from .checker import first_visits

    return first_visits(path, points, tol)


def replan_radius(scene: Scene) -> float:
    """The tightest turn (u) a replanned path takes: ``min_turn_radius``, or
    where the speed law allows only half its straight speed there, the radius
    at which it does, ``sqrt(turn_a / turn_b)`` (``v(rho) = v0 / (1 + exp(a -
    b rho^2))``). A shortest path on tighter turns can be one the robot only
    crawls along (0.003 u/s at radius 5 on the seed law).

    >>> replan_radius(Scene("s", (0, 0, 10, 10), 1.0, 5.0))
    10.0
    """
    law = scene.speed
    return max(scene.min_turn_radius, math.sqrt(law.turn_a / law.turn_b))


#: Most entries :attr:`MapPlanner.arc_cache` holds before it starts again.
ARC_CACHE_SIZE = 50_000


class MapPlanner:
    """Plans from a pose to a goal on the robot's map: ``scene``'s known
    obstacles plus sensed ones, with the exact planner and the scene's
    clearance, turn radius and speed law.

    **Only the known obstacles near the answer.** A plan is made on the
    sensed obstacles and the known ones whose bounding boxes come within
    ``reach`` (u: the clearance plus two turning diameters) of the robot,
    of the waypoints, of the goal and of the sensed obstacles, or within
    ``driving_reach`` (u: the clearance plus 1.5 turning radii) of the
    path it was driving. Dropping obstacles only
    removes constraints, so that plan is at least as good as the map's best
    (and when it finds none, the map has none). When every known obstacle
    whose bounding box comes within the clearance (plus 1 u) of the found
    path is among those planned on, the path keeps the clearance from every
    obstacle of the map, so it *is* the map's best; otherwise those obstacles
    (and those within ``driving_reach`` of the found path) are added and it
    plans again. Once that is ``whole_share`` (a half) of the known
    obstacles or more, it plans on all of them, once. The answer is the one planning on the
    whole map would give, at the cost of a small scene.
    """

    def __init__(
        self,
        scene: Scene,
        objective: str = "length",
        params: RouteParams | None = None,
        min_turn_radius: float | None = None,
    ) -> None:
        radius = scene.min_turn_radius if min_turn_radius is None else max(min_turn_radius, scene.min_turn_radius)
        self.scene = scene.with_changes(movers=(), appearing=(), sensor=None, points=(), min_turn_radius=radius)
        self.objective = objective
        self.params = params
        self.known = tuple(scene.obstacles)
        boxes = np.array([ob.bbox for ob in self.known], dtype=float).reshape(-1, 4)
        self._boxes = boxes
        self.reach = scene.clearance + 4.0 * radius
        # Obstacles off the driven path, left out, open shortcuts the first plan
        # takes and the next must close. 1000-obstacle floors (seeds 0, 1), O -> Z,
        # 8 replans each, best of 2, same run: the driven path's obstacles within
        # the clearance plus 1 u: 1857 / 1420 ms in all; plus 1.5 turning radii:
        # 1428 / 1357 ms; plus 3: 1997 / 1692 ms.
        self.driving_reach = scene.clearance + 1.5 * radius
        self.proof_reach = scene.clearance + 1.0
        # Planning on this share of the known obstacles or more, plan on them all
        # (one round; the seed floor's tour O -> A -> B -> C -> O: p99 430 ms in
        # rounds on 8 of 12, 300 ms on all 12 in one).
        self.whole_share = 0.5
        # The free arcs of the circles the scenes planned on share (most of the
        # known floor's, away from what was sensed): the same answers, worked
        # out once (planner.graph.free_arcs). Cleared past ARC_CACHE_SIZE entries.
        self.arc_cache: dict | None = {}  # None: none kept
        # What the planner imports on first use (the refinement's optimiser, the
        # no-path diagnosis: 0.3 s on the seed floor) is loaded here, before the
        # robot moves, not in its first replan.
        import scipy.optimize  # noqa: F401
        import threadpoolctl  # noqa: F401

        from . import diagnose, plan  # noqa: F401

    def _box_hits(self, x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray) -> set[int]:
        """Known obstacles whose boxes overlap any of the windows ``[x0, x1] x [y0, y1]`` (u)."""
        b = self._boxes
        if not len(b) or not len(x0):
            return set()
        hit = (
            (b[:, None, 0] <= x1[None, :])
            & (b[:, None, 2] >= x0[None, :])
            & (b[:, None, 1] <= y1[None, :])
            & (b[:, None, 3] >= y0[None, :])
        ).any(axis=1)
        return set(np.flatnonzero(hit).tolist())

    def near_path(self, path: Path, reach: float, s_from: float = 0.0, step: float = 1.0) -> set[int]:
        """Indices of known obstacles whose bounding box comes within ``reach``
        (u) of ``path`` from arc length ``s_from`` (u) on: windows round runs
        of points sampled at most ``step`` (u) apart along it (:func:`sample_from`),
        widened by ``step`` (an arc's bulge between samples is far less)."""
        pts = sample_from(path, s_from, step)
        if len(pts) < 2:
            return set()
        chunk = 16
        starts = np.arange(0, len(pts) - 1, chunk)
        lo = np.array([pts[k : k + chunk + 1].min(axis=0) for k in starts]) - reach - step
        hi = np.array([pts[k : k + chunk + 1].max(axis=0) for k in starts]) + reach + step
        return self._box_hits(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1])

    def near_point(self, p: Point, reach: float) -> set[int]:
        """Indices of known obstacles whose bounding box comes within ``reach`` (u) of ``p``."""
        return self._box_hits(
            np.array([p[0] - reach]), np.array([p[1] - reach]), np.array([p[0] + reach]), np.array([p[1] + reach])
        )

    def map_scene(self, sensed: Sequence[Obstacle], known: Iterable[int] | None = None) -> Scene:
        """The map as a scene: the known obstacles (all, or those of indices
        ``known``) and then ``sensed``; no movers, appearing obstacles or sensor."""
        kept = self.known if known is None else tuple(self.known[k] for k in sorted(known))
        return self.scene.with_changes(obstacles=kept + tuple(sensed))

    def start_clearance(self, p: Point, sensed: Sequence[Obstacle]) -> float:
        """Least distance (u) from ``p`` to the map's obstacles near it (inf beyond ``reach``)."""
        near = [self.known[k] for k in sorted(self.near_point(p, self.reach))]
        return map_distance(p, near + list(sensed))

    def plan(
        self,
        start: Point,
        heading: float,
        goal: Point,
        sensed: Sequence[Obstacle] = (),
        driving: Path | None = None,
        s_from: float = 0.0,
        via: Sequence[Point] = (),
    ) -> MapPlan:
        """The best path from ``start`` (u) leaving along ``heading`` (rad)
        through the waypoints ``via`` (u) in order to ``goal`` (u) on the map
        with ``sensed`` added; ``driving`` (and the arc length ``s_from``
        reached on it, u) seeds the obstacles planned on."""
        from .plan import Planner

        route = [start, *via, goal]
        subset: set[int] = set()
        for p in route:
            subset |= self.near_point(p, self.reach)
        for ob in sensed:  # what the new path may turn round to pass them
            x0, y0, x1, y1 = ob.bbox
            subset |= self._box_hits(
                np.array([x0 - self.reach]),
                np.array([y0 - self.reach]),
                np.array([x1 + self.reach]),
                np.array([y1 + self.reach]),
            )
        if driving is not None:  # the obstacles the path it was driving passes
            subset |= self.near_path(driving, self.driving_reach, s_from)
        rounds = 0
        while True:
            rounds += 1
            if len(subset) >= self.whole_share * len(self.known):  # one plan on all beats rounds on most
                subset = set(range(len(self.known)))
            scene = self.map_scene(sensed, subset)
            if self.arc_cache is not None and len(self.arc_cache) > ARC_CACHE_SIZE:
                self.arc_cache.clear()
            try:
                result = Planner(scene, self.params, arc_cache=self.arc_cache).plan(
                    route, objective=self.objective, start_heading=heading, check=False
                )
            except NoPathError as err:
                return MapPlan(None, str(err), len(subset), rounds)
            extra = self.near_path(result.path, self.proof_reach) - subset
            if not extra:
                return MapPlan(result.path, "", len(subset), rounds)
            # those it met and, as for the driven path, those round it (fewer rounds)
            subset |= extra | self.near_path(result.path, self.driving_reach)
