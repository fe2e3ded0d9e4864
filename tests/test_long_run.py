"""A long run is announced before it starts, with its step count and how long it
will take (issue 22: a drive time of 47,285 s simulated silently for ever), and
the progress bar says how much time is left."""

from __future__ import annotations

import io
import json
import math

import pytest

import arcpath.progress
from arcpath.cli import main
from arcpath.commands import common
from arcpath.commands.common import LONG_RUN_SECONDS, SIM_STEPS_PER_SECOND, long_run_warning
from arcpath.progress import ProgressBar, format_duration
from arcpath.sim.params import SimParams


def test_the_warning_gives_the_steps_and_the_wall_time_above_the_stated_size():
    dt = SimParams().dt
    assert long_run_warning("simulate", LONG_RUN_SECONDS, dt) is None  # at the size: silent
    drive = 47_285.0  # the robot, wheel_max_speed 0.01 on the seed floor's O -> A
    w = long_run_warning("simulate", drive, dt)
    assert w is not None and "\n" not in w
    steps = math.ceil(drive / dt)
    assert f"{steps:,} physics steps" in w and "drive time 47,285 s" in w
    assert f"about {format_duration(steps / SIM_STEPS_PER_SECOND)} at {SIM_STEPS_PER_SECOND:,} steps/s" in w
    many = long_run_warning("simulate", drive, dt, runs=4, recording=True)
    assert many is not None and f"{4 * steps:,} physics steps" in many and "x 4 runs" in many
    assert "longer with the recording" in many


@pytest.mark.parametrize(
    "seconds, text", [(40.4, "40 s"), (119.0, "119 s"), (720.0, "12 min"), (11_520.0, "3.2 h"), (181_440.0, "2.1 days")]
)
def test_durations_read_in_a_readable_unit(seconds, text):
    assert format_duration(seconds) == text


def test_the_cli_announces_a_run_longer_than_the_stated_size(monkeypatch, capsys):
    """With the size lowered to 50 s, the seed floor's O -> A (96 s) is announced,
    once, on stderr, before the run, with its own step count; at the stated size it is not."""
    assert main(["simulate", "--route", "O", "A", "--no-rrd", "--json"]) == 0
    quiet = capsys.readouterr()
    assert "long run" not in quiet.err
    drive = json.loads(quiet.out)["planned"]["drive_time"]
    monkeypatch.setattr(common, "LONG_RUN_SECONDS", 50.0)
    assert main(["simulate", "--route", "O", "A", "--no-rrd", "--json"]) == 0
    err = capsys.readouterr().err
    assert err.count("long run") == 1 and err.count("\n") == 1
    assert f"{math.ceil(drive / SimParams().dt):,} physics steps" in err and "(more than 50 s)" in err


def test_the_progress_bar_shows_the_time_left_from_the_rate_so_far(monkeypatch):
    clock = {"t": 100.0}
    monkeypatch.setattr(arcpath.progress.time, "monotonic", lambda: clock["t"])
    out = io.StringIO()
    bar = ProgressBar("simulating", enabled=True, stream=out, interval=0.0, eta_after=2.0)
    clock["t"] = 101.0
    bar(0.1)
    assert "left" not in out.getvalue()  # too early to tell
    clock["t"] = 103.0
    bar(0.25)  # 3 s for a quarter: 9 s to go
    assert out.getvalue().rstrip().endswith("9 s left")
    clock["t"] = 110.0
    bar(1.0)
    assert out.getvalue().rstrip().endswith("10.0s")  # done: no time left shown
