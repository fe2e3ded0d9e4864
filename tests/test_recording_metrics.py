"""Every recorded ``metrics/*`` series equals its trace column.

A real simulated run (the robot hugs a disc and a square's corners, so
clearance, turn radius and speed limit all vary) is recorded with the real
recorder, read back from the file, and every series is compared with the
run's own trace: same steps, same times, same values. A recorder that shifts,
scales, drops or swaps any series fails here.
"""

from __future__ import annotations

import numpy as np
import pytest

from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.sim import STEP_KEYS, SimParams, simulate
from arcpath.sim.recording import RunRecorder, read_recording

from .common import square_wrap_path

#: Series the recorder writes per step: every step key but the pose.
METRICS = tuple(k for k in STEP_KEYS if k not in ("t", "x", "y", "heading"))


#: Rerun may write config/analytics under HOME: each test gets its own (tests/conftest.py).
pytestmark = pytest.mark.usefixtures("private_home")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    scene = Scene(
        "metrics",
        (-50.0, -50.0, 300.0, 300.0),
        10.0,
        10.0,
        obstacles=(
            PolygonObstacle("square", ((100, 100), (120, 100), (120, 120), (100, 120))),
            CircleObstacle("disc", (60.0, 78.0), 2.0),
        ),
    )
    # Around three corners of the square at exactly 10 clearance, passing the disc at 12.
    path = square_wrap_path()
    out = tmp_path_factory.mktemp("rec") / "metrics.rrd"
    sim = SimParams(batch_steps=700)
    rec = RunRecorder(out)
    result = simulate(scene, path, sim=sim, recorder=rec)
    return result, read_recording(rec.finish()), sim


def test_the_run_exercises_every_series(recorded):
    r, _, _ = recorded
    tr = r.trace
    assert r.reached_goal and r.steps > 3000
    assert tr.clearance.min() < 10.1 and tr.clearance.max() > 20.0  # the corners and open floor
    assert np.ptp(tr.speed) > 2.0 and np.ptp(tr.speed_limit) > 2.0 and np.ptp(tr.wheel_left - tr.wheel_right) > 0.5
    assert tr.cross_track_error.max() > 0.0


@pytest.mark.parametrize("key", METRICS)
def test_every_metric_series_equals_its_trace_column(recorded, key):
    r, rec, sim = recorded
    t, values = rec.scalars(f"metrics/{key}")
    column = getattr(r.trace, key)
    if key == "turn_radius":  # capped for display, as documented
        column = np.minimum(column, sim.turn_radius_cap)
    assert len(values) == r.steps
    np.testing.assert_allclose(t, r.trace.t, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(values, column, rtol=1e-12, atol=1e-12)


def test_the_required_clearance_line_spans_the_run(recorded):
    r, rec, _ = recorded
    t, values = rec.scalars("metrics/clearance_required")
    assert values.tolist() == [10.0, 10.0]
    assert t == pytest.approx([r.trace.t[0], r.trace.t[-1]], abs=1e-9)
