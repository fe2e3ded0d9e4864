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

__all__ = ["CircleObstacle", "Obstacle", "PolygonObstacle", "Scene", "polygon_shapes", "signed_area"]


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

    def __post_init__(self) -> None:
        object.__setattr__(self, "bounds", tuple(float(b) for b in self.bounds))
        object.__setattr__(self, "points", tuple((n, (float(p[0]), float(p[1]))) for n, p in self.points))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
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

    def obstacle(self, name: str) -> Obstacle:
        for ob in self.obstacles:
            if ob.name == name:
                return ob
        raise KeyError(f"unknown obstacle {name!r}")

    def with_changes(self, **changes) -> Scene:
        """A copy with some fields replaced (``dataclasses.replace``)."""
        from dataclasses import replace

        return replace(self, **changes)
