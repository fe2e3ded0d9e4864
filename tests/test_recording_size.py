"""Recordings grow linearly with the run: bytes per simulated second do not grow with its length.

Counted on the written files, not timed: the same motion recorded for 100 s
and for 400 s must cost about as many bytes per simulated second, on disk
and as the viewer holds it (the Arrow size of every chunk, what Rerun keeps
in memory). A recorder that logs the whole trail again at every update (the
old fleet recorder: 0.4 MB for 100 s, 5.8 MB for 400 s) fails by a factor
of about 3.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from rerun.chunk import RrdReader

from arcpath.planner.fleet import FleetParams, FleetRobot, plan_fleet
from arcpath.planner.geometry import Line, Path
from arcpath.planner.scene import Scene
from arcpath.sim.fleet import FleetRobotResult, FleetSimResult
from arcpath.sim.recording import STEP_KEYS, RunRecorder
from arcpath.sim.recording.fleet import record_fleet

#: Largest ratio allowed between the bytes per simulated second of a 400 s and a 100 s run.
GROWTH_RATIO = 1.25

SHORT, LONG = 100.0, 400.0  # s


#: Rerun may write config/analytics under HOME: each test gets its own (tests/conftest.py).
pytestmark = pytest.mark.usefixtures("private_home")


def arrow_bytes(path) -> int:
    """Bytes of every chunk of the recording as Arrow data: what the viewer holds in memory."""
    reader = RrdReader(path)
    return sum(chunk.to_record_batch().nbytes for chunk in reader.stream(store=reader.recordings()[0]))


def circling(t: np.ndarray, centre: tuple[float, float], radius: float, speed: float) -> dict[str, np.ndarray]:
    """A robot going round a circle at ``speed`` u/s: x, y (u), heading (rad)."""
    w = speed / radius
    return {
        "x": centre[0] + radius * np.cos(w * t),
        "y": centre[1] + radius * np.sin(w * t),
        "heading": w * t + math.pi / 2,
    }


def single_run(path, duration: float, rate: float = 240.0) -> None:
    """Record ``duration`` s of a robot circling at 240 Hz with the real recorder."""
    scene = Scene("size", (0.0, 0.0, 300.0, 300.0), 10.0, 10.0)
    t = np.arange(round(duration * rate)) / rate
    pose = circling(t, (150.0, 150.0), 100.0, 5.0)
    trace = {k: np.zeros(t.size) for k in STEP_KEYS}
    trace.update(t=t, speed=np.full(t.size, 5.0), speed_limit=np.full(t.size, 5.0), **pose)
    trace.update(turn_radius=np.full(t.size, 100.0), clearance=np.full(t.size, 40.0))
    trace.update(cross_track_error=0.01 * np.sin(t), wheel_left=np.full(t.size, 4.9), wheel_right=np.full(t.size, 5.1))
    rec = RunRecorder(path)
    rec.log_static(scene, Path((Line((50.0, 150.0), (250.0, 150.0)),)), 2.0, 40.0)
    for start in range(0, t.size, 2400):
        rec.log_steps({k: v[start : start + 2400] for k, v in trace.items()})
    rec.finish()


@pytest.fixture(scope="module")
def cross_plan():
    scene = Scene("open", (0.0, 0.0, 300.0, 300.0), 3.0, 3.0)
    robots = [
        FleetRobot("a", ("w", "e"), ((60.0, 150.0), (240.0, 150.0))),
        FleetRobot("b", ("s", "n"), ((150.0, 60.0), (150.0, 240.0))),
    ]
    return plan_fleet(scene, robots, 6.0, params=FleetParams(alternatives=0))


def fleet_result(duration: float, rate: float = 60.0) -> FleetSimResult:
    """Two robots circling for ``duration`` s, traced at the controller rate (what the fleet
    simulation hands the recorder), neither arriving."""
    t = np.arange(round(duration * rate)) / rate
    robots = []
    for name, centre in (("a", (100.0, 150.0)), ("b", (200.0, 150.0))):
        trace = {"t": t, **circling(t, centre, 40.0, 5.0), "speed": np.full(t.size, 5.0), "progress": 5.0 * t}
        robots.append(FleetRobotResult(name, False, float(t[-1]), 0, 0, 0, 20.0, 0.01, (), trace))
    d = np.hypot(robots[0].trace["x"] - robots[1].trace["x"], robots[0].trace["y"] - robots[1].trace["y"])
    return FleetSimResult(tuple(robots), 0, float(d.min()), float(t[-1]), {"t": t, "min_distance": d}, "schedule", 0.0)


def per_second(sizes: dict[float, int]) -> tuple[float, float]:
    return sizes[SHORT] / SHORT, sizes[LONG] / LONG


@pytest.mark.parametrize("measure", ["disk", "arrow"])
def test_a_single_run_costs_the_same_bytes_per_second_at_100_and_400_s(tmp_path, measure):
    sizes = {}
    for duration in (SHORT, LONG):
        path = tmp_path / f"single{duration:g}.rrd"
        single_run(path, duration)
        sizes[duration] = path.stat().st_size if measure == "disk" else arrow_bytes(path)
    short, long = per_second(sizes)
    assert long / short < GROWTH_RATIO, f"{short:.0f} B/s at {SHORT:g} s, {long:.0f} B/s at {LONG:g} s"


@pytest.mark.parametrize("measure", ["disk", "arrow"])
def test_a_fleet_run_costs_the_same_bytes_per_second_at_100_and_400_s(tmp_path, cross_plan, measure):
    sizes = {}
    for duration in (SHORT, LONG):
        path = record_fleet(tmp_path / f"fleet{duration:g}.rrd", cross_plan, fleet_result(duration))
        sizes[duration] = path.stat().st_size if measure == "disk" else arrow_bytes(path)
    short, long = per_second(sizes)
    assert long / short < GROWTH_RATIO, f"{short:.0f} B/s at {SHORT:g} s, {long:.0f} B/s at {LONG:g} s"
