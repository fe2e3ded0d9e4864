"""An honest "no path" (issue 12): exit 3 names the leg that failed and why,
"no collision-free path" only where the grown obstacles provably cut the leg,
"no path found" and what was searched where the search merely came up empty."""

from __future__ import annotations

import pytest

from arcpath.planner.diagnose import separation
from arcpath.planner.errors import EXIT_NO_PATH, NoPathError
from arcpath.planner.plan import plan_route
from arcpath.planner.scene import PolygonObstacle, Scene

WALL = PolygonObstacle("wall", ((40, -1), (60, -1), (60, 101), (40, 101)))
CUP = (
    PolygonObstacle("lid", ((0, 20), (30, 20), (30, 22), (0, 22))),
    PolygonObstacle("side", ((28, 0), (30, 0), (30, 22), (28, 22))),
)


def _message(scene, points, labels=None) -> str:
    with pytest.raises(NoPathError) as err:
        plan_route(scene, points, labels=labels)
    assert err.value.exit_code == EXIT_NO_PATH
    return str(err.value)


def test_a_wall_across_the_floor_is_proven_and_names_the_leg():
    scene = Scene("wall", (0, 0, 100, 100), 10.0, 10.0, obstacles=(WALL,))
    one = _message(scene, [(10, 50), (90, 50)], ["P", "Q"])
    assert one == "no collision-free path from P to Q: no gap between them is as wide as 2 x clearance = 20 u"
    tour = _message(scene, [(10, 50), (20, 80), (90, 50)], ["P", "W", "Q"])
    assert tour.startswith("no collision-free path from W to Q (leg 2 of 2): ")


def test_a_boxed_in_start_is_named():
    scene = Scene("cup", (0, 0, 200, 200), 3.0, 3.0, obstacles=CUP)
    msg = _message(scene, [(10, 10), (150, 150)], ["S", "G"])
    assert msg == "no collision-free path from S to G: S is boxed in: no way out is as wide as 2 x clearance = 6 u"
    assert _message(scene, [(150, 150), (10, 10)], ["G", "S"]).endswith(
        "S is boxed in: no way out is as wide as 2 x clearance = 6 u"
    )


def test_a_gap_a_hair_under_twice_the_clearance_is_proven_closed():
    left = PolygonObstacle("l", ((0, 100), (95.01, 100), (95.01, 104), (0, 104)))
    right = PolygonObstacle("r", ((104.99, 100), (200, 100), (200, 104), (104.99, 104)))
    scene = Scene("gap", (0, 0, 200, 200), 5.0, 30.0, obstacles=(left, right))
    why = separation(scene, (100, 20), (160, 180), "S", "G")
    assert why == "no gap between them is as wide as 2 x clearance = 10 u"
    wider = Scene("gap", (0, 0, 200, 200), 4.9, 30.0, obstacles=(left, right))
    assert separation(wider, (100, 20), (160, 180), "S", "G") is None  # and the planner finds that path
    assert plan_route(wider, [(100, 20), (160, 180)]).length > 0


def test_no_path_the_search_cannot_prove_says_what_was_searched():
    """A floor 40 u wide and a turning radius of 30: no U-turn fits, but the
    regions are one, so the planner cannot prove it and says so."""
    scene = Scene("narrow", (0, 0, 40, 200), 5.0, 30.0)
    msg = _message(scene, [(20, 20), (20, 180), (20, 20)], ["A", "B", "C"])
    assert msg.startswith("no path found through A B C: every leg can be driven alone")
    assert "turns of radius >= 30" in msg and "24 per waypoint" in msg and msg.endswith("one may still exist")
    assert "no collision-free path" not in msg


def test_the_cli_prints_it_in_one_line_with_exit_3(tmp_path, capsys):
    from arcpath.cli import main

    scene = tmp_path / "wall.toml"
    scene.write_text(
        'name = "wall"\nbounds = [0.0, 0.0, 100.0, 100.0]\nclearance = 10.0\nmin_turn_radius = 10.0\n'
        "[points]\nP = [10.0, 50.0]\nQ = [90.0, 50.0]\n"
        '[[obstacles]]\nname = "wall"\npolygon = [[40, 0], [60, 0], [60, 100], [40, 100]]\n'
    )
    code = main(["plan", "--scene", str(scene), "--route", "P", "Q"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == EXIT_NO_PATH and len(err) == 1
    assert err[0] == (
        "arcpath plan: no collision-free path from P to Q: no gap between them is as wide as 2 x clearance = 20 u"
    )


def test_the_ant_colony_names_the_leg_too():
    from arcpath.planner.plan import Planner

    scene = Scene("wall", (0, 0, 100, 100), 10.0, 10.0, obstacles=(WALL,))
    with pytest.raises(NoPathError) as err:
        Planner(scene).plan([(10, 50), (20, 80), (90, 50)], method="aco")
    assert str(err.value) == (
        "no collision-free path from 20,80 to 90,50 (leg 2 of 2): "
        "no gap between them is as wide as 2 x clearance = 20 u"
    )


def _edge_gap_scene(gap: float, quarter_turns: int) -> tuple[Scene, list[tuple[float, float]]]:
    """A 200 x 200 floor (clearance 10, radius 10) crossed by a wall from one edge
    to ``gap`` u short of the opposite edge, turned by ``quarter_turns`` x 90
    degrees about the floor's centre, with S and G on either side of the wall."""

    def turn(p):
        x, y = p[0] - 100.0, p[1] - 100.0
        for _ in range(quarter_turns % 4):
            x, y = -y, x
        return (x + 100.0, y + 100.0)

    top = 200.0 - gap
    wall = PolygonObstacle("wall", tuple(turn(p) for p in ((95.0, 0.0), (105.0, 0.0), (105.0, top), (95.0, top))))
    scene = Scene("edge gap", (0.0, 0.0, 200.0, 200.0), 10.0, 10.0, obstacles=(wall,))
    return scene, [turn((40.0, 100.0)), turn((160.0, 100.0))]


@pytest.mark.parametrize("quarter_turns", range(4))
def test_a_gap_beside_the_floors_edge_needs_only_the_clearance(quarter_turns):
    """The robot's centre may reach the floor's edge, so a gap between a wall and
    the edge needs the clearance d, not 2 d: 9.999 u at d = 10 is closed and the
    message says why (it said 'no gap as wide as 2 x clearance = 20 u'); 10.001 u
    is open and plans, over the wall, inside the floor. At every edge."""
    closed, points = _edge_gap_scene(9.999, quarter_turns)
    msg = _message(closed, points, ["S", "G"])
    assert msg == (
        "no collision-free path from S to G: no gap between them is wide enough: beside the floor's edge "
        "none is as wide as the clearance = 10 u, elsewhere none as wide as 2 x clearance = 20 u"
    )
    open_, points = _edge_gap_scene(10.001, quarter_turns)
    path = plan_route(open_, points)
    xs = [p for seg in path.segments for p in (seg.start, seg.end)]
    assert all(-1e-6 <= c <= 200.0 + 1e-6 for p in xs for c in p)
    assert path.length > 120.0  # around the wall's end, not through it


def test_which_gaps_the_message_names():
    """A wall that touches the edge leaves no gap there: the message is the one
    for gaps between obstacles. Any positive gap beside the edge narrower than d
    names both widths; from d on the points are joined."""
    for gap, expected in (
        (0.0, "no gap between them is as wide as 2 x clearance = 20 u"),
        (3.0, "no gap between them is wide enough: beside the floor's edge"),
        (9.999, "no gap between them is wide enough: beside the floor's edge"),
    ):
        scene, (s, g) = _edge_gap_scene(gap, 0)
        why = separation(scene, s, g, "S", "G")
        assert why is not None and why.startswith(expected), (gap, why)
    for gap in (10.0, 10.001, 15.0):
        scene, (s, g) = _edge_gap_scene(gap, 0)
        assert separation(scene, s, g, "S", "G") is None, gap
