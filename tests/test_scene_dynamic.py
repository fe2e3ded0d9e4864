"""A floor that changes: the scene's sensor, movers and appearing obstacles.

Loading (defaults, round trip, one error per bad value), the closed-form walk
of a mover against hand values, and the planner's view of the floor (it never
sees movers or obstacles that appear later).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import arcpath
from arcpath.planner.errors import EXIT_INPUT, SceneError
from arcpath.planner.scene import AppearingObstacle, Mover, PolygonObstacle, SensorParams, mover_state
from arcpath.planner.scene_io import parse_scene, scene_to_toml

from .common import REPO, run_arcpath

SRC = "scenes/dyn.toml"
HEAD = """\
bounds = [0, 0, 800, 800]
clearance = 10
min_turn_radius = 10
[points]
A = [100, 400]
B = [700, 400]
"""
PALLET = """\
[[obstacles]]
name = "pallet"
polygon = [[380, 380], [420, 380], [420, 420], [380, 420]]
appears = 45.0
"""
SENSOR = """\
[sensor]
range = 30.0
beams = 180
rate = 5.0
noise = 0.25
seed = 7
"""
WALKER = """\
[[movers]]
name = "walker"
radius = 3.0
path = [[420, 40], [420, 260], [600, 260]]
speed = 1.2
depart = 2.0
repeat = "pingpong"
"""
FULL = HEAD + PALLET + SENSOR + WALKER


# --------------------------------------------------------------------------
# Loading and writing
# --------------------------------------------------------------------------


def test_the_fields_load_with_their_values_and_round_trip_exactly():
    scene = parse_scene(FULL, SRC)
    assert scene.obstacles == ()
    assert scene.appearing == (
        AppearingObstacle(PolygonObstacle("pallet", ((380, 380), (420, 380), (420, 420), (380, 420))), 45.0),
    )
    assert scene.sensor == SensorParams(range=30.0, beams=180, rate=5.0, noise=0.25, seed=7)
    assert scene.movers == (Mover("walker", 3.0, ((420, 40), (420, 260), (600, 260)), 1.2, 2.0, "pingpong"),)
    text = scene_to_toml(scene)
    assert parse_scene(text, SRC) == scene
    assert scene_to_toml(parse_scene(text, SRC)) == text


def test_defaults_when_the_optional_keys_are_left_out():
    scene = parse_scene(HEAD + "[sensor]\n[[movers]]\nradius = 1\npath = [[10, 10], [20, 10]]\nspeed = 1\n", SRC)
    assert scene.sensor == SensorParams(range=40.0, beams=360, rate=10.0, noise=0.0, seed=0)
    assert scene.movers[0].name == "mover 1"
    assert (scene.movers[0].depart, scene.movers[0].repeat) == (0.0, "once")
    assert scene.appearing == ()


def test_a_scene_without_the_fields_has_none_of_them_and_writes_none():
    scene = parse_scene(HEAD, SRC)
    assert (scene.sensor, scene.movers, scene.appearing) == (None, (), ())
    text = scene_to_toml(scene)
    assert "[sensor]" not in text and "movers" not in text and "appears" not in text


def test_known_and_appearing_obstacles_share_one_list_of_names_and_round_trip():
    text = HEAD + PALLET + '[[obstacles]]\nname = "rack"\ncircle = { center = [200, 200], radius = 20 }\n'
    scene = parse_scene(text, SRC)
    assert [ob.name for ob in scene.obstacles] == ["rack"]
    assert [a.name for a in scene.appearing] == ["pallet"]
    assert parse_scene(scene_to_toml(scene), SRC) == scene
    assert [ob.name for ob in scene.obstacles_at(44.999)] == ["rack"]
    assert [ob.name for ob in scene.obstacles_at(45.0)] == ["rack", "pallet"]
    dup = HEAD + PALLET + PALLET.replace("appears = 45.0", "")
    with pytest.raises(SceneError, match=r"obstacles\[2\]\.name: duplicate obstacle name 'pallet'"):
        parse_scene(dup, SRC)


def _walker(line: str, replace: str | None = None) -> str:
    """FULL with the walker's line starting ``replace`` swapped for ``line`` (or ``line`` added)."""
    if replace is None:
        return HEAD + WALKER + line + "\n"
    out = [line if ln.startswith(replace) else ln for ln in WALKER.splitlines()]
    return HEAD + "\n".join(out) + "\n"


def _sensor(line: str) -> str:
    return HEAD + "[sensor]\n" + line + "\n"


BAD = [
    ("sensor range negative", _sensor("range = -1.0"), "sensor.range", "must be > 0, got -1"),
    ("sensor range zero", _sensor("range = 0"), "sensor.range", "must be > 0, got 0"),
    ("sensor range inf", _sensor("range = inf"), "sensor.range", "must be finite"),
    ("sensor zero beams", _sensor("beams = 0"), "sensor.beams", "must be >= 1"),
    ("sensor float beams", _sensor("beams = 360.0"), "sensor.beams", "expected an integer, got 360"),
    ("sensor bool beams", _sensor("beams = true"), "sensor.beams", "booleans are not numbers"),
    ("sensor too many beams", _sensor("beams = 100001"), "sensor.beams", "<= 100000"),
    ("sensor rate zero", _sensor("rate = 0.0"), "sensor.rate", "must be > 0, got 0"),
    ("sensor noise negative", _sensor("noise = -0.1"), "sensor.noise", "must be >= 0, got -0.1"),
    ("sensor seed negative", _sensor("seed = -3"), "sensor.seed", "must be >= 0"),
    ("sensor unknown key", _sensor("fov = 90"), "sensor.fov", "unknown field 'fov'"),
    ("sensor not a table", HEAD.replace("[points]", "sensor = 3\n[points]"), "sensor", "expected a table"),
    ("mover radius zero", _walker("radius = 0", "radius"), "movers[1].radius", "must be > 0, got 0"),
    ("mover radius missing", _walker("", "radius"), "movers[1].radius", "missing required field"),
    ("mover speed negative", _walker("speed = -1.2", "speed"), "movers[1].speed", "must be > 0, got -1.2"),
    ("mover speed missing", _walker("", "speed"), "movers[1].speed", "missing required field"),
    ("mover depart negative", _walker("depart = -2", "depart"), "movers[1].depart", "must be >= 0, got -2"),
    ("mover unknown repeat", _walker('repeat = "bounce"', "repeat"), "movers[1].repeat", "got 'bounce'"),
    ("mover repeat not text", _walker("repeat = 2", "repeat"), "movers[1].repeat", "once, loop, pingpong"),
    ("mover one point", _walker("path = [[420, 40]]", "path"), "movers[1].path", "at least 2 [x, y] points, got 1"),
    ("mover no path", _walker("", "path"), "movers[1].path", "missing required field"),
    ("mover path not a list", _walker("path = 3", "path"), "movers[1].path", "got 3"),
    ("mover bad point", _walker('path = [[420, 40], ["a", 1]]', "path"), "movers[1].path[2]", "'a'"),
    ("mover repeated point", _walker("path = [[5, 5], [5, 5]]", "path"), "movers[1].path[2]", "repeats"),
    ("mover off the floor", _walker("path = [[420, 40], [900, 40]]", "path"), "movers[1].path[2]", "off the floor"),
    ("mover half off", _walker("path = [[1, 40], [90, 40]]", "path"), "movers[1].path[1]", "radius 3 at (1, 40)"),
    ("mover unknown key", _walker("colour = 1"), "movers[1].colour", "unknown field 'colour'"),
    ("mover bad name", _walker('name = ""', "name"), "movers[1].name", "must not be empty"),
    ("mover duplicate", HEAD + WALKER + WALKER, "movers[2].name", "duplicate mover name 'walker'"),
    ("movers not a list", HEAD.replace("[points]", "movers = 1\n[points]"), "movers", "expected an array"),
    ("appears negative", HEAD + PALLET.replace("45.0", "-1.0"), "obstacles[1].appears", "must be >= 0, got -1"),
    ("appears text", HEAD + PALLET.replace("45.0", '"soon"'), "obstacles[1].appears", "expected a number"),
    ("appears nan", HEAD + PALLET.replace("45.0", "nan"), "obstacles[1].appears", "must be finite"),
]


@pytest.mark.parametrize("text, field, value", [c[1:] for c in BAD], ids=[c[0] for c in BAD])
def test_bad_value_message(text, field, value):
    with pytest.raises(SceneError) as info:
        parse_scene(text, SRC)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{SRC}: {field}: "), msg
    assert value in msg, msg
    assert info.value.exit_code == EXIT_INPUT


def test_the_cli_refuses_a_bad_mover_with_exit_2_and_one_line(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(_walker("repeat = 'bounce'", "repeat"), encoding="utf-8")
    code, out, err = run_arcpath(["plan", "--scene", str(path), "--route", "A", "B"])
    assert code == EXIT_INPUT
    assert out == ""
    assert err.count("\n") == 1 and "movers[1].repeat" in err, err


def test_the_dataclasses_check_their_values_too():
    with pytest.raises(ValueError, match="beams"):
        SensorParams(beams=0)
    with pytest.raises(ValueError, match="repeat"):
        Mover("m", 1.0, ((0, 0), (1, 0)), 1.0, repeat="bounce")
    with pytest.raises(ValueError, match="at least 2"):
        Mover("m", 1.0, ((0, 0),), 1.0)
    with pytest.raises(ValueError, match="appears"):
        AppearingObstacle(PolygonObstacle("p", ((0, 0), (1, 0), (1, 1))), -1.0)


# --------------------------------------------------------------------------
# A mover's walk, in closed form
# --------------------------------------------------------------------------

L_PATH = ((0.0, 0.0), (10.0, 0.0), (10.0, 5.0))  # 15 u long; closed, 15 + sqrt(125) u


def _m(repeat: str) -> Mover:
    return Mover("m", 1.0, L_PATH, speed=2.0, depart=1.0, repeat=repeat)


# (repeat, t s, position u, velocity u/s), worked by hand: s = 2 (t - 1) u walked.
HAND = [
    ("once", 0.0, (0, 0), (0, 0)),  # before departure
    ("once", 1.0, (0, 0), (2, 0)),  # leaving
    ("once", 3.5, (5, 0), (2, 0)),
    ("once", 6.0, (10, 0), (0, 2)),  # at the corner: the next segment's velocity
    ("once", 7.0, (10, 2), (0, 2)),
    ("once", 8.5, (10, 5), (0, 0)),  # at the end: stopped
    ("once", 100.0, (10, 5), (0, 0)),
    ("pingpong", 8.5, (10, 5), (0, -2)),  # turning back at the end
    ("pingpong", 10.0, (10, 2), (0, -2)),
    ("pingpong", 12.0, (8, 0), (-2, 0)),  # 22 walked: 8 back from the end
    ("pingpong", 16.0, (0, 0), (2, 0)),  # 30 walked: home, going out again
    ("pingpong", 17.0, (2, 0), (2, 0)),
    ("loop", 8.5, (10, 5), (-2 * 10 / math.sqrt(125), -2 * 5 / math.sqrt(125))),  # onto the closing side
    ("loop", 1.0 + (15 + math.sqrt(125) / 2) / 2, (5, 2.5), (-4 / math.sqrt(5), -2 / math.sqrt(5))),
    ("loop", 1.0 + (15 + math.sqrt(125) + 3) / 2, (3, 0), (2, 0)),  # round once, 3 more
]


@pytest.mark.parametrize("repeat, t, pos, vel", HAND)
def test_mover_state_matches_hand_values(repeat, t, pos, vel):
    p, v = mover_state(_m(repeat), t)
    assert p == pytest.approx(pos, abs=1e-9)
    assert v == pytest.approx(vel, abs=1e-9)


def test_a_mover_moves_at_its_speed_and_its_velocity_is_the_derivative_of_its_position():
    # Across seeded random paths and times: |v| = speed while walking, and a
    # central difference of the position gives the velocity (away from corners).
    rng = np.random.default_rng(3)
    for k in range(60):
        pts = tuple(map(tuple, rng.uniform(0, 100, size=(int(rng.integers(2, 6)), 2))))
        m = Mover("m", 1.0, pts, float(rng.uniform(0.5, 3)), float(rng.uniform(0, 5)), ("loop", "pingpong")[k % 2])
        for t in rng.uniform(m.depart + 0.01, m.depart + 400, size=10):
            p, v = mover_state(m, float(t))
            assert math.hypot(*v) == pytest.approx(m.speed, rel=1e-9)
            h = 1e-4
            a, _ = mover_state(m, float(t) - h)
            b, _ = mover_state(m, float(t) + h)
            if abs(math.dist(a, b) - 2 * h * m.speed) < 1e-9:  # no corner within +-h
                assert ((b[0] - a[0]) / (2 * h), (b[1] - a[1]) / (2 * h)) == pytest.approx(v, abs=1e-5)
            assert math.dist(p, a) <= m.speed * h * (1 + 1e-9) + 1e-12  # continuous


# --------------------------------------------------------------------------
# The planner's view of the floor
# --------------------------------------------------------------------------


def test_plan_goes_straight_through_a_future_obstacle_and_a_mover():
    # The pallet (appears at 45 s) and the walker sit on the straight A-B; the
    # plan knows neither, so it is the straight line, 600 u.
    scene = parse_scene(FULL.replace("[[420, 40], [420, 260], [600, 260]]", "[[400, 300], [400, 500]]"), SRC)
    result = arcpath.plan(scene, ["A", "B"])
    assert result.length == pytest.approx(600.0, rel=1e-12)
    known = parse_scene(HEAD + PALLET.replace("appears = 45.0", ""), SRC)  # the same pallet, known
    assert arcpath.plan(known, ["A", "B"]).length > 600.0 + 1.0


def test_no_planner_module_reads_movers_or_appearing_obstacles():
    # The one place the planner's view is made: Scene.obstacles holds only the
    # known obstacles; apart from the scene's own modules, nothing in planner/
    # (nor controllers/) reads .movers, .appearing or .obstacles_at.
    allowed = {"scene.py", "scene_io.py"}
    pattern = re.compile(r"\.(movers|appearing|obstacles_at)\b")
    found = []
    for folder in ("planner", "controllers"):
        for path in sorted((REPO / folder).glob("*.py")):
            if path.name in allowed:
                continue
            for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
                if pattern.search(line):
                    found.append(f"{folder}/{path.name}:{n}")
    assert found == []
    assert _planted_reader_is_found(pattern)


def _planted_reader_is_found(pattern: re.Pattern) -> bool:
    return pattern.search("    for a in scene.appearing:") is not None and not pattern.search("scene.movers_x")
