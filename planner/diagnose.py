"""Why a route has no path: which leg fails, and whether that is proven.

When the search finds no route, :func:`explain_no_path` works out what it can
prove. Grown by the clearance (a hair less, and as polygons that lie inside the
exact grown shapes, so the free space it sees is a superset of the real one),
the obstacles and the floor's edge split the floor into free regions. Two
points in different regions have no path between them whatever the turning
radius: that is a proof, and the message says "no collision-free path" and
why (one point is boxed in, or no gap between them is as wide as twice the
clearance). The robot's centre may reach the floor's edge, so a gap between
an obstacle and the edge needs only the clearance: where gaps beside the
edge would join the points, the message names both widths. Points in the
same region may still have no path the
planner can drive with its turning radius, but the search only tries finitely
many turning circles, so the message says "no path found" and what was
searched.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import shapely
from shapely.ops import unary_union

from .errors import NoPathError
from .geometry import Point
from .scene import CircleObstacle, Scene
from .tolerances import CLEARANCE_TOL, GEOMETRY_TOL

__all__ = ["BOXED_IN_SHARE", "explain_no_path", "free_region_of", "separation"]

#: A free region holding less than this share of the floor's free area is
#: called a box ("P is boxed in"); otherwise the message speaks of passages.
BOXED_IN_SHARE = 0.25


def _free_regions(scene: Scene, beyond: float = 0.0) -> list:
    """The floor (grown by ``beyond``, u) minus the obstacles grown by
    ``clearance - CLEARANCE_TOL``, as shapely polygons (one per connected free
    region)."""
    grow = max(scene.clearance - CLEARANCE_TOL, 0.0)
    shapes = []
    for ob in scene.obstacles:
        if isinstance(ob, CircleObstacle):
            shapes.append(shapely.Point(ob.center).buffer(ob.radius + grow, quad_segs=32))
        else:
            poly = shapely.Polygon(ob.vertices)
            shapes.append(poly.buffer(grow, quad_segs=16) if grow > 0 else poly)
    x0, y0, x1, y1 = scene.bounds
    floor = shapely.box(x0 - beyond, y0 - beyond, x1 + beyond, y1 + beyond)
    free = floor.difference(unary_union(shapes)) if shapes else floor
    return list(getattr(free, "geoms", [free]))


def free_region_of(regions: list, p: Point) -> int:
    """Index of the free region holding ``p`` (u), or -1."""
    pt = shapely.Point(p)
    for k, region in enumerate(regions):
        if region.intersects(pt):
            return k
    return -1


def separation(scene: Scene, a: Point, b: Point, name_a: str, name_b: str) -> str | None:
    """Why no path can join ``a`` and ``b`` (u), or None when they share a free region."""
    regions = _free_regions(scene)
    ka, kb = free_region_of(regions, a), free_region_of(regions, b)
    if ka == kb and ka >= 0:
        return None
    width = f"2 x clearance = {2 * scene.clearance:g} u"
    if ka < 0 or kb < 0:
        name = name_a if ka < 0 else name_b
        return f"{name} has no free space around it"
    both = (
        f"wide enough: beside the floor's edge none is as wide as the clearance = {scene.clearance:g} u, "
        f"elsewhere none as wide as {width}"
    )
    by_edge = _joined_beside_the_edge(scene, a, b)
    total = sum(r.area for r in regions)
    small, name = (regions[ka], name_a) if regions[ka].area <= regions[kb].area else (regions[kb], name_b)
    if small.area < BOXED_IN_SHARE * total:
        if by_edge:
            return f"{name} is boxed in: no way out is {both}"
        return f"{name} is boxed in: no way out is as wide as {width}"
    if by_edge:
        return f"no gap between them is {both}"
    return f"no gap between them is as wide as {width}"


def _joined_beside_the_edge(scene: Scene, a: Point, b: Point) -> bool:
    """Whether ``a`` and ``b`` (u), in different free regions, would be joined
    if every gap between an obstacle and the floor's edge were open, however
    narrow (but not where an obstacle touches or crosses the edge): then every
    way between them runs through such a gap, and each of those is narrower
    than the clearance, which is all such a gap needs (the robot's centre may
    reach the edge). The floor grown by the obstacles' growth less
    GEOMETRY_TOL opens exactly those: a gap of width ``g`` (u) beside the edge
    leaves a free strip ``g - GEOMETRY_TOL`` wide outside the grown obstacle,
    open for ``g > GEOMETRY_TOL``, while gaps between obstacles stay as they are."""
    beyond = max(scene.clearance - CLEARANCE_TOL - GEOMETRY_TOL, 0.0)
    if beyond <= 0.0:
        return False
    regions = _free_regions(scene, beyond)
    ka, kb = free_region_of(regions, a), free_region_of(regions, b)
    return ka == kb and ka >= 0


def explain_no_path(
    scene: Scene, points: Sequence[Point], labels: Sequence[str], leg_has_path: Callable[[int], bool], searched: str
) -> NoPathError:
    """The error for a route through ``points`` (u; named ``labels``) that the
    search found no path for.

    ``leg_has_path(i)`` tells whether leg i (points i to i + 1) alone has a
    path; ``searched`` says what the search tried, for the unproven case.
    """
    n = len(points) - 1
    for i in range(n):
        why = separation(scene, points[i], points[i + 1], labels[i], labels[i + 1])
        if why is not None:
            leg = f" (leg {i + 1} of {n})" if n > 1 else ""
            return NoPathError(f"no collision-free path from {labels[i]} to {labels[i + 1]}{leg}: {why}")
    for i in range(n):
        if n == 1 or not leg_has_path(i):
            leg = f" (leg {i + 1} of {n})" if n > 1 else ""
            return NoPathError(
                f"no path found from {labels[i]} to {labels[i + 1]}{leg}: they are connected at clearance "
                f"{scene.clearance:g}, but no drivable route was found with {searched}; one may still exist"
            )
    return NoPathError(
        f"no path found through {' '.join(labels)}: every leg can be driven alone, but no route joins them "
        f"at the waypoints with {searched}; one may still exist"
    )
