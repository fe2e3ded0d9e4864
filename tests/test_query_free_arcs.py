"""An eager query drops the tangents with an end off its circle's free arcs
before their clearance test, and so does an eager graph's all-pairs build
(issue 14); no answer changes.

No search drives such a tangent: leaving a circle there, or going on from
where it joins one, needs an arc that :func:`planner.search.arc_ok` rejects.
The witness is the same planner on a graph that does not prune
(``build_graph(prune=False)``), which tests every tangent for clearance as
before: on the seed floor and on random floors, for both objectives, tours
with waypoints, the routes must be equal to the bit.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from arcpath.planner import graph as graph_module
from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.graph import build_graph, free_arcs, on_free_arcs, tangents_between
from arcpath.planner.route import RouteParams, best_route, circle_terminals, ring_layers
from arcpath.planner.scene import Scene
from arcpath.planner.search import CostModel, search

from .common import seed_scene

PARAMS = RouteParams()


def _graph(scene: Scene, objective: str, points, prune: bool):
    base = max(scene.clearance, scene.min_turn_radius)
    radii = tuple(base + r for r in PARAMS.time_radius_steps) if objective == "time" else None
    graph = build_graph(scene, radii, lazy=False, points=tuple(points), prune=prune)
    assert not graph.lazy and graph.prune == prune
    return graph


def _same_route(scene: Scene, route: str, objective: str) -> None:
    points = [scene.point(p) for p in route]
    fast = best_route(_graph(scene, objective, points, True), points, objective, PARAMS)
    slow = best_route(_graph(scene, objective, points, False), points, objective, PARAMS)
    assert fast.cost == slow.cost
    assert [repr(s) for s in fast.path.segments] == [repr(s) for s in slow.path.segments]
    assert [repr(s) for s in fast.stops] == [repr(s) for s in slow.stops]


@pytest.mark.parametrize("objective", ["length", "time"])
def test_seed_tour_is_the_same_without_the_dropped_tangents(objective: str) -> None:
    _same_route(seed_scene(), "OABCO", objective)


#: Small crowded floors (eager graphs), waypoints among the obstacles; turns
#: as tight as the clearance, wider (ring circles at the corners), and a
#: point robot.
FLOORS = [
    (RandomSceneParams(14, 1, 500.0, clearance=8.0, min_turn_radius=8.0), "OABZ", "length"),
    (RandomSceneParams(14, 2, 500.0, clearance=8.0, min_turn_radius=8.0), "OABZ", "time"),
    (RandomSceneParams(10, 3, 450.0, clearance=6.0, min_turn_radius=15.0), "OACZ", "length"),
    (RandomSceneParams(16, 4, 500.0, clearance=10.0, min_turn_radius=10.0), "OCBAZ", "time"),
    (RandomSceneParams(18, 5, 450.0, clearance=4.0, min_turn_radius=4.0), "OBZ", "time"),
    # clearance 0, free turns: every circle a point (radius 0), whose free arcs no search asks
    (RandomSceneParams(12, 7, 400.0, clearance=0.0, min_turn_radius=0.0), "OABZ", "length"),
    (RandomSceneParams(12, 8, 400.0, clearance=0.0, min_turn_radius=0.0), "OCZ", "time"),
]


@pytest.mark.parametrize(("floor", "route", "objective"), FLOORS, ids=lambda v: getattr(v, "seed", v))
def test_random_tours_are_the_same_without_the_dropped_tangents(floor, route: str, objective: str) -> None:
    _same_route(random_scene(floor), route, objective)


def _leg_costs(graph, layers, objective: str) -> list[np.ndarray]:
    """Every leg's exhaustive search, from each candidate of one route point
    to each of the next: the cost into every target."""
    cost = CostModel.for_scene(graph.scene, objective)
    out = []
    for a, b in itertools.pairwise(layers):
        free = [free_arcs(c, graph.scene, graph.obstacles, graph.corners_of) for c in a + b]
        tgts = [replace(t, circle=t.circle + len(a)) for t in circle_terminals(b)]
        out.append(search(graph, a + b, circle_terminals(a), tgts, cost, extra_free=free).cost)
    return out


@pytest.mark.parametrize(
    ("scene", "route", "objective"),
    [
        (seed_scene(), "OABCO", "time"),
        (seed_scene(), "OABCO", "length"),
        (random_scene(FLOORS[2][0]), "OACZ", "length"),
        (random_scene(FLOORS[3][0]), "OCBAZ", "time"),
    ],
    ids=["seed time", "seed length", "random rings", "random time"],
)
def test_every_candidate_costs_the_same_without_the_dropped_tangents(scene: Scene, route: str, objective: str) -> None:
    """Stronger than the best route: each leg's cost into every candidate
    circle of the next waypoint (most of them not on the best route)."""
    points = [scene.point(p) for p in route]
    layers = ring_layers(scene, points, objective, PARAMS)
    fast = _leg_costs(_graph(scene, objective, points, True), layers, objective)
    slow = _leg_costs(_graph(scene, objective, points, False), layers, objective)
    for f, s in zip(fast, slow):
        assert np.isfinite(s).any()
        assert np.array_equal(f, s)


def test_some_dropped_tangents_keep_the_clearance() -> None:
    """Not vacuous: on the seed floor the filter drops most ring-to-static
    candidates. Since free arcs are cut at the checker's limit (issue 22,
    item 6) it drops no tangent the clearance test keeps there: a tangent
    off the free arcs starts inside that limit (before, the corner circles'
    free arcs ended exactly at their normal cones, and the filter dropped
    clear tangents leaving a hair beyond them)."""
    scene = seed_scene()
    points = [scene.point(p) for p in "OABCO"]
    graph = _graph(scene, "length", points, True)
    n = len(graph.circles)
    ring = ring_layers(scene, points, "length", PARAMS)[1]
    circles = list(graph.circles) + ring
    free = list(graph.free) + [free_arcs(c, scene, graph.obstacles, graph.corners_of) for c in ring]
    pairs = np.array([(n + m, k) for m in range(len(ring)) for k in range(n)], dtype=int)
    every = tangents_between(circles, pairs, scene, graph.obstacles)
    kept = tangents_between(circles, pairs, scene, graph.obstacles, free)
    on = on_free_arcs(free, every.frm, every.a1) & on_free_arcs(free, every.to, every.a2)
    # the rows kept are the clear ones on the free arcs, in the same order
    assert np.array_equal(kept.p1, every.p1[on]) and np.array_equal(kept.to, every.to[on])
    # no clear tangent is dropped (``every`` holds the clear ones only)
    assert len(kept.length) == len(every.length)
    # the candidates before the clearance test: most are off the free arcs
    blank = replace(scene, obstacles=())
    candidates = tangents_between(circles, pairs, blank, build_graph(blank, lazy=False).obstacles)
    off = ~(on_free_arcs(free, candidates.frm, candidates.a1) & on_free_arcs(free, candidates.to, candidates.a2))
    assert off.mean() > 0.5


@pytest.mark.parametrize(
    "scene",
    [seed_scene(), random_scene(RandomSceneParams(10, 3, 450.0, clearance=6.0, min_turn_radius=15.0))],
    ids=["seed", "rings"],
)
def test_the_static_tangents_are_the_unpruned_ones_on_the_free_arcs(monkeypatch, scene: Scene) -> None:
    """Row by row (each end's free arc by :meth:`FreeArcs.interval_at`, circles
    of radius > 0), in the same order, to the bit; with far fewer clearance tests."""
    tested = []
    real = graph_module.segments_clear

    def counting(obs, scene, p1, p2):
        tested.append(len(p1))
        return real(obs, scene, p1, p2)

    monkeypatch.setattr(graph_module, "segments_clear", counting)
    fast = build_graph(scene, lazy=False)
    n_fast = sum(tested)
    slow = build_graph(scene, lazy=False, prune=False)
    assert n_fast < 0.6 * (sum(tested) - n_fast)
    t, radii = slow.tangents, [c.radius for c in slow.circles]
    keep = np.array(
        [
            all(radii[c] == 0 or slow.free[c].interval_at(a)[0] >= 0 for c, a in ((f, a1), (g, a2)))
            for f, g, a1, a2 in zip(t.frm.tolist(), t.to.tolist(), t.a1.tolist(), t.a2.tolist())
        ],
        dtype=bool,
    )
    assert keep.sum() > 0
    for name in ("frm", "to", "s_from", "s_to", "p1", "p2", "length", "a1", "a2"):
        assert np.array_equal(getattr(fast.tangents, name), getattr(t, name)[keep])
