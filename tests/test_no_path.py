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
