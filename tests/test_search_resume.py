"""A leg search gone on from where it stopped, and a backward search priced
anew, against new searches (issue 14).

The bounded tour search stops each leg a slack past its first target and,
where the bounds do not prove that enough, searches the leg again to a wider
cutoff, then prices the last leg backwards again. On an eager graph the leg
goes on instead (:attr:`planner.search.SearchResult.resume`) and a backward
search that ran to the end is priced anew (``route._repriced``). Witnesses: a
new :func:`planner.search.search` with that cutoff (every target's cost,
cost alone, source, chain and the frontier, to the bit), a new exhaustive
backward search with the new prices, and the exhaustive tour search
(``bounded=False``).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from arcpath.planner import route
from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.graph import build_graph, free_arcs
from arcpath.planner.route import RouteParams, best_route, circle_terminals, ring_layers
from arcpath.planner.scene import Scene
from arcpath.planner.search import CostModel, SearchResult, search

from .common import seed_scene

PARAMS = RouteParams()


def _graph(scene: Scene, objective: str, points):
    base = max(scene.clearance, scene.min_turn_radius)
    radii = tuple(base + r for r in PARAMS.time_radius_steps) if objective == "time" else None
    graph = build_graph(scene, radii, lazy=False, points=tuple(points))
    assert not graph.lazy
    return graph


def _legs(scene: Scene, route_: str, objective: str):
    """The first two legs of the route: (graph, circles, free arcs, sources,
    targets, cost), the second leg's sources priced by the first leg's
    exhaustive search, as the tour search prices them."""
    points = [scene.point(p) for p in route_]
    graph = _graph(scene, objective, points)
    cost = CostModel.for_scene(scene, objective)
    layers = ring_layers(scene, points, objective, PARAMS)
    prev = None
    out = []
    for a, b in list(itertools.pairwise(layers))[:2]:
        free = [free_arcs(c, scene, graph.obstacles, graph.corners_of) for c in a + b]
        srcs = circle_terminals(a)
        if prev is not None:
            srcs = [replace(s, cost=float(c)) for s, c in zip(srcs, prev) if math.isfinite(c)]
        tgts = [replace(t, circle=t.circle + len(a)) for t in circle_terminals(b)]
        out.append((graph, a + b, free, srcs, tgts, cost))
        prev = search(graph, a + b, srcs, tgts, cost, extra_free=free).cost
    return out


def _paths(res: SearchResult) -> list:
    """Each target's path: its tangents' ends and circles (not their indices)."""
    t = res.tangents
    return [
        None
        if chain is None
        else [(tuple(t.p1[e]), tuple(t.p2[e]), res.circles[int(t.frm[e])], res.circles[int(t.to[e])]) for e in chain]
        for chain in res.chains
    ]


def _same(a: SearchResult, b: SearchResult) -> None:
    assert np.array_equal(a.cost, b.cost)
    assert a.paid is not None and b.paid is not None and np.array_equal(a.paid, b.paid)
    assert np.array_equal(a.source, b.source)
    assert _paths(a) == _paths(b)
    assert a.frontier == b.frontier


CASES = [
    (seed_scene(), "OABC", "time"),
    (seed_scene(), "OBCA", "length"),
    (random_scene(RandomSceneParams(14, 2, 500.0, clearance=8.0, min_turn_radius=8.0)), "OBCZ", "time"),
    (random_scene(RandomSceneParams(12, 6, 450.0, clearance=6.0, min_turn_radius=12.0)), "OABZ", "time"),
    (random_scene(RandomSceneParams(20, 9, 500.0, clearance=10.0, min_turn_radius=10.0)), "OACZ", "length"),
]
IDS = ["seed time", "seed length", "random 2 time", "random 6 rings time", "random 9 length"]


@pytest.mark.parametrize(("scene", "route_", "objective"), CASES, ids=IDS)
def test_a_leg_gone_on_is_a_new_search_with_that_cutoff(scene: Scene, route_: str, objective: str) -> None:
    went_on = 0
    for graph, circles, free, srcs, tgts, cost in _legs(scene, route_, objective):
        every = search(graph, circles, srcs, tgts, cost, extra_free=free)
        reach = every.cost[np.isfinite(every.cost)]
        assert len(reach) > 4
        for slack in (0.0, float(np.quantile(reach - reach.min(), 0.3))):
            first = search(graph, circles, srcs, tgts, cost, slack=slack, extra_free=free)
            if first.resume is None:
                assert first.frontier == math.inf
                continue
            # what it settled, it settled at the exhaustive search's costs
            done = first.cost <= first.frontier
            assert np.array_equal(first.cost[done], every.cost[done])
            assert (every.cost[~done] >= first.frontier).all()
            # going on, once or again and again, gives what a new search with that cutoff gives
            spread = float(reach.max() - first.frontier)
            cutoffs = [first.frontier + x * spread for x in (0.0, 0.02, 0.1, 0.6)] + [math.inf]
            for c in cutoffs:
                res = search(graph, circles, srcs, tgts, cost, slack=slack, extra_free=free)
                assert res.resume is not None
                _same(res.resume(c), search(graph, circles, srcs, tgts, cost, cutoff=c, extra_free=free))
                went_on += 1
            res = first
            for c in cutoffs:
                if res.resume is None:
                    break
                res = res.resume(c)
                _same(res, search(graph, circles, srcs, tgts, cost, cutoff=c, extra_free=free))
            _same(res, every)  # to the end: the exhaustive search
    assert went_on >= 3


def test_a_result_gone_on_from_cannot_go_on_again() -> None:
    graph, circles, free, srcs, tgts, cost = _legs(seed_scene(), "OABC", "time")[-1]
    first = search(graph, circles, srcs, tgts, cost, slack=0.0, extra_free=free)
    assert first.resume is not None
    later = first.resume(first.frontier + 1.0)
    with pytest.raises(ValueError, match="gone on"):
        first.resume(math.inf)
    assert later.resume is not None
    with pytest.raises(ValueError, match="below the limit"):
        later.resume(later.frontier - 1.0)


def _backward(scene: Scene, route_: str, objective: str):
    """The tour's backward search set up as ``route._topologies`` does: the
    goal's terminal to the last waypoint's candidates, priced."""
    points = [scene.point(p) for p in route_]
    graph = _graph(scene, objective, points)
    cost = CostModel.for_scene(scene, objective)
    layers = ring_layers(scene, points, objective, PARAMS)
    last, goal = layers[-2], layers[-1]
    free = [free_arcs(c, scene, graph.obstacles, graph.corners_of) for c in goal + last]
    targets = [replace(t, circle=t.circle + len(goal)) for t in circle_terminals(last, flip=True)]
    return graph, goal + last, free, circle_terminals(goal), targets, cost


def _priced(targets, rng, share_inf: float):
    return [replace(t, cost=math.inf if rng.random() < share_inf else float(rng.uniform(0.0, 300.0))) for t in targets]


@pytest.mark.parametrize(("scene", "route_", "objective"), CASES, ids=IDS)
def test_a_backward_search_priced_anew_is_a_new_search(scene: Scene, route_: str, objective: str) -> None:
    graph, circles, free, srcs, targets, cost = _backward(scene, route_, objective)
    rng = np.random.default_rng(14)
    first = route._leg(graph, circles, free, srcs, _priced(targets, rng, 0.2), cost, math.inf, math.inf)
    assert first.frontier == math.inf  # ran to the end
    fewer = [t if math.isfinite(t.cost) and rng.random() < 0.7 else replace(t, cost=math.inf) for t in first.targets]
    fewer = [replace(t, cost=t.cost + float(rng.uniform(-50.0, 50.0))) for t in fewer]
    got = route._repriced(first, fewer)
    assert got is not None
    want = route._leg(graph, circles, free, srcs, fewer, cost, math.inf, math.inf)
    _same(got, want)
    assert np.isfinite(got.cost).sum() > 4 and np.isinf(got.cost).sum() > np.isinf(first.cost).sum()
    # a target priced now that was not before: its path was never looked for
    back_in = [replace(t, cost=1.0) if not math.isfinite(t.cost) else t for t in first.targets]
    assert route._repriced(first, back_in) is None
    # a search stopped short cannot be priced anew
    stopped = route._leg(
        graph, circles, free, srcs, first.targets, cost, math.inf, math.inf, stop_when=lambda ti, chain, q: True
    )
    assert math.isfinite(stopped.frontier) and route._repriced(stopped, first.targets) is None


TOURS = [
    (seed_scene(), "OABCO", "time"),
    (random_scene(RandomSceneParams(18, 5, 450.0, clearance=4.0, min_turn_radius=4.0)), "OBZ", "time"),
    (random_scene(RandomSceneParams(25, 10, 600.0, clearance=5.0, min_turn_radius=5.0)), "OABCZ", "time"),
]


@pytest.mark.parametrize(("scene", "route_", "objective"), TOURS, ids=["seed", "random 5", "random 10"])
def test_tours_that_go_on_equal_the_exhaustive_search(monkeypatch, scene: Scene, route_: str, objective: str) -> None:
    used = []
    real = route._go_on
    monkeypatch.setattr(route, "_go_on", lambda res, c: used.append(c) or real(res, c))
    points = [scene.point(p) for p in route_]
    fast = best_route(_graph(scene, objective, points), points, objective, PARAMS)
    slow = best_route(_graph(scene, objective, points), points, objective, PARAMS, bounded=False)
    assert used  # a leg went on
    assert fast.cost == slow.cost
    assert [repr(s) for s in fast.path.segments] == [repr(s) for s in slow.path.segments]


def test_the_seed_time_tour_prices_its_backward_search_anew(monkeypatch) -> None:
    """The seed tour under the time objective goes on with its B->C leg and
    prices the backward search anew instead of searching it again."""
    scene = seed_scene()
    points = [scene.point(p) for p in "OABCO"]
    kinds = []
    real = route._leg
    monkeypatch.setattr(route, "_leg", lambda *a, **kw: kinds.append(bool(kw.get("stop_when"))) or real(*a, **kw))
    plan = best_route(_graph(scene, "time", points), points, "time", PARAMS)
    assert kinds.count(True) == 1  # one backward search
    assert plan.cost == pytest.approx(546.4343, abs=5e-5)


def _query_graphs() -> int:
    import gc

    from arcpath.planner.search import QueryGraph

    return sum(isinstance(o, QueryGraph) for o in gc.get_objects())


def test_a_search_that_cannot_go_on_lets_its_state_go_at_once() -> None:
    """Without the garbage collector: a finished search leaves no query graph
    (and so none of its tangents, heap and bundles) behind; one that can go
    on keeps its own until its result is dropped and collected."""
    import gc

    graph, circles, free, srcs, tgts, cost = _legs(seed_scene(), "OABC", "time")[-1]
    search(graph, circles, srcs, tgts, cost, extra_free=free)  # warm caches
    gc.collect()
    gc.disable()
    try:
        before = _query_graphs()
        done = search(graph, circles, srcs, tgts, cost, extra_free=free)
        assert done.resume is None and _query_graphs() == before
        going = search(graph, circles, srcs, tgts, cost, slack=0.0, extra_free=free)
        assert going.resume is not None and _query_graphs() == before + 1
    finally:
        gc.enable()
