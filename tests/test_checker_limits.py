"""Every checker tolerance pinned on both sides.

For each tolerance the checker applies, a path that breaks the rule by twice
the documented tolerance is rejected and one that breaks it by half of it is
accepted. The documented values are written out here as numbers, not read
from ``planner.tolerances``, so loosening (or tightening) a tolerance fails
these tests instead of moving them along.
"""

from __future__ import annotations

import math

import pytest

from arcpath.planner.checker import CheckTolerances, check_path
from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene

#: The documented tolerances (docs and planner/tolerances.py): u, rad.
JOIN = 1e-6
HEADING = 1e-6
GEOMETRY = 1e-7
ANGLE = 1e-9
CLEARANCE = 1e-6
WAYPOINT = 1e-6

SQUARE = PolygonObstacle("square", ((40, 40), (60, 40), (60, 60), (40, 60)))
DISC = CircleObstacle("disc", (80.0, 80.0), 5.0)


def scene(**changes) -> Scene:
    """100 x 100 floor, a square (40..60)^2 and a disc r=5 at (80, 80); d = r_min = 10."""
    base = Scene("pins", (0, 0, 100, 100), clearance=10.0, min_turn_radius=10.0, obstacles=(SQUARE, DISC))
    return base.with_changes(**changes) if changes else base


def kinds(path: Path, sc: Scene | None = None, route=(), **kw) -> list[str]:
    return [f.kind for f in check_path(path, sc or scene(), route, **kw).findings]


def test_the_defaults_are_the_documented_tolerances():
    tol = CheckTolerances()
    assert (tol.join, tol.heading, tol.geometry, tol.angle, tol.clearance, tol.waypoint) == (
        JOIN,
        HEADING,
        GEOMETRY,
        ANGLE,
        CLEARANCE,
        WAYPOINT,
    )


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_join_gap(factor, rejected):
    # Two collinear lines along y = 10; the second starts `gap` further on: headings agree.
    gap = factor * JOIN
    path = Path((Line((5.0, 10.0), (30.0, 10.0)), Line((30.0 + gap, 10.0), (90.0, 10.0))))
    assert kinds(path) == (["join"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_heading_kink(factor, rejected):
    kink = factor * HEADING
    end = (30.0 + 60.0 * math.cos(kink), 10.0 + 60.0 * math.sin(kink))
    path = Path((Line((5.0, 10.0), (30.0, 10.0)), Line((30.0, 10.0), end)))
    assert kinds(path) == (["heading"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_heading_kink_between_a_line_and_an_arc(factor, rejected):
    # A quarter arc r=10 about (30, 20) turning left from heading 0, entered `kink` off tangent.
    kink = factor * HEADING
    arc = Arc((30.0, 20.0), 10.0, -math.pi / 2 + kink, math.pi / 2)
    start = (arc.center[0] + 10.0 * math.cos(arc.start_angle), arc.center[1] + 10.0 * math.sin(arc.start_angle))
    path = Path((Line((start[0] - 25.0, start[1]), start), arc))
    assert kinds(path) == (["heading"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_arc_radius_below_the_minimum_turn_radius(factor, rejected):
    r = 10.0 - factor * GEOMETRY
    path = Path((Arc((20.0, 20.0), r, 0.0, 1.0),))
    assert kinds(path) == (["radius"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_arc_sweep_beyond_a_full_turn(factor, rejected):
    path = Path((Arc((20.0, 20.0), 10.0, 0.0, 2.0 * math.pi + factor * ANGLE),))
    assert kinds(path, scene(obstacles=())) == (["arc_endpoint"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_line_past_the_bounds(factor, rejected):
    out = factor * GEOMETRY
    path = Path((Line((5.0, 10.0), (100.0 + out, 10.0)),))
    assert kinds(path) == (["bounds"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_arc_past_the_bounds(factor, rejected):
    # The top of the arc about (20, 90 + out) r=10 is `out` above y = 100.
    out = factor * GEOMETRY
    path = Path((Arc((20.0, 90.0 + out), 10.0, 0.0, math.pi),))
    assert kinds(path, scene(obstacles=())) == (["bounds"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_line_into_the_clearance_of_a_polygon(factor, rejected):
    # y = 30 + eps is 10 - eps below the square's bottom edge y = 40.
    y = 30.0 + factor * CLEARANCE
    path = Path((Line((5.0, y), (95.0, y)),))
    assert kinds(path) == (["clearance"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_arc_into_the_clearance_of_a_disc(factor, rejected):
    # About the disc's centre at radius 5 + 10 - eps: everywhere 10 - eps from its rim.
    r = 15.0 - factor * CLEARANCE
    path = Path((Arc((80.0, 80.0), r, math.pi, math.pi / 2),))
    assert kinds(path, scene(obstacles=(DISC,), bounds=(0, 0, 200, 200))) == (["clearance"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_entering_an_obstacle_at_clearance_zero(factor, rejected):
    # At clearance 0 touching is allowed; entering by more than the tolerance is not.
    y = 40.0 + factor * CLEARANCE
    path = Path((Line((5.0, y), (95.0, y)),))
    sc = scene(clearance=0.0, min_turn_radius=0.0, obstacles=(SQUARE,))
    assert kinds(path, sc) == (["clearance"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_entering_a_disc_at_clearance_zero(factor, rejected):
    x = 75.0 + factor * CLEARANCE  # the disc's leftmost point is (75, 80)
    path = Path((Line((x, 0.0), (x, 99.0)),))
    sc = scene(clearance=0.0, min_turn_radius=0.0, obstacles=(DISC,))
    assert kinds(path, sc) == (["clearance"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_route_end_points_missed(factor, rejected):
    miss = factor * WAYPOINT
    path = Path((Line((5.0, 10.0), (90.0, 10.0)),))
    route = [(5.0, 10.0 + miss), (90.0 + miss, 10.0)]
    assert kinds(path, route=route) == (["waypoint", "waypoint"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_inner_waypoint_missed_beside_a_line(factor, rejected):
    miss = factor * WAYPOINT
    path = Path((Line((5.0, 10.0), (90.0, 10.0)),))
    route = [(5.0, 10.0), (50.0, 10.0 + miss), (90.0, 10.0)]
    assert kinds(path, route=route) == (["waypoint"] if rejected else [])


@pytest.mark.parametrize("factor, rejected", [(2.0, True), (0.5, False)])
def test_inner_waypoint_missed_beside_an_arc(factor, rejected):
    miss = factor * WAYPOINT
    arc = Arc((20.0, 20.0), 10.0, 0.0, math.pi)
    w = (20.0 + (10.0 + miss) * math.cos(1.0), 20.0 + (10.0 + miss) * math.sin(1.0))
    route = [(30.0, 20.0), w, (10.0, 20.0)]
    assert kinds(Path((arc,)), scene(obstacles=()), route) == (["waypoint"] if rejected else [])


# --------------------------------------------------------------------------- the safety net in plan_route


def _broken_planner(monkeypatch, gap: float) -> None:
    """Make the search return its path with the last segment moved ``gap`` u off the joint."""
    from dataclasses import replace

    import arcpath.planner.plan as plan_module

    original = plan_module.best_route

    def best_route(*args, **kwargs):
        plan = original(*args, **kwargs)
        *head, last = plan.path.segments
        assert isinstance(last, Line)
        moved = Line((last.start[0], last.start[1] + gap), last.end)
        return replace(plan, path=Path((*head, moved)))

    monkeypatch.setattr(plan_module, "best_route", best_route)


def test_plan_route_refuses_a_path_the_checker_rejects(monkeypatch, seed):
    from arcpath.planner.errors import EXIT_BUG, PathCheckError
    from arcpath.planner.plan import plan_route

    points = [seed.point("O"), seed.point("A")]
    _broken_planner(monkeypatch, 2.0 * JOIN)
    pattern = r"failed the checker \(1 findings; first: segment 1 \(arc\) ends .*gap 2e-06\)"
    with pytest.raises(PathCheckError, match=pattern) as err:
        plan_route(seed, points)
    assert err.value.exit_code == EXIT_BUG == 1
    # With the check off the broken path comes back: the net is what caught it.
    assert plan_route(seed, points, check=False).length > 0.0


def test_plan_route_keeps_a_path_within_the_tolerance(monkeypatch, seed):
    from arcpath.planner.plan import plan_route

    _broken_planner(monkeypatch, 0.5 * JOIN)
    assert plan_route(seed, [seed.point("O"), seed.point("A")]).length == pytest.approx(471.0372, abs=1e-3)


def test_a_path_check_error_is_one_line_and_exit_1_from_the_cli(monkeypatch):
    from .common import run_arcpath

    _broken_planner(monkeypatch, 0.5)
    rc, out, err = run_arcpath(["plan", "--route", "O", "A"])
    assert rc == 1 and out == ""
    assert err.count("\n") == 1
    assert err.startswith(
        "arcpath plan: internal error: the planned path failed the checker (2 findings; first: "
        "segment 1 (arc) ends at (76.6064, 219.407) but segment 2 (line) starts at (76.6064, 219.907)"
    )
