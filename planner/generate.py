"""Reproducible random scenes: factory floors of any size for tests and benchmarks."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from .scene import CircleObstacle, Obstacle, PolygonObstacle, Scene
from .scene_io import MAX_OBSTACLES

__all__ = ["NarrowPassageParams", "RandomSceneParams", "narrow_passage_scene", "random_scene"]


@dataclass(frozen=True, slots=True)
class RandomSceneParams:
    """What a random scene looks like.

    Attributes
    ----------
    obstacles : how many, 0 to the scene loader's limit
        (:data:`~planner.scene_io.MAX_OBSTACLES`), so every scene written loads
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
        if not 0 <= self.obstacles <= MAX_OBSTACLES:
            raise ValueError(
                f"obstacles must be in 0..{MAX_OBSTACLES} (the most a scene file may hold), got {self.obstacles}"
            )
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
    corridors at least ``2 * clearance`` wide run between them. The scene
    holds exactly ``params.obstacles`` of them: a polygon drawn self-touching
    or tiny becomes the disc the cell would have held (same centre, radius
    ``0.8 r``), drawing nothing more from the seed.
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
        ob: Obstacle | None = None
        if kind != 0:
            verts = _convex(rng, (cx, cy), r) if kind == 1 else _star(rng, (cx, cy), r)
            if rng.random() < 0.5:
                verts = verts[::-1]
            geom = shapely.Polygon(verts)
            if geom.is_valid and geom.area >= 1.0:
                ob = PolygonObstacle(name, tuple(verts))
        if ob is None:  # a disc, drawn so or in place of a self-touching or tiny polygon
            disc = CircleObstacle(name, (round(cx, 3), round(cy, 3)), round(r * 0.8, 3))
            geom = shapely.Point(disc.center).buffer(disc.radius, quad_segs=32)
            ob = disc
        obstacles.append(ob)
        geoms.append(geom)
    if len(obstacles) != n:  # every cell drawn holds one obstacle; a bug otherwise
        raise ValueError(f"placed {len(obstacles)} of the {n} obstacles asked")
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


@dataclass(frozen=True, slots=True)
class NarrowPassageParams:
    """A floor crossed by a wall with one narrow gap.

    Attributes
    ----------
    seed : the random seed; the same parameters give the same scene
    clearance, min_turn_radius : u
    size : side of the square floor (u)
    gap : (least, largest) width of the gap (u); default ``2 * clearance`` to
        ``max(2 * min_turn_radius, 2 * clearance + 10)``, a little inside
        either end, so the gap is open and, while the turning radius exceeds
        the clearance, narrower than a turn
    """

    seed: int = 0
    clearance: float = 5.0
    min_turn_radius: float = 30.0
    size: float = 200.0
    gap: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.clearance) and self.clearance > 0):
            raise ValueError(f"clearance must be > 0, got {self.clearance}")
        if not (math.isfinite(self.min_turn_radius) and self.min_turn_radius >= 0):
            raise ValueError(f"min_turn_radius must be >= 0, got {self.min_turn_radius}")
        if not (math.isfinite(self.size) and self.size >= 20 * self.clearance):
            raise ValueError(f"size must be at least 20 clearances, got {self.size}")
        lo, hi = self.widths
        if not 0 < lo <= hi:
            raise ValueError(f"gap must be 0 < least <= largest, got {self.gap}")

    @property
    def widths(self) -> tuple[float, float]:
        """The (least, largest) gap width (u)."""
        if self.gap is not None:
            return (float(self.gap[0]), float(self.gap[1]))
        d, r = self.clearance, self.min_turn_radius
        return (2 * d + 0.1 * d, max(2 * r, 2 * d + 10.0) - 0.1 * d)


def narrow_passage_scene(params: NarrowPassageParams) -> Scene:
    """A floor split by a wall (2 to 12 u thick, tilted by up to 25 degrees)
    with one gap, and half the time a disc just past the gap; ``S`` is below
    the wall and ``G`` above it, each at least ``clearance + 1`` u from every
    obstacle. Every path from ``S`` to ``G`` goes through the gap.

    The scene's ``name`` records the gap: ``narrow-<seed>-gap<width>``.
    """
    rng = np.random.default_rng(params.seed)
    size, d = params.size, params.clearance
    lo, hi = params.widths
    width = float(rng.uniform(lo, hi))
    thick = float(rng.uniform(2.0, 12.0))
    tilt = float(rng.uniform(-25.0, 25.0)) * math.pi / 180.0
    mid = float(rng.uniform(0.35, 0.65)) * size
    cx = cy = 0.5 * size
    ux, uy = math.cos(tilt), math.sin(tilt)  # along the wall
    nx, ny = -uy, ux  # across it, pointing up

    def at(s: float, t: float) -> tuple[float, float]:
        """The point ``s`` along the wall from its middle and ``t`` across (u)."""
        return (round(cx + s * ux + t * nx, 6), round(cy + s * uy + t * ny, 6))

    a = mid - cx - width / 2  # the gap's ends along the wall
    b = mid - cx + width / 2
    reach = 2.0 * size
    obstacles: list[Obstacle] = [
        PolygonObstacle("wall left", (at(-reach, 0.0), at(a, 0.0), at(a, thick), at(-reach, thick))),
        PolygonObstacle("wall right", (at(b, 0.0), at(reach, 0.0), at(reach, thick), at(b, thick))),
    ]
    if rng.random() < 0.5:
        rad = float(rng.uniform(3.0, 12.0))
        side = float(rng.choice([-1.0, 1.0]))
        s = mid - cx + side * (width / 2 + rad + float(rng.uniform(0.0, 2.0 * d)))
        t = thick + rad + 2 * d + float(rng.uniform(0.0, 4.0 * d))
        obstacles.append(CircleObstacle("disc", at(s, t), round(rad, 6)))
    geoms = [
        shapely.Polygon(ob.vertices)
        if isinstance(ob, PolygonObstacle)
        else shapely.Point(ob.center).buffer(ob.radius, 64)
        for ob in obstacles
    ]
    margin = d + 1.0

    def place(below: bool) -> tuple[float, float]:
        for _ in range(10_000):
            x, y = rng.uniform(margin, size - margin, size=2)
            p = (round(float(x), 3), round(float(y), 3))
            t = (p[0] - cx) * nx + (p[1] - cy) * ny
            side_ok = (t < -3 * d) if below else (t > thick + 3 * d)
            if side_ok and all(g.distance(shapely.Point(p)) >= margin for g in geoms):
                return p
        raise ValueError("could not place a route point")

    return Scene(
        f"narrow-{params.seed}-gap{width:.3f}",
        (0.0, 0.0, size, size),
        d,
        params.min_turn_radius,
        points=(("S", place(True)), ("G", place(False))),
        obstacles=tuple(obstacles),
    )
