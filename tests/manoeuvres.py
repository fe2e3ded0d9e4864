"""Passage floors of issue 22, turned to any angle, and a brute-force witness
for them that shares no code with the planner.

Each floor is built in its own frame and turned by ``angle`` (rad) about the
origin: obstacles, route points and the explicit witness path the issue gives
for it turn together, and the floor's bounds become the box round the turned
ones. Exact geometry must give the same length at every angle.

:func:`manoeuvre_witness` is the brute force: routes ``S -> arc -> ... -> G``
of one to three arcs of the minimum radius, each arc's centre drawn from a
dense set (a ring about an obstacle feature, or a box), joined by common
tangents worked out here. The candidates are sorted by length and handed in
that order to the project's independent checker (:func:`check_path`); the
first it passes is kept, and the search is repeated on finer sets about each
centre of the best. Every length it returns is that of a checked, drivable
path, so the planner must never be longer (up to a measured gap).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from arcpath.planner.checker import check_path
from arcpath.planner.geometry import Arc, Line, Path, Point
from arcpath.planner.scene import CircleObstacle, Obstacle, PolygonObstacle, Scene

__all__ = [
    "Floor",
    "Manoeuvre",
    "bay_floor",
    "box_centres",
    "disc_corner_floor",
    "disc_gap_floor",
    "door_floor",
    "jitter",
    "l_corridor_floor",
    "manoeuvre_witness",
    "ring_centres",
    "tip_gap_floor",
    "turned",
    "zigzag_floor",
]


def _turn(p: Point, angle: float) -> Point:
    c, s = math.cos(angle), math.sin(angle)
    return (c * p[0] - s * p[1], s * p[0] + c * p[1])


@dataclass(frozen=True)
class Floor:
    """A floor in its own frame: the scene, the route and the issue's witness
    path (None where it gives none), all in u."""

    scene: Scene
    route: tuple[Point, ...]
    witness: Path | None = None


def turned(floor: Floor, angle: float) -> Floor:
    """``floor`` turned by ``angle`` (rad) about the origin."""
    sc = floor.scene
    obstacles: list[Obstacle] = []
    for ob in sc.obstacles:
        if isinstance(ob, CircleObstacle):
            obstacles.append(CircleObstacle(ob.name, _turn(ob.center, angle), ob.radius))
        else:
            obstacles.append(PolygonObstacle(ob.name, tuple(_turn(v, angle) for v in ob.vertices)))
    x0, y0, x1, y1 = sc.bounds
    corners = [_turn(p, angle) for p in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    bounds = (
        min(p[0] for p in corners),
        min(p[1] for p in corners),
        max(p[0] for p in corners),
        max(p[1] for p in corners),
    )
    scene = sc.with_changes(
        bounds=bounds,
        obstacles=tuple(obstacles),
        points=tuple((n, _turn(p, angle)) for n, p in sc.points),
    )
    witness = None
    if floor.witness is not None:
        segs = []
        for seg in floor.witness.segments:
            if isinstance(seg, Line):
                segs.append(Line(_turn(seg.start, angle), _turn(seg.end, angle)))
            else:
                segs.append(Arc(_turn(seg.center, angle), seg.radius, seg.start_angle + angle, seg.sweep))
        witness = Path(tuple(segs))
    return Floor(scene, tuple(_turn(p, angle) for p in floor.route), witness)


def jitter(floor: Floor, size: float, seed: int) -> Floor:
    """``floor`` with every obstacle coordinate and route point moved by up to ``size`` (u), seeded."""
    rng = np.random.default_rng(seed)

    def move(p: Point) -> Point:
        dx, dy = rng.uniform(-size, size, 2)
        return (p[0] + float(dx), p[1] + float(dy))

    sc = floor.scene
    obstacles: list[Obstacle] = []
    for ob in sc.obstacles:
        if isinstance(ob, CircleObstacle):
            obstacles.append(CircleObstacle(ob.name, move(ob.center), ob.radius))
        else:
            obstacles.append(PolygonObstacle(ob.name, tuple(move(v) for v in ob.vertices)))
    route = tuple(move(p) for p in floor.route)
    return Floor(sc.with_changes(obstacles=tuple(obstacles)), route, None)


def _rect(name: str, x0: float, y0: float, x1: float, y1: float) -> PolygonObstacle:
    return PolygonObstacle(name, ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def l_corridor_floor(inner: float = 7.5) -> Floor:
    """Issue 22, item 1: an L-corridor whose horizontal arm is ``inner`` u
    wide, the vertical one 11 u (clearance 3, radius 10). The issue's witness:
    along the floor's clearance line, a quarter turn wedged into the outer
    corner, up the right wall's clearance line (190.708 u at 7.5)."""
    obstacles = (
        _rect("floor", -60, -20, 81, 0),
        _rect("right", 61, -20, 81, 140),
        _rect("inner", -60, inner, 50, 140),
    )
    scene = Scene("l-corridor", (-60, -20, 81, 140), 3.0, 10.0, obstacles=obstacles)
    witness = Path((Line((-40, 3), (48, 3)), Arc((48, 13), 10.0, -math.pi / 2, math.pi / 2), Line((58, 13), (58, 100))))
    return Floor(scene, ((-40.0, 3.0), (58.0, 100.0)), witness)


def disc_gap_floor(slack: float = 0.2, radius: float = 10.0, clearance: float = 3.0) -> Floor:
    """Issue 22, item 2: a wall along the x-axis, ended on either side of a
    gap by a disc of radius 1; the gap between the discs is ``2 d + slack``.
    S is below and to the left, G above and to the right, so the route must
    bend through the gap (no issue witness: :func:`manoeuvre_witness`)."""
    d = clearance
    half = d + slack / 2 + 1.0  # disc centres at +-half
    obstacles = (
        _rect("wall left", -120, -1, -half, 1),
        CircleObstacle("disc left", (-half, 0.0), 1.0),
        CircleObstacle("disc right", (half, 0.0), 1.0),
        _rect("wall right", half, -1, 120, 1),
    )
    scene = Scene("disc-gap", (-120, -80, 120, 80), d, radius, obstacles=obstacles)
    return Floor(scene, ((-40.0, -50.0), (40.0, 50.0)))


def disc_corner_floor(gap_extra: float = 0.0) -> Floor:
    """Issue 22, item 5: a disc (radius 2) facing a square's corner across a
    gap of ``2 d + gap_extra`` (d = 3, radius 10), walls from both to the
    floor's edges: the only way from S to G is through that gap, bending."""
    d = 3.0
    gap = 2 * d + gap_extra
    # The square's corner on the x-axis at x = 0 pointing right (turned 45 degrees).
    k = 8.0
    square = PolygonObstacle("square", ((0.0, 0.0), (-k, -k), (-2 * k, 0.0), (-k, k)))
    cx = gap + 2.0
    obstacles = (
        square,
        _rect("wall left", -120, -1, -2 * k + 0.5, 1),
        CircleObstacle("disc", (cx, 0.0), 2.0),
        _rect("wall right", cx, -1, 120, 1),
    )
    scene = Scene("disc-corner", (-120, -80, 120, 80), d, 10.0, obstacles=obstacles)
    return Floor(scene, ((-30.0, -50.0), (45.0, 50.0)))


def tip_gap_floor(gap: float, disc: bool = False, wrap: str = "none", radius: float = 3.0) -> Floor:
    """Issue 22, item 6: two square corners (tips of squares turned 45
    degrees, 8 u from tip to side corner), or a disc of radius 2 on the left
    and a corner on the right, facing across ``gap`` (u) on the x-axis (d = 3,
    min turn radius ``radius``), walls to 400 u either side so that no route
    goes round at any rotation. ``wrap`` "none": S straight below the gap's
    middle, G straight above; "left" or "right": S and G both on that side,
    below and above, so the route bends through the gap round that end."""
    d, k, h = 3.0, 8.0, gap / 2
    obstacles: list[Obstacle] = [
        PolygonObstacle("right tip", ((h, 0.0), (h + k, -k), (h + 2 * k, 0.0), (h + k, k))),
        _rect("wall right", h + 2 * k - 0.5, -1, 400, 1),
    ]
    if disc:
        obstacles += [CircleObstacle("disc", (-h - 2.0, 0.0), 2.0), _rect("wall left", -400, -1, -h - 2.0, 1)]
    else:
        obstacles += [
            PolygonObstacle("left tip", ((-h, 0.0), (-h - k, k), (-h - 2 * k, 0.0), (-h - k, -k))),
            _rect("wall left", -400, -1, -h - 2 * k + 0.5, 1),
        ]
    scene = Scene("tip-gap", (-120, -80, 120, 80), d, radius, obstacles=tuple(obstacles))
    x = {"none": 0.0, "left": -30.0, "right": 30.0}[wrap]
    return Floor(scene, ((x, -40.0 if wrap == "none" else -30.0), (x, 40.0 if wrap == "none" else 30.0)))


def bay_floor() -> Floor:
    """Issue 22, items 3 and 4: a dead-end bay of free width 2 r + 1 (d = 3,
    r = 10), opening downwards; S below it, W at the top of the bay's free
    space, E to the right. The issue's witness goes in, up one side, round a
    semicircle with W at its top, down the other side and out (269.25 u)."""
    d, r = 3.0, 10.0
    half = r + 0.5 + d  # wall faces at x = +-half
    top = 60.0  # the end wall's face
    obstacles = (
        _rect("l", -half - 20, 0, -half, top + 20),
        _rect("r", half, 0, half + 20, top + 20),
        _rect("end", -half - 20, top, half + 20, top + 20),
    )
    scene = Scene("bay", (-150, -150, 150, 150), d, r, obstacles=obstacles)
    route = ((0.0, -50.0), (0.0, top - d), (80.0, -20.0))
    return Floor(scene, route)


def door_floor(angle_deg: float = 35.0, width: float = 9.0) -> Floor:
    """Issue 22, "also found": a door ``width`` u wide in a wall 4 u thick,
    met at ``angle_deg`` from square (d = 3, r = 10): S below-left, G above."""
    t = math.radians(angle_deg)
    obstacles = (
        _rect("wall left", -120, 0, -width / 2, 4),
        _rect("wall right", width / 2, 0, 120, 4),
    )
    scene = Scene("door", (-120, -80, 120, 80), 3.0, 10.0, obstacles=obstacles)
    s = (-60 * math.sin(t), -60 * math.cos(t))
    return Floor(scene, (s, (10.0, 60.0)))


def zigzag_floor(width: float = 9.0, bends: Sequence[float] = (50.0, -100.0, 100.0, -50.0), leg: float = 40.0) -> Floor:
    """Issue 22, "also found": a corridor ``width`` u wide (2 d + 3 at d = 3)
    along a centre line of five legs of ``leg`` u turning by ``bends`` (degrees)
    at its four bends, each wall a strip 4 u thick beside it (r = 10)."""
    heading, p = 0.0, (0.0, 0.0)
    pts = [p]
    for b in (0.0, *bends):
        heading += math.radians(b)
        p = (p[0] + leg * math.cos(heading), p[1] + leg * math.sin(heading))
        pts.append(p)
    # Walls: each leg's two side strips, lengthened past the bends so they meet.
    obstacles: list[Obstacle] = []
    half = width / 2
    for i in range(len(pts) - 1):
        (ax, ay), (bx, by) = pts[i], pts[i + 1]
        ux, uy = (bx - ax) / leg, (by - ay) / leg
        nx, ny = -uy, ux
        ext = 0.0 if i == 0 else 12.0
        ext2 = 0.0 if i == len(pts) - 2 else 12.0
        a = (ax - ext * ux, ay - ext * uy)
        b = (bx + ext2 * ux, by + ext2 * uy)
        for side in (1.0, -1.0):
            o1, o2 = side * half, side * (half + 4)
            quad = (
                (a[0] + o1 * nx, a[1] + o1 * ny),
                (b[0] + o1 * nx, b[1] + o1 * ny),
                (b[0] + o2 * nx, b[1] + o2 * ny),
                (a[0] + o2 * nx, a[1] + o2 * ny),
            )
            obstacles.append(PolygonObstacle(f"wall {i} {side:+.0f}", quad))
    xs = [q[0] for ob in obstacles for q in ob.vertices]  # type: ignore[union-attr]
    ys = [q[1] for ob in obstacles for q in ob.vertices]  # type: ignore[union-attr]
    bounds = (min(xs) - 20, min(ys) - 20, max(xs) + 20, max(ys) + 20)
    scene = Scene("zigzag", bounds, 3.0, 10.0, obstacles=tuple(obstacles))
    return Floor(scene, (pts[0], pts[-1]))


# ------------------------------------------------------------------ witness


@dataclass(frozen=True)
class Manoeuvre:
    """One arc's candidate centres (u, shape (m, 2)) and its turn direction (+1 ccw)."""

    centres: np.ndarray
    orient: float


def ring_centres(anchor: Point, ring: float, count: int, lo: float = 0.0, hi: float = 2 * math.pi) -> np.ndarray:
    """``count`` centres on the circle of radius ``ring`` (u) about ``anchor``, angles ``lo`` to ``hi`` (rad)."""
    t = np.linspace(lo, hi, count, endpoint=hi - lo < 2 * math.pi - 1e-12)
    return np.stack([anchor[0] + ring * np.cos(t), anchor[1] + ring * np.sin(t)], axis=1)


def box_centres(centre: Point, half: float, count: int) -> np.ndarray:
    """A ``count`` x ``count`` grid of centres within ``half`` (u) of ``centre``."""
    t = np.linspace(-half, half, count)
    gx, gy = np.meshgrid(centre[0] + t, centre[1] + t)
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


def _tangent(c1: np.ndarray, r1: float, s1: float, c2: np.ndarray, r2: float, s2: float):
    """Tangent from oriented circle 1 to oriented circle 2 (radius 0: a point):
    its two ends and length, or None. ``D = u (L + i k)``, ``k = s2 r2 - s1 r1``."""
    dz = complex(c2[0] - c1[0], c2[1] - c1[1])
    k = s2 * r2 - s1 * r1
    disc = abs(dz) ** 2 - k * k
    if disc < -1e-9 or abs(dz) == 0:
        return None
    L = math.sqrt(max(disc, 0.0))
    u = dz / complex(L, k)
    n = complex(-u.imag, u.real)
    p1 = complex(c1[0], c1[1]) - s1 * r1 * n
    p2 = complex(c2[0], c2[1]) - s2 * r2 * n
    return (p1.real, p1.imag), (p2.real, p2.imag), L


def _sweep(c: np.ndarray, p_in: Point, p_out: Point, s: float) -> tuple[float, float]:
    a = math.atan2(p_in[1] - c[1], p_in[0] - c[0])
    b = math.atan2(p_out[1] - c[1], p_out[0] - c[0])
    sw = (b - a) % (2 * math.pi) if s > 0 else (a - b) % (2 * math.pi)
    return a, sw


def _build(start: Point, goal: Point, centres: Sequence[np.ndarray], orients: Sequence[float], r: float):
    """The path S -> arcs -> G on these centres, or None; its length."""
    stops = [(np.asarray(start, dtype=float), 0.0, 1.0)]
    stops += [(c, r, o) for c, o in zip(centres, orients)]
    stops.append((np.asarray(goal, dtype=float), 0.0, 1.0))
    lines = []
    for (c1, r1, s1), (c2, r2, s2) in itertools.pairwise(stops):
        t = _tangent(c1, r1, s1, c2, r2, s2)
        if t is None:
            return None
        lines.append(t)
    segs: list = []
    total = 0.0
    for i, (p1, p2, L) in enumerate(lines):
        if i > 0:
            c, _, s = stops[i]
            a, sw = _sweep(c, lines[i - 1][1], p1, s)
            if sw > 2 * math.pi - 1e-9:
                sw = 0.0
            if sw * r > 1e-9:
                segs.append(Arc((float(c[0]), float(c[1])), r, a, s * sw))
            total += r * sw
        if L > 1e-9:
            segs.append(Line(p1, p2))
        total += L
    return Path(tuple(segs)), total


def _best_checked(scene: Scene, route, manoeuvres: Sequence[Manoeuvre], r: float, budget: int):
    """The shortest candidate the checker passes: (length, centres) or (inf, None)."""
    start, goal = route[0], route[-1]
    sets = [m.centres for m in manoeuvres]
    orients = [m.orient for m in manoeuvres]
    cands = []
    for idx in itertools.product(*(range(len(s)) for s in sets)):
        centres = [sets[k][i] for k, i in enumerate(idx)]
        built = _build(start, goal, centres, orients, r)
        if built is not None:
            cands.append((built[1], idx))
    cands.sort(key=lambda c: c[0])
    for length, idx in cands[:budget]:
        centres = [sets[k][i] for k, i in enumerate(idx)]
        path, _ = _build(start, goal, centres, orients, r)  # type: ignore[misc]
        if check_path(path, scene, route).ok:
            return length, centres, path
    return math.inf, None, None


@dataclass(frozen=True)
class WitnessResult:
    """The witness's best checked length (u, inf if none) and path."""

    length: float
    path: Path | None


def manoeuvre_witness(
    scene: Scene,
    route: Sequence[Point],
    manoeuvres: Sequence[Manoeuvre],
    *,
    rounds: int = 4,
    shrink: float = 0.25,
    local: int = 7,
    budget: int = 400,
) -> WitnessResult:
    """Brute force over ``manoeuvres`` (one set of centres per arc, in
    order), then ``rounds`` of finer boxes (``local`` x ``local`` centres,
    ``shrink`` times the last spacing) about each centre of the best, each
    round's best checked by :func:`check_path`. Radius: the scene's minimum."""
    r = scene.min_turn_radius
    length, centres, path = _best_checked(scene, route, manoeuvres, r, budget)
    if centres is None:
        return WitnessResult(math.inf, None)
    spacing = []
    for m in manoeuvres:
        c = m.centres
        spacing.append(float(np.min(np.hypot(*(c[1:] - c[:-1]).T))) if len(c) > 1 else 1.0)
    for _ in range(rounds):
        spacing = [s * shrink * (local - 1) / 2 for s in spacing]
        sets = [
            Manoeuvre(box_centres((float(c[0]), float(c[1])), s, local), m.orient)
            for c, s, m in zip(centres, spacing, manoeuvres)
        ]
        sets = [Manoeuvre(np.vstack([s.centres, c[None, :]]), s.orient) for s, c in zip(sets, centres)]
        got = _best_checked(scene, route, sets, r, budget)
        if got[1] is not None and got[0] <= length:
            length, centres, path = got
        spacing = [s / ((local - 1) / 2) for s in spacing]
    return WitnessResult(length, path)
