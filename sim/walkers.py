"""Random walkers for a Monte Carlo on a changing floor: seeded, pure.

:func:`random_walkers` puts ``count`` walkers (:class:`~planner.scene.Mover`)
on a scene's floor, each walking back and forth (``pingpong``) along a route
of ``points`` random free points at a speed drawn uniformly from
``speed_range``. A point is free when it lies inside the floor (by the
walker's radius) and at least ``radius + margin`` from every obstacle, and
each leg of a route keeps that distance too, so no walker ever walks into an
obstacle. Every point and every leg also keeps ``radius + keep_clear`` from
each of the ``keep_clear_of`` points (the robot's start, waypoints and goal),
so no walker stands on top of the robot when it starts or arrives.

The distances are exact: point and segment against polygon edges and circles
in closed form (no sampling). Units: lengths u, speeds u/s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from arcpath.planner.geometry import Point
from arcpath.planner.scene import CircleObstacle, Mover, PolygonObstacle, Scene, SensorParams

__all__ = ["MAX_TRIES", "WalkerParams", "random_walkers", "segment_clearance", "walker_scene"]

#: Candidate routes tried per walker before the floor is called too crowded.
MAX_TRIES = 2000


@dataclass(frozen=True, slots=True)
class WalkerParams:
    """How many walkers, and how they are drawn.

    Attributes
    ----------
    count : walkers, >= 0
    seed : int >= 0, the random seed; the same parameters on the same scene give the same walkers
    radius : u, > 0, each walker's footprint
    speed_range : (lo, hi), u/s, 0 < lo <= hi; each walker's speed is uniform in it
    points : route points per walker, >= 2
    margin : u, >= 0, room kept between a walker's footprint and any obstacle
    keep_clear : u, >= 0, room kept between a walker's footprint and the robot's route points
    """

    count: int
    seed: int = 0
    radius: float = 3.0
    speed_range: tuple[float, float] = (0.5, 1.5)
    points: int = 3
    margin: float = 1.0
    keep_clear: float = 10.0

    def __post_init__(self) -> None:
        for name, low in (("count", 0), ("seed", 0), ("points", 2)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"walkers: {name} must be an integer >= {low}, got {value!r}")
        if not (isinstance(self.radius, (int, float)) and math.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"walkers: radius must be finite and > 0, got {self.radius!r}")
        for name in ("margin", "keep_clear"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"walkers: {name} must be finite and >= 0, got {value!r}")
        lo, hi = (float(v) for v in self.speed_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise ValueError(f"walkers: speed_range must be 0 < lo <= hi, got {self.speed_range!r}")
        object.__setattr__(self, "speed_range", (lo, hi))


def _point_segment_distance(px: np.ndarray, py: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Distance (u) from each point (P,) to each segment (E, 4: x0 y0 x1 y1), shape (P, E)."""
    x0, y0, x1, y1 = (seg[:, k][None, :] for k in range(4))
    dx, dy = x1 - x0, y1 - y0
    ll = dx * dx + dy * dy
    with np.errstate(invalid="ignore", divide="ignore"):
        f = ((px[:, None] - x0) * dx + (py[:, None] - y0) * dy) / ll
    f = np.where(ll > 0, np.clip(f, 0.0, 1.0), 0.0)
    return np.hypot(px[:, None] - (x0 + f * dx), py[:, None] - (y0 + f * dy))


def _segments_cross(a: tuple[float, float, float, float], seg: np.ndarray) -> np.ndarray:
    """Whether segment ``a`` meets each segment of ``seg`` (E, 4) (touching counts)."""
    ax, ay, bx, by = a
    cx, cy, dx, dy = seg[:, 0], seg[:, 1], seg[:, 2], seg[:, 3]

    def orient(px, py, qx, qy, rx, ry):
        return np.sign((qx - px) * (ry - py) - (qy - py) * (rx - px))

    o1 = orient(ax, ay, bx, by, cx, cy)
    o2 = orient(ax, ay, bx, by, dx, dy)
    o3 = orient(cx, cy, dx, dy, ax, ay)
    o4 = orient(cx, cy, dx, dy, bx, by)
    return (o1 * o2 <= 0) & (o3 * o4 <= 0) & ~((o1 == 0) & (o2 == 0))  # collinear: the distances decide


class _Floor:
    """The obstacles as flat arrays: polygon edges (E, 4) with their polygon index, circles (C, 3)."""

    def __init__(self, scene: Scene) -> None:
        edges, owner, circles = [], [], []
        k = 0
        for ob in scene.obstacles:
            if isinstance(ob, PolygonObstacle):
                v = ob.vertices
                for i in range(len(v)):
                    (x0, y0), (x1, y1) = v[i], v[(i + 1) % len(v)]
                    edges.append((x0, y0, x1, y1))
                    owner.append(k)
                k += 1
            elif isinstance(ob, CircleObstacle):
                circles.append((ob.center[0], ob.center[1], ob.radius))
        self.edges = np.asarray(edges, dtype=float).reshape(-1, 4)
        self.owner = np.asarray(owner, dtype=int)
        self.polygons = int(self.owner.max()) + 1 if self.owner.size else 0
        self.circles = np.asarray(circles, dtype=float).reshape(-1, 3)

    def inside(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """Whether each point lies inside some polygon (even-odd rule)."""
        if not self.edges.size:
            return np.zeros(px.shape, dtype=bool)
        x0, y0, x1, y1 = (self.edges[:, k][None, :] for k in range(4))
        up = (y0 <= py[:, None]) != (y1 <= py[:, None])
        with np.errstate(invalid="ignore", divide="ignore"):
            xc = x0 + (py[:, None] - y0) * (x1 - x0) / (y1 - y0)
        crossing = up & (px[:, None] < xc)
        counts = np.zeros((px.size, self.polygons), dtype=int)
        for k in range(self.polygons):
            counts[:, k] = crossing[:, self.owner == k].sum(axis=1)
        return (counts % 2 == 1).any(axis=1)

    def point_clearance(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """Least distance (u) from each point to any obstacle (0 inside one; inf for none)."""
        best = np.full(px.shape, math.inf)
        if self.edges.size:
            best = np.minimum(best, _point_segment_distance(px, py, self.edges).min(axis=1))
            best[self.inside(px, py)] = 0.0
        if self.circles.size:
            d = np.hypot(px[:, None] - self.circles[None, :, 0], py[:, None] - self.circles[None, :, 1])
            best = np.minimum(best, np.maximum(d - self.circles[None, :, 2], 0.0).min(axis=1))
        return best

    def segment_clearance(self, a: Point, b: Point) -> float:
        """Least distance (u) from the segment ``a``-``b`` to any obstacle (0 where it meets one)."""
        ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
        ends = np.array([ax, bx]), np.array([ay, by])
        best = float(self.point_clearance(*ends).min())
        if self.edges.size:
            if _segments_cross((ax, ay, bx, by), self.edges).any():
                return 0.0
            # disjoint segments: the closest pair has an end of one of them
            corners = _point_segment_distance(self.edges[:, 0], self.edges[:, 1], np.array([[ax, ay, bx, by]]))
            best = min(best, float(corners.min()))
        if self.circles.size:
            d = _point_segment_distance(self.circles[:, 0], self.circles[:, 1], np.array([[ax, ay, bx, by]]))[:, 0]
            best = min(best, float(np.maximum(d - self.circles[:, 2], 0.0).min()))
        return best


def segment_clearance(scene: Scene, a: Point, b: Point) -> float:
    """Least distance (u) from the segment ``a``-``b`` (u) to ``scene``'s obstacles, exact;
    0 where it meets or lies in one, ``inf`` on a floor without obstacles."""
    return _Floor(scene).segment_clearance(a, b)


def _leg_keeps_clear(a: Point, b: Point, keep: np.ndarray, room: float) -> bool:
    if not keep.size:
        return True
    seg = np.array([[a[0], a[1], b[0], b[1]]])
    return bool(_point_segment_distance(keep[:, 0], keep[:, 1], seg).min() >= room)


def random_walkers(scene: Scene, params: WalkerParams, keep_clear_of: Sequence[Point] = ()) -> tuple[Mover, ...]:
    """``params.count`` walkers on ``scene``'s floor, named ``walker 1``, ``walker 2``, ...

    See the module docstring for what is free. Each walker departs at 0 and
    walks its route back and forth (``pingpong``) for the whole run.

    Raises
    ------
    ValueError : no free route found for a walker in :data:`MAX_TRIES` tries
        (the floor is too crowded for walkers of this radius), one line
    """
    rng = np.random.default_rng(params.seed)
    floor = _Floor(scene)
    r = params.radius
    need = r + params.margin
    keep = np.asarray([(float(p[0]), float(p[1])) for p in keep_clear_of], dtype=float).reshape(-1, 2)
    room = r + params.keep_clear
    xmin, ymin, xmax, ymax = scene.bounds
    if xmax - xmin <= 2 * r or ymax - ymin <= 2 * r:
        raise ValueError(f"walkers of radius {r:g} u do not fit on the floor {scene.bounds}")
    lo, hi = params.speed_range
    walkers = []
    for k in range(params.count):
        route: list[Point] = []
        tries = 0
        while len(route) < params.points:
            tries += 1
            if tries > MAX_TRIES:
                raise ValueError(
                    f"walkers: no free route for walker {k + 1} in {MAX_TRIES} tries (radius {r:g} u, margin "
                    f"{params.margin:g} u, keeping {params.keep_clear:g} u from the route points): the floor is "
                    "too crowded"
                )
            x, y = float(rng.uniform(xmin + r, xmax - r)), float(rng.uniform(ymin + r, ymax - r))
            if floor.point_clearance(np.array([x]), np.array([y]))[0] < need:
                continue
            if keep.size and float(np.hypot(keep[:, 0] - x, keep[:, 1] - y).min()) < room:
                continue
            if route:
                a = route[-1]
                if math.dist(a, (x, y)) < r:  # legs of at least a footprint
                    continue
                if floor.segment_clearance(a, (x, y)) < need or not _leg_keeps_clear(a, (x, y), keep, room):
                    continue
            route.append((x, y))
        speed = float(rng.uniform(lo, hi))
        walkers.append(Mover(f"walker {k + 1}", r, tuple(route), speed, depart=0.0, repeat="pingpong"))
    return tuple(walkers)


def walker_scene(
    scene: Scene,
    params: WalkerParams,
    keep_clear_of: Sequence[Point] = (),
    sensor: SensorParams | None = None,
) -> Scene:
    """``scene`` with :func:`random_walkers` added to its movers; a scene
    without a ``[sensor]`` gets ``sensor`` (default :class:`SensorParams`),
    so the robot sees the walkers instead of driving into them blind."""
    walkers = random_walkers(scene, params, keep_clear_of)
    changes: dict = {"movers": scene.movers + walkers}
    if scene.sensor is None:
        changes["sensor"] = sensor if sensor is not None else SensorParams()
    return scene.with_changes(**changes)
