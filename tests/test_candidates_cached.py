"""What leaving a circle costs (QueryGraph.candidates), with what does not
depend on the arrival worked out once per circle and orientation (issue 14),
against the direct form: :func:`planner.search.arc_ok` and
:meth:`planner.search.CostModel.arc` on the departures, as before.

Every static and route circle of a query, both orientations, arrivals at
random angles and at the ends of each free interval (a hair inside and out,
where ``ARC_SLACK`` decides); eager and lazy graphs, both objectives. The
departures and their costs must be the same, to the bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.graph import ARC_SLACK, build_graph
from arcpath.planner.route import RouteParams, ring_layers
from arcpath.planner.search import CostModel, QueryGraph, arc_ok

from .common import seed_scene


def _direct(q: QueryGraph, circle: int, orient: float, angle: float):
    o = q.orient_of(circle, orient)
    deps = q._departures(circle, o)
    if deps is None or len(deps) == 0:
        return np.empty(0, dtype=int), np.empty(0)
    line = q.cost.line(q.column("length")[deps])
    r = q.radii[circle]
    if r == 0:
        return deps, np.asarray(line, dtype=float)
    ok, sweep = arc_ok(q.free[circle], angle, q.column("a1")[deps], o)
    step = q.cost.arc(r, sweep) + line
    return deps[ok], np.asarray(step)[ok]


def _arrivals(q: QueryGraph, circle: int, rng) -> list[float]:
    out = list(rng.uniform(-math.pi, math.pi, 6))
    # a hair past where some tangents leave: driving on to them would loop the circle
    for orient in (1.0, -1.0):
        deps = q._departures(circle, q.orient_of(circle, orient))
        if deps is not None and len(deps):
            out += [float(a) + orient * 0.5 * ARC_SLACK for a in q.column("a1")[deps[:3]]]
    f = q.free[circle] if q.radii[circle] > 0 else None
    if f is not None and not f.whole:
        for lo, hi in zip(f.lo.tolist(), f.hi.tolist()):
            for edge in (lo, hi):
                out += [
                    edge,
                    edge - 0.5 * ARC_SLACK,
                    edge + 0.5 * ARC_SLACK,
                    edge - 2 * ARC_SLACK,
                    edge + 2 * ARC_SLACK,
                ]
    return out


@pytest.mark.parametrize(
    ("scene", "route", "lazy"),
    [
        (seed_scene(), "OAB", False),
        (random_scene(RandomSceneParams(20, 3, 500.0, clearance=6.0, min_turn_radius=14.0)), "OAZ", False),
        (random_scene(RandomSceneParams(40, 4, 700.0, clearance=8.0, min_turn_radius=8.0)), "OBZ", True),
    ],
    ids=["seed eager", "rings eager", "lazy"],
)
@pytest.mark.parametrize("objective", ["length", "time"])
def test_leaving_a_circle_costs_what_arc_ok_says(scene, route: str, lazy: bool, objective: str) -> None:
    points = [scene.point(p) for p in route]
    graph = build_graph(scene, lazy=lazy)
    layers = ring_layers(scene, points, objective, RouteParams())
    extra = layers[0] + layers[1]
    cost = CostModel.for_scene(scene, objective)
    q = QueryGraph(graph, extra, range(len(layers[0])), range(len(layers[0]), len(extra)), cost)
    rng = np.random.default_rng(7)
    n = len(q.circles)
    circles = sorted(set(range(0, q.n_static, max(1, q.n_static // 40))) | set(range(q.n_static, n)))
    compared = partial = 0
    for j in circles:
        for orient in (1.0, -1.0):
            for angle in _arrivals(q, j, rng):
                got = q.candidates(j, orient, angle)
                want = _direct(q, j, orient, angle)
                assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1]), (j, orient, angle)
                compared += len(want[0])
                partial += int(q.radii[j] > 0 and not q.free[j].whole)
    assert compared > 1000 and partial > 0


@pytest.mark.parametrize("objective", ["length", "time"])
def test_finishing_on_a_target_costs_what_cost_arc_says(objective: str) -> None:
    """QueryGraph.finish_cost against arc_ok_at and CostModel.arc, on every
    tangent into the seed tour's first ring and every target there, to the bit."""
    from arcpath.planner.route import circle_terminals
    from arcpath.planner.search import arc_ok_at

    scene = seed_scene()
    points = [scene.point(p) for p in "OAB"]
    layers = ring_layers(scene, points, objective, RouteParams())
    extra = layers[0] + layers[1]
    cost = CostModel.for_scene(scene, objective)
    q = QueryGraph(build_graph(scene, lazy=False), extra, [0], range(1, len(extra)), cost)
    targets = [t.__class__(t.circle + 1, t.orient, t.angle) for t in circle_terminals(layers[1])]
    into = np.flatnonzero(q.column("to") >= q.n_static + 1)
    finite = 0
    for e in into.tolist():
        for t in targets:
            got = q.finish_cost(e, t)
            c = q.n_static + t.circle
            s_to = float(q.column("s_to")[e])
            if int(q.column("to")[e]) != c or s_to != q.orient_of(c, t.orient):
                want = math.inf
            else:
                ok, sweep = arc_ok_at(q.free[c], float(q.column("a2")[e]), float(t.angle), s_to)
                want = float(cost.arc(q.radii[c], sweep)) if ok else math.inf
            assert got == want or (math.isinf(got) and math.isinf(want)), (e, t)
            finite += math.isfinite(want) and want > 0
    assert finite > 50
