"""A leg search on the lazy graph, stopped a slack past its first target,
against the same search run to the end on the all-pairs graph: every target
it settles costs what the exhaustive search says, and every target it leaves
costs at least its frontier (the bound the tour's proof relies on). This is
what the lazy graph's search windows, and their narrowing once the limit
drops, must never change."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.graph import Circle, TangentTable, build_graph
from arcpath.planner.route import RouteParams, circle_terminals, ring_layers
from arcpath.planner.search import CostModel, QueryGraph, Terminal, search


@pytest.mark.parametrize(
    ("seed", "objective", "priced"),
    [
        (2, "length", False),
        (7, "length", False),
        (9, "length", False),
        (11, "length", True),
        (3, "length", True),
        (4, "time", False),
        (6, "time", True),
    ],
)
def test_slack_search_on_the_lazy_graph_matches_the_exhaustive_one(seed, objective, priced):
    """``priced``: the leg A B of O A B Z, from A's ring candidates, each at what reaching it costs."""
    scene = random_scene(RandomSceneParams(40, seed, 700.0))
    base = max(scene.clearance, scene.min_turn_radius)
    radii = tuple(base + r for r in RouteParams().time_radius_steps) if objective == "time" else None
    lazy, eager = build_graph(scene, radii, lazy=True), build_graph(scene, radii, lazy=False)
    points = [scene.point(p) for p in ("OABZ" if priced else "OCZ")]
    layers = ring_layers(scene, points, objective, RouteParams())
    cost = CostModel.for_scene(scene, objective)
    a, b = layers[:2]
    sources = circle_terminals(a)
    if priced:
        into = [replace(t, circle=t.circle + len(a)) for t in circle_terminals(b)]
        price = search(eager, a + b, sources, into, cost).cost
        a, b = layers[1:3]
        sources = [replace(s, cost=float(c)) for s, c in zip(circle_terminals(a), price) if math.isfinite(c)]
    targets = [replace(t, circle=t.circle + len(a)) for t in circle_terminals(b)]
    full = search(eager, a + b, sources, targets, cost)
    assert np.isfinite(full.cost).sum() > 10
    left = 0
    for slack in (5.0, 30.0, 60.0, 100.0):
        part = search(lazy, a + b, sources, targets, cost, slack=float(cost.lower_bound(slack)))
        done = np.isfinite(part.cost)
        assert done.any()
        np.testing.assert_allclose(part.cost[done], full.cost[done], rtol=1e-9, atol=1e-9)
        # What it left costs no less than the frontier says.
        assert np.all(full.cost[~done] >= part.frontier - 1e-9)
        left += int((~done & np.isfinite(full.cost)).sum())
        assert math.isfinite(part.frontier) or done.sum() == np.isfinite(full.cost).sum()
    assert left > 0  # the slacks did stop short of some targets


def test_one_expansion_for_static_and_route_targets_is_two_expansions():
    """A lazy expansion works out the static and the route targets' tangents
    in one call: each block equals its own call's, row for row."""
    scene = random_scene(RandomSceneParams(60, 5, 800.0))
    graph = build_graph(scene, lazy=True)
    points = [scene.point(p) for p in "OCZ"]
    a, b = ring_layers(scene, points, "length", RouteParams())[:2]
    q = QueryGraph(graph, a + b, [0], list(range(len(a), len(a) + len(b))), CostModel("length"))
    assert len(q._route_targets) == len(b)
    rng = np.random.default_rng(5)
    rows = [0, 0]
    for j in rng.choice(q.n_static, 40, replace=False):
        for o in (1.0, -1.0):
            window = np.sort(rng.choice(q.n_static, 120, replace=False))
            static, route = q._with_route(int(j), o, window)
            for got, want in (
                (static, q._tangents_to(int(j), o, window)),
                (route, q._tangents_to(int(j), o, q._route_targets)),
            ):
                for f in TangentTable.__slots__:
                    np.testing.assert_array_equal(getattr(got, f), getattr(want, f))
            rows[0] += len(static.length)
            rows[1] += len(route.length)
    assert rows[0] > 100 and rows[1] > 0


def test_a_kept_wider_expansion_serves_a_later_search_as_a_fresh_graph_would(monkeypatch):
    """Searches on one lazy graph reuse each other's windowed expansions when
    a kept window holds the new one: every search's answer, target by target,
    and the candidate tangents it worked out are what the same search gives on
    a graph of its own."""
    scene = random_scene(RandomSceneParams(60, 8, 800.0))
    points = [scene.point(p) for p in "OCZ"]
    a, b, z = ring_layers(scene, points, "length", RouteParams())
    cost = CostModel("length")
    ring = [replace(t, circle=t.circle + len(a)) for t in circle_terminals(b)]
    point_c = a + [Circle(points[1], 0.0, "point", -1, points[1])]
    # Toward Z, then narrow toward C, then wide (neither may take the others'
    # tangents), then narrow again (which may take the wide one's).
    searches = [
        dict(extra=a + z, targets=[Terminal(1)], stop_at_first=True),
        dict(extra=a + b, targets=ring, slack=5.0),
        dict(extra=a + b, targets=ring, slack=150.0),
        dict(extra=point_c, targets=[Terminal(1)], stop_at_first=True),
        dict(extra=z + b, targets=[replace(t, circle=t.circle + len(z)) for t in circle_terminals(b, flip=True)]),
    ]
    served = []
    wider = QueryGraph._wider

    def counting(self, j, o, window):
        got = wider(self, j, o, window)
        served.append(got is not None)
        return got

    monkeypatch.setattr(QueryGraph, "_wider", counting)
    shared = build_graph(scene, lazy=True)
    for kw in searches:
        kw = dict(kw)
        extra, targets = kw.pop("extra"), kw.pop("targets")
        got = search(shared, extra, [Terminal(0)], targets, cost, **kw)
        want = search(build_graph(scene, lazy=True), extra, [Terminal(0)], targets, cost, **kw)
        np.testing.assert_array_equal(got.cost, want.cost)
        assert got.frontier == want.frontier
        # The same candidate tangents worked out, in the same order.
        for f in TangentTable.__slots__:
            np.testing.assert_array_equal(getattr(got.tangents, f), getattr(want.tangents, f))
        for c, w in zip(got.chains, want.chains):
            assert (c is None and w is None) or [(int(got.tangents.to[e]), float(got.tangents.s_to[e])) for e in c] == [
                (int(want.tangents.to[e]), float(want.tangents.s_to[e])) for e in w
            ]
    assert sum(served) > 5  # the later searches did take kept expansions
