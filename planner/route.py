"""Routes through waypoints, and paths of least time, over the tangent graph.

The robot cannot stop or turn on the spot, so it passes each intermediate
waypoint on an arc of some radius ``rho >= r_min`` whose centre lies at a free
angle ``phi`` from the waypoint. Three steps find the best route:

1. **Topology, globally.** Each waypoint gets a ring of candidate turning
   circles (``phi`` on a grid, both turn directions). A dynamic programme over
   the route's legs, one multi-source search per leg, gives the cheapest
   route through every candidate of the last waypoint.
2. **Placement, locally** (:mod:`planner.refine`). For the best few distinct topologies (which
   circles are wrapped, in which direction) the continuous placements are
   optimised jointly with L-BFGS-B on a closed-form cost: the waypoint
   circles' ``phi`` and ``rho`` and, for the time objective, each corner's
   turning radius and the direction its centre is set back from the corner.
3. **Validation.** A refined route is kept only if every segment still keeps
   the clearance exactly; otherwise its unrefined version stands.

For the time objective the static graph offers several radii at each corner
(a larger radius is driven faster but is longer), so step 1 already weighs
speed against length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .errors import NoPathError
from .geometry import Line, Path, Point
from .graph import Circle, TangentGraph, build_graph
from .refine import Stop, refine_stops
from .scene import Scene
from .search import CostModel, SearchResult, Terminal, search
from .tangents import TWO_PI
from .tolerances import GEOMETRY_TOL

__all__ = ["RouteParams", "as_stops", "chain_stops", "circle_terminals", "graph_for", "plan_path", "ring_layers"]

@dataclass(frozen=True, slots=True)
class RouteParams:
    """How hard the route search tries.

    Attributes
    ----------
    waypoint_angles : number of candidate centre angles ``phi`` per waypoint
    candidates : distinct topologies refined in step 2
    time_radius_steps : extra corner radii (u above the smallest) offered for the time objective
    waypoint_time_radii : waypoint circle radii (u above the smallest) for the time objective
    max_radius_gain : largest radius increase (u) the refinement may choose
    """

    waypoint_angles: int = 24
    candidates: int = 4
    time_radius_steps: tuple[float, ...] = (0.0, 2.5)
    waypoint_time_radii: tuple[float, ...] = (2.0, 3.0)
    max_radius_gain: float = 40.0

    def __post_init__(self) -> None:
        if self.waypoint_angles < 4:
            raise ValueError(f"waypoint_angles must be >= 4, got {self.waypoint_angles}")
        if self.candidates < 1:
            raise ValueError(f"candidates must be >= 1, got {self.candidates}")
        if any(r < 0 for r in self.time_radius_steps + self.waypoint_time_radii):
            raise ValueError("radius steps must be >= 0")


def graph_for(scene: Scene, objective: str, params: RouteParams | None = None,
              points: tuple[Point, ...] | None = None) -> TangentGraph:
    """The static tangent graph suited to ``objective``, holding the turning
    circles through route ``points`` (u; default: the scene's named points)
    that turns wider than the clearance need (:func:`planner.graph.point_contact_circles`)."""
    params = params if params is not None else RouteParams()
    points = tuple(p for _, p in scene.points) if points is None else points
    if objective == "time":
        base = max(scene.clearance, scene.min_turn_radius)
        return build_graph(scene, tuple(base + r for r in params.time_radius_steps), points=points)
    return build_graph(scene, points=points)


# ---------------------------------------------------------------- topology


def _waypoint_circles(w: Point, radii: tuple[float, ...], n_angles: int) -> list[Circle]:
    out = []
    for rho in radii:
        for k in range(n_angles):
            phi = TWO_PI * k / n_angles
            c = (w[0] + rho * math.cos(phi), w[1] + rho * math.sin(phi))
            out.append(Circle(c, rho, "waypoint", -1, w))
    return out


def _waypoint_angle(c: Circle) -> float:
    w = c.anchor
    assert w is not None, "a waypoint circle is anchored at its waypoint"
    return math.atan2(w[1] - c.center[1], w[0] - c.center[0])


def circle_terminals(circles: list[Circle], flip: bool = False) -> list[Terminal]:
    """Both turn directions on each waypoint circle, entered or left at the waypoint."""
    out = []
    for i, c in enumerate(circles):
        if c.radius == 0:
            out.append(Terminal(i, 1.0, 0.0))
            continue
        for o in (1.0, -1.0):
            out.append(Terminal(i, -o if flip else o, _waypoint_angle(c)))
    return out


def chain_stops(res: SearchResult, ti: int, n_static: int) -> list[tuple[Circle, float]]:
    """Circles and orientations of the best path into target ``ti``, source and target included."""
    chain = res.chains[ti]
    t, circles = res.tangents, res.circles
    first = chain[0]
    out = [(circles[int(t.frm[first])], float(t.s_from[first]))]
    out += [(circles[int(t.to[e])], float(t.s_to[e])) for e in chain]
    return out


def as_stops(pairs: list[tuple[Circle, float]]) -> list[Stop]:
    out = []
    for k, (c, o) in enumerate(pairs):
        if k == 0 or k == len(pairs) - 1:
            out.append(Stop(c, 1.0, None, point=True))
        elif c.kind == "waypoint" or (c.kind == "point" and c.radius == 0):
            out.append(Stop(c, o, c.anchor))
        else:
            out.append(Stop(c, o))
    return out


def _topologies(graph: TangentGraph, layers: list[list[Circle]], cost: CostModel, k: int):
    """The ``k`` best distinct topologies on the candidate circles: (stops, cost).

    Forward searches carry the dynamic programme up to the last waypoint; one
    search from the goal, backwards, prices the last leg from each of its
    candidates, so every candidate gets its best complete route.
    """
    n_static = len(graph.circles)
    legs = []
    prev = None
    for i in range(len(layers) - 2):
        a, b = layers[i], layers[i + 1]
        srcs = [replace(s, cost=float(prev[j])) for j, s in enumerate(circle_terminals(a))] if prev is not None else circle_terminals(a)
        keep = [j for j, s in enumerate(srcs) if math.isfinite(s.cost)]
        tgts = [replace(t, circle=t.circle + len(a)) for t in circle_terminals(b)]
        res = search(graph, a + b, [srcs[j] for j in keep], tgts, cost)
        legs.append((res, keep))
        prev = res.cost
    last, goal = layers[-2], layers[-1]
    back_targets = [replace(t, circle=t.circle + len(goal)) for t in circle_terminals(last, flip=True)]
    back = search(graph, goal + last, circle_terminals(goal), back_targets, cost, stop_at_first=len(back_targets) == 1)
    total = back.cost if prev is None else prev + back.cost
    out: list[tuple[list[Stop], float]] = []
    seen: set[tuple] = set()
    for ti in np.argsort(total, kind="stable"):
        if not np.isfinite(total[ti]) or len(out) >= k:
            break
        rev = chain_stops(back, int(ti), n_static)
        pairs = [(c, -o) for c, o in reversed(rev)]
        j = int(ti)
        for res, keep in reversed(legs):
            fwd = chain_stops(res, j, n_static)
            pairs = fwd[:-1] + pairs
            j = keep[int(res.source[j])]
        stops = as_stops(pairs)
        sig = _signature(stops)
        if sig not in seen:
            seen.add(sig)
            out.append((stops, float(total[ti])))
    return out


def _signature(stops: list[Stop]) -> tuple:
    """What makes two topologies the same: the anchors wrapped and the turn
    directions, whatever the radius or the waypoint circle's centre angle."""
    return tuple((s.circle.anchor, s.orient) for s in stops)


# ---------------------------------------------------------------- entry point


def ring_layers(scene: Scene, points: list[Point], objective: str, params: RouteParams) -> list[list[Circle]]:
    """Candidate circles per route point: the ends as points, each waypoint a
    ring of turning circles through it (or the point itself when turns are free)."""
    base = scene.min_turn_radius
    if objective == "time":
        radii = tuple(max(base, scene.clearance) + r for r in params.waypoint_time_radii)
    else:
        radii = (base,)
    layers: list[list[Circle]] = [[Circle(points[0], 0.0, "point", -1, points[0])]]
    for w in points[1:-1]:
        if base == 0 and objective == "length":
            layers.append([Circle(w, 0.0, "point", -1, w)])
        else:
            layers.append(_waypoint_circles(w, radii, params.waypoint_angles))
    layers.append([Circle(points[-1], 0.0, "point", -1, points[-1])])
    return layers


def plan_path(graph: TangentGraph, points: list[Point], objective: str, params: RouteParams | None = None) -> Path:
    """Best path through ``points`` in order for ``objective`` (``"length"`` or ``"time"``).

    Raises :class:`NoPathError` if some leg cannot be driven.
    """
    params = params if params is not None else RouteParams()
    scene = graph.scene
    cost = CostModel.for_scene(scene, objective)
    points = [(float(p[0]), float(p[1])) for p in points]
    # A point repeated back to back is visited once: the robot is already there.
    points = [p for k, p in enumerate(points) if k == 0 or math.dist(p, points[k - 1]) > GEOMETRY_TOL]
    if len(points) == 1:
        return Path((Line(points[0], points[0]),))
    layers = ring_layers(scene, points, objective, params)
    candidates = _topologies(graph, layers, cost, params.candidates)
    if not candidates:
        raise NoPathError()
    best: tuple[float, Path] | None = None
    for stops, _ in candidates:
        c, p = refine_stops(graph, stops, cost, params.max_radius_gain, math.inf if best is None else best[0])
        if best is None or c < best[0]:
            best = (c, p)
    assert best is not None
    return best[1]
