"""Tests for the independent path checker (planner/checker.py).

Every check has a test showing it failing on broken input; the analytic
clearance is cross-checked against dense sampling with hypothesis.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arcpath.planner.checker import (
    CheckReport,
    CheckTolerances,
    Finding,
    check_path,
    format_report,
    sampled_min_clearance,
)
from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.tolerances import LENGTH_MATCH_TOL

from .reference import sampled_clearance

# ---------------------------------------------------------------------------
# Scenes and paths built by hand.

SQUARE = PolygonObstacle("square", ((40, 40), (60, 40), (60, 60), (40, 60)))
DISC = CircleObstacle("circle", (90.0, 70.0), 3.0)


def tiny_scene(**changes) -> Scene:
    """100 x 100 floor, one square (40..60)^2, one disc r=3 at (90, 70); d = r_min = 10."""
    scene = Scene("tiny", (0, 0, 100, 100), clearance=10.0, min_turn_radius=10.0, obstacles=(SQUARE, DISC))
    return scene.with_changes(**changes) if changes else scene


def good_path() -> Path:
    """y=25 eastwards, a quarter arc r=15 about the square's corner (60, 40), x=75 northwards.

    Clearance: 15 to the square everywhere, 90-75-3 = 12 to the disc.
    Length: 50 + 15*pi/2 + 50.
    """
    return Path(
        (
            Line((10.0, 25.0), (60.0, 25.0)),
            Arc(center=(60.0, 40.0), radius=15.0, start_angle=-math.pi / 2, sweep=math.pi / 2),
            Line((75.0, 40.0), (75.0, 90.0)),
        )
    )


def seed_scene() -> Scene:
    """The seed paper's floor (scenes/cumcm2012.toml), built in code."""
    polys = {
        "square 1": [(300, 400), (500, 400), (500, 600), (300, 600)],
        "parallelogram 3": [(360, 240), (500, 240), (540, 330), (400, 330)],
        "triangle 4": [(280, 100), (410, 100), (345, 210)],
        "square 5": [(80, 60), (230, 60), (230, 210), (80, 210)],
        "triangle 6": [(60, 300), (235, 300), (150, 435)],
        "rectangle 7": [(0, 470), (220, 470), (220, 530), (0, 530)],
        "parallelogram 8": [(150, 600), (240, 600), (270, 680), (180, 680)],
        "rectangle 9": [(370, 680), (430, 680), (430, 800), (370, 800)],
        "square 10": [(540, 600), (670, 600), (670, 730), (540, 730)],
        "square 11": [(640, 520), (720, 520), (720, 600), (640, 600)],
        "rectangle 12": [(500, 140), (800, 140), (800, 200), (500, 200)],
    }
    obstacles = [PolygonObstacle(n, tuple(v)) for n, v in polys.items()]
    obstacles.insert(1, CircleObstacle("circle 2", (550.0, 450.0), 70.0))
    return Scene(
        "cumcm2012-d",
        (0, 0, 800, 800),
        clearance=10.0,
        min_turn_radius=10.0,
        points=(("O", (0, 0)), ("A", (300, 300)), ("B", (100, 700)), ("C", (700, 640))),
        obstacles=tuple(obstacles),
    )


def _cw_tangent_angle(p, c, r):
    """Polar angle about ``c`` of the tangent point where a line through ``p``
    touches the circle (c, r) with the circle on the right of travel (cw)."""
    vx, vy = p[0] - c[0], p[1] - c[1]
    d = math.hypot(vx, vy)
    phi, off = math.atan2(vy, vx), math.acos(r / d)
    return phi, off


def seed_o_to_a() -> Path:
    """Shortest O(0,0) -> A(300,300): tangent line, cw arc r=10 about (80,210), tangent line."""
    c, r = (80.0, 210.0), 10.0
    o, a = (0.0, 0.0), (300.0, 300.0)
    # Entering from O clockwise: the tangent point T satisfies (T-c).(O-c) = r^2, and
    # the cw tangent (sin t, -cos t) at T must point away from O.
    phi, off = _cw_tangent_angle(o, c, r)
    t_in = next(
        t
        for t in (phi + off, phi - off)
        if (c[0] + r * math.cos(t) - o[0]) * math.sin(t) - (c[1] + r * math.sin(t) - o[1]) * math.cos(t) > 0
    )
    phi, off = _cw_tangent_angle(a, c, r)
    t_out = next(
        t
        for t in (phi + off, phi - off)
        if (a[0] - c[0] - r * math.cos(t)) * math.sin(t) - (a[1] - c[1] - r * math.sin(t)) * math.cos(t) > 0
    )
    sweep = -((t_in - t_out) % (2 * math.pi))
    p_in = (c[0] + r * math.cos(t_in), c[1] + r * math.sin(t_in))
    p_out = (c[0] + r * math.cos(t_out), c[1] + r * math.sin(t_out))
    return Path((Line(o, p_in), Arc(c, r, t_in, sweep), Line(p_out, a)))


def kinds(report: CheckReport) -> list[str]:
    return [f.kind for f in report.findings]


# ---------------------------------------------------------------------------
# Valid paths pass, with exact numbers.


def test_good_path_passes_with_hand_computed_clearance_and_length():
    route = [(10.0, 25.0), (75.0, 60.0), (75.0, 90.0)]
    report = check_path(good_path(), tiny_scene(), route)
    assert report.ok, format_report(report)
    assert report.findings == ()
    assert report.min_clearance == pytest.approx(12.0, abs=1e-12)
    assert report.min_clearance_obstacle == "circle"
    assert report.length == pytest.approx(100.0 + 7.5 * math.pi, abs=1e-12)


def test_good_path_clearance_to_square_alone_is_the_arc_radius():
    report = check_path(good_path(), tiny_scene(obstacles=(SQUARE,)))
    assert report.ok
    assert report.min_clearance == pytest.approx(15.0, abs=1e-12)
    assert report.min_clearance_obstacle == "square"


def test_seed_shortest_o_to_a_passes_and_hugs_square_5():
    scene = seed_scene()
    path = seed_o_to_a()
    report = check_path(path, scene, [scene.point("O"), scene.point("A")])
    assert report.ok, format_report(report)
    assert report.length == pytest.approx(471.0372, abs=LENGTH_MATCH_TOL)
    assert report.min_clearance == pytest.approx(10.0, abs=1e-9)
    assert report.min_clearance_obstacle == "square 5"
    # The quoted, rounded tangent points.
    assert path.segments[0].end == pytest.approx((70.50596, 213.1406), abs=1e-4)
    assert path.segments[2].start == pytest.approx((76.6064, 219.4066), abs=1e-4)


def test_no_obstacles_gives_infinite_clearance():
    report = check_path(good_path(), tiny_scene(obstacles=()))
    assert report.ok
    assert report.min_clearance == math.inf
    assert report.min_clearance_obstacle is None


def test_arc_about_a_disc_has_exact_clearance():
    # Half a turn about the disc's own centre at radius 3 + 10.5.
    scene = tiny_scene(bounds=(0, 0, 200, 200))
    arc = Arc(center=(90.0, 70.0), radius=13.5, start_angle=0.3, sweep=-math.pi)
    report = check_path(Path((arc,)), scene)
    assert report.ok, format_report(report)
    assert report.min_clearance == pytest.approx(10.5, abs=1e-12)
    assert report.min_clearance_obstacle == "circle"


def test_point_robot_may_kink():
    path = Path((Line((10.0, 25.0), (75.0, 25.0)), Line((75.0, 25.0), (75.0, 90.0))))
    assert check_path(path, tiny_scene(min_turn_radius=0.0)).ok
    report = check_path(path, tiny_scene(), min_turn_radius=0.0)
    assert report.ok
    assert report.min_clearance == pytest.approx(12.0)


def test_zero_length_line_has_no_heading():
    segs = list(good_path().segments)
    segs.insert(2, Line((75.0, 40.0), (75.0, 40.0)))
    report = check_path(Path(tuple(segs)), tiny_scene())
    assert report.ok, format_report(report)


def test_waypoint_on_arc_interior_is_found():
    corner = (60.0 + 15.0 * math.cos(-math.pi / 4), 40.0 + 15.0 * math.sin(-math.pi / 4))
    route = [(10.0, 25.0), (30.0, 25.0), corner, (75.0, 60.0), (75.0, 90.0)]
    assert check_path(good_path(), tiny_scene(), route).ok


def _on_good_arc(angle):
    return (60.0 + 15.0 * math.cos(angle), 40.0 + 15.0 * math.sin(angle))


def test_two_waypoints_on_one_arc_must_come_in_travel_order():
    first, second = _on_good_arc(-3 * math.pi / 8), _on_good_arc(-math.pi / 4)
    assert check_path(good_path(), tiny_scene(), [(10.0, 25.0), first, second, (75.0, 90.0)]).ok
    report = check_path(good_path(), tiny_scene(), [(10.0, 25.0), second, first, (75.0, 90.0)])
    assert kinds(report) == ["waypoint"]
    assert report.findings[0].position == pytest.approx(first)


def test_two_waypoints_on_one_line_must_come_in_travel_order():
    assert check_path(good_path(), tiny_scene(), [(10.0, 25.0), (30.0, 25.0), (40.0, 25.0), (75.0, 90.0)]).ok
    report = check_path(good_path(), tiny_scene(), [(10.0, 25.0), (40.0, 25.0), (30.0, 25.0), (75.0, 90.0)])
    assert kinds(report) == ["waypoint"]
    assert report.findings[0].position == (30.0, 25.0)


def test_repeated_waypoint_at_a_joint_is_visited_once_per_mention():
    route = [(10.0, 25.0), (60.0, 25.0), (60.0, 25.0), (75.0, 90.0)]
    assert check_path(good_path(), tiny_scene(), route).ok


# ---------------------------------------------------------------------------
# Each check rejects broken input.


def test_rejects_point_moved_into_the_hazard_zone():
    # A point-robot polyline whose middle vertex (50, 32) sits 8 below the square's edge y=40.
    path = Path((Line((10.0, 25.0), (50.0, 32.0)), Line((50.0, 32.0), (75.0, 25.0)), Line((75.0, 25.0), (75.0, 90.0))))
    report = check_path(path, tiny_scene(), min_turn_radius=0.0)
    assert kinds(report) == ["clearance", "clearance"]
    assert [f.segment for f in report.findings] == [0, 1]
    for f in report.findings:
        assert f.value == pytest.approx(8.0, abs=1e-12)
        assert f.limit == 10.0
        assert f.position == pytest.approx((50.0, 32.0))
        assert "'square'" in f.message and "clearance is 10" in f.message
    assert report.min_clearance == pytest.approx(8.0, abs=1e-12)
    assert report.min_clearance_obstacle == "square"


def test_rejects_arc_into_the_hazard_zone_of_a_disc():
    # Arc about (80, 70), r = 3: nearest point (83, 70) is 7 from the disc centre, 4 from its rim.
    arc = Arc(center=(80.0, 70.0), radius=3.0, start_angle=-math.pi / 2, sweep=math.pi)
    report = check_path(Path((arc,)), tiny_scene(), min_turn_radius=0.0)
    assert kinds(report) == ["clearance"]
    assert report.findings[0].value == pytest.approx(4.0, abs=1e-12)
    assert report.findings[0].position == pytest.approx((83.0, 70.0))


def test_rejects_radius_below_minimum_turn_radius():
    path = Path(
        (
            Line((10.0, 10.0), (20.0, 10.0)),
            Arc(center=(20.0, 19.0), radius=9.0, start_angle=-math.pi / 2, sweep=math.pi / 2),
            Line((29.0, 19.0), (29.0, 25.0)),
        )
    )
    report = check_path(path, tiny_scene())
    assert kinds(report) == ["radius"]
    f = report.findings[0]
    assert (f.segment, f.value, f.limit) == (1, 9.0, 10.0)
    # The same arc is fine for a robot with r_min = 9.
    assert check_path(path, tiny_scene(), min_turn_radius=9.0).ok


def test_rejects_nonpositive_radius():
    path = Path((Arc(center=(20.0, 20.0), radius=0.0, start_angle=0.0, sweep=1.0),))
    report = check_path(path, tiny_scene(), min_turn_radius=0.0)
    assert kinds(report) == ["radius"]
    assert report.findings[0].value == 0.0


def test_rejects_heading_kink():
    path = Path((Line((10.0, 25.0), (60.0, 25.0)), Line((60.0, 25.0), (60.0, 10.0))))
    report = check_path(path, tiny_scene())
    assert kinds(report) == ["heading"]
    f = report.findings[0]
    assert f.segment == 1
    assert f.value == pytest.approx(math.pi / 2, abs=1e-12)
    assert f.position == (60.0, 25.0)


def test_rejects_kink_hidden_behind_a_zero_length_line():
    path = Path((Line((10.0, 25.0), (60.0, 25.0)), Line((60.0, 25.0), (60.0, 25.0)), Line((60.0, 25.0), (60.0, 10.0))))
    report = check_path(path, tiny_scene())
    assert kinds(report) == ["heading"]
    assert report.findings[0].segment == 2


def test_rejects_arc_turning_the_wrong_way():
    # Same circle as good_path's arc but driven clockwise from (60, 25): a reversal (pi).
    segs = list(good_path().segments)
    segs[1] = Arc(center=(60.0, 40.0), radius=15.0, start_angle=-math.pi / 2, sweep=-0.1)
    report = check_path(Path(tuple(segs[:2])), tiny_scene())
    assert "heading" in kinds(report)
    assert report.findings[kinds(report).index("heading")].value == pytest.approx(math.pi)


def test_rejects_straight_line_through_an_obstacle():
    path = Path((Line((10.0, 50.0), (90.0, 50.0)),))
    report = check_path(path, tiny_scene())
    assert kinds(report) == ["clearance"]
    f = report.findings[0]
    assert f.value == 0.0
    assert "'square'" in f.message
    assert report.min_clearance == 0.0


def test_rejects_arc_inside_an_obstacle():
    # Wholly inside the square: no edge is near, the start-point containment test catches it.
    arc = Arc(center=(50.0, 50.0), radius=3.0, start_angle=0.0, sweep=1.0)
    report = check_path(Path((arc,)), tiny_scene(), min_turn_radius=0.0)
    assert kinds(report) == ["clearance"]
    assert report.findings[0].value == 0.0


def test_rejects_segment_gap():
    segs = list(good_path().segments)
    segs[2] = Line((75.0, 40.5), (75.0, 90.0))
    report = check_path(Path(tuple(segs)), tiny_scene())
    assert kinds(report) == ["join"]
    f = report.findings[0]
    assert f.segment == 2
    assert f.value == pytest.approx(0.5, abs=1e-12)


def test_rejects_arc_leaving_the_bounds():
    # Both ends inside the floor, but the top of the arc (50, 102) is 2 outside.
    arc = Arc(center=(50.0, 92.0), radius=10.0, start_angle=math.pi, sweep=-math.pi)
    report = check_path(Path((arc,)), tiny_scene())
    assert kinds(report) == ["bounds"]
    f = report.findings[0]
    assert f.value == pytest.approx(2.0, abs=1e-12)
    assert f.position == pytest.approx((50.0, 102.0))
    # The complementary arc (the lower half) stays inside.
    assert check_path(Path((Arc((50.0, 92.0), 10.0, math.pi, math.pi),)), tiny_scene()).ok


def test_boundary_itself_is_allowed():
    path = Path((Line((0.0, 0.0), (100.0, 0.0)), Line((100.0, 0.0), (100.0, 30.0))))
    assert check_path(path, tiny_scene(), min_turn_radius=0.0).ok


def test_rejects_tour_missing_a_waypoint_by_a_tenth():
    route = [(10.0, 25.0), (75.1, 60.0), (75.0, 90.0)]
    report = check_path(good_path(), tiny_scene(), route)
    assert kinds(report) == ["waypoint"]
    f = report.findings[0]
    assert f.value == pytest.approx(0.1, abs=1e-9)
    assert f.position == (75.1, 60.0)


def test_rejects_wrong_start_and_end():
    report = check_path(good_path(), tiny_scene(), [(10.0, 25.1), (75.0, 90.1)])
    assert kinds(report) == ["waypoint", "waypoint"]
    assert [f.value for f in report.findings] == pytest.approx([0.1, 0.1])


def test_rejects_waypoints_out_of_order():
    route = [(10.0, 25.0), (75.0, 60.0), (30.0, 25.0), (75.0, 90.0)]
    report = check_path(good_path(), tiny_scene(), route)
    assert kinds(report) == ["waypoint"]
    assert report.findings[0].position == (30.0, 25.0)
    assert "out of order" in report.findings[0].message


def test_rejects_nan_coordinates():
    path = Path((Line((math.nan, 0.0), (10.0, 10.0)), Line((10.0, 10.0), (20.0, 10.0))))
    report = check_path(path, tiny_scene())
    assert kinds(report) == ["nonfinite"]
    assert report.findings[0].segment == 0
    assert not report.ok
    assert math.isnan(report.min_clearance)


def test_rejects_infinite_arc_sweep_and_nan_route():
    path = Path((Arc((20.0, 20.0), 10.0, 0.0, math.inf),))
    report = check_path(path, tiny_scene(), [(math.nan, 1.0)])
    assert kinds(report) == ["nonfinite", "nonfinite"]


def test_rejects_empty_path():
    report = check_path(Path(()), tiny_scene())
    assert kinds(report) == ["empty"]


def test_rejects_sweep_beyond_a_full_turn():
    arc = Arc(center=(20.0, 20.0), radius=10.0, start_angle=0.0, sweep=2 * math.pi + 0.01)
    report = check_path(Path((arc,)), tiny_scene())
    assert kinds(report) == ["arc_endpoint"]
    assert report.findings[0].value == pytest.approx(2 * math.pi + 0.01)


def test_clearance_override():
    report = check_path(good_path(), tiny_scene(), clearance=13.0)
    assert kinds(report) == ["clearance"]
    assert report.findings[0].segment == 2
    assert report.findings[0].value == pytest.approx(12.0)
    assert "'circle'" in report.findings[0].message


def test_bad_parameters_raise():
    with pytest.raises(ValueError, match="clearance"):
        check_path(good_path(), tiny_scene(), clearance=-1.0)
    with pytest.raises(ValueError, match="min_turn_radius"):
        check_path(good_path(), tiny_scene(), min_turn_radius=math.nan)
    with pytest.raises(ValueError, match="join"):
        CheckTolerances(join=-1.0)
    with pytest.raises(ValueError, match="step"):
        sampled_min_clearance(good_path(), tiny_scene(), step=0.0)


def test_format_report_lists_findings():
    text = format_report(check_path(good_path(), tiny_scene(), clearance=13.0))
    lines = text.splitlines()
    assert lines[0] == "path check: FAILED (1 finding)"
    assert "min clearance: 12 u to 'circle'" in text
    assert lines[-1] == "  [clearance] segment 2 (line) comes 12 from 'circle' at (75, 70), clearance is 13"
    ok_text = format_report(check_path(good_path(), tiny_scene()))
    assert ok_text.splitlines()[0] == "path check: OK"
    assert "length: 123.5619 u" in ok_text


def test_finding_is_a_frozen_value():
    f = Finding("join", 1, (0.0, 0.0), 0.5, 1e-6, "gap")
    with pytest.raises(AttributeError):
        f.value = 0.0  # type: ignore[misc]


# ---------------------------------------------------------------------------
# The analytic clearance agrees with dense sampling.

STEP = 0.02


@st.composite
def star_polygon(draw):
    """A simple (star-shaped, possibly non-convex) polygon of 3-6 vertices about the origin."""
    n = draw(st.integers(3, 6))
    verts = []
    for k in range(n):
        ang = 2 * math.pi * (k + draw(st.floats(0.0, 0.8))) / n
        rad = draw(st.floats(2.0, 25.0))
        verts.append((rad * math.cos(ang), rad * math.sin(ang)))
    return PolygonObstacle("poly", tuple(verts))


@st.composite
def arcs_near_origin(draw):
    """Arcs whose circle passes within about 20 u of the origin, so they often
    cross, graze or wrap around an obstacle placed there."""
    radius = draw(st.floats(0.5, 30.0))
    direction = draw(st.floats(-math.pi, math.pi))
    dist = max(0.0, radius + draw(st.floats(-20.0, 20.0)))
    return Arc(
        center=(dist * math.cos(direction), dist * math.sin(direction)),
        radius=radius,
        start_angle=draw(st.floats(-math.pi, math.pi)),
        sweep=draw(st.floats(0.05, 2 * math.pi)) * draw(st.sampled_from([-1.0, 1.0])),
    )


def _assert_matches_sampling(path, obstacle) -> float:
    scene = Scene("h", (-1e4, -1e4, 1e4, 1e4), clearance=0.0, min_turn_radius=0.0, obstacles=(obstacle,))
    exact = check_path(path, scene).min_clearance
    sampled = sampled_clearance(path, scene, step=STEP)  # the tests' own sampler, not the checker's
    # The exact minimum is never above a sample, and at most step/2 below the nearest one.
    assert exact <= sampled + 1e-9
    assert exact >= sampled - STEP / 2 - 1e-9
    return exact


@settings(max_examples=60, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    arc=arcs_near_origin(),
    poly=star_polygon(),
    disc_c=st.tuples(st.floats(-20.0, 20.0), st.floats(-20.0, 20.0)),
    disc_r=st.floats(0.5, 20.0),
)
def test_analytic_arc_clearance_matches_sampling(arc, poly, disc_c, disc_r):
    path = Path((arc,))
    disc = CircleObstacle("disc", disc_c, disc_r)
    to_poly = _assert_matches_sampling(path, poly)
    to_disc = _assert_matches_sampling(path, disc)
    # With both obstacles in one scene the STRtree pruning must keep the nearer one.
    both = Scene("h", (-1e4, -1e4, 1e4, 1e4), clearance=0.0, min_turn_radius=0.0, obstacles=(poly, disc))
    report = check_path(path, both)
    assert report.min_clearance == min(to_poly, to_disc)
    assert report.min_clearance_obstacle == ("poly" if to_poly <= to_disc else "disc")


def test_arc_crossing_an_edge_between_its_ends_has_zero_clearance():
    # Circle (0,-20) r=18 reaches y=-2: the arc over the top dips into the square's bottom edge.
    square = PolygonObstacle("sq", ((-5, -5), (5, -5), (5, 5), (-5, 5)))
    path = Path((Arc((0.0, -20.0), 18.0, math.pi / 4, math.pi / 2),))
    scene = Scene("x", (-100, -100, 100, 100), clearance=1.0, min_turn_radius=0.0, obstacles=(square,))
    report = check_path(path, scene)
    assert report.min_clearance == pytest.approx(0.0, abs=1e-12)
    assert kinds(report) == ["clearance"]


def _single_obstacle_scene(obstacle) -> Scene:
    return Scene("x", (-100, -100, 100, 100), clearance=0.0, min_turn_radius=0.0, obstacles=(obstacle,))


def test_arc_to_edge_distance_at_the_common_normal():
    # Top quarter of the circle r=10 about the origin; the box's bottom edge y=15 is
    # nearest at (0, 10) -> (0, 15): 5. Ends and box corners are all farther.
    box_ = PolygonObstacle("box", ((-20, 15), (20, 15), (20, 25), (-20, 25)))
    path = Path((Arc((0.0, 0.0), 10.0, math.pi / 4, math.pi / 2),))
    report = check_path(path, _single_obstacle_scene(box_))
    assert report.min_clearance == pytest.approx(5.0, abs=1e-12)


def test_arc_to_disc_just_past_the_arc_end():
    # The disc's centre lies 2.9 deg beyond the arc's end: the nearest arc point is the end.
    sweep = math.pi / 2 - 0.05
    centre = (20 * math.cos(3 * math.pi / 4), 20 * math.sin(3 * math.pi / 4))
    gap = math.sqrt(20**2 + 10**2 - 2 * 20 * 10 * math.cos(0.05)) - 2.0
    path = Path((Arc((0.0, 0.0), 10.0, math.pi / 4, sweep),))
    report = check_path(path, _single_obstacle_scene(CircleObstacle("d", centre, 2.0)))
    assert report.min_clearance == pytest.approx(gap, abs=1e-12)
    assert gap > 8.02  # an arc running on to 135 deg would give 8


def test_negative_radius_is_flagged_but_measured_as_traced():
    # radius -13 about the disc's centre traces the circle of radius 13: 10 from the rim.
    arc = Arc(center=(90.0, 70.0), radius=-13.0, start_angle=0.0, sweep=1.0)
    report = check_path(Path((arc,)), tiny_scene(), min_turn_radius=0.0)
    assert kinds(report) == ["radius"]
    assert report.min_clearance == pytest.approx(10.0, abs=1e-12)


def test_degenerate_segments_are_still_measured():
    # A zero-sweep arc and a zero-length line are points: (30, 20) is sqrt(10^2 + 20^2) from
    # the square's corner (40, 40); (5, 5) is 35*sqrt(2) from it.
    scene = tiny_scene(obstacles=(SQUARE, DISC))
    arc = check_path(Path((Arc((20.0, 20.0), 10.0, 0.0, 0.0),)), scene)
    assert arc.min_clearance == pytest.approx(math.sqrt(500.0), abs=1e-12)
    dot = check_path(Path((Line((5.0, 5.0), (5.0, 5.0)),)), scene)
    assert dot.min_clearance == pytest.approx(35 * math.sqrt(2.0), abs=1e-12)
    assert arc.min_clearance_obstacle == dot.min_clearance_obstacle == "square"


def test_sampling_cross_check_on_the_seed_path():
    scene = seed_scene()
    path = seed_o_to_a()
    sampled = sampled_clearance(path, scene, step=0.05)
    assert sampled_min_clearance(path, scene, step=0.05) == pytest.approx(sampled, abs=1e-9)
    exact = check_path(path, scene).min_clearance
    assert exact <= sampled + 1e-9
    assert sampled == pytest.approx(10.0, abs=0.025)
