"""Fuzzing the scene loader with hostile and degenerate input.

Every mutation of a valid scene file (random bytes, wrong types, missing and
unknown tables, huge and non-finite numbers, crossing edges, duplicate and
collinear vertices, oversized inputs) must end in exactly one of two ways:

* a :class:`~planner.scene.Scene` that says what the file says, nothing
  silently repaired (the one change allowed: polygons stored counter-clockwise),
* a :class:`~planner.errors.SceneError`: one line naming the file, exit code 2.

Anything else (another exception, a traceback from the CLI) fails the test.
Budgets are small by default; ``pytest --fuzz-long`` runs large ones.
"""

from __future__ import annotations

import datetime as dt
import json
import math
import tomllib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arcpath.planner import scene_io
from arcpath.planner.errors import EXIT_INPUT, SceneError
from arcpath.planner.robot import RobotParams
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.scene_io import load_scene, parse_scene, scene_from_dict, scene_to_toml
from arcpath.planner.tolerances import MAX_COORDINATE

from .common import SEED_SCENE, run_arcpath

SEED_TEXT = SEED_SCENE.read_text(encoding="utf-8")

#: A small valid scene: cheap to validate, so many mutations fit the budget.
SMALL_TEXT = """\
name = "small"
bounds = [0.0, 0.0, 100.0, 100.0]
clearance = 2.0
min_turn_radius = 1.0

[speed]
straight = 5.0

[robot]
radius = 1.5
track_width = 3.0
wheel_max_speed = 6.0
wheel_max_accel = 15.0
mass = 8.0

[points]
O = [1.0, 1.0]
Z = [99.0, 99.0]

[[obstacles]]
name = "box"
polygon = [[40.0, 40.0], [60.0, 40.0], [60.0, 60.0], [40.0, 60.0]]

[[obstacles]]
polygon = [[10.0, 70.0], [30.0, 70.0], [20.0, 80.0], [25.0, 90.0], [10.0, 90.0]]

[[obstacles]]
circle = { center = [80.0, 20.0], radius = 5.0 }
"""
SMALL_DATA = tomllib.loads(SMALL_TEXT)
SEED_DATA = tomllib.loads(SEED_TEXT)

#: Loads can be slow only through size; sizes are bounded by the loader's
#: limits, so a message that grows with the input is a bug too.
MAX_MESSAGE = 1000


@pytest.fixture
def budget(request):
    """Hypothesis settings: small by default, large with ``--fuzz-long``."""
    long = request.config.getoption("--fuzz-long")

    def make(examples: int, long_examples: int | None = None):
        return settings(
            max_examples=(long_examples or 50 * examples) if long else examples,
            deadline=None,
            derandomize=not long,
            database=None,
            suppress_health_check=list(HealthCheck),
        )

    return make


# --------------------------------------------------------------------------- outcome checks


def _expect_outcome(load, source: str, data=None) -> Scene | None:
    """Run ``load()``: a faithful Scene, or a one-line SceneError naming ``source``."""
    try:
        scene = load()
    except SceneError as err:
        msg = str(err)
        assert "\n" not in msg and "\r" not in msg, msg
        assert msg.startswith(f"{source}: "), msg
        assert len(msg) <= MAX_MESSAGE + len(source), msg[:200]
        assert err.exit_code == EXIT_INPUT
        return None
    assert isinstance(scene, Scene)
    if data is not None:
        _assert_faithful(scene, data, source)
    # A loaded scene round-trips exactly through the writer.
    assert parse_scene(scene_to_toml(scene), source) == scene
    return scene


def _f(x) -> float:
    return float(x)


def _assert_faithful(scene: Scene, data: dict, source: str) -> None:
    """The scene holds exactly what ``data`` (the parsed TOML) says."""
    from pathlib import PurePath

    assert scene.name == data.get("name", PurePath(source).stem)
    assert scene.bounds == tuple(_f(b) for b in data["bounds"])
    assert scene.clearance == _f(data["clearance"])
    assert scene.min_turn_radius == _f(data["min_turn_radius"])
    speed = data.get("speed", {})
    for key, default in (("straight", 5.0), ("turn_a", 10.0), ("turn_b", 0.1)):
        assert getattr(scene.speed, key) == _f(speed.get(key, default))
    assert scene.points == tuple((k, (_f(v[0]), _f(v[1]))) for k, v in data["points"].items())
    robot = data.get("robot", {})
    defaults = RobotParams()
    for key in (
        "radius",
        "track_width",
        "wheel_max_speed",
        "wheel_max_accel",
        "mass",
        "drive_force",
        "drive_torque",
        "friction",
        "elasticity",
    ):
        assert getattr(scene.robot, key) == _f(robot.get(key, getattr(defaults, key)))
    mass, radius = scene.robot.mass, scene.robot.radius
    assert scene.robot.moment == _f(robot.get("moment", 0.5 * mass * radius**2))
    obstacles = data.get("obstacles", [])  # no [[obstacles]] table: an empty floor
    assert len(scene.obstacles) == len(obstacles)
    for i, (ob, raw) in enumerate(zip(scene.obstacles, obstacles), start=1):
        assert ob.name == raw.get("name", f"obstacle {i}")
        if "polygon" in raw:
            assert isinstance(ob, PolygonObstacle)
            given_ = tuple((_f(x), _f(y)) for x, y in raw["polygon"])
            # The only change allowed: the orientation. No vertex dropped, merged or moved.
            assert ob.vertices in (given_, given_[::-1])
        else:
            assert isinstance(ob, CircleObstacle)
            c = raw["circle"]
            assert ob.center == (_f(c["center"][0]), _f(c["center"][1]))
            assert ob.radius == _f(c["radius"])


# --------------------------------------------------------------------------- a small TOML writer


def _toml_str(text: str) -> str:
    """A TOML basic string (control characters and DEL as \\u escapes)."""
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch < " " or ch == "\x7f":
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)  # "1e+300", "inf", "nan", "-0.0": all TOML floats
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, (dt.datetime, dt.date, dt.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_str(str(k))} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(data) -> str:
    """``data`` (any TOML-able dict) as TOML text: one ``key = inline value`` line per key."""
    return "".join(f"{_toml_str(str(k))} = {_toml_value(v)}\n" for k, v in data.items())


def test_the_writer_round_trips_the_seed_scene():
    assert tomllib.loads(to_toml(SEED_DATA)) == SEED_DATA
    assert parse_scene(to_toml(SEED_DATA), "seed") == parse_scene(SEED_TEXT, "seed")


# --------------------------------------------------------------------------- mutation strategies

_special_numbers = st.sampled_from(
    [
        0,
        -0.0,
        -1,
        1,
        1e-320,
        5e-324,
        1e308,
        -1e308,
        1.7976931348623157e308,
        math.inf,
        -math.inf,
        math.nan,
        2**63 - 1,
        -(2**63),
        2**64,
        10**400,
        1e7,
        1e9,
        1e15,
        -1e15,
    ]
)
_scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    _special_numbers,
    st.text(max_size=12),
    st.datetimes(),
    st.dates(),
    st.times(),
)
toml_values = st.recursive(
    _scalars,
    lambda children: st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=8), children, max_size=4),
    max_leaves=12,
)


def _locations(node, path=()):
    """Every (path, value) in the tree below ``node``, ``node`` itself first."""
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _locations(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _locations(v, path + (i,))


def _copy(node):
    if isinstance(node, dict):
        return {k: _copy(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_copy(v) for v in node]
    return node


def _get(root, path):
    for k in path:
        root = root[k]
    return root


def _number_twists(x):
    out = [x * (1 + 2**-52), x + 1e-9, x - 1e-9, x * 1e6, x + 1e7, x + 1e9, -x, x * 1e300]
    return [v for v in out if not isinstance(v, bool)]


def _vertex_list(v) -> bool:
    """A list of at least 3 ``[x, y]`` number pairs (what the polygon twists work on)."""
    return (
        isinstance(v, list)
        and len(v) >= 3
        and all(
            isinstance(p, list)
            and len(p) == 2
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) and abs(c) < 1e300 for c in p)
            for p in v
        )
    )


@st.composite
def mutated_scene(draw, base=SMALL_DATA):
    """A copy of ``base`` with one to three random mutations."""
    data = _copy(base)
    for _ in range(draw(st.integers(1, 3))):
        locs = [(p, v) for p, v in _locations(data)]
        path, value = draw(st.sampled_from(locs))
        op = draw(st.sampled_from(["replace", "delete", "unknown key", "number", "polygon", "polygon"]))
        if op == "polygon":
            polys = [(p, v) for p, v in locs if p and p[-1] == "polygon" and _vertex_list(v)]
            if not polys:
                continue
            path, verts = draw(st.sampled_from(polys))
            _get(data, path[:-1])["polygon"] = draw(_polygon_twist(verts))
        elif op == "replace" and path:
            _get(data, path[:-1])[path[-1]] = draw(toml_values)
        elif op == "delete" and path:
            parent = _get(data, path[:-1])
            del parent[path[-1]]
        elif op == "unknown key" and isinstance(value, dict):
            value[draw(st.text(min_size=1, max_size=8))] = draw(toml_values)
        elif op == "number" and path and isinstance(value, (int, float)) and not isinstance(value, bool):
            twists = _number_twists(float(value)) if abs(value) < 1e300 else [0.0]
            _get(data, path[:-1])[path[-1]] = draw(st.sampled_from(twists) | _special_numbers)
    return data


@st.composite
def _polygon_twist(draw, verts):
    """Degenerate and hostile variants of a polygon's vertex list."""
    v = [list(p) for p in verts]
    n = len(v)
    i = draw(st.integers(0, n - 1))
    j = draw(st.integers(0, n - 1))
    kind = draw(
        st.sampled_from(
            ["duplicate", "repeat elsewhere", "collinear", "swap", "reverse", "close", "drop", "nudge", "rotate"]
        )
    )
    if kind == "duplicate":  # a consecutive duplicate vertex
        v.insert(i, list(v[i]))
    elif kind == "repeat elsewhere":  # the outline touches itself at a vertex
        v.insert(j, list(v[i]))
    elif kind == "collinear":  # a vertex in the middle of an edge: valid, and must be kept
        a, b = v[i], v[(i + 1) % n]
        v.insert(i + 1, [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2])
    elif kind == "swap":  # usually crossing edges
        v[i], v[j] = v[j], v[i]
    elif kind == "reverse":
        v.reverse()
    elif kind == "close":  # the first vertex repeated at the end
        v.append(list(v[0]))
    elif kind == "drop":
        v = v[: draw(st.integers(0, 2))]
    elif kind == "nudge":
        k = draw(st.integers(0, 1))
        v[i][k] = v[i][k] + draw(st.sampled_from([1e-12, -1e-9, 1e-7, -1e-6, 1e-3]))
    elif kind == "rotate":
        v = v[i:] + v[:i]
    return v


# --------------------------------------------------------------------------- the fuzz tests


def test_mutated_small_scenes_load_faithfully_or_fail_in_one_line(budget, tmp_path):
    @budget(300)
    @given(data=mutated_scene())
    def run(data):
        text = to_toml(data)
        parsed = tomllib.loads(text)  # the writer is faithful: what the loader sees is ``data``
        _expect_outcome(lambda: parse_scene(text, "fuzz.toml"), "fuzz.toml", parsed)

    run()


def test_mutated_seed_scenes_load_faithfully_or_fail_in_one_line(budget):
    @budget(60)
    @given(data=mutated_scene(SEED_DATA))
    def run(data):
        text = to_toml(data)
        _expect_outcome(lambda: parse_scene(text, "seed.toml"), "seed.toml", tomllib.loads(text))

    run()


_ROBOT_KEYS = (
    "radius",
    "track_width",
    "wheel_max_speed",
    "wheel_max_accel",
    "mass",
    "moment",
    "drive_force",
    "drive_torque",
    "friction",
    "elasticity",
)


def test_robot_values_load_faithfully_or_fail_in_one_line(budget):
    """Every ``[robot]`` field, given any value (or a hostile table), as text and as a dict."""

    @budget(200)
    @given(key=st.sampled_from(_ROBOT_KEYS + ("wheels",)), value=_special_numbers | toml_values, whole=st.booleans())
    def run(key, value, whole):
        data = _copy(SMALL_DATA)
        if whole:
            data["robot"] = value
        else:
            data["robot"][key] = value
        _expect_outcome(lambda: scene_from_dict(data, "dict"), "dict", data)
        text = to_toml(data)
        _expect_outcome(lambda: parse_scene(text, "robot.toml"), "robot.toml", tomllib.loads(text))

    run()


def test_dicts_that_toml_cannot_hold_fail_in_one_line(budget):
    """scene_from_dict (the library entry point) is fed the raw mutated dict."""

    @budget(200)
    @given(data=mutated_scene() | toml_values)
    def run(data):
        _expect_outcome(lambda: scene_from_dict(data, "dict"), "dict", data if isinstance(data, dict) else None)

    run()


@st.composite
def mangled_bytes(draw):
    """The small scene's bytes with random flips, insertions, deletions, truncation and line shuffles."""
    raw = bytearray(SMALL_TEXT.encode())
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["flip", "insert", "delete", "truncate", "line"]))
        pos = draw(st.integers(0, len(raw)))
        if op == "flip" and pos < len(raw):
            raw[pos] = draw(st.integers(0, 255))
        elif op == "insert":
            raw[pos:pos] = draw(
                st.binary(min_size=1, max_size=8)
                | st.sampled_from(
                    [
                        b"[",
                        b"]",
                        b"{",
                        b'"',
                        b"=",
                        b"\n",
                        b"\x00",
                        b"\xff",
                        b"nan",
                        b"inf",
                        b"1e999",
                        b",",
                        b"[[obstacles]]\n",
                    ]
                )
            )
        elif op == "delete":
            del raw[pos : pos + draw(st.integers(1, 20))]
        elif op == "truncate":
            del raw[pos:]
        elif op == "line":
            lines = bytes(raw).split(b"\n")
            k = draw(st.integers(0, len(lines) - 1))
            lines.insert(draw(st.integers(0, len(lines))), lines[k])  # duplicate keys and tables
            raw = bytearray(b"\n".join(lines))
    return bytes(raw)


def test_mangled_and_random_bytes_load_faithfully_or_fail_in_one_line(budget, tmp_path):
    path = tmp_path / "bytes.toml"

    @budget(300)
    @given(raw=mangled_bytes() | st.binary(max_size=300))
    def run(raw):
        path.write_bytes(raw)
        try:
            data = tomllib.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
            data = None
        _expect_outcome(lambda: load_scene(path), str(path), data)

    run()


def test_the_cli_gives_a_plan_or_one_line_and_exit_2_never_a_traceback(budget, tmp_path):
    """``arcpath plan`` on mangled files: exit 0 (the file is good) or one stderr line and exit 2."""
    path = tmp_path / "cli.toml"

    @budget(40)
    @given(raw=mangled_bytes() | mutated_scene().map(lambda d: to_toml(d).encode()))
    def run(raw):
        path.write_bytes(raw)
        rc, out, err = run_arcpath(["plan", "--scene", str(path), "--route", "O", "O", "--json"])
        if rc == 0:
            assert json.loads(out)["length"] == 0.0 and err == ""
        else:
            assert rc == EXIT_INPUT, err
            assert out == "" and err.count("\n") == 1 and err.startswith("arcpath plan: "), err

    run()


# --------------------------------------------------------------------------- sizes: bounded, never a hang


def test_a_million_vertices_fail_on_the_limit_before_any_per_vertex_work():
    verts = [[1.0, 2.0]] * 1_000_000
    data = _copy(SMALL_DATA)
    data["obstacles"][0]["polygon"] = verts
    with pytest.raises(SceneError, match=r"obstacles\[1\]\.polygon: too many vertices: 1000000 \(limit 10000\)$"):
        scene_from_dict(data, "big.toml")


def test_a_million_vertex_file_fails_on_its_size_before_parsing(tmp_path):
    verts = ", ".join(f"[{i % 97}.5, {i % 89}.25]" for i in range(1_000_000))
    path = tmp_path / "big.toml"
    path.write_text(SMALL_TEXT + f'\n[[obstacles]]\nname = "huge"\npolygon = [{verts}]\n')
    with pytest.raises(SceneError, match=r"big\.toml: too large: \d+ characters \(limit 8000000\)$"):
        load_scene(path)


def test_a_file_far_beyond_the_limit_is_not_read_into_memory(tmp_path):
    path = tmp_path / "sparse.toml"
    with open(path, "wb") as fh:  # a sparse 1 GB file: costs no disk, and is never read
        fh.truncate(1 << 30)
    with pytest.raises(SceneError, match=r"too large: 1073741824 bytes"):
        load_scene(path)


def test_a_compact_million_vertex_file_parses_then_fails_on_the_vertex_limit(request, tmp_path):
    """Under the character limit: TOML parsing takes seconds, then the vertex limit stops it."""
    if not request.config.getoption("--fuzz-long"):
        pytest.skip("several seconds of TOML parsing: runs with --fuzz-long")
    path = tmp_path / "compact.toml"
    path.write_text(SMALL_TEXT + "\n[[obstacles]]\npolygon = [" + ",".join(["[1,2]"] * 1_000_000) + "]\n")
    with pytest.raises(SceneError, match=r"too many vertices: 1000000 \(limit 10000\)$"):
        load_scene(path)


def test_scenes_at_the_documented_limits_load(request):
    """The largest accepted scene: MAX_TOTAL_VERTICES in 10 polygons (and, with
    --fuzz-long, MAX_OBSTACLES obstacles and MAX_POINTS points)."""
    n = scene_io.MAX_POLYGON_VERTICES
    k = scene_io.MAX_TOTAL_VERTICES // n
    obstacles = []
    for j in range(k):  # k thin combs of n vertices each, side by side
        x0 = 100.0 * j
        top = [[x0 + 90.0 * i / (n // 2 - 1), 50.0 + (i % 2)] for i in range(n // 2)]
        bottom = [[x0 + 90.0 * i / (n // 2 - 1), 0.0] for i in reversed(range(n // 2))]
        obstacles.append({"polygon": top + bottom})
    data = {
        "bounds": [-10.0, -10.0, 100.0 * k, 100.0],
        "clearance": 1.0,
        "min_turn_radius": 1.0,
        "points": {"O": [-5.0, 90.0]},
        "obstacles": obstacles,
    }
    scene = scene_from_dict(data, "limits")
    assert sum(len(o.vertices) for o in scene.obstacles) == scene_io.MAX_TOTAL_VERTICES
    # (One vertex more is refused: tests/test_scene_io.py::test_total_vertex_limit.)
    if request.config.getoption("--fuzz-long"):
        m = scene_io.MAX_OBSTACLES
        side = math.ceil(math.sqrt(m))
        many = {
            "bounds": [0.0, 0.0, 10.0 * side, 10.0 * side],
            "clearance": 1.0,
            "min_turn_radius": 1.0,
            "points": {
                f"p{i}": [10.0 * (i % side) + 8.0, 10.0 * (i // side) + 8.0] for i in range(scene_io.MAX_POINTS)
            },
            "obstacles": [
                {"circle": {"center": [10.0 * (i % side) + 3.0, 10.0 * (i // side) + 3.0], "radius": 2.0}}
                for i in range(m)
            ],
        }
        assert len(scene_from_dict(many, "many").obstacles) == m


# --------------------------------------------------------------------------- numbers the planner cannot honour


@pytest.mark.parametrize(
    "field, value",
    [
        ("bounds", [0.0, 0.0, 2e7, 100.0]),
        ("bounds", [-1e300, 0.0, 100.0, 100.0]),
        ("clearance", 1e300),
        ("min_turn_radius", 1e8),
    ],
)
def test_magnitudes_beyond_the_coordinate_limit_are_refused(field, value):
    data = _copy(SMALL_DATA)
    data[field] = value
    with pytest.raises(SceneError) as info:
        scene_from_dict(data, "big.toml")
    assert info.value.field == field and "1e+07" in str(info.value)
    empty = {
        **data,
        "points": {},
        "obstacles": [],
        field: {"bounds": [-MAX_COORDINATE, 0.0, MAX_COORDINATE, 1.0]}.get(field, MAX_COORDINATE),
    }
    assert scene_from_dict(empty, "big.toml")  # at the limit: fine


def test_long_names_and_keys_give_short_messages():
    long = "x" * 100_000
    for data in (
        {**SMALL_DATA, long: 1},
        {**SMALL_DATA, "points": {long + ",": [1.0, 1.0]}},
        {**SMALL_DATA, "points": {long: [41.0, 50.0]}},  # a valid name, too close to the box
        {**SMALL_DATA, "obstacles": [{"name": long, "circle": {"center": [5.0, 5.0], "radius": 1.0}}] * 2},
        {**SMALL_DATA, "speed": {long: 1.0}},
    ):
        with pytest.raises(SceneError) as info:
            scene_from_dict(data, "long.toml")
        assert len(str(info.value)) < MAX_MESSAGE, str(info.value)[:200]


# --------------------------------------------------------------------------- scene files are data


def test_nothing_in_a_scene_file_is_executed_or_used_as_a_path(tmp_path, monkeypatch):
    """Names that look like code or paths stay names: no file appears, nothing runs."""
    monkeypatch.chdir(tmp_path)
    hostile = [
        "$(touch pwned-shell)",
        "`touch pwned-tick`",
        "{__import__('os').system('touch pwned-py')}",
        "%(x)s ${HOME} ../../pwned-path",
        "/tmp/../pwned-abs",
    ]
    data = _copy(SMALL_DATA)
    data["name"] = hostile[0]
    for ob, name in zip(data["obstacles"], hostile[1:]):
        ob["name"] = name
    path = tmp_path / "hostile.toml"
    path.write_text(to_toml(data))
    rc, out, err = run_arcpath(["plan", "--scene", str(path), "--route", "O", "Z", "--json"])
    assert rc == 0, err
    result = json.loads(out)
    assert result["scene"] == hostile[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hostile.toml"]
    scene = load_scene(path)
    assert [o.name for o in scene.obstacles] == hostile[1:4]


@pytest.mark.parametrize("key", ["rrd", "output", "logs", "include", "path"])
def test_a_scene_cannot_name_files(key):
    data = {**SMALL_DATA, key: "/etc/passwd"}
    with pytest.raises(SceneError, match=rf"^s\.toml: {key}: unknown field '{key}' \(allowed: "):
        scene_from_dict(data, "s.toml")


# --------------------------------------------------------------------------- the checks above catch what they must


def test_the_outcome_check_rejects_silent_fixes_long_messages_and_other_exceptions():
    data = _copy(SMALL_DATA)
    data["obstacles"][0]["polygon"].insert(1, [50.0, 40.0])  # a collinear vertex: kept by the loader
    scene = parse_scene(to_toml(data), "s.toml")
    _assert_faithful(scene, data, "s.toml")
    fixed = scene.with_changes(
        obstacles=(PolygonObstacle("box", ((40, 40), (60, 40), (60, 60), (40, 60))),) + scene.obstacles[1:]
    )
    with pytest.raises(AssertionError):  # the collinear vertex silently dropped
        _assert_faithful(fixed, data, "s.toml")
    with pytest.raises(AssertionError):  # a polygon's vertices rotated
        _assert_faithful(
            scene.with_changes(
                obstacles=(PolygonObstacle("box", scene.obstacles[0].vertices[1:] + scene.obstacles[0].vertices[:1]),)
                + scene.obstacles[1:]
            ),
            data,
            "s.toml",
        )

    def two_lines():
        raise SceneError("s.toml", "x", "first\nsecond")

    def bug():
        raise ValueError("not a SceneError")

    with pytest.raises(AssertionError):
        _expect_outcome(two_lines, "s.toml")
    with pytest.raises(AssertionError):
        _expect_outcome(lambda: (_ for _ in ()).throw(SceneError("s.toml", "x", "y" * 5000)), "s.toml")
    with pytest.raises(ValueError):
        _expect_outcome(bug, "s.toml")


def test_scenes_beyond_the_measured_planning_size_load_with_a_warning(tmp_path):
    from arcpath.commands.common import LARGE_SCENE_OBSTACLES

    n = LARGE_SCENE_OBSTACLES + 1
    side = math.ceil(math.sqrt(n))
    data = {
        "name": "crowd",
        "bounds": [0.0, 0.0, 10.0 * side, 10.0 * side],
        "clearance": 1.0,
        "min_turn_radius": 1.0,
        "points": {"O": [8.0, 8.0]},
        "obstacles": [
            {"circle": {"center": [10.0 * (i % side) + 3.0, 10.0 * (i // side) + 3.0], "radius": 1.0}} for i in range(n)
        ],
    }
    path = tmp_path / "crowd.toml"
    path.write_text(to_toml(data))
    rc, out, err = run_arcpath(["plan", "--scene", str(path), "--route", "O", "O", "--json"])
    assert rc == 0 and json.loads(out)["length"] == 0.0
    assert err == (
        f"arcpath: warning: {path} has {n} obstacles, more than {LARGE_SCENE_OBSTACLES}; planning may take "
        "tens of seconds (measured: 10-30 s at 10,000)\n"
    )
