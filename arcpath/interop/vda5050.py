"""VDA 5050 2.1.0: plans out as order messages, simulated runs out as state messages.

An **order** (:func:`plan_order`) carries the planned route as the standard's
graph:

* a **node** at every route point and at every joint between segments, with
  ``nodePosition`` x, y (m), theta (the path's heading there, rad) and
  ``mapId``; a route point in the middle of a segment (a waypoint on an arc)
  splits that segment there;
* an **edge** per line or arc (or the part of one between two nodes), with
  ``startNodeId``/``endNodeId``, ``length`` (m), ``maxSpeed`` (m/s: the speed
  law capped by the wheels on that segment, :func:`planner.profile.segment_limits`),
  an exact ``trajectory`` and a ``corridor``;
* the **trajectory** is a NURBS: a line of degree 1 (its two ends), an arc a
  rational quadratic in spans of at most 90 degrees (each span's middle
  control point at ``r / cos(delta / 2)`` from the centre, weight
  ``cos(delta / 2)``), knots in [0, 1] (:func:`trajectory`);
* the **corridor** (``leftWidth``, ``rightWidth``, ``KINEMATICCENTER``) is
  exact: the widest offset to each side at which the vehicle's centre still
  keeps the scene's clearance from every obstacle and stays on the floor
  (:mod:`arcpath.interop.corridor`); it is left out where both widths are 0,
  as the standard asks.

Everything is scaled by :attr:`~arcpath.planner.scene.Scene.meters_per_unit`
(the times are the scene's seconds). ``sequenceId`` runs 0, 1, 2, ... over
nodes and edges in driving order; an order is all base (``released``) unless
a fleet's schedule holds the robot (:func:`fleet_orders`).

A fleet (:func:`fleet_orders`) gets one order per robot plus a **schedule**:
the plan's execution order (:func:`planner.fleet.dependencies`) as "robot R may
enter node N only after robot A has passed node M", with nodes added where R
must wait and where A must have passed.

**States** (:func:`state_messages`) replay a run: position, velocity,
``driving``, the last node passed and the nodes and edges still to go, at a
given rate, from plain samples (:class:`VehicleSamples`).

:func:`read_order` reads an order back into a :class:`~arcpath.planner.geometry.Path`.
The schemas of the standard's repository (github.com/VDA5050/VDA5050, tag
2.1.0, ``json_schemas/``) ship in ``arcpath/interop/schemas`` with its licence
(:func:`schema`).

Units: messages in m, m/s, rad, rad/s; arguments in scene units (u) unless
named otherwise.
"""

from __future__ import annotations

import bisect
import datetime as _dt
import hashlib
import itertools
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from typing import TYPE_CHECKING, Any

import numpy as np

from arcpath.planner.errors import InputFileError
from arcpath.planner.geometry import Arc, Line, Path, Point, Segment, wrap_angle
from arcpath.planner.profile import segment_limits
from arcpath.planner.scene import Scene
from arcpath.planner.tolerances import GEOMETRY_TOL, WAYPOINT_TOL

from .corridor import CorridorSide, corridor_side, obstacle_index

if TYPE_CHECKING:
    from arcpath.planner.fleet import FleetPlan
    from arcpath.planner.plan import PlanResult

__all__ = [
    "VERSION",
    "Header",
    "OrderEdge",
    "OrderError",
    "OrderNode",
    "OrderRoute",
    "VehicleSamples",
    "fleet_orders",
    "format_timestamp",
    "order_message",
    "order_route",
    "plan_order",
    "read_order",
    "route_stops",
    "schema",
    "state_messages",
    "trajectory",
    "write_json",
]

#: The protocol version written in every message.
VERSION = "2.1.0"

#: The most an arc's NURBS span sweeps (rad).
MAX_SPAN = math.pi / 2.0


class OrderError(InputFileError):
    """An order message that cannot be read back (exit code 2)."""


def schema(name: str) -> dict[str, Any]:
    """The official 2.1.0 JSON schema ``name`` (``"order"`` or ``"state"``), as shipped."""
    if name not in ("order", "state"):
        raise ValueError(f"unknown schema {name!r} (choose from order, state)")
    text = resources.files("arcpath.interop").joinpath("schemas", f"{name}.schema").read_text(encoding="utf-8")
    return json.loads(text)


@dataclass(frozen=True, slots=True)
class Header:
    """The header fields of the messages.

    Attributes
    ----------
    manufacturer, serial_number : the vehicle's
    order_id : None: made from the map, the route and a digest of the nodes and
        edges, so the same plan gets the same id and another plan another one
    order_update_id : >= 0
    header_id : >= 0, the first message's (states count up from it)
    timestamp : ISO 8601 UTC (``YYYY-MM-DDTHH:mm:ss.ffZ``) of the order (and of
        a run's start); None: now
    map_id : None: the scene's name
    """

    manufacturer: str = "arcpath"
    serial_number: str = "agv1"
    order_id: str | None = None
    order_update_id: int = 0
    header_id: int = 0
    timestamp: str | None = None
    map_id: str | None = None

    def __post_init__(self) -> None:
        for name in ("order_update_id", "header_id"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 0:
                raise ValueError(f"{name} must be a whole number >= 0, got {value!r}")
        if self.timestamp is not None:
            parse_timestamp(self.timestamp)


def format_timestamp(when: _dt.datetime) -> str:
    """``when`` as the standard's ``YYYY-MM-DDTHH:mm:ss.ffZ`` (UTC, hundredths of a second).

    >>> format_timestamp(_dt.datetime(2026, 1, 2, 3, 4, 5, 678000, tzinfo=_dt.UTC))
    '2026-01-02T03:04:05.67Z'
    """
    when = when.astimezone(_dt.UTC)
    return when.strftime("%Y-%m-%dT%H:%M:%S.") + f"{when.microsecond // 10000:02d}Z"


def parse_timestamp(text: str) -> _dt.datetime:
    """An ISO 8601 time (``Z`` or an offset; a naive one is taken as UTC); ``ValueError`` if not one."""
    try:
        when = _dt.datetime.fromisoformat(text.replace("Z", "+00:00"))
    except (TypeError, ValueError):
        raise ValueError(f"timestamp {text!r} is not an ISO 8601 time (e.g. 2026-01-02T03:04:05.67Z)") from None
    return when if when.tzinfo is not None else when.replace(tzinfo=_dt.UTC)


def _start_time(header: Header) -> _dt.datetime:
    if header.timestamp is None:
        return _dt.datetime.now(_dt.UTC)
    return parse_timestamp(header.timestamp)


# ----------------------------------------------------------------------------
# Trajectories
# ----------------------------------------------------------------------------


def trajectory(seg: Segment, scale: float = 1.0) -> dict[str, Any]:
    """The exact NURBS of a line or an arc, coordinates times ``scale`` (m/u).

    A line is degree 1 with knots [0, 0, 1, 1]. An arc of sweep ``D`` is
    ``n = ceil(|D| / 90 deg)`` rational quadratic spans of ``delta = D / n``:
    control points at the span ends (weight 1) and between them at
    ``r / cos(delta / 2)`` from the centre on the span's bisector (weight
    ``cos(delta / 2)``), knots ``[0, 0, 0, 1/n, 1/n, ..., 1, 1, 1]``.

    >>> t = trajectory(Arc((0.0, 0.0), 1.0, 0.0, math.pi / 2))
    >>> t["degree"], t["knotVector"], [round(p["weight"], 6) for p in t["controlPoints"]]
    (2, [0.0, 0.0, 0.0, 1.0, 1.0, 1.0], [1.0, 0.707107, 1.0])
    """
    if isinstance(seg, Line):
        pts = [(seg.start, 1.0), (seg.end, 1.0)]
        knots = [0.0, 0.0, 1.0, 1.0]
        degree = 1
    else:
        n = max(1, math.ceil(abs(seg.sweep) / MAX_SPAN - 1e-12))
        delta = seg.sweep / n
        w = math.cos(delta / 2.0)
        cx, cy, r = seg.center[0], seg.center[1], seg.radius
        pts = [(seg.start, 1.0)]
        for k in range(n):
            mid = seg.start_angle + (k + 0.5) * delta
            pts.append(((cx + r / w * math.cos(mid), cy + r / w * math.sin(mid)), w))
            end = seg.end if k == n - 1 else (cx + r * math.cos(seg.start_angle + (k + 1) * delta),
                                              cy + r * math.sin(seg.start_angle + (k + 1) * delta))  # fmt: skip
            pts.append((end, 1.0))
        knots = [0.0, 0.0, 0.0]
        for k in range(1, n):
            knots += [k / n, k / n]
        knots += [1.0, 1.0, 1.0]
        degree = 2
    return {
        "degree": degree,
        "knotVector": knots,
        "controlPoints": [{"x": p[0] * scale, "y": p[1] * scale, "weight": wt} for p, wt in pts],
    }


def _segment_from_trajectory(traj: Mapping[str, Any], scale: float, where: str) -> Segment:
    """The line or arc an order's trajectory draws (the inverse of :func:`trajectory`), in u."""
    try:
        degree = int(traj.get("degree", 1))
        pts = [
            (float(p["x"]) / scale, float(p["y"]) / scale, float(p.get("weight", 1.0))) for p in traj["controlPoints"]
        ]
        knots = [float(k) for k in traj["knotVector"]]
    except (KeyError, TypeError, ValueError) as err:
        raise OrderError(where, "trajectory", f"malformed NURBS ({err})") from None
    if len(knots) != len(pts) + degree + 1:
        raise OrderError(where, "trajectory", f"{len(knots)} knots for {len(pts)} control points of degree {degree}")
    if degree == 1 and len(pts) == 2:
        return Line((pts[0][0], pts[0][1]), (pts[1][0], pts[1][1]))
    if degree != 2 or len(pts) < 3 or len(pts) % 2 == 0:
        raise OrderError(where, "trajectory", "not a line (degree 1, 2 points) or an arc (rational quadratic)")
    # The circle through the first span: its half sweep is acos(weight) (better conditioned for
    # short spans than the control points' geometry), its centre on the chord's bisector, on the
    # side away from the middle control point, r cos(half) from the chord's midpoint.
    (x0, y0, _), (xm, ym, w), (x1, y1, _) = pts[0], pts[1], pts[2]
    if not 0.0 < w < 1.0:
        raise OrderError(where, "trajectory", f"middle weight {w} is not that of a circular arc")
    half = math.acos(w)
    mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    chord = math.hypot(x1 - x0, y1 - y0)
    bx, by = xm - mx, ym - my
    bl = math.hypot(bx, by)
    if bl == 0.0 or chord == 0.0:
        raise OrderError(where, "trajectory", "degenerate arc")
    r = 0.5 * chord / math.sin(half)
    cx, cy = mx - bx / bl * r * w, my - by / bl * r * w
    a0 = math.atan2(y0 - cy, x0 - cx)
    # Counter-clockwise when the chord lies left of the start tangent (towards the middle control point).
    cross = (xm - x0) * (y1 - y0) - (ym - y0) * (x1 - x0)
    total = 2.0 * sum(math.acos(min(max(pts[k][2], -1.0), 1.0)) for k in range(1, len(pts), 2))
    sweep = total if cross > 0.0 else -total
    return Arc((cx, cy), r, a0, sweep)


# ----------------------------------------------------------------------------
# The route as nodes and edges
# ----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class OrderNode:
    """A node: ``node_id``, where it is along the path (``s``, u), its
    position (u) and heading (rad), a description, and whether it is base."""

    node_id: str
    s: float
    position: Point
    theta: float
    description: str
    released: bool = True


@dataclass(frozen=True, slots=True)
class OrderEdge:
    """An edge: ``segment`` (the line or arc, or the part of one, in u) from
    node ``start`` to node ``end`` (indices into :attr:`OrderRoute.nodes`),
    ``max_speed`` (u/s) and the corridor's two sides."""

    edge_id: str
    segment: Segment
    start: int
    end: int
    max_speed: float
    left: CorridorSide
    right: CorridorSide
    description: str
    released: bool = True


@dataclass(frozen=True)
class OrderRoute:
    """A path as the standard's nodes and edges (edge ``k`` joins nodes ``k`` and ``k + 1``)."""

    nodes: tuple[OrderNode, ...]
    edges: tuple[OrderEdge, ...]
    route: tuple[str, ...] = ()

    @property
    def path(self) -> Path:
        """The edges' segments as one path (u)."""
        return Path(tuple(e.segment for e in self.edges))

    def node_at(self, s: float) -> int:
        """Index of the node at arc length ``s`` (u); ``ValueError`` when none is within GEOMETRY_TOL."""
        starts = [n.s for n in self.nodes]
        i = bisect.bisect_left(starts, s)
        cands = [k for k in (i - 1, i) if 0 <= k < len(starts)]
        k = min(cands, key=lambda k: abs(starts[k] - s))
        if abs(starts[k] - s) > GEOMETRY_TOL:
            raise ValueError(f"no node at arc length {s} (nearest at {starts[k]})")
        return k


def _first_visit(path: Path, point: Point, s_from: float, tol: float) -> float | None:
    """Least arc length >= ``s_from`` (u) at which ``path`` passes within ``tol`` of ``point``."""
    px, py = point
    for seg, a in zip(path.segments, path.segment_starts):
        length = seg.length
        if a + length < s_from - tol:
            continue
        lo = max(s_from - a, 0.0)
        if isinstance(seg, Line):
            if length == 0.0:
                cands = [0.0]
            else:
                dx, dy = (seg.end[0] - seg.start[0]) / length, (seg.end[1] - seg.start[1]) / length
                cands = [min(max((px - seg.start[0]) * dx + (py - seg.start[1]) * dy, lo), length)]
        else:
            angle = math.atan2(py - seg.center[1], px - seg.center[0])
            turned = ((angle - seg.start_angle) * seg.sign) % (2.0 * math.pi)
            cands = [turned * seg.radius, (turned - 2.0 * math.pi) * seg.radius, lo, length]
            cands = [min(max(c, lo), length) for c in cands]
        for local in sorted(cands):
            q = seg.point_at(local)
            if math.hypot(q[0] - px, q[1] - py) <= tol:
                return a + local
    return None


def route_stops(path: Path, points: Sequence[Point], tol: float = 2.0 * WAYPOINT_TOL) -> list[float]:
    """Arc lengths (u) at which ``path`` first passes each route point, in order
    (the first at 0, the last at the path's length). ``ValueError`` when it misses one."""
    out = [0.0]
    for k, p in enumerate(points[1:-1], 1):
        s = _first_visit(path, p, out[-1], tol)
        if s is None:
            raise ValueError(f"the path does not pass route point {k} at {p}")
        out.append(s)
    out.append(path.length)
    return out


def _cut(seg: Segment, a: float, b: float) -> Segment:
    """The part of ``seg`` between local arc lengths ``a < b`` (u), exact; ``seg`` itself when whole."""
    if a <= 0.0 and b >= seg.length:
        return seg
    if isinstance(seg, Arc):
        return Arc(seg.center, seg.radius, seg.start_angle + seg.sign * a / seg.radius, seg.sign * (b - a) / seg.radius)
    return Line(seg.point_at(a), seg.point_at(b))


def _describe(seg: Segment, scale: float, left: CorridorSide, right: CorridorSide) -> str:
    if isinstance(seg, Arc):
        shape = (
            f"arc, radius {seg.radius * scale:.3f} m, {seg.direction}, "
            f"{math.degrees(abs(seg.sweep)):.2f} deg, {seg.length * scale:.3f} m"
        )
    else:
        shape = f"line, {seg.length * scale:.3f} m"
    return f"{shape}; corridor to the left up to {left.limit}, to the right up to {right.limit}"


def order_route(
    path: Path,
    scene: Scene,
    marks: Sequence[tuple[float, str, str]],
    *,
    route: Sequence[str] = (),
    released_until: float | None = None,
    prefix: str = "",
    corridor_clearance: float | None = None,
) -> OrderRoute:
    """The nodes and edges of ``path`` on ``scene``.

    Parameters
    ----------
    path : the planned path (u)
    scene : for the clearance, the obstacles, the bounds and the speed caps
    marks : ``(s, node_id, description)``: named nodes at arc lengths ``s``
        (u), e.g. the route points; a node is also made at every joint (named
        ``prefix + "j<k>"``). Nodes within GEOMETRY_TOL of one another are one
        node, named by the earliest of its marks in ``marks`` (else the joint),
        at the joint when there is one.
    route : the route's labels, kept for the order id
    released_until : nodes and edges beyond this arc length (u) are horizon
        (``released`` false); None: all base
    prefix : for the joints' and edges' ids
    corridor_clearance : u, the clearance the corridors keep (default the
        scene's, which a shortest path touches where it wraps a corner, so
        that side's width is 0 there; a vehicle that needs less leaves room)
    """
    if corridor_clearance is not None and not (math.isfinite(corridor_clearance) and corridor_clearance >= 0):
        raise ValueError(f"corridor_clearance must be finite and >= 0, got {corridor_clearance}")
    floor = scene if corridor_clearance is None else scene.with_changes(clearance=corridor_clearance)
    # (s, id, description, rank): marks rank by their order in ``marks`` (earlier wins a shared
    # node's name), joints after every mark; a node shared with a joint sits at the joint exactly.
    cuts: list[tuple[float, str, str, int]] = []
    for rank, (s, node_id, desc) in enumerate(marks):
        cuts.append((min(max(float(s), 0.0), path.length), node_id, desc, rank))
    named = {node_id for _, node_id, _ in marks}
    for k, s in enumerate(path.segment_starts):
        node_id = f"{prefix}j{k}" if f"{prefix}j{k}" not in named else f"{prefix}joint{k}"
        desc = "end of the path" if k == len(path.segments) else ("start of segment 0" if k == 0 else f"joint {k}")
        cuts.append((s, node_id, desc, len(marks) + k))
    cuts.sort(key=lambda c: (c[0], c[3]))
    groups: list[list[tuple[float, str, str, int]]] = []
    for c in cuts:
        if groups and c[0] - groups[-1][0][0] <= GEOMETRY_TOL:
            groups[-1].append(c)
        else:
            groups.append([c])
    merged: list[tuple[float, str, str, int]] = []
    for group in groups:
        first = min(group, key=lambda c: c[3])
        joints = [c[0] for c in group if c[3] >= len(marks)]
        descs = list(dict.fromkeys(c[2] for c in sorted(group, key=lambda c: c[3]) if c[3] < len(marks)))
        desc = "; ".join(descs) if descs else first[2]
        merged.append((joints[0] if joints else first[0], first[1], desc, first[3]))
    if len(merged) == 1:
        merged.append((path.length, f"{prefix}end", "end of the path", 1))
    scale = scene.meters_per_unit
    limits = segment_limits(path, scene.speed, scene.robot)
    starts = path.segment_starts
    pieces: list[tuple[Segment, float]] = []
    for (s0, *_), (s1, *_) in itertools.pairwise(merged):
        mid = 0.5 * (s0 + s1)
        i, _ = path.locate(mid)
        seg = path.segments[i]
        pieces.append((_cut(seg, s0 - starts[i], s1 - starts[i]), limits[i].speed))
    nodes = []
    for k, (s, node_id, desc, _) in enumerate(merged):
        seg = pieces[k][0] if k < len(pieces) else pieces[-1][0]
        pos = seg.start if k < len(pieces) else seg.end
        theta = seg.start_heading if k < len(pieces) else seg.end_heading
        released = released_until is None or s <= released_until + GEOMETRY_TOL
        nodes.append(OrderNode(node_id, s, pos, wrap_angle(theta), desc, released))
    edges = []
    index = obstacle_index(floor)
    for k, (seg, speed) in enumerate(pieces):
        left = corridor_side(seg, floor, True, index)
        right = corridor_side(seg, floor, False, index)
        edges.append(
            OrderEdge(
                f"{prefix}e{k}",
                seg,
                k,
                k + 1,
                speed,
                left,
                right,
                _describe(seg, scale, left, right),
                nodes[k + 1].released,
            )
        )
    return OrderRoute(tuple(nodes), tuple(edges), tuple(route))


def _node_json(node: OrderNode, seq: int, scale: float, map_id: str) -> dict[str, Any]:
    return {
        "nodeId": node.node_id,
        "sequenceId": seq,
        "nodeDescription": node.description,
        "released": node.released,
        "nodePosition": {
            "x": node.position[0] * scale,
            "y": node.position[1] * scale,
            "theta": node.theta,
            "mapId": map_id,
        },
        "actions": [],
    }


def _edge_json(edge: OrderEdge, seq: int, nodes: Sequence[OrderNode], scale: float) -> dict[str, Any]:
    out: dict[str, Any] = {
        "edgeId": edge.edge_id,
        "sequenceId": seq,
        "edgeDescription": edge.description,
        "released": edge.released,
        "startNodeId": nodes[edge.start].node_id,
        "endNodeId": nodes[edge.end].node_id,
        "maxSpeed": edge.max_speed * scale,
        "length": edge.segment.length * scale,
        "trajectory": trajectory(edge.segment, scale),
    }
    if edge.left.width > 0.0 or edge.right.width > 0.0:  # the standard: no corridor rather than a zero one
        out["corridor"] = {
            "leftWidth": edge.left.width * scale,
            "rightWidth": edge.right.width * scale,
            "corridorRefPoint": "KINEMATICCENTER",
        }
    out["actions"] = []
    return out


def order_message(route: OrderRoute, scene: Scene, header: Header = Header()) -> dict[str, Any]:
    """The order message of ``route`` (a dict ready for ``json.dump``)."""
    scale = scene.meters_per_unit
    map_id = header.map_id if header.map_id is not None else scene.name
    nodes = [_node_json(n, 2 * k, scale, map_id) for k, n in enumerate(route.nodes)]
    edges = [_edge_json(e, 2 * k + 1, route.nodes, scale) for k, e in enumerate(route.edges)]
    order_id = header.order_id
    if order_id is None:
        digest = hashlib.sha256(json.dumps([nodes, edges], sort_keys=True).encode()).hexdigest()[:10]
        order_id = f"{map_id}:{'-'.join(route.route) or 'route'}:{digest}"
    return {
        "headerId": header.header_id,
        "timestamp": format_timestamp(_start_time(header)),
        "version": VERSION,
        "manufacturer": header.manufacturer,
        "serialNumber": header.serial_number,
        "orderId": order_id,
        "orderUpdateId": header.order_update_id,
        "nodes": nodes,
        "edges": edges,
    }


def _route_marks(path: Path, labels: Sequence[str], points: Sequence[Point]) -> list[tuple[float, str, str]]:
    stops = route_stops(path, points)
    return [(s, label, f"route point {k} ({label})") for k, (s, label) in enumerate(zip(stops, labels))]


def plan_order(
    plan: PlanResult, header: Header = Header(), *, corridor_clearance: float | None = None
) -> dict[str, Any]:
    """The order message of a plan: nodes at its route points and joints, one
    edge per line or arc (module docstring). All nodes and edges are base.
    ``corridor_clearance`` (u): see :func:`order_route`."""
    marks = _route_marks(plan.path, plan.route, plan.points)
    route = order_route(plan.path, plan.scene, marks, route=plan.route, corridor_clearance=corridor_clearance)
    return order_message(route, plan.scene, header)


# ----------------------------------------------------------------------------
# Fleets: one order per robot and the schedule between them
# ----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class _Hold:
    """Robot ``robot`` waits at arc length ``enter`` (u) until ``after`` has reached ``left``."""

    robot: str
    enter: float
    after: str
    left: float


def fleet_holds(plan: FleetPlan) -> list[_Hold]:
    """The plan's dependencies (:func:`planner.fleet.dependencies`), few enough for nodes.

    Consecutive dependencies of one robot on another (in the order of the
    point it must wait at) merge while the planned time at which the other
    reaches the furthest point it must have passed is no later than the
    planned time at which the first robot reaches the first point it waits
    at. Waiting at that first point for that furthest point then honours
    every merged dependency, costs no wait when all run to plan, and keeps
    every hold pointing back in planned time, so holds cannot wait on one
    another in a cycle (no deadlock).
    """
    from arcpath.planner.fleet import dependencies

    trajs = {t.name: t for t in plan.trajectories}

    def when(name: str, s: float) -> float:
        return float(trajs[name].time_at(np.array([s]))[0])

    groups: dict[tuple[str, str], list] = {}
    for dep in dependencies(plan):
        groups.setdefault((dep.robot, dep.after), []).append(dep)
    holds = []
    order = {t.name: k for k, t in enumerate(plan.trajectories)}
    for (robot, after), deps in sorted(groups.items(), key=lambda kv: (order[kv[0][0]], order[kv[0][1]])):
        deps.sort(key=lambda d: d.enter)
        enter, left = deps[0].enter, deps[0].left
        for dep in deps[1:]:
            far = max(left, dep.left)
            if when(after, far) <= when(robot, enter):
                left = far
            else:
                holds.append(_Hold(robot, enter, after, left))
                enter, left = dep.enter, dep.left
        holds.append(_Hold(robot, enter, after, left))
    return holds


def fleet_orders(
    plan: FleetPlan, header: Header = Header(), *, corridor_clearance: float | None = None
) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """One order per robot (``serialNumber`` its name) and the schedule.

    Each robot's nodes are its route points, its joints, the points where it
    waits (``<robot>.w<k>``) and the points other robots wait for it to pass
    (``<robot>.p<k>``). Its order is base up to its first wait node and
    horizon beyond. The schedule lists, for every hold, the node the robot
    may enter only after the other robot has passed its node: a master
    control releases the rest of the robot's route past its wait node once
    the other's state reports that node's ``sequenceId`` as passed
    (``lastNodeSequenceId`` at or beyond it). ``header``'s serial number and
    order id are replaced per robot.
    """
    holds = fleet_holds(plan)
    waits: dict[str, list[float]] = {t.name: [] for t in plan.trajectories}
    passes: dict[str, list[float]] = {t.name: [] for t in plan.trajectories}
    for h in holds:
        waits[h.robot].append(h.enter)
        passes[h.after].append(h.left)
    orders: dict[str, dict[str, Any]] = {}
    routes: dict[str, OrderRoute] = {}
    for robot, traj in zip(plan.robots, plan.trajectories):
        name = traj.name
        marks = _route_marks(traj.path, robot.route, robot.points)
        for k, s in enumerate(sorted(set(waits[name]))):
            marks.append((s, f"{name}.w{k}", "waits here for another robot (schedule.json)"))
        for k, s in enumerate(sorted(set(passes[name]))):
            marks.append((s, f"{name}.p{k}", "another robot waits for this one to pass here (schedule.json)"))
        first_wait = min(waits[name]) if waits[name] else None
        route = order_route(
            traj.path, plan.scene, marks, route=robot.route, released_until=first_wait, prefix=f"{name}."
        )
        routes[name] = route
        robot_header = Header(
            header.manufacturer,
            name,
            None if header.order_id is None else f"{header.order_id}:{name}",
            header.order_update_id,
            header.header_id,
            header.timestamp,
            header.map_id,
        )
        orders[name] = order_message(route, plan.scene, robot_header)
    entries: list[dict[str, Any]] = []
    for h in holds:
        r, a = routes[h.robot], routes[h.after]
        w = r.node_at(h.enter)
        p = a.node_at(h.left)
        entries.append(
            {
                "robot": h.robot,
                "waitsAt": {"nodeId": r.nodes[w].node_id, "sequenceId": 2 * w},
                "mayEnter": {"nodeId": r.nodes[w + 1].node_id, "sequenceId": 2 * w + 2},
                "after": {"robot": h.after, "hasPassed": {"nodeId": a.nodes[p].node_id, "sequenceId": 2 * p}},
            }
        )
    rank = {t.name: k for k, t in enumerate(plan.trajectories)}
    entries.sort(key=lambda d: (rank[d["robot"]], d["waitsAt"]["sequenceId"], rank[d["after"]["robot"]]))
    schedule = {
        "format": "arcpath fleet schedule for VDA 5050 2.1.0 orders",
        "rule": "robot may enter mayEnter (master control releases its nodes past waitsAt) only once "
        "after.robot has passed after.hasPassed (its state's lastNodeSequenceId >= that sequenceId)",
        "scene": plan.scene.name,
        "separation": plan.separation * plan.scene.meters_per_unit,
        "orders": [
            {"robot": name, "serialNumber": o["serialNumber"], "orderId": o["orderId"], "file": f"{name}.json"}
            for name, o in orders.items()
        ],
        "dependencies": entries,
    }
    return orders, schedule


# ----------------------------------------------------------------------------
# Reading an order back
# ----------------------------------------------------------------------------


def read_order(order: Mapping[str, Any] | str | os.PathLike, meters_per_unit: float = 1.0) -> Path:
    """The path an order's edges draw (one line or arc per edge, in u: metres
    divided by ``meters_per_unit``), from a message or a JSON file.

    Raises
    ------
    OrderError : not an order with a line or arc trajectory on every edge (exit code 2)
    """
    where = "order"
    if not isinstance(order, Mapping):
        where = os.fspath(order)
        try:
            with open(where, encoding="utf-8") as fh:
                order = json.load(fh)
        except OSError as err:
            raise OrderError(where, "", err.strerror or type(err).__name__) from None
        except json.JSONDecodeError as err:
            raise OrderError(where, "", f"not JSON ({err.msg} at line {err.lineno})") from None
    if not isinstance(order, Mapping):
        raise OrderError(where, "", "not a JSON object")
    if not (math.isfinite(meters_per_unit) and meters_per_unit > 0):
        raise ValueError(f"meters_per_unit must be finite and > 0, got {meters_per_unit}")
    edges = order.get("edges")
    if not isinstance(edges, list) or not edges:
        raise OrderError(where, "edges", "no edges")
    segs = []
    for k, edge in enumerate(edges):
        if not isinstance(edge, Mapping) or "trajectory" not in edge:
            raise OrderError(where, f"edges[{k}]", "no trajectory")
        segs.append(_segment_from_trajectory(edge["trajectory"], meters_per_unit, f"{where}: edges[{k}]"))
    return Path(tuple(segs))


# ----------------------------------------------------------------------------
# States
# ----------------------------------------------------------------------------


@dataclass(frozen=True)
class VehicleSamples:
    """A run as plain samples (equal-length 1-D arrays).

    Attributes
    ----------
    t : s, increasing, from the run's start
    x, y : u, the vehicle's kinematic centre
    heading : rad
    speed : u/s, forward (the vehicle's x direction)
    omega : rad/s, turn rate
    progress : u, how far along the ordered path the vehicle is
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    omega: np.ndarray
    progress: np.ndarray
    _n: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = None
        for name in ("t", "x", "y", "heading", "speed", "omega", "progress"):
            arr = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            object.__setattr__(self, name, arr)
            if n is None:
                n = arr.size
            elif arr.size != n:
                raise ValueError(f"VehicleSamples.{name} has {arr.size} samples, t has {n}")
        if not n:
            raise ValueError("VehicleSamples needs at least one sample")
        if np.any(np.diff(self.t) < 0):
            raise ValueError("VehicleSamples.t must not decrease")
        object.__setattr__(self, "_n", n)


def state_messages(
    order: Mapping[str, Any],
    samples: VehicleSamples,
    rate: float,
    *,
    meters_per_unit: float = 1.0,
    arrived_at: float | None = None,
    moving_speed: float = 1e-3,
    header_id: int | None = None,
) -> list[dict[str, Any]]:
    """State messages of a vehicle driving ``order``, ``rate`` (Hz) a second
    from the first sample to the last (and one at the last).

    A node counts as passed once ``progress`` reaches its arc length along
    the order (the sum of the edges' lengths before it), the last node once
    the vehicle has arrived (at ``arrived_at``, s; None: when ``progress``
    reaches it); the state then names it ``lastNodeId``/``lastNodeSequenceId``
    and lists the nodes and edges after it. ``driving`` is true when the
    speed is above ``moving_speed`` (m/s) or the turn rate above
    ``moving_speed`` rad/s. The timestamps count from the order's. The
    simulation has no battery, loads, actions or errors: ``batteryCharge``
    100, ``charging`` false, empty arrays, ``operatingMode`` AUTOMATIC, no
    e-stop.
    """
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate must be finite and > 0 (Hz), got {rate}")
    scale = meters_per_unit
    nodes, edges = list(order["nodes"]), list(order["edges"])
    along = np.concatenate([[0.0], np.cumsum([float(e.get("length", 0.0)) for e in edges])]) / scale
    map_id = nodes[0].get("nodePosition", {}).get("mapId", "") if nodes else ""
    t0 = parse_timestamp(order["timestamp"])
    t = samples.t
    times = np.arange(t[0], t[-1], 1.0 / rate)
    times = np.append(times, t[-1]) if times.size == 0 or times[-1] < t[-1] else times
    out = []
    first_id = int(order["headerId"]) + 1 if header_id is None else header_id
    for k, tk in enumerate(times):
        i = min(max(int(np.searchsorted(t, tk, side="right")) - 1, 0), t.size - 1)
        passed = int(np.searchsorted(along, samples.progress[i], side="right")) - 1
        if arrived_at is not None and tk >= arrived_at:
            passed = len(nodes) - 1
        last = max(min(passed, len(nodes) - 1), 0)
        speed, omega = float(samples.speed[i]), float(samples.omega[i])
        out.append(
            {
                "headerId": first_id + k,
                "timestamp": format_timestamp(t0 + _dt.timedelta(seconds=float(tk - t[0]))),
                "version": VERSION,
                "manufacturer": order["manufacturer"],
                "serialNumber": order["serialNumber"],
                "orderId": order["orderId"],
                "orderUpdateId": order["orderUpdateId"],
                "lastNodeId": nodes[last]["nodeId"],
                "lastNodeSequenceId": nodes[last]["sequenceId"],
                "nodeStates": [
                    {"nodeId": n["nodeId"], "sequenceId": n["sequenceId"], "released": n["released"]}
                    for n in nodes[last + 1 :]
                ],
                "edgeStates": [
                    {"edgeId": e["edgeId"], "sequenceId": e["sequenceId"], "released": e["released"]}
                    for e in edges[last:]
                ],
                "driving": abs(speed) * scale > moving_speed or abs(omega) > moving_speed,
                "distanceSinceLastNode": max(float(samples.progress[i]) - float(along[last]), 0.0) * scale,
                "agvPosition": {
                    "x": float(samples.x[i]) * scale,
                    "y": float(samples.y[i]) * scale,
                    "theta": wrap_angle(float(samples.heading[i])),
                    "mapId": map_id,
                    "positionInitialized": True,
                },
                "velocity": {"vx": speed * scale, "vy": 0.0, "omega": omega},
                "actionStates": [],
                "batteryState": {"batteryCharge": 100.0, "charging": False},
                "operatingMode": "AUTOMATIC",
                "errors": [],
                "safetyState": {"eStop": "NONE", "fieldViolation": False},
            }
        )
    return out


# ----------------------------------------------------------------------------
# Files
# ----------------------------------------------------------------------------


def write_json(path: str | os.PathLike, message: Any) -> None:
    """Write ``message`` as indented JSON (keys in the standard's order), ending in a newline."""
    text = json.dumps(message, indent=2, allow_nan=False) + "\n"
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)


def write_jsonl(path: str | os.PathLike, messages: Sequence[Any]) -> None:
    """Write one compact JSON message per line."""
    with open(path, "w", encoding="utf-8") as fh:
        for m in messages:
            fh.write(json.dumps(m, allow_nan=False, separators=(",", ":")) + "\n")
