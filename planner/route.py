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
   optimised jointly with a projected L-BFGS (:mod:`planner.minimize`) on a closed-form cost: the waypoint
   circles' ``phi`` and ``rho`` and, for the time objective, each corner's
   turning radius and the direction its centre is set back from the corner.
3. **Validation.** A refined route is kept only if every segment still keeps
   the clearance exactly; otherwise the placements are optimised again with
   each segment's clearance as a constraint, and failing that the unrefined
   version stands.

For the time objective the static graph offers several radii at each corner
(a larger radius is driven faster but is longer), so step 1 already weighs
speed against length.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from .errors import NoPathError
from .geometry import Line, Path, Point
from .graph import (
    Circle,
    FreeArcs,
    TangentGraph,
    TangentTable,
    build_graph,
    free_arcs_bulk,
    waypoint_contact_circles,
)
from .pose import POSE_KINDS, cc_paths, no_pose_path, pose_circles, pose_radii
from .refine import Stop, refine_stops
from .scene import Scene
from .search import CostModel, SearchResult, Terminal, search
from .speed import path_time
from .tangents import TWO_PI
from .tolerances import GEOMETRY_TOL

__all__ = [
    "RouteParams",
    "RoutePlan",
    "as_stops",
    "best_route",
    "chain_pairs",
    "chain_stops",
    "circle_terminals",
    "graph_for",
    "plan_path",
    "retime",
    "ring_layers",
]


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
    constrained : where the free optimum of a topology cuts the clearance,
        optimise again with each segment's clearance as a constraint (False:
        keep the unrefined placement, as before issue 12; for measuring the gain)
    merge : plan on the union of polygons that touch or overlap
        (:func:`planner.merge.merged_scene`, the same free space; False: on
        the obstacles as written, for measuring the gain)
    """

    waypoint_angles: int = 24
    candidates: int = 4
    time_radius_steps: tuple[float, ...] = (0.0, 2.5)
    waypoint_time_radii: tuple[float, ...] = (2.0, 3.0)
    max_radius_gain: float = 40.0
    constrained: bool = True
    merge: bool = True

    def __post_init__(self) -> None:
        if self.waypoint_angles < 4:
            raise ValueError(f"waypoint_angles must be >= 4, got {self.waypoint_angles}")
        if self.candidates < 1:
            raise ValueError(f"candidates must be >= 1, got {self.candidates}")
        if any(r < 0 for r in self.time_radius_steps + self.waypoint_time_radii):
            raise ValueError("radius steps must be >= 0")


def graph_for(
    scene: Scene,
    objective: str,
    params: RouteParams | None = None,
    points: tuple[Point, ...] | None = None,
    arc_cache: dict | None = None,
) -> TangentGraph:
    """The static tangent graph suited to ``objective``, holding the turning
    circles through route ``points`` (u; default: the scene's named points)
    that turns wider than the clearance need (:func:`planner.graph.point_contact_circles`);
    ``arc_cache``: see :func:`planner.graph.build_graph`."""
    params = params if params is not None else RouteParams()
    points = tuple(p for _, p in scene.points) if points is None else points
    if objective == "time":
        base = max(scene.clearance, scene.min_turn_radius)
        radii = tuple(base + r for r in params.time_radius_steps)
        return build_graph(scene, radii, points=points, merge=params.merge, arc_cache=arc_cache)
    return build_graph(scene, points=points, merge=params.merge, arc_cache=arc_cache)


# ---------------------------------------------------------------- topology


def _waypoint_circles(w: Point, radii: tuple[float, ...], n_angles: int, start: float = 0.0) -> list[Circle]:
    """A ring of ``n_angles`` turning circles through ``w`` per radius (u), centre angles from ``start`` (rad)."""
    out = []
    for rho in radii:
        for k in range(n_angles):
            phi = start + TWO_PI * k / n_angles
            c = (w[0] + rho * math.cos(phi), w[1] + rho * math.sin(phi))
            out.append(Circle(c, rho, "waypoint", -1, w))
    return out


def _waypoint_angle(c: Circle) -> float:
    w = c.anchor
    assert w is not None, "a waypoint circle is anchored at its waypoint"
    return math.atan2(w[1] - c.center[1], w[0] - c.center[0])


def circle_terminals(circles: list[Circle], flip: bool = False) -> list[Terminal]:
    """Both turn directions on each waypoint circle, entered or left at the
    waypoint; a start pose's circle (:mod:`planner.pose`) in its one direction."""
    out = []
    for i, c in enumerate(circles):
        if c.radius == 0:
            out.append(Terminal(i, 1.0, 0.0))
            continue
        for o in (POSE_KINDS[c.kind],) if c.kind in POSE_KINDS else (1.0, -1.0):
            out.append(Terminal(i, -o if flip else o, _waypoint_angle(c)))
    return out


def chain_stops(res: SearchResult, ti: int, n_static: int) -> list[tuple[Circle, float]]:
    """Circles and orientations of the best path into target ``ti``, source and target included."""
    return chain_pairs(res.chains[ti], res.tangents, res.circles)


def chain_pairs(chain: list[int], t: TangentTable, circles: list[Circle]) -> list[tuple[Circle, float]]:
    """Circles and orientations along a chain of tangents, the first circle left and each joined."""
    first = chain[0]
    out = [(circles[int(t.frm[first])], float(t.s_from[first]))]
    out += [(circles[int(t.to[e])], float(t.s_to[e])) for e in chain]
    return out


def as_stops(pairs: list[tuple[Circle, float]]) -> list[Stop]:
    out = []
    for k, (c, o) in enumerate(pairs):
        if k == 0 and c.kind in POSE_KINDS:
            out.append(Stop(c, o, c.anchor, pose=True))
        elif k == 0 or k == len(pairs) - 1:
            out.append(Stop(c, 1.0, None, point=True))
        elif c.kind == "waypoint" or (c.kind == "point" and c.radius == 0):
            out.append(Stop(c, o, c.anchor))
        else:
            out.append(Stop(c, o))
    return out


def _feasible(terminals: list[Terminal], free: list[FreeArcs]) -> list[int]:
    """Indices of the terminals whose angle lies on their circle's free arcs
    (no path ends at, or leaves from, a blocked waypoint angle)."""
    out = []
    for i, t in enumerate(terminals):
        f = free[t.circle]
        if f.whole or f.interval_of(np.array([t.angle]))[0][0] >= 0:
            out.append(i)
    return out


def _leg(
    graph: TangentGraph,
    extra: list[Circle],
    free: list[FreeArcs],
    sources: list[Terminal],
    targets: list[Terminal],
    cost: CostModel,
    cutoff: float,
    slack: float,
    *,
    stop_at_first: bool = False,
    stop_when=None,
) -> SearchResult:
    """:func:`search` on the targets that can be reached at all (feasible,
    and not priced at inf), its result given for every target (inf for the
    others); ``stop_when`` gets every target's index."""
    ok = [i for i in _feasible(targets, free) if math.isfinite(targets[i].cost)]
    when = None if stop_when is None else (lambda ti, chain, q: stop_when(ok[ti], chain, q))
    res = search(
        graph,
        extra,
        sources,
        [targets[i] for i in ok],
        cost,
        cutoff=cutoff,
        slack=slack,
        extra_free=free,
        stop_at_first=stop_at_first,
        stop_when=when,
    )
    return _for_every_target(res, ok, targets)


def _go_on(res: SearchResult, cutoff: float) -> SearchResult:
    """Leg search ``res``, stopped at its limit, gone on to ``cutoff``
    (:attr:`SearchResult.resume`): what a new search with that cutoff gives."""
    assert res.resume is not None, "only a resumable search goes on"
    return res.resume(cutoff)


def _for_every_target(res: SearchResult, ok: list[int], targets: list[Terminal]) -> SearchResult:
    """``res``, a search on the targets ``ok`` of ``targets``, given for every target (inf for the others)."""
    if len(ok) == len(targets):
        return res
    full = np.full(len(targets), np.inf)
    paid = None if res.paid is None else np.full(len(targets), np.inf)
    src = np.full(len(targets), -1, dtype=int)
    chains: list = [None] * len(targets)
    for k, i in enumerate(ok):
        full[i], src[i], chains[i] = res.cost[k], res.source[k], res.chains[k]
        if paid is not None and res.paid is not None:
            paid[i] = res.paid[k]
    go_on = res.resume
    resume = None if go_on is None else (lambda cutoff: _for_every_target(go_on(cutoff), ok, targets))
    return replace(res, cost=full, source=src, chains=chains, targets=list(targets), resume=resume, paid=paid)


def _repriced(back: SearchResult, priced: list[Terminal]) -> SearchResult | None:
    """What the backward search would give with its targets priced ``priced``
    instead, when ``back`` (that search with other prices, given for every
    target) ran to the end: each target's best path does not depend on its
    price, so each costs its path alone plus its new price, to the bit, and
    the search with a ``stop_when`` would have settled the same cheapest ones
    first. None when ``back`` stopped short (its frontier finite) or a target
    priced now was not before (its path was never looked for)."""
    if back.paid is None or back.frontier != math.inf:
        return None
    was = [math.isfinite(t.cost) for t in back.targets]
    now = [math.isfinite(t.cost) for t in priced]
    if any(n and not w for w, n in zip(was, now)):
        return None
    cost = np.array([p + t.cost if n else math.inf for p, t, n in zip(back.paid, priced, now)], dtype=float)
    paid = np.where(now, back.paid, np.inf)
    src = np.where(now, back.source, -1)
    chains = [c if n else None for c, n in zip(back.chains, now)]
    return replace(back, cost=cost, paid=paid, source=src, chains=chains, targets=list(priced), resume=None)


def _path_bounds(points: list[Point], cost: CostModel) -> list[float]:
    """Lower bounds on the cost from each route point to the end (straight lines at full speed)."""
    legs = [math.dist(points[m], points[m + 1]) for m in range(len(points) - 1)]
    return [float(cost.lower_bound(sum(legs[i:]))) for i in range(len(points))]


def _topologies(
    graph: TangentGraph,
    layers: list[list[Circle]],
    cost: CostModel,
    k: int,
    points: list[Point],
    *,
    bounded: bool = True,
):
    """The ``k`` best distinct topologies on the candidate circles: (stops, cost).

    Forward searches carry the dynamic programme up to the last waypoint; one
    search from the goal, backwards, prices the last leg from each of its
    candidates, so every candidate gets its best complete route.

    With ``bounded`` the searches stop early and are then proved enough. The
    backward search adds to each candidate what the forward searches found it
    costs, so candidates settle in order of their whole route's cost, and it
    stops once ``k`` distinct topologies are settled, at ``T``, the ``k``-th's
    cost. A forward leg search runs until a slack past its first target;
    :attr:`SearchResult.frontier` bounds what each unsettled target would cost,
    and a route through one costs at least that plus the straight-line bound
    of the rest: if that exceeds ``T`` it could not have been among the ``k``
    best. A leg where it does not is searched again (with the later legs,
    whose sources it feeds) up to the cutoff the bound asks for. The answer
    is the exhaustive one (``bounded=False``, tested against it).
    """
    n_static = len(graph.circles)
    scene = graph.scene
    frees = [free_arcs_bulk(layer, scene, graph.obstacles, graph.corners_of) for layer in layers]
    rest = _path_bounds(points, cost)
    n_legs = len(layers) - 2
    last, goal = layers[-2], layers[-1]
    back_targets = [replace(t, circle=t.circle + len(goal)) for t in circle_terminals(last, flip=True)]
    single = len(back_targets) == 1
    cutoffs = [math.inf if not bounded else -1.0] * n_legs  # -1: slack mode
    legs: list = [None] * n_legs
    redo_from = 0
    tight = False
    last_back: SearchResult | None = None

    def backward(targets: list[Terminal], **stop) -> SearchResult:
        """The last leg searched backwards, from the goal to ``targets``, unbounded."""
        return _leg(
            graph, goal + last, frees[-1] + frees[-2], circle_terminals(goal), targets, cost, math.inf, math.inf, **stop
        )

    for _ in range(3):
        prev = None if redo_from == 0 else legs[redo_from - 1][0].cost
        for i in range(redo_from, n_legs):
            if i == redo_from and legs[i] is not None and legs[i][0].resume is not None:
                # its sources are as before: go on with the same search
                legs[i] = (_go_on(legs[i][0], cutoffs[i]), legs[i][1])
                prev = legs[i][0].cost
                continue
            a, b = layers[i], layers[i + 1]
            srcs = circle_terminals(a)
            if prev is not None:
                srcs = [replace(s, cost=float(prev[j])) for j, s in enumerate(srcs)]
            keep = [j for j, s in enumerate(srcs) if math.isfinite(s.cost)]
            tgts = [replace(t, circle=t.circle + len(a)) for t in circle_terminals(b)]
            res = _leg(
                graph,
                a + b,
                frees[i] + frees[i + 1],
                [srcs[j] for j in keep],
                tgts,
                cost,
                *_cut(cutoffs[i], math.dist(points[i], points[i + 1]), cost, scene),
            )
            legs[i] = (res, keep)
            prev = res.cost
        prev = legs[-1][0].cost if n_legs else None
        if not bounded or single or prev is None:
            # (No waypoints but a start pose's several circles, planner.pose:
            # the cheapest, as for a start point.)
            back = backward(back_targets, stop_at_first=single or (bounded and prev is None))
            total = back.cost if prev is None else prev + back.cost
            return _select(legs, back, total, k, n_static)
        priced = [replace(t, cost=float(c)) for t, c in zip(back_targets, prev)]
        again = None if last_back is None else _repriced(last_back, priced)
        back = last_back = (
            again if again is not None else backward(priced, stop_when=_distinct(k, legs, len(goal), n_static))
        )
        out = _select(legs, back, back.cost, k, n_static)
        T = out[-1][1] if len(out) >= k else math.inf
        bad = [i for i in range(n_legs) if not _beyond(legs[i][0].frontier + rest[i + 1], T)]
        if bad and not tight and cost.objective == "length" and scene.min_turn_radius <= scene.clearance:
            # Straight lines were not enough: the shortest paths between the
            # later route points bound the rest far better (for length, with
            # turns no tighter than the clearance, the graph's shortest path
            # between two points is the shortest collision-free path there is,
            # so no route portion between them beats it).
            rest = _shortest_rest(graph, points, cost)
            tight = True
            bad = [i for i in range(n_legs) if not _beyond(legs[i][0].frontier + rest[i + 1], T)]
        if not bad:
            return out
        redo_from = bad[0]
        margin = 1e-9 * max(1.0, abs(T))
        for i in range(redo_from, n_legs):
            cutoffs[i] = T - rest[i + 1] + margin
    raise AssertionError("the bounded tour search did not settle")  # cutoffs from T always verify


def _shortest_rest(graph: TangentGraph, points: list[Point], cost: CostModel) -> list[float]:
    """Lower bounds on the length from each route point to the end: the sum
    of the shortest paths between consecutive points after it (the first leg,
    never asked for, gets 0)."""
    legs = [0.0]
    for m in range(1, len(points) - 1):
        ends = [Circle(points[m], 0.0, "point", -1, points[m]), Circle(points[m + 1], 0.0, "point", -1, points[m + 1])]
        res = search(graph, ends, [Terminal(0)], [Terminal(1)], cost, stop_at_first=True)
        legs.append(float(res.cost[0]))
    out = [0.0] * len(points)
    for i in range(len(points) - 2, -1, -1):
        out[i] = out[i + 1] + (legs[i] if i < len(legs) else 0.0)
    return out


def _distinct(k: int, legs: list, n_goal: int, n_static: int):
    """A ``stop_when`` for the backward search: true once ``k`` distinct
    topologies are among the candidates it has settled."""
    seen: set[tuple] = set()

    def stop(ti: int, chain: list[int], q) -> bool:
        rev = chain_pairs(chain, q.tangents, q.circles)
        seen.add(_signature(as_stops(_forward(legs, rev, ti, n_static))))
        return len(seen) >= k

    return stop


def _forward(legs: list, rev: list[tuple[Circle, float]], ti: int, n_static: int) -> list[tuple[Circle, float]]:
    """The whole route's (circle, orientation) pairs: the forward legs' best
    chains into last-layer candidate ``ti``, then ``rev``, the backward
    search's chain from the goal to it, turned round."""
    pairs = [(c, -o) for c, o in reversed(rev)]
    j = ti
    for res, keep in reversed(legs):
        fwd = chain_stops(res, j, n_static)
        pairs = fwd[:-1] + pairs
        j = keep[int(res.source[j])]
    return pairs


def _beyond(bound: float, T: float) -> bool:
    """Whether routes that cost at least ``bound`` cannot matter beside ``T``
    (an exhaustive search, bound inf, never leaves one out)."""
    return bound == math.inf or bound > T


def _cut(cutoff: float, length: float, cost: CostModel, scene: Scene) -> tuple[float, float]:
    """(cutoff, slack) for a leg search whose ends are ``length`` u apart: a
    given cutoff, or (-1) a first try that stops a slack past the first
    target it settles: 2 % of the leg plus a few turns."""
    if cutoff >= 0:
        return cutoff, math.inf
    turn = max(scene.clearance, scene.min_turn_radius, 1.0)
    return math.inf, float(cost.lower_bound(0.02 * length + 10 * turn))


def _select(legs: list, back: SearchResult, total: np.ndarray, k: int, n_static: int):
    """The ``k`` cheapest distinct topologies of the candidates, given the searches."""
    out: list[tuple[list[Stop], float]] = []
    seen: set[tuple] = set()
    for ti in np.argsort(total, kind="stable"):
        if not np.isfinite(total[ti]) or len(out) >= k:
            break
        stops = as_stops(_forward(legs, chain_stops(back, int(ti), n_static), int(ti), n_static))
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
    wide = base > scene.clearance + GEOMETRY_TOL
    for k, w in enumerate(points[1:-1], 1):
        if base == 0 and objective == "length":
            layers.append([Circle(w, 0.0, "point", -1, w)])
        elif wide:
            # Turns wider than the clearance: the ring starts from the
            # direction of the previous route point, and the circles through
            # the waypoint that touch a wall, a corner or a disc join it
            # (exact, where a bay or a passage leaves no ring angle room).
            prev = points[k - 1]
            start = math.atan2(prev[1] - w[1], prev[0] - w[0])
            ring = _waypoint_circles(w, radii, params.waypoint_angles, start)
            layers.append(ring + [c for rho in radii for c in waypoint_contact_circles(scene, w, rho)])
        else:
            layers.append(_waypoint_circles(w, radii, params.waypoint_angles))
    layers.append([Circle(points[-1], 0.0, "point", -1, points[-1])])
    return layers


@dataclass(frozen=True, slots=True)
class RoutePlan:
    """The best route found: its cost (u or s), the refined path, and the
    topology it refines (the route's stops, unrefined)."""

    cost: float
    path: Path
    stops: tuple[Stop, ...]


def best_route(
    graph: TangentGraph,
    points: list[Point],
    objective: str,
    params: RouteParams | None = None,
    *,
    bounded: bool = True,
    labels: Sequence[str] | None = None,
    start_heading: float | None = None,
) -> RoutePlan:
    """Best route through ``points`` in order for ``objective`` (``"length"`` or ``"time"``).

    ``start_heading`` (rad, counter-clockwise from +x; None: any) is the
    direction the route must leave its start in (:mod:`planner.pose`): the
    start's turning circles tangent to it replace the start point, and on a
    route of two points the closed-form turn-turn paths into the goal
    (:func:`planner.pose.cc_paths`) compete too. It is ignored when
    ``min_turn_radius`` is 0 (the robot turns on the spot).

    ``bounded=False`` runs every leg search to the end instead of stopping
    them early and proving that enough (the same answer, slower; for tests).
    ``labels`` name the points in a :class:`NoPathError` (default: their coordinates).

    Raises :class:`NoPathError` if no route is found: "no collision-free path"
    with the leg and the reason where the grown obstacles provably cut a leg
    (:func:`planner.diagnose.explain_no_path`), else "no path found" with the
    leg and what was searched.
    """
    params = params if params is not None else RouteParams()
    scene = graph.scene
    cost = CostModel.for_scene(scene, objective)
    points = [(float(p[0]), float(p[1])) for p in points]
    names = list(labels) if labels is not None else [f"{p[0]:g},{p[1]:g}" for p in points]
    # A point repeated back to back is visited once: the robot is already there.
    keep = [k for k, p in enumerate(points) if k == 0 or math.dist(p, points[k - 1]) > GEOMETRY_TOL]
    points, names = [points[k] for k in keep], [names[k] for k in keep]
    if len(points) == 1:
        return RoutePlan(0.0, Path((Line(points[0], points[0]),)), ())
    layers = ring_layers(scene, points, objective, params)
    posed = start_heading is not None and scene.min_turn_radius > 0
    if posed:
        assert start_heading is not None
        time_radii = tuple(max(scene.min_turn_radius, scene.clearance) + r for r in params.waypoint_time_radii)
        radii = pose_radii(scene, objective, time_radii)
        layers[0] = pose_circles(points[0], start_heading, radii)
    candidates = _topologies(graph, layers, cost, params.candidates, points, bounded=bounded)
    turns = []
    if posed and len(points) == 2:
        assert start_heading is not None
        # Only turn-turn paths cheaper than the best unrefined topology: the
        # refinement never makes one dearer.
        bound = min((c for _, c in candidates), default=math.inf) * (1 + 1e-9) + GEOMETRY_TOL
        turns = cc_paths(graph, points[0], start_heading, points[1], cost, radii, bound)
    if not candidates and not turns:
        if posed:
            assert start_heading is not None
            best_route(graph, points, objective, params, bounded=bounded, labels=names)  # the point's own reason
            raise no_pose_path(graph, points[0], names[0], names[-1], start_heading)
        raise _no_route(graph, points, names, objective, params)
    best: RoutePlan | None = None
    for stops, _ in candidates:
        c, p = refine_stops(
            graph,
            stops,
            cost,
            params.max_radius_gain,
            math.inf if best is None else best.cost,
            constrained=params.constrained,
        )
        if best is None or c < best.cost:
            best = RoutePlan(c, p, tuple(stops))
    for c, p in turns:
        if best is None or c < best.cost:
            best = RoutePlan(c, p, ())
    assert best is not None
    return best


def _no_route(
    graph: TangentGraph, points: list[Point], names: list[str], objective: str, params: RouteParams
) -> NoPathError:
    """The error for a route the search found nothing for, naming the leg."""
    from .diagnose import explain_no_path

    scene = graph.scene

    def leg_has_path(i: int) -> bool:
        try:
            best_route(graph, points[i : i + 2], objective, params, labels=names[i : i + 2])
        except NoPathError:
            return False
        return True

    turns = "any radius" if scene.min_turn_radius <= 0 else f"radius >= {scene.min_turn_radius:g}"
    searched = f"turns of {turns} on {len(graph.circles)} turning circles round corners and discs" + (
        f" and {params.waypoint_angles} per waypoint" if len(points) > 2 else ""
    )
    return explain_no_path(scene, points, names, leg_has_path, searched)


def plan_path(
    graph: TangentGraph, points: list[Point], objective: str, params: RouteParams | None = None, *, bounded: bool = True
) -> Path:
    """Best path through ``points`` in order for ``objective``: :func:`best_route`'s path."""
    return best_route(graph, points, objective, params, bounded=bounded).path


def retime(graph: TangentGraph, route: RoutePlan, params: RouteParams | None = None) -> RoutePlan:
    """``route`` (a plan for another objective, e.g. the shortest route) with its
    topology refined for the time objective: each corner's radius and set-back
    and each waypoint circle start from ``route``'s unrefined placement. The
    result is never slower than ``route``'s own path."""
    params = params if params is not None else RouteParams()
    cost = CostModel.for_scene(graph.scene, "time")
    own = float(path_time(route.path, graph.scene.speed))
    if len(route.stops) < 2:
        return RoutePlan(own, route.path, route.stops)
    c, p = refine_stops(graph, list(route.stops), cost, params.max_radius_gain, own, constrained=params.constrained)
    return RoutePlan(c, p, route.stops) if c < own else RoutePlan(own, route.path, route.stops)
