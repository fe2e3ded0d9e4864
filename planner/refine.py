"""Placement refinement of a route's topology (step 2 of :mod:`planner.route`).

A topology is a list of :class:`Stop` s: which circles the route wraps and in
which direction. :class:`Refiner` writes the route's cost in closed form as a
function of the free placements (a waypoint circle's centre angle ``phi`` and
radius ``rho``; for the time objective each corner's turning radius and the
direction its centre is set back from the corner) and :func:`refine_stops`
minimises it with L-BFGS-B, keeping the result only if every segment still
keeps the clearance exactly (:meth:`Refiner.valid`); otherwise the unrefined
placement stands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TypeVar

import numpy as np

from .geometry import Arc, Line, Path, Point, Segment
from .graph import ARC_SLACK, Circle, TangentGraph, free_arcs, segments_clear
from .scene import Scene
from .search import CostModel, arc_ok
from .tangents import TWO_PI
from .tolerances import GEOMETRY_TOL

__all__ = ["Refiner", "Stop", "refine_stops", "sweep_between", "tangent_scalar"]

_T = TypeVar("_T")


@dataclass(frozen=True, slots=True)
class Stop:
    """One circle of a route's topology, driven in ``orient``.

    ``waypoint`` is set on a waypoint's turning circle (the point it must
    pass); ``point`` marks the route's start and end.
    """

    circle: Circle
    orient: float
    waypoint: Point | None = None
    point: bool = False


def _known(value: _T | None) -> _T:
    """``value``, which the topology guarantees is there (a waypoint's point, a
    circle's anchor, the geometry of a path the search found)."""
    assert value is not None
    return value


def tangent_scalar(c1: Point, r1: float, s1: float, c2: Point, r2: float, s2: float):
    """The tangent leaving circle 1 (centre ``c1``, radius ``r1`` u, driven in
    orientation ``s1``) for circle 2: (p1, p2, length u), or None where there is
    none. Scalar form of :func:`planner.tangents.tangent_segments`."""
    dx, dy = c2[0] - c1[0], c2[1] - c1[1]
    k = s2 * r2 - s1 * r1
    dd = dx * dx + dy * dy
    disc = dd - k * k
    if disc < 0:
        if disc < -GEOMETRY_TOL * max(dd, 1.0):
            return None
        disc = 0.0
    if dd == 0:
        return None
    L = math.sqrt(disc)
    u = complex(dx, dy) / complex(L, k)
    nx, ny = -u.imag, u.real
    return (c1[0] - s1 * r1 * nx, c1[1] - s1 * r1 * ny), (c2[0] - s2 * r2 * nx, c2[1] - s2 * r2 * ny), L


def sweep_between(a_from: float, a_to: float, orient: float) -> float:
    """Sweep (rad, in [0, 2 pi)) from angle ``a_from`` to ``a_to`` (rad) driven in ``orient`` (+1 ccw, -1 cw)."""
    return (a_to - a_from) % TWO_PI if orient > 0 else (a_from - a_to) % TWO_PI


class Refiner:
    """Closed-form cost of one topology as a function of its free placements.

    Per stop, ``kind`` says what may move: ``"waypoint"`` (centre angle phi and
    radius rho of the circle through the waypoint), ``"corner"`` (radius rho
    and the direction psi in which the centre is set back from its anchor, by
    ``rho - core - clearance``), ``"psi"`` (the direction only) or None.

    The cost is worked out in a local frame centred on the route's start, so
    that round-off does not grow with the scene's coordinates: at 1e6 u the
    spacing of doubles (1e-10 u) would otherwise swamp the finite-difference
    gradient's steps (1e-7) and the optimum would move with a translation of
    the scene. :meth:`path` and :meth:`valid` return to scene coordinates.
    """

    def __init__(self, stops: list[Stop], scene: Scene, cost: CostModel, max_gain: float) -> None:
        self.origin = ox, oy = stops[0].circle.center
        self.given = stops

        def local(p: Point) -> Point:
            return (p[0] - ox, p[1] - oy)

        def local_or_none(p: Point | None) -> Point | None:
            return None if p is None else local(p)

        stops = [replace(st, circle=replace(st.circle, center=local(st.circle.center),
                                            anchor=local_or_none(st.circle.anchor)),
                         waypoint=local_or_none(st.waypoint)) for st in stops]
        self.stops = stops
        self.scene = scene
        self.cost = cost
        d = scene.clearance
        base = max(d, scene.min_turn_radius)
        self.kinds: list[str | None] = []
        self.lows: list[float] = []
        self.offsets: list[int] = []
        self.owner: list[int] = []  # stop index of each parameter
        for i, st in enumerate(stops):
            c = st.circle
            if st.point or c.radius == 0:
                kind, lo = None, 0.0
            elif st.waypoint is not None:
                kind, lo = "waypoint", max(scene.min_turn_radius, GEOMETRY_TOL)
            elif cost.objective == "time":
                kind, lo = "corner", max(base, c.core + d)
            elif c.radius > c.core + d + GEOMETRY_TOL:
                kind, lo = "psi", c.radius
            else:
                kind, lo = None, c.radius
            self.kinds.append(kind)
            self.lows.append(lo)
            self.offsets.append(len(self.owner))
            self.owner += [i] * {"waypoint": 2, "corner": 2, "psi": 1, None: 0}[kind]
        self.max_gain = max_gain

    def circle(self, i: int, x) -> tuple[Point, float]:
        """Centre (u) and radius (u) of stop ``i`` under placements ``x``."""
        st, kind, k = self.stops[i], self.kinds[i], self.offsets[i]
        c = st.circle
        if kind == "waypoint":
            phi, rho = x[k], x[k + 1]
            w = _known(st.waypoint)
            return (w[0] + rho * math.cos(phi), w[1] + rho * math.sin(phi)), rho
        if kind is None:
            return c.center, c.radius
        rho, psi = (x[k], x[k + 1]) if kind == "corner" else (c.radius, x[k])
        back = max(rho - c.core - self.scene.clearance, 0.0)
        a = _known(c.anchor)
        return (a[0] + back * math.cos(psi), a[1] + back * math.sin(psi)), rho

    def x0(self) -> tuple[np.ndarray, list]:
        """The unrefined placements and their bounds."""
        x, bounds = [], []
        d = self.scene.clearance
        geo = _known(self.geometry([], 0, len(self.stops) - 1))
        for i, (stop, kind, lo) in enumerate(zip(self.stops, self.kinds, self.lows)):
            c = stop.circle
            if kind == "waypoint":
                w = _known(stop.waypoint)
                x += [math.atan2(c.center[1] - w[1], c.center[0] - w[0]), c.radius]
                bounds += [(None, None), (lo, lo + self.max_gain)]
            elif kind is not None:
                a = _known(c.anchor)
                if c.radius - c.core - d > GEOMETRY_TOL:
                    psi = math.atan2(c.center[1] - a[1], c.center[0] - a[0])
                else:  # centred on its anchor: set back away from the middle of the arc
                    arr, sweep = geo["arcs"].get(i, (0.0, 0.0))
                    psi = arr + stop.orient * sweep / 2 + math.pi
                if kind == "corner":
                    x += [c.radius, psi]
                    bounds += [(lo, lo + self.max_gain), (None, None)]
                else:
                    x += [psi]
                    bounds += [(None, None)]
        return np.array(x, dtype=float), bounds

    def geometry(self, x, first: int, last: int) -> dict | None:
        """Tangents between stops ``first``..``last`` and the arcs strictly inside.

        Returns ``{"circles": {i: (centre, r)}, "lines": {i: (p1, p2, L)} (from
        stop i to i+1), "arcs": {i: (arrival angle, sweep)}}``, or None where a
        tangent does not exist.
        """
        circles = {i: (self.stops[i].circle.center, self.stops[i].circle.radius) if len(x) == 0 else self.circle(i, x)
                   for i in range(first, last + 1)}
        lines = {}
        for i in range(first, last):
            (c1, r1), (c2, r2) = circles[i], circles[i + 1]
            t = tangent_scalar(c1, r1, self.stops[i].orient, c2, r2, self.stops[i + 1].orient)
            if t is None:
                return None
            lines[i] = t
        arcs = {}
        parts = {}  # waypoint stops: the sweeps into and out of the waypoint
        for i in range(first + 1, last):
            c, r = circles[i]
            if r == 0:
                continue
            st = self.stops[i]
            p_in, p_out = lines[i - 1][1], lines[i][0]
            arr = math.atan2(p_in[1] - c[1], p_in[0] - c[0])
            dep = math.atan2(p_out[1] - c[1], p_out[0] - c[0])
            if st.waypoint is not None:
                wa = math.atan2(st.waypoint[1] - c[1], st.waypoint[0] - c[0])
                into = sweep_between(arr, wa, st.orient)
                parts[i] = (into, sweep_between(wa, dep, st.orient))
                sweep = into + parts[i][1]
            else:
                sweep = sweep_between(arr, dep, st.orient)
                if sweep > TWO_PI - ARC_SLACK:
                    sweep = 0.0
            arcs[i] = (arr, sweep)
        return {"circles": circles, "lines": lines, "arcs": arcs, "parts": parts}

    def _window_cost(self, x, first: int, last: int) -> float:
        geo = self.geometry(x, first, last)
        if geo is None:
            return 1e12
        cost = sum(self.cost.line(L) for _, _, L in geo["lines"].values())
        for i, (_, sweep) in geo["arcs"].items():
            cost += self.cost.arc_scalar(geo["circles"][i][1], sweep)
        return float(cost)

    def total(self, x) -> float:
        return self._window_cost(x, 0, len(self.stops) - 1)

    def value_and_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """Cost and its gradient by central differences, each over the few
        terms that the parameter's stop touches."""
        n = len(self.stops)
        g = np.zeros(len(x))
        h = 1e-7
        xp = x.copy()
        for j, i in enumerate(self.owner):
            a, b = max(i - 2, 0), min(i + 2, n - 1)
            xp[j] = x[j] + h
            up = self._window_cost(xp, a, b)
            xp[j] = x[j] - h
            down = self._window_cost(xp, a, b)
            xp[j] = x[j]
            g[j] = (up - down) / (2 * h)
        return self.total(x), g

    def _scene_xy(self, p) -> Point:
        """A local point back in scene coordinates (u)."""
        return (float(p[0]) + self.origin[0], float(p[1]) + self.origin[1])

    def path(self, x) -> Path:
        geo = _known(self.geometry(x, 0, len(self.stops) - 1))
        segs: list[Segment] = []
        xy = self._scene_xy
        for i in range(len(self.stops)):
            for arr, sweep in self._arc_pieces(geo, i):
                c, r = geo["circles"][i]
                if sweep * r > GEOMETRY_TOL:
                    segs.append(Arc(xy(c), float(r), float(arr), float(self.stops[i].orient * sweep)))
            if i in geo["lines"]:
                p1, p2, _ = geo["lines"][i]
                segs.append(Line(xy(p1), xy(p2)))
        return Path(tuple(segs))

    def valid(self, graph: TangentGraph, x) -> bool:
        """Exact clearance and bounds of every segment under placements ``x``."""
        geo = self.geometry(x, 0, len(self.stops) - 1)
        if geo is None:
            return False
        lines = list(geo["lines"].values())
        p1 = np.array([self._scene_xy(ln[0]) for ln in lines], dtype=float).reshape(-1, 2)
        p2 = np.array([self._scene_xy(ln[1]) for ln in lines], dtype=float).reshape(-1, 2)
        if not segments_clear(graph.obstacles, graph.scene, p1, p2).all():
            return False
        for i in geo["arcs"]:
            c, r = geo["circles"][i]
            st = self.given[i]
            free = None
            for arr, sweep in self._arc_pieces(geo, i):
                if sweep * r <= GEOMETRY_TOL:
                    continue
                if free is None:
                    circle = replace(st.circle, center=self._scene_xy(c), radius=float(r))
                    free = free_arcs(circle, graph.scene, graph.obstacles, graph.corners_of)
                ok, _ = arc_ok(free, np.array([arr]), np.array([arr + st.orient * sweep]), st.orient)
                if not ok[0]:
                    return False
        return True

    def _arc_pieces(self, geo: dict, i: int) -> list[tuple[float, float]]:
        """The arc at stop ``i`` as (start angle, sweep) pieces, each under a
        full turn: a waypoint's arc that loops round its circle is split at
        the waypoint."""
        if i not in geo["arcs"]:
            return []
        arr, sweep = geo["arcs"][i]
        if i in geo["parts"] and sweep > TWO_PI - ARC_SLACK:
            into, out = geo["parts"][i]
            return [(arr, into), (arr + self.stops[i].orient * into, out)]
        return [(arr, sweep)]


def refine_stops(graph: TangentGraph, stops: list[Stop], cost: CostModel, max_radius_gain: float) -> tuple[float, Path]:
    """Best valid placement of a topology: (cost, path).

    ``max_radius_gain`` (u) is the largest radius increase a circle may take.
    L-BFGS-B runs with OpenBLAS (and any other BLAS pool) held to one thread:
    its linear algebra is tiny, and on a shared machine a pool of spinning
    threads costs more than it saves, for library callers as for the CLI.
    """
    ref = Refiner(stops, graph.scene, cost, max_radius_gain)
    x0, bounds = ref.x0()
    best_x, best_cost = x0, ref.total(x0)
    if len(x0):
        from scipy.optimize import minimize
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1):
            res = minimize(ref.value_and_grad, x0, jac=True, method="L-BFGS-B", bounds=bounds,
                           options={"maxiter": 300, "ftol": 1e-12, "gtol": 1e-8})
        if res.fun < best_cost and ref.valid(graph, res.x):
            best_x, best_cost = res.x, float(res.fun)
    return best_cost, ref.path(best_x)
