"""Brute-force and closed-form witnesses for planning from a pose (issue 25).

:func:`dubins_point` is Dubins' shortest path from a pose to a point (the end
heading free) on an empty plane, in closed form and written apart from the
planner: with the turning radius ``r``, the best path is a turn and a straight
line (CS) or a turn one way and then the other (CC) (Bui, Souères, Boissonnat
and Laumond, 1994), so the least of those four families (two sides each) is
the optimum.

:func:`pose_witness` gives checked paths on a floor with obstacles: a first
arc (side, radius on a dense grid, sweep in closed form) and the straight
tangent from it to the goal, or to a corner's clearance circle (radius the
clearance, which is no tighter than the robot turns on the floors it is used
on), round it and straight on to the goal, or to a second corner and then the
goal. Only the candidates shorter than a given bound are checked, by the
independent checker (:func:`arcpath.planner.checker.check_path`), start
heading included: a checked one is a drivable path from the pose, and the
planner must never be longer.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from arcpath.planner.checker import check_path
from arcpath.planner.geometry import Arc, Line, Path, Point
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene

__all__ = ["WitnessPath", "dubins_point", "pose_witness"]

TAU = 2 * math.pi


def _ccw(a: float, b: float) -> float:
    return (b - a) % TAU


def _sweep(a: float, b: float, turn: float) -> float:
    """Angle swept from polar angle ``a`` to ``b`` turning ``turn`` (+1 ccw, -1 cw)."""
    s = _ccw(a, b) if turn > 0 else _ccw(b, a)
    return 0.0 if s > TAU - 1e-12 else s


def _centre(p: Point, heading: float, r: float, turn: float) -> Point:
    return (p[0] - turn * r * math.sin(heading), p[1] + turn * r * math.cos(heading))


def dubins_point(p: Point, heading: float, goal: Point, r: float) -> float:
    """Length (u) of the shortest path of curvature at most 1/``r`` from ``p``
    leaving along ``heading`` (rad) to ``goal`` (any end heading), no obstacles."""
    best = math.inf
    for turn in (1.0, -1.0):
        c = _centre(p, heading, r, turn)
        a0 = math.atan2(p[1] - c[1], p[0] - c[0])
        dx, dy = goal[0] - c[0], goal[1] - c[1]
        dist = math.hypot(dx, dy)
        # CS: the tangent from the circle to the goal, left in the turn's direction.
        if dist >= r:
            line = math.sqrt(max(dist * dist - r * r, 0.0))
            # The touching point T: |T - c| = r and (goal - T) along the turn's
            # direction of travel at T, perpendicular to T - c.
            t_angle = math.atan2(dy, dx) - turn * math.acos(min(r / dist, 1.0))
            best = min(best, r * _sweep(a0, t_angle, turn) + line)
        # CC: a second circle of radius r through the goal touching the first.
        if r <= dist <= 3 * r:
            along = (4 * r * r - r * r + dist * dist) / (2 * dist)
            h = math.sqrt(max(4 * r * r - along * along, 0.0))
            ux, uy = dx / dist, dy / dist
            for sgn in (1.0, -1.0):
                c2 = (c[0] + along * ux - sgn * h * uy, c[1] + along * uy + sgn * h * ux)
                touch = math.atan2(c2[1] - c[1], c2[0] - c[0])
                s1 = _sweep(a0, touch, turn)
                s2 = _sweep(touch + math.pi, math.atan2(goal[1] - c2[1], goal[0] - c2[0]), -turn)
                best = min(best, r * (s1 + s2))
    return best


@dataclass(frozen=True, slots=True)
class WitnessPath:
    """A checked witness: its length (u), or inf, and the path."""

    length: float
    path: Path | None
    tried: int
    checked: int


def _tangent(c1: Point, r1: float, t1: float, c2: Point, r2: float, t2: float):
    """The common tangent leaving circle 1 (turning ``t1``) for circle 2 (``t2``;
    radius 0: a point): (p1, p2) or None."""
    dx, dy = c2[0] - c1[0], c2[1] - c1[1]
    d2 = dx * dx + dy * dy
    # Signed offsets of the line from each centre, towards the left of travel.
    k = t2 * r2 - t1 * r1
    if d2 <= k * k or d2 == 0:
        return None
    length = math.sqrt(d2 - k * k)
    # (dx, dy) = length u + k n, n the left normal of the direction of travel u
    ux = (dx * length + dy * k) / d2
    uy = (dy * length - dx * k) / d2
    nx, ny = -uy, ux  # left normal
    p1 = (c1[0] - t1 * r1 * nx, c1[1] - t1 * r1 * ny)
    p2 = (c2[0] - t2 * r2 * nx, c2[1] - t2 * r2 * ny)
    return p1, p2


def _features(scene: Scene) -> list[tuple[Point, float]]:
    """The clearance circles a shortest path may wrap: one per polygon vertex
    (radius the clearance) and per disc (its radius plus the clearance)."""
    d = scene.clearance
    out = []
    for ob in scene.obstacles:
        if isinstance(ob, CircleObstacle):
            out.append((ob.center, ob.radius + d))
        else:
            assert isinstance(ob, PolygonObstacle)
            out += [(v, d) for v in ob.vertices]
    return out


def _arc(c: Point, r: float, a_from: float, a_to: float, turn: float) -> tuple[Arc | None, float]:
    s = _sweep(a_from, a_to, turn)
    return (Arc(c, r, a_from, turn * s) if s * r > 1e-9 else None), s * r


def _grown(scene: Scene):
    """The obstacles grown by ``clearance - 1e-3`` (shapely's buffer, which lies
    inside the true grown shape), as one prepared geometry (None: no obstacles)."""
    import shapely

    d = scene.clearance - 1e-3
    shapes = []
    for ob in scene.obstacles:
        if isinstance(ob, CircleObstacle):
            shapes.append(shapely.Point(ob.center).buffer(ob.radius + d, quad_segs=32))
        else:
            shapes.append(shapely.Polygon(ob.vertices).buffer(d, quad_segs=32))
    if not shapes:
        return None
    grown = shapely.union_all(shapes)
    shapely.prepare(grown)
    return grown


def _blocked(scene: Scene, grown, lines: list[tuple[Point, Point]]) -> list[bool]:
    """True where a line certainly breaks the clearance: it meets ``grown``
    (:func:`_grown`) or leaves the floor. A pre-filter; the checker decides."""
    import numpy as np
    import shapely

    if not lines:
        return []
    arr = np.array(lines, dtype=float)
    hit = shapely.intersects(shapely.linestrings(arr), grown) if grown is not None else np.zeros(len(lines), bool)
    xmin, ymin, xmax, ymax = scene.bounds
    out = (arr[..., 0] < xmin - 1e-6).any(axis=1) | (arr[..., 0] > xmax + 1e-6).any(axis=1)
    out |= (arr[..., 1] < ymin - 1e-6).any(axis=1) | (arr[..., 1] > ymax + 1e-6).any(axis=1)
    return (hit | out).tolist()


def pose_witness(
    scene: Scene,
    start: Point,
    heading: float,
    goal: Point,
    bound: float,
    radii: tuple[float, ...],
    *,
    corners: int = 2,
) -> WitnessPath:
    """The shortest checked path from the pose shorter than ``bound`` (u)
    among: a first arc (each side, each of ``radii`` u), the tangent from it
    to the goal or to a clearance circle, up to ``corners`` (0-2) clearance
    circles each wrapped either way and joined by tangents, then a line to
    the goal. inf when none is shorter and checks out."""
    feats = _features(scene)
    grown = _grown(scene)
    nodes = [(c, r, t) for c, r in feats for t in (1.0, -1.0)]
    goal_node = (goal, 0.0, 1.0)
    # Tangents between clearance circles and into the goal: once.
    keys, lines = [], []
    for i, a in enumerate(nodes):
        t = _tangent(*a, *goal_node)
        if t is not None:
            keys.append((i, -1))
            lines.append(t)
        if corners >= 2:
            for j, b in enumerate(nodes):
                if a[0] == b[0]:
                    continue
                t = _tangent(*a, *b)
                if t is not None:
                    keys.append((i, j))
                    lines.append(t)
    free = {k: ln for k, ln, bad in zip(keys, lines, _blocked(scene, grown, lines)) if not bad}
    after: dict[int, list[int]] = {}
    for i, j in free:
        if j >= 0:
            after.setdefault(i, []).append(j)
    cands: list[tuple[float, list]] = []
    tried = 0
    for r in radii:
        for turn in (1.0, -1.0):
            c0 = _centre(start, heading, r, turn)
            pose = (c0, r, turn)
            first_keys, first_lines = [], []
            for i, b in enumerate([goal_node] + (nodes if corners >= 1 else [])):
                t = _tangent(*pose, *b)
                if t is not None:
                    first_keys.append(i - 1)
                    first_lines.append(t)
            firsts = {
                k: ln for k, ln, bad in zip(first_keys, first_lines, _blocked(scene, grown, first_lines)) if not bad
            }
            chains = [[k] for k in firsts if k < 0 or (k, -1) in free]
            if corners >= 2:
                chains += [[k, j] for k in firsts if k >= 0 for j in after.get(k, ()) if (j, -1) in free]
            for chain in chains:
                tried += 1
                circles = [pose] + [nodes[k] for k in chain if k >= 0] + [goal_node]
                seq = [firsts[chain[0]]]
                for a, b in itertools.pairwise(chain):
                    seq.append(free[(a, b)])
                if chain[-1] >= 0:
                    seq.append(free[(chain[-1], -1)])
                segs: list = []
                length = 0.0
                prev_end = start
                for k, (cc, rr, tt) in enumerate(circles[:-1]):
                    p1, p2 = seq[k]
                    a_in = math.atan2(prev_end[1] - cc[1], prev_end[0] - cc[0])
                    arc, arc_len = _arc(cc, rr, a_in, math.atan2(p1[1] - cc[1], p1[0] - cc[0]), tt)
                    if arc is not None:
                        segs.append(arc)
                    if math.dist(p1, p2) > 1e-9:
                        segs.append(Line(p1, p2))
                    length += arc_len + math.dist(p1, p2)
                    prev_end = p2
                if length < bound and segs:
                    cands.append((length, segs))
    cands.sort(key=lambda item: item[0])
    checked = 0
    for length, segs in cands:
        checked += 1
        path = Path(tuple(segs))
        if check_path(path, scene, (start, goal), start_heading=heading).ok:
            return WitnessPath(length, path, tried, checked)
    return WitnessPath(math.inf, None, tried, checked)
