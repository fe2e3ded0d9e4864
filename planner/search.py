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
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from .geometry import Arc, Line, Segment
from .graph import (
    ARC_SLACK,
    Circle,
    FreeArcs,
    FreeArcsByIndex,
    FreeArcsTable,
    NearBlockers,
    TangentGraph,
    TangentTable,
    blocked_directions,
    certainly_blocked,
    concat_tangents,
    directions_covered,
    discs_blocked,
    free_arcs,
    grid_members,
    near_blockers,
    segments_clear,
    tangents_between,
)
from .scene import Scene
from .speed import turn_pace
from .tangents import TWO_PI, ccw_gap, tangent_segments
from .tolerances import ANGLE_TOL, GEOMETRY_TOL

__all__ = [
    "QUERY_ACROSS_KEPT",
    "QUERY_CACHE_CIRCLES",
    "Arrivals",
    "CostModel",
    "QueryGraph",
    "SearchResult",
    "Terminal",
    "arc_ok",
    "arc_ok_at",
    "assemble",
    "query_tangents",
    "search",
    "sweep_between",
]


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
        return length * turn_pace(radius, self.v0, self.turn_a, self.turn_b)

    def arc(self, radius, sweep):
        """Cost of arcs of ``radius`` u sweeping ``sweep`` rad (>= 0)."""
        length = np.asarray(radius) * np.asarray(sweep)
        if self.objective == "length":
            return length
        pace = turn_pace(np.asarray(radius, dtype=float), self.v0, self.turn_a, self.turn_b)
        return np.where(length > 0, length * pace, 0.0)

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
    #: every target left unsettled costs at least this much (inf: none is reachable)
    frontier: float = math.inf
    #: for a slack search on an eager graph stopped by its limit: ``resume(cutoff)``
    #: goes on with the same search up to ``cutoff`` (not below :attr:`frontier`)
    #: and gives what a new search with that cutoff (and no slack) would; None otherwise
    resume: Callable[[float], SearchResult] | None = field(default=None, repr=False, compare=False)
    #: per target, the cost of its path alone (``cost`` is this plus the
    #: target's price, :attr:`Terminal.cost`, to the bit); None: not kept
    paid: np.ndarray | None = field(default=None, repr=False, compare=False)


def sweep_between(from_angle, to_angle, orient):
    """Angle (rad, >= 0) swept going from ``from_angle`` to ``to_angle`` in direction ``orient``."""
    return ccw_gap(from_angle, to_angle) if orient > 0 else ccw_gap(to_angle, from_angle)


def arc_ok(free: FreeArcs, a_from, a_to, orient):
    """Feasible arcs from ``a_from`` to ``a_to`` (arrays) on a circle with free arcs ``free``, and their sweeps."""
    one = np.ndim(a_from) == 0
    a_from = np.broadcast_to(np.asarray(a_from, dtype=float), np.shape(a_to)) if np.ndim(a_to) else np.asarray(a_from)
    if free.whole:
        sweep = sweep_between(a_from, a_to, orient)
        sweep = np.where(sweep > TWO_PI - ARC_SLACK, 0.0, sweep)
        return np.ones(np.shape(sweep), dtype=bool), sweep
    i_from: int | np.ndarray
    p_from: float | np.ndarray
    if one:  # one start angle: its interval once
        i_from, p_from = free.interval_at(float(a_from.reshape(-1)[0]) if a_from.size else 0.0)
    else:
        i_from, p_from = free.interval_of(np.atleast_1d(a_from))
    i_to, p_to = free.interval_of(np.atleast_1d(a_to))
    diff = (p_to - p_from) * orient
    ok = (i_from >= 0) & (i_from == i_to) & (diff >= -ARC_SLACK)
    return ok, np.maximum(diff, 0.0)


def arc_ok_at(free: FreeArcs, a_from: float, a_to: float, orient: float) -> tuple[bool, float]:
    """:func:`arc_ok` for one arc (angles in rad): the same operations on floats."""
    if free.whole:
        sweep = (a_to - a_from) % TWO_PI if orient > 0 else (a_from - a_to) % TWO_PI
        return True, (0.0 if sweep > TWO_PI - ARC_SLACK else sweep)
    i_from, p_from = free.interval_at(a_from)
    i_to, p_to = free.interval_at(a_to)
    diff = (p_to - p_from) * orient
    return (i_from >= 0 and i_from == i_to and diff >= -ARC_SLACK), max(diff, 0.0)


class _TangentStore:
    """Directed tangents in growable arrays (capacity doubling), with per
    tangent its clearance status (0 untested, 1 clear, -1 blocked) and its row
    in the lazy graph's cache (-1 for tangents of this query only)."""

    def __init__(self) -> None:
        self.n = 0
        self._cols: dict[str, np.ndarray] = {}
        self.status = np.zeros(0, dtype=np.int8)
        self.sid = np.zeros(0, dtype=np.int64)

    def append(self, block: TangentTable, status: np.ndarray, sid: np.ndarray) -> np.ndarray:
        """Add a block; return the indices it got."""
        m = len(block.length)
        if not self._cols:
            for f in TangentTable.__slots__:
                col = getattr(block, f)
                self._cols[f] = np.empty((max(m, 64),) + col.shape[1:], dtype=col.dtype)
            self.status = np.zeros(max(m, 64), dtype=np.int8)
            self.sid = np.full(max(m, 64), -1, dtype=np.int64)
        cap = len(self._cols["length"])
        if self.n + m > cap:
            new_cap = max(2 * cap, self.n + m)
            for f, col in self._cols.items():
                grown = np.empty((new_cap,) + col.shape[1:], dtype=col.dtype)
                grown[: self.n] = col[: self.n]
                self._cols[f] = grown
            for name in ("status", "sid"):
                old = getattr(self, name)
                grown = np.zeros(new_cap, dtype=old.dtype)
                grown[: self.n] = old[: self.n]
                setattr(self, name, grown)
        for f in TangentTable.__slots__:
            self._cols[f][self.n : self.n + m] = getattr(block, f)
        self.status[self.n : self.n + m] = status
        self.sid[self.n : self.n + m] = sid
        idx = np.arange(self.n, self.n + m)
        self.n += m
        return idx

    def column(self, name: str) -> np.ndarray:
        """One column of the tangents stored so far (a view)."""
        return self._cols[name][: self.n]

    def view(self) -> TangentTable:
        if not self._cols:
            e = np.empty(0)
            ei = np.empty(0, dtype=int)
            e2 = np.empty((0, 2))
            return TangentTable(ei, ei, e, e, e2, e2, e, e, e)
        return TangentTable(*(self._cols[f][: self.n] for f in TangentTable.__slots__))


class _QueryFree:
    """Free arcs of a query's circles: the static graph's (worked out on first
    use on a lazy graph), then the route circles'."""

    def __init__(self, static: FreeArcsTable, extra: list[FreeArcs]) -> None:
        self._static = static
        self._n = len(static)
        self._extra = extra

    def __len__(self) -> int:
        return self._n + len(self._extra)

    def __getitem__(self, k: int) -> FreeArcs:
        return self._static[k] if k < self._n else self._extra[k - self._n]


def _static_arrays(graph: TangentGraph) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres (u), radii (u) and anchor ids of the static circles, worked out
    once per graph; circles built around the same point share an id."""
    cache = graph.cache
    if cache.anchor_ids is None:
        ids: dict = {}
        cache.anchor_ids = np.array([ids.setdefault(c.anchor, len(ids)) for c in graph.circles], dtype=np.int64)
        cache.centres = np.array([c.center for c in graph.circles], dtype=float).reshape(-1, 2)
        cache.radii = np.array([c.radius for c in graph.circles], dtype=float)
        cache.anchor_index = ids
    return cache.centres, cache.radii, cache.anchor_ids


#: The most query circles whose tangents to the static circles an eager
#: graph keeps (:func:`query_tangents`); past it the cache starts afresh.
#: The seed tour's rings keep 40 rows (72 bytes each) per circle; at most
#: 1600 per circle (200 static circles, the eager limit, both directions,
#: both orientations), about 120 MB for a full cache.
QUERY_CACHE_CIRCLES = 1024


#: How many queries' source-to-target tangents an eager graph keeps
#: (:func:`query_tangents`): a tour's legs, one of them asked again.
QUERY_ACROSS_KEPT = 8


def _rows(t: TangentTable, sel: np.ndarray) -> TangentTable:
    """The tangents of ``t`` at ``sel`` (indices or a mask), in order."""
    return TangentTable(*(getattr(t, f)[sel] for f in TangentTable.__slots__))


def query_tangents(
    graph: TangentGraph,
    circles: list[Circle],
    src: list[int],
    tgt: list[int],
    usable: list[int],
    free: FreeArcsByIndex | None = None,
) -> TangentTable:
    """The valid tangents an eager query adds: from each source circle to each
    ``usable`` static circle, from each of those to each target, then from
    each source to each target (``src`` and ``tgt`` disjoint indices into
    ``circles``, the graph's circles then the query's).

    The same rows, in the same order, as :func:`planner.graph.tangents_between`
    on those pairs keeps in those directions. A query circle's tangents to the
    static circles are worked out once per graph for both directions (a
    tangent driven backwards, orientations flipped, is the tangent back:
    :func:`planner.tangents.tangent_segments` gives it to the bit) and kept in
    ``graph.cache.query_tangents``, so a waypoint's ring circles, the
    target of one leg and the sources of the next, and a route's ends, which
    the backward search starts from again, are not worked out twice. The
    tangents between the sources and the targets of the last
    :data:`QUERY_ACROSS_KEPT` queries are kept too (``graph.cache.query_across``,
    by the sources, the targets and their circles), for a tour's leg searched again.

    When the graph prunes (:attr:`planner.graph.TangentGraph.prune`) the
    tangents with an end off its circle's free arcs are left out before
    their clearance is tested (``tangents_between`` with ``free``, the free
    arcs of ``circles`` by index, required then): no search drives them; and
    so are, before their tangents are worked out, the circle pairs that
    :func:`_pairs_blocked` proves blocked (a waypoint's ring and another's
    on the seed floor: every one of their tangents).
    """
    n_static = len(graph.circles)
    store = graph.cache.query_tangents
    if graph.prune and free is None:
        raise ValueError("query_tangents: a pruning graph needs the query circles' free arcs")
    ends_free = free if graph.prune else None
    missing = [c for c in dict.fromkeys(circles[i] for i in src + tgt) if c not in store]
    if len(store) + len(missing) > QUERY_CACHE_CIRCLES:
        store.clear()
        missing = list(dict.fromkeys(circles[i] for i in src + tgt))
    if missing:
        pairs = np.array([(n_static + m, k) for m in range(len(missing)) for k in usable], dtype=int).reshape(-1, 2)
        if ends_free is not None:
            pairs = pairs[~_pairs_blocked(graph, list(graph.circles) + missing, pairs)]
        missing_free = None
        if ends_free is not None:
            at = {circles[i]: i for i in src + tgt}
            missing_free = list(graph.free) + [ends_free[at[c]] for c in missing]
        both = tangents_between(list(graph.circles) + missing, pairs, graph.scene, graph.obstacles, missing_free)
        for m, c in enumerate(missing):
            me = n_static + m
            out = np.flatnonzero(both.frm == me)  # c -> static, in pair order
            inn = np.flatnonzero(both.to == me)
            # static -> c in the order tangents_between gives pairs (k, c):
            # by static circle, then orientations (+,+), (+,-), (-,+), (-,-).
            combo = 2 * (both.s_from[inn] < 0) + (both.s_to[inn] < 0)
            inn = inn[np.lexsort((combo, both.frm[inn]))]
            store[c] = (_rows(both, out), _rows(both, inn))
    outs = [store[circles[s]][0] for s in src]
    ins = [store[circles[t]][1] for t in tgt]
    key = (tuple(src), tuple(tgt), tuple(circles[i] for i in src + tgt))
    kept = graph.cache.query_across
    if key not in kept:
        pairs = np.array([(s, t) for s in src for t in tgt], dtype=int).reshape(-1, 2)
        if ends_free is not None:
            pairs = pairs[~_pairs_blocked(graph, circles, pairs)]
        across = tangents_between(circles, pairs, graph.scene, graph.obstacles, ends_free)
        if len(kept) >= QUERY_ACROSS_KEPT:
            del kept[next(iter(kept))]  # the oldest
        kept[key] = _rows(across, np.isin(across.frm, src))
    # The blocks one after the other, each source's rows leaving it, each target's joining it.
    t = concat_tangents(outs + ins + [kept[key]])
    n_out = [len(b.frm) for b in outs]
    n_in = [len(b.to) for b in ins]
    t.frm[: sum(n_out)] = np.repeat(np.array(src, dtype=t.frm.dtype), n_out)
    t.to[sum(n_out) : sum(n_out) + sum(n_in)] = np.repeat(np.array(tgt, dtype=t.to.dtype), n_in)
    return t


def _pairs_blocked(graph: TangentGraph, circles: list[Circle], pairs: np.ndarray) -> np.ndarray:
    """True for the circle pairs (indices into ``circles``) between which
    every tangent misses the clearance, proved in bulk: the circles of one
    route point (a waypoint's ring) in one disc about it, each such disc
    against each circle or disc of the other side (:func:`discs_blocked`)."""
    out = np.zeros(len(pairs), dtype=bool)
    hulls = graph.hulls()
    if len(pairs) == 0 or len(hulls) == 0:
        return out
    used = np.unique(pairs)
    centres = np.array([circles[i].center for i in used.tolist()], dtype=float).reshape(-1, 2)
    radii = np.array([circles[i].radius for i in used.tolist()], dtype=float)
    # A route circle stands in its group's disc: about its anchor, holding the group.
    group = np.arange(len(used))
    at: dict = {}
    for k, i in enumerate(used.tolist()):
        c = circles[i]
        if c.kind in ("waypoint", "point") and c.anchor is not None and c.obstacle < 0:
            group[k] = at.setdefault(c.anchor, k)
    disc_c, disc_r = centres.copy(), radii.copy()
    for w, g in at.items():
        members = np.flatnonzero(group == g)
        disc_c[g] = w
        disc_r[g] = max(math.dist(centres[k], w) + radii[k] for k in members.tolist())
    ends = group[np.searchsorted(used, pairs)]
    keys, inverse = np.unique(ends[:, 0] * len(used) + ends[:, 1], return_inverse=True)
    g1, g2 = keys // len(used), keys % len(used)
    proved = discs_blocked(hulls, disc_c[g1], disc_r[g1], disc_c[g2], disc_r[g2])
    return proved[inverse.reshape(-1)]


#: How many circles' near blockers a query keeps (:meth:`QueryGraph._near`).
_NEAR_KEPT = 256


class QueryGraph:
    """The tangent graph of one query: the static graph plus route circles.

    States are directed tangents. This is the adjacency every search method
    walks (Dijkstra/A* here, the ant colony in :mod:`planner.aco`). On a lazy
    graph a circle's candidate tangents are worked out when a search first
    leaves it and a tangent's clearance when a search first takes it
    (:meth:`candidates`, :meth:`validate`); :meth:`leaving` and
    :meth:`successors` give checked tangents only. What is worked out between
    static circles is kept in the graph for later queries.

    ``extra_free`` are the free arcs of ``extra`` when the caller has them
    (a waypoint's ring circles serve two legs); otherwise they are worked out.
    """

    def __init__(
        self,
        graph: TangentGraph,
        extra: list[Circle],
        src_circles,
        tgt_circles,
        cost: CostModel,
        extra_free: list[FreeArcs] | None = None,
    ) -> None:
        scene = graph.scene
        self.graph = graph
        self.cost = cost
        self.n_static = n_static = len(graph.circles)
        self.circles = circles = list(graph.circles) + list(extra)
        self._src = src = sorted({n_static + c for c in src_circles})
        self._tgt = tgt = sorted({n_static + c for c in tgt_circles})
        if extra_free is None:
            extra_free = [free_arcs(c, scene, graph.obstacles, graph.corners_of) for c in extra]
        self.free = _QueryFree(graph.free, list(extra_free))
        self._store = _TangentStore()
        self._groups: dict[int, np.ndarray] = {}
        self._window: tuple[np.ndarray, float] | None = None
        self._window_key: tuple | None = None
        self._near_blockers: dict[int, NearBlockers] = {}
        #: per (circle, orientation) key, what leaving it costs whatever the
        #: arrival: the departures, their line costs and where they leave
        #: (their angles, or their free intervals and positions in them)
        self._leave: dict[int, tuple] = {}
        #: per route circle, its turn pace (s/u) for :meth:`finish_cost`
        self._pace: dict[int, float] = {}
        self._blocked_dirs: dict[tuple[int, float], tuple[np.ndarray, np.ndarray]] = {}
        #: per grid cell, the least goal distance less radius of its circles (for the window)
        self._cell_goal: np.ndarray | None = None
        self._reach = graph.prune_reach * max(scene.clearance, 1.0)
        if graph.lazy:
            centres, radii, aid = _static_arrays(graph)
            self.radii = np.concatenate([radii, [c.radius for c in extra]])
            self._static_targets = np.arange(n_static)
            self._route_targets = np.array(tgt, dtype=int)
            self._centres = np.concatenate([centres, np.array([c.center for c in extra], dtype=float).reshape(-1, 2)])
            index = graph.cache.anchor_index
            extra_ids = [
                index.get(c.anchor, len(index) + k) if c.anchor is not None else -1 - k for k, c in enumerate(extra)
            ]
            self._anchor_id = np.concatenate([aid, np.array(extra_ids, dtype=np.int64)])
            return
        self.radii = np.array([c.radius for c in circles])
        usable = [k for k in range(n_static) if graph.free[k].whole or len(graph.free[k].lo)]
        if set(src) & set(tgt):
            pairs = [(s, k) for s in src for k in usable] + [(k, t) for t in tgt for k in usable]
            pairs += [(s, t) for s in src for t in tgt if s != t]
            added = tangents_between(circles, np.array(pairs, dtype=int).reshape(-1, 2), scene, graph.obstacles)
        else:
            added = query_tangents(graph, circles, src, tgt, usable, self.free)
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
        m = len(t.length)
        self._store.append(t, np.ones(m, dtype=np.int8), np.full(m, -1, dtype=np.int64))
        key = t.frm * 2 + (t.s_from > 0)
        order = np.argsort(key, kind="stable")
        if len(order):
            cuts = np.flatnonzero(np.diff(key[order])) + 1
            for chunk in np.split(order, cuts):
                self._groups[int(key[chunk[0]])] = chunk

    @property
    def tangents(self) -> TangentTable:
        """Every tangent worked out so far (checked or not: see :meth:`validate`)."""
        return self._store.view()

    @property
    def n_tangents(self) -> int:
        return self._store.n

    def column(self, name: str) -> np.ndarray:
        """One column of :attr:`tangents` (a view, without building the table)."""
        return self._store.column(name)

    def orient_of(self, circle: int, orient: float) -> float:
        """Points have one orientation, stored as +1."""
        return 1.0 if self.radii[circle] == 0 else float(orient)

    # -- lazy expansion ---------------------------------------------------

    def _tangents_to(self, j: int, o: float, targets: np.ndarray) -> TangentTable:
        """Candidate tangents leaving circle ``j`` driven in ``o`` to any of
        ``targets``: they exist, leave ``j`` on its free arcs and are not
        proved blocked in bulk (:func:`certainly_blocked`, when the graph
        prunes). Whether they
        keep the clearance is tested when a search takes them
        (:meth:`validate`); whether they join a target on its free arcs, when
        the arc that follows is priced (:func:`arc_ok`)."""
        targets = targets[targets != j]
        if self._anchor_id[j] >= 0:
            targets = targets[self._anchor_id[targets] != self._anchor_id[j]]
        if self.graph.prune and len(targets):
            targets = self._visible_far(j, o, targets)
        rk = self.radii[targets]
        k = np.concatenate([targets, targets[rk > 0]])
        s2 = np.concatenate([np.ones(len(targets)), -np.ones(int(np.sum(rk > 0)))])
        m = len(k)
        cj = np.broadcast_to(self._centres[j], (m, 2))
        rj = np.full(m, self.radii[j])
        p1, p2, L = tangent_segments(cj, rj, np.full(m, o), self._centres[k], self.radii[k], s2)
        sel = np.flatnonzero(np.isfinite(L))
        p1, p2, L, k, s2 = p1[sel], p2[sel], L[sel], k[sel], s2[sel]
        a1 = np.arctan2(p1[:, 1] - self._centres[j, 1], p1[:, 0] - self._centres[j, 0])
        if self.radii[j] > 0 and len(a1):
            idx, _ = self.free[j].interval_of(a1)
            on = idx >= 0
            p1, p2, L, k, s2, a1 = p1[on], p2[on], L[on], k[on], s2[on], a1[on]
        if self.graph.prune and len(k):
            off = ~certainly_blocked(self._near(j), self.graph.scene, self.radii[j], p1, p2)
            p1, p2, L, k, s2, a1 = p1[off], p2[off], L[off], k[off], s2[off], a1[off]
        a2 = np.arctan2(p2[:, 1] - self._centres[k, 1], p2[:, 0] - self._centres[k, 0])
        n = len(k)
        return TangentTable(np.full(n, j), k, np.full(n, o), s2, p1, p2, L, a1, a2)

    def _blocked(self, j: int, o: float) -> tuple[np.ndarray, np.ndarray]:
        """:func:`blocked_directions` of circle ``j`` driven in ``o``, once per query."""
        key = (j, o)
        got = self._blocked_dirs.get(key)
        if got is None:
            got = self._blocked_dirs[key] = blocked_directions(self._near(j), float(self.radii[j]), o)
        return got

    def _near(self, j: int) -> NearBlockers:
        """The blockers near circle ``j`` (:func:`near_blockers`), kept for the
        last ``_NEAR_KEPT`` circles asked about (a circle's two orientations
        are mostly expanded close together; each set holds hundreds of points)."""
        near = self._near_blockers.pop(j, None)
        if near is None:
            near = near_blockers(self.graph.blockers(), self._centres[j], self._reach)
            if len(self._near_blockers) >= _NEAR_KEPT:
                del self._near_blockers[next(iter(self._near_blockers))]
        self._near_blockers[j] = near  # most recent last
        return near

    def tangents_from(self, circle: int, orient: float) -> TangentTable:
        """Every candidate tangent a search may take leaving ``circle`` (global
        index) driven in ``orient`` for a static circle, clearance untested:
        what a lazy graph's expansion works out, without the search window
        (for tests and diagnostics)."""
        o = self.orient_of(circle, orient)
        return self._tangents_to(circle, o, self._static_for(circle, o))

    def _visible_far(self, j: int, o: float, targets: np.ndarray) -> np.ndarray:
        """``targets`` less the far ones that every tangent from circle ``j``
        driven in ``o`` reaches only through directions blocked nearby
        (:func:`blocked_directions` within the graph's ``prune_reach``)."""
        reach = self._reach
        cj, rj = self._centres[j], float(self.radii[j])
        v = self._centres[targets] - cj
        dist = np.hypot(v[:, 0], v[:, 1])
        rk = self.radii[targets]
        far = dist - rj - rk >= reach
        if not far.any():
            return targets
        starts, ends = self._blocked(j, o)
        if len(starts) == 0:
            return targets
        fi = np.flatnonzero(far)
        theta = np.arctan2(v[fi, 1], v[fi, 0])
        beta = np.arcsin(np.minimum((rj + rk[fi]) / dist[fi], 1.0)) + ANGLE_TOL
        drop = np.zeros(len(targets), dtype=bool)
        drop[fi] = directions_covered(starts, ends, theta - beta, theta + beta)
        return targets[~drop]

    def set_window(self, goal_dist: np.ndarray, limit: float) -> None:
        """Expand only toward circles that a path under ``limit`` can use.

        ``goal_dist`` is each circle's distance (u) from the nearest target
        point. A tangent from circle ``j`` to ``k`` reached at cost ``g``
        costs at least ``g + lower_bound(|c_j c_k| - r_j - r_k + goal_dist_k
        - r_k)`` by the time it reaches a target, so circles past ``limit``
        are left out (:meth:`candidates` with ``g_low``). Call before the search
        expands anything; the limit may only shrink afterwards.
        """
        self._window = (goal_dist, limit)
        self._window_key = (goal_dist.tobytes(), limit)
        self._cell_goal = None

    def _in_window(self, j: int, o: float, g_low: float) -> np.ndarray | None:
        """The static circles a window lets circle ``j`` (left at cost ``g_low`` or more) reach, or None: all."""
        if self._window is None or not math.isfinite(g_low):
            return None
        goal_dist, limit = self._window
        among = self._coarse(j, o, g_low) if self.graph.prune else self._static_targets
        c, r = self._centres[among], self.radii[among]
        reach = np.hypot(c[:, 0] - self._centres[j, 0], c[:, 1] - self._centres[j, 1]) - self.radii[j] - r
        bound = np.maximum(reach, 0.0) + np.maximum(goal_dist[among] - r, 0.0)
        return among[g_low + np.asarray(self.cost.lower_bound(bound)) <= limit]

    def _static_for(self, j: int, o: float) -> np.ndarray:
        """The static circles an expansion of ``j`` in ``o`` without a window tries (ascending)."""
        return self._coarse(j, o, -math.inf) if self.graph.prune else self._static_targets

    def _coarse(self, j: int, o: float, g_low: float) -> np.ndarray:
        """The static circles (ascending) of the grid cells (:meth:`TangentGraph.grid`)
        that pass, as a whole, the window (when ``g_low`` is finite) and the
        far-direction test of :meth:`_visible_far`: every circle left out
        would fail them one by one."""
        grid = self.graph.grid()
        cj, rj = self._centres[j], float(self.radii[j])
        v = grid.centre - cj
        dist = np.hypot(v[:, 0], v[:, 1])
        # No circle of a cell is nearer (edge to edge) than this; a hair less against round-off.
        gap = np.maximum(dist - grid.half - grid.rmax - rj - GEOMETRY_TOL, 0.0)
        keep = np.ones(len(dist), dtype=bool)
        if self._window is not None and math.isfinite(g_low):
            goal_dist, limit = self._window
            if self._cell_goal is None:
                r = self.radii[: self.n_static]
                self._cell_goal = np.minimum.reduceat((goal_dist[: self.n_static] - r)[grid.order], grid.start)
            bound = gap + np.maximum(self._cell_goal - GEOMETRY_TOL, 0.0)
            keep = g_low + np.asarray(self.cost.lower_bound(bound)) <= limit
        far = np.flatnonzero(keep & (gap >= self._reach))
        if len(far):
            starts, ends = self._blocked(j, o)
            if len(starts):
                theta = np.arctan2(v[far, 1], v[far, 0])
                d = dist[far]
                half = (
                    np.arcsin(np.minimum(grid.half / d, 1.0))
                    + np.arcsin(np.minimum((rj + grid.rmax[far]) / np.maximum(d - grid.half, GEOMETRY_TOL), 1.0))
                    + ANGLE_TOL
                )
                keep[far[directions_covered(starts, ends, theta - half, theta + half)]] = False
        return grid_members(grid, np.flatnonzero(keep))

    def _with_route(self, j: int, o: float, targets: np.ndarray) -> tuple[TangentTable, TangentTable | None]:
        """:meth:`_tangents_to` for static ``targets`` and, in the same call
        (one bulk proof for both, not two), for the route's targets: the two
        blocks, the second None when the query has no route targets. Each
        candidate is worked out on its own, so the blocks are what two calls
        would give."""
        if not len(self._route_targets):
            return self._tangents_to(j, o, targets), None
        both = self._tangents_to(j, o, np.concatenate([targets, self._route_targets]))
        route = both.to >= self.n_static
        return _rows(both, ~route), _rows(both, route)

    def _wider(self, j: int, o: float, window: np.ndarray) -> tuple[TangentTable, int] | None:
        """A kept windowed expansion of static circle ``j`` driven in ``o``, by
        any search, whose window held every circle of ``window``: ``(tangents,
        first)``, or None. Each candidate tangent is worked out on its own
        (:meth:`_tangents_to`: the window only picks the circles tried), so its
        rows toward ``window`` are what expanding toward ``window`` gives."""
        for held, block, first in self.graph.cache.windows.get((j, o), ()):
            if len(held) >= len(window) and np.isin(window, held, assume_unique=True).all():
                return block, first
        return None

    def _expand(self, j: int, o: float, g_low: float = -math.inf) -> np.ndarray:
        blocks, status, sid = [], [], []
        cache = self.graph.cache
        routed: TangentTable | None = None  # the route targets' block, when worked out with the static one
        window = self._in_window(j, o, g_low) if (j, o) not in cache.expanded else None
        if window is not None:
            # A windowed expansion is kept too, for the same query asked again,
            # and for later searches whose windows it holds.
            wkey = (j, o, g_low, self._window_key) if j < self.n_static else None
            wider = self._wider(j, o, window) if wkey is not None and wkey not in cache.windowed else None
            if wider is not None:
                full, at = wider
                rows = np.flatnonzero(np.isin(full.to, window))
                block, first = _rows(full, rows), -2
                status.append(cache.status[at + rows])
                sid.append(at + rows)
            elif wkey is None or wkey not in cache.windowed:
                block, routed = self._with_route(j, o, window)
                first = cache.add(block) if wkey is not None else -1
                if wkey is not None:
                    cache.windowed[wkey] = (block, first)
                    held = window.astype(np.int32)
                    cache.windows.setdefault((j, o), []).append((held, block, first))
            else:
                block, first = cache.windowed[wkey]
            m = len(block.length)
            blocks.append(block)
            if first >= 0:
                status.append(cache.status[first : first + m])
                sid.append(np.arange(first, first + m))
            elif first == -1:
                status.append(np.zeros(m, dtype=np.int8))
                sid.append(np.full(m, -1))
        elif j < self.n_static:
            key = (j, o)
            if key not in cache.expanded:
                block, routed = self._with_route(j, o, self._static_for(j, o))
                cache.expanded[key] = (block, cache.add(block))
            block, first = cache.expanded[key]
            m = len(block.length)
            blocks.append(block)
            status.append(cache.status[first : first + m])
            sid.append(np.arange(first, first + m))
        else:
            block, routed = self._with_route(j, o, self._static_for(j, o))
            blocks.append(block)
            status.append(np.zeros(len(block.length), dtype=np.int8))
            sid.append(np.full(len(block.length), -1))
        if len(self._route_targets):
            block = routed if routed is not None else self._tangents_to(j, o, self._route_targets)
            blocks.append(block)
            status.append(np.zeros(len(block.length), dtype=np.int8))
            sid.append(np.full(len(block.length), -1))
        return self._store.append(concat_tangents(blocks), np.concatenate(status), np.concatenate(sid))

    def _departures(self, circle: int, o: float, g_low: float = -math.inf) -> np.ndarray | None:
        key = int(circle * 2 + (o > 0))
        if key not in self._groups and self.graph.lazy:
            self._groups[key] = self._expand(circle, o, g_low)
        return self._groups.get(key)

    def validate(self, edges: np.ndarray) -> np.ndarray:
        """Whether each tangent in ``edges`` keeps the clearance (tested on
        first asking, in one batch, and remembered)."""
        edges = np.asarray(edges, dtype=int)
        store = self._store
        unknown = edges[store.status[edges] == 0]
        if len(unknown):
            cache = self.graph.cache
            sid = store.sid[unknown]
            kept = sid >= 0
            store.status[unknown[kept]] = cache.status[sid[kept]]
            todo = np.unique(unknown[store.status[unknown] == 0])
            if len(todo):
                p1, p2 = store.column("p1")[todo], store.column("p2")[todo]
                val = np.where(segments_clear(self.graph.obstacles, self.graph.scene, p1, p2), 1, -1).astype(np.int8)
                store.status[todo] = val
                sid = store.sid[todo]
                kept = sid >= 0
                cache.status[sid[kept]] = val[kept]
        return store.status[edges] > 0

    def status(self, e: int) -> int:
        """0: clearance of tangent ``e`` not tested yet, 1 clear, -1 blocked."""
        return int(self._store.status[e])

    # -- adjacency ---------------------------------------------------------

    def candidates(self, circle: int, orient: float, angle: float | None, g_low: float = -math.inf):
        """Tangents that may leave ``circle`` (global index) driven in
        ``orient``, having arrived at ``angle`` (None: anywhere on a point),
        their clearance not necessarily tested: the tangents and the cost of
        the arc to each plus the tangent itself. ``g_low`` bounds from below
        the cost at which any search state leaves this circle (for the window,
        :meth:`set_window`)."""
        o = self.orient_of(circle, orient)
        deps = self._departures(circle, o, g_low)
        if deps is None or len(deps) == 0:
            return np.empty(0, dtype=int), np.empty(0)
        # :func:`arc_ok` and :meth:`CostModel.arc` on the departures, the same
        # floating-point operations, with what does not depend on the arrival
        # worked out once per circle and orientation.
        key = int(circle * 2 + (o > 0))
        got = self._leave.get(key)
        if got is None or got[0] is not deps:
            line = np.asarray(self.cost.line(self._store.column("length")[deps]), dtype=float)
            r = self.radii[circle]
            free = self.free[circle] if r != 0 else None
            a1 = self._store.column("a1")[deps]
            at = None if free is None or free.whole else free.interval_of(np.atleast_1d(a1))
            pace = None
            if self.cost.objective != "length":
                pace = turn_pace(np.asarray(r, dtype=float), self.cost.v0, self.cost.turn_a, self.cost.turn_b)
            got = self._leave[key] = (deps, line, r, free, a1, at, pace)
        _, line, r, free, a1, at, pace = got
        if free is None:
            return deps, line
        assert angle is not None, "a circle is left from where it was arrived at"
        if at is None:  # wholly free
            sweep = np.mod(a1 - angle, TWO_PI) if o > 0 else np.mod(angle - a1, TWO_PI)
            sweep = np.where(sweep > TWO_PI - ARC_SLACK, 0.0, sweep)
            ok = None
        else:
            i_from, p_from = free.interval_at(float(angle))
            diff = (at[1] - p_from) * o
            ok = (i_from >= 0) & (i_from == at[0]) & (diff >= -ARC_SLACK)
            sweep = np.maximum(diff, 0.0)
        length = r * sweep
        arc = length if pace is None else np.where(length > 0, length * pace, 0.0)
        step = arc + line
        return (deps, step) if ok is None else (deps[ok], step[ok])

    def leaving(self, circle: int, orient: float, angle: float | None):
        """:meth:`candidates` that keep the clearance."""
        deps, step = self.candidates(circle, orient, angle)
        ok = self.validate(deps)
        return deps[ok], step[ok]

    def successor_candidates(self, e: int, g_low: float = -math.inf):
        """:meth:`candidates` after tangent ``e``, on the circle it joins. Route circles have none."""
        j = int(self._store.column("to")[e])
        if j >= self.n_static:
            return np.empty(0, dtype=int), np.empty(0)
        return self.candidates(j, float(self._store.column("s_to")[e]), float(self._store.column("a2")[e]), g_low)

    def successors(self, e: int):
        """Tangents that can follow tangent ``e`` on the circle it joins, and the
        cost of the arc between plus the next tangent. Route circles have none."""
        deps, step = self.successor_candidates(e)
        ok = self.validate(deps)
        return deps[ok], step[ok]

    def finish_cost(self, e: int, target: Terminal) -> float:
        """Cost of driving from the end of tangent ``e`` to ``target`` on its
        circle; inf when ``e`` does not join it or the arc is blocked."""
        st = self._store
        j = int(st.column("to")[e])
        c = self.n_static + target.circle
        s_to = float(st.column("s_to")[e])
        if j != c or s_to != self.orient_of(c, target.orient):
            return math.inf
        if self.radii[c] == 0:
            return 0.0
        ok, sweep = arc_ok_at(self.free[c], float(st.column("a2")[e]), float(target.angle), s_to)
        if not ok:
            return math.inf
        # CostModel.arc on one arc, the same floating-point operations (its pace by NumPy, once per circle)
        length = float(self.radii[c]) * sweep
        if self.cost.objective == "length" or not length > 0:
            return length if self.cost.objective == "length" else 0.0
        pace = self._pace.get(c)
        if pace is None:
            cm = self.cost
            pace = self._pace[c] = float(turn_pace(np.asarray(self.radii[c], dtype=float), cm.v0, cm.turn_a, cm.turn_b))
        return length * pace


def _chain(parent: dict[int, int], e: int) -> list[int]:
    """The tangents of the best path ending with tangent ``e``, first to last."""
    chain = []
    while e >= 0:
        chain.append(e)
        e = parent[e]
    return chain[::-1]


class Arrivals:
    """Where settled tangents arrived on one static circle driven in one
    orientation, and at what cost: the angles (rad), costs, and, on a circle
    with free arcs, each angle's free interval and position in it (worked out
    once, on arrival, for every later :meth:`dominates`)."""

    __slots__ = ("angle", "cost", "interval", "pos")

    def __init__(self) -> None:
        self.angle: list[float] = []
        self.cost: list[float] = []
        self.interval: list[int] = []
        self.pos: list[float] = []

    def add(self, free: FreeArcs, angle: float, cost: float) -> None:
        self.angle.append(angle)
        self.cost.append(cost)
        if not free.whole:
            i, p = free.interval_at(float(angle))
            self.interval.append(i)
            self.pos.append(p)

    def dominates(
        self, radius: float, free: FreeArcs, cost: CostModel, orient: float, angle: float, cost_in: float
    ) -> bool:
        """Whether arriving on the circle (``radius`` u, free arcs ``free``,
        driven in ``orient``, costs by ``cost``) at ``angle``
        (rad) for ``cost_in`` is no better than an earlier arrival driven on
        along the circle to ``angle``: then every way on from here is at least
        as cheap from there (the sweeps add up on one free interval), and this
        arrival need not be checked or expanded. The same test, earlier
        arrival by earlier arrival, as :func:`arc_ok` and
        :meth:`CostModel.arc` make it, in the same floating-point operations
        (on floats: the arrivals per circle are few)."""
        if not any(c <= cost_in for c in self.cost):
            return False
        r = float(radius)
        if r == 0:
            return True
        pace = turn_pace(r, cost.v0, cost.turn_a, cost.turn_b) if cost.objective != "length" else 0.0
        if free.whole:
            for a, c in zip(self.angle, self.cost):
                if c > cost_in:
                    continue
                sweep = (angle - a) % TWO_PI if orient > 0 else (a - angle) % TWO_PI
                if sweep > TWO_PI - ARC_SLACK:
                    sweep = 0.0
                length = r * sweep
                if pace and length > 0:
                    length = length * pace
                if c + length <= cost_in:
                    return True
            return False
        i_to, p_to = free.interval_at(float(angle))
        for c, i_from, pos in zip(self.cost, self.interval, self.pos):
            if c > cost_in:
                continue
            diff = (p_to - pos) * orient
            if i_from < 0 or i_from != i_to or diff < -ARC_SLACK:
                continue
            length = r * max(diff, 0.0)
            if pace and length > 0:
                length = length * pace
            if c + length <= cost_in:
                return True
        return False


def _terminal_points(q: QueryGraph, targets: list[Terminal]) -> np.ndarray:
    """Where each target's path ends (u): the point, or the target's angle on its circle."""
    out = []
    for tg in targets:
        c = q.circles[q.n_static + tg.circle]
        if c.radius == 0:
            out.append(c.center)
        else:
            out.append((c.center[0] + c.radius * math.cos(tg.angle), c.center[1] + c.radius * math.sin(tg.angle)))
    return np.unique(np.array(out, dtype=float).reshape(-1, 2), axis=0)


#: With more distinct target points than this, the search runs without a heuristic.
_MAX_HEURISTIC_POINTS = 16
#: First and largest number of a bundle's candidate tangents tested for clearance at once.
_FIRST_BATCH, _LAST_BATCH = 16, 1024


def search(
    graph: TangentGraph,
    extra: list[Circle],
    sources: list[Terminal],
    targets: list[Terminal],
    cost: CostModel,
    *,
    stop_at_first: bool = False,
    cutoff: float = math.inf,
    slack: float = math.inf,
    extra_free: list[FreeArcs] | None = None,
    stop_when: Callable[[int, list[int], QueryGraph], bool] | None = None,
) -> SearchResult:
    """Cheapest paths from any source to every target (multi-source A*).

    ``extra`` are the route circles (points or waypoint circles) that
    ``sources`` and ``targets`` index; a target's ``cost`` is added to what
    reaching it costs (so targets settle in order of the sum). The heuristic is the straight-line
    bound to the nearest target's end point (consistent, so the targets
    settle in order of cost) and the search runs until every target is
    settled, the first with ``stop_at_first``, or the keys pass ``cutoff``
    (or the first settled target's cost plus ``slack``, or the cost of the
    target settled when ``stop_when(target, chain, query_graph)`` first
    says so): then
    :attr:`SearchResult.frontier` bounds from below the cost of every target
    left unsettled (inf when every target settled or none can be reached).

    Each settled tangent's successors form one *bundle*, sorted by key, that
    has one entry in the heap at a time; a candidate's clearance is tested
    when it reaches the top (with the next few of its bundle, in a batch
    that doubles), so the many candidates that never do cost no test.

    On a lazy graph a search whose keys are bounded (a finite ``cutoff``; or
    a first-target or slack search, which starts with a guessed limit a
    little above the straight-line bound and searches again with a wider one
    until it has its first target) only expands toward the circles that a
    path under the limit can use (:meth:`QueryGraph.set_window`), so a
    circle's expansion costs what lies in the search's ellipse, not the
    whole floor.
    """
    fired = []

    def when(ti: int, chain: list[int], q: QueryGraph) -> bool:
        stop = stop_when is not None and stop_when(ti, chain, q)
        fired.append(stop)
        return stop

    args = (
        graph,
        extra,
        sources,
        targets,
        cost,
        stop_at_first,
        cutoff,
        slack,
        extra_free,
        when if stop_when is not None else None,
    )
    if not graph.lazy or math.isfinite(cutoff) or not (stop_at_first or math.isfinite(slack) or stop_when):
        return _search(*args, None)
    turn = max(graph.scene.clearance, graph.scene.min_turn_radius, 1.0)
    widen = 0.01
    while True:
        fired.clear()
        res = _search(*args, (widen, float(cost.lower_bound(10 * turn))))
        if (any(fired) or stop_when is None) and np.isfinite(res.cost).any():
            return res
        if widen > 1.0:  # a maze: search without a limit
            return _search(*args, None)
        widen *= 4


def _search(
    graph: TangentGraph,
    extra: list[Circle],
    sources: list[Terminal],
    targets: list[Terminal],
    cost: CostModel,
    stop_at_first: bool,
    cutoff: float,
    slack: float,
    extra_free: list[FreeArcs] | None,
    stop_when,
    guess: tuple[float, float] | None,
) -> SearchResult:
    """One run of :func:`search`; ``guess`` = (fraction, extra cost): start
    with the limit ``f0 * (1 + fraction) + extra`` over the cheapest initial key ``f0``."""
    q = QueryGraph(graph, extra, [s.circle for s in sources], [t.circle for t in targets], cost, extra_free)
    n_static = q.n_static
    targets_at: dict[int, list[int]] = {}
    for ti, tg in enumerate(targets):
        targets_at.setdefault(n_static + tg.circle, []).append(ti)
    goals = _terminal_points(q, targets) if targets else np.empty((0, 2))
    use_h = 0 < len(goals) <= _MAX_HEURISTIC_POINTS
    # What every target adds on top (its price): a constant the heuristic may carry.
    h_add = min((t.cost for t in targets), default=0.0) if use_h else 0.0

    def h(edges: np.ndarray) -> np.ndarray:
        if not use_h:
            return np.zeros(len(edges))
        p2 = q.column("p2")[edges]
        d = np.full(len(edges), np.inf)
        for gx, gy in goals:
            d = np.minimum(d, np.hypot(p2[:, 0] - gx, p2[:, 1] - gy))
        return np.asarray(cost.lower_bound(d), dtype=float) + h_add

    done = np.zeros(1024, dtype=bool)
    best = np.full(1024, np.inf)  # cheapest cost pushed so far, per tangent
    parent: dict[int, int] = {}
    origin: dict[int, int] = {}
    bundles: list[tuple[np.ndarray, np.ndarray, np.ndarray, int, int]] = []
    batch: list[int] = []
    heap: list[tuple[float, float, int, int]] = []
    pruned = False
    limit = cutoff

    def push(edges: np.ndarray, g: np.ndarray, via: int, src: int) -> None:
        nonlocal done, best, pruned
        if len(edges) == 0:
            return
        if len(done) < q.n_tangents:
            size = max(2 * len(done), q.n_tangents)
            grown = np.zeros(size, dtype=bool)
            grown[: len(done)] = done
            done = grown
            more = np.full(size, np.inf)
            more[: len(best)] = best
            best = more
        keep = g < best[edges]
        if not keep.all():
            edges, g = edges[keep], g[keep]
            if len(edges) == 0:
                return
        f = g + h(edges)
        if math.isfinite(limit) and not resumable:
            keep = f <= limit
            pruned |= not keep.all()
            edges, g, f = edges[keep], g[keep], f[keep]
            if len(edges) == 0:
                return
        order = np.argsort(f, kind="stable")
        best[edges] = np.minimum(best[edges], g)
        b = len(bundles)
        bundles.append((edges[order], g[order], f[order], via, src))
        batch.append(_FIRST_BATCH)
        heapq.heappush(heap, (float(f[order[0]]), float(g[order[0]]), b, 0))

    goal_dist = None
    windowed = False
    if graph.lazy and use_h:
        goal_dist = np.full(len(q.circles), np.inf)
        centres = q._centres
        for gx, gy in goals:
            goal_dist = np.minimum(goal_dist, np.hypot(centres[:, 0] - gx, centres[:, 1] - gy))
    if goal_dist is not None and (guess is not None or math.isfinite(limit)):
        if guess is not None:
            f0 = (
                min(
                    src.cost
                    + float(
                        cost.lower_bound(max(goal_dist[n_static + src.circle] - q.radii[n_static + src.circle], 0.0))
                    )
                    for src in sources
                )
                if sources
                else 0.0
            )
            f0 += min((t.cost for t in targets), default=0.0)
            limit = min(limit, f0 * (1 + guess[0]) + guess[1] + (slack if math.isfinite(slack) else 0.0))
        q.set_window(goal_dist, limit - h_add)
        windowed = True
        pruned = True  # circles out of the window cost more than the limit

    # A slack search on an eager graph keeps what passes its limit (bundles
    # whole, in the heap; targets' prices aside) to go on from later.
    resumable = (
        guess is None and not windowed and cutoff == math.inf and math.isfinite(slack) and not stop_at_first
    ) and stop_when is None
    for si, src in enumerate(sources):
        deps, step = q.candidates(n_static + src.circle, src.orient, src.angle, src.cost)
        push(deps, src.cost + step, -1, si)

    final = np.full(len(targets), np.inf)
    paid = np.full(len(targets), np.inf)  # final less the target's price
    final_edge = np.full(len(targets), -1, dtype=int)
    settled = 0
    is_settled = np.zeros(len(targets), dtype=bool)
    # Per static circle and orientation, where settled tangents arrived and at what cost.
    arrivals: dict[tuple[int, float], Arrivals] = {}

    def push_next(b: int, pos: int) -> None:
        # The bundle's next entry, passing over those known to be blocked,
        # settled or beaten (they would be popped only to be dropped); the
        # bundle's last entry stands in when all the rest are, so the search
        # ends on the same key as it would have.
        edges, gs, fs = bundles[b][:3]
        n = len(edges)
        p = pos + 1
        if p >= n:
            return
        status = q._store.status
        e = edges[p]
        if status[e] >= 0 and not done[e] and gs[p] <= best[e]:  # the next one is live (most often)
            heapq.heappush(heap, (float(fs[p]), float(gs[p]), b, p))
            return
        while p < n:
            chunk = edges[p : p + 64]
            live = (status[chunk] >= 0) & ~done[chunk] & (gs[p : p + 64] <= best[chunk])
            hit = np.flatnonzero(live)
            if len(hit):
                p += int(hit[0])
                break
            p += len(chunk)
        p = min(p, n - 1)
        heapq.heappush(heap, (float(fs[p]), float(gs[p]), b, p))

    # What a resumable search set aside at its limit: the entry popped past it,
    # and the targets' finishes past it (ti, cost, tangent), in order.
    held: list[tuple[float, float, int, int]] = []
    deferred: list[tuple[int, float, float, int]] = []

    def run() -> float:
        """The search, up to the limit: the frontier."""
        nonlocal limit, pruned, settled
        frontier = math.inf
        while heap:
            key, c_now, b, pos = heapq.heappop(heap)
            if key > limit:  # every state under the limit is settled
                if resumable:
                    held.append((key, c_now, b, pos))
                frontier = limit
                break
            if b < 0:  # a target settles
                ti = -b - 1
                if not is_settled[ti] and c_now <= final[ti]:
                    is_settled[ti] = True
                    settled += 1
                    if settled == len(targets):
                        break
                    if stop_at_first:
                        frontier = key
                        break
                    was = limit
                    if settled == 1:
                        limit = min(limit, c_now + slack)
                    if stop_when is not None and stop_when(ti, _chain(parent, int(final_edge[ti])), q):
                        limit = min(limit, key)
                    if windowed and limit < was and goal_dist is not None:
                        q.set_window(goal_dist, limit - h_add)  # later expansions: the narrower window
                continue
            edges, _, _, via, src_i = bundles[b]
            e = int(edges[pos])
            if done[e] or c_now > best[e]:
                push_next(b, pos)
                continue
            j = int(q.column("to")[e])
            if j < n_static:
                here = (j, float(q.column("s_to")[e]))
                a_in = float(q.column("a2")[e])
                seen = arrivals.get(here)
                if seen is not None and seen.dominates(q.radii[j], q.free[j], cost, here[1], a_in, c_now):
                    push_next(b, pos)
                    continue
            if q.status(e) == 0:
                q.validate(edges[pos : pos + batch[b]])
                batch[b] = min(2 * batch[b], _LAST_BATCH)
            push_next(b, pos)
            if q.status(e) < 0:
                continue
            done[e] = True
            parent[e], origin[e] = via, src_i
            if j < n_static:
                seen = arrivals.get(here)
                if seen is None:
                    seen = arrivals[here] = Arrivals()
                seen.add(q.free[j], a_in, c_now)
            for ti in targets_at.get(j, ()):
                c_paid = c_now + q.finish_cost(e, targets[ti])
                c_fin = c_paid + targets[ti].cost
                if c_fin > limit:
                    pruned |= math.isfinite(c_fin)
                    if resumable and math.isfinite(c_fin):
                        deferred.append((ti, c_fin, c_paid, e))
                elif c_fin < final[ti]:
                    final[ti], paid[ti], final_edge[ti] = c_fin, c_paid, e
                    heapq.heappush(heap, (c_fin, c_fin, -ti - 1, 0))
            g_low = -math.inf
            if goal_dist is not None:
                j = int(q.column("to")[e])
                g_low = key - h_add - float(cost.lower_bound(goal_dist[j] + q.radii[j]))
            deps, step = q.successor_candidates(e, g_low)
            push(deps, c_now + step, e, src_i)
        else:
            frontier = limit if pruned else math.inf
        return frontier

    def result(frontier: float) -> SearchResult:
        chains: list = []
        src_used = np.full(len(targets), -1, dtype=int)
        for ti in range(len(targets)):
            e = int(final_edge[ti])
            if e < 0:
                chains.append(None)
                continue
            src_used[ti] = origin[e]
            chains.append(_chain(parent, e))
        out = SearchResult(
            final.copy(),
            src_used,
            chains,
            q.tangents,
            q.circles,
            list(sources),
            list(targets),
            frontier,
            paid=paid.copy(),
        )
        if resumable and math.isfinite(frontier):
            token = len(resumes) + 1
            resumes.append(token)
            return replace(out, resume=lambda new_cutoff: resume(new_cutoff, token, frontier))
        return out

    resumes: list[int] = []

    def resume(new_cutoff: float, token: int, was: float) -> SearchResult:
        """Go on to ``new_cutoff``, as a search with that cutoff and no slack would have."""
        nonlocal limit, slack, pruned
        if token != len(resumes):
            raise ValueError("resume: this search has gone on from a later result")
        if not new_cutoff >= was:
            raise ValueError(f"resume: cutoff {new_cutoff} below the limit reached, {was}")
        limit, slack = new_cutoff, math.inf
        heap.extend(held)
        held.clear()
        heapq.heapify(heap)
        # Targets reached past the new limit before the old one was set: a
        # search with this cutoff would not have kept them (their entries
        # stay in the heap, past the limit). They came before every deferred one.
        early = [
            (ti, float(final[ti]), float(paid[ti]), int(final_edge[ti]))
            for ti in np.flatnonzero(~is_settled & (final > limit) & np.isfinite(final)).tolist()
        ]
        for ti, _, _, _ in early:
            final[ti], paid[ti], final_edge[ti] = math.inf, math.inf, -1
        deferred[:0] = early
        later = [item for item in deferred if item[1] > limit]
        for ti, c_fin, c_paid, e in deferred:
            if c_fin <= limit and c_fin < final[ti]:
                final[ti], paid[ti], final_edge[ti] = c_fin, c_paid, e
                heapq.heappush(heap, (c_fin, c_fin, -ti - 1, 0))
        deferred[:] = later
        pruned = bool(later)
        return result(run())

    out = result(run())
    if out.resume is None:
        # run, result and resume refer to each other (and so hold the whole
        # search): let them go now, not at the next garbage collection.
        del run, result, resume
    return out


def assemble(
    result: SearchResult, ti: int, n_static: int, *, include_source_arc: bool = True, include_target_arc: bool = True
) -> list[Segment]:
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
