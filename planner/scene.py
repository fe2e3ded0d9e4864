"""Scenes: the floor, its obstacles, named points and the robot's limits.

Lengths in scene units (u), speeds in u/s. Polygons are stored counter-
clockwise whatever orientation the file used.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely

from .geometry import Point
from .robot import RobotParams
from .speed import SpeedLaw

__all__ = [
    "MOVER_REPEATS",
    "AppearingObstacle",
    "CircleObstacle",
    "Mover",
    "Obstacle",
    "PolygonObstacle",
    "Scene",
    "SensorParams",
    "mover_state",
    "polygon_shapes",
    "signed_area",
]

#: How a mover walks its path: stop at the end, close it and go round, or walk back and forth.
MOVER_REPEATS: tuple[str, ...] = ("once", "loop", "pingpong")


def signed_area(vertices: tuple[Point, ...]) -> float:
    """Shoelace area (u^2): positive when the vertices run counter-clockwise."""
    a = 0.0
    n = len(vertices)
    for i in range(n):
        x1, y1 = vertices[i]
        x2, y2 = vertices[(i + 1) % n]
        a += x1 * y2 - x2 * y1
    return 0.5 * a


def polygon_shapes(outlines: Sequence[Sequence[Point]]) -> np.ndarray:
    """Shapely polygons of many outlines (vertices in u, not repeated at the
    end), made in one vectorised call; the same geometries as
    ``shapely.Polygon(outline)`` one by one, in a fraction of the time."""
    if not outlines:
        return np.empty(0, dtype=object)
    counts = np.array([len(v) for v in outlines], dtype=np.int64)
    coords = np.array([xy for v in outlines for xy in v], dtype=float).reshape(-1, 2)
    rings = shapely.linearrings(coords, indices=np.repeat(np.arange(len(outlines)), counts))
    return np.asarray(shapely.polygons(rings), dtype=object)


@dataclass(frozen=True, slots=True)
class PolygonObstacle:
    """A simple polygon (convex or not), vertices counter-clockwise (u)."""

    name: str
    vertices: tuple[Point, ...]

    def __post_init__(self) -> None:
        verts = tuple((float(x), float(y)) for x, y in self.vertices)
        if signed_area(verts) < 0:
            verts = tuple(reversed(verts))
        object.__setattr__(self, "vertices", verts)

    @property
    def bbox(self) -> tuple[float, float, float, float]:
        xs = [v[0] for v in self.vertices]
        ys = [v[1] for v in self.vertices]
        return (min(xs), min(ys), max(xs), max(ys))


@dataclass(frozen=True, slots=True)
class CircleObstacle:
    """A disc of ``radius`` (u) about ``center`` (u)."""

    name: str
    center: Point
    radius: float

    @property
    def bbox(self) -> tuple[float, float, float, float]:
        cx, cy = self.center
        r = self.radius
        return (cx - r, cy - r, cx + r, cy + r)


Obstacle = PolygonObstacle | CircleObstacle


def _positive(owner: str, name: str, value: float, *, closed: bool = False) -> None:
    ok = isinstance(value, (int, float)) and math.isfinite(value) and (value >= 0 if closed else value > 0)
    if not ok:
        raise ValueError(f"{owner}.{name} must be finite and {'>=' if closed else '>'} 0, got {value!r}")


@dataclass(frozen=True, slots=True)
class AppearingObstacle:
    """An obstacle that is absent, and unknown to every plan, until ``appears`` (s).

    ``obstacle`` is its shape (a :data:`Obstacle`); at time ``appears`` it is
    on the floor for good (a pallet dropped where the plan goes).
    """

    obstacle: Obstacle
    appears: float

    def __post_init__(self) -> None:
        _positive("AppearingObstacle", "appears", self.appears, closed=True)
        object.__setattr__(self, "appears", float(self.appears))

    @property
    def name(self) -> str:
        return self.obstacle.name

    @property
    def bbox(self) -> tuple[float, float, float, float]:
        return self.obstacle.bbox


@dataclass(frozen=True, slots=True)
class SensorParams:
    """A planar range sensor (2-D lidar) at the robot's centre.

    Attributes
    ----------
    range : u
        Longest distance measured; a beam that hits nothing within it returns no hit.
    beams : count
        Beams spread evenly over 360 degrees, the first along the robot's heading.
    rate : Hz
        Scans per second.
    noise : u
        Standard deviation of the Gaussian noise added to each measured range.
    seed : int
        Seed of the noise.
    """

    range: float = 40.0
    beams: int = 360
    rate: float = 10.0
    noise: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        _positive("SensorParams", "range", self.range)
        if isinstance(self.beams, bool) or not isinstance(self.beams, int) or self.beams < 1:
            raise ValueError(f"SensorParams.beams must be an integer >= 1, got {self.beams!r}")
        _positive("SensorParams", "rate", self.rate)
        _positive("SensorParams", "noise", self.noise, closed=True)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"SensorParams.seed must be an integer >= 0, got {self.seed!r}")
        for k in ("range", "rate", "noise"):
            object.__setattr__(self, k, float(getattr(self, k)))

    @property
    def period(self) -> float:
        """Time between two scans (s)."""
        return 1.0 / self.rate


@dataclass(frozen=True, slots=True)
class Mover:
    """A disc that walks a path on its own; no plan knows it in advance.

    Attributes
    ----------
    name : str
    radius : u
        Its footprint.
    path : tuple of (x, y), u
        At least two points, walked in order; no point repeats the one before.
    speed : u/s
        Walking speed along the path.
    depart : s
        It stands at ``path[0]`` until then.
    repeat : "once" | "loop" | "pingpong"
        At the end it stops (once), walks back to ``path[0]`` and round again
        (loop), or walks the path back and forth (pingpong).
    """

    name: str
    radius: float
    path: tuple[Point, ...]
    speed: float
    depart: float = 0.0
    repeat: str = "once"

    def __post_init__(self) -> None:
        path = tuple((float(x), float(y)) for x, y in self.path)
        object.__setattr__(self, "path", path)
        _positive("Mover", "radius", self.radius)
        _positive("Mover", "speed", self.speed)
        _positive("Mover", "depart", self.depart, closed=True)
        if len(path) < 2:
            raise ValueError(f"Mover.path needs at least 2 points, got {len(path)}")
        for i in range(1, len(path)):
            if path[i] == path[i - 1]:
                raise ValueError(f"Mover.path[{i}] repeats the point before it, {path[i]}")
        if self.repeat not in MOVER_REPEATS:
            raise ValueError(f"Mover.repeat must be one of {', '.join(MOVER_REPEATS)}, got {self.repeat!r}")
        for k in ("radius", "speed", "depart"):
            object.__setattr__(self, k, float(getattr(self, k)))


def mover_state(mover: Mover, t: float) -> tuple[Point, Point]:
    """Position (u) and velocity (u/s) of ``mover`` at time ``t`` (s), in closed form.

    Before ``depart`` it stands at ``path[0]``. Then it has walked
    ``s = speed * (t - depart)`` along its route: the path (once: it stops at
    the end), the path closed back to its first point (loop, period
    ``closed length / speed``) or the path and back (pingpong, period
    ``2 * length / speed``). At a corner the velocity is the next segment's.

    >>> m = Mover("m", 1.0, ((0, 0), (10, 0), (10, 5)), speed=2.0, depart=1.0, repeat="pingpong")
    >>> mover_state(m, 4.0)
    ((6.0, 0.0), (2.0, 0.0))
    >>> mover_state(m, 1.0 + 18.0 / 2.0)  # 15 out, 3 back down the last segment
    ((10.0, 2.0), (0.0, -2.0))
    """
    path = list(mover.path)
    if mover.repeat == "loop" and path[-1] != path[0]:
        path.append(path[0])
    lengths = [math.dist(path[i], path[i + 1]) for i in range(len(path) - 1)]
    total = math.fsum(lengths)
    s = mover.speed * (t - mover.depart)
    sign = 1.0
    if s <= 0.0:
        s = 0.0
        if t < mover.depart:
            return path[0], (0.0, 0.0)
    if mover.repeat == "once":
        if s >= total:
            return path[-1], (0.0, 0.0)
    elif mover.repeat == "loop":
        s = math.fmod(s, total)
    else:
        s = math.fmod(s, 2.0 * total)
        if s >= total:
            s, sign = 2.0 * total - s, -1.0
    start = 0.0
    for i, seg in enumerate(lengths):
        # Going out a corner belongs to the segment after it; coming back, to the one before.
        last = i == len(lengths) - 1
        if (sign > 0 and (s < start + seg or last)) or (sign < 0 and s <= start + seg):
            (x0, y0), (x1, y1) = path[i], path[i + 1]
            f = min(max((s - start) / seg, 0.0), 1.0)
            ux, uy = (x1 - x0) / seg, (y1 - y0) / seg
            v = sign * mover.speed
            return (x0 + f * (x1 - x0), y0 + f * (y1 - y0)), (v * ux + 0.0, v * uy + 0.0)  # no -0.0
        start += seg
    raise AssertionError("unreachable: s lies within the route")  # pragma: no cover


@dataclass(frozen=True, slots=True)
class Scene:
    """A planning problem's world.

    Attributes
    ----------
    name : str
    bounds : (xmin, ymin, xmax, ymax), u
        The robot stays inside (the boundary itself is allowed).
    clearance : u
        Least distance from the path to any obstacle.
    min_turn_radius : u
        Smallest arc radius the robot can drive.
    speed : SpeedLaw
    points : tuple of (name, (x, y))
        Named route points, in file order.
    obstacles : tuple of Obstacle
    robot : RobotParams
        The robot the scene is planned and simulated for (its footprint,
        wheels and acceleration); the defaults when the file has no ``[robot]``.
    meters_per_unit : m/u
        Real length of one scene unit (1.0 for a map in metres); what the
        exports to real-world formats (VDA 5050) scale by. Planning ignores it.
    sensor : SensorParams or None
        The robot's range sensor; None when the file has no ``[sensor]``.
    movers : tuple of Mover
        Bodies that move on their own.
    appearing : tuple of AppearingObstacle
        Obstacles absent until their time.

    The planner's view of the floor is ``obstacles`` alone: ``movers`` and
    ``appearing`` are unknown when a plan is made, and no planning code reads
    them (``tests/test_scene_dynamic.py`` checks that for every planner
    module). The simulation adds them to the world.
    """

    name: str
    bounds: tuple[float, float, float, float]
    clearance: float
    min_turn_radius: float
    speed: SpeedLaw = field(default_factory=SpeedLaw)
    points: tuple[tuple[str, Point], ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    robot: RobotParams = field(default_factory=RobotParams)
    meters_per_unit: float = 1.0
    sensor: SensorParams | None = None
    movers: tuple[Mover, ...] = ()
    appearing: tuple[AppearingObstacle, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "bounds", tuple(float(b) for b in self.bounds))
        object.__setattr__(self, "points", tuple((n, (float(p[0]), float(p[1]))) for n, p in self.points))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "movers", tuple(self.movers))
        object.__setattr__(self, "appearing", tuple(self.appearing))
        if not (math.isfinite(self.clearance) and self.clearance >= 0):
            raise ValueError(f"clearance must be finite and >= 0, got {self.clearance}")
        if not (math.isfinite(self.min_turn_radius) and self.min_turn_radius >= 0):
            raise ValueError(f"min_turn_radius must be finite and >= 0, got {self.min_turn_radius}")
        if not (math.isfinite(self.meters_per_unit) and self.meters_per_unit > 0):
            raise ValueError(f"meters_per_unit must be finite and > 0, got {self.meters_per_unit}")

    def point(self, name: str) -> Point:
        """Coordinates (u) of the named point; ``KeyError`` lists the known names."""
        for n, p in self.points:
            if n == name:
                return p
        known = ", ".join(n for n, _ in self.points) or "none"
        raise KeyError(f"unknown point {name!r} (known: {known})")

    def obstacles_at(self, t: float) -> tuple[Obstacle, ...]:
        """The obstacles on the floor at time ``t`` (s): the known ones, then
        those that have appeared by then (``appears <= t``), in file order."""
        return self.obstacles + tuple(a.obstacle for a in self.appearing if a.appears <= t)

    def obstacle(self, name: str) -> Obstacle:
        for ob in self.obstacles:
            if ob.name == name:
                return ob
        raise KeyError(f"unknown obstacle {name!r}")

    def with_changes(self, **changes) -> Scene:
        """A copy with some fields replaced (``dataclasses.replace``)."""
        from dataclasses import replace

        return replace(self, **changes)
