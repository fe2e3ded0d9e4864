"""Planning from a pose: the start point and the heading the robot leaves it on.

A robot that is already moving (or standing, pointed somewhere) cannot leave
its start in any direction: its path begins on a turning circle tangent to
its heading ``theta`` (rad, counter-clockwise from +x) at the start ``P``, of
radius ``rho >= min_turn_radius``, on its left (driven counter-clockwise) or
its right (clockwise); a sweep of 0 leaves straight ahead. These circles are
the start's *pose circles*: centres ``P + rho * (-sin theta, cos theta)``
(left) and ``P + rho * (sin theta, -cos theta)`` (right).

The route search (:func:`planner.route.best_route` with ``start_heading``)
puts them in place of the start point, each driven in its one orientation,
as a waypoint's ring is (:func:`planner.route.ring_layers`): a few radii,
the smallest first, and the refinement (:class:`planner.refine.Refiner`,
stop kind ``"pose"``) then moves the chosen circle's radius continuously.
From a pose the best path can also turn one way and then the other straight
into the goal (Dubins' CC, when the goal is within a turning diameter), which
no tangent line reaches: :func:`cc_paths` gives those in closed form.

Angles are in radians here; degrees appear only at the command line.
"""

from __future__ import annotations

import math

import shapely

from .errors import NoPathError, RouteError
from .geometry import Arc, Path, Point, Segment
from .graph import ARC_SLACK, Circle, TangentGraph, free_arcs
from .scene import CircleObstacle, Scene
from .search import CostModel, arc_ok_at, sweep_between
from .tangents import TWO_PI, ccw_gap
from .tolerances import GEOMETRY_TOL, JOIN_TOL

__all__ = [
    "POSE_KINDS",
    "POSE_RADIUS_FACTORS",
    "cc_paths",
    "check_heading",
    "initial_heading",
    "no_pose_path",
    "pose_circle",
    "pose_circles",
    "pose_radii",
]

#: The kinds of a start's pose circles (:class:`planner.graph.Circle`), by
#: the one orientation each is driven in: +1 counter-clockwise (a left turn),
#: -1 clockwise (a right turn).
POSE_KINDS = {"pose left": 1.0, "pose right": -1.0}

#: Radii offered for the pose circles, as multiples of the smallest
#: (``min_turn_radius``): the smallest is the shortest way round when it is
#: free; the wider ones are there for when it is blocked. The refinement moves
#: the chosen one continuously (up to ``RouteParams.max_radius_gain`` above the smallest).
POSE_RADIUS_FACTORS = (1.0, 2.0)


def check_heading(heading: float) -> float:
    """``heading`` (rad) as a float, or :class:`RouteError` (exit 2) when it is not finite."""
    try:
        value = float(heading)
    except (TypeError, ValueError):
        raise RouteError(f"start heading must be a number, got {heading!r}") from None
    if not math.isfinite(value):
        raise RouteError(f"start heading must be finite, got {value}")
    return value


def pose_circle(start: Point, heading: float, radius: float, orient: float) -> Circle:
    """The turning circle of ``radius`` (u) tangent to ``heading`` (rad) at
    ``start`` (u), on the left (``orient`` +1) or the right (-1).

    >>> c = pose_circle((0.0, 0.0), 0.0, 10.0, 1.0)
    >>> tuple(round(v, 9) + 0.0 for v in c.center), c.kind
    ((0.0, 10.0), 'pose left')
    """
    nx, ny = -math.sin(heading) * orient, math.cos(heading) * orient
    kind = "pose left" if orient > 0 else "pose right"
    return Circle((start[0] + radius * nx, start[1] + radius * ny), float(radius), kind, -1, start)


def pose_radii(scene: Scene, objective: str, time_radii: tuple[float, ...] = ()) -> tuple[float, ...]:
    """The radii (u) offered for the pose circles: :data:`POSE_RADIUS_FACTORS`
    times ``min_turn_radius``, and for the time objective also ``time_radii``
    (u, the waypoints' own: wider turns are driven faster)."""
    base = scene.min_turn_radius
    radii = {base * f for f in POSE_RADIUS_FACTORS}
    if objective == "time":
        radii |= {r for r in time_radii if r >= base}
    return tuple(sorted(radii))


def pose_circles(start: Point, heading: float, radii: tuple[float, ...]) -> list[Circle]:
    """Both pose circles (left, then right) at each of ``radii`` (u)."""
    return [pose_circle(start, heading, r, o) for r in radii for o in (1.0, -1.0)]


def initial_heading(segments: tuple[Segment, ...], min_length: float = JOIN_TOL) -> float | None:
    """Direction of travel (rad) where the path starts: that of its first
    segment longer than ``min_length`` (u); None when it has none."""
    for seg in segments:
        if seg.length <= min_length:
            continue
        if isinstance(seg, Arc):
            return seg.start_angle + math.copysign(math.pi / 2, seg.sweep)
        return math.atan2(seg.end[1] - seg.start[1], seg.end[0] - seg.start[0])
    return None


def _turn(a_from: float, a_to: float, orient: float) -> float:
    """Sweep (rad) from ``a_from`` to ``a_to`` driven in ``orient``; a near-full turn is none."""
    sweep = float(sweep_between(a_from, a_to, orient))
    return 0.0 if sweep > TWO_PI - ARC_SLACK else sweep


def _arc(
    free_of, centre: Point, radius: float, a_from: float, a_to: float, orient: float
) -> tuple[bool, Arc | None, float]:
    """The arc from ``a_from`` to ``a_to`` (rad) on a circle, driven in ``orient``:
    (free, the arc or None when of no length, sweep rad)."""
    ok, sweep = arc_ok_at(free_of(centre, radius), a_from, a_to, orient)
    if sweep > TWO_PI - ARC_SLACK:
        sweep = 0.0
    if not ok:
        return False, None, sweep
    if sweep * radius <= GEOMETRY_TOL:
        return True, None, 0.0
    return True, Arc(centre, radius, a_from, orient * sweep), sweep


def cc_paths(
    graph: TangentGraph,
    start: Point,
    heading: float,
    goal: Point,
    cost: CostModel,
    radii: tuple[float, ...],
    bound: float = math.inf,
) -> list[tuple[float, Path]]:
    """Paths from the pose (``start`` u, ``heading`` rad) that turn one way on
    a pose circle and then the other way on a circle through ``goal`` (u),
    the two circles touching: (cost, path) of each that keeps the clearance.

    For a first radius ``r1`` and a second ``r2`` (both from ``radii``, u)
    the second centre is ``r1 + r2`` from the first and ``r2`` from the goal:
    where those two circles cross, two at most per side, in closed form.
    The goal must be at least ``r1`` from the first centre. Only those
    cheaper than ``bound`` (u or s) are checked and returned.
    """
    scene = graph.scene
    cache: dict[tuple[Point, float], object] = {}

    def free_of(centre: Point, radius: float):
        key = (centre, radius)
        if key not in cache:
            circle = Circle(centre, radius, "waypoint", -1, goal)
            cache[key] = free_arcs(circle, scene, graph.obstacles, graph.corners_of)
        return cache[key]

    out = []
    for r1 in radii:
        for o in (1.0, -1.0):
            c1 = pose_circle(start, heading, r1, o).center
            gx, gy = goal[0] - c1[0], goal[1] - c1[1]
            dist = math.hypot(gx, gy)
            for r2 in radii:
                big = r1 + r2
                if dist < r1 - GEOMETRY_TOL or dist > r1 + 2 * r2 or dist <= GEOMETRY_TOL:
                    continue
                along = (big * big - r2 * r2 + dist * dist) / (2 * dist)
                h = math.sqrt(max(big * big - along * along, 0.0))
                ux, uy = gx / dist, gy / dist
                for sgn in (1.0, -1.0) if h > GEOMETRY_TOL else (1.0,):
                    c2 = (c1[0] + along * ux - sgn * h * uy, c1[1] + along * uy + sgn * h * ux)
                    touch = math.atan2(c2[1] - c1[1], c2[0] - c1[0])
                    a_start = math.atan2(start[1] - c1[1], start[0] - c1[0])
                    a_goal = math.atan2(goal[1] - c2[1], goal[0] - c2[0])
                    price = cost.arc_scalar(r1, _turn(a_start, touch, o)) + cost.arc_scalar(
                        r2, _turn(touch + math.pi, a_goal, -o)
                    )
                    if price >= bound:
                        continue
                    ok1, arc1, s1 = _arc(free_of, c1, r1, a_start, touch, o)
                    if not ok1:
                        continue
                    ok2, arc2, s2 = _arc(free_of, c2, r2, touch + math.pi, a_goal, -o)
                    if not ok2:
                        continue
                    segs = tuple(a for a in (arc1, arc2) if a is not None)
                    if not segs:
                        continue
                    out.append((float(cost.arc_scalar(r1, s1) + cost.arc_scalar(r2, s2)), Path(segs)))
    return out


def _free_run(circle: Circle, orient: float, graph: TangentGraph) -> float:
    """How far (rad) the circle is free from its anchor (the start) on, driven in ``orient``."""
    free = free_arcs(circle, graph.scene, graph.obstacles, graph.corners_of)
    a = math.atan2(circle.anchor[1] - circle.center[1], circle.anchor[0] - circle.center[0])  # type: ignore[index]
    if free.whole:
        return TWO_PI
    i, pos = free.interval_at(a)
    if i < 0:
        return 0.0
    width = float(ccw_gap(free.lo[i], free.hi[i]))
    return max(width - pos, 0.0) if orient > 0 else max(pos, 0.0)


def _what_blocks(circle: Circle, orient: float, run: float, scene: Scene) -> str:
    """What the circle meets where its free run from the start ends."""
    c, r = circle.center, circle.radius
    a = math.atan2(circle.anchor[1] - c[1], circle.anchor[0] - c[0]) + orient * (run + 1e-6)  # type: ignore[index]
    p = (c[0] + r * math.cos(a), c[1] + r * math.sin(a))
    xmin, ymin, xmax, ymax = scene.bounds
    if not (xmin <= p[0] <= xmax and ymin <= p[1] <= ymax):
        return "leaves the floor"
    best, name = math.inf, None
    for ob in scene.obstacles:
        if isinstance(ob, CircleObstacle):
            dist = math.dist(p, ob.center) - ob.radius
        else:
            dist = float(shapely.distance(shapely.Point(p), shapely.Polygon(ob.vertices)))
        if dist < best:
            best, name = dist, ob.name
    return f"comes within the clearance of {name!r}" if name is not None else "is blocked"


def no_pose_path(graph: TangentGraph, start: Point, name: str, goal_name: str, heading: float) -> NoPathError:
    """The error (exit 3) for a pose with no path found from it, though the
    start point has one: what the tightest turns on either side run into."""
    r = graph.scene.min_turn_radius
    parts = []
    for o, side in ((1.0, "left"), (-1.0, "right")):
        circle = pose_circle(start, heading, r, o)
        run = _free_run(circle, o, graph)
        if run >= TWO_PI - ARC_SLACK:
            parts.append(f"turning {side} is free all round")
        elif math.degrees(run) < 0.01:
            parts.append(f"turning {side} {_what_blocks(circle, o, run, graph.scene)} at once")
        else:
            what = _what_blocks(circle, o, run, graph.scene)
            parts.append(f"turning {side} {what} after {math.degrees(run):.4g} deg")
    deg = math.degrees(heading)
    return NoPathError(
        f"no path found from {name} to {goal_name} leaving at heading {deg:.6g} deg: "
        f"on the tightest turns (radius {r:g}) {'; '.join(parts)}"
    )
