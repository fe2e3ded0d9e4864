"""The replanning decision (controllers/replan.py) on hand-made cases, without
pymunk: keep, replan for a sensed obstacle within the clearance of the path
ahead (exactly at the clearance's edge), stop for a mover predicted into the
robot's way; and the check shown failing on a broken input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.controllers.pursuit import Pose
from arcpath.controllers.replan import Decision, ReplanParams, decide, path_window
from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.sensed import Track

SCENE = Scene("floor", (0.0, -100.0, 300.0, 100.0), clearance=5.0, min_turn_radius=5.0)
STRAIGHT = Path((Line((0.0, 0.0), (200.0, 0.0)),))
#: A quarter turn left of radius 20 round (50, 20), then north.
BEND = Path(
    (
        Line((0.0, 0.0), (50.0, 0.0)),
        Arc((50.0, 20.0), 20.0, -math.pi / 2, math.pi / 2),
        Line((70.0, 20.0), (70.0, 150.0)),
    )
)
ROBOT_R = 2.0


def _box(x0: float, y0: float, x1: float, y1: float, name: str = "sensed 1") -> PolygonObstacle:
    return PolygonObstacle(name, ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def _mover(pos, vel, radius=1.5, static=False, surface=1.0, ident=7) -> Track:
    return Track(ident, 0.0, 1.0, (0.0, 1.0), (pos, pos), np.array([pos]), radius, vel, static, (), surface)


def _decide(path=STRAIGHT, s=0.0, obstacles=(), movers=(), speed=4.0, params=ReplanParams()) -> Decision:
    p = path.point_at(s)
    return decide(Pose(p[0], p[1], path.heading_at(s)), speed, path, s, obstacles, movers, SCENE, ROBOT_R, params)


def assert_replans_for(d: Decision, name: str) -> None:
    """The check the tests below make of a replan decision."""
    assert d.action == "replan", d
    assert d.obstacle == name and name in d.reason and d.at is not None


def test_a_clear_path_is_kept():
    assert _decide() == Decision("keep")
    assert _decide(obstacles=(_box(40, 20, 60, 30),)).action == "keep"  # 20 u to the side


@pytest.mark.parametrize("path", [STRAIGHT, BEND], ids=["straight", "bend"])
def test_an_obstacle_on_the_path_ahead_is_replanned_for(path):
    s_hit = 45.0 if path is STRAIGHT else 40.0
    x, y = path.point_at(s_hit)
    d = _decide(path, obstacles=(_box(x - 2, y - 2, x + 2, y + 2),))
    assert_replans_for(d, "sensed 1")
    assert d.at is not None and math.dist(d.at, (x, y)) < 5.0 + 2.0 + 1e-9


def test_the_clearance_edge_is_exact():
    # A box whose face is the clearance (5 u) off the straight, less or more than CLEARANCE_TOL
    for off, action in ((5.0 - 1e-3, "replan"), (5.0 + 1e-3, "keep"), (5.0, "keep")):
        assert _decide(obstacles=(_box(40, off, 60, off + 10),)).action == action, off
    # on the arc: the circle's centre is 20 u from the arc, a disc of radius 15 - 1e-3 is 5 + 1e-3 off
    near = CircleObstacle("sensed disc", (50.0, 20.0), 15.0 + 1e-3)
    far = CircleObstacle("sensed disc", (50.0, 20.0), 15.0 - 1e-3)
    assert _decide(BEND, obstacles=(near,)).action == "replan"
    assert _decide(BEND, obstacles=(far,)).action == "keep"


def test_only_the_window_ahead_counts():
    box = (_box(100, -2, 104, 2),)
    assert _decide(s=110.0, obstacles=box).action == "keep"  # behind the robot
    assert _decide(s=30.0, obstacles=box, params=ReplanParams(window=50.0)).action == "keep"  # beyond the window
    assert _decide(s=30.0, obstacles=box, params=ReplanParams(window=70.0)).action == "replan"


def test_the_first_obstacle_along_the_path_is_named():
    d = _decide(obstacles=(_box(150, -2, 154, 2, "far"), _box(60, -2, 64, 2, "near")))
    assert_replans_for(d, "near")


def test_a_mover_predicted_into_the_way_stops_the_robot():
    # The robot at x = 0 going 4 u/s reaches x = 8 at 2 s, when a walker (radius 1.5) coming
    # at 5 u/s from 10 u to the side crosses there: they first come within 2 + 1.5 + 1 u at 1.3 s,
    # the robot at x = 5.2 (the mover at (8, -3.5), 4.48 u off)
    crossing = _mover((8.0, -10.0), (0.0, 5.0))
    d = _decide(movers=(crossing,))
    assert d.action == "stop" and d.obstacle == "track 7" and d.at is not None
    assert d.at == pytest.approx((5.2, 0.0), abs=1e-9)
    assert _decide(movers=(_mover((8.0, -10.0), (0.0, -5.0)),)).action == "keep"  # walking away
    assert (
        _decide(movers=(_mover((80.0, -10.0), (0.0, 5.0)),)).action == "keep"
    )  # crosses long before the robot is there
    assert _decide(movers=(_mover((8.0, -10.0), (0.0, 5.0), static=True),)).action == "keep"  # on the map instead
    assert _decide(movers=(_mover((8.0, -10.0), (0.0, 5.0), surface=math.nan),)).action == "keep"  # not yet known
    # a static obstacle in the way beats the mover: replanning first
    assert _decide(obstacles=(_box(60, -2, 64, 2),), movers=(crossing,)).action == "replan"


def test_a_robot_at_rest_assumes_it_goes_on_at_go_speed():
    # at rest, a mover that would cross 5 u ahead in 2 s is in the way of a robot going 2.5 u/s
    m = _mover((5.0, -10.0), (0.0, 5.0))
    assert _decide(movers=(m,), speed=0.0).action == "stop"
    assert _decide(movers=(m,), speed=0.0, params=ReplanParams(go_speed=20.0)).action == "keep"  # long gone by then


def test_the_check_fails_on_a_broken_input():
    # The same check on an obstacle moved off the path (a broken input): it must fail.
    d = _decide(obstacles=(_box(40, 30, 60, 40),))
    with pytest.raises(AssertionError):
        assert_replans_for(d, "sensed 1")
    with pytest.raises(ValueError, match="speed"):
        _decide(speed=-1.0)
    with pytest.raises(ValueError, match="action"):
        Decision("swerve")


def test_path_window_cuts_lines_and_arcs_exactly():
    w = path_window(BEND, 40.0, 60.0)
    assert w is not None and w.length == pytest.approx(20.0, abs=1e-12)
    assert w.start == pytest.approx(BEND.point_at(40.0), abs=1e-12)
    assert w.end == pytest.approx(BEND.point_at(60.0), abs=1e-12)
    assert path_window(BEND, 500.0, 600.0) is None
