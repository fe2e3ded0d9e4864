"""The exact length planner on the seed scene and on random scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.checker import check_path
from arcpath.planner.errors import NoPathError
from arcpath.planner.geometry import Arc, Line
from arcpath.planner.plan import Planner, plan_route
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.scene_io import load_scene
from arcpath.planner.tolerances import LENGTH_MATCH_TOL

from .common import SEED_SCENE
from .reference import visibility_length
from .strategies import free_point, random_scene, with_gapped_wall


@pytest.fixture(scope="module")
def seed():
    return load_scene(SEED_SCENE)


@pytest.fixture(scope="module")
def seed_planner(seed):
    return Planner(seed)


@pytest.mark.parametrize("goal, expected", [("A", 471.0372), ("B", 853.7001), ("C", 1088.1952)])
def test_seed_shortest_lengths(seed, seed_planner, goal, expected):
    res = seed_planner.plan([seed.point("O"), seed.point(goal)], labels=["O", goal])
    assert res.length == pytest.approx(expected, abs=LENGTH_MATCH_TOL)
    report = check_path(res.path, seed, res.points)
    assert report.ok, report.findings
    assert report.min_clearance == pytest.approx(10.0, abs=1e-6)


def test_seed_OB_beats_the_paper(seed_planner, seed):
    res = seed_planner.plan([seed.point("O"), seed.point("B")])
    assert res.length < 854.3759 - 0.5


def test_seed_OA_matches_table_3(seed_planner, seed):
    segs = seed_planner.plan([seed.point("O"), seed.point("A")]).path.segments
    assert [type(s) for s in segs] == [Line, Arc, Line]
    line1, arc, _line2 = segs
    assert line1.end == pytest.approx((70.50596, 213.1406), abs=1e-4)
    assert arc.center == pytest.approx((80.0, 210.0)) and arc.radius == pytest.approx(10.0)
    assert arc.end == pytest.approx((76.6064, 219.4066), abs=1e-4)
    # Table 3 lists the arc as 9.1105 and the last line as 237.4273, but its own
    # tangent points give an arc of 2*10*asin(chord/20) = 9.0510 and a line of
    # 237.4868; the three still sum to the paper's 471.0372.
    chord = math.dist((70.50596, 213.1406), (76.6064, 219.4066))
    paper_arc = 20 * math.asin(chord / 20)
    assert paper_arc == pytest.approx(9.0510, abs=1e-3)
    assert [s.length for s in segs] == pytest.approx([224.4994, paper_arc, 471.0372 - 224.4994 - paper_arc], abs=2e-3)
    assert arc.direction == "cw"


def test_seed_OA_time_at_the_speed_law(seed_planner, seed):
    res = seed_planner.plan([seed.point("O"), seed.point("A")])
    assert res.time == pytest.approx(96.0176, abs=1e-3)


def test_straight_when_nothing_is_in_the_way():
    scene = Scene("empty", (0, 0, 100, 100), 10.0, 10.0)
    res = plan_route(scene, [(0, 0), (30, 40)])
    assert res.length == pytest.approx(50.0)
    assert len(res.path.segments) == 1


def test_start_equals_goal_is_a_zero_length_path():
    scene = Scene("empty", (0, 0, 100, 100), 10.0, 10.0)
    res = plan_route(scene, [(5, 5), (5, 5)])
    assert res.length == 0.0


def test_walled_off_goal_has_no_path():
    wall = PolygonObstacle("wall", ((40, -1), (60, -1), (60, 101), (40, 101)))
    scene = Scene("wall", (0, 0, 100, 100), 10.0, 10.0, obstacles=(wall,))
    with pytest.raises(NoPathError, match="no collision-free path"):
        plan_route(scene, [(10, 50), (90, 50)])


def test_gap_narrower_than_twice_the_clearance_is_closed():
    # Two boxes 19.9 apart: grown by 10 they overlap, so the path must go around.
    a = PolygonObstacle("a", ((40, 0), (60, 0), (60, 40.05), (40, 40.05)))
    b = PolygonObstacle("b", ((40, 59.95), (60, 59.95), (60, 100), (40, 100)))
    scene = Scene("gap", (0, 0, 100, 100), 10.0, 10.0, obstacles=(a, b))
    with pytest.raises(NoPathError):
        plan_route(scene, [(10, 50), (90, 50)])
    wide = Scene("gap", (0, 0, 100, 100), 9.9, 9.9, obstacles=(a, b))
    assert plan_route(wide, [(10, 50), (90, 50)]).length < 90


def test_reflex_corners_carry_no_arc():
    # A U shape whose inner corners are reflex; the path must wrap the outer ones.
    u = PolygonObstacle("u", ((40, 20), (60, 20), (60, 80), (40, 80), (40, 70), (50, 70), (50, 30), (40, 30)))
    scene = Scene("u", (0, 0, 100, 100), 5.0, 5.0, obstacles=(u,))
    res = plan_route(scene, [(20, 50), (80, 50)])
    for seg in res.path.segments:
        if isinstance(seg, Arc):
            assert seg.center in [(60.0, 20.0), (60.0, 80.0), (40.0, 20.0), (40.0, 80.0)]


def test_circle_obstacle_is_wrapped_at_radius_plus_clearance():
    disc = CircleObstacle("disc", (50, 50), 20)
    scene = Scene("disc", (0, 0, 100, 100), 10.0, 10.0, obstacles=(disc,))
    res = plan_route(scene, [(50, 5), (50, 95)])
    arcs = [s for s in res.path.segments if isinstance(s, Arc)]
    assert len(arcs) == 1 and arcs[0].radius == pytest.approx(30.0)
    # Closed form: two tangents of length sqrt(45^2 - 30^2) and the arc between.
    t = math.sqrt(45**2 - 30**2)
    sweep = math.pi - 2 * math.acos(30 / 45)
    assert res.length == pytest.approx(2 * t + 30 * sweep, abs=1e-9)


def _free_point_in(scene, rng, x_lo, x_hi):
    """A free point (``free_point``) with ``x_lo <= x <= x_hi`` (u), or None."""
    for _ in range(100):
        p = free_point(scene, rng)
        if p is not None and x_lo <= p[0] <= x_hi:
            return p
    return None


def test_random_scenes_pass_the_checker_and_match_a_visibility_graph():
    """Start on the left third, goal on the right third, so obstacles lie
    between them; every third scene has a wall across the floor whose one gap
    is open or closed by construction. The outcomes are counted: the hard
    cases must occur, not just straight lines."""
    outcomes = {"straight": 0, "one arc": 0, "multi-arc": 0, "no path": 0}
    for seed in range(20):
        scene = random_scene(seed, 2 + seed % 4)
        rng = np.random.default_rng(seed + 1)
        gap = math.inf
        if seed % 3 == 0:
            scene, gap = with_gapped_wall(scene, rng)
        a, b = _free_point_in(scene, rng, 0.0, 100.0), _free_point_in(scene, rng, 200.0, 300.0)
        assert a is not None and b is not None
        if gap < 2.0 * scene.clearance:  # the wall's gap is the witness: closed
            with pytest.raises(NoPathError):
                plan_route(scene, [a, b])
            outcomes["no path"] += 1
            continue
        ref = visibility_length(scene, a, b, quad_segs=6)
        try:
            res = plan_route(scene, [a, b])
        except NoPathError:
            assert math.isinf(ref), f"seed {seed}: no path, but the visibility graph has {ref}"
            outcomes["no path"] += 1
            continue
        assert check_path(res.path, scene, [a, b]).ok
        assert res.length == pytest.approx(ref, rel=5e-3)
        arcs = sum(isinstance(s, Arc) for s in res.path.segments)
        outcomes["straight" if arcs == 0 else "one arc" if arcs == 1 else "multi-arc"] += 1
    assert outcomes["multi-arc"] >= 5 and outcomes["no path"] >= 2 and outcomes["one arc"] >= 1, outcomes
    assert outcomes["straight"] <= 10, outcomes
