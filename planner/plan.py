"""The planning API: a scene, a route and an objective in, a checked path out.

This is what the CLI and the tests call.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from .errors import NoPathError, PathCheckError, UnsupportedError
from .geometry import Arc, Path, Point, Segment
from .graph import TangentGraph
from .pose import check_heading
from .profile import drive_time
from .route import RouteParams, best_route, graph_for, retime
from .scene import Scene
from .speed import path_time

if TYPE_CHECKING:
    from .aco import AcoParams, AcoResult

__all__ = [
    "DRIVE_TIME_CANDIDATES",
    "METHODS",
    "OBJECTIVES",
    "TOPOLOGY_SHORTEST",
    "TOPOLOGY_TIME",
    "PlanResult",
    "Planner",
    "path_time",
    "plan_route",
    "segment_table",
]

#: What a plan minimises: its length, its paper ``time`` (instant speed
#: changes), or its ``drive_time`` for the scene's robot (:mod:`planner.profile`).
OBJECTIVES = ("length", "time", "drive-time")

#: The searches whose geometries ``drive-time`` compares (``drive_time`` is not
#: a sum over the graph's edges: acceleration couples neighbouring segments).
DRIVE_TIME_CANDIDATES = ("length", "time")

#: :attr:`PlanResult.topology` values: the time plan refines the time
#: objective's own search, or the shortest route (refined for time) won.
TOPOLOGY_TIME = "time search"
TOPOLOGY_SHORTEST = "shortest route"

#: How a route is chosen: the exact search, or the ant colony (:mod:`planner.aco`).
METHODS = ("exact", "aco")


def segment_table(path: Path, scene: Scene) -> list[dict]:
    """One JSON-ready dict per segment: type, ends, length, time (and centre,
    radius, direction and speed for arcs). Units: u, s, u/s."""
    rows = []
    times = path.segment_times(scene.speed.turn_limit, scene.speed.straight)
    for seg, t in zip(path.segments, times):
        row: dict = {
            "type": "arc" if isinstance(seg, Arc) else "line",
            "start": [seg.start[0], seg.start[1]],
            "end": [seg.end[0], seg.end[1]],
        }
        if isinstance(seg, Arc):
            row.update(
                center=[seg.center[0], seg.center[1]],
                radius=seg.radius,
                direction=seg.direction,
                speed=float(scene.speed.turn_limit(seg.radius)),
            )
        row["length"] = seg.length
        row["time"] = t
        rows.append(row)
    return rows


@dataclass(frozen=True)
class PlanResult:
    """A planned, checked path.

    Attributes
    ----------
    route : labels of the route points
    points : their coordinates (u)
    objective : one of :data:`OBJECTIVES`
    path : the line–arc path
    length : u
    time : s, at the scene's speed law with instant speed changes (the paper's model)
    drive_time : s, for the scene's robot from rest to rest: wheel top speed
        and acceleration honoured (:func:`planner.profile.drive_time`)
    aco : for ``method="aco"``, the colony's best route and convergence
        (:class:`planner.aco.AcoResult`); None for the exact method
    topology : for the exact method and the time objective, which route the
        path refines: ``TOPOLOGY_TIME`` (the time objective's own search) or
        ``TOPOLOGY_SHORTEST`` (the shortest route, refined for time, when that
        is faster); None otherwise. In the JSON as ``"topology"``.
    start_heading : rad, counter-clockwise from +x: the direction the path
        leaves its start in (:mod:`planner.pose`); None when it was free.
        In the JSON as ``"start_heading_deg"`` (degrees).
    """

    scene: Scene = field(repr=False)
    route: tuple[str, ...]
    points: tuple[Point, ...]
    objective: str
    path: Path
    length: float
    time: float
    drive_time: float
    aco: AcoResult | None = field(default=None, repr=False)
    topology: str | None = None
    start_heading: float | None = None

    @property
    def segments(self) -> tuple[Segment, ...]:
        """The path's lines and arcs, in driving order."""
        return self.path.segments

    def to_json(self) -> dict:
        """The JSON object ``arcpath plan --json`` prints."""
        return {
            "scene": self.scene.name,
            "route": list(self.route),
            "objective": self.objective,
            "length": self.length,
            "time": self.time,
            "drive_time": self.drive_time,
            "segments": segment_table(self.path, self.scene),
            **({"aco": self.aco.to_json()} if self.aco is not None else {}),
            **({"topology": self.topology} if self.topology is not None else {}),
            **({"start_heading_deg": math.degrees(self.start_heading)} if self.start_heading is not None else {}),
        }


class Planner:
    """Plans routes on one scene, reusing its tangent graphs between queries."""

    def __init__(self, scene: Scene, params: RouteParams | None = None, arc_cache: dict | None = None) -> None:
        self.scene = scene
        self.params = params if params is not None else RouteParams()
        self._graphs: dict[str, TangentGraph] = {}
        # free arcs kept across planners by the caller (planner.graph.free_arcs; the same answers)
        self._arc_cache = arc_cache

    def graph_for(self, objective: str = "length", points: Sequence[Point] = ()) -> TangentGraph:
        """The static tangent graph used for ``objective`` (built on first use).

        When turns are wider than the clearance the graph holds turning
        circles through the route points (:func:`planner.graph.point_contact_circles`):
        those of the scene's named points always; route ``points`` (u) that are
        not named get a graph of their own, kept until the next such query.
        """
        if objective not in self._graphs:
            self._graphs[objective] = graph_for(self.scene, objective, self.params, arc_cache=self._arc_cache)
        graph = self._graphs[objective]
        known = set(graph.points)
        extra = tuple(dict.fromkeys(p for p in points if p not in known))
        if not graph.rings or not extra:
            return graph
        key = f"{objective} {extra}"
        if key not in self._graphs:
            self._graphs = {k: g for k, g in self._graphs.items() if k in OBJECTIVES}
            self._graphs[key] = graph_for(
                self.scene, objective, self.params, points=graph.points + extra, arc_cache=self._arc_cache
            )
        return self._graphs[key]

    @property
    def graph(self) -> TangentGraph:
        """The length objective's graph."""
        return self.graph_for("length")

    def plan(
        self,
        points: Sequence[Point],
        *,
        labels: Sequence[str] | None = None,
        objective: str = "length",
        check: bool = True,
        method: str = "exact",
        aco_params: AcoParams | None = None,
        start_heading: float | None = None,
    ) -> PlanResult:
        """Plan through ``points`` in order; see :func:`plan_route`."""
        if method not in METHODS:
            raise UnsupportedError(f"unknown method {method!r} (choose from {', '.join(METHODS)})")
        if objective not in OBJECTIVES:
            raise UnsupportedError(f"unknown objective {objective!r} (choose from {', '.join(OBJECTIVES)})")
        points = tuple((float(p[0]), float(p[1])) for p in points)
        if len(points) < 2:
            raise UnsupportedError("a route needs at least two points")
        labels = tuple(labels) if labels is not None else tuple(f"{p[0]:g},{p[1]:g}" for p in points)
        if start_heading is not None:
            start_heading = check_heading(start_heading)
            if method != "exact":
                raise UnsupportedError("a start heading works with the exact method only")
        path, aco, topology = self._best(points, labels, objective, method, aco_params, start_heading)
        scene = self.scene
        result = PlanResult(
            scene,
            labels,
            points,
            objective,
            path,
            path.length,
            path_time(path, scene.speed),
            drive_time(path, scene.speed, scene.robot),
            aco,
            topology,
            start_heading,
        )
        if check:
            verify(result)
        return result

    def _best(
        self,
        points: tuple[Point, ...],
        labels: tuple[str, ...],
        objective: str,
        method: str,
        aco_params: AcoParams | None,
        start_heading: float | None = None,
    ) -> tuple[Path, AcoResult | None, str | None]:
        """The searched path for ``objective``; for ``drive-time`` the candidate
        of :data:`DRIVE_TIME_CANDIDATES` with the least drive time (ties: the
        first; its ``topology`` is not reported)."""
        if objective != "drive-time":
            return self._search(points, labels, objective, method, aco_params, start_heading)
        if method != "exact":
            raise UnsupportedError("objective drive-time works with the exact method only")
        scene = self.scene
        found = [self._search(points, labels, obj, method, aco_params, start_heading) for obj in DRIVE_TIME_CANDIDATES]
        path, aco, _ = min(found, key=lambda item: drive_time(item[0], scene.speed, scene.robot))
        return path, aco, None

    def _search(
        self,
        points: tuple[Point, ...],
        labels: tuple[str, ...],
        objective: str,
        method: str,
        aco_params: AcoParams | None,
        start_heading: float | None = None,
    ) -> tuple[Path, AcoResult | None, str | None]:
        aco = None
        if method == "aco":
            from .aco import AcoParams, aco_route

            aco = aco_route(
                self.graph_for(objective, points), list(points), objective, aco_params or AcoParams(), self.params
            )
            return aco.path, aco, None
        graph = self.graph_for(objective, points)
        if objective != "time":
            return (
                best_route(
                    graph, list(points), objective, self.params, labels=labels, start_heading=start_heading
                ).path,
                None,
                None,
            )
        # The time search offers a few radii per corner; the shortest route,
        # refined for time, can still be faster. Keep whichever is, by the
        # time the result reports (the refiner's closed-form sum can differ
        # from it in the last bits). Where the time search finds nothing but
        # the shortest route exists, that route, retimed, is the answer: a
        # time plan is never slower than the length plan.
        try:
            best = best_route(graph, list(points), objective, self.params, labels=labels, start_heading=start_heading)
        except NoPathError:
            length = best_route(
                self.graph_for("length", points),
                list(points),
                "length",
                self.params,
                labels=labels,
                start_heading=start_heading,
            )
            return retime(graph, length, self.params).path, None, TOPOLOGY_SHORTEST
        shortest = retime(
            graph,
            best_route(
                self.graph_for("length", points), list(points), "length", self.params, start_heading=start_heading
            ),
            self.params,
        )
        if path_time(shortest.path, self.scene.speed) < path_time(best.path, self.scene.speed):
            return shortest.path, None, TOPOLOGY_SHORTEST
        return best.path, None, TOPOLOGY_TIME


def verify(result: PlanResult) -> None:
    """Run the independent checker; a path it rejects is a bug, never an answer."""
    from .checker import check_path

    report = check_path(result.path, result.scene, result.points, start_heading=result.start_heading)
    if not report.ok:
        first = report.findings[0]
        raise PathCheckError(
            f"internal error: the planned path failed the checker ({len(report.findings)} findings; "
            f"first: {first.message})"
        )


def plan_route(
    scene: Scene,
    points: Sequence[Point],
    *,
    labels: Sequence[str] | None = None,
    objective: str = "length",
    check: bool = True,
    method: str = "exact",
    aco_params: AcoParams | None = None,
    start_heading: float | None = None,
) -> PlanResult:
    """Plan the best path through ``points`` (u) in order.

    Parameters
    ----------
    scene : the world
    points : route points, start first
    labels : names for the points (defaults to their coordinates)
    objective : ``"length"`` (shortest), ``"time"`` (fastest at the speed law,
        speed changes instantaneous) or ``"drive-time"`` (of the shortest and
        the fastest geometry, the one the scene's robot drives in less time)
    check : run the independent checker and raise :class:`PathCheckError` if it fails
    method : ``"exact"`` (the exact search) or ``"aco"`` (the ant colony picks
        the route; the JSON gains an ``"aco"`` block with its convergence)
    aco_params : :class:`planner.aco.AcoParams` for ``method="aco"`` (default: the paper's)
    start_heading : rad, counter-clockwise from +x, or None (any): the path
        leaves the start along it, on a turning circle tangent to it (radius
        >= min_turn_radius, either side) and then the usual line-arc path
        (:mod:`planner.pose`); with the first heading of the free optimum it
        gives the free optimum. The exact method only; ignored when
        ``min_turn_radius`` is 0. Not finite: :class:`RouteError` (exit 2).

    Raises
    ------
    NoPathError : no route found; the message names the leg, and says "no
        collision-free path" and why only where the grown obstacles prove it
        (:mod:`planner.diagnose`), "no path found" and what was searched otherwise;
        from a start heading that has none, what its tightest turns run into
    UnsupportedError : a combination not implemented
    """
    return Planner(scene).plan(
        points,
        labels=labels,
        objective=objective,
        check=check,
        method=method,
        aco_params=aco_params,
        start_heading=start_heading,
    )
