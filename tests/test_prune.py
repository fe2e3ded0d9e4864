"""Bulk pruning of a lazy graph's candidate tangents drops only blocked ones.

A lazy search drops, before they reach its heap, the candidate tangents that
pass too close to a sample point on an obstacle (``certainly_blocked``) and
the far circles seen only through directions blocked near the circle they
leave (``blocked_directions``). Witness: the exact clearance test
``segments_clear`` on every candidate of the unpruned graph; and the planner
with and without pruning on the same small floors.
"""

from __future__ import annotations

import numpy as np
import pytest

from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.graph import build_graph, grid_members, segments_clear
from arcpath.planner.route import RouteParams, plan_path
from arcpath.planner.search import CostModel, QueryGraph
from arcpath.planner.speed import path_time

PARAMS = RouteParams()

#: Small crowded floors; a clearance of 2 u puts most of the floor beyond the
#: pruning's reach (64 clearances), so far circles are pruned by direction too.
FLOORS = (
    RandomSceneParams(60, 1, 700.0, clearance=2.0, min_turn_radius=2.0),
    RandomSceneParams(60, 2, 700.0, clearance=2.0, min_turn_radius=6.0),
    RandomSceneParams(40, 3, 700.0, clearance=10.0, min_turn_radius=10.0),
)


def _keys(t) -> set:
    return set(zip(t.to.tolist(), t.s_from.tolist(), t.s_to.tolist()))


@pytest.mark.parametrize("floor", FLOORS, ids=lambda f: f"seed{f.seed}-d{f.clearance:g}-r{f.min_turn_radius:g}")
def test_pruning_drops_only_blocked_tangents(floor):
    scene = random_scene(floor)
    fast = QueryGraph(build_graph(scene, lazy=True), [], [], [], CostModel("length"))
    slow = QueryGraph(build_graph(scene, lazy=True, prune=False), [], [], [], CostModel("length"))
    assert fast.graph.prune and not slow.graph.prune
    n = fast.n_static
    candidates = dropped = 0
    for j in range(0, n, max(n // 60, 1)):
        for o in (1.0, -1.0):
            every = slow.tangents_from(j, o)
            kept = _keys(fast.tangents_from(j, o))
            rows = list(zip(every.to.tolist(), every.s_from.tolist(), every.s_to.tolist()))
            assert len(set(rows)) == len(rows)  # one candidate per target and orientations
            gone = np.array([row not in kept for row in rows], dtype=bool)
            clear = segments_clear(slow.graph.obstacles, scene, every.p1, every.p2)
            assert not np.any(gone & clear), f"circle {j} orient {o}: a clear tangent was pruned"
            candidates += len(rows)
            dropped += int(gone.sum())
    # Not vacuous: on these floors most candidates are blocked, and pruned.
    assert dropped > 0.5 * candidates


@pytest.mark.parametrize(
    ("seed", "route", "objective", "clearance", "turn"),
    [
        (1, "OZ", "length", 2.0, 2.0),
        (2, "OCZ", "length", 2.0, 6.0),
        (3, "OABZ", "length", 10.0, 10.0),
        (4, "OZ", "time", 2.0, 2.0),
        (5, "OZ", "time", 3.0, 8.0),
    ],
)
def test_pruned_and_unpruned_plans_are_the_same(seed, route, objective, clearance, turn):
    scene = random_scene(RandomSceneParams(60, seed, 700.0, clearance=clearance, min_turn_radius=turn))
    points = [scene.point(p) for p in route]
    base = max(scene.clearance, scene.min_turn_radius)
    radii = tuple(base + r for r in PARAMS.time_radius_steps) if objective == "time" else None
    fast = plan_path(build_graph(scene, radii, lazy=True), points, objective, PARAMS)
    slow = plan_path(build_graph(scene, radii, lazy=True, prune=False), points, objective, PARAMS)
    assert fast.length == pytest.approx(slow.length, rel=1e-12, abs=1e-9)
    assert path_time(fast, scene.speed) == pytest.approx(path_time(slow, scene.speed), rel=1e-12, abs=1e-9)
    assert len(fast.segments) == len(slow.segments)


def test_grid_cells_hold_every_circle_once():
    scene = random_scene(FLOORS[0])
    graph = build_graph(scene, lazy=True)
    grid = graph.grid()
    everything = grid_members(grid, np.arange(len(grid.count)))
    assert everything.tolist() == list(range(len(graph.circles)))
    centres = np.array([c.center for c in graph.circles])
    cell_of = np.repeat(np.arange(len(grid.count)), grid.count)
    off = centres[grid.order] - grid.centre[cell_of]
    assert np.all(np.abs(off) <= grid.size / 2 + 1e-9)  # each circle in its own cell


@pytest.mark.parametrize("floor", FLOORS[:2], ids=lambda f: f"seed{f.seed}")
def test_windows_by_cells_are_the_windows_by_circles(floor):
    """The cell-level window and direction tests leave out only circles the
    per-circle window would leave out or the far-direction test would drop."""
    scene = random_scene(floor)
    fast = QueryGraph(build_graph(scene, lazy=True), [], [], [], CostModel("length"))
    slow = QueryGraph(build_graph(scene, lazy=True, prune=False), [], [], [], CostModel("length"))
    rng = np.random.default_rng(floor.seed)
    goal = np.array(scene.point("Z"))
    goal_dist = np.hypot(*(fast._centres - goal).T)
    checked = 0
    for j in rng.choice(fast.n_static, 25, replace=False):
        for limit in (0.5, 1.0, 1.5):
            budget = float(goal_dist[j] * limit + 50.0)
            for q in (fast, slow):
                q.set_window(goal_dist, budget)
            for o in (1.0, -1.0):
                by_cells = set(fast._in_window(int(j), o, 0.0).tolist())
                by_circles = set(slow._in_window(int(j), o, 0.0).tolist())
                assert by_cells <= by_circles
                visible = set(fast._visible_far(int(j), o, np.array(sorted(by_circles), dtype=int)).tolist())
                assert visible <= by_cells, "a circle both tests keep was left out by its cell"
                checked += len(visible)
    assert checked > 100
