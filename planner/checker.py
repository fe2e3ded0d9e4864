"""Independent path checker: does a line–arc path obey the scene's rules?

This module deliberately shares no code with the planner's search or tangent
construction, and does not trust :mod:`planner.geometry` beyond its field
layout: every point, heading, length and distance below is recomputed from
the raw segment fields (``Line.start/end``, ``Arc.center/radius/
start_angle/sweep``). A bug in the planner or in ``Path.point_at`` therefore
cannot hide a bad path.

Units: lengths in scene units (u), angles in radians.

Checks (each failure is one :class:`Finding`):

``empty``        the path has no segments.
``nonfinite``    a NaN/inf in a segment or route point (other checks are skipped).
``join``         end of segment i and start of segment i+1 differ by > JOIN_TOL.
``heading``      headings differ at a joint by > HEADING_TOL (only when the
                 minimum turn radius is > 0; segments shorter than JOIN_TOL
                 have no heading and are skipped, their neighbours compared).
``radius``       an arc radius <= 0 or < min_turn_radius - GEOMETRY_TOL.
``arc_endpoint`` an arc sweep with |sweep| > 2 pi + ANGLE_TOL.
``clearance``    a segment comes closer than clearance - CLEARANCE_TOL to an
                 obstacle (exact: shapely for line/polygon, closed forms for
                 everything involving a circle or an arc); at a clearance
                 within CLEARANCE_TOL of 0, where every touching segment is at
                 distance 0, a segment that enters an obstacle (by more than
                 CLEARANCE_TOL - clearance).
``bounds``       a segment leaves ``scene.bounds`` by more than GEOMETRY_TOL.
``waypoint``     a route point is not passed within WAYPOINT_TOL, in order.
``start_heading`` (only when a start heading is given and the minimum turn
                 radius is > 0) the direction of travel where the path starts
                 (its first segment longer than JOIN_TOL) differs from it by
                 more than HEADING_TOL.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon, box
from shapely.geometry import Point as ShapelyPoint
from shapely.strtree import STRtree

from .geometry import Arc, Line, Path, Point
from .scene import CircleObstacle, PolygonObstacle, Scene
from .tolerances import (
    ANGLE_TOL,
    CLEARANCE_TOL,
    GEOMETRY_TOL,
    HEADING_TOL,
    JOIN_TOL,
    WAYPOINT_TOL,
)

__all__ = [
    "KINDS",
    "CheckReport",
    "CheckTolerances",
    "Finding",
    "check_path",
    "first_visits",
    "format_report",
    "sampled_min_clearance",
]

_TWO_PI = 2.0 * math.pi

#: Finding kinds, in the order the checks run.
KINDS = (
    "empty",
    "nonfinite",
    "join",
    "heading",
    "radius",
    "arc_endpoint",
    "clearance",
    "bounds",
    "waypoint",
    "start_heading",
)


@dataclass(frozen=True, slots=True)
class Finding:
    """One rule a path breaks.

    Attributes
    ----------
    kind : str
        One of ``"empty", "nonfinite", "join", "heading", "radius",
        "arc_endpoint", "clearance", "bounds", "waypoint", "start_heading"``.
    segment : int or None
        Index of the offending segment (for a joint: the second segment).
    position : (x, y) or None, u
        Where it happens.
    value : float
        The measured quantity (gap u, angle rad, radius u, distance u ...).
    limit : float
        The value it had to meet.
    message : str
        One human-readable line.
    """

    kind: str
    segment: int | None
    position: tuple[float, float] | None
    value: float
    limit: float
    message: str


@dataclass(frozen=True, slots=True)
class CheckReport:
    """What :func:`check_path` found.

    Attributes
    ----------
    findings : tuple of Finding
    min_clearance : u
        Least distance from the path to any obstacle; ``inf`` without
        obstacles, ``nan`` when the path is empty or not finite.
    min_clearance_obstacle : str or None
        Name of the obstacle at ``min_clearance``.
    length : u
        Path length, recomputed from the segment fields.
    """

    findings: tuple[Finding, ...]
    min_clearance: float
    min_clearance_obstacle: str | None
    length: float

    @property
    def ok(self) -> bool:
        """True when there are no findings."""
        return not self.findings

    def kinds(self) -> set[str]:
        """The set of finding kinds present."""
        return {f.kind for f in self.findings}


@dataclass(frozen=True, slots=True)
class CheckTolerances:
    """Tolerances the checker applies (u, rad); defaults from :mod:`planner.tolerances`."""

    join: float = JOIN_TOL
    heading: float = HEADING_TOL
    geometry: float = GEOMETRY_TOL
    angle: float = ANGLE_TOL
    clearance: float = CLEARANCE_TOL
    waypoint: float = WAYPOINT_TOL

    def __post_init__(self) -> None:
        for name in ("join", "heading", "geometry", "angle", "clearance", "waypoint"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"tolerance {name} must be finite and >= 0, got {value}")


# --------------------------------------------------------------------------
# Raw segment geometry, recomputed from the fields.


@dataclass(frozen=True, slots=True)
class _Seg:
    """A segment in the checker's own normalised form.

    Lines: ``p0, p1``. Arcs: ``c, r >= 0, a0, sweep`` (a negative stored
    radius traces the circle of ``|r|`` shifted by pi and is normalised so).
    """

    is_arc: bool
    p0: Point
    p1: Point
    length: float
    c: Point = (0.0, 0.0)
    r: float = 0.0
    a0: float = 0.0
    sweep: float = 0.0

    @property
    def name(self) -> str:
        return "arc" if self.is_arc else "line"


def _to_seg(seg) -> _Seg:
    if isinstance(seg, Line):
        p0 = (float(seg.start[0]), float(seg.start[1]))
        p1 = (float(seg.end[0]), float(seg.end[1]))
        return _Seg(False, p0, p1, math.hypot(p1[0] - p0[0], p1[1] - p0[1]))
    if isinstance(seg, Arc):
        c = (float(seg.center[0]), float(seg.center[1]))
        r = float(seg.radius)
        a0 = float(seg.start_angle)
        sweep = float(seg.sweep)
        if r < 0.0:
            r, a0 = -r, a0 + math.pi
        a1 = a0 + sweep
        p0 = (c[0] + r * math.cos(a0), c[1] + r * math.sin(a0))
        p1 = (c[0] + r * math.cos(a1), c[1] + r * math.sin(a1))
        return _Seg(True, p0, p1, r * abs(sweep), c, r, a0, sweep)
    raise TypeError(f"path segment must be Line or Arc, got {type(seg).__name__}")


def _raw_fields(seg) -> tuple[float, ...]:
    if isinstance(seg, Line):
        return (*seg.start, *seg.end)
    if isinstance(seg, Arc):
        return (*seg.center, seg.radius, seg.start_angle, seg.sweep)
    raise TypeError(f"path segment must be Line or Arc, got {type(seg).__name__}")


def _in_sweep(angle: float, a0: float, sweep: float) -> bool:
    """Is the polar ``angle`` within the arc from ``a0`` sweeping ``sweep``?"""
    if abs(sweep) >= _TWO_PI:
        return True
    if sweep >= 0.0:
        return (angle - a0) % _TWO_PI <= sweep
    return (a0 - angle) % _TWO_PI <= -sweep


def _on_circle(s: _Seg, angle: float) -> Point:
    return (s.c[0] + s.r * math.cos(angle), s.c[1] + s.r * math.sin(angle))


def _point_segment(p: Point, a: Point, b: Point) -> tuple[float, Point]:
    """Distance (u) from ``p`` to segment ``ab`` and the nearest point on it."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    den = dx * dx + dy * dy
    if den == 0.0:
        q = a
    else:
        t = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / den
        t = min(max(t, 0.0), 1.0)
        q = (a[0] + t * dx, a[1] + t * dy)
    return math.hypot(p[0] - q[0], p[1] - q[1]), q


def _point_arc(p: Point, s: _Seg) -> tuple[float, Point]:
    """Distance (u) from ``p`` to the arc ``s`` and the nearest arc point."""
    best = min(
        (math.hypot(p[0] - s.p0[0], p[1] - s.p0[1]), s.p0),
        (math.hypot(p[0] - s.p1[0], p[1] - s.p1[1]), s.p1),
    )
    vx, vy = p[0] - s.c[0], p[1] - s.c[1]
    rho = math.hypot(vx, vy)
    if rho == 0.0:
        return min(best, (s.r, s.p0))
    ang = math.atan2(vy, vx)
    if _in_sweep(ang, s.a0, s.sweep):
        best = min(best, (abs(rho - s.r), _on_circle(s, ang)))
    return best


def _arc_segment(s: _Seg, a: Point, b: Point) -> tuple[float, Point]:
    """Exact distance (u) between arc ``s`` and segment ``ab``, and the arc point.

    The minimum of a distance between an arc and a segment is attained at an
    arc end, a segment end, an interior pair joined by a common normal (the
    normal through the arc centre, i.e. the foot of the centre on the
    segment), or a crossing (distance 0).
    """
    cands = []
    for q in (s.p0, s.p1):
        cands.append((_point_segment(q, a, b)[0], q))
    for q in (a, b):
        cands.append(_point_arc(q, s))
    dx, dy = b[0] - a[0], b[1] - a[1]
    den = dx * dx + dy * dy
    if den > 0.0:
        fx, fy = a[0] - s.c[0], a[1] - s.c[1]
        t = -(fx * dx + fy * dy) / den
        if 0.0 < t < 1.0:
            foot = (a[0] + t * dx, a[1] + t * dy)
            vx, vy = foot[0] - s.c[0], foot[1] - s.c[1]
            rho = math.hypot(vx, vy)
            if rho > 0.0:
                ang = math.atan2(vy, vx)
                if _in_sweep(ang, s.a0, s.sweep):
                    cands.append((abs(rho - s.r), _on_circle(s, ang)))
        # Crossings of the full circle with the segment: |f + t d|^2 = r^2.
        qa = den
        qb = 2.0 * (fx * dx + fy * dy)
        qc = fx * fx + fy * fy - s.r * s.r
        disc = qb * qb - 4.0 * qa * qc
        if disc >= 0.0:
            root = math.sqrt(disc)
            for t in ((-qb - root) / (2.0 * qa), (-qb + root) / (2.0 * qa)):
                if 0.0 <= t <= 1.0:
                    x = (a[0] + t * dx, a[1] + t * dy)
                    ang = math.atan2(x[1] - s.c[1], x[0] - s.c[0])
                    if _in_sweep(ang, s.a0, s.sweep):
                        # The crossing point is exact only up to round-off:
                        # report its true distance to the arc's circle.
                        rho = math.hypot(x[0] - s.c[0], x[1] - s.c[1])
                        cands.append((abs(rho - s.r), _on_circle(s, ang)))
    return min(cands, key=lambda c: c[0])


def _arc_extreme_points(s: _Seg) -> list[Point]:
    """Arc ends plus the axis-extreme points inside the sweep."""
    pts = [s.p0, s.p1]
    for k in range(4):
        ang = k * math.pi / 2.0
        if _in_sweep(ang, s.a0, s.sweep):
            pts.append(_on_circle(s, ang))
    return pts


def _seg_points_for_bounds(s: _Seg) -> list[Point]:
    return _arc_extreme_points(s) if s.is_arc else [s.p0, s.p1]


# --------------------------------------------------------------------------
# Obstacles


@dataclass(frozen=True, slots=True)
class _Obs:
    name: str
    circle: tuple[Point, float] | None  # (centre, radius) for discs
    polygon: Polygon | None
    edges: tuple[tuple[Point, Point], ...]


def _to_obs(ob) -> _Obs:
    if isinstance(ob, CircleObstacle):
        c = (float(ob.center[0]), float(ob.center[1]))
        return _Obs(ob.name, (c, float(ob.radius)), None, ())
    if isinstance(ob, PolygonObstacle):
        v = tuple((float(x), float(y)) for x, y in ob.vertices)
        edges = tuple((v[i], v[(i + 1) % len(v)]) for i in range(len(v)))
        return _Obs(ob.name, None, Polygon(v), edges)
    raise TypeError(f"obstacle must be PolygonObstacle or CircleObstacle, got {type(ob).__name__}")


def _prune_geometry(o: _Obs):
    """A geometry containing the obstacle, for the STRtree only."""
    if o.circle is not None:
        (cx, cy), r = o.circle
        return box(cx - r, cy - r, cx + r, cy + r)
    return o.polygon


def _seg_bbox(s: _Seg) -> tuple[float, float, float, float]:
    """(xmin, ymin, xmax, ymax) of the segment (u), exact for arcs too."""
    pts = _seg_points_for_bounds(s)
    xs = [p[0] for p in pts]
    ys = [p[1] for p in pts]
    return (min(xs), min(ys), max(xs), max(ys))


def _seg_obstacle_distance(s: _Seg, o: _Obs) -> tuple[float, Point]:
    """Exact distance (u) from segment to obstacle (0 if they overlap), and the path point."""
    if o.circle is not None:
        c, radius = o.circle
        if s.is_arc:
            d, q = _point_arc(c, s)
        else:
            d, q = _point_segment(c, s.p0, s.p1)
        return max(d - radius, 0.0), q
    assert o.polygon is not None, "a non-disc _Obs always has a polygon (_to_obs)"
    if not s.is_arc:
        geom = ShapelyPoint(s.p0) if s.length == 0.0 else LineString([s.p0, s.p1])
        line = shapely.shortest_line(geom, o.polygon)
        q = line.coords[0]
        return float(shapely.distance(geom, o.polygon)), (float(q[0]), float(q[1]))
    if o.polygon.covers(ShapelyPoint(s.p0)):
        return 0.0, s.p0
    return min((_arc_segment(s, a, b) for a, b in o.edges), key=lambda c: c[0])


def _circle_crossings(s: _Seg, a: Point, b: Point) -> list[float]:
    """Polar angles (about the arc's centre) where its full circle meets segment ``ab``."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    fx, fy = a[0] - s.c[0], a[1] - s.c[1]
    qa = dx * dx + dy * dy
    if qa == 0.0:
        return []
    qb = 2.0 * (fx * dx + fy * dy)
    qc = fx * fx + fy * fy - s.r * s.r
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        return []
    root = math.sqrt(disc)
    return [
        math.atan2(fy + t * dy, fx + t * dx)
        for t in ((-qb - root) / (2.0 * qa), (-qb + root) / (2.0 * qa))
        if 0.0 <= t <= 1.0
    ]


def _arc_point_inside(s: _Seg, region) -> Point | None:
    """A point of arc ``s`` strictly inside the polygonal ``region``, or None.

    Between two consecutive places where the arc meets the region's boundary
    it is wholly inside or wholly outside, so the middle of each such piece
    decides it.
    """
    total = abs(s.sweep)
    sign = 1.0 if s.sweep >= 0.0 else -1.0
    cuts = [0.0, total]
    for part in shapely.get_parts(region):
        for ring in (part.exterior, *part.interiors):
            xy = list(ring.coords)
            for a, b in itertools.pairwise(xy):
                for ang in _circle_crossings(s, a, b):
                    u = (sign * (ang - s.a0)) % _TWO_PI
                    if u <= total:
                        cuts.append(u)
    cuts.sort()
    for u0, u1 in itertools.pairwise(cuts):
        if u1 > u0:
            q = _on_circle(s, s.a0 + sign * 0.5 * (u0 + u1))
            if region.contains(ShapelyPoint(q)):
                return q
    return None


def _enters(s: _Seg, o: _Obs, depth: float) -> Point | None:
    """A point where segment ``s`` is more than ``depth`` (u, >= 0) inside
    obstacle ``o``, or None: exact for discs, for polygons against the
    polygon shrunk by ``depth`` (its interior when ``depth`` is 0)."""
    if o.circle is not None:
        c, radius = o.circle
        d, q = _point_arc(c, s) if s.is_arc else _point_segment(c, s.p0, s.p1)
        return q if d < radius - depth else None
    assert o.polygon is not None, "a non-disc _Obs always has a polygon (_to_obs)"
    core = o.polygon.buffer(-depth) if depth > 0.0 else o.polygon
    if core.is_empty:
        return None
    if s.is_arc:
        return _arc_point_inside(s, core)
    geom = ShapelyPoint(s.p0) if s.length == 0.0 else LineString([s.p0, s.p1])
    if not shapely.relate_pattern(geom, core, "T********"):
        return None
    p = geom.intersection(core).representative_point()
    return (float(p.x), float(p.y))


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _fmt_pt(p: Point | None) -> str:
    return "?" if p is None else f"({_fmt(p[0])}, {_fmt(p[1])})"


# --------------------------------------------------------------------------
# Waypoints: earliest arc length at which a segment passes within tol.


def _earliest_on_line(s: _Seg, w: Point, s_from: float, tol: float) -> float | None:
    qx, qy = w[0] - s.p0[0], w[1] - s.p0[1]
    if s.length == 0.0:
        return 0.0 if (s_from <= 0.0 and math.hypot(qx, qy) <= tol) else None
    ux, uy = (s.p1[0] - s.p0[0]) / s.length, (s.p1[1] - s.p0[1]) / s.length
    along = qx * ux + qy * uy
    perp = abs(qx * uy - qy * ux)
    if perp > tol:
        return None
    h = math.sqrt(tol * tol - perp * perp)
    lo, hi = max(along - h, s_from, 0.0), min(along + h, s.length)
    return lo if lo <= hi else None


def _earliest_on_arc(s: _Seg, w: Point, s_from: float, tol: float) -> float | None:
    total = abs(s.sweep)
    vx, vy = w[0] - s.c[0], w[1] - s.c[1]
    rho = math.hypot(vx, vy)
    if s.r == 0.0 or rho == 0.0:
        # Every arc point is at the same distance from w.
        d = math.hypot(w[0] - s.p0[0], w[1] - s.p0[1]) if s.r == 0.0 else s.r
        return max(s_from, 0.0) if (d <= tol and s_from <= s.length) else None
    k = (s.r * s.r + rho * rho - tol * tol) / (2.0 * s.r * rho)
    if k > 1.0:
        return None
    half = math.pi if k <= -1.0 else math.acos(k)
    sign = 1.0 if s.sweep >= 0.0 else -1.0
    centre = (sign * (math.atan2(vy, vx) - s.a0)) % _TWO_PI
    t_from = max(s_from / s.r, 0.0)
    best = None
    for m in range(-1, int(total / _TWO_PI) + 2):
        lo = max(centre - half + m * _TWO_PI, t_from)
        hi = min(centre + half + m * _TWO_PI, total)
        if lo <= hi and (best is None or lo < best):
            best = lo
    # Ends are checked directly too, so round-off in acos cannot lose them.
    if best is None and t_from <= total and math.hypot(w[0] - s.p1[0], w[1] - s.p1[1]) <= tol:
        best = total
    return None if best is None else best * s.r


def _point_path_distance(w: Point, segs: Sequence[_Seg]) -> float:
    return min((_point_arc(w, s)[0] if s.is_arc else _point_segment(w, s.p0, s.p1)[0]) for s in segs)


# --------------------------------------------------------------------------


def _check_params(scene: Scene, clearance: float | None, min_turn_radius: float | None) -> tuple[float, float]:
    """The clearance and minimum turn radius (u) to check against, validated."""
    clearance = scene.clearance if clearance is None else float(clearance)
    r_min = scene.min_turn_radius if min_turn_radius is None else float(min_turn_radius)
    if not (math.isfinite(clearance) and clearance >= 0.0):
        raise ValueError(f"clearance must be finite and >= 0, got {clearance}")
    if not (math.isfinite(r_min) and r_min >= 0.0):
        raise ValueError(f"min_turn_radius must be finite and >= 0, got {r_min}")
    return clearance, r_min


def _nonfinite_findings(raw: Sequence, route: Sequence[Point]) -> list[Finding]:
    """A ``nonfinite`` finding per segment or route point holding a NaN or inf."""
    findings: list[Finding] = []
    for i, seg in enumerate(raw):
        bad = [v for v in _raw_fields(seg) if not math.isfinite(float(v))]
        if bad:
            findings.append(
                Finding(
                    "nonfinite",
                    i,
                    None,
                    float(bad[0]),
                    math.inf,
                    f"segment {i} ({type(seg).__name__.lower()}) has a non-finite field: {bad[0]}",
                )
            )
    for k, w in enumerate(route):
        if not all(math.isfinite(float(v)) for v in w):
            findings.append(
                Finding("nonfinite", None, None, math.nan, math.inf, f"route point {k} {tuple(w)} is not finite")
            )
    return findings


def _join_findings(segs: Sequence[_Seg], join_tol: float) -> list[Finding]:
    """A ``join`` finding per joint whose ends are more than ``join_tol`` (u) apart."""
    findings: list[Finding] = []
    for i in range(1, len(segs)):
        a, b = segs[i - 1].p1, segs[i].p0
        gap = math.hypot(b[0] - a[0], b[1] - a[1])
        if gap > join_tol:
            findings.append(
                Finding(
                    "join",
                    i,
                    a,
                    gap,
                    join_tol,
                    f"segment {i - 1} ({segs[i - 1].name}) ends at {_fmt_pt(a)} but segment {i} "
                    f"({segs[i].name}) starts at {_fmt_pt(b)}: gap {_fmt(gap)}",
                )
            )
    return findings


def _end_headings(s: _Seg) -> tuple[float, float]:
    """Direction of travel (rad) at the start and the end of a segment of positive length."""
    if s.is_arc:
        sign = 1.0 if s.sweep >= 0.0 else -1.0
        return s.a0 + sign * math.pi / 2.0, s.a0 + s.sweep + sign * math.pi / 2.0
    h = math.atan2(s.p1[1] - s.p0[1], s.p1[0] - s.p0[0])
    return h, h


def _heading_findings(segs: Sequence[_Seg], tol: CheckTolerances) -> list[Finding]:
    """A ``heading`` finding per joint where the direction of travel jumps by
    more than ``tol.heading`` (rad); segments no longer than ``tol.join`` (u)
    have no direction and are skipped, their neighbours compared."""
    findings: list[Finding] = []
    prev: tuple[int, float] | None = None
    for i, s in enumerate(segs):
        if s.length <= tol.join:
            continue  # no meaningful direction of travel
        h0, h1 = _end_headings(s)
        if prev is not None:
            j, h_prev = prev
            diff = abs((h0 - h_prev + math.pi) % _TWO_PI - math.pi)
            if diff > tol.heading:
                findings.append(
                    Finding(
                        "heading",
                        i,
                        s.p0,
                        diff,
                        tol.heading,
                        f"heading jumps by {_fmt(math.degrees(diff))} deg between segment {j} "
                        f"({segs[j].name}) and segment {i} ({s.name}) at {_fmt_pt(s.p0)}",
                    )
                )
        prev = (i, h1)
    return findings


def _arc_findings(raw: Sequence, segs: Sequence[_Seg], r_min: float, tol: CheckTolerances) -> list[Finding]:
    """``radius`` findings for arcs tighter than ``r_min`` (u) or of radius <= 0,
    ``arc_endpoint`` findings for arcs sweeping more than a full turn."""
    findings: list[Finding] = []
    for i, s in enumerate(segs):
        if not s.is_arc:
            continue
        arc = raw[i]
        assert isinstance(arc, Arc), "_to_seg sets is_arc only for Arc segments"
        stored = float(arc.radius)
        if stored <= 0.0:
            findings.append(
                Finding(
                    "radius",
                    i,
                    s.p0,
                    stored,
                    max(r_min, 0.0),
                    f"segment {i} (arc) has radius {_fmt(stored)}, must be > 0",
                )
            )
        elif stored < r_min - tol.geometry:
            findings.append(
                Finding(
                    "radius",
                    i,
                    s.p0,
                    stored,
                    r_min,
                    f"segment {i} (arc) has radius {_fmt(stored)}, minimum turn radius is {_fmt(r_min)}",
                )
            )
        if abs(s.sweep) > _TWO_PI + tol.angle:
            findings.append(
                Finding(
                    "arc_endpoint",
                    i,
                    s.p0,
                    abs(s.sweep),
                    _TWO_PI,
                    f"segment {i} (arc) sweeps {_fmt(s.sweep)} rad, more than a full turn",
                )
            )
    return findings


def _candidate_obstacles(tree: STRtree, obs: Sequence[_Obs], s: _Seg, clearance: float, clear_tol: float) -> list[int]:
    """Indices (sorted) of every obstacle that may be nearest to ``s`` or closer than ``clearance`` (u).

    Any obstacle's exact distance bounds the minimum from above; the one
    nearest the segment's start is a good guess. Every obstacle closer than
    that (or than the clearance) has its pruning envelope within ``reach`` of
    the segment's bounding box. (Envelope queries only: GEOS predicates
    misbehave on the degenerate boxes of zero-length segments.)
    """
    near = tree.query_nearest(ShapelyPoint(s.p0))
    upper = min(_seg_obstacle_distance(s, obs[int(k)])[0] for k in near)
    reach = max(upper, clearance) + clear_tol + 1e-9 * (1.0 + upper)
    x0, y0, x1, y1 = _seg_bbox(s)
    window = box(x0 - reach, y0 - reach, x1 + reach, y1 + reach)
    return sorted(int(k) for k in tree.query(window))


def _clearance_finding(
    i: int, s: _Seg, o: _Obs, d: float, where: Point, clearance: float, clear_tol: float
) -> Finding | None:
    """The ``clearance`` finding for segment ``i`` at exact distance ``d`` (u) from ``o``, or None."""
    if d < clearance - clear_tol:
        return Finding(
            "clearance",
            i,
            where,
            d,
            clearance,
            f"segment {i} ({s.name}) comes {_fmt(d)} from {o.name!r} at "
            f"{_fmt_pt(where)}, clearance is {_fmt(clearance)}",
        )
    if clearance <= clear_tol and d <= clear_tol:
        # The distance is 0 whether a segment touches an obstacle or crosses
        # it, so at a clearance within the tolerance of 0 the test above
        # cannot fail: test for entering the obstacle.
        inside = _enters(s, o, clear_tol - clearance)
        if inside is not None:
            return Finding(
                "clearance",
                i,
                inside,
                0.0,
                clearance,
                f"segment {i} ({s.name}) enters {o.name!r} at {_fmt_pt(inside)}, clearance is {_fmt(clearance)}",
            )
    return None


def _clearance_findings(
    segs: Sequence[_Seg], scene: Scene, clearance: float, clear_tol: float
) -> tuple[list[Finding], float, str | None]:
    """``clearance`` findings, the least distance (u) to any obstacle and that obstacle's name."""
    findings: list[Finding] = []
    obs = [_to_obs(ob) for ob in scene.obstacles]
    min_clear, min_name = math.inf, None
    if not obs:
        return findings, min_clear, min_name
    tree = STRtree([_prune_geometry(o) for o in obs])
    for i, s in enumerate(segs):
        for k in _candidate_obstacles(tree, obs, s, clearance, clear_tol):
            o = obs[k]
            d, where = _seg_obstacle_distance(s, o)
            if d < min_clear:
                min_clear, min_name = d, o.name
            found = _clearance_finding(i, s, o, d, where, clearance, clear_tol)
            if found is not None:
                findings.append(found)
    return findings, min_clear, min_name


def _bounds_findings(
    segs: Sequence[_Seg], bounds: tuple[float, float, float, float], geometry_tol: float
) -> list[Finding]:
    """A ``bounds`` finding per segment leaving ``bounds`` by more than ``geometry_tol`` (u)."""
    findings: list[Finding] = []
    xmin, ymin, xmax, ymax = bounds
    for i, s in enumerate(segs):
        worst = -math.inf
        worst_at: Point | None = None
        for p in _seg_points_for_bounds(s):
            out = max(xmin - p[0], p[0] - xmax, ymin - p[1], p[1] - ymax)
            if out > worst:
                worst, worst_at = out, p
        if worst > geometry_tol:
            findings.append(
                Finding(
                    "bounds",
                    i,
                    worst_at,
                    worst,
                    geometry_tol,
                    f"segment {i} ({s.name}) leaves the bounds by {_fmt(worst)} at {_fmt_pt(worst_at)}; "
                    f"bounds are {_fmt_pt((xmin, ymin))}-{_fmt_pt((xmax, ymax))}",
                )
            )
    return findings


def _end_findings(segs: Sequence[_Seg], route: Sequence[Point], tol: float) -> list[Finding]:
    """``waypoint`` findings when the path does not start at the first route point and end at the last."""
    findings: list[Finding] = []
    ends = ((0, route[0], segs[0].p0, "start"), (len(route) - 1, route[-1], segs[-1].p1, "end"))
    for k, w, p, which in ends:
        d = math.hypot(w[0] - p[0], w[1] - p[1])
        if d > tol:
            findings.append(
                Finding(
                    "waypoint",
                    None,
                    w,
                    d,
                    tol,
                    f"route point {k} {_fmt_pt(w)} is not the path {which} {_fmt_pt(p)}: off by {_fmt(d)}",
                )
            )
    return findings


def _first_visit(segs: Sequence[_Seg], w: Point, seg_i: int, s_from: float, tol: float) -> tuple[int, float] | None:
    """The first (segment, local arc length u) at or after (``seg_i``, ``s_from``)
    passing within ``tol`` (u) of ``w``, or None."""
    for j in range(seg_i, len(segs)):
        start = s_from if j == seg_i else 0.0
        s = segs[j]
        local = (_earliest_on_arc if s.is_arc else _earliest_on_line)(s, w, start, tol)
        if local is not None:
            return j, local
    return None


def first_visits(path: Path, points: Sequence[Point], tol: float = WAYPOINT_TOL) -> tuple[float | None, ...]:
    """The arc length (u) at which ``path`` first passes within ``tol`` (u) of
    each of ``points`` in order, each at or after the previous one's visit, as
    the ``waypoint`` check finds them (closed form per segment); None for a
    point not passed there (the next is looked for after the last visit found).
    """
    segs = [_to_seg(seg) for seg in path.segments]
    starts = path.segment_starts
    out: list[float | None] = []
    seg_i, s_from = 0, 0.0
    for w in points:
        hit = _first_visit(segs, (float(w[0]), float(w[1])), seg_i, s_from, tol) if segs else None
        if hit is None:
            out.append(None)
            continue
        seg_i, s_from = hit
        out.append(float(starts[seg_i] + s_from))
    return tuple(out)


def _waypoint_findings(segs: Sequence[_Seg], route: Sequence[Point], tol: float) -> list[Finding]:
    """``waypoint`` findings: the ends, then every inner route point not passed in order."""
    if not route:
        return []
    findings = _end_findings(segs, route, tol)
    seg_i, s_from = 0, 0.0
    for k in range(1, len(route) - 1):
        w = route[k]
        hit = _first_visit(segs, w, seg_i, s_from, tol)
        if hit is not None:
            seg_i, s_from = hit
            continue
        d = _point_path_distance(w, segs)
        why = "only out of order" if d <= tol else f"nearest approach {_fmt(d)}"
        findings.append(
            Finding("waypoint", None, w, d, tol, f"route point {k} {_fmt_pt(w)} is not visited in order: {why}")
        )
    return findings


def _start_heading_findings(segs: Sequence[_Seg], heading: float, tol: CheckTolerances) -> list[Finding]:
    """A ``start_heading`` finding when the direction of travel (rad) of the
    first segment longer than ``tol.join`` (u) differs from ``heading`` (rad)
    by more than ``tol.heading``; none for a path with no such segment."""
    for i, s in enumerate(segs):
        if s.length <= tol.join:
            continue
        h0, _ = _end_headings(s)
        diff = abs((h0 - heading + math.pi) % _TWO_PI - math.pi)
        if diff <= tol.heading:
            return []
        return [
            Finding(
                "start_heading",
                i,
                s.p0,
                diff,
                tol.heading,
                f"the path leaves {_fmt_pt(s.p0)} at heading {_fmt(math.degrees(h0))} deg, "
                f"not the start heading {_fmt(math.degrees(heading))} deg (off by {_fmt(math.degrees(diff))} deg)",
            )
        ]
    return []


def check_path(
    path: Path,
    scene: Scene,
    route: Sequence[Point] = (),
    *,
    clearance: float | None = None,
    min_turn_radius: float | None = None,
    tol: CheckTolerances = CheckTolerances(),
    start_heading: float | None = None,
) -> CheckReport:
    """Check ``path`` against ``scene``'s rules and the ``route`` it must visit.

    Parameters
    ----------
    path : Path
    scene : Scene
    route : sequence of (x, y), u
        Points to visit in order: the first is the path start, the last the
        path end, the others anywhere in between at increasing arc length.
    clearance : u, optional
        Least allowed distance to any obstacle; default ``scene.clearance``.
    min_turn_radius : u, optional
        Least allowed arc radius; default ``scene.min_turn_radius``. When 0,
        heading kinks are allowed (a point robot turning on the spot).
    tol : CheckTolerances
    start_heading : rad, optional
        The direction the path must leave its start in (counter-clockwise
        from +x); checked when the minimum turn radius is > 0.

    Returns
    -------
    CheckReport
        Data only; the caller decides whether to raise.
    """
    clearance, r_min = _check_params(scene, clearance, min_turn_radius)
    raw = tuple(path.segments)
    if not raw:
        return CheckReport((Finding("empty", None, None, 0.0, 1.0, "path has no segments"),), math.nan, None, 0.0)
    bad = _nonfinite_findings(raw, route)
    if bad:
        return CheckReport(tuple(bad), math.nan, None, math.nan)

    segs = [_to_seg(seg) for seg in raw]
    findings = _join_findings(segs, tol.join)
    if r_min > 0.0:  # heading continuity (G1) only for a robot that cannot turn on the spot
        findings += _heading_findings(segs, tol)
    findings += _arc_findings(raw, segs, r_min, tol)
    near, min_clear, min_name = _clearance_findings(segs, scene, clearance, tol.clearance)
    findings += near
    findings += _bounds_findings(segs, scene.bounds, tol.geometry)
    findings += _waypoint_findings(segs, [(float(w[0]), float(w[1])) for w in route], tol.waypoint)
    if start_heading is not None and r_min > 0.0:
        findings += _start_heading_findings(segs, float(start_heading), tol)
    return CheckReport(tuple(findings), min_clear, min_name, math.fsum(s.length for s in segs))


def sampled_min_clearance(path: Path, scene: Scene, step: float = 0.05) -> float:
    """Least distance (u) from points sampled every ``step`` u or closer along
    ``path`` to any obstacle: a brute-force cross-check for the analytic
    clearance (it overestimates the true minimum by at most ``step / 2``).
    """
    if not (math.isfinite(step) and step > 0.0):
        raise ValueError(f"step must be finite and > 0, got {step}")
    chunks = []
    for seg in path.segments:
        s = _to_seg(seg)
        n = max(1, math.ceil(s.length / step))
        t = np.linspace(0.0, 1.0, n + 1)
        if s.is_arc:
            ang = s.a0 + s.sweep * t
            chunks.append(np.column_stack((s.c[0] + s.r * np.cos(ang), s.c[1] + s.r * np.sin(ang))))
        else:
            chunks.append(np.column_stack((s.p0[0] + t * (s.p1[0] - s.p0[0]), s.p0[1] + t * (s.p1[1] - s.p0[1]))))
    if not chunks or not scene.obstacles:
        return math.inf
    pts = np.vstack(chunks)
    best = math.inf
    for o in (_to_obs(ob) for ob in scene.obstacles):
        if o.circle is not None:
            (cx, cy), r = o.circle
            d = np.maximum(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy) - r, 0.0)
        else:
            d = shapely.distance(shapely.points(pts), o.polygon)
        best = min(best, float(np.min(d)))
    return best


def format_report(report: CheckReport) -> str:
    """A multi-line, human-readable summary of a :class:`CheckReport`."""
    n = len(report.findings)
    lines = [f"path check: {'OK' if report.ok else f'FAILED ({n} finding' + ('s' if n != 1 else '') + ')'}"]
    lines.append(f"  length: {report.length:.4f} u")
    if report.min_clearance_obstacle is None:
        lines.append(f"  min clearance: {report.min_clearance} (no obstacle measured)")
    else:
        lines.append(f"  min clearance: {report.min_clearance:.6g} u to {report.min_clearance_obstacle!r}")
    for f in report.findings:
        lines.append(f"  [{f.kind}] {f.message}")
    return "\n".join(lines)
