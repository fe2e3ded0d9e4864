"""``--start-heading DEG`` on ``arcpath plan`` and ``arcpath simulate`` (issue 25):
degrees at the command line, radians in the library, the error contract."""

from __future__ import annotations

import json
import math

import pytest

from arcpath.cli import main
from arcpath.planner.checker import check_path
from arcpath.planner.errors import EXIT_INPUT, EXIT_NO_PATH, EXIT_OK
from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.scene_io import load_scene
from arcpath.scenes import bundled_scene_path


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    out, err = capsys.readouterr()
    return code, out, err


def _path(segments: list[dict]) -> Path:
    segs = []
    for s in segments:
        if s["type"] == "line":
            segs.append(Line(tuple(s["start"]), tuple(s["end"])))
        else:
            c = s["center"]
            a0 = math.atan2(s["start"][1] - c[1], s["start"][0] - c[0])
            sign = 1.0 if s["direction"] == "ccw" else -1.0
            segs.append(Arc(tuple(c), s["radius"], a0, sign * s["length"] / s["radius"]))
    return Path(tuple(segs))


def test_plan_start_heading_json(capsys):
    """45 deg from O to A: the JSON says so, and its segments leave O at 45 deg
    (checked by the independent checker, from the JSON alone)."""
    code, out, err = run_cli(capsys, "plan", "--route", "O", "A", "--start-heading", "45", "--json")
    assert (code, err) == (EXIT_OK, "")
    result = json.loads(out)
    assert result["start_heading_deg"] == pytest.approx(45.0)
    assert result["segments"][0]["type"] == "arc"
    scene = load_scene(bundled_scene_path())
    path = _path(result["segments"])
    assert check_path(path, scene, (scene.point("O"), scene.point("A")), start_heading=math.radians(45)).ok
    assert not check_path(path, scene, (), start_heading=math.radians(46)).ok
    assert result["length"] > 471.0372  # the free optimum leaves at 71.7 deg


def test_plan_without_heading_has_no_heading_key(capsys):
    code, out, _ = run_cli(capsys, "plan", "--route", "O", "A", "--json")
    assert code == EXIT_OK and "start_heading_deg" not in json.loads(out)


def test_plan_table_names_the_heading(capsys):
    code, out, _ = run_cli(capsys, "plan", "--route", "O", "A", "--start-heading", "60")
    assert code == EXIT_OK and "start heading 60 deg" in out.splitlines()[0]


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "north"])
def test_bad_heading_is_a_usage_error(capsys, value):
    code, out, err = run_cli(capsys, "plan", "--route", "O", "A", f"--start-heading={value}")
    assert code == EXIT_INPUT and out == ""
    assert "--start-heading" in err and "Traceback" not in err


def test_heading_with_no_path_is_exit_3_in_one_line(capsys):
    code, out, err = run_cli(capsys, "plan", "--route", "O", "A", "--start-heading", "200")
    assert (code, out) == (EXIT_NO_PATH, "")
    assert err.count("\n") == 1 and "heading 200 deg" in err and "leaves the floor" in err


def test_simulate_start_heading(capsys):
    """A short run from a pose facing away from the goal: the robot turns on
    the planned circle and reaches the goal cleanly."""
    code, out, err = run_cli(
        capsys, "simulate", "--route", "260,250", "300,300", "--start-heading", "200", "--no-rrd", "--json"
    )
    assert (code, err) == (EXIT_OK, "")
    result = json.loads(out)
    assert result["planned"]["start_heading_deg"] == pytest.approx(200.0)
    assert result["sim"]["reached_goal"] and result["sim"]["clean"]
    assert result["sim"]["max_tracking_error"] < 0.2


def test_simulate_heading_with_runs_is_refused(capsys):
    code, _, err = run_cli(capsys, "simulate", "--route", "O", "A", "--start-heading", "45", "--runs", "2")
    assert code == EXIT_INPUT and "--start-heading" in err


def test_pose_speed_bench_runs(capsys):
    """bench/pose_speed.py prints its table (two headings, one repeat; no timings asserted)."""
    import sys

    from .common import REPO

    sys.path.insert(0, str(REPO / "bench"))
    from pose_speed import main as bench_main

    assert bench_main(["--repeats", "1", "--headings", "2"]) == 0
    out = capsys.readouterr().out
    assert "| O -> A |" in out and "ratio" in out
