"""Placement refinement of a route's topology (step 2 of :mod:`planner.route`).

A topology is a list of :class:`Stop` s: which circles the route wraps and in
which direction. :class:`Refiner` writes the route's cost in closed form as a
function of the free placements (a waypoint circle's centre angle ``phi`` and
radius ``rho``; for the time objective each corner's turning radius and the
direction its centre is set back from the corner) and :func:`refine_stops`
minimises it with a projected L-BFGS (:func:`planner.minimize.minimize_bounded`)
on its analytic gradient (:meth:`Refiner.value_and_grad`), keeping the result only if every segment still
keeps the clearance exactly (:meth:`Refiner.valid`). Where it does not, SLSQP
minimises again with each segment's clearance against the nearby obstacle
features as closed-form inequalities (:meth:`Refiner.margins`, with their
closed-form Jacobian :meth:`Refiner.margins_jacobian`), so that one
tight corner does not cost the others their optimum; only if that fails too
does the unrefined placement stand. A corner circle wider than its core plus
the clearance also moves its centre off its ring, towards its corner
(``"offset"``), so a turn touching one corner can slide onto the next.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TypeVar

import numpy as np

from .geometry import Arc, Line, Path, Point, Segment
from .graph import ARC_SLACK, Circle, TangentGraph, free_arcs, segments_clear
from .minimize import QuasiNewtonParams, minimize_bounded
from .scene import CircleObstacle, Scene
from .search import CostModel, arc_ok
from .speed import log_turn_pace, saturation_radius, turn_exponent, turn_pace, turn_pace_slope
from .tangents import TWO_PI, point_segment_distance
from .tolerances import CLEARANCE_TOL, GEOMETRY_TOL, TOUCH_TOL

__all__ = [
    "FREE_SEARCH",
    "LOG_DOMAIN_EXPONENT",
    "WIDE_STARTS",
    "WIDE_START_EXPONENT",
    "Refiner",
    "Stop",
    "refine_stops",
    "sweep_between",
    "sweep_between_array",
    "tangent_scalar",
]

_T = TypeVar("_T")

#: The time refinement works on the log of the cost (:meth:`Refiner.log_value_and_grad`)
#: when the speed law's exponent ``turn_a - turn_b rho^2`` exceeds this at
#: the smallest radius a turn may take (the pace then spans more than e^30,
#: 13 orders of magnitude, over the radii the refinement tries). The seed
#: law's is 0 at radius 10: its refinement is the linear one.
LOG_DOMAIN_EXPONENT = 30.0

#: :meth:`Refiner.log_value_and_grad` caps the log of a partial divided by
#: the cost here (an arc of no sweep adds nothing to the cost but may have
#: an astronomical pace).
_LOG_PARTIAL_CAP = 100.0

#: :meth:`Refiner.value_and_grad` differentiates a tangent of length 0 (u)
#: (two circles touching) as if it were this long: the length's derivative is
#: infinite there.
_MIN_TANGENT = 1e-9


@dataclass(frozen=True, slots=True)
class Stop:
    """One circle of a route's topology, driven in ``orient``.

    ``waypoint`` is set on a waypoint's turning circle (the point it must
    pass); ``point`` marks the route's start and end. ``pose`` marks a first
    stop that is a turning circle tangent to the start heading
    (:mod:`planner.pose`): the route leaves from ``waypoint`` (the start) on it.
    """

    circle: Circle
    orient: float
    waypoint: Point | None = None
    point: bool = False
    pose: bool = False


def _known(value: _T | None) -> _T:
    """``value``, which the topology guarantees is there (a waypoint's point, a
    circle's anchor, the geometry of a path the search found)."""
    assert value is not None
    return value


def tangent_scalar(c1: Point, r1: float, s1: float, c2: Point, r2: float, s2: float):
    """The tangent leaving circle 1 (centre ``c1``, radius ``r1`` u, driven in
    orientation ``s1``) for circle 2: (p1, p2, length u), or None where there is
    none. Scalar form of :func:`planner.tangents.tangent_segments` (circles that
    touch: one point, see there)."""
    dx, dy = c2[0] - c1[0], c2[1] - c1[1]
    k = s2 * r2 - s1 * r1
    dd = dx * dx + dy * dy
    if dd == 0:
        return None
    disc = dd - k * k
    if disc < 0:
        # |k| - |d| = -disc / (|d| + |k|) (u): how far one circle reaches into the other.
        if -disc > TOUCH_TOL * (math.sqrt(dd) + abs(k)):
            return None
        u = complex(dx, dy) / complex(0.0, k)
        u /= abs(u)
        nx, ny = -u.imag, u.real
        q1 = (c1[0] - s1 * r1 * nx, c1[1] - s1 * r1 * ny)
        q2 = (c2[0] - s2 * r2 * nx, c2[1] - s2 * r2 * ny)
        w = r1 / (r1 + r2)
        p = (q1[0] + w * (q2[0] - q1[0]), q1[1] + w * (q2[1] - q1[1]))
        return p, p, 0.0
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
    ``rho - core - clearance``), ``"offset"`` (for a circle wider than its
    core plus the clearance, at its fixed radius: the direction psi and the
    distance from its anchor, up to ``rho - core - clearance``, so a turn
    that touches one corner can slide off it to touch the next), ``"pose"``
    (a start pose's circle: its radius, the centre on the heading's normal at
    the start; the arc leaves from the start) or None.

    The cost is worked out in a local frame centred on the route's start, so
    that round-off does not grow with the scene's coordinates: at 1e6 u the
    spacing of doubles (1e-10 u) would otherwise swamp the cost's own digits
    and the optimum would move with a translation of the scene. :meth:`path`
    and :meth:`valid` return to scene coordinates.
    """

    def __init__(self, stops: list[Stop], scene: Scene, cost: CostModel, max_gain: float) -> None:
        self.origin = ox, oy = stops[0].circle.center
        self.given = stops

        def local(p: Point) -> Point:
            return (p[0] - ox, p[1] - oy)

        def local_or_none(p: Point | None) -> Point | None:
            return None if p is None else local(p)

        stops = [
            replace(
                st,
                circle=replace(st.circle, center=local(st.circle.center), anchor=local_or_none(st.circle.anchor)),
                waypoint=local_or_none(st.waypoint),
            )
            for st in stops
        ]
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
            if st.pose:
                # The start pose's circle: its centre stays on the normal to the
                # heading at the start, only its radius moves.
                kind, lo = "pose", max(scene.min_turn_radius, GEOMETRY_TOL)
            elif st.point or c.radius == 0:
                kind, lo = None, 0.0
            elif st.waypoint is not None:
                kind, lo = "waypoint", max(scene.min_turn_radius, GEOMETRY_TOL)
            elif cost.objective == "time":
                kind, lo = "corner", max(base, c.core + d)
            elif c.radius > c.core + d + GEOMETRY_TOL:
                kind, lo = "offset", c.radius
            else:
                kind, lo = None, c.radius
            self.kinds.append(kind)
            self.lows.append(lo)
            self.offsets.append(len(self.owner))
            self.owner += [i] * {"waypoint": 2, "corner": 2, "offset": 2, "pose": 1, None: 0}[kind]
        # A steep speed law (a large turn_a) is slow on every arc below its
        # saturation radius: the time refinement may widen a turn up to there,
        # and works on the log of the cost, which cannot overflow
        # (:meth:`log_value_and_grad`). The seed law saturates at 20 u, inside
        # the default gain: nothing changes for it.
        self.log_domain = False
        if cost.objective == "time":
            moving = [lo for kind, lo in zip(self.kinds, self.lows) if kind in ("corner", "waypoint", "pose")]
            if moving:
                max_gain = max(max_gain, saturation_radius(cost.turn_a, cost.turn_b) - min(moving))
            radii = [
                min(lo, st.circle.radius) if kind else st.circle.radius
                for st, kind, lo in zip(stops, self.kinds, self.lows)
            ]
            exps = [turn_exponent(r, cost.turn_a, cost.turn_b) for r in radii if r > 0]
            self.log_domain = bool(exps) and max(exps) > LOG_DOMAIN_EXPONENT
        self.max_gain = max_gain
        self._features: dict[tuple[str, int], dict[str, np.ndarray]] | None = None

    def _segment_features(self) -> dict[tuple[str, int], dict[str, np.ndarray]]:
        """Per segment of the unrefined route (``("line", i)`` from stop i to
        i + 1, ``("arc", i)`` at stop i), the obstacle features it could come
        near, in the local frame: polygon vertices ``verts``, polygon edges
        ``a``-``b`` and discs ``centres``/``radii``. Near: within the
        clearance of the segment's bounding box, plus the largest radius a circle may take (and
        for the time objective the largest radius gain): the reach of the
        placements the solver tries; :meth:`valid` checks every obstacle."""
        if self._features is not None:
            return self._features
        scene = self.scene
        ox, oy = self.origin
        geo = _known(self.geometry([], 0, len(self.stops) - 1))
        grow = self.max_gain if self.cost.objective == "time" else 0.0
        reach = scene.clearance + max((st.circle.radius for st in self.stops), default=0.0) + grow
        boxes: dict[tuple[str, int], tuple[float, float, float, float]] = {}
        for i, (p1, p2, _) in geo["lines"].items():
            boxes[("line", i)] = (min(p1[0], p2[0]), min(p1[1], p2[1]), max(p1[0], p2[0]), max(p1[1], p2[1]))
        for i in range(1, len(self.stops) - 1):
            (cx, cy), r = geo["circles"][i]
            boxes[("arc", i)] = (cx - r, cy - r, cx + r, cy + r)
        obs = []
        for ob in scene.obstacles:
            bx0, by0, bx1, by1 = ob.bbox
            obs.append((ob, (bx0 - ox, by0 - oy, bx1 - ox, by1 - oy)))
        out = {}
        for key, (x0, y0, x1, y1) in boxes.items():
            verts, ea, eb, centres, radii = [], [], [], [], []
            for ob, (bx0, by0, bx1, by1) in obs:
                if bx1 < x0 - reach or bx0 > x1 + reach or by1 < y0 - reach or by0 > y1 + reach:
                    continue
                if isinstance(ob, CircleObstacle):
                    centres.append((ob.center[0] - ox, ob.center[1] - oy))
                    radii.append(ob.radius)
                    continue
                v = [(px - ox, py - oy) for px, py in ob.vertices]
                verts += v
                ea += v
                eb += v[1:] + v[:1]
            out[key] = {
                "verts": np.array(verts, dtype=float).reshape(-1, 2),
                "a": np.array(ea, dtype=float).reshape(-1, 2),
                "b": np.array(eb, dtype=float).reshape(-1, 2),
                "centres": np.array(centres, dtype=float).reshape(-1, 2),
                "radii": np.array(radii, dtype=float),
            }
        self._features = out
        return out

    def _rows(self) -> dict[tuple[str, int], slice]:
        """Where each segment's margins sit in :meth:`margins`' vector."""
        rows, at = {}, 0
        for key, f in self._segment_features().items():
            m = 2 * len(f["verts"]) + len(f["radii"])
            rows[key] = slice(at, at + m)
            at += m
        return rows

    def _segment_margins(self, geo: dict, key: tuple[str, int]) -> np.ndarray:
        f = self._segment_features()[key]
        d = self.scene.clearance
        kind, i = key
        out: list[np.ndarray] = []
        if kind == "line":
            p1, p2, _ = geo["lines"][i]
            p1a, p2a = np.asarray(p1, dtype=float), np.asarray(p2, dtype=float)
            if len(f["verts"]):
                out.append(point_segment_distance(f["verts"], p1a, p2a) - d)
                ends = np.minimum(
                    point_segment_distance(p1a, f["a"], f["b"]), point_segment_distance(p2a, f["a"], f["b"])
                )
                out.append(np.where(_crosses(p1a, p2a, f["a"], f["b"]), -ends, ends) - d)
            if len(f["radii"]):
                out.append(point_segment_distance(f["centres"], p1a, p2a) - f["radii"] - d)
            return np.concatenate(out) if out else np.zeros(0)
        m = 2 * len(f["verts"]) + len(f["radii"])
        if i not in geo["arcs"]:
            return np.full(m, 1e3)
        arr, sweep = geo["arcs"][i]
        c, r = geo["circles"][i]
        if sweep * r <= GEOMETRY_TOL:
            return np.full(m, 1e3)
        orient = self.stops[i].orient
        ca = np.asarray(c, dtype=float)
        ends = ca + r * np.array(
            [[math.cos(arr), math.sin(arr)], [math.cos(arr + orient * sweep), math.sin(arr + orient * sweep)]]
        )

        def on_arc(p: np.ndarray) -> np.ndarray:
            ang = np.arctan2(p[:, 1] - ca[1], p[:, 0] - ca[0])
            return sweep_between_array(arr, ang, orient) <= sweep

        def to_arc(p: np.ndarray) -> np.ndarray:
            radial = np.abs(np.hypot(*(p - ca).T) - r)
            end = np.minimum(np.hypot(*(p - ends[0]).T), np.hypot(*(p - ends[1]).T))
            return np.where(on_arc(p), radial, end)

        if len(f["verts"]):
            out.append(to_arc(f["verts"]) - d)
            a, b = f["a"], f["b"]
            _, _, inner, cut = _edges_to_arc(ca, r, a, b, on_arc)
            edge = np.minimum(
                np.minimum(point_segment_distance(ends[0], a, b), point_segment_distance(ends[1], a, b)), inner
            )
            out.append(np.where(cut, -edge, edge) - d)
        if len(f["radii"]):
            out.append(to_arc(f["centres"]) - f["radii"] - d)
        return np.concatenate(out) if out else np.zeros(0)

    def margins(self, x) -> np.ndarray:
        """How far (u) each segment under placements ``x`` keeps beyond the
        clearance from each nearby obstacle feature: >= 0 where it keeps it.

        Closed form per pair: a line against every polygon vertex and disc,
        and its ends against every polygon edge (negative where it crosses
        one); an arc against every vertex and disc (the nearest point of the
        arc: radially while the feature's angle is inside the arc, else an
        end), its ends against every edge, and against an edge's nearest
        point where that falls inside the arc (negative where the edge
        crosses the arc). The inequality constraints of the constrained
        refinement; :meth:`valid` still has the last word.
        """
        rows = self._rows()
        out = np.full(max((s.stop for s in rows.values()), default=0), -1e3)
        geo = self.geometry(x, 0, len(self.stops) - 1)
        if geo is None:
            return out
        for key, sl in rows.items():
            out[sl] = self._segment_margins(geo, key)
        return out

    def margins_jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian of :meth:`margins` in the placements ``x`` (u per unit of
        each placement), in closed form.

        Per stop, its centre and radius move with its placements
        (:meth:`circle_jacobian`); per tangent, its direction as in
        :meth:`value_and_grad`, and its ends ``p = c - s r n`` with it (``n``
        the tangent's left normal, ``dn = -u d(direction)``); an arc's ends
        ``c + r (cos a, sin a)`` at its arrival and departure angles, which
        turn with the tangents in and out. A distance to a segment moves with
        the segment's ends in proportion to where its nearest point lies, a
        distance from a point along the unit vector from its nearest point.
        Each margin is differentiated on the branch :meth:`margins` takes at
        ``x`` (which feature is nearest, inside the arc or not, crossing or
        not); a margin held constant (an arc of no length) has no gradient.
        """
        rows = self._rows()
        n, m_all = len(self.stops), max((s.stop for s in rows.values()), default=0)
        jac = np.zeros((m_all, len(x)))
        geo = self.geometry(x, 0, n - 1)
        if geo is None:
            return jac
        P = len(x)
        # d centre (2, P) and d radius (P,) per stop
        dc = [np.zeros((2, P)) for _ in range(n)]
        dr = [np.zeros(P) for _ in range(n)]
        for i in range(n):
            for j, (dcx, dcy, drr) in enumerate(self.circle_jacobian(i, x)):
                dc[i][:, self.offsets[i] + j] = (dcx, dcy)
                dr[i][self.offsets[i] + j] = drr
        circles = geo["circles"]
        dtheta, dp1, dp2 = {}, {}, {}
        for i, (_, _, L) in geo["lines"].items():
            r1, r2 = circles[i][1], circles[i + 1][1]
            s1, s2 = self.stops[i].orient, self.stops[i + 1].orient
            dx, dy, k, Lg, ax, ay = _tangent_partials(circles[i], s1, circles[i + 1], s2, L)
            dth = ax * (dc[i + 1][0] - dc[i][0]) + ay * (dc[i + 1][1] - dc[i][1]) - (s2 * dr[i + 1] - s1 * dr[i]) / Lg
            u = complex(dx, dy) / complex(L, k)
            uv, nv = np.array([u.real, u.imag]), np.array([-u.imag, u.real])
            dtheta[i] = dth
            dp1[i] = dc[i] - s1 * np.outer(nv, dr[i]) + s1 * r1 * np.outer(uv, dth)
            dp2[i] = dc[i + 1] - s2 * np.outer(nv, dr[i + 1]) + s2 * r2 * np.outer(uv, dth)
        for key, sl in rows.items():
            kind, i = key
            f = self._segment_features()[key]
            if kind == "line":
                jac[sl] = self._line_jacobian(geo, i, f, dp1[i], dp2[i])
                continue
            if i not in geo["arcs"]:
                continue
            if geo["arcs"][i][1] * circles[i][1] <= GEOMETRY_TOL:
                continue
            arc = self._arc_jacobian(geo, i, f, dc[i], dr[i], dtheta[i - 1], dtheta[i])
            if len(arc):
                jac[sl] = arc
        return jac

    def _arc_jacobian(
        self, geo: dict, i: int, f: dict, dci: np.ndarray, dri: np.ndarray, dth_in: np.ndarray, dth_out: np.ndarray
    ) -> np.ndarray:
        """Rows of :meth:`margins_jacobian` for the arc at stop ``i``: its
        centre and radius moving by ``dci`` (2, P), ``dri`` (P,), the
        tangents in and out turning by ``dth_in``, ``dth_out`` (P,)."""
        arr, sweep = geo["arcs"][i]
        c, r = geo["circles"][i]
        o = self.stops[i].orient
        ca = np.asarray(c, dtype=float)
        angles = (arr, arr + o * sweep)
        ends = [ca + r * np.array([math.cos(t), math.sin(t)]) for t in angles]
        d_ends = [
            dci + np.outer([math.cos(t), math.sin(t)], dri) + r * np.outer([-math.sin(t), math.cos(t)], dt)
            for t, dt in zip(angles, (dth_in, dth_out))
        ]

        def on_arc(p: np.ndarray) -> np.ndarray:
            ang = np.arctan2(p[:, 1] - ca[1], p[:, 0] - ca[0])
            return sweep_between_array(arr, ang, o) <= sweep

        def to_arc(p: np.ndarray) -> np.ndarray:
            """d (distance from points p to the arc): radially, or to the nearer end."""
            rel = p - ca
            rho = np.hypot(*rel.T)
            sign = np.sign(rho - r)
            radial = (sign / np.maximum(rho, 1e-300))[:, None] * -rel @ dci - sign[:, None] * dri
            to0, to1 = np.hypot(*(p - ends[0]).T), np.hypot(*(p - ends[1]).T)
            first = to0 <= to1
            e = np.where(first[:, None], ends[0], ends[1])
            w = (e - p) / np.maximum(np.where(first, to0, to1), 1e-300)[:, None]
            end = np.where(first[:, None], w @ d_ends[0], w @ d_ends[1])
            return np.where(on_arc(p)[:, None], radial, end)

        out = []
        if len(f["verts"]):
            out.append(to_arc(f["verts"]))
            a, b = f["a"], f["b"]
            foot, reach, inner, cut = _edges_to_arc(ca, r, a, b, on_arc)
            d_inner = ((ca - foot) / np.maximum(reach, 1e-300)[:, None]) @ dci - dri
            cand = [point_segment_distance(e, a, b) for e in ends] + [inner]
            grads = [_point_to_segments_gradient(e, a, b) @ de for e, de in zip(ends, d_ends)] + [d_inner]
            pick = np.argmin(np.stack(cand), axis=0)
            g = np.choose(pick[:, None], [np.asarray(gr) for gr in grads])
            out.append(np.where(cut[:, None], -g, g))
        if len(f["radii"]):
            out.append(to_arc(f["centres"]))
        return np.concatenate(out) if out else np.zeros((0, len(dri)))

    def _line_jacobian(self, geo: dict, i: int, f: dict, dq1: np.ndarray, dq2: np.ndarray) -> np.ndarray:
        """Rows of :meth:`margins_jacobian` for line ``i``, its ends moving by ``dq1``, ``dq2`` (2, P)."""
        p1, p2, _ = geo["lines"][i]
        p1a, p2a = np.asarray(p1, dtype=float), np.asarray(p2, dtype=float)
        out = []

        def to_points(p: np.ndarray) -> np.ndarray:
            """d (distance from fixed points p to the segment p1-p2)."""
            ab = p2a - p1a
            denom = float(ab @ ab)
            t = np.clip((p - p1a) @ ab / denom, 0.0, 1.0) if denom > 0 else np.zeros(len(p))
            e = p1a + t[:, None] * ab - p
            w = e / np.maximum(np.hypot(*e.T), 1e-300)[:, None]
            return (w * (1 - t)[:, None]) @ dq1 + (w * t[:, None]) @ dq2

        if len(f["verts"]):
            out.append(to_points(f["verts"]))
            a, b = f["a"], f["b"]
            first = point_segment_distance(p1a, a, b) <= point_segment_distance(p2a, a, b)
            g = np.where(
                first[:, None],
                _point_to_segments_gradient(p1a, a, b) @ dq1,
                _point_to_segments_gradient(p2a, a, b) @ dq2,
            )
            out.append(np.where(_crosses(p1a, p2a, a, b)[:, None], -g, g))
        if len(f["radii"]):
            out.append(to_points(f["centres"]))
        return np.concatenate(out) if out else np.zeros((0, dq1.shape[1]))

    def _pose_normal(self, i: int) -> tuple[float, float]:
        """Unit vector from the start to the centre of start pose stop ``i``'s circle."""
        c, w = self.stops[i].circle.center, _known(self.stops[i].waypoint)
        n = math.hypot(c[0] - w[0], c[1] - w[1])
        return (c[0] - w[0]) / n, (c[1] - w[1]) / n

    def circle(self, i: int, x) -> tuple[Point, float]:
        """Centre (u) and radius (u) of stop ``i`` under placements ``x``."""
        st, kind, k = self.stops[i], self.kinds[i], self.offsets[i]
        c = st.circle
        if kind == "waypoint":
            phi, rho = x[k], x[k + 1]
            w = _known(st.waypoint)
            return (w[0] + rho * math.cos(phi), w[1] + rho * math.sin(phi)), rho
        if kind == "pose":
            w, (nx, ny) = _known(st.waypoint), self._pose_normal(i)
            return (w[0] + x[k] * nx, w[1] + x[k] * ny), x[k]
        if kind is None:
            return c.center, c.radius
        a = _known(c.anchor)
        if kind == "offset":
            back, psi = x[k], x[k + 1]
            return (a[0] + back * math.cos(psi), a[1] + back * math.sin(psi)), c.radius
        rho, psi = x[k], x[k + 1]
        back = max(rho - c.core - self.scene.clearance, 0.0)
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
            elif kind == "pose":
                x += [c.radius]
                bounds += [(lo, max(lo + self.max_gain, c.radius))]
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
                    ring = c.radius - c.core - d
                    x += [min(math.dist(c.center, a), ring), psi]
                    bounds += [(0.0, ring), (None, None)]
        return np.array(x, dtype=float), bounds

    def geometry(self, x, first: int, last: int) -> dict | None:
        """Tangents between stops ``first``..``last`` and the arcs strictly inside.

        Returns ``{"circles": {i: (centre, r)}, "lines": {i: (p1, p2, L)} (from
        stop i to i+1), "arcs": {i: (arrival angle, sweep)}}``, or None where a
        tangent does not exist.
        """
        circles = {
            i: (self.stops[i].circle.center, self.stops[i].circle.radius) if len(x) == 0 else self.circle(i, x)
            for i in range(first, last + 1)
        }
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
        st = self.stops[first]
        if st.pose and first < last:
            # The start pose's arc: from the start, along the circle, to the first tangent.
            (c, _), w, p_out = circles[first], _known(st.waypoint), lines[first][0]
            arr = math.atan2(w[1] - c[1], w[0] - c[0])
            sweep = sweep_between(arr, math.atan2(p_out[1] - c[1], p_out[0] - c[0]), st.orient)
            arcs[first] = (arr, 0.0 if sweep > TWO_PI - ARC_SLACK else sweep)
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
        """Cost (u or s) and its analytic gradient in the placements ``x``.

        The cost is :meth:`total`'s, from one :meth:`geometry` of the whole
        route. Its gradient is the chain rule through the closed form, per
        stop through its circle's centre and radius (:meth:`circle_jacobian`):
        a tangent from circle 1 to circle 2 (centre offset ``d``, ``D = |d|``,
        ``k = s2 r2 - s1 r1``) has length ``L = sqrt(D^2 - k^2)`` and
        direction ``atan2(dy, dx) - asin(k / D)``, and an arc's sweep is
        ``orient`` times the turn of the tangent direction from its arrival
        to its departure, so ``dL = (d . dd - k dk) / L`` and the direction
        moves by ``(d x dd) / D^2 - dk / L + k (d . dd) / (L D^2)``. An arc
        costs ``r sweep`` (length) or ``r sweep pace(r)`` (time, ``pace`` of
        :func:`planner.speed.turn_pace`, ``pace' = -2 b r exp(a - b r^2) / v0``).
        Where a tangent does not exist the cost is 1e12 and the gradient 0.
        At a kink (a corner's set-back reaching 0) the gradient is the one
        of the side inside the bounds; a tangent of length 0 is differentiated
        at :data:`_MIN_TANGENT` u.
        """
        n = len(self.stops)
        g = np.zeros(len(x))
        # Python floats, not NumPy scalars: the same IEEE operations, without
        # NumPy's per-operation overhead (this is the optimiser's inner loop).
        x = np.asarray(x, dtype=float).tolist()
        geo = self.geometry(x, 0, n - 1)
        if geo is None:
            return 1e12, g
        cost_model = self.cost
        timed = cost_model.objective == "time"
        w_line = 1.0 / cost_model.v0 if timed else 1.0
        circles, lines, arcs = geo["circles"], geo["lines"], geo["arcs"]
        # d cost / d (cx, cy, r) per stop, and d cost / d (tangent direction) per line
        gc = [[0.0, 0.0, 0.0] for _ in range(n)]
        w_dir = [0.0] * (n - 1)
        cost = 0.0
        for _, _, L in lines.values():
            cost += cost_model.line(L)
        law = (cost_model.v0, cost_model.turn_a, cost_model.turn_b)
        for i, (_, sweep) in arcs.items():
            r = circles[i][1]
            if timed:  # CostModel.arc_scalar, its pace kept for the gradient
                pace = turn_pace(r, *law)
                length = r * sweep
                cost += length if length <= 0 else length * pace
            else:
                cost += cost_model.arc_scalar(r, sweep)
            if sweep == 0 and self.stops[i].waypoint is None:
                # A corner's arc of no sweep: a near-full turn is dropped
                # (:meth:`geometry`), so the cost is flat on that side.
                continue
            if timed:
                dpace = turn_pace_slope(r, *law)
                c_sweep = r * pace
                c_r = sweep * (pace + r * dpace)
            else:
                c_sweep, c_r = r, sweep
            gc[i][2] += c_r
            o = self.stops[i].orient
            w_dir[i] += o * c_sweep  # departs along line i
            if i > 0:  # (a start pose's arc arrives at a fixed angle: the start)
                w_dir[i - 1] -= o * c_sweep  # arrives along line i - 1
        self._chain_rule(x, geo, gc, w_dir, w_line, g)
        return float(cost), g

    def _chain_rule(self, x, geo: dict, gc: list, w_dir: list, w_line: float, g: np.ndarray) -> None:
        """The gradient ``g`` in the placements from the cost's partials: per
        stop ``gc`` (d cost / d (cx, cy, r)), per line ``w_dir`` (d cost / d
        its direction) and ``w_line`` (d cost / d a line's length)."""
        n = len(self.stops)
        circles, lines = geo["circles"], geo["lines"]
        for i, (_, _, L) in lines.items():
            s1, s2 = self.stops[i].orient, self.stops[i + 1].orient
            dx, dy, k, Lg, ax, ay = _tangent_partials(circles[i], s1, circles[i + 1], s2, L)
            wl, wd = w_line, w_dir[i]
            # d cost / d c2 (= - d cost / d c1) and d cost / d k
            gx = wl * dx / Lg + wd * ax
            gy = wl * dy / Lg + wd * ay
            gk = -wl * k / Lg - wd / Lg
            gc[i + 1][0] += gx
            gc[i + 1][1] += gy
            gc[i][0] -= gx
            gc[i][1] -= gy
            gc[i + 1][2] += s2 * gk
            gc[i][2] -= s1 * gk
        for i in range(n):
            k0 = self.offsets[i]
            for j, (dcx, dcy, dr) in enumerate(self.circle_jacobian(i, x)):
                g[k0 + j] = gc[i][0] * dcx + gc[i][1] * dcy + gc[i][2] * dr

    def log_total(self, x) -> float:
        """``log`` of :meth:`total` (log s), worked out without overflow (time objective)."""
        return self.log_value_and_grad(x, gradient=False)[0]

    def log_value_and_grad(self, x, gradient: bool = True) -> tuple[float, np.ndarray]:
        """``log`` of the time cost (log s) and its gradient in the placements ``x``.

        The same cost as :meth:`value_and_grad`, in a form that cannot
        overflow however steep the speed law: each segment's time is kept as
        its log (an arc's ``log(r sweep) + log pace(r)``,
        :func:`planner.speed.log_turn_pace`), the total is their log-sum-exp
        ``F``, and the gradient is :meth:`value_and_grad`'s with every
        partial divided by the total first (``exp(log partial - F)``, each at
        most about 1 / the segment's length), i.e. ``d F = d cost / cost``.
        Minimising ``F`` is minimising the cost; its scale does not grow with
        the law's exponent (at ``turn_a = 700`` a radius-10 arc's pace is
        about e^690 s/u, which ``turn_pace`` caps and whose slope L-BFGS
        cannot step along). Where a tangent does not exist: ``log 1e12``, gradient 0.
        """
        n = len(self.stops)
        g = np.zeros(len(x))
        x = np.asarray(x, dtype=float).tolist()
        geo = self.geometry(x, 0, n - 1)
        if geo is None:
            return math.log(1e12), g
        cm = self.cost
        v0, a, b = cm.v0, cm.turn_a, cm.turn_b
        log_v0 = math.log(v0)
        circles, lines, arcs = geo["circles"], geo["lines"], geo["arcs"]
        logs = [math.log(L) - log_v0 for _, _, L in lines.values() if L > 0]
        arc_logs: dict[int, tuple[float, float]] = {}  # stop: (log pace, exponent)
        for i, (_, sweep) in arcs.items():
            r = circles[i][1]
            lp = log_turn_pace(r, v0, a, b)
            arc_logs[i] = (lp, turn_exponent(r, a, b))
            if r * sweep > 0:
                logs.append(math.log(r * sweep) + lp)
        if not logs:
            return -math.inf, g
        top = max(logs)
        total = top + math.log(sum(math.exp(v - top) for v in logs))
        if not gradient:
            return total, g
        gc = [[0.0, 0.0, 0.0] for _ in range(n)]
        w_dir = [0.0] * (n - 1)
        for i, (_, sweep) in arcs.items():
            if sweep == 0 and self.stops[i].waypoint is None:
                continue
            r = circles[i][1]
            lp, e = arc_logs[i]
            # pace / cost, and pace' / cost = -2 b r exp(e) / v0 / cost, through their
            # logs (e may be far beyond 709); capped where an arc of no sweep,
            # not in the total, would make them astronomical
            pace = math.exp(min(lp - total, _LOG_PARTIAL_CAP))
            dpace = -2.0 * b * r * math.exp(min(e - log_v0 - total, _LOG_PARTIAL_CAP))
            c_sweep = r * pace
            c_r = sweep * (pace + r * dpace)
            gc[i][2] += c_r
            o = self.stops[i].orient
            w_dir[i] += o * c_sweep
            if i > 0:  # (a start pose's arc: see value_and_grad)
                w_dir[i - 1] -= o * c_sweep
        self._chain_rule(x, geo, gc, w_dir, math.exp(-log_v0 - total), g)
        return total, g

    def circle_jacobian(self, i: int, x) -> list[tuple[float, float, float]]:
        """Per placement of stop ``i`` (in ``x``'s order), the derivatives of
        its circle's centre (u per unit of the placement) and radius:
        ``(d cx, d cy, d r)``; empty for a stop that does not move."""
        st, kind, k = self.stops[i], self.kinds[i], self.offsets[i]
        if kind is None:
            return []
        if kind == "waypoint":
            phi, rho = x[k], x[k + 1]
            cp, sp = math.cos(phi), math.sin(phi)
            return [(-rho * sp, rho * cp, 0.0), (cp, sp, 1.0)]
        if kind == "pose":
            nx, ny = self._pose_normal(i)
            return [(nx, ny, 1.0)]
        if kind == "offset":
            back, psi = x[k], x[k + 1]
            cp, sp = math.cos(psi), math.sin(psi)
            return [(cp, sp, 0.0), (-back * sp, back * cp, 0.0)]
        rho, psi = x[k], x[k + 1]
        c = st.circle
        back = rho - c.core - self.scene.clearance
        cp, sp = math.cos(psi), math.sin(psi)
        # The set-back's side inside the bounds: at rho = core + clearance
        # (where round-off may leave ``back`` a hair below 0) it grows with rho.
        grows = 1.0 if back >= 0 or rho >= self.lows[i] else 0.0
        back = max(back, 0.0)
        return [(grows * cp, grows * sp, 1.0), (-back * sp, back * cp, 0.0)]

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


def _tangent_partials(
    circle1: tuple[Point, float], s1: float, circle2: tuple[Point, float], s2: float, length: float
) -> tuple[float, float, float, float, float, float]:
    """Pieces of a tangent's derivatives, from circle 1 (centre, radius u;
    orientation ``s1``) to circle 2, of length ``length`` (u), on Python
    floats: the centre offset ``(dx, dy)``, ``k = s2 r2 - s1 r1``, the length
    held at least :data:`_MIN_TANGENT` ``Lg``, and ``(ax, ay)``, the turn of
    the tangent's direction per unit move of centre 2 (rad/u; ``-1 / Lg``
    per unit of ``k``): see :meth:`Refiner.value_and_grad`."""
    (c1, r1), (c2, r2) = circle1, circle2
    dx, dy = c2[0] - c1[0], c2[1] - c1[1]
    k = s2 * r2 - s1 * r1
    dd = dx * dx + dy * dy
    lg = max(length, _MIN_TANGENT)
    return dx, dy, k, lg, -dy / dd + k * dx / (lg * dd), dx / dd + k * dy / (lg * dd)


def sweep_between_array(a_from: float, a_to: np.ndarray, orient: float) -> np.ndarray:
    """:func:`sweep_between` for many end angles (rad)."""
    return np.mod(a_to - a_from, TWO_PI) if orient > 0 else np.mod(a_from - a_to, TWO_PI)


def _point_to_segments_gradient(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unit vectors (m, 2) along which the distance from point ``p`` to each
    segment ``a``-``b`` grows (from the segment's nearest point to ``p``)."""
    ab = b - a
    denom = np.sum(ab * ab, axis=1)
    t = np.where(denom > 0, np.sum((p - a) * ab, axis=1) / np.where(denom > 0, denom, 1.0), 0.0)
    e = p - (a + np.clip(t, 0.0, 1.0)[:, None] * ab)
    return e / np.maximum(np.hypot(*e.T), 1e-300)[:, None]


def _crosses(p1: np.ndarray, p2: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """True where segment p1-p2 properly crosses segments a-b."""

    def side(o, u, v):
        return (u[..., 0] - o[..., 0]) * (v[..., 1] - o[..., 1]) - (u[..., 1] - o[..., 1]) * (v[..., 0] - o[..., 0])

    d1, d2 = side(a, b, p1), side(a, b, p2)
    d3, d4 = side(p1, p2, a), side(p1, p2, b)
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def _edges_to_arc(
    ca: np.ndarray, r: float, a: np.ndarray, b: np.ndarray, on_arc
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Segments a-b (rows) against the arc on the circle (centre ``ca``, radius
    ``r`` u): each segment's point nearest the centre ``foot``, its distance
    from the centre ``reach`` (u), the distance ``inner`` (u) from the arc to a
    segment that passes outside the circle with its nearest point over the arc
    (inf otherwise), and ``cut``: True where the segment crosses the arc."""
    ab = b - a
    t = np.clip(np.sum((ca - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-300), 0.0, 1.0)
    foot = a + t[:, None] * ab
    reach = np.hypot(*(foot - ca).T)
    near = ca + r * (foot - ca) / np.maximum(reach, 1e-300)[:, None]
    inner = np.where(on_arc(near) & (reach >= r), reach - r, np.inf)
    cut = (reach < r) & _edge_cuts_arc(ca, r, a, b, on_arc)
    return foot, reach, inner, cut


def _edge_cuts_arc(c: np.ndarray, r: float, a: np.ndarray, b: np.ndarray, on_arc) -> np.ndarray:
    """True where segment a-b meets the circle (centre ``c``, radius ``r`` u) at a point of the arc."""
    ab = b - a
    fa = a - c
    A = np.sum(ab * ab, axis=1)
    B = 2 * np.sum(fa * ab, axis=1)
    C = np.sum(fa * fa, axis=1) - r * r
    disc = B * B - 4 * A * C
    ok = (disc >= 0) & (A > 0)
    sq = np.sqrt(np.where(ok, disc, 0.0))
    hit = np.zeros(len(a), dtype=bool)
    for t in ((-B - sq) / np.where(A > 0, 2 * A, 1.0), (-B + sq) / np.where(A > 0, 2 * A, 1.0)):
        inside = ok & (t >= 0) & (t <= 1)
        p = a + t[:, None] * ab
        hit |= inside & on_arc(p)
    return hit


#: The constrained refinement keeps every segment this far (u) beyond the
#: clearance minus CLEARANCE_TOL / 4, so the placements it returns pass the
#: exact test (which allows CLEARANCE_TOL) despite the solver's own slack.
_MARGIN_SLACK = 0.25 * CLEARANCE_TOL


#: The free refinement's stopping rules: a relative cost drop per iteration
#: of 1e-12, a projected gradient of 1e-8, or 300 iterations. A turn's radius
#: and its set-back angle differ in curvature by up to 1e7 (the seed tour's
#: time objective), so the model starts from the Hessian's diagonal, estimated
#: again every 50 iterations: 3-4 times fewer iterations than plain L-BFGS
#: on the seed tour's time refinements, which then reach their optimum
#: instead of stopping at the 300-iteration cap.
FREE_SEARCH = QuasiNewtonParams(max_iter=300, ftol=1e-12, gtol=1e-8, refresh=50)


def _box(bounds: list) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) arrays of :meth:`Refiner.x0`'s bounds, None as -inf / inf."""
    lo = np.array([-np.inf if b[0] is None else b[0] for b in bounds], dtype=float)
    hi = np.array([np.inf if b[1] is None else b[1] for b in bounds], dtype=float)
    return lo, hi


#: Bisections between the last valid and the first invalid point when the
#: constrained solver's answer fails the exact test (:func:`_constrained`):
#: 2^-24 of the step, far below any length that matters.
_STEP_BACK_BISECTIONS = 24


#: SciPy's SLSQP status for "iteration limit reached", and how many more
#: iterations :func:`_constrained_once` then allows from where it stopped
#: (the disc facing a corner across 2 d + 0.1 of issue 22, turned by 0.6483
#: rad: 147 in all, valid; stopped at 100 it was outside the constraints and
#: no step back towards the start was valid).
_SLSQP_ITERATION_LIMIT = 9
_SLSQP_MORE_ITERATIONS = 200

#: Rounds of the constrained solver (:func:`_constrained`), each from the
#: last round's valid answer, while they improve: near a tangent of length 0
#: SLSQP can stop short ("constraints incompatible"), at a point that depends
#: on round-off (the floor's rotation); started again from there it goes on.
_CONSTRAINED_ROUNDS = 3


def _constrained(
    ref: Refiner,
    graph: TangentGraph,
    x0: np.ndarray,
    bounds: list,
    start_cost: float,
    fun: Callable[[np.ndarray], tuple[float, np.ndarray]] | None = None,
    total: Callable[[np.ndarray], float] | None = None,
):
    """:func:`_constrained_once`, again from its answer while it had to step
    back from the solver's (:data:`_CONSTRAINED_ROUNDS` at most). ``fun`` and
    ``total`` default to the refiner's cost and its gradient, and its total.
    Returns (x, cost) or None if nothing beats ``start_cost``."""
    best = None
    for _ in range(_CONSTRAINED_ROUNDS):
        found = _constrained_once(ref, graph, x0, bounds, start_cost if best is None else best[1], fun, total)
        if found is None:
            break
        x0, cost, stepped_back = found
        best = (x0, cost)
        if not stepped_back:
            break
    return best


def _constrained_once(
    ref: Refiner,
    graph: TangentGraph,
    x0: np.ndarray,
    bounds: list,
    start_cost: float,
    fun: Callable[[np.ndarray], tuple[float, np.ndarray]] | None = None,
    total: Callable[[np.ndarray], float] | None = None,
):
    """The best valid placement the constrained solver finds from the valid
    ``x0``: SLSQP on the cost with :meth:`Refiner.margins` as inequalities,
    then, if its answer still fails the exact test, the farthest valid point
    on the way there. Returns (x, cost, whether it stepped back) or None if
    nothing beats ``start_cost``."""
    # SLSQP (and SciPy's import, about 0.3 s) only here, on the rare
    # constrained refinements; held to one BLAS thread: its linear algebra is
    # tiny, and on a shared machine a pool of spinning threads costs more
    # than it saves, for library callers as for the CLI.
    from scipy.optimize import minimize
    from threadpoolctl import threadpool_limits

    lo, hi = _box(bounds)
    cost_and_grad = ref.value_and_grad if fun is None else fun
    cost_of = ref.total if total is None else total

    def solve(start: np.ndarray, iterations: int):
        return minimize(
            cost_and_grad,
            start,
            jac=True,
            method="SLSQP",
            bounds=bounds,
            constraints=[
                {"type": "ineq", "fun": lambda x: ref.margins(x) + _MARGIN_SLACK, "jac": ref.margins_jacobian}
            ],
            options={"maxiter": iterations, "ftol": 1e-12},
        )

    with threadpool_limits(limits=1):
        res = solve(x0, 100)
        if res.status == _SLSQP_ITERATION_LIMIT and np.all(np.isfinite(res.x)) and not ref.valid(graph, res.x):
            # Stopped outside the constraints (the floor's rotation decides
            # where): go on from there; it converges within a few hundred.
            res = solve(np.clip(np.asarray(res.x, dtype=float), lo, hi), _SLSQP_MORE_ITERATIONS)
    x = np.clip(np.asarray(res.x, dtype=float), lo, hi)
    if not np.all(np.isfinite(x)):
        return None
    if ref.valid(graph, x):
        cost = cost_of(x)
        return (x, cost, False) if cost < start_cost else None
    # The constraints are a model of the exact test: step back towards x0,
    # to the last valid point on the way (bisected, so a solver answer that
    # misses the exact test by round-off still gives its cost, whatever the
    # floor's rotation).
    good, step = None, 1.0
    for _ in range(12):
        step *= 0.5
        trial = x0 + step * (x - x0)
        if ref.valid(graph, trial):
            good = trial
            break
    if good is None:
        return None
    lo_t, hi_t = step, min(2.0 * step, 1.0)
    for _ in range(_STEP_BACK_BISECTIONS):
        mid = 0.5 * (lo_t + hi_t)
        trial = x0 + mid * (x - x0)
        if ref.valid(graph, trial):
            lo_t, good = mid, trial
        else:
            hi_t = mid
    cost = cost_of(good)
    return (good, cost, True) if cost < start_cost else None


def refine_stops(
    graph: TangentGraph,
    stops: list[Stop],
    cost: CostModel,
    max_radius_gain: float,
    bound: float = math.inf,
    *,
    constrained: bool = True,
) -> tuple[float, Path]:
    """Best valid placement of a topology: (cost, path).

    ``max_radius_gain`` (u) is the largest radius increase a circle may take.
    Where the free optimum (:func:`planner.minimize.minimize_bounded`, a
    projected L-BFGS on :meth:`Refiner.value_and_grad`) cuts the clearance, the placement is
    optimised again with every segment's clearance as a constraint (SLSQP on
    :meth:`Refiner.margins`), unless the free optimum already costs at least
    ``bound`` (the best route found so far): the constrained one cannot be
    cheaper. ``constrained=False`` skips that step (the refinement before
    issue 12: all or nothing).
    """
    ref = Refiner(stops, graph.scene, cost, max_radius_gain)
    x0, bounds = ref.x0()
    best_x, best_cost = x0, ref.total(x0)
    if len(x0) and ref.log_domain:
        best_x, log_cost = _refine_log(ref, graph, x0, bounds, bound, constrained)
        best_x, log_cost = _wide_starts(ref, graph, x0, bounds, best_x, log_cost)
        return _exp_or_inf(log_cost), ref.path(best_x)
    if len(x0):
        lo, hi = _box(bounds)
        res = minimize_bounded(ref.value_and_grad, x0, lo, hi, FREE_SEARCH)
        if res.fun < best_cost and ref.valid(graph, res.x):
            best_x, best_cost = res.x, res.fun
        elif constrained and res.fun < min(best_cost, bound) - GEOMETRY_TOL:
            # The free optimum cuts the clearance somewhere: optimise again
            # with each segment's clearance as a constraint, so that one
            # tight corner does not cost all the others their optimum.
            found = _constrained(ref, graph, x0, bounds, best_cost)
            if found is not None:
                best_x, best_cost = found
        best_x, best_cost = _wide_starts(ref, graph, x0, bounds, best_x, best_cost)
    return best_cost, ref.path(best_x)


#: A time refinement also starts from wider turns where the speed law is this
#: slow at the least radius (its exponent ``turn_a - turn_b rho^2`` above
#: this: a pace e^5 ~ 150 times the straight one): a gentle law (a small
#: ``turn_b``) makes the time of a turn fall with its radius only far from
#: the least one, beyond a local minimum there. The seed law's exponent is 0.
WIDE_START_EXPONENT = 5.0

#: How many wider starts: radii spread geometrically from the least one to
#: the saturation radius (:func:`planner.speed.saturation_radius`).
WIDE_STARTS = 4


def _wide_starts(
    ref: Refiner, graph: TangentGraph, x0: np.ndarray, bounds: list, best_x: np.ndarray, best: float
) -> tuple[np.ndarray, float]:
    """``(best_x, best)`` or a better valid placement found by the free
    refinement from wider turns (:data:`WIDE_START_EXPONENT`): every corner's
    and waypoint's radius set to each of :data:`WIDE_STARTS` radii in turn,
    their set-back directions as in ``x0``. ``best`` is in the refinement's
    own units (log seconds in the log domain)."""
    cm = ref.cost
    if cm.objective != "time":
        return best_x, best
    idx = [
        ref.offsets[i] + (1 if kind == "waypoint" else 0)
        for i, kind in enumerate(ref.kinds)
        if kind in ("corner", "waypoint")
    ]
    if not idx:
        return best_x, best
    lo, hi = _box(bounds)
    r_lo = float(min(lo[k] for k in idx))
    if turn_exponent(r_lo, cm.turn_a, cm.turn_b) <= WIDE_START_EXPONENT:
        return best_x, best
    r_hi = min(float(max(hi[k] for k in idx)), saturation_radius(cm.turn_a, cm.turn_b))
    fun = ref.log_value_and_grad if ref.log_domain else ref.value_and_grad
    for j in range(1, WIDE_STARTS + 1):
        r = r_lo * (r_hi / r_lo) ** (j / WIDE_STARTS)
        start = x0.copy()
        for k in idx:
            start[k] = min(max(r, lo[k]), hi[k])
        if ref.geometry(start.tolist(), 0, len(ref.stops) - 1) is None:
            continue
        res = minimize_bounded(fun, start, lo, hi, FREE_SEARCH)
        if res.fun < best and ref.valid(graph, res.x):
            best_x, best = res.x, res.fun
    return best_x, best


def _refine_log(
    ref: Refiner, graph: TangentGraph, x0: np.ndarray, bounds: list, bound: float, constrained: bool
) -> tuple[np.ndarray, float]:
    """:func:`refine_stops` on the log of the time cost (a steep speed law,
    :attr:`Refiner.log_domain`): the same steps, compared in log seconds.
    Returns the placement and its log time (log s)."""
    lo, hi = _box(bounds)
    best_x, best_log = x0, ref.log_total(x0)
    res = minimize_bounded(ref.log_value_and_grad, x0, lo, hi, FREE_SEARCH)
    log_bound = math.log(bound) if 0.0 < bound < math.inf else (math.inf if bound > 0 else -math.inf)
    if res.fun < best_log and ref.valid(graph, res.x):
        best_x, best_log = res.x, res.fun
    elif constrained and res.fun < min(best_log, log_bound) - GEOMETRY_TOL:
        found = _constrained(ref, graph, x0, bounds, best_log, ref.log_value_and_grad, ref.log_total)
        if found is not None:
            best_x, best_log = found
    return best_x, best_log


def _exp_or_inf(log_value: float) -> float:
    """``exp(log_value)``, ``inf`` beyond the largest float (no OverflowError)."""
    return math.exp(log_value) if log_value < 709.0 else math.inf
