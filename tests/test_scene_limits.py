"""Scene-loader checks that the mutation run found untested: each one, just past its limit."""

from __future__ import annotations

import pytest

from arcpath.planner.errors import EXIT_INPUT, RouteError, SceneError
from arcpath.planner.scene import Scene
from arcpath.planner.scene_io import check_route_point, scene_from_dict
from arcpath.planner.tolerances import MAX_COORDINATE

SRC = "scenes/limits.toml"


def _scene(**changes):
    data = {"bounds": [0.0, 0.0, 100.0, 100.0], "clearance": 1.0, "min_turn_radius": 1.0, "points": {"P": [5, 5]}}
    data.update(changes)
    return scene_from_dict(data, SRC)


def test_the_limits_are_inclusive_where_they_say_so():
    assert _scene(min_turn_radius=0.0).min_turn_radius == 0.0
    assert _scene(bounds=[-MAX_COORDINATE, 0.0, MAX_COORDINATE, 100.0]).bounds[0] == -MAX_COORDINATE


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"min_turn_radius": -0.5}, "min_turn_radius: must be >= 0, got -0.5"),
        ({"min_turn_radius": -1e-6}, "min_turn_radius: must be >= 0, got -1e-06"),
        ({"bounds": [0.0, 0.0, 1.5 * MAX_COORDINATE, 100.0]}, "bounds: coordinates must be within"),
        ({"bounds": [0.0, -1.5 * MAX_COORDINATE, 100.0, 100.0]}, "bounds: coordinates must be within"),
    ],
)
def test_just_past_a_limit_is_one_line_naming_the_field(changes, message):
    with pytest.raises(SceneError) as info:
        _scene(**changes)
    assert str(info.value).startswith(f"{SRC}: {message}") and "\n" not in str(info.value)
    assert info.value.exit_code == EXIT_INPUT


@pytest.mark.parametrize("point", [(50.0, 100.5), (50.0, -0.5), (100.5, 50.0), (-0.5, 50.0)])
def test_a_route_point_off_the_floor_on_either_axis_is_refused(point):
    scene = Scene("limits", (0.0, 0.0, 100.0, 100.0), 1.0, 1.0)
    check_route_point(scene, "ok", (50.0, 50.0))
    with pytest.raises(RouteError, match=r"is outside the bounds \(0, 0, 100, 100\)"):
        check_route_point(scene, "P", point)
