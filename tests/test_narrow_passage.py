"""Turns wider than the clearance (issue 12): narrow gaps stay open, and the
planner's direct query is never beaten by a brute-force witness.

With ``min_turn_radius`` r above the clearance d, the tightest legal turn
round a corner is an arc of radius r at exactly d from the corner: its centre
lies on the ring of radius r - d about the corner. The graph offers circles on
that ring, circles touching two corners or discs at once, and circles through
the route points that touch a corner; these tests hold the geometry of each
and the planner against :mod:`tests.witness`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from arcpath.planner.checker import check_path
from arcpath.planner.errors import NoPathError
from arcpath.planner.generate import NarrowPassageParams, narrow_passage_scene
from arcpath.planner.graph import build_graph
from arcpath.planner.plan import Planner, plan_route
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.tolerances import GEOMETRY_TOL, WITNESS_GAP_RTOL

from .witness import gap_row, waypoint_witness


def _walls(gap: float, clearance: float, radius: float) -> Scene:
    """A wall 4 u thick across a 200 u floor at y = 100, with a gap of ``gap`` u about x = 100."""
    left = PolygonObstacle("wall left", ((0, 100), (100 - gap / 2, 100), (100 - gap / 2, 104), (0, 104)))
    right = PolygonObstacle("wall right", ((100 + gap / 2, 100), (200, 100), (200, 104), (100 + gap / 2, 104)))
    return Scene("walls", (0, 0, 200, 200), clearance, radius, obstacles=(left, right))


def _checked_length(scene: Scene, route) -> float:
    res = plan_route(scene, route)
    report = check_path(res.path, scene, route)
    assert report.ok, report.findings
    return res.length


@pytest.mark.parametrize(("clearance", "radius"), [(3.0, 10.0), (5.0, 30.0)])
@pytest.mark.parametrize("goal", [(160.0, 180.0), (40.0, 150.0)])
def test_gap_between_two_clearances_and_two_radii_is_open(clearance, radius, goal):
    """The issue's floor: a gap wider than 2 d, narrower than 2 r; the route goes
    straight through and then turns. A waypoint in the gap gives a checked path,
    so the direct query must find one too, and no longer (before issue 12 it
    raised NoPathError on every case here)."""
    for gap in (2 * clearance + 2.0, 2 * clearance + 5.0):
        scene = _walls(gap, clearance, radius)
        via = _checked_length(scene, [(100.0, 20.0), (100.0, 102.0), goal])
        direct = _checked_length(scene, [(100.0, 20.0), goal])
        assert direct <= via * (1 + WITNESS_GAP_RTOL)


def test_gap_narrower_than_two_clearances_stays_closed():
    scene = _walls(2 * 5.0 - 0.01, 5.0, 30.0)
    with pytest.raises(NoPathError):
        plan_route(scene, [(100.0, 20.0), (160.0, 180.0)])


def _corner_scene(radius: float = 30.0, clearance: float = 5.0) -> Scene:
    square = PolygonObstacle("square", ((50, 50), (90, 50), (90, 90), (50, 90)))
    disc = CircleObstacle("disc", (130.0, 70.0), 8.0)
    return Scene(
        "corners", (0, 0, 200, 200), clearance, radius, points=(("P", (95.0, 100.0)),), obstacles=(square, disc)
    )


def test_ring_circles_pass_each_corner_at_exactly_the_clearance():
    scene = _corner_scene()
    d, r = scene.clearance, scene.min_turn_radius
    graph = build_graph(scene, points=(scene.point("P"),))
    corners = [c for c in graph.circles if c.kind == "corner"]
    assert len(corners) > 4 * 3  # every corner has its ring (3 centres on a right angle), plus two-contact circles
    square = shapely.Polygon(scene.obstacles[0].vertices)
    on_point = 0
    for c in corners:
        assert c.radius == r
        # The circle's nearest approach to its own corner is exactly d ...
        assert math.dist(c.center, c.anchor) == pytest.approx(r - d, abs=GEOMETRY_TOL)
        # ... at a point of the grown square's boundary (its normal cone).
        away = (np.array(c.anchor) - np.array(c.center)) / (r - d)
        touch = shapely.Point(np.array(c.anchor) + d * away)
        assert shapely.distance(touch, square) == pytest.approx(d, abs=GEOMETRY_TOL)
        on_point += abs(math.dist(c.center, scene.point("P")) - r) <= GEOMETRY_TOL
    assert on_point >= 2  # circles through the route point, touching a corner
    discs = [c for c in graph.circles if c.kind == "disc"]
    assert all(math.dist(c.center, (130.0, 70.0)) <= r - 8.0 - d + GEOMETRY_TOL for c in discs)
    assert any(math.dist(c.center, (130.0, 70.0)) == pytest.approx(r - 8.0 - d) for c in discs)


def test_two_contact_circles_touch_both_clearances():
    """Corners (90, 50) and (90, 90) are 40 u apart, under 2 (r - d) = 50: two
    circles pass both at exactly d."""
    scene = _corner_scene()
    graph = build_graph(scene)
    both = [
        c
        for c in graph.circles
        if c.kind == "corner"
        and abs(math.dist(c.center, (90, 50)) - 25) <= GEOMETRY_TOL
        and abs(math.dist(c.center, (90, 90)) - 25) <= GEOMETRY_TOL
    ]
    # The circle wraps the square's right side; the other crossing, right of
    # the square, would touch both corners from inside the square.
    assert len(both) == 1
    assert both[0].center == pytest.approx((90 - 15.0, 70.0))


def test_radius_at_or_below_the_clearance_keeps_corner_circles_on_their_corners():
    scene = _corner_scene(radius=5.0)
    graph = build_graph(scene, points=(scene.point("P"),))
    corners = [c for c in graph.circles if c.kind == "corner"]
    assert len(corners) == 4
    assert all(c.center == c.anchor and c.radius == 5.0 for c in corners)


def _floors(clearance: float, radius: float, seeds):
    for seed in seeds:
        yield narrow_passage_scene(NarrowPassageParams(seed, clearance, radius))


@pytest.mark.parametrize(
    ("clearance", "radius", "seeds"),
    [
        (3.0, 10.0, (2, 8)),
        (5.0, 30.0, (0, 2)),
        (5.0, 5.0, (2,)),
    ],
)
def test_planner_never_beaten_by_the_waypoint_witness(clearance, radius, seeds):
    """Random narrow-passage floors: wherever the witness (routes forced through
    a dense row of waypoints across the gap, each checked) finds a path, the
    direct query finds one at most WITNESS_GAP_RTOL longer."""
    for scene in _floors(clearance, radius, seeds):
        start, goal = scene.point("S"), scene.point("G")
        witness = waypoint_witness(scene, start, goal, count=7, polish=2)
        assert witness.found > 0, scene.name
        try:
            length = _checked_length(scene, [start, goal])
        except NoPathError:
            pytest.fail(f"{scene.name}: no path, but the witness drives {witness.length:.4f} u")
        assert length <= witness.length * (1 + WITNESS_GAP_RTOL), (scene.name, length, witness.length)


def test_witness_row_spans_the_gap():
    scene = _walls(20.0, 5.0, 30.0)
    row = gap_row(scene, 5)
    assert row[0] == pytest.approx((95.0, 102.0)) and row[-1] == pytest.approx((105.0, 102.0))
    assert gap_row(_walls(9.0, 5.0, 30.0), 5) == []


def test_named_and_unnamed_route_points_get_their_contact_circles():
    """A start within a turning radius of a corner: the route starts on a circle
    through it. Named points are in the cached graph; unnamed ones get their own."""
    scene = narrow_passage_scene(NarrowPassageParams(0, 5.0, 30.0))
    planner = Planner(scene)
    named = planner.plan([scene.point("S"), scene.point("G")])
    assert planner.graph_for("length", [scene.point("S")]) is planner.graph
    moved = (scene.point("S")[0] + 1e-3, scene.point("S")[1])
    assert planner.graph_for("length", [moved]) is not planner.graph
    unnamed = planner.plan([moved, scene.point("G")])
    assert unnamed.length == pytest.approx(named.length, abs=0.01)
