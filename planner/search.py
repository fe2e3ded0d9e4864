"""Search over a tangent graph: many sources, many targets, length or time.

A *terminal* is an oriented circle and an angle on it: for a route point, a
circle of radius 0; for a waypoint, a turning circle through the waypoint,
entered or left exactly at the waypoint's angle. A search starts from
sources (each with a cost already paid), leaves each along its circle to a
tangent, hops across the static graph, and ends on a target circle, driving
along it to the target's angle. One search gives the cheapest way into every
target at once, which is what the tour's dynamic programme needs.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from .geometry import Arc, Line, Segment
from .graph import (
    ARC_SLACK,
    Circle,
    TangentGraph,
    concat_tangents,
    free_arcs,
    FreeArcs,
    segments_clear,
    TangentTable,
    tangents_between,
)
from .scene import Scene
from .tangents import TWO_PI, ccw_gap, tangent_segments
from .tolerances import GEOMETRY_TOL

__all__ = ["CostModel", "QueryGraph", "SearchResult", "Terminal", "arc_ok", "assemble", "search", "sweep_between"]


@dataclass(frozen=True, slots=True)
class CostModel:
    """What a path costs: its length (u) or its time (s) at the speed law."""

    objective: str
    v0: float = 5.0
    turn_a: float = 10.0
    turn_b: float = 0.1

    @classmethod
    def for_scene(cls, scene: Scene, objective: str) -> CostModel:
        return cls(objective, scene.speed.straight, scene.speed.turn_a, scene.speed.turn_b)

    def line(self, length):
        """Cost of straight segments of ``length`` u."""
        return length if self.objective == "length" else length / self.v0

    def arc_scalar(self, radius: float, sweep: float) -> float:
        """:meth:`arc` for one arc, without NumPy's per-call overhead."""
        length = radius * sweep
        if self.objective == "length" or length <= 0:
            return length
        exponent = self.turn_a - self.turn_b * radius * radius
        return length * (1.0 + math.exp(min(exponent, 700.0))) / self.v0

    def arc(self, radius, sweep):
        """Cost of arcs of ``radius`` u sweeping ``sweep`` rad (>= 0)."""
        length = np.asarray(radius) * np.asarray(sweep)
        if self.objective == "length":
            return length
        radius = np.asarray(radius, dtype=float)
        with np.errstate(over="ignore"):
            v = self.v0 / (1.0 + np.exp(self.turn_a - self.turn_b * radius * radius))
        return np.where(length > 0, length / np.where(v > 0, v, 1.0), 0.0)

    def lower_bound(self, distance):
        """A cost no path covering ``distance`` u can beat (the A* heuristic)."""
        return self.line(distance)


@dataclass(frozen=True, slots=True)
class Terminal:
    """Where a search starts or ends.

    ``circle`` indexes the search's extra circles; ``orient`` is +1/-1
    (ignored for points); ``angle`` the polar angle (rad) of the waypoint on
    its circle (ignored for points); ``cost`` what was paid before a source.
    """

    circle: int
    orient: float = 1.0
    angle: float = 0.0
    cost: float = 0.0


@dataclass(frozen=True)
class SearchResult:
    """Best cost into each target (inf where unreachable) and how it was reached."""

    cost: np.ndarray
    source: np.ndarray  # index of the source used, -1 if unreachable
    chains: list  # per target: list of tangent indices (or None)
    tangents: TangentTable
    circles: list
    sources: list
    targets: list


def sweep_between(from_angle, to_angle, orient):
    """Angle (rad, >= 0) swept going from ``from_angle`` to ``to_angle`` in direction ``orient``."""
    return ccw_gap(from_angle, to_angle) if orient > 0 else ccw_gap(to_angle, from_angle)


def arc_ok(free: FreeArcs, a_from, a_to, orient):
    """Feasible arcs from ``a_from`` to ``a_to`` (arrays) on a circle with free arcs ``free``, and their sweeps."""
    a_from = np.broadcast_to(np.asarray(a_from, dtype=float), np.shape(a_to)) if np.ndim(a_to) else np.asarray(a_from)
    if free.whole:
        sweep = sweep_between(a_from, a_to, orient)
        sweep = np.where(sweep > TWO_PI - ARC_SLACK, 0.0, sweep)
        return np.ones(np.shape(sweep), dtype=bool), sweep
    i_from, p_from = free.interval_of(np.atleast_1d(a_from))
    i_to, p_to = free.interval_of(np.atleast_1d(a_to))
    diff = (p_to - p_from) * orient
    ok = (i_from >= 0) & (i_from == i_to) & (diff >= -ARC_SLACK)
    return ok, np.maximum(diff, 0.0)


class _TangentStore:
    """Directed tangents in growable arrays (capacity doubling)."""

    def __init__(self) -> None:
        self.n = 0
        self._cols: dict[str, np.ndarray] = {}

    def append(self, block: TangentTable) -> np.ndarray:
        """Add a block; return the indices it got."""
        m = len(block.length)
        if not self._cols:
            for f in TangentTable.__slots__:
                col = getattr(block, f)
                self._cols[f] = np.empty((max(m, 64),) + col.shape[1:], dtype=col.dtype)
        cap = len(self._cols["length"])
        if self.n + m > cap:
            new_cap = max(2 * cap, self.n + m)
            for f, col in self._cols.items():
                grown = np.empty((new_cap,) + col.shape[1:], dtype=col.dtype)
                grown[: self.n] = col[: self.n]
                self._cols[f] = grown
        for f in TangentTable.__slots__:
            self._cols[f][self.n : self.n + m] = getattr(block, f)
        idx = np.arange(self.n, self.n + m)
        self.n += m
        return idx

    def view(self) -> TangentTable:
        if not self._cols:
            e = np.empty(0)
            ei = np.empty(0, dtype=int)
            e2 = np.empty((0, 2))
            return TangentTable(ei, ei, e, e, e2, e2, e, e, e)
        return TangentTable(*(self._cols[f][: self.n] for f in TangentTable.__slots__))


class QueryGraph:
    """The tangent graph of one query: the static graph plus route circles.

    States are directed tangents. This is the adjacency every search method
    walks (Dijkstra/A* here, the ant colony in :mod:`planner.aco`). On a lazy
    graph a circle's tangents are worked out when a search first leaves it;
    those between static circles are kept in the graph for later queries.
    """

    def __init__(self, graph: TangentGraph, extra: list[Circle], src_circles, tgt_circles, cost: CostModel) -> None:
        scene = graph.scene
        self.graph = graph
        self.cost = cost
        self.n_static = n_static = len(graph.circles)
        self.circles = circles = list(graph.circles) + list(extra)
        self._src = src = sorted({n_static + c for c in src_circles})
        self._tgt = tgt = sorted({n_static + c for c in tgt_circles})
        self.free = list(graph.free) + [free_arcs(c, scene, graph.obstacles, graph.corners_of) for c in extra]
        self.radii = np.array([c.radius for c in circles])
        self._store = _TangentStore()
        self._groups: dict[int, np.ndarray] = {}
        usable = [k for k, f in enumerate(graph.free) if f.whole or len(f.lo)]
        if graph.lazy:
            self._static_targets = np.array(usable, dtype=int)
            self._route_targets = np.array(tgt, dtype=int)
            self._centres = np.array([c.center for c in circles], dtype=float).reshape(-1, 2)
            self._anchors = [c.anchor for c in circles]
            self._interval_table()
            return
        pairs = [(s, k) for s in src for k in usable] + [(k, t) for t in tgt for k in usable]
        pairs += [(s, t) for s in src for t in tgt if s != t]
        added = tangents_between(circles, np.array(pairs, dtype=int).reshape(-1, 2), scene, graph.obstacles)
        t = concat_tangents([graph.tangents, added])
        # Keep tangents that leave a static or source circle and join a static or target circle.
        leaves = np.zeros(len(circles), dtype=bool)
        leaves[:n_static] = True
        leaves[src] = True
        joins = np.zeros(len(circles), dtype=bool)
        joins[:n_static] = True
        joins[tgt] = True
        keep = leaves[t.frm] & joins[t.to]
        t = TangentTable(*(getattr(t, f)[keep] for f in TangentTable.__slots__))
        self._store.append(t)
        key = t.frm * 2 + (t.s_from > 0)
        order = np.argsort(key, kind="stable")
        if len(order):
            cuts = np.flatnonzero(np.diff(key[order])) + 1
            for chunk in np.split(order, cuts):
                self._groups[int(key[chunk[0]])] = chunk

    @property
    def tangents(self) -> TangentTable:
        """Every tangent worked out so far."""
        return self._store.view()

    def orient_of(self, circle: int, orient: float) -> float:
        """Points have one orientation, stored as +1."""
        return 1.0 if self.radii[circle] == 0 else float(orient)

    # -- lazy expansion ---------------------------------------------------

    def _interval_table(self) -> None:
        """Each circle's free arcs as flat arrays, for testing many angles on many circles."""
        n = len(self.circles)
        self._whole = np.array([f.whole for f in self.free], dtype=bool)
        self._n_int = np.array([0 if f.whole else len(f.lo) for f in self.free], dtype=int)
        self._lo = np.array([f.lo[0] if (not f.whole and len(f.lo)) else 0.0 for f in self.free], dtype=float)
        self._width = np.array(
            [float(ccw_gap(f.lo[0], f.hi[0])) if (not f.whole and len(f.lo)) else 0.0 for f in self.free], dtype=float
        )
        assert len(self._whole) == n

    def _on_free_arcs(self, circles: np.ndarray, angles: np.ndarray) -> np.ndarray:
        ok = self._whole[circles] | (self.radii[circles] == 0)
        one = (self._n_int[circles] == 1) & ~ok
        pos = ccw_gap(self._lo[circles] - ARC_SLACK, angles) - ARC_SLACK
        ok |= one & (pos <= self._width[circles] + ARC_SLACK)
        for i in np.flatnonzero((self._n_int[circles] > 1) & ~ok):
            ok[i] = self.free[circles[i]].interval_of(np.array([angles[i]]))[0][0] >= 0
        return ok

    def _tangents_to(self, j: int, o: float, targets: np.ndarray) -> TangentTable:
        """Valid tangents leaving circle ``j`` driven in ``o`` to any of ``targets``."""
        targets = targets[(targets != j)]
        if self._anchors[j] is not None:
            targets = np.array([k for k in targets if self._anchors[k] != self._anchors[j]], dtype=int)
        rk = self.radii[targets]
        k = np.concatenate([targets, targets[rk > 0]])
        s2 = np.concatenate([np.ones(len(targets)), -np.ones(int(np.sum(rk > 0)))])
        m = len(k)
        cj = np.broadcast_to(self._centres[j], (m, 2))
        rj = np.full(m, self.radii[j])
        p1, p2, L = tangent_segments(cj, rj, np.full(m, o), self._centres[k], self.radii[k], s2)
        ok = np.isfinite(L)
        a1 = np.arctan2(p1[:, 1] - cj[:, 1], p1[:, 0] - cj[:, 0])
        a2 = np.arctan2(p2[:, 1] - self._centres[k, 1], p2[:, 0] - self._centres[k, 0])
        if self.radii[j] > 0 and ok.any():
            idx, _ = self.free[j].interval_of(a1)
            ok &= idx >= 0
        ok[ok] = self._on_free_arcs(k[ok], a2[ok])
        sel = np.flatnonzero(ok)
        clear = segments_clear(self.graph.obstacles, self.graph.scene, p1[sel], p2[sel])
        sel = sel[clear]
        n = len(sel)
        return TangentTable(np.full(n, j), k[sel], np.full(n, o), s2[sel], p1[sel], p2[sel], L[sel], a1[sel], a2[sel])

    def _expand(self, j: int, o: float) -> np.ndarray:
        blocks = []
        if j < self.n_static:
            key = (j, o)
            if key not in self.graph.expanded:
                self.graph.expanded[key] = self._tangents_to(j, o, self._static_targets)
            blocks.append(self.graph.expanded[key])
        else:
            blocks.append(self._tangents_to(j, o, self._static_targets))
        if len(self._route_targets):
            blocks.append(self._tangents_to(j, o, self._route_targets))
        return self._store.append(concat_tangents(blocks))

    def _departures(self, circle: int, o: float) -> np.ndarray | None:
        key = int(circle * 2 + (o > 0))
        if key not in self._groups and self.graph.lazy:
            self._groups[key] = self._expand(circle, o)
        return self._groups.get(key)

    # -- adjacency ---------------------------------------------------------

    def leaving(self, circle: int, orient: float, angle: float | None):
        """Tangents leaving ``circle`` (global index) driven in ``orient``, having
        arrived at ``angle`` (None: anywhere on a point). Returns the feasible
        tangents and the cost of the arc to each plus the tangent itself."""
        o = self.orient_of(circle, orient)
        deps = self._departures(circle, o)
        if deps is None or len(deps) == 0:
            return np.empty(0, dtype=int), np.empty(0)
        t = self.tangents
        line = self.cost.line(t.length[deps])
        r = self.radii[circle]
        if r == 0:
            return deps, line
        ok, sweep = arc_ok(self.free[circle], angle, t.a1[deps], o)
        step = self.cost.arc(r, sweep) + line
        return deps[ok], np.asarray(step)[ok]

    def successors(self, e: int):
        """Tangents that can follow tangent ``e`` on the circle it joins, and the
        cost of the arc between plus the next tangent. Route circles have none."""
        t = self.tangents
        j = int(t.to[e])
        if j >= self.n_static:
            return np.empty(0, dtype=int), np.empty(0)
        return self.leaving(j, float(t.s_to[e]), float(t.a2[e]))

    def finish_cost(self, e: int, target: Terminal) -> float:
        """Cost of driving from the end of tangent ``e`` to ``target`` on its
        circle; inf when ``e`` does not join it or the arc is blocked."""
        t = self.tangents
        j = int(t.to[e])
        c = self.n_static + target.circle
        if j != c or float(t.s_to[e]) != self.orient_of(c, target.orient):
            return math.inf
        if self.radii[c] == 0:
            return 0.0
        ok, sweep = arc_ok(self.free[c], np.array([t.a2[e]]), np.array([target.angle]), t.s_to[e])
        return float(self.cost.arc(self.radii[c], sweep[0])) if ok[0] else math.inf


def search(
    graph: TangentGraph,
    extra: list[Circle],
    sources: list[Terminal],
    targets: list[Terminal],
    cost: CostModel,
    *,
    stop_at_first: bool = False,
) -> SearchResult:
    """Cheapest paths from any source to every target (multi-source A*/Dijkstra).

    ``extra`` are the route circles (points or waypoint circles) that
    ``sources`` and ``targets`` index. With several targets the heuristic is
    zero and the search runs until every target is settled.
    """
    q = QueryGraph(graph, extra, [s.circle for s in sources], [t.circle for t in targets], cost)
    n_static = q.n_static
    targets_at: dict[int, list[int]] = {}
    for ti, tg in enumerate(targets):
        targets_at.setdefault(n_static + tg.circle, []).append(ti)

    goal = None
    if stop_at_first and len(targets) == 1 and q.radii[n_static + targets[0].circle] == 0:
        goal = q.circles[n_static + targets[0].circle].center

    def h(edges: np.ndarray) -> np.ndarray:
        if goal is None:
            return np.zeros(len(edges))
        p2 = q.tangents.p2[edges]
        return cost.lower_bound(np.hypot(p2[:, 0] - goal[0], p2[:, 1] - goal[1]))

    best: dict[int, float] = {}
    parent: dict[int, int] = {}
    origin: dict[int, int] = {}
    done: set[int] = set()
    heap: list[tuple[float, float, int]] = []

    def relax(edges: np.ndarray, costs: np.ndarray, via: int, src: int) -> None:
        better = [i for i, (e, c) in enumerate(zip(edges.tolist(), costs.tolist())) if e not in done and c < best.get(e, math.inf)]
        if not better:
            return
        sel = np.asarray(better)
        hs = h(edges[sel])
        for e, c, hh in zip(edges[sel].tolist(), costs[sel].tolist(), hs.tolist()):
            best[e], parent[e], origin[e] = c, via, src
            heapq.heappush(heap, (c + hh, c, e))

    for si, src in enumerate(sources):
        deps, step = q.leaving(n_static + src.circle, src.orient, src.angle)
        relax(deps, src.cost + step, -1, si)

    final = np.full(len(targets), np.inf)
    final_edge = np.full(len(targets), -1, dtype=int)
    settled = 0
    is_settled = np.zeros(len(targets), dtype=bool)
    while heap:
        _, c_now, e = heapq.heappop(heap)
        if e < 0:  # a target settles
            ti = -e - 1
            if not is_settled[ti] and c_now <= final[ti]:
                is_settled[ti] = True
                settled += 1
                if stop_at_first or settled == len(targets):
                    break
            continue
        if e in done or c_now > best[e]:
            continue
        done.add(e)
        t = q.tangents
        for ti in targets_at.get(int(t.to[e]), ()):
            c_fin = c_now + q.finish_cost(e, targets[ti])
            if c_fin < final[ti]:
                final[ti], final_edge[ti] = c_fin, e
                heapq.heappush(heap, (c_fin, c_fin, -ti - 1))
        deps, step = q.successors(e)
        relax(deps, c_now + step, e, origin[e])

    chains: list = []
    src_used = np.full(len(targets), -1, dtype=int)
    for ti in range(len(targets)):
        e = int(final_edge[ti])
        if e < 0:
            chains.append(None)
            continue
        src_used[ti] = origin[e]
        chain = []
        while e >= 0:
            chain.append(e)
            e = parent[e]
        chains.append(chain[::-1])
    return SearchResult(final, src_used, chains, q.tangents, q.circles, list(sources), list(targets))


def assemble(result: SearchResult, ti: int, n_static: int, *, include_source_arc: bool = True,
             include_target_arc: bool = True) -> list[Segment]:
    """The segments of the best path into target ``ti``, source arc and target arc included."""
    chain = result.chains[ti]
    t, circles = result.tangents, result.circles
    src = result.sources[int(result.source[ti])]
    tgt = result.targets[ti]
    segs: list[Segment] = []

    def arc(circle: Circle, a0: float, a1: float, orient: float) -> None:
        if circle.radius <= 0:
            return
        sweep = float(sweep_between(a0, a1, orient))
        if sweep > TWO_PI - ARC_SLACK:
            sweep = 0.0
        if sweep * circle.radius > GEOMETRY_TOL:
            segs.append(Arc(circle.center, circle.radius, a0, orient * sweep))

    first = chain[0]
    if include_source_arc:
        arc(circles[n_static + src.circle], src.angle, float(t.a1[first]), float(t.s_from[first]))
    for k, e in enumerate(chain):
        if k > 0:
            prev = chain[k - 1]
            arc(circles[int(t.to[prev])], float(t.a2[prev]), float(t.a1[e]), float(t.s_to[prev]))
        segs.append(Line((float(t.p1[e, 0]), float(t.p1[e, 1])), (float(t.p2[e, 0]), float(t.p2[e, 1]))))
    if include_target_arc:
        last = chain[-1]
        arc(circles[n_static + tgt.circle], float(t.a2[last]), tgt.angle, float(t.s_to[last]))
    return segs
