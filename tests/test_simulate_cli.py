"""``arcpath simulate`` and ``arcpath replay`` end to end, and the library
orchestration they share (:mod:`arcpath.session`): exit codes, strict JSON, the
recording each run writes (read back from the file), plots, Ctrl-C."""

from __future__ import annotations

import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from arcpath.controllers.params import PursuitParams
from arcpath.planner.errors import EXIT_INPUT, EXIT_OK, EXIT_RUN_NOT_CLEAN
from arcpath.planner.tolerances import SPEED_TOL
from arcpath.session import RecordingPathError, check_recording_path, json_safe, run_task
from arcpath.sim.params import SimParams
from arcpath.sim.recording import read_recording

from .common import run_arcpath, seed_scene, strict_json

RERUN_EXE = pathlib.Path(sys.executable).parent / "rerun"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
TOP_KEYS = {"scene", "route", "objective", "planned", "sim", "events", "rrd"}
SIM_KEYS = {
    "reached_goal",
    "time",
    "distance",
    "collisions",
    "rollovers",
    "clearance_violations",
    "min_clearance",
    "max_tracking_error",
    "steps",
    "wall_time",
}
#: A short task (36 u, ~7 s simulated): for the tests that need any run at all.
SHORT = ["--route", "O", "30,20"]


@pytest.fixture(scope="module")
def seed_run(tmp_path_factory):
    """``arcpath simulate --route O A --json --rrd tmp/x.rrd`` on the seed scene."""
    path = tmp_path_factory.mktemp("seed") / "x.rrd"
    rc, out, err = run_arcpath(["simulate", "--route", "O", "A", "--json", "--rrd", str(path)])
    return rc, out, err, path


@pytest.fixture(scope="module")
def seed_recording(seed_run):
    return read_recording(seed_run[3])


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory):
    """The commands of a controller that trusts its wheels scaled by 1.5: an
    overspeed, then a rollover that stops the run."""
    path = tmp_path_factory.mktemp("fast") / "fast.rrd"
    argv = ["simulate", "--route", "O", "A", "--json", "--speed-scale", "1.5", "--slip-allowance", "0"]
    rc, out, err = run_arcpath([*argv, "--rrd", str(path)])
    return rc, out, err, path


# -- the seed task, clean --------------------------------------------------------------------


def test_seed_task_exits_0_with_one_strict_json_object(seed_run):
    rc, out, err, path = seed_run
    assert rc == EXIT_OK, err
    assert err == ""
    assert len(out.strip().splitlines()) == 1
    data = strict_json(out)
    assert TOP_KEYS <= set(data)
    assert SIM_KEYS <= set(data["sim"])
    assert set(data["planned"]) == {"length", "time", "drive_time"}
    assert data["scene"] == "cumcm2012-d" and data["route"] == ["O", "A"] and data["objective"] == "length"
    assert data["rrd"] == str(path)
    for event in data["events"]:
        assert {"t", "kind", "position"} <= set(event) and len(event["position"]) == 2


def test_seed_task_matches_the_plan(seed_run):
    data = strict_json(seed_run[1])
    sim, planned = data["sim"], data["planned"]
    assert planned["length"] == pytest.approx(471.0372, abs=1e-3)
    assert sim["reached_goal"] is True
    assert abs(sim["time"] - planned["time"]) <= 0.02 * planned["time"]
    assert abs(sim["time"] / planned["drive_time"] - 1.0) <= 0.002  # the run takes what the plan says
    assert planned["drive_time"] > planned["time"]  # from rest, braking before each arc
    assert sim["collisions"] == sim["rollovers"] == sim["clearance_violations"] == 0
    assert sim["min_clearance"] >= 9.8 and sim["max_tracking_error"] <= 0.2
    assert [e["kind"] for e in data["events"]] == ["goal"]


def test_seed_recording_holds_the_run(seed_run, seed_recording):
    data = strict_json(seed_run[1])
    rec = seed_recording
    for entity in (
        "world/robot",
        "world/robot/heading",
        "world/plan",
        "world/obstacles/square_5",
        "world/points",
        "world/hazard",
        "world/bounds",
        "world/trail/00000",
        "metrics/speed",
        "metrics/speed_limit",
        "metrics/clearance",
        "metrics/cross_track_error",
        "plan/time",
        "events",
    ):
        assert rec.has(entity), entity
    steps = data["sim"]["steps"]
    t, xy = rec.positions("world/robot")
    assert t.size == rec.rows["/world/robot"] == steps
    # The last step, and the goal's instant located inside it (the wheels' stop).
    assert t[-1] - 1.0 / 240.0 <= data["sim"]["time"] <= t[-1] + 1e-6
    assert xy[-1] == pytest.approx(data["events"][-1]["position"], abs=1e-4)  # float32 in the file
    assert rec.static_scalar("plan/time") == pytest.approx(data["planned"]["time"], rel=1e-12)
    ts, speed = rec.scalars("metrics/speed")
    tl, limit = rec.scalars("metrics/speed_limit")
    assert speed.size == limit.size == steps and np.array_equal(ts, tl)
    assert np.all(speed <= limit + SPEED_TOL)
    assert speed.max() == pytest.approx(5.0, abs=1e-3)  # it does drive at v0 on the straights
    texts = [row.text for row in rec.texts("events")]
    assert [t.split()[0] for t in texts] == ["goal", "run"] and texts[-1].endswith("goal reached, clean")


def test_speed_check_fails_on_a_recording_that_overspeeds(fast_run):
    # the same assertion as above, on a run that does break the limit
    rec = read_recording(fast_run[3])
    _, speed = rec.scalars("metrics/speed")
    _, limit = rec.scalars("metrics/speed_limit")
    assert not np.all(speed <= limit + SPEED_TOL)


@pytest.mark.skipif(not RERUN_EXE.is_file(), reason="no rerun CLI in this environment")
def test_rerun_cli_verifies_a_simulate_recording(seed_run):
    res = subprocess.run(
        [str(RERUN_EXE), "rrd", "verify", str(seed_run[3])],
        check=False,
        env=dict(os.environ),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 0, res.stderr


# -- runs that are not clean ------------------------------------------------------------------


def test_rollover_run_exits_4_with_a_reason(fast_run):
    rc, out, err, _ = fast_run
    assert rc == EXIT_RUN_NOT_CLEAN
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("arcpath simulate: run not clean: rollover")
    data = strict_json(out)
    assert data["sim"]["reached_goal"] is False and data["sim"]["rollovers"] == 1
    assert data["sim"]["time"] < 0.5 * data["planned"]["time"]
    kinds = [e["kind"] for e in data["events"]]
    assert kinds == ["overspeed", "rollover"]
    # the overspeed happens on a straight: its infinite turn radius is null, not Infinity
    assert data["events"][0]["turn_radius"] is None
    assert data["events"][1]["speed"] > data["events"][1]["speed_limit"]


def test_rollover_is_in_the_recording(fast_run):
    rec = read_recording(fast_run[3])
    texts = [row for row in rec.texts("events") if row.text.startswith("rollover")]
    assert len(texts) == 1 and texts[0].level == "WARN"
    data = strict_json(fast_run[1])
    assert texts[0].t == pytest.approx(data["events"][1]["t"], abs=1e-6)
    _, _, values = rec.column("world/events", "Points3D:labels")
    assert "rollover" in values.to_pylist()


def test_library_run_without_turn_limits_rolls_over(tmp_path):
    scene = seed_scene()
    out = tmp_path / "noturn.rrd"
    task = run_task(
        scene,
        ["O", "A"],
        [scene.point("O"), scene.point("A")],
        "length",
        rrd_path=out,
        pursuit=PursuitParams(limit_turn_speed=False),
    )
    assert not task.clean and task.sim.rollovers == 1 and task.sim.end_reason == "rollover"
    assert task.recording == out and out.is_file()
    assert "rollover" in task.failure_reason()
    texts = [row.text for row in read_recording(out).texts("events")]
    assert any(t.startswith("rollover at t=") for t in texts)
    json.dumps(task.to_json(), allow_nan=False)


def test_keep_driving_after_a_rollover(tmp_path):
    rc, out, err = run_arcpath(
        ["simulate", "--route", "O", "A", "--json", "--no-rrd", "--no-turn-limit", "--no-stop-on-rollover"]
    )
    assert rc == EXIT_RUN_NOT_CLEAN
    data = strict_json(out)
    assert data["sim"]["reached_goal"] is True and data["sim"]["rollovers"] == 1
    assert "goal reached with 1 rollover" in err


# -- recording options ---------------------------------------------------------------------------


def test_no_rrd_writes_nothing_and_plot_writes_a_png(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run_arcpath(["simulate", *SHORT, "--no-rrd", "--plot", "run.png"])
    assert rc == EXIT_OK, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.png"]
    assert (tmp_path / "run.png").read_bytes()[:8] == PNG_SIGNATURE
    assert "recording: off" in out and "figure: run.png" in out
    import matplotlib.image

    height, width = matplotlib.image.imread(tmp_path / "run.png").shape[:2]
    assert width > 1200 and height > 600


def test_default_recording_goes_to_logs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run_arcpath(["simulate", *SHORT, "--progress"])
    assert rc == EXIT_OK, err
    files = list((tmp_path / "logs").iterdir())
    assert len(files) == 1
    name = files[0].name
    assert name.startswith("cumcm2012-d-O30_20-length-") and name.endswith("Z.rrd")
    assert f"recording: logs/{name}" in out
    assert "simulating [" in err and "100.0%" in err  # --progress forces the bar off a terminal
    assert read_recording(files[0]).rows["/world/robot"] > 0


def test_summary_compares_plan_and_run(tmp_path):
    rc, out, _ = run_arcpath(["simulate", *SHORT, "--rrd", str(tmp_path / "s.rrd")])
    assert rc == EXIT_OK
    assert "planned" in out and "simulated" in out and " % vs drive time)" in out and "drive time" in out
    assert "min clearance" in out and "max tracking error" in out and "real time" in out
    assert f"recording: {tmp_path / 's.rrd'}" in out


def test_unwritable_directory_fails_before_simulating(tmp_path, monkeypatch):
    import arcpath.session

    def boom(*args, **kwargs):
        raise AssertionError("simulated although the recording cannot be written")

    monkeypatch.setattr(arcpath.session, "simulate", boom)
    monkeypatch.setattr(arcpath.session.Planner, "plan", boom)
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    rc, out, err = run_arcpath(["simulate", *SHORT, "--rrd", str(blocker / "x.rrd")])
    assert rc == EXIT_INPUT and out == ""
    assert err.count("\n") == 1 and "not a directory" in err and str(blocker) in err
    rc, out, err = run_arcpath(["simulate", *SHORT, "--rrd", str(tmp_path / "x.txt")])
    assert rc == EXIT_INPUT and "ending in .rrd" in err


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="needs POSIX permissions and a non-root user")
def test_read_only_directory_fails_before_simulating(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        rc, _, err = run_arcpath(["simulate", *SHORT, "--rrd", str(ro / "x.rrd")])
    finally:
        ro.chmod(0o700)
    assert rc == EXIT_INPUT and "not writable" in err


def test_check_recording_path(tmp_path):
    assert check_recording_path(tmp_path / "new" / "dirs" / "x.rrd") == tmp_path / "new" / "dirs" / "x.rrd"
    assert not (tmp_path / "new").exists()  # checking creates nothing
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "d.rrd").mkdir()
    with pytest.raises(RecordingPathError, match="is a directory"):
        check_recording_path(tmp_path / "d.rrd")
    with pytest.raises(RecordingPathError, match="must end in .rrd"):
        check_recording_path(tmp_path / "x.rrd.txt")
    (tmp_path / "f").write_text("")
    with pytest.raises(RecordingPathError, match="not a directory") as err:
        check_recording_path(tmp_path / "f" / "g" / "x.rrd")
    assert err.value.exit_code == EXIT_INPUT


def test_json_safe_makes_strict_json():
    value = {
        "a": math.inf,
        "b": [1.0, -math.inf, math.nan],
        "c": (np.float64(2.5), np.int64(3)),
        "d": np.array([math.inf, 1.0]),
        "e": pathlib.Path("x.rrd"),
        "f": None,
        "g": True,
    }
    safe = json_safe(value)
    assert safe == {
        "a": None,
        "b": [1.0, None, None],
        "c": [2.5, 3],
        "d": [None, 1.0],
        "e": "x.rrd",
        "f": None,
        "g": True,
    }
    json.dumps(safe, allow_nan=False)
    with pytest.raises(ValueError):
        json.dumps(value["b"], allow_nan=False)  # what json_safe protects against
    with pytest.raises(TypeError):
        json_safe(object())


# -- Ctrl-C ------------------------------------------------------------------------------------------


class _InterruptOnSecondCall:
    def __init__(self):
        self.calls = 0

    def __call__(self, fraction, note=""):
        self.calls += 1
        if self.calls >= 2:
            raise KeyboardInterrupt


def test_interrupt_aborts_the_recording_under_a_partial_name(tmp_path):
    scene = seed_scene()
    final = tmp_path / "run.rrd"
    with pytest.raises(KeyboardInterrupt) as err:
        run_task(
            scene,
            ["O", "A"],
            [scene.point("O"), scene.point("A")],
            rrd_path=final,
            progress=_InterruptOnSecondCall(),
            sim_params=SimParams(progress_interval=0.0),
        )
    partial = tmp_path / "run.partial.rrd"
    assert err.value.partial_recording == partial
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.partial.rrd"]
    rec = read_recording(partial)
    assert rec.has("world/plan")
    assert any(row.level == "ERROR" and "interrupted" in row.text for row in rec.texts("events"))


def test_cli_interrupt_exits_130_and_says_where_the_partial_file_is(tmp_path, monkeypatch):
    import arcpath.progress

    monkeypatch.setattr(arcpath.progress.ProgressBar, "__call__", _InterruptOnSecondCall())
    final = tmp_path / "run.rrd"
    rc, out, err = run_arcpath(["simulate", "--route", "O", "A", "--rrd", str(final), "--progress"])
    assert rc == 130 and out == ""
    partial = tmp_path / "run.partial.rrd"
    assert partial.is_file() and not final.exists()
    assert err.strip().splitlines()[-1] == f"arcpath simulate: interrupted; partial recording kept at {partial}"


# -- replay --------------------------------------------------------------------------------------------


def test_replay_without_a_display_says_how(seed_run, monkeypatch):
    path = seed_run[3]
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    rc, out, err = run_arcpath(["replay", str(path)])
    assert rc == EXIT_INPUT and out == ""
    assert err.count("\n") == 1 and "no display" in err
    assert f"rerun {path}" in err and "--web-viewer" in err


def test_replay_rejects_missing_and_foreign_files(tmp_path):
    rc, _, err = run_arcpath(["replay", str(tmp_path / "missing.rrd")])
    assert rc == EXIT_INPUT and "no such recording" in err and err.count("\n") == 1
    png = tmp_path / "x.png"
    png.write_bytes(PNG_SIGNATURE)
    rc, _, err = run_arcpath(["replay", str(png)])
    assert rc == EXIT_INPUT and "ending in .rrd" in err
    fake = tmp_path / "fake.rrd"
    fake.write_bytes(PNG_SIGNATURE)
    rc, _, err = run_arcpath(["replay", str(fake)])
    assert rc == EXIT_INPUT and "not a Rerun recording" in err
    rc, _, err = run_arcpath(["replay", str(tmp_path)])
    assert rc == EXIT_INPUT and "is a directory" in err
