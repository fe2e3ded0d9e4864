"""The constrained placement refinement (issue 12) against an independent
optimiser, and the time plan against the length plan.

Where the free optimum of a route's placements cuts the clearance, the
refiner optimises again with every segment's clearance as a constraint. The
witness here shares none of that: a per-parameter 1-D search (golden section
on each placement with the others held fixed, every trial judged by the
independent checker and the path's own length or time), iterated until
nothing moves. The refiner must do at least as well.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from arcpath.planner.checker import check_path
from arcpath.planner.plan import TOPOLOGY_SHORTEST, TOPOLOGY_TIME, Planner
from arcpath.planner.refine import Refiner, refine_stops
from arcpath.planner.route import RouteParams, best_route
from arcpath.planner.scene import PolygonObstacle, Scene
from arcpath.planner.search import CostModel
from arcpath.planner.speed import path_time
from arcpath.planner.tolerances import OPTIMUM_MATCH_RTOL

from .common import seed_scene


def _walls(gap: float, clearance: float, radius: float) -> Scene:
    left = PolygonObstacle("wall left", ((0, 100), (100 - gap / 2, 100), (100 - gap / 2, 104), (0, 104)))
    right = PolygonObstacle("wall right", ((100 + gap / 2, 100), (200, 100), (200, 104), (100 + gap / 2, 104)))
    return Scene("walls", (0, 0, 200, 200), clearance, radius, obstacles=(left, right))


def _corner_search(ref: Refiner, scene: Scene, points, objective: str, x0: np.ndarray, bounds, rounds: int = 40):
    """Per corner, a compass search on its own placements (the others held
    fixed): 1-D steps along each placement and their diagonals, halving the
    step when none helps; each trial kept only if the checker passes it and
    it is cheaper (by its own length or time). Corners in turn until a whole
    round moves nothing at the smallest step. Returns the best cost (u or s)."""

    def cost(x):
        if any((lo is not None and v < lo) or (hi is not None and v > hi) for v, (lo, hi) in zip(x, bounds)):
            return math.inf
        try:
            path = ref.path(x)
        except (AssertionError, TypeError):
            return math.inf
        if not check_path(path, scene, points).ok:
            return math.inf
        return path.length if objective == "length" else path_time(path, scene.speed)

    x = np.array(x0, dtype=float)
    best = cost(x)
    assert math.isfinite(best)
    owners = sorted(set(ref.owner))
    blocks = [[j for j, o in enumerate(ref.owner) if o == i] for i in owners]
    for block in blocks:
        step = 1.0
        while step > 1e-7:
            dirs = []
            for j in block:
                e = np.zeros(len(x))
                e[j] = 1.0
                dirs += [e, -e]
            if len(block) == 2:
                e = np.zeros(len(x))
                e[block[0]], e[block[1]] = 1.0, 1.0
                f = np.zeros(len(x))
                f[block[0]], f[block[1]] = 1.0, -1.0
                dirs += [e, -e, f, -f]
            moved = False
            for u in dirs:
                trial = x + step * u
                c = cost(trial)
                if c < best - 1e-13:
                    best, x, moved = c, trial, True
            if not moved:
                step *= 0.5
    return best


@pytest.mark.parametrize("objective", ["length", "time"])
def test_constrained_refinement_matches_a_coordinate_search(objective):
    """A turn squeezed between two corners: the free optimum cuts one of them, so
    before issue 12 the unrefined placement stood (181.42 u). The constrained
    refinement must reach at least what the per-parameter search reaches."""
    scene = _walls(12.0, 5.0, 30.0)
    points = [(100.0, 20.0), (160.0, 180.0)]
    planner = Planner(scene)
    graph = planner.graph_for(objective, points)
    params = RouteParams()
    plan = best_route(graph, points, objective, params)
    # The turn starts on the circle touching both of the right wall's end
    # corners (the search's start before issue 22, which now starts on an
    # exact circle whose free optimum is valid).
    squeezed = next(
        c
        for c in graph.circles
        if c.center[0] > 106.0 and all(abs(math.dist(c.center, v) - 25.0) <= 1e-9 for v in ((106, 100), (106, 104)))
    )
    stops = [plan.stops[0], replace(plan.stops[1], circle=squeezed), plan.stops[2]]
    cost = CostModel.for_scene(scene, objective)
    ref = Refiner(stops, scene, cost, params.max_radius_gain)
    x0, bounds = ref.x0()
    unrefined = ref.total(x0)
    refined, path = refine_stops(graph, stops, cost, params.max_radius_gain)
    assert check_path(path, scene, points).ok
    witness = _corner_search(ref, scene, points, objective, x0, bounds)
    assert witness < unrefined  # there is something to gain ...
    assert refined <= witness * (1 + OPTIMUM_MATCH_RTOL)  # ... and the refiner gains at least as much
    if objective == "length":
        assert refined < 181.0 < unrefined
        # The all-or-nothing refinement from before issue 12 keeps the unrefined turn.
        old, _ = refine_stops(graph, stops, cost, params.max_radius_gain, constrained=False)
        assert old == pytest.approx(unrefined, abs=1e-9)
        assert planner.plan(points).length <= refined * (1 + OPTIMUM_MATCH_RTOL)


@pytest.mark.parametrize(
    ("clearance", "radius", "routes"),
    [
        (10.0, 10.0, ("OB", "OA")),
        (5.0, 30.0, ("CO", "BC")),
    ],
)
def test_time_plan_is_never_slower_than_the_length_plan(clearance, radius, routes):
    """The time objective also refines the shortest route for time and keeps
    whichever is faster, and says which won. (On the seed floor at clearance
    5, radius 30, the route C O: the time search alone is 8.5e-14 s slower.)"""
    scene = seed_scene().with_changes(clearance=clearance, min_turn_radius=radius)
    planner = Planner(scene)
    for route in routes:
        points = [scene.point(n) for n in route]
        shortest = planner.plan(points)
        fastest = planner.plan(points, objective="time")
        assert fastest.time <= shortest.time
        assert fastest.topology in (TOPOLOGY_TIME, TOPOLOGY_SHORTEST)
        assert fastest.to_json()["topology"] == fastest.topology
        assert "topology" not in shortest.to_json()
