"""The fast planner and the slow one agree (the tours-at-scale issue).

Fast: the lazy graph (free arcs, tangents and clearance worked out when a
search first needs them), A* toward each leg's targets, leg searches stopped
early and proved enough by bounds. Slow: the all-pairs graph, every tangent
checked up front, every leg search run until nothing is left. On the same
small floors both must give the same route, to round-off, for both
objectives; and the fast one must pass the independent checker.
"""

from __future__ import annotations

import pytest

from arcpath.planner.checker import check_path
from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.graph import build_graph
from arcpath.planner.route import RouteParams, plan_path
from arcpath.planner.speed import path_time

PARAMS = RouteParams()


def _graphs(scene, objective):
    base = max(scene.clearance, scene.min_turn_radius)
    radii = tuple(base + r for r in PARAMS.time_radius_steps) if objective == "time" else None
    return build_graph(scene, radii, lazy=True), build_graph(scene, radii, lazy=False)


@pytest.mark.parametrize(
    ("seed", "route", "objective"),
    [
        (1, "OZ", "length"),
        (2, "OCZ", "length"),
        (3, "OABZ", "length"),
        (4, "OCZ", "time"),
        (5, "OABZ", "time"),
    ],
)
def test_fast_and_slow_paths_agree(seed, route, objective):
    scene = random_scene(RandomSceneParams(40, seed, 700.0))
    points = [scene.point(p) for p in route]
    lazy, eager = _graphs(scene, objective)
    assert lazy.lazy and not eager.lazy
    fast = plan_path(lazy, points, objective, PARAMS)
    slow = plan_path(eager, points, objective, PARAMS, bounded=False)
    assert fast.length == pytest.approx(slow.length, rel=1e-9, abs=1e-6)
    assert path_time(fast, scene.speed) == pytest.approx(path_time(slow, scene.speed), rel=1e-9, abs=1e-6)
    assert check_path(fast, scene, points).ok


def test_bounded_search_on_the_eager_graph_changes_nothing():
    """The bounds alone (same all-pairs graph) give the exhaustive answer."""
    scene = random_scene(RandomSceneParams(40, 6, 700.0))
    points = [scene.point(p) for p in "OABCZ"]
    _, eager = _graphs(scene, "length")
    bounded = plan_path(eager, points, "length", PARAMS)
    full = plan_path(eager, points, "length", PARAMS, bounded=False)
    assert bounded.length == pytest.approx(full.length, rel=1e-9, abs=1e-6)
