"""The ``arcpath`` command end to end: every bad input is one line on stderr
and exit 2 (3 for no path), never a traceback; good input prints a table, one
JSON object or a PNG."""

from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from arcpath.cli import main
from arcpath.planner.errors import EXIT_INPUT, EXIT_NO_PATH, EXIT_OK

from .common import REPO, SEED_SCENE

#: A small valid scene: a 100 x 100 floor with one square block.
BASE = """\
bounds = [0, 0, 100, 100]
clearance = 2
min_turn_radius = 1

[points]
P = [5, 5]
Q = [95, 95]

[[obstacles]]
name = "block"
polygon = [[40, 40], [60, 40], [60, 60], [40, 60]]
"""

#: A wall from the floor's bottom edge to its top edge: P and Q cannot meet.
WALL = """\
bounds = [0, 0, 100, 100]
clearance = 2
min_turn_radius = 1

[points]
P = [10, 50]
Q = [90, 50]

[[obstacles]]
name = "wall"
polygon = [[45, 0], [55, 0], [55, 100], [45, 100]]
"""

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
JSON_KEYS = {"scene", "route", "objective", "length", "time", "drive_time", "segments"}


def _obstacle(body: str) -> str:
    """BASE with one more obstacle (the second, so fields read obstacles[2])."""
    return BASE + f'\n[[obstacles]]\nname = "extra"\n{body}\n'


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    """Exit code, stdout and stderr of ``arcpath argv...`` run in-process."""
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse usage errors exit through SystemExit
        code = exc.code if isinstance(exc.code, int) else 1
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code: int, out: str, err: str, expected_code: int = EXIT_INPUT) -> str:
    """The error contract: the exit code, nothing on stdout, exactly one line on stderr."""
    assert code == expected_code, (code, err)
    assert out == ""
    assert "Traceback" not in err
    assert err.endswith("\n") and err.count("\n") == 1, repr(err)
    return err.rstrip("\n")


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def arcpath_command() -> list[str]:
    """The installed console script, else ``python -m arcpath``."""
    script = Path(sys.executable).with_name("arcpath")
    return [str(script)] if script.exists() else [sys.executable, "-m", "arcpath"]


def run_process(*argv: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run(
        [*arcpath_command(), *argv], check=False, cwd=cwd, env=env, capture_output=True, text=True, timeout=60
    )


# --------------------------------------------------------------------------
# Bad scene files: file, field and value in one line, exit 2
# --------------------------------------------------------------------------


def test_missing_scene_file(capsys, tmp_path):
    path = str(tmp_path / "absent.toml")
    line = assert_one_line_error(*run_cli(capsys, "plan", "--scene", path, "--route", "P", "Q"))
    assert line == f"arcpath plan: {path}: file not found"


def test_toml_syntax_error_names_file_and_line(capsys, tmp_path):
    text = BASE.replace("min_turn_radius = 1", "min_turn_radius = = 1")
    path = write(tmp_path, text)
    line = assert_one_line_error(*run_cli(capsys, "plan", "--scene", path, "--route", "P", "Q"))
    assert line.startswith(f"arcpath plan: {path}: invalid TOML: ")
    assert "line 3" in line
    assert "'min_turn_radius = = 1'" in line


# (scene text, expected pieces of the message after "<file>: ")
BAD_SCENES = {
    "missing field": (
        BASE.replace("clearance = 2\n", ""),
        "clearance: missing required field",
    ),
    "ill-typed field": (
        BASE.replace("clearance = 2", 'clearance = "two"'),
        "clearance: expected a number, got 'two'",
    ),
    "boolean is not a number": (
        BASE.replace("clearance = 2", "clearance = true"),
        "clearance: expected a number, got true (booleans are not numbers)",
    ),
    "ill-typed vertex": (
        _obstacle('polygon = [[10, 70], [20, 70], ["a", 80]]'),
        "obstacles[2].polygon[3]: expected [x, y] numbers, got ['a', 80]",
    ),
    "fewer than 3 vertices": (
        _obstacle("polygon = [[10, 70], [20, 70]]"),
        "obstacles[2].polygon: needs at least 3 vertices, got 2: [[10, 70], [20, 70]]",
    ),
    "fewer than 3 distinct vertices": (
        _obstacle("polygon = [[10, 70], [20, 80], [10, 70], [20, 80]]"),
        ("obstacles[2].polygon: needs at least 3 distinct vertices, got 2: [[10, 70], [20, 80], [10, 70], [20, 80]]"),
    ),
    "zero-area polygon": (
        _obstacle("polygon = [[10, 70], [20, 80], [30, 90]]"),
        "obstacles[2].polygon: has zero area (all vertices on one line): [[10, 70], [20, 80], [30, 90]]",
    ),
    "crossing edges": (
        _obstacle("polygon = [[10, 70], [30, 70], [10, 90], [30, 90]]"),
        (
            "obstacles[2].polygon: outline crosses or touches itself at (20, 80), on edges 2-3, 4-1 "
            "(vertices numbered from 1)"
        ),
    ),
    "non-finite number": (
        BASE.replace("clearance = 2", "clearance = inf"),
        "clearance: must be finite, got inf",
    ),
    "non-finite vertex": (
        _obstacle("polygon = [[10, 70], [20, 70], [nan, 80]]"),
        "obstacles[2].polygon[3]: coordinates must be finite, got [nan, 80]",
    ),
    "zero radius": (
        _obstacle("circle = { center = [20, 80], radius = 0 }"),
        "obstacles[2].circle.radius: must be > 0, got 0",
    ),
    "negative radius": (
        _obstacle("circle = { center = [20, 80], radius = -5 }"),
        "obstacles[2].circle.radius: must be > 0, got -5",
    ),
    "polygon outside the bounds": (
        _obstacle("polygon = [[90, 90], [120, 90], [120, 120]]"),
        "obstacles[2].polygon: obstacle 'extra' spans (90, 90, 120, 120), not inside the bounds (0, 0, 100, 100)",
    ),
    "circle outside the bounds": (
        _obstacle("circle = { center = [95, 20], radius = 10 }"),
        "obstacles[2].circle: obstacle 'extra' spans (85, 10, 105, 30), not inside the bounds (0, 0, 100, 100)",
    ),
    "scene point inside an obstacle": (
        BASE.replace("Q = [95, 95]", "Q = [50, 45]"),
        "points.Q: route point 'Q' (50, 45) is inside obstacle 'block', 5 from its boundary",
    ),
}


@pytest.mark.parametrize("text, message", BAD_SCENES.values(), ids=BAD_SCENES.keys())
def test_bad_scene_file(capsys, tmp_path, text, message):
    path = write(tmp_path, text)
    line = assert_one_line_error(*run_cli(capsys, "plan", "--scene", path, "--route", "P", "Q"))
    assert line == f"arcpath plan: {path}: {message}"


def test_the_base_scene_is_good(capsys, tmp_path):
    # The bad scenes above differ from BASE by one field: BASE itself must plan.
    code, out, err = run_cli(capsys, "plan", "--scene", write(tmp_path, BASE), "--route", "P", "Q", "--json")
    assert (code, err) == (EXIT_OK, "")
    result = json.loads(out)
    assert result["route"] == ["P", "Q"]
    # Round the 20 x 20 block at clearance 2: longer than the straight line, shorter than the
    # detour through the corner (38, 62) of the block grown by the clearance.
    assert math.hypot(90, 90) < result["length"] < 2 * math.hypot(33, 57)


# --------------------------------------------------------------------------
# Bad route points: exit 2, one line naming the point
# --------------------------------------------------------------------------


def test_unknown_route_point_lists_the_known_ones(capsys, tmp_path):
    path = write(tmp_path, BASE)
    line = assert_one_line_error(*run_cli(capsys, "plan", "--scene", path, "--route", "P", "Z"))
    assert line == "arcpath plan: unknown point 'Z' (known: P, Q)"


def test_unknown_route_point_in_the_seed_scene(capsys):
    line = assert_one_line_error(*run_cli(capsys, "plan", "--route", "O", "D"))
    assert line == "arcpath plan: unknown point 'D' (known: O, A, B, C)"


def test_route_point_inside_an_obstacle(capsys, tmp_path):
    path = write(tmp_path, BASE)
    line = assert_one_line_error(*run_cli(capsys, "plan", "--scene", path, "--route", "P", "50,52"))
    assert line == "arcpath plan: route point '50,52' (50, 52) is inside obstacle 'block', 8 from its boundary"


def test_route_point_closer_than_the_clearance(capsys, tmp_path):
    path = write(tmp_path, BASE)
    line = assert_one_line_error(*run_cli(capsys, "plan", "--scene", path, "--route", "P", "61.5,50"))
    assert line == (
        "arcpath plan: route point '61.5,50' (61.5, 50) is 1.5 from obstacle 'block', closer than the clearance 2"
    )


def test_route_point_closer_than_the_clearance_in_the_seed_scene(capsys):
    # square 1 spans y 400..600 from x 300 to 500: (350, 395) is 5 below it.
    line = assert_one_line_error(*run_cli(capsys, "plan", "--route", "O", "350,395"))
    assert line == (
        "arcpath plan: route point '350,395' (350, 395) is 5 from obstacle 'square 1', closer than the clearance 10"
    )


def test_route_point_at_the_clearance_is_accepted(capsys, tmp_path):
    path = write(tmp_path, BASE)
    code, out, err = run_cli(capsys, "plan", "--scene", path, "--route", "P", "62,50", "--json")
    assert (code, err) == (EXIT_OK, "")
    assert json.loads(out)["segments"][-1]["end"] == [62.0, 50.0]


@pytest.mark.parametrize(
    "token, message",
    [
        ("150,50", "route point '150,50' (150, 50) is outside the bounds (0, 0, 100, 100)"),
        ("nan,50", "point 'nan,50' has non-finite coordinates"),
        ("1e400,50", "point '1e400,50' has non-finite coordinates"),
        ("1,2,3", "malformed point '1,2,3': expected a point name or 'x,y' with two numbers"),
        ("a,b", "malformed point 'a,b': expected a point name or 'x,y' with two numbers"),
    ],
)
def test_bad_route_coordinates(capsys, tmp_path, token, message):
    path = write(tmp_path, BASE)
    line = assert_one_line_error(*run_cli(capsys, "plan", "--scene", path, "--route", "P", token))
    assert line == f"arcpath plan: {message}"


# --------------------------------------------------------------------------
# Bad usage: exit 2, one line
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv, message",
    [
        (["plan", "--route", "O", "A", "--frobnicate"], "arcpath: error: unrecognized arguments: --frobnicate"),
        (["plan"], "arcpath plan: error: the following arguments are required: --route"),
        (["plan", "--route"], "arcpath plan: error: argument --route: expected at least one argument"),
        (
            ["plan", "--route", "O", "A", "--objective", "fast"],
            "arcpath plan: error: argument --objective: invalid choice",
        ),
        (["frobnicate"], "arcpath: error: argument command: invalid choice: 'frobnicate'"),
        ([], "arcpath: error: the following arguments are required: command"),
    ],
)
def test_bad_usage(capsys, argv, message):
    line = assert_one_line_error(*run_cli(capsys, *argv))
    assert line.startswith(message)


def test_single_point_route(capsys):
    line = assert_one_line_error(*run_cli(capsys, "plan", "--route", "O"))
    assert line == "arcpath plan: a route needs at least two points"


@pytest.mark.parametrize("name", ["a-file/out.png", "out.txt", "out"])
def test_unusable_plot_file(capsys, tmp_path, name):
    (tmp_path / "a-file").write_text("not a directory")  # a missing directory is made; one under a file cannot be
    target = tmp_path / name
    line = assert_one_line_error(*run_cli(capsys, "plan", "--route", "O", "A", "--plot", str(target)))
    assert line.startswith("arcpath plan: error: argument --plot: ")
    assert str(target) in line
    assert not target.exists()


def test_plot_file_that_is_a_directory(capsys, tmp_path):
    target = tmp_path / "dir.png"
    target.mkdir()
    line = assert_one_line_error(*run_cli(capsys, "plan", "--route", "O", "A", "--plot", str(target)))
    assert line == f"arcpath plan: error: argument --plot: {target} is a directory"


# --------------------------------------------------------------------------
# No path: exit 3
# --------------------------------------------------------------------------


def test_unreachable_goal(capsys, tmp_path):
    path = write(tmp_path, WALL)
    line = assert_one_line_error(*run_cli(capsys, "plan", "--scene", path, "--route", "P", "Q"), EXIT_NO_PATH)
    assert "no collision-free path" in line
    assert line.startswith("arcpath plan: ")


def test_reachable_on_one_side_of_the_wall(capsys, tmp_path):
    # The same scene is fine for two points on one side: exit 3 above is the wall, not the scene.
    path = write(tmp_path, WALL)
    code, out, err = run_cli(capsys, "plan", "--scene", path, "--route", "P", "10,90", "--json")
    assert (code, err) == (EXIT_OK, "")
    assert json.loads(out)["length"] == pytest.approx(40.0, abs=1e-9)


# --------------------------------------------------------------------------
# Success
# --------------------------------------------------------------------------


def test_plan_table(capsys):
    code, out, err = run_cli(capsys, "plan", "--route", "O", "A")
    assert (code, err) == (EXIT_OK, "")
    lines = out.splitlines()
    assert lines[0] == "scene cumcm2012-d: O -> A (objective: length)"
    assert "471.0372" in out
    assert lines[-1].startswith("total length 471.0372 u, time ")
    # line, arc round square 5's corner (80, 210) at radius 10, line
    rows = lines[3:-2]
    assert [r.split()[5] for r in rows] == ["line", "arc", "line"]
    assert "(80.0000, 210.0000)" in rows[1] and "10.0000" in rows[1]


def test_plan_json_is_one_object(capsys):
    code, out, err = run_cli(capsys, "plan", "--route", "O", "A", "--json")
    assert (code, err) == (EXIT_OK, "")
    result = json.loads(out)  # the whole stdout: exactly one JSON value
    assert out.count("\n") == 1
    assert set(result) == JSON_KEYS
    assert result["scene"] == "cumcm2012-d"
    assert result["route"] == ["O", "A"]
    assert result["objective"] == "length"
    assert result["length"] == pytest.approx(471.0372, abs=5e-5)
    segments = result["segments"]
    assert [s["type"] for s in segments] == ["line", "arc", "line"]
    for s in segments:
        assert {"type", "start", "end", "length"} <= set(s)
        if s["type"] == "arc":
            assert {"center", "radius", "direction"} <= set(s)
            assert s["center"] == [80.0, 210.0]
            assert s["radius"] == pytest.approx(10.0)
            assert s["direction"] in ("cw", "ccw")
    assert segments[0]["start"] == [0.0, 0.0]
    assert segments[-1]["end"] == [300.0, 300.0]
    for a, b in itertools.pairwise(segments):
        assert math.dist(a["end"], b["start"]) < 1e-9
    assert sum(s["length"] for s in segments) == pytest.approx(result["length"], rel=1e-12)
    assert sum(s["time"] for s in segments) == pytest.approx(result["time"], rel=1e-12)


def test_plan_json_coordinates_route(capsys):
    code, out, err = run_cli(capsys, "plan", "--route", "O", "300,300", "--json")
    assert (code, err) == (EXIT_OK, "")
    result = json.loads(out)
    assert result["route"] == ["O", "300,300"]
    assert result["length"] == pytest.approx(471.0372, abs=5e-5)


def test_plan_plot_writes_a_png(capsys, tmp_path):
    target = tmp_path / "out.png"
    code, out, err = run_cli(capsys, "plan", "--route", "O", "A", "--plot", str(target))
    assert (code, err) == (EXIT_OK, "")
    assert "471.0372" in out
    assert out.splitlines()[-1] == f"figure written to {target}"
    data = target.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > 20_000  # a drawn scene, not an empty canvas


def test_plan_plot_with_json_keeps_stdout_one_object(capsys, tmp_path):
    target = tmp_path / "out.png"
    code, out, err = run_cli(capsys, "plan", "--route", "O", "A", "--plot", str(target), "--json")
    assert (code, err) == (EXIT_OK, "")
    assert set(json.loads(out)) == JSON_KEYS
    assert target.read_bytes()[:8] == PNG_SIGNATURE


# --------------------------------------------------------------------------
# Real processes: exit codes and no traceback end to end
# --------------------------------------------------------------------------


def test_process_plan_json():
    res = run_process("plan", "--route", "O", "B", "--json")
    assert (res.returncode, res.stderr) == (EXIT_OK, "")
    result = json.loads(res.stdout)
    assert set(result) == JSON_KEYS
    assert result["route"] == ["O", "B"]
    assert result["segments"][-1]["end"] == [100.0, 700.0]


@pytest.mark.parametrize(
    "case, code, message",
    [
        ("missing file", EXIT_INPUT, "absent.toml: file not found"),
        ("bad toml", EXIT_INPUT, "invalid TOML"),
        ("inside obstacle", EXIT_INPUT, "is inside obstacle 'block'"),
        ("unknown option", EXIT_INPUT, "unrecognized arguments: --frobnicate"),
        ("no path", EXIT_NO_PATH, "no collision-free path"),
    ],
)
def test_process_errors(tmp_path, case, code, message):
    good = write(tmp_path, BASE, "good.toml")
    argv = {
        "missing file": ["plan", "--scene", str(tmp_path / "absent.toml"), "--route", "P", "Q"],
        "bad toml": ["plan", "--scene", write(tmp_path, "bounds = [0, 0\n", "bad.toml"), "--route", "P", "Q"],
        "inside obstacle": ["plan", "--scene", good, "--route", "P", "50,50"],
        "unknown option": ["plan", "--scene", good, "--route", "P", "Q", "--frobnicate"],
        "no path": ["plan", "--scene", write(tmp_path, WALL, "wall.toml"), "--route", "P", "Q"],
    }[case]
    res = run_process(*argv, cwd=tmp_path)
    line = assert_one_line_error(res.returncode, res.stdout, res.stderr, code)
    assert message in line


def test_process_plan_imports_no_plotting_or_scipy():
    # Planning without --plot must not pay for matplotlib (nor scipy, which planning does not use).
    code = (
        "import sys, io, contextlib\n"
        "from arcpath.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    rc = main(['plan', '--route', 'O', 'B', '--json'])\n"
        "print(rc, sorted(m for m in ('matplotlib', 'scipy', 'pymunk', 'rerun') if m in sys.modules))\n"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], check=False, cwd=REPO, capture_output=True, text=True, timeout=60
    )
    assert res.stderr == ""
    assert res.stdout.strip() == "0 []"


def test_default_scene_is_the_seed_scene():
    from arcpath.commands.common import DEFAULT_SCENE

    assert DEFAULT_SCENE == SEED_SCENE and SEED_SCENE.is_file()


def test_negative_coordinates_are_route_points_not_options(capsys, tmp_path):
    scene = (
        'name = "neg"\nbounds = [-100.0, -100.0, 100.0, 100.0]\nclearance = 5.0\nmin_turn_radius = 5.0\nobstacles = []\n'
        "[points]\nO = [0.0, 0.0]\n"
    )
    code, out, err = run_cli(capsys, "plan", "--scene", write(tmp_path, scene), "--route", "-50,-20", "O", "--json")
    assert code == EXIT_OK, err
    data = json.loads(out)
    assert data["length"] == pytest.approx(math.hypot(50, 20))


def test_a_closed_pipe_ends_quietly():
    cmd = " ".join(arcpath_command()) + " plan --route O A B C O | head -n 1"
    proc = subprocess.run(cmd, shell=True, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.stdout.startswith("scene cumcm2012-d")
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr


def test_several_routes_share_one_figure_and_one_json_object(capsys, tmp_path):
    png = tmp_path / "three.png"
    code, out, err = run_cli(
        capsys, "plan", "--route", "O", "A", "--route", "O", "B", "--route", "O", "C", "--plot", str(png), "--json"
    )
    assert code == EXIT_OK, err
    data = json.loads(out)
    assert [p["route"] for p in data["plans"]] == [["O", "A"], ["O", "B"], ["O", "C"]]
    assert [round(p["length"], 4) for p in data["plans"]] == [471.0372, 853.7001, 1088.1952]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_interrupted_command_line_exits_at_once_after_flushing(monkeypatch):
    """Run as the process's command line, Ctrl-C ends the process with
    os._exit(130) after flushing stdout and stderr (the interpreter's teardown
    with rerun loaded waits 0.3-2 s, tests/test_faults.py); called with an
    argv (a library call, these tests) it returns 130 like any exit code."""
    import arcpath.cli as cli

    events = []

    class Stream:
        def __init__(self, name):
            self.name = name

        def write(self, text):
            events.append(("write", self.name))

        def flush(self):
            events.append(("flush", self.name))

    class Exited(Exception):
        pass

    def fake_exit(code):
        events.append(("exit", code))
        raise Exited

    def interrupted(args):
        print("partial kept", file=sys.stderr)
        raise KeyboardInterrupt

    parser = cli.build_parser()
    original = parser.parse_args

    def parse(argv):
        ns = original(argv)
        ns.run = interrupted
        return ns

    monkeypatch.setattr(cli, "build_parser", lambda: type("P", (), {"parse_args": staticmethod(parse)})())
    monkeypatch.setattr(cli.os, "_exit", fake_exit)
    monkeypatch.setattr(sys, "argv", ["arcpath", "plan", "--route", "O", "A"])
    monkeypatch.setattr(sys, "stdout", Stream("out"))
    monkeypatch.setattr(sys, "stderr", Stream("err"))
    with pytest.raises(Exited):
        cli.main()
    assert events[-3:] == [("flush", "out"), ("flush", "err"), ("exit", cli.EXIT_INTERRUPTED)]
    assert cli.EXIT_INTERRUPTED == 130
    events.clear()
    assert cli.main(["plan", "--route", "O", "A"]) == 130  # a library call returns
    assert ("exit", 130) not in events
