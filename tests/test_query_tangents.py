"""An eager query's tangents, shared between queries (issue 14), against the
direct computation.

:func:`planner.search.query_tangents` works out a query circle's tangents to
the static circles once per graph, for both directions, and reuses them when
the circle comes back (a waypoint's ring circles: the targets of one leg, the
sources of the next). The witness is what the query did before: one
:func:`planner.graph.tangents_between` call on every (source, static),
(static, target) and (source, target) pair, kept in those directions. On a graph that prunes (the default) the
witness then leaves out, row by row, the tangents with an end off its
circle's free arcs (:meth:`planner.graph.FreeArcs.interval_at`), which the
query drops before their clearance test; on one that does not, it keeps
them. They must agree row for row, to the bit, in the same order.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from arcpath.planner import search
from arcpath.planner.graph import TangentTable, build_graph, free_arcs, tangents_between
from arcpath.planner.route import RouteParams, graph_for, ring_layers
from arcpath.planner.scene import Scene
from arcpath.planner.search import query_tangents

from .common import seed_scene


def _witness(graph, circles, src, tgt, usable, free) -> TangentTable:
    pairs = [(s, k) for s in src for k in usable] + [(k, t) for t in tgt for k in usable]
    pairs += [(s, t) for s in src for t in tgt]
    t = tangents_between(circles, np.array(pairs, dtype=int).reshape(-1, 2), graph.scene, graph.obstacles)
    n = len(graph.circles)
    keep = ((t.frm < n) | np.isin(t.frm, src)) & ((t.to < n) | np.isin(t.to, tgt))
    if graph.prune:
        for r in np.flatnonzero(keep):
            ends = ((int(t.frm[r]), float(t.a1[r])), (int(t.to[r]), float(t.a2[r])))
            keep[r] = all(free[c].interval_at(a)[0] >= 0 for c, a in ends)
    return TangentTable(*(getattr(t, f)[keep] for f in TangentTable.__slots__))


def _same(a: TangentTable, b: TangentTable) -> bool:
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in TangentTable.__slots__)


def _usable(graph) -> list[int]:
    """The static circles with some free arc, as the search passes them."""
    return [k for k in range(len(graph.circles)) if graph.free[k].whole or len(graph.free[k].lo)]


def _count_tangent_pairs(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """From now on, the number of pairs of each ``tangents_between`` call the search makes."""
    calls: list[int] = []
    real = search.tangents_between

    def counting(circles, pairs, scene, obs, free=None):
        calls.append(len(pairs))
        return real(circles, pairs, scene, obs, free)

    monkeypatch.setattr(search, "tangents_between", counting)
    return calls


def _legs(scene: Scene, objective: str, route: str, graph=None):
    """The graph and, per leg of ``route``, (circles, sources, targets, free
    arcs of the circles) as the tour search asks."""
    pts = [scene.point(p) for p in route.split()]
    graph = graph_for(scene, objective) if graph is None else graph
    layers = ring_layers(scene, pts, objective, RouteParams())
    n = len(graph.circles)
    legs = []
    # the forward legs, then the backward search: from the goal to the last waypoint's ring
    for a, b in [*itertools.pairwise(layers), (layers[-1], layers[-2])]:
        circles = list(graph.circles) + a + b
        free = list(graph.free) + [free_arcs(c, scene, graph.obstacles, graph.corners_of) for c in a + b]
        legs.append((circles, list(range(n, n + len(a))), list(range(n + len(a), n + len(a) + len(b))), free))
    return graph, legs


def _ring_scene() -> Scene:
    """The seed scene with turns wider than the clearance (ring circles at the corners)."""
    s = seed_scene()
    return replace(s, min_turn_radius=2.5 * s.clearance)


def _unpruned(scene: Scene, objective: str, route: str):
    """:func:`graph_for`'s graph, built without pruning."""
    params = RouteParams()
    pts = tuple(scene.point(p) for p in route.split())
    base = max(scene.clearance, scene.min_turn_radius)
    radii = tuple(base + r for r in params.time_radius_steps) if objective == "time" else None
    graph = build_graph(scene, radii, points=pts, prune=False)
    assert not graph.lazy and not graph.prune
    return graph


@pytest.mark.parametrize(
    "scene, objective, route, prune",
    [
        (seed_scene(), "time", "O A B C O", True),
        (seed_scene(), "length", "O A B C O", True),
        (_ring_scene(), "length", "O B A", True),
        (seed_scene(), "time", "O A B C O", False),
        (seed_scene(), "length", "O A B C O", False),
    ],
    ids=["seed time", "seed length", "rings", "seed time unpruned", "seed length unpruned"],
)
def test_shared_tangents_equal_the_direct_ones(scene: Scene, objective: str, route: str, prune: bool) -> None:
    graph, legs = _legs(scene, objective, route, None if prune else _unpruned(scene, objective, route))
    usable = _usable(graph)
    rng = np.random.default_rng(14)
    reused = 0
    for circles, src, tgt, free in legs + legs[::-1]:  # second pass: every circle from the cache
        known = sum(c in graph.cache.query_tangents for c in set(circles[i] for i in src + tgt))
        reused += known
        # some legs keep only some sources (the others unreachable), as the search does
        if len(src) > 1 and rng.random() < 0.5:
            src = sorted(rng.choice(src, size=len(src) // 2, replace=False).tolist())
        got = query_tangents(graph, circles, src, tgt, usable, free)
        want = _witness(graph, circles, src, tgt, usable, free)
        assert len(want.length) > 0
        assert _same(got, want)
    assert reused > len(legs)  # ring circles came back and were taken from the cache


def test_a_circle_seen_as_target_serves_as_source(monkeypatch: pytest.MonkeyPatch) -> None:
    """The reversal is what is shared: a ring met first as targets gives the
    next leg its sources without new tangents worked out."""
    graph, legs = _legs(seed_scene(), "time", "O A B")
    usable = _usable(graph)
    circles, src, tgt, free = legs[0]
    query_tangents(graph, circles, src, tgt, usable, free)
    circles2, src2, _, free2 = legs[1]
    calls = _count_tangent_pairs(monkeypatch)
    got = query_tangents(graph, circles2, src2, [], usable, free2)
    assert calls == [0]  # only the (empty) source-to-target block
    assert _same(got, _witness(graph, circles2, src2, [], usable, free2))


def test_witness_tells_a_wrong_order(monkeypatch: pytest.MonkeyPatch) -> None:
    """The comparison can fail: rows in another order (the static-to-target
    block left in the order the reversal gives it) do not pass."""
    graph, legs = _legs(seed_scene(), "time", "O A B")
    usable = _usable(graph)
    circles, src, tgt, free = legs[0]
    monkeypatch.setattr(search.np, "lexsort", lambda keys: np.arange(len(keys[0])))
    got = query_tangents(graph, circles, src, tgt, usable, free)
    assert not _same(got, _witness(graph, circles, src, tgt, usable, free))


def test_a_full_cache_starts_afresh(monkeypatch: pytest.MonkeyPatch) -> None:
    """Past QUERY_CACHE_CIRCLES circles the cache is emptied (keeping only
    the query's own circles), and the answers stay the same."""
    monkeypatch.setattr(search, "QUERY_CACHE_CIRCLES", 60)
    graph, legs = _legs(seed_scene(), "time", "O A B C")
    usable = _usable(graph)
    start = legs[0][0][legs[0][1][0]]  # the route's start, a circle of the first leg only
    for m, (circles, src, tgt, free) in enumerate(legs):
        got = query_tangents(graph, circles, src, tgt, usable, free)
        assert _same(got, _witness(graph, circles, src, tgt, usable, free))
        store = graph.cache.query_tangents
        assert len(store) <= max(60, len({circles[i] for i in src + tgt}))
        if m == 1:  # 49 + 48 circles > 60: emptied, the start gone
            assert start not in store and len(store) == 96


def test_a_leg_asked_again_reuses_its_source_to_target_tangents(monkeypatch: pytest.MonkeyPatch) -> None:
    """A tour's leg searched again (the bounded tour search's redo) takes its
    source-to-target tangents from the cache; a query with other circles at
    the same indices (the next leg's rings) does not, and both equal the
    witness; at most QUERY_ACROSS_KEPT queries are kept."""
    # The seed floor with its last obstacle only: waypoints see each other (on the
    # seed floor itself every waypoint-to-waypoint tangent is blocked).
    sparse = replace(seed_scene(), obstacles=seed_scene().obstacles[-1:])
    graph, legs = _legs(sparse, "time", "O A B C O")
    usable = _usable(graph)
    calls = _count_tangent_pairs(monkeypatch)
    # O -> A's ring and, backwards, O -> C's ring: the same indices, other circles
    (c1, s1, t1, f1), (c2, s2, t2, f2) = legs[0], legs[-1]
    assert (s1, t1) == (s2, t2) and c1 != c2
    for circles, src, tgt, free in ((c1, s1, t1, f1), (c2, s2, t2, f2)):
        first = query_tangents(graph, circles, src, tgt, usable, free)
        assert (np.isin(first.frm, src) & np.isin(first.to, tgt)).sum() > 0  # some source-to-target ones are clear
        calls.clear()
        again = query_tangents(graph, circles, src, tgt, usable, free)
        assert calls == []  # nothing worked out again
        want = _witness(graph, circles, src, tgt, usable, free)
        assert _same(first, want) and _same(again, want)
    monkeypatch.setattr(search, "QUERY_ACROSS_KEPT", 2)
    for circles, src, tgt, free in legs:
        got = query_tangents(graph, circles, src, tgt, usable, free)
        assert _same(got, _witness(graph, circles, src, tgt, usable, free))
        assert len(graph.cache.query_across) <= 2
