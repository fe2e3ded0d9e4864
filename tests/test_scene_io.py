"""Scene files: loading the seed scene, round trips, and one error per bad input."""

from __future__ import annotations

import math

import pytest

from arcpath.planner import scene_io
from arcpath.planner.errors import EXIT_INPUT, RouteError, SceneError
from arcpath.planner.robot import RobotParams
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene, signed_area
from arcpath.planner.scene_io import (
    check_robot_fits,
    check_route_point,
    load_scene,
    parse_scene,
    resolve_point,
    scene_from_dict,
    scene_to_toml,
)
from arcpath.planner.speed import SpeedLaw
from arcpath.planner.tolerances import CLEARANCE_TOL

from .common import SEED_SCENE, seed_scene

SRC = "scenes/bad.toml"

HEAD = """\
bounds = [0, 0, 100, 100]
clearance = 1
min_turn_radius = 1
"""
POINTS = """\
[points]
P = [5, 5]
Q = [95, 95]
"""
SQUARE = """\
[[obstacles]]
polygon = [[40, 40], [60, 40], [60, 60], [40, 60]]
"""
DISC = """\
[[obstacles]]
circle = { center = [20, 80], radius = 5 }
"""
GOOD = HEAD + POINTS + SQUARE + DISC


def poly(vertices: str, extra: str = "") -> str:
    return HEAD + POINTS + f"[[obstacles]]\n{extra}polygon = {vertices}\n"


# --------------------------------------------------------------------------
# The seed scene
# --------------------------------------------------------------------------


def test_seed_scene_loads():
    scene = seed_scene()
    assert scene.name == "cumcm2012-d"
    assert scene.bounds == (0.0, 0.0, 800.0, 800.0)
    assert scene.clearance == 10.0 and scene.min_turn_radius == 10.0
    assert scene.speed == SpeedLaw(5.0, 10.0, 0.1)
    assert scene.points == (("O", (0.0, 0.0)), ("A", (300.0, 300.0)), ("B", (100.0, 700.0)), ("C", (700.0, 640.0)))
    assert len(scene.obstacles) == 12
    assert [ob.name for ob in scene.obstacles][:3] == ["square 1", "circle 2", "parallelogram 3"]
    circle = scene.obstacle("circle 2")
    assert isinstance(circle, CircleObstacle)
    assert circle.center == (550.0, 450.0) and circle.radius == 70.0
    polys = [ob for ob in scene.obstacles if isinstance(ob, PolygonObstacle)]
    assert len(polys) == 11
    assert all(signed_area(ob.vertices) > 0 for ob in polys)
    assert scene.obstacle("triangle 4").vertices == ((280.0, 100.0), (410.0, 100.0), (345.0, 210.0))
    assert signed_area(scene.obstacle("square 1").vertices) == pytest.approx(40000.0)


def test_load_scene_accepts_pathlike_and_str():
    assert load_scene(SEED_SCENE) == load_scene(str(SEED_SCENE))


def test_defaults_name_speed_obstacle_names(tmp_path):
    path = tmp_path / "my-floor.toml"
    path.write_text(GOOD)
    scene = load_scene(path)
    assert scene.name == "my-floor"
    assert scene.speed == SpeedLaw(5.0, 10.0, 0.1)
    assert [ob.name for ob in scene.obstacles] == ["obstacle 1", "obstacle 2"]
    assert parse_scene(GOOD).name == "scene"


def test_partial_speed_table_keeps_other_defaults():
    scene = parse_scene(GOOD.replace("[points]", "[speed]\nstraight = 3\n\n[points]"))
    assert scene.speed == SpeedLaw(3.0, 10.0, 0.1)


def test_clockwise_polygon_stored_ccw_and_collinear_vertices_kept():
    scene = parse_scene(poly("[[40, 40], [40, 60], [50, 60], [60, 60], [60, 40]]"))
    verts = scene.obstacles[0].vertices
    assert verts == ((60.0, 40.0), (60.0, 60.0), (50.0, 60.0), (40.0, 60.0), (40.0, 40.0))
    assert signed_area(verts) == pytest.approx(400.0)


def test_nonconvex_polygon_and_overlapping_obstacles_allowed():
    text = poly("[[30, 30], [70, 30], [70, 70], [50, 40], [30, 70]]") + DISC.replace("[20, 80]", "[50, 35]")
    scene = parse_scene(text)
    assert len(scene.obstacles) == 2
    assert signed_area(scene.obstacles[0].vertices) == pytest.approx(1600.0 - 600.0)  # square minus the notch


def test_obstacle_touching_bounds_allowed():
    scene = parse_scene(poly("[[80, 0], [100, 0], [100, 20], [80, 20]]"))
    assert scene.obstacles[0].bbox == (80.0, 0.0, 100.0, 20.0)


def test_scene_from_dict_direct():
    data = {
        "bounds": [0, 0, 10, 10],
        "clearance": 0,
        "min_turn_radius": 0,
        "points": {"X": [1, 1]},
        "obstacles": [{"circle": {"center": [5, 5], "radius": 2}}],
    }
    scene = scene_from_dict(data, "gen")
    assert scene.name == "gen"
    assert scene.obstacles == (CircleObstacle("obstacle 1", (5.0, 5.0), 2.0),)
    with pytest.raises(SceneError, match=r"^gen: clearance: must be >= 0, got -1$"):
        scene_from_dict({**data, "clearance": -1}, "gen")


def test_large_polygon_loads():
    n = 10_000
    verts = [(50 + 40 * math.cos(2 * math.pi * k / n), 50 + 40 * math.sin(2 * math.pi * k / n)) for k in range(n)]
    text = poly("[" + ", ".join(f"[{x!r}, {y!r}]" for x, y in verts) + "]").replace("P = [5, 5]", "P = [1, 1]")
    scene = parse_scene(text)
    assert len(scene.obstacles[0].vertices) == n


# --------------------------------------------------------------------------
# Round trip
# --------------------------------------------------------------------------


def test_round_trip_seed():
    scene = seed_scene()
    text = scene_to_toml(scene)
    assert parse_scene(text, "roundtrip.toml") == scene
    assert scene_to_toml(parse_scene(text)) == text


def test_round_trip_awkward_values():
    scene = Scene(
        name='odd "name" \\ here',
        bounds=(-0.1, 0.1 + 0.2, 1e6 / 3, 1234.5678901234567),
        clearance=0.0,
        min_turn_radius=2.5e-3,
        speed=SpeedLaw(1.0 / 3.0, -2.0, 1e-5),
        points=(("start point", (1.0, 100.0)), ("é", (2.0, 200.0))),
        obstacles=(
            CircleObstacle('c "1"', (100.0 / 7.0, 500.0), 3.0 / 7.0),
            PolygonObstacle("tri", ((50.0, 600.0), (60.0, 600.0), (55.0, 610.0 + 1e-9))),
        ),
    )
    back = parse_scene(scene_to_toml(scene))
    assert back == scene
    assert back.bounds[1] == 0.1 + 0.2


def test_a_floor_without_obstacles_loads():
    # TOML cannot write an empty array of tables as [[obstacles]]: no table means no obstacles.
    scene = parse_scene(HEAD + POINTS, "empty.toml")
    assert scene.obstacles == ()
    assert parse_scene(HEAD + "obstacles = []\n" + POINTS, "empty.toml") == scene


def test_robot_table_is_read_and_round_trips():
    text = GOOD.replace(
        "[points]",
        "[robot]\nradius = 0.5\ntrack_width = 3\nwheel_max_speed = 6.5\nwheel_max_accel = 12\nmass = 4\n[points]",
    )
    scene = parse_scene(text, "robot.toml")
    r = scene.robot
    assert (r.radius, r.track_width, r.wheel_max_speed, r.wheel_max_accel, r.mass) == (0.5, 3.0, 6.5, 12.0, 4.0)
    assert r.moment == pytest.approx(0.5 * 4.0 * 0.5**2)
    assert (r.drive_force, r.friction) == (RobotParams().drive_force, RobotParams().friction)  # defaults
    assert parse_scene(scene_to_toml(scene), "robot.toml") == scene
    assert parse_scene(GOOD, "good.toml").robot == RobotParams()


def test_a_clearance_not_above_the_robot_radius_is_refused_for_simulation_only():
    text = GOOD.replace("[points]", "[robot]\nradius = 1\n[points]")  # GOOD's clearance is 1
    scene = parse_scene(text, "tight.toml")  # planning may treat the robot as a point
    with pytest.raises(SceneError) as err:
        check_robot_fits(scene, "tight.toml")
    assert str(err.value) == (
        "tight.toml: clearance: 1 is not above robot.radius 1: the robot's footprint would reach the obstacles "
        "(raise clearance or lower robot.radius to simulate)"
    )
    assert err.value.exit_code == 2
    check_robot_fits(scene, "tight.toml", RobotParams(radius=0.99))  # a smaller robot fits


def test_meters_per_unit_is_read_defaults_to_one_and_round_trips():
    assert parse_scene(GOOD, "good.toml").meters_per_unit == 1.0
    scene = parse_scene("meters_per_unit = 0.05\n" + GOOD, "mpu.toml")
    assert scene.meters_per_unit == 0.05
    assert parse_scene(scene_to_toml(scene), "mpu.toml") == scene
    assert "meters_per_unit" not in scene_to_toml(parse_scene(GOOD, "good.toml"))
    for bad, words in (("0", "must be > 0, got 0"), ("-1", "must be > 0"), ('"m"', "expected a number")):
        with pytest.raises(SceneError, match=f"meters_per_unit: {words}"):
            parse_scene(f"meters_per_unit = {bad}\n" + GOOD, "mpu.toml")


def test_round_trip_empty_scene():
    scene = Scene(name="empty", bounds=(0, 0, 1, 1), clearance=0.5, min_turn_radius=0.0)
    back = parse_scene(scene_to_toml(scene))
    assert back == scene
    assert back.points == () and back.obstacles == ()


# --------------------------------------------------------------------------
# Bad inputs: one case each; the message names the file, the field, the value
# --------------------------------------------------------------------------

BIG_POLY = "[" + ", ".join(["[1, 1]"] * 10_001) + "]"

BAD = [
    # (id, text, field, value)
    ("toml syntax", GOOD.replace("clearance = 1", "clearance = 1,"), "line 2", "clearance = 1,"),
    ("toml unclosed array at end", HEAD + "x = [1,\n2", "line 5", "2"),
    ("toml nested too deep", "a = " + "[" * 5000, "invalid TOML", "nested"),
    ("missing bounds", GOOD.replace("bounds = [0, 0, 100, 100]\n", ""), "bounds", "missing required field"),
    ("missing clearance", GOOD.replace("clearance = 1\n", ""), "clearance", "missing required field"),
    ("missing min_turn_radius", GOOD.replace("min_turn_radius = 1\n", ""), "min_turn_radius", "missing"),
    ("missing points", HEAD + SQUARE, "points", "missing required field"),
    ("robot not a table", HEAD + "robot = 2\n" + POINTS + SQUARE, "robot", "got 2"),
    ("unknown robot key", GOOD.replace("[points]", "[robot]\nwheels = 4\n[points]"), "robot.wheels", "'wheels'"),
    ("robot radius zero", GOOD.replace("[points]", "[robot]\nradius = 0\n[points]"), "robot.radius", "got 0"),
    ("robot radius string", GOOD.replace("[points]", '[robot]\nradius = "big"\n[points]'), "robot.radius", "'big'"),
    ("robot track nan", GOOD.replace("[points]", "[robot]\ntrack_width = nan\n[points]"), "robot.track_width", "nan"),
    (
        "robot wheel speed negative",
        GOOD.replace("[points]", "[robot]\nwheel_max_speed = -7.5\n[points]"),
        "robot.wheel_max_speed",
        "got -7.5",
    ),
    (
        "robot wheel accel inf",
        GOOD.replace("[points]", "[robot]\nwheel_max_accel = inf\n[points]"),
        "robot.wheel_max_accel",
        "inf",
    ),
    (
        "robot wheel accel bool",
        GOOD.replace("[points]", "[robot]\nwheel_max_accel = true\n[points]"),
        "robot.wheel_max_accel",
        "booleans",
    ),
    (
        "robot elasticity above 1",
        GOOD.replace("[points]", "[robot]\nelasticity = 1.5\n[points]"),
        "robot.elasticity",
        "got 1.5",
    ),
    (
        "robot friction negative",
        GOOD.replace("[points]", "[robot]\nfriction = -1\n[points]"),
        "robot.friction",
        "got -1",
    ),
    ("robot mass huge", GOOD.replace("[points]", "[robot]\nmass = 1e300\n[points]"), "robot.mass", "1e+300"),
    ("vertex string", poly('[[40, 40], "a", [60, 60]]'), "obstacles[1].polygon[2]", "got 'a'"),
    ("vertex three numbers", poly("[[40, 40], [60, 40, 1], [60, 60]]"), "obstacles[1].polygon[2]", "[60, 40, 1]"),
    ("vertex boolean", poly("[[40, 40], [60, true], [60, 60]]"), "obstacles[1].polygon[2]", "[60, true]"),
    ("clearance boolean", GOOD.replace("clearance = 1", "clearance = true"), "clearance", "got true"),
    ("clearance string", GOOD.replace("clearance = 1", 'clearance = "10"'), "clearance", "got '10'"),
    ("point boolean", GOOD.replace("P = [5, 5]", "P = [false, 5]"), "points.P", "[false, 5]"),
    ("point date", GOOD.replace("P = [5, 5]", "P = 1979-05-27"), "points.P", "1979-05-27"),
    ("bounds short", GOOD.replace("[0, 0, 100, 100]", "[0, 0, 100]"), "bounds", "[0, 0, 100]"),
    ("two vertices", poly("[[40, 40], [60, 40]]"), "obstacles[1].polygon", "got 2"),
    ("two distinct vertices", poly("[[40, 40], [60, 40], [40, 40], [60, 40]]"), "obstacles[1].polygon", "got 2"),
    ("zero area", poly("[[10, 10], [20, 20], [30, 30]]"), "obstacles[1].polygon", "zero area"),
    ("crossing edges", poly("[[40, 40], [60, 60], [60, 40], [40, 60]]"), "obstacles[1].polygon", "(50, 50)"),
    (
        "vertex on an edge",
        poly("[[40, 40], [60, 40], [60, 60], [50, 40], [40, 60]]"),
        "obstacles[1].polygon",
        "(50, 40)",
    ),
    (
        "duplicate consecutive vertex",
        poly("[[40, 40], [60, 40], [60, 40], [60, 60]]"),
        "obstacles[1].polygon[3]",
        "(60, 40)",
    ),
    (
        "repeated closing vertex",
        poly("[[40, 40], [60, 40], [60, 60], [40, 40]]"),
        "obstacles[1].polygon[4]",
        "(40, 40)",
    ),
    ("nan clearance", GOOD.replace("clearance = 1", "clearance = nan"), "clearance", "nan"),
    ("inf bounds", GOOD.replace("[0, 0, 100, 100]", "[0, 0, inf, 100]"), "bounds", "inf"),
    ("nan vertex", poly("[[40, 40], [60, nan], [60, 60]]"), "obstacles[1].polygon[2]", "nan"),
    ("inf radius", HEAD + POINTS + DISC.replace("radius = 5", "radius = inf"), "obstacles[1].circle.radius", "inf"),
    ("nan speed", GOOD.replace("[points]", "[speed]\nturn_a = -nan\n[points]"), "speed.turn_a", "nan"),
    ("radius zero", HEAD + POINTS + DISC.replace("radius = 5", "radius = 0"), "obstacles[1].circle.radius", "got 0"),
    (
        "radius negative",
        HEAD + POINTS + DISC.replace("radius = 5", "radius = -5"),
        "obstacles[1].circle.radius",
        "got -5",
    ),
    ("circle center", HEAD + POINTS + DISC.replace("[20, 80]", "[20]"), "obstacles[1].circle.center", "[20]"),
    (
        "circle missing radius",
        HEAD + POINTS + DISC.replace(", radius = 5", ""),
        "obstacles[1].circle.radius",
        "missing",
    ),
    (
        "circle unknown key",
        HEAD + POINTS + DISC.replace("radius = 5", "radius = 5, r = 1"),
        "obstacles[1].circle.r",
        "'r'",
    ),
    ("clearance negative", GOOD.replace("clearance = 1", "clearance = -1"), "clearance", "got -1"),
    (
        "min_turn_radius negative",
        GOOD.replace("min_turn_radius = 1", "min_turn_radius = -2.5"),
        "min_turn_radius",
        "got -2.5",
    ),
    ("xmin >= xmax", GOOD.replace("[0, 0, 100, 100]", "[100, 0, 100, 200]"), "bounds", "xmin 100"),
    ("ymin >= ymax", GOOD.replace("[0, 0, 100, 100]", "[0, 300, 100, 100]"), "bounds", "ymin 300"),
    ("polygon outside bounds", poly("[[90, 40], [110, 40], [110, 60], [90, 60]]"), "obstacles[1].polygon", "110"),
    ("circle outside bounds", HEAD + POINTS + DISC.replace("[20, 80]", "[3, 80]"), "obstacles[1].circle", "-2"),
    ("unknown top-level key", "bonds = 3\n" + GOOD, "bonds", "'bonds'"),
    (
        "unknown obstacle key",
        poly("[[40, 40], [60, 40], [60, 60]]", 'colour = "red"\n'),
        "obstacles[1].colour",
        "'colour'",
    ),
    ("unknown speed key", GOOD.replace("[points]", "[speed]\nturbo = 9\n[points]"), "speed.turbo", "'turbo'"),
    (
        "both polygon and circle",
        poly("[[40, 40], [60, 40], [60, 60]]", "circle = { center = [5, 5], radius = 1 }\n"),
        "obstacles[1]",
        "both",
    ),
    ("neither polygon nor circle", HEAD + POINTS + '[[obstacles]]\nname = "ghost"\n', "obstacles[1]", "'ghost'"),
    ("obstacle not a table", HEAD + "obstacles = [3]\n" + POINTS, "obstacles[1]", "got 3"),
    ("obstacles not an array", HEAD + "obstacles = 3\n" + POINTS, "obstacles", "got 3"),
    ("points not a table", HEAD + "points = [1, 2]\n" + SQUARE, "points", "[1, 2]"),
    ("speed not a table", HEAD + "speed = 5\n" + POINTS + SQUARE, "speed", "got 5"),
    ("speed straight zero", GOOD.replace("[points]", "[speed]\nstraight = 0\n[points]"), "speed.straight", "got 0"),
    ("obstacle name not a string", poly("[[40, 40], [60, 40], [60, 60]]", "name = 7\n"), "obstacles[1].name", "got 7"),
    ("scene name empty", 'name = ""\n' + GOOD, "name", "''"),
    (
        "duplicate obstacle names",
        GOOD.replace(SQUARE, SQUARE.replace("[[obstacles]]", '[[obstacles]]\nname = "w"')).replace(
            DISC, DISC.replace("[[obstacles]]", '[[obstacles]]\nname = "w"')
        ),
        "obstacles[2].name",
        "'w'",
    ),
    (
        "name clashes with default",
        GOOD.replace(DISC, DISC.replace("[[obstacles]]", '[[obstacles]]\nname = "obstacle 1"')),
        "obstacles[2].name",
        "'obstacle 1'",
    ),
    ("duplicate point names", GOOD.replace("Q = [95, 95]", "P = [95, 95]"), "line 6", "P = [95, 95]"),
    ("point name with comma", GOOD.replace("Q = [95, 95]", '"1,2" = [95, 95]'), 'points."1,2"', "'1,2'"),
    (
        "point inside obstacle",
        GOOD.replace("P = [5, 5]", "P = [50, 45]"),
        "points.P",
        "route point 'P' (50, 45) is inside obstacle 'obstacle 1'",
    ),
    (
        "point too close",
        GOOD.replace("P = [5, 5]", "P = [39.5, 50]"),
        "points.P",
        "(39.5, 50) is 0.5 from obstacle 'obstacle 1', closer than the clearance 1",
    ),
    (
        "point too close to circle",
        GOOD.replace("P = [5, 5]", "P = [20, 85.25]"),
        "points.P",
        "is 0.25 from obstacle 'obstacle 2'",
    ),
    ("point outside bounds", GOOD.replace("P = [5, 5]", "P = [-1, 5]"), "points.P", "(-1, 5) is outside the bounds"),
    ("polygon too many vertices", poly(BIG_POLY), "obstacles[1].polygon", "10001"),
]


@pytest.mark.parametrize("text, field, value", [c[1:] for c in BAD], ids=[c[0] for c in BAD])
def test_bad_input_message(text, field, value):
    with pytest.raises(SceneError) as info:
        parse_scene(text, SRC)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(SRC + ": ")
    assert field in msg
    assert value in msg
    assert info.value.source == SRC
    assert info.value.exit_code == EXIT_INPUT


def test_bad_input_fields_exact():
    cases = {
        poly('[[40, 40], "a", [60, 60]]'): "scenes/bad.toml: obstacles[1].polygon[2]: expected [x, y] numbers, got 'a'",
        HEAD
        + POINTS
        + DISC.replace("radius = 5", "radius = -5"): "scenes/bad.toml: obstacles[1].circle.radius: must be > 0, got -5",
        GOOD.replace(
            "P = [5, 5]", "P = [39.5, 50]"
        ): "scenes/bad.toml: points.P: route point 'P' (39.5, 50) is 0.5 from obstacle 'obstacle 1', "
        "closer than the clearance 1",
    }
    for text, expected in cases.items():
        with pytest.raises(SceneError) as info:
            parse_scene(text, SRC)
        assert str(info.value) == expected


def test_crossing_message_names_the_edges():
    with pytest.raises(SceneError) as info:
        parse_scene(poly("[[40, 40], [60, 60], [60, 40], [40, 60]]"), SRC)
    assert info.value.field == "obstacles[1].polygon"
    assert "at (50, 50), on edges 1-2, 3-4" in str(info.value)


CROSSED = "[[obstacles]]\npolygon = [[40, 40], [60, 60], [60, 40], [40, 60]]\n"
FLAT = "[[obstacles]]\npolygon = [[10, 10], [20, 20], [30, 30]]\n"
OUTSIDE = "[[obstacles]]\ncircle = { center = [99, 50], radius = 5 }\n"
THIN = "[[obstacles]]\npolygon = [[10, 10], [30, 10], [20, 10.0000000001]]\n"  # valid, area 1e-9
NAMED = '[[obstacles]]\nname = "x"\ncircle = { center = [20, 20], radius = 2 }\n'


@pytest.mark.parametrize(
    ("obstacles", "field", "words"),
    [
        (CROSSED + OUTSIDE, "obstacles[1].polygon", "crosses or touches itself"),
        (OUTSIDE + CROSSED, "obstacles[1].circle", "not inside the bounds"),
        (SQUARE + FLAT + CROSSED, "obstacles[2].polygon", "zero area"),
        (SQUARE + THIN + OUTSIDE, "obstacles[2].polygon", "zero area"),
        (SQUARE + CROSSED + NAMED + NAMED, "obstacles[2].polygon", "crosses"),
        (SQUARE + NAMED + NAMED + CROSSED, "obstacles[3].name", "duplicate obstacle name"),
        (DISC + CROSSED.replace("[40, 60]]", '"a"]'), "obstacles[2].polygon[4]", "expected [x, y]"),
    ],
)
def test_first_bad_obstacle_in_file_order_is_reported(obstacles, field, words):
    """Polygons' shapes are checked in one bulk pass; the first error in the file still wins."""
    with pytest.raises(SceneError) as info:
        parse_scene(HEAD + POINTS + obstacles, SRC)
    assert info.value.field == field
    assert words in str(info.value)


def test_many_good_polygons_pass_the_bulk_shape_check():
    squares = "".join(
        f"[[obstacles]]\npolygon = [[{x}, {y}], [{x + 2}, {y}], [{x + 2}, {y + 2}], [{x}, {y + 2}]]\n"
        for x in range(20, 80, 5)
        for y in range(20, 80, 5)
    )
    scene = parse_scene(HEAD + POINTS + squares, SRC)
    assert len(scene.obstacles) == 144
    assert all(signed_area(ob.vertices) == pytest.approx(4.0) for ob in scene.obstacles)


def test_missing_file(tmp_path):
    path = tmp_path / "scenes" / "x.toml"
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(info.value) == f"{path}: file not found"
    with pytest.raises(SceneError, match=r"^scenes/nope\.toml: file not found$"):
        load_scene("scenes/nope.toml")


def test_directory_and_non_utf8(tmp_path):
    with pytest.raises(SceneError, match="is a directory"):
        load_scene(tmp_path)
    path = tmp_path / "latin1.toml"
    path.write_bytes(GOOD.encode() + b"# caf\xe9\n")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(info.value).startswith(f"{path}: not UTF-8 text (bad byte at offset {len(GOOD) + 5})")


def test_toml_error_from_file_names_file_and_line(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text(GOOD.replace("Q = [95, 95]", "Q = [95 95]"))
    with pytest.raises(SceneError) as info:
        load_scene(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: invalid TOML: ")
    assert "line 6" in msg and "'Q = [95 95]'" in msg


def test_total_vertex_limit(monkeypatch):
    monkeypatch.setattr(scene_io, "MAX_TOTAL_VERTICES", 6)
    text = GOOD.replace(DISC, SQUARE.replace("40, 60]]", "40, 60], [40, 50]]"))
    with pytest.raises(SceneError) as info:
        parse_scene(text, SRC)
    assert info.value.field == "obstacles[2].polygon"
    assert "5" in str(info.value) and "limit of 6" in str(info.value)
    monkeypatch.setattr(scene_io, "MAX_TOTAL_VERTICES", 9)
    assert len(parse_scene(text).obstacles) == 2


def test_obstacle_point_and_size_limits(monkeypatch):
    monkeypatch.setattr(scene_io, "MAX_OBSTACLES", 1)
    with pytest.raises(SceneError, match=r"^scenes/bad\.toml: obstacles: too many obstacles: 2 \(limit 1\)$"):
        parse_scene(GOOD, SRC)
    monkeypatch.setattr(scene_io, "MAX_POINTS", 1)
    with pytest.raises(SceneError, match=r"^scenes/bad\.toml: points: too many points: 2 \(limit 1\)$"):
        parse_scene(GOOD, SRC)
    monkeypatch.setattr(scene_io, "MAX_SCENE_CHARS", 50)
    with pytest.raises(SceneError, match=rf"^scenes/bad\.toml: too large: {len(GOOD)} characters \(limit 50\)$"):
        parse_scene(GOOD, SRC)


def test_limits_are_the_documented_sizes():
    assert scene_io.MAX_POLYGON_VERTICES == 10_000
    assert scene_io.MAX_TOTAL_VERTICES == 100_000
    assert scene_io.MAX_OBSTACLES == 10_000


# --------------------------------------------------------------------------
# resolve_point
# --------------------------------------------------------------------------


def test_resolve_point_names_and_coordinates():
    scene = seed_scene()
    assert resolve_point(scene, "A") == ("A", (300.0, 300.0))
    assert resolve_point(scene, "C") == ("C", (700.0, 640.0))
    assert resolve_point(scene, "12.5,40") == ("12.5,40", (12.5, 40.0))
    assert resolve_point(scene, " 1e2 , -3.25 ") == (" 1e2 , -3.25 ", (100.0, -3.25))


@pytest.mark.parametrize(
    "token, message",
    [
        ("Z", "unknown point 'Z' (known: O, A, B, C)"),
        ("a", "unknown point 'a' (known: O, A, B, C)"),
        ("1,2,3", "malformed point '1,2,3'"),
        ("x,2", "malformed point 'x,2'"),
        ("1,", "malformed point '1,'"),
        ("1_0,2", "malformed point '1_0,2'"),
        ("nan,2", "point 'nan,2' has non-finite coordinates"),
        ("1,inf", "point '1,inf' has non-finite coordinates"),
        ("1e400,0", "point '1e400,0' has non-finite coordinates"),
    ],
)
def test_resolve_point_errors(token, message):
    with pytest.raises(RouteError) as info:
        resolve_point(seed_scene(), token)
    assert message in str(info.value)
    assert info.value.exit_code == EXIT_INPUT


# --------------------------------------------------------------------------
# check_route_point
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "ok, close, obstacle",
    [
        ((290.0, 500.0), (290.01, 500.0), "square 1"),  # left edge of square 1 at x = 300
        ((550.0, 370.0), (550.0, 370.01), "circle 2"),  # circle 2: centre (550, 450), radius 70
        ((400.0, 230.0), (400.0, 230.01), "parallelogram 3"),  # bottom edge y = 240
    ],
)
def test_check_route_point_at_clearance(ok, close, obstacle):
    scene = seed_scene()
    check_route_point(scene, "P", ok)
    with pytest.raises(RouteError) as info:
        check_route_point(scene, "P", close)
    msg = str(info.value)
    assert f"route point 'P' ({close[0]:g}, {close[1]:g}) is 9.99 from obstacle '{obstacle}'" in msg
    assert msg.endswith("closer than the clearance 10")


def test_check_route_point_tolerance():
    scene = seed_scene()
    check_route_point(scene, "P", (290.0 + 0.5 * CLEARANCE_TOL, 500.0))
    with pytest.raises(RouteError):
        check_route_point(scene, "P", (290.0 + 2 * CLEARANCE_TOL, 500.0))


def test_check_route_point_circle_is_exact_not_polygonised():
    # On the diagonal a polygonised circle would be off by up to ~radius*(1-cos(pi/n)).
    scene = seed_scene()
    c, r = (550.0, 450.0), 70.0
    a = math.radians(-100.0)
    far = (c[0] + (r + 10.0 + 1e-7) * math.cos(a), c[1] + (r + 10.0 + 1e-7) * math.sin(a))
    check_route_point(scene, "P", far)
    near = (c[0] + (r + 9.999) * math.cos(a), c[1] + (r + 9.999) * math.sin(a))
    with pytest.raises(RouteError, match="is 9.999 from obstacle 'circle 2'"):
        check_route_point(scene, "P", near)


def test_check_route_point_inside_outside_and_nearest():
    scene = seed_scene()
    with pytest.raises(RouteError, match=r"^route point 'X' \(400, 500\) is inside obstacle 'square 1', 100 from"):
        check_route_point(scene, "X", (400.0, 500.0))
    # square 1 and circle 2 overlap; (495, 450) is inside both: the deeper one is named
    with pytest.raises(RouteError, match=r"inside obstacle 'circle 2', 15 from its boundary"):
        check_route_point(scene, "X", (495.0, 450.0))
    with pytest.raises(RouteError, match=r"^route point 'X' \(800\.5, 10\) is outside the bounds \(0, 0, 800, 800\)$"):
        check_route_point(scene, "X", (800.5, 10.0))
    with pytest.raises(RouteError, match="non-finite"):
        check_route_point(scene, "X", (math.nan, 10.0))
    for name, p in scene.points:  # the boundary counts as inside the floor
        check_route_point(scene, name, p)
    check_route_point(scene, "corner", (800.0, 800.0))


def test_check_route_point_zero_clearance_allows_touching():
    scene = seed_scene().with_changes(clearance=0.0)
    check_route_point(scene, "P", (300.0, 500.0))  # on square 1's edge
    check_route_point(scene, "P", (550.0, 380.0))  # on circle 2
    with pytest.raises(RouteError, match="inside obstacle 'square 1'"):
        check_route_point(scene, "P", (300.5, 500.0))
