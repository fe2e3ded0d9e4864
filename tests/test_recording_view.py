"""What a single run's recording shows, read back from the file: the limit lines under their
series, plot ranges fitted to the run, waypoint and outcome events, the plan summary, labels.

Synthetic traces are written with the real recorder (as in tests/test_recording.py); one
disturbed run of the seed task (the old ``--disturb`` help example, which rolls over at 23 s)
goes through :func:`arcpath.session.simulate_plan`.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from arcpath.planner.tolerances import TRACKING_TOL
from arcpath.sim.recording import RunRecorder, read_recording
from arcpath.sim.recording.writer import fmt_xy

from .test_recording import PLANNED_TIME, ROBOT_RADIUS, small_path, small_scene, synthetic_trace

ROUTE = (("A", (0.0, 0.0)), ("W", (30.0, 30.0)), ("B", (70.0, 60.0)))  # W lies on the path's north leg


#: Rerun may write config/analytics under HOME: each test gets its own (tests/conftest.py).
pytestmark = pytest.mark.usefixtures("private_home")


def record(path, trace, *, events=(), batch=700, outcome=None, **describe):
    rec = RunRecorder(path)
    if describe:
        rec.describe(**describe)
    rec.log_static(small_scene(), small_path(), ROBOT_RADIUS, PLANNED_TIME)
    pending = sorted(events, key=lambda e: e.t)
    n = trace["t"].size
    for start in range(0, n, batch):
        part = {k: v[start : start + batch] for k, v in trace.items()}
        rec.log_steps(part)
        while pending and pending[0].t <= part["t"][-1]:
            rec.log_event(pending.pop(0))
    if outcome is not None:
        rec.log_outcome(*outcome)
    return read_recording(rec.finish())


@pytest.fixture(scope="module")
def lap():
    """One lap of the small path (3000 steps at 60 Hz reach B at about 29 s)."""
    return synthetic_trace(small_path(), 1900)


def top(rec, view: str) -> float:
    return rec.view_settings[view]["ScalarAxis:range"][0][1]


def test_limit_lines_are_drawn_under_their_series(tmp_path, lap):
    """The viewer draws a plot's series in entity-path order, the last on top (seen on a
    screenshot): each limit is a ``limits/`` entity, listed and sorted before its series."""
    rec = record(tmp_path / "a.rrd", lap)
    for view, limit, series in (
        ("Speed vs limit (u/s)", "/limits/speed", "/metrics/speed"),
        ("Clearance (u)", "/limits/clearance", "/metrics/clearance"),
        ("Cross-track error (u)", "/limits/cross_track", "/metrics/cross_track_error"),
    ):
        contents = rec.view_settings[view]["ViewContents:query"]
        assert contents == [limit, series]
        assert sorted(contents) == contents  # path order: the limit first, under the series
    # the old layout plotted /metrics/speed_limit, which sorts after /metrics/speed: over it
    assert sorted(["/metrics/speed", "/metrics/speed_limit"])[-1] == "/metrics/speed_limit"


def test_the_speed_limit_line_is_the_limit_at_every_step(tmp_path, lap):
    rec = record(tmp_path / "a.rrd", lap)
    t_line, v_line = rec.scalars("limits/speed")
    # the line (straight between its points) equals the trace's limit at every step, from few points
    np.testing.assert_allclose(np.interp(lap["t"], t_line, v_line), lap["speed_limit"], atol=1e-8)
    assert len(t_line) < 0.2 * lap["t"].size
    _, _, policy = rec.column("limits/speed", "SeriesLines:aggregation_policy")
    assert policy.to_pylist()[-1] == 1  # Off: a sparse line must not be averaged with dense data
    t, v = rec.scalars("limits/cross_track")
    assert v.tolist() == [TRACKING_TOL] * 2 and t == pytest.approx([lap["t"][0], lap["t"][-1]])


def test_plots_are_fitted_to_the_run(tmp_path, lap):
    """An overspeed to 8 u/s, a clearance never under 60 u, a 0.003 u tracking error: every one
    shows on its plot, with its limit line."""
    trace = {k: v.copy() for k, v in lap.items()}
    trace["speed"][500:520] = 8.0
    trace["clearance"] = 60.0 + 30.0 * np.sin(0.05 * trace["t"]) ** 2
    trace["cross_track_error"] = 0.003 * np.abs(np.sin(trace["t"]))
    rec = record(tmp_path / "fit.rrd", trace)
    assert top(rec, "Speed vs limit (u/s)") >= 1.1 * 8.0  # 6.25 before: the overspeed was clipped
    clearance_top = top(rec, "Clearance (u)")
    assert clearance_top >= 1.25 * 60.0 and clearance_top <= 1.05 * 90.0  # 40 before: an empty plot
    assert top(rec, "Cross-track error (u)") == pytest.approx(1.25 * TRACKING_TOL)  # 2 before
    (lo, hi) = rec.view_settings["Wheels (u/s)"]["ScalarAxis:range"][0]
    wheels = np.concatenate([trace["wheel_left"], trace["wheel_right"]])
    assert lo <= min(0.0, wheels.min()) and wheels.max() <= hi <= 1.2 * wheels.max()
    # a clean lap keeps the fixed ranges that include the limits
    plain = record(tmp_path / "plain.rrd", lap)
    assert top(plain, "Speed vs limit (u/s)") == pytest.approx(1.25 * small_scene().speed.straight)
    assert top(plain, "Clearance (u)") == pytest.approx(4.0 * small_scene().clearance)


@pytest.mark.parametrize("batch", [97, 700, 1900])
def test_a_waypoint_event_at_the_nearest_approach(tmp_path, lap, batch):
    rec = record(tmp_path / "w.rrd", lap, batch=batch, route=ROUTE, objective="length")
    rows = [r for r in rec.texts("events") if r.text.startswith("waypoint")]
    d = np.hypot(lap["x"] - 30.0, lap["y"] - 30.0)
    k = int(np.argmin(d))  # the witness: the nearest step, by brute force
    assert len(rows) == 1 and rows[0].level == "INFO"
    assert rows[0].t == pytest.approx(lap["t"][k], abs=1e-9)
    assert "point=W" in rows[0].text and f"distance={d[k]:.4g}" in rows[0].text
    assert not rec.has("world/events")  # the route point is labelled already: no marker


def test_no_waypoint_event_without_a_route_or_off_it(tmp_path, lap):
    far = (("A", (0.0, 0.0)), ("X", (150.0, 100.0)), ("B", (70.0, 60.0)))
    for rec in (record(tmp_path / "a.rrd", lap), record(tmp_path / "b.rrd", lap, route=far)):
        assert not rec.has("events")  # nothing logged at all


def test_positions_have_no_negative_zero(tmp_path, lap):
    assert fmt_xy(-0.0001, -0.0) == "(0.000, 0.000)" and fmt_xy(-0.0006, 2.0) == "(-0.001, 2.000)"
    goal = SimpleNamespace(t=5.0, kind="goal", position=(-0.0002, -0.0), details={})
    (row,) = [r for r in record(tmp_path / "g.rrd", lap, events=[goal]).texts("events") if r.text.startswith("goal")]
    assert "(0.000, 0.000)" in row.text and "-0.000" not in row.text


def test_a_stopped_run_says_so_and_how_it_was_disturbed(tmp_path, lap):
    rollover = SimpleNamespace(t=20.0, kind="rollover", position=(30.0, 25.0), details={"speed": 5.2})
    rec = record(
        tmp_path / "s.rrd",
        lap,
        events=[rollover],
        route=ROUTE,
        objective="time",
        disturbance="`slip=0.05`, seed 1",
        outcome=(False, False, 20.0, "rollover: speed 5.2 u/s"),
    )
    last = rec.texts("events")[-1]
    assert last.level == "ERROR" and last.text == "run stopped at t=20.000 s: rollover: speed 5.2 u/s"
    summary = rec.column("plan/summary", "TextDocument:text")[2].to_pylist()[-1]
    for line in ("route: A -> W -> B", "objective: time", "disturbed: `slip=0.05`, seed 1", "outcome: run stopped"):
        assert line in summary, line
    clean = record(tmp_path / "c.rrd", lap, outcome=(True, True, 31.0, "goal reached, clean"))
    assert clean.texts("events")[-1].level == "INFO"
    assert "disturbed: no" in clean.column("plan/summary", "TextDocument:text")[2].to_pylist()[-1]


def test_the_worst_event_keeps_its_label_where_markers_crowd(tmp_path, lap):
    events = [
        SimpleNamespace(t=10.0 + i, kind="overspeed", position=(30.0, 10.0 + i), details={}) for i in range(4)
    ] + [SimpleNamespace(t=15.0, kind="rollover", position=(30.0, 13.5), details={})]
    rec = record(tmp_path / "l.rrd", lap, events=events)
    _, lengths, labels = rec.column("world/events", "Points3D:labels")
    last = labels.to_pylist()[-int(lengths[-1]) :]
    assert last == ["", "", "", "", "rollover"]  # within 8 u (4 % of 200 u) of it: unlabelled


def test_the_disturbed_seed_run_rolls_over_and_the_recording_says_so(tmp_path):
    from arcpath.commands.common import DEFAULT_SCENE, resolve_route
    from arcpath.planner.plan import Planner
    from arcpath.planner.scene_io import load_scene
    from arcpath.session import simulate_plan
    from arcpath.sim.disturb import parse_disturbance

    scene = load_scene(DEFAULT_SCENE)
    labels, points = resolve_route(scene, ["O", "A"])
    plan = Planner(scene).plan(points, labels=labels)
    disturbance = parse_disturbance("slip=0.05,push=50@0.2,pose=0.05/0.5deg", seed=1)
    task = simulate_plan(plan, rrd_path=tmp_path / "d.rrd", disturbance=disturbance)
    assert task.sim.end_reason == "rollover"
    rec = read_recording(task.recording)
    last = rec.texts("events")[-1]
    assert last.level == "ERROR" and last.text.startswith(f"run stopped at t={task.sim.time:.3f} s: rollover")
    summary = rec.column("plan/summary", "TextDocument:text")[2].to_pylist()[-1]
    assert "disturbed: `slip=0.05,push=50@0.2,pose=0.05/0.5deg`, seed 1" in summary
    assert "route: O -> A" in summary and "objective: length" in summary
    _, speed = rec.scalars("metrics/speed")
    _, clearance = rec.scalars("metrics/clearance")
    assert top(rec, "Speed vs limit (u/s)") >= speed.max()  # the overspeeds on the plot
    assert top(rec, "Clearance (u)") >= np.nanmin(clearance)  # the closest approach on the plot
    assert math.isfinite(np.nanmin(clearance))
