"""Routes through waypoints and minimum-time paths (the tour / time issue)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.checker import check_path
from arcpath.planner.errors import NoPathError
from arcpath.planner.geometry import Arc
from arcpath.planner.plan import Planner, path_time, plan_route
from arcpath.planner.scene import PolygonObstacle, Scene

from .common import route_points
from .strategies import free_point, random_scene, waypoint_turn, with_gapped_wall

BEST_PUBLISHED_TOUR = 2737.765
SHORTEST_OA_TIME = 96.0176


def test_seed_tour_beats_the_best_published_figure(seed, planner):
    res = planner.plan(route_points(seed, "OABCO"), labels=list("OABCO"))
    assert res.length < BEST_PUBLISHED_TOUR - 5.0
    assert res.length == pytest.approx(2730.0089, abs=1e-3)
    report = check_path(res.path, seed, res.points)
    assert report.ok, report.findings


def test_seed_tour_passes_each_waypoint_on_an_arc(seed, planner):
    res = planner.plan(route_points(seed, "OABCO"))
    for name in "ABC":
        w = seed.point(name)
        on_arc = [s for s in res.path.segments if isinstance(s, Arc) and abs(math.dist(s.center, w) - s.radius) < 1e-6]
        assert on_arc, f"waypoint {name} is not on an arc"
        assert all(a.radius >= seed.min_turn_radius - 1e-9 for a in on_arc)


def test_tour_is_at_least_the_sum_of_its_legs(seed, planner):
    tour = planner.plan(route_points(seed, "OABCO")).length
    legs = sum(planner.plan(route_points(seed, pair)).length for pair in ("OA", "AB", "BC", "CO"))
    assert legs <= tour <= legs + 3 * 2 * math.pi * seed.min_turn_radius


def test_fastest_OA_beats_the_shortest_path_driven_at_the_law(seed, planner):
    res = planner.plan(route_points(seed, "OA"), objective="time")
    assert res.time < SHORTEST_OA_TIME - 1.0
    assert res.time == pytest.approx(94.2283, abs=1e-3)
    arcs = [s for s in res.path.segments if isinstance(s, Arc)]
    assert arcs and max(a.radius for a in arcs) > 10.0
    assert check_path(res.path, seed, res.points).ok


@pytest.mark.parametrize("route", ["OB", "OC", "OABCO"])
def test_fastest_is_never_slower_than_shortest_on_the_seed(seed, planner, route):
    fast = planner.plan(route_points(seed, route), objective="time")
    short = planner.plan(route_points(seed, route), objective="length")
    assert fast.time <= short.time + 1e-9
    assert fast.length >= short.length - 1e-6
    assert check_path(fast.path, seed, fast.points).ok


def test_json_carries_speed_on_arcs_and_time_on_every_segment(seed, planner):
    data = planner.plan(route_points(seed, "OA"), objective="time").to_json()
    assert data["objective"] == "time"
    assert data["time"] == pytest.approx(sum(s["time"] for s in data["segments"]))
    for seg in data["segments"]:
        assert "time" in seg
        if seg["type"] == "arc":
            assert seg["speed"] == pytest.approx(seed.speed.turn_limit(seg["radius"]))


def test_checker_rejects_a_tour_that_misses_a_waypoint_by_a_tenth(seed, planner):
    res = planner.plan(route_points(seed, "OABCO"))
    moved = list(res.points)
    moved[2] = (moved[2][0] + 0.1, moved[2][1])
    report = check_path(res.path, seed, moved)
    assert not report.ok and "waypoint" in {f.kind for f in report.findings}


def test_turn_radius_above_clearance_wraps_corners_at_r_min():
    box = PolygonObstacle("box", ((40, 40), (60, 40), (60, 60), (40, 60)))
    scene = Scene("r", (0, 0, 100, 100), 5.0, 10.0, obstacles=(box,))
    res = plan_route(scene, [(20, 50), (80, 50)])
    report = check_path(res.path, scene, res.points)
    assert report.ok
    # The refinement moves the set-back centres until the arcs touch the clearance.
    assert report.min_clearance == pytest.approx(5.0, abs=1e-4)


def test_back_to_back_repeated_points_are_visited_once(seed, planner):
    once = planner.plan(route_points(seed, "OAB")).length
    twice = planner.plan(route_points(seed, "OAAB"))
    assert twice.length == pytest.approx(once, abs=1e-9)
    assert check_path(twice.path, seed, twice.points).ok
    assert planner.plan(route_points(seed, "OO")).length == 0.0


def test_returning_to_a_waypoint_needs_a_turn(seed, planner):
    res = planner.plan(route_points(seed, "OABA"))
    assert check_path(res.path, seed, res.points).ok
    legs = sum(planner.plan(route_points(seed, pair)).length for pair in ("OA", "AB", "BA"))
    assert legs < res.length <= legs + 2 * 2 * math.pi * seed.min_turn_radius


def test_a_waypoint_in_a_corner_of_the_floor_cannot_be_passed_smoothly(seed, planner):
    # O is the floor's corner: no arc of radius >= 10 through it stays on the floor.
    with pytest.raises(NoPathError):
        planner.plan(route_points(seed, "AOB"))


def test_unreachable_waypoint_has_no_path():
    wall = PolygonObstacle("wall", ((40, -1), (60, -1), (60, 101), (40, 101)))
    scene = Scene("wall", (0, 0, 100, 100), 5.0, 5.0, obstacles=(wall,))
    with pytest.raises(NoPathError):
        plan_route(scene, [(10, 50), (90, 50), (10, 20)])


def test_random_tours_are_valid_and_bounded_by_their_legs():
    """Three-point tours on random scenes; every third one turns back toward
    its start (the waypoint must be looped round), every fourth has a wall
    with one gap between start and waypoint (closed or wide open). Outcomes
    are counted and a "no path" must come from a closed wall, never just pass."""
    outcomes = {"loop": 0, "multi-arc": 0, "no path": 0}
    for seed in range(12):
        scene = random_scene(seed, 1 + seed % 4)
        rng = np.random.default_rng(seed + 7)
        gap = math.inf
        if seed % 4 == 1:  # alternately closed and wide open
            scene, gap = with_gapped_wall(scene, rng, gaps=(1.5, 1.9) if seed % 8 == 1 else (4.0, 5.0))
        pts = [free_point(scene, rng, margin=1.0) for _ in range(3)]
        assert all(p is not None for p in pts)
        if gap < math.inf:  # start left of the wall, waypoint and goal right of it
            pts = [(min(p[0], 100.0), p[1]) if k == 0 else (max(p[0], 200.0), p[1]) for k, p in enumerate(pts)]
            pts = [p if free_point_ok(scene, p) else None for p in pts]
            assert all(p is not None for p in pts), seed
        if seed % 3 == 0:  # back toward the start: halfway along the first leg, off to one side
            a, w = pts[0], pts[1]
            pts[2] = (0.5 * (a[0] + w[0]) + 3.0, 0.5 * (a[1] + w[1]))
            if not free_point_ok(scene, pts[2]):
                pts[2] = a
        planner = Planner(scene)
        try:
            tour = planner.plan(pts)
        except NoPathError:
            # Only a closed wall gap separates the points in these scenes ...
            assert gap < 2.0 * scene.clearance, f"seed {seed}: no path without a closed wall"
            outcomes["no path"] += 1
            continue
        assert gap >= 2.0 * scene.clearance  # ... and a closed one always does
        assert check_path(tour.path, scene, tour.points).ok
        legs = planner.plan(pts[:2]).length + planner.plan(pts[1:]).length
        assert legs - 1e-6 <= tour.length <= legs + 2 * math.pi * scene.min_turn_radius + 1e-6
        fast = planner.plan(pts, objective="time")
        assert check_path(fast.path, scene, fast.points).ok
        assert fast.time <= path_time(tour.path, scene.speed) + 1e-6
        if waypoint_turn(tour.path, pts[1]) > math.pi:
            outcomes["loop"] += 1
        if sum(isinstance(seg, Arc) for seg in tour.path.segments) >= 2:
            outcomes["multi-arc"] += 1
    assert outcomes["loop"] >= 4 and outcomes["multi-arc"] >= 3 and outcomes["no path"] >= 2, outcomes


def free_point_ok(scene: Scene, p) -> bool:
    """Is ``p`` at least the clearance + 1 u from every obstacle and inside the floor?"""
    import shapely

    from arcpath.planner.scene import CircleObstacle

    xmin, ymin, xmax, ymax = scene.bounds
    if not (xmin <= p[0] <= xmax and ymin <= p[1] <= ymax):
        return False
    for o in scene.obstacles:
        geom = (
            shapely.Point(o.center).buffer(o.radius, quad_segs=64)
            if isinstance(o, CircleObstacle)
            else shapely.Polygon(o.vertices)
        )
        if geom.distance(shapely.Point(p)) < scene.clearance + 1.0:
            return False
    return True


def test_a_denser_search_finds_no_better_tour(seed, planner):
    """The tour is the global optimum, not an artefact of the waypoint grid:
    three times the candidate angles and topologies change nothing."""
    from arcpath.planner.route import RouteParams

    dense = Planner(seed, RouteParams(waypoint_angles=72, candidates=12)).plan(route_points(seed, "OABCO"))
    assert dense.length == pytest.approx(planner.plan(route_points(seed, "OABCO")).length, abs=1e-6)


def test_a_waypoint_arc_that_loops_its_circle_is_split_at_the_waypoint():
    """Coming in past the waypoint and leaving before it drives more than a
    full turn on the waypoint's circle: two arcs, each under a turn."""
    from arcpath.planner.graph import Circle
    from arcpath.planner.refine import Refiner, Stop
    from arcpath.planner.route import RouteParams
    from arcpath.planner.search import CostModel

    scene = Scene("open", (-100, -100, 100, 100), 10.0, 10.0)
    start, w, goal = (30.0, -10.0), (0.0, 0.0), (-30.0, -5.0)
    stops = [
        Stop(Circle(start, 0.0, "point", -1, start), 1.0, None, point=True),
        Stop(Circle((0.0, 10.0), 10.0, "waypoint", -1, w), 1.0, w),
        Stop(Circle(goal, 0.0, "point", -1, goal), 1.0, None, point=True),
    ]
    ref = Refiner(stops, scene, CostModel.for_scene(scene, "length"), RouteParams().max_radius_gain)
    x0, _ = ref.x0()
    path = ref.path(x0)
    arcs = [s for s in path.segments if isinstance(s, Arc)]
    assert len(arcs) == 2 and all(abs(a.sweep) < 2 * math.pi for a in arcs)
    assert sum(abs(a.sweep) for a in arcs) > 2 * math.pi
    assert check_path(path, scene, [start, w, goal]).ok
