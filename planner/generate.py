"""Reproducible random scenes: factory floors of any size for tests and benchmarks."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from .scene import CircleObstacle, Obstacle, PolygonObstacle, Scene

__all__ = ["RandomSceneParams", "random_scene"]


@dataclass(frozen=True, slots=True)
class RandomSceneParams:
    """What a random scene looks like.

    Attributes
    ----------
    obstacles : how many
    seed : the random seed; the same parameters give the same scene
    size : side of the square floor (u); default grows with the count so the
        obstacle density stays that of the seed scene
    clearance, min_turn_radius : u
    point_margin : named points keep ``clearance + point_margin`` (u) from every obstacle
    """

    obstacles: int
    seed: int = 0
    size: float | None = None
    clearance: float = 10.0
    min_turn_radius: float = 10.0
    point_margin: float = 5.0

    def __post_init__(self) -> None:
        if not 0 <= self.obstacles <= 100_000:
            raise ValueError(f"obstacles must be in 0..100000, got {self.obstacles}")
        if self.size is not None and not (math.isfinite(self.size) and self.size > 0):
            raise ValueError(f"size must be a positive number, got {self.size}")
        if self.clearance < 0 or self.min_turn_radius < 0 or self.point_margin < 0:
            raise ValueError("clearance, min_turn_radius and point_margin must be >= 0")

    @property
    def floor(self) -> float:
        """Side of the floor (u)."""
        return self.size if self.size is not None else max(200.0, 80.0 * math.sqrt(max(self.obstacles, 1)))


def _convex(rng: np.random.Generator, c: tuple[float, float], r: float) -> list[tuple[float, float]]:
    angles = np.sort(rng.uniform(0, 2 * math.pi, size=int(rng.integers(3, 8))))
    pts = [(c[0] + r * math.cos(a), c[1] + r * math.sin(a)) for a in angles]
    hull = shapely.MultiPoint(pts).convex_hull
    return [(round(x, 3), round(y, 3)) for x, y in hull.exterior.coords[:-1]]


def _star(rng: np.random.Generator, c: tuple[float, float], r: float) -> list[tuple[float, float]]:
    k = int(rng.integers(5, 9))
    angles = np.sort(rng.uniform(0, 2 * math.pi, size=k))
    radii = rng.uniform(0.4 * r, r, size=k)
    return [(round(c[0] + q * math.cos(a), 3), round(c[1] + q * math.sin(a), 3)) for a, q in zip(angles, radii)]


def random_scene(params: RandomSceneParams) -> Scene:
    """A random floor of non-overlapping convex polygons, star-shaped (non-convex)
    polygons in either orientation, and circles, with named points: ``O`` near
    the lower-left corner, ``Z`` near the upper-right one, and ``A``, ``B``, ``C``
    anywhere free.

    Obstacles sit in the cells of a grid with some cells left empty, so
    corridors at least ``2 * clearance`` wide run between them.
    """
    rng = np.random.default_rng(params.seed)
    size = params.floor
    d = params.clearance
    n = params.obstacles
    m = max(1, math.ceil(math.sqrt(n * 1.25)))
    cell = size / m
    r_max = max(2.0, (cell - 2 * d - 4.0) / 2)
    cells = rng.permutation(m * m)[:n]
    obstacles: list[Obstacle] = []
    geoms = []
    for k, idx in enumerate(sorted(cells.tolist())):
        i, j = divmod(idx, m)
        r = float(rng.uniform(0.45, 1.0) * r_max)
        slack = max(0.0, (cell - 2 * d - 4.0) / 2 - r)
        cx = (j + 0.5) * cell + float(rng.uniform(-slack, slack))
        cy = (i + 0.5) * cell + float(rng.uniform(-slack, slack))
        kind = int(rng.integers(0, 3))
        name = f"obstacle {k + 1}"
        if kind == 0:
            disc = CircleObstacle(name, (round(cx, 3), round(cy, 3)), round(r * 0.8, 3))
            geom = shapely.Point(disc.center).buffer(disc.radius, quad_segs=32)
            ob: Obstacle = disc
        else:
            verts = _convex(rng, (cx, cy), r) if kind == 1 else _star(rng, (cx, cy), r)
            if rng.random() < 0.5:
                verts = verts[::-1]
            geom = shapely.Polygon(verts)
            if not geom.is_valid or geom.area < 1.0:
                continue
            ob = PolygonObstacle(name, tuple(verts))
        obstacles.append(ob)
        geoms.append(geom)
    tree = shapely.STRtree(geoms) if geoms else None
    keep = d + params.point_margin

    def free(p: tuple[float, float]) -> bool:
        if tree is None:
            return True
        near = tree.query(shapely.Point(p), predicate="dwithin", distance=keep + 1.0)
        return all(geoms[i].distance(shapely.Point(p)) >= keep + 0.5 for i in near)

    def place(lo: tuple[float, float], hi: tuple[float, float]) -> tuple[float, float]:
        for _ in range(10_000):
            p = (round(float(rng.uniform(lo[0], hi[0])), 3), round(float(rng.uniform(lo[1], hi[1])), 3))
            if free(p):
                return p
        raise ValueError("could not place a route point: the floor is too crowded")

    edge = min(size, max(keep, cell))
    points = [
        ("O", place((keep, keep), (edge, edge))),
        ("A", place((keep, keep), (size - keep, size - keep))),
        ("B", place((keep, keep), (size - keep, size - keep))),
        ("C", place((keep, keep), (size - keep, size - keep))),
        ("Z", place((size - edge, size - edge), (size - keep, size - keep))),
    ]
    return Scene(
        f"random-{n}-{params.seed}",
        (0.0, 0.0, size, size),
        d,
        params.min_turn_radius,
        points=tuple(points),
        obstacles=tuple(obstacles),
    )
