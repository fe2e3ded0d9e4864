"""sim/recording/: recordings written headless and checked by reading the file back."""

from __future__ import annotations

import datetime as dt
import itertools
import math
import os
import pathlib
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from shapely.geometry import LineString
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon as ShapelyPolygon

from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.profile import drive_time
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.speed import SpeedLaw, path_time
from arcpath.sim.recording import (
    STEP_KEYS,
    RecordingParams,
    ReplayError,
    RunRecorder,
    default_recording_path,
    read_recording,
    replay,
    sanitize_name,
    viewer_command,
)
from arcpath.sim.recording.blueprint import VIEW_NAMES
from arcpath.sim.recording.writer import HAZARD_Z, PLAN_Z, TRAIL_Z, layer_step

RERUN_EXE = pathlib.Path(sys.executable).parent / "rerun"
DT = 1.0 / 60.0  # s per physics step in the synthetic traces
ROBOT_RADIUS = 1.5  # u
PLANNED_TIME = 42.125  # s


#: Rerun may write config/analytics under HOME: each test gets its own (tests/conftest.py).
pytestmark = pytest.mark.usefixtures("private_home")


def small_scene() -> Scene:
    return Scene(
        name="unit box",
        bounds=(0.0, 0.0, 200.0, 120.0),
        clearance=10.0,
        min_turn_radius=10.0,
        speed=SpeedLaw(),
        points=(("A", (0.0, 0.0)), ("B", (70.0, 60.0))),
        obstacles=(
            PolygonObstacle("block/1", ((40.0, 20.0), (60.0, 20.0), (60.0, 40.0), (40.0, 40.0))),
            CircleObstacle("disc", (120.0, 80.0), 8.0),
            PolygonObstacle("..", ((150.0, 10.0), (170.0, 10.0), (160.0, 30.0))),
        ),
    )


def small_path() -> Path:
    # A at the origin, east 20, a left quarter turn of radius 10, north 40, then a right turn.
    return Path(
        (
            Line((0.0, 0.0), (20.0, 0.0)),
            Arc(center=(20.0, 10.0), radius=10.0, start_angle=-math.pi / 2, sweep=math.pi / 2),
            Line((30.0, 10.0), (30.0, 50.0)),
            Arc(center=(40.0, 50.0), radius=10.0, start_angle=math.pi, sweep=-math.pi / 2),
            Line((40.0, 60.0), (70.0, 60.0)),
        )
    )


def synthetic_trace(path: Path, n: int, *, margin: float = 0.9) -> dict[str, np.ndarray]:
    """``n`` steps driving ``path`` at ``margin`` times the local speed limit (laps repeat)."""
    law = SpeedLaw()
    t = np.arange(n) * DT
    s = 0.0
    out = {k: np.empty(n) for k in STEP_KEYS}
    for i in range(n):
        si = s % path.length
        k = path.curvature_at(si)
        radius = min(1e6, 1.0 / abs(k)) if k else 1e6
        limit = law.straight if k == 0 else law.turn_limit(radius)
        v = margin * limit
        x, y = path.point_at(si)
        out["t"][i] = t[i]
        out["x"][i], out["y"][i] = x, y
        out["heading"][i] = path.heading_at(si)
        out["speed"][i] = v
        out["turn_radius"][i] = radius
        out["speed_limit"][i] = limit
        out["cross_track_error"][i] = 0.05 * math.sin(0.3 * t[i])
        out["clearance"][i] = 12.0 + math.cos(0.1 * t[i])
        out["wheel_left"][i] = v * (1 - ROBOT_RADIUS * k)
        out["wheel_right"][i] = v * (1 + ROBOT_RADIUS * k)
        s += v * DT
    return out


def write_run(
    final: pathlib.Path,
    trace: dict[str, np.ndarray],
    *,
    events=(),
    batch: int = 1000,
    params: RecordingParams | None = None,
) -> pathlib.Path:
    rec = RunRecorder(final, recording_name="unit", params=params)
    rec.log_static(small_scene(), small_path(), ROBOT_RADIUS, PLANNED_TIME)
    n = trace["t"].size
    pending = sorted(events, key=lambda e: e.t)
    for start in range(0, n, batch):
        part = {k: v[start : start + batch] for k, v in trace.items()}
        rec.log_steps(part)
        while pending and pending[0].t <= part["t"][-1]:
            rec.log_event(pending.pop(0))
    return rec.finish()


ROLLOVER = SimpleNamespace(t=20.0, kind="rollover", position=(30.0, 25.0), details={"tilt_deg": 31.5, "wheel": "left"})


@pytest.fixture(scope="module")
def trace5000() -> dict[str, np.ndarray]:
    return synthetic_trace(small_path(), 5000)


@pytest.fixture(scope="module")
def run5000(tmp_path_factory, trace5000):
    out = tmp_path_factory.mktemp("run") / "logs" / "unit.rrd"
    path = write_run(out, trace5000, events=[ROLLOVER])
    return path, read_recording(path)


# --------------------------------------------------------------------------- content


def test_all_entities_present(run5000):
    _, rec = run5000
    expected = [
        "world",
        "world/bounds",
        "world/obstacles/block_1",
        "world/obstacles/disc",
        "world/obstacles/__",
        "world/hazard",
        "world/points",
        "world/plan",
        "plan/time",
        "plan/summary",
        "world/robot",
        "world/robot/heading",
        "world/trail/00000",
        "events",
        "world/events",
        "metrics/speed",
        "metrics/turn_radius",
        "metrics/speed_limit",
        "metrics/cross_track_error",
        "metrics/clearance",
        "metrics/wheel_left",
        "metrics/wheel_right",
        "metrics/clearance_required",
    ]
    missing = [e for e in expected if not rec.has(e)]
    assert missing == []
    # A style alone (logged statically for every series) is not data: each
    # per-step series holds one row per step.
    for e in expected:
        if e.startswith("metrics/") and e != "metrics/clearance_required":
            assert len(rec.scalars(e)[1]) == 5000, e
    assert rec.blueprints == 2  # one as the run starts, one fitted to it when it ends
    kinds = [v[0] for v in rec.views]
    assert kinds.count("3D") == 1 and kinds.count("TextLog") == 1 and kinds.count("TimeSeries") == 5
    assert kinds.count("TextDocument") == 1
    assert sorted(v[1] for v in rec.views) == sorted(VIEW_NAMES)
    assert ("3D", "Map", "/world") in rec.views
    assert rec.application_id == "arcpath"
    assert "Points3D:positions" in rec.components["/world/robot"]
    assert "Arrows3D:vectors" in rec.components["/world/robot/heading"]
    assert "TextLog:text" in rec.components["/events"]


def test_one_robot_position_per_step(run5000, trace5000):
    _, rec = run5000
    t, xy = rec.positions("world/robot")
    assert len(t) == 5000 == rec.rows["/world/robot"] == rec.time_points["/world/robot"]
    np.testing.assert_allclose(t, trace5000["t"], atol=1e-9)
    np.testing.assert_allclose(xy[:, 0], trace5000["x"], atol=1e-4)  # stored as float32
    np.testing.assert_allclose(xy[:, 1], trace5000["y"], atol=1e-4)
    # the robot's positions are scene coordinates on the map plane z = 0
    _, _, xyz = rec.column("world/robot", "Points3D:positions")
    assert np.all(xyz.flatten().to_numpy().reshape(-1, 3)[:, 2] == 0.0)
    # heading arrows start at the robot and point along the heading, in the plane, every
    # heading_stride steps and at the last step
    stride = RecordingParams().heading_stride
    at = np.unique(np.append(np.arange(0, 5000, stride), 4999))
    t_arrow, _, vec = rec.column("world/robot/heading", "Arrows3D:vectors")
    np.testing.assert_allclose(t_arrow, trace5000["t"][at], atol=1e-9)
    v3 = vec.flatten().to_numpy().reshape(-1, 3)
    assert np.all(v3[:, 2] == 0.0)
    v = v3[:, :2]
    heading = trace5000["heading"][at]
    np.testing.assert_allclose(np.arctan2(v[:, 1], v[:, 0]), np.arctan2(np.sin(heading), np.cos(heading)), atol=1e-5)
    _, _, origins = rec.column("world/robot/heading", "Arrows3D:origins")
    np.testing.assert_allclose(origins.flatten().to_numpy().reshape(-1, 3)[:, :2], xy[at], atol=1e-4)


def test_speed_never_exceeds_limit_in_file(run5000, trace5000):
    _, rec = run5000
    t, speed = rec.scalars("metrics/speed")
    t2, limit = rec.scalars("metrics/speed_limit")
    assert len(speed) == len(limit) == 5000
    np.testing.assert_array_equal(t, t2)
    # The file holds the trace's own values (driven at 0.9 x the limit), so a
    # recorder that raised the speed or lowered the limit would fail here.
    np.testing.assert_allclose(speed, trace5000["speed"], rtol=1e-12)
    np.testing.assert_allclose(limit, trace5000["speed_limit"], rtol=1e-12)
    assert np.all(speed <= limit)
    assert limit.min() == pytest.approx(2.5)  # the radius-10 arcs
    assert limit.max() == pytest.approx(5.0)


def test_speed_check_catches_an_overspeed_step(tmp_path, trace5000):
    broken = {k: v[:1200].copy() for k, v in trace5000.items()}
    broken["speed"][777] = broken["speed_limit"][777] + 0.01
    rec = read_recording(write_run(tmp_path / "bad.rrd", broken))
    _, speed = rec.scalars("metrics/speed")
    _, limit = rec.scalars("metrics/speed_limit")
    assert np.flatnonzero(speed > limit).tolist() == [777]


def test_rollover_event_logged(run5000):
    _, rec = run5000
    rows = rec.texts("events")
    assert len(rows) == 1
    (row,) = rows
    assert row.level == "WARN"
    assert row.t == pytest.approx(ROLLOVER.t, abs=1e-9)
    assert row.text.startswith("rollover")
    assert "tilt_deg=31.5" in row.text and "wheel=left" in row.text
    t, xy = rec.positions("world/events")
    assert t.tolist() == pytest.approx([ROLLOVER.t])
    np.testing.assert_allclose(xy[0], ROLLOVER.position)


def test_static_scene_and_plan(run5000):
    _, rec = run5000
    assert rec.static_scalar("plan/time") == pytest.approx(PLANNED_TIME)
    scene, path = small_scene(), small_path()
    # planned path: every drawn point on the path, spacing <= 0.5 u, both ends included
    (_, strips) = rec.strips("world/plan")
    (plan,) = strips[-1]
    np.testing.assert_allclose(plan[0], path.start, atol=1e-5)
    np.testing.assert_allclose(plan[-1], path.end, atol=1e-5)
    assert np.max(np.hypot(*np.diff(plan, axis=0).T)) <= 0.5 + 1e-6
    dense = LineString(path.sample(0.01))
    assert max(dense.distance(ShapelyPoint(p)) for p in plan) < 1e-4  # drawn points lie on the path
    mid = np.array([path.point_at(s) for s in np.linspace(0, path.length, 200)])
    drawn = LineString(plan)
    assert max(drawn.distance(ShapelyPoint(p)) for p in mid) < 0.005  # chord sag of 0.5 u on r=10: 0.003 u
    # circle obstacle drawn closed, on its radius, finely
    (_, strips) = rec.strips("world/obstacles/disc")
    (ring,) = strips[-1]
    np.testing.assert_allclose(ring[0], ring[-1])
    np.testing.assert_allclose(np.hypot(ring[:, 0] - 120.0, ring[:, 1] - 80.0), 8.0, atol=1e-4)
    assert np.max(np.hypot(*np.diff(ring, axis=0).T)) <= 0.5 + 1e-6
    # polygon obstacle drawn closed through its vertices
    (_, strips) = rec.strips("world/obstacles/block_1")
    (poly,) = strips[-1]
    np.testing.assert_allclose(poly[:-1], scene.obstacle("block/1").vertices)
    np.testing.assert_allclose(poly[0], poly[-1])
    # hazard outlines lie at the clearance from the obstacles
    (_, strips) = rec.strips("world/hazard")
    shapes = [
        ShapelyPolygon(ob.vertices)
        if isinstance(ob, PolygonObstacle)
        else ShapelyPoint(ob.center).buffer(ob.radius, quad_segs=256)
        for ob in scene.obstacles
    ]
    for strip in strips[-1]:
        dist = [min(s.distance(ShapelyPoint(p)) for s in shapes) for p in strip]
        np.testing.assert_allclose(dist, scene.clearance, atol=0.05)
    # labelled route points
    _, _, labels = rec.column("world/points", "Points3D:labels")
    assert labels.to_pylist() == ["A", "B"]


def test_map_is_upright_in_scene_coordinates(run5000):
    """The map is a z-up 3D space seen from straight above the floor's centre, +y up on screen:
    no flip transform, so the viewer's readout is the scene's coordinates."""
    _, rec = run5000
    t, _, axes = rec.column("world", "ViewCoordinates:xyz")
    assert np.isnan(t).all()  # static
    assert axes.to_pylist()[-1] == list(rr_right_hand_z_up())
    assert not any("Transform3D" in c for c in rec.components["/world"])
    eye = rec.view_settings["Map"]
    xmin, ymin, xmax, ymax = small_scene().bounds
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    (pos,), (target,) = eye["EyeControls3D:position"], eye["EyeControls3D:look_target"]
    (up,) = eye["EyeControls3D:eye_up"]
    assert target == pytest.approx([cx, cy, 0.0])
    assert pos[:2] == pytest.approx([cx, cy]) and pos[2] > max(xmax - xmin, ymax - ymin)  # high enough for the floor
    assert up == pytest.approx([0.0, 1.0, 0.0])
    # the route points lie on the z = 0 plane; the plan just under it, the trail under the plan
    _, _, points = rec.column("world/points", "Points3D:positions")
    assert np.all(points.flatten().to_numpy().reshape(-1, 3)[:, 2] == 0.0)
    _, _, plan = rec.column("world/plan", "LineStrips3D:strips")
    step = layer_step(small_scene().bounds)
    assert step >= 1e-3 * 200.0
    plan_z = plan.flatten().flatten().to_numpy().reshape(-1, 3)[:, 2]
    np.testing.assert_allclose(plan_z, PLAN_Z * step, rtol=1e-6)
    _, _, trail = rec.column("world/trail/00000", "LineStrips3D:strips")
    trail_z = trail.flatten().flatten().to_numpy().reshape(-1, 3)[:, 2]
    np.testing.assert_allclose(trail_z, TRAIL_Z * step, rtol=1e-6)
    _, _, hazard = rec.column("world/hazard", "LineStrips3D:strips")
    hazard_z = hazard.flatten().flatten().to_numpy().reshape(-1, 3)[:, 2]
    np.testing.assert_allclose(hazard_z, HAZARD_Z * step, rtol=1e-6)
    assert HAZARD_Z < PLAN_Z < TRAIL_Z < 0  # the robot (z = 0) over the trail over the plan over the hazard


def test_the_static_scene_comes_first_in_the_file(run5000):
    """A viewer reading the file as it streams in gets the upright map, the obstacles, the plan and the
    styles before any step: every static chunk but the later trail segments' styles precedes the first
    temporal one, and each trail segment's style precedes its rows."""
    _, rec = run5000
    order = [(e, st) for e, st in rec.chunk_order if e != "/__properties"]
    first_step = next(i for i, (_, st) in enumerate(order) if not st)
    late_static = {e for e, st in order[first_step:] if st}
    # later static chunks: the trail pieces' styles, and the summary again with the run's outcome
    assert all(e.startswith("/world/trail/") or e == "/plan/summary" for e in late_static), late_static
    early = {e for e, st in order[:first_step]}
    assert {"/world", "/world/obstacles/disc", "/world/plan", "/world/robot", "/plan/summary"} <= early
    assert {"/metrics/speed", "/plots/turn_radius_log10"} <= early  # the series styles
    for ent in {e for e, _ in order if e.startswith("/world/trail/")}:
        kinds = [st for e, st in order if e == ent]
        assert kinds[0] is True and kinds.count(True) == 1, ent


def rr_right_hand_z_up() -> tuple[int, int, int]:
    """Rerun's ViewCoordinates codes for RIGHT_HAND_Z_UP (+x right, +y forward, +z up):
    Up=1, Down=2, Right=3, Left=4, Forward=5, Back=6."""
    return (3, 5, 1)


def test_time_series_show_the_whole_run_on_fixed_ranges(run5000):
    _, rec = run5000
    scene = small_scene()
    series = [name for kind, name, _ in rec.views if kind == "TimeSeries"]
    assert len(series) == 5
    for name in series:
        view = rec.view_settings[name]
        # the visible time range is the whole sim_time timeline, both ends unbounded (no cursor window)
        assert view["VisibleTimeRanges:ranges"] == [{"timeline": "sim_time", "range": {"start": None, "end": None}}]
        assert view["TimeAxis:view_range"] == [{"start": None, "end": None}]
        ((lo, hi),) = view["ScalarAxis:range"]
        assert lo <= 0.0 < hi, name
        assert view["PlotLegend:visible"] == [True]

    def top(name: str) -> float:
        return rec.view_settings[name]["ScalarAxis:range"][0][1]

    assert top("Speed vs limit (u/s)") > scene.speed.straight  # the speed limit's top is on the plot
    assert top("Clearance (u)") > scene.clearance  # so is the required clearance
    assert top("Turn radius (log10 u)") > 3.0  # log10 of the 1000 u cap on straights
    assert rec.view_settings["Turn radius (log10 u)"]["ScalarAxis:range"][0][0] <= math.log10(10.0)  # the arcs


def test_turn_radius_plot_is_log10_of_the_metric(run5000, trace5000):
    _, rec = run5000
    t, radius = rec.scalars("metrics/turn_radius")
    t2, log_radius = rec.scalars("plots/turn_radius_log10")
    np.testing.assert_array_equal(t, t2)
    np.testing.assert_allclose(radius, trace5000["turn_radius"])  # the data series is kept as it was
    np.testing.assert_allclose(log_radius, np.log10(trace5000["turn_radius"]), rtol=1e-12)


def test_event_levels_and_markers(tmp_path, trace5000):
    events = [
        SimpleNamespace(t=5.0, kind="clearance", position=(10.0, 1.0), details={"clearance": 9.5}),
        SimpleNamespace(t=8.0, kind="collision", position=(20.0, 2.0), details={"obstacle": "block/1"}),
        SimpleNamespace(t=11.0, kind="goal", position=(70.0, 60.0), details={"distance_to_end": 0.01}),
    ]
    rec = read_recording(write_run(tmp_path / "ev.rrd", {k: v[:3000] for k, v in trace5000.items()}, events=events))
    levels = {row.text.split(" ")[0]: row.level for row in rec.texts("events")}
    assert levels == {"clearance": "WARN", "collision": "ERROR", "goal": "INFO"}
    # the goal is a labelled route point already: markers only for the problems
    t, lengths, labels = rec.column("world/events", "Points3D:labels")
    assert t.tolist() == [5.0, 8.0] and lengths.tolist() == [1, 2]
    assert labels.to_pylist() == ["clearance", "clearance", "collision"]


def test_plan_summary_in_a_text_view(run5000):
    _, rec = run5000
    assert ("TextDocument", "Plan", "/plan/summary") in rec.views
    _, _, text = rec.column("plan/summary", "TextDocument:text")
    summary = text.to_pylist()[-1]  # the last one logged (with the outcome) is the one shown
    assert f"planned time: {PLANNED_TIME:.4f} s" in summary
    assert f"path length: {small_path().length:.4f} u" in summary
    # the drive time of the scene's robot (planner.profile), longer than the speed law's time: it starts
    # and stops at rest and accelerates at a finite rate
    scene = small_scene()
    drive = drive_time(small_path(), scene.speed, scene.robot)
    assert drive > path_time(small_path(), scene.speed)
    assert f"drive time: {drive:.4f} s" in summary
    assert rec.static_scalar("plan/drive_time") == pytest.approx(drive, rel=1e-12)


#: Backgrounds of Rerun 0.41's views: dark theme (measured on a screenshot) and light theme (taken as
#: white, the hardest case for light colours).
DARK_BG, LIGHT_BG = (13, 13, 13), (255, 255, 255)


def contrast(rgb_a, rgb_b) -> float:
    """WCAG 2 contrast ratio of two sRGB colours (1 to 21)."""

    def luminance(rgb):
        c = np.asarray(rgb[:3], dtype=float) / 255.0
        lin = np.where(c <= 0.03928, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
        return float(lin @ [0.2126, 0.7152, 0.0722])

    hi, lo = sorted((luminance(rgb_a), luminance(rgb_b)), reverse=True)
    return (hi + 0.05) / (lo + 0.05)


def over(rgba, bg) -> tuple[float, float, float]:
    """``rgba`` composited over the opaque ``bg``."""
    a = rgba[3] / 255.0
    return tuple(a * c + (1 - a) * b for c, b in zip(rgba[:3], bg))


def test_contrast_witness():
    assert contrast((0, 0, 0), (255, 255, 255)) == pytest.approx(21.0)
    assert contrast((119, 119, 119), (255, 255, 255)) == pytest.approx(4.48, abs=0.01)  # the WCAG grey


def test_every_colour_reads_on_both_themes(run5000):
    """Every colour in the file (map and plots) stands out from both themes' backgrounds:
    contrast >= 2 for the opaque ones, >= 1.3 for the translucent trail halo."""
    _, rec = run5000
    seen = {}
    for ent, comps in rec.components.items():
        for comp in (c for c in comps if c.endswith(":colors")):
            _, _, packed = rec.column(ent, comp)
            for u in packed.to_pylist():
                seen[(ent, u)] = ((u >> 24) & 255, (u >> 16) & 255, (u >> 8) & 255, u & 255)
    assert any(e == "/world/robot" for e, _ in seen) and any(e.startswith("/metrics/") for e, _ in seen)
    assert len(seen) >= 15
    weak = []
    for (ent, _), rgba in sorted(seen.items()):
        need = 2.0 if rgba[3] == 255 else 1.3
        for bg in (DARK_BG, LIGHT_BG):
            if contrast(over(rgba, bg), bg) < need:
                weak.append((ent, rgba, bg))
    assert weak == []
    # the old route-point colour (near black) is what this check is for
    assert contrast((20, 20, 20), DARK_BG) < 2.0


def test_trail_follows_the_run(run5000, trace5000):
    _, rec = run5000
    trail = sorted(e for e in rec.entities if e.startswith("/world/trail/"))
    params = RecordingParams()
    kept = np.arange(0, 5000, params.trail_stride)  # every 5th step, then the last one
    xy = np.column_stack([trace5000["x"], trace5000["y"]])
    expected = np.vstack([xy[kept], xy[-1:]])
    assert len(trail) == math.ceil((len(expected) - 1) / params.trail_segment_points)
    joined = []
    for ent in trail:
        t, rows = rec.strips(ent)
        assert np.all(np.diff(t) > 0)
        last = rows[-1][0]
        assert all(len(r) == 1 for r in rows)
        for a, b in itertools.pairwise(rows):  # each row extends the previous one
            np.testing.assert_allclose(b[0][: len(a[0])], a[0])
        if joined:
            np.testing.assert_allclose(last[0], joined[-1])  # segments join end to start
            last = last[1:]
        joined.extend(last)
    joined = np.asarray(joined)
    np.testing.assert_allclose(joined, expected, atol=1e-4)
    # no trail row is bigger than a segment
    assert max(len(rec.strips(e)[1][-1][0]) for e in trail) <= params.trail_segment_points + 1


# --------------------------------------------------------------------------- files


def test_finish_leaves_only_the_final_file(run5000):
    path, _ = run5000
    assert path.name == "unit.rrd"
    assert sorted(p.name for p in path.parent.iterdir()) == ["unit.rrd"]


def test_abort_leaves_a_readable_partial_file(tmp_path, trace5000):
    final = tmp_path / "run.rrd"
    rec = RunRecorder(final)
    rec.log_static(small_scene(), small_path(), ROBOT_RADIUS, PLANNED_TIME)
    rec.log_steps({k: v[:1500] for k, v in trace5000.items()})
    assert rec.temp_path.exists() and rec.temp_path.parent == tmp_path
    out = rec.abort("controller diverged")
    assert out == tmp_path / "run.partial.rrd"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.partial.rrd"]
    back = read_recording(out)
    assert back.rows["/world/robot"] == 1500
    (row,) = back.texts("events")
    assert row.level == "ERROR" and "controller diverged" in row.text
    assert row.t == pytest.approx(trace5000["t"][1499])
    with pytest.raises(RuntimeError, match="closed"):
        rec.log_steps({k: v[1500:1600] for k, v in trace5000.items()})
    with pytest.raises(RuntimeError, match="aborted"):
        rec.finish()


def test_context_manager_aborts_on_exception_and_reraises(tmp_path, trace5000):
    final = tmp_path / "ctx.rrd"
    with pytest.raises(ZeroDivisionError):
        with RunRecorder(final) as rec:
            rec.log_static(small_scene(), small_path(), ROBOT_RADIUS, PLANNED_TIME)
            rec.log_steps({k: v[:10] for k, v in trace5000.items()})
            raise ZeroDivisionError("division by zero")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ctx.partial.rrd"]
    assert "ZeroDivisionError" in read_recording(tmp_path / "ctx.partial.rrd").texts()[0].text
    with RunRecorder(tmp_path / "ok.rrd") as rec:
        rec.log_static(small_scene(), small_path(), ROBOT_RADIUS, PLANNED_TIME)
        rec.log_steps({k: v[:10] for k, v in trace5000.items()})
    assert (tmp_path / "ok.rrd").is_file()
    assert rec.finish() == tmp_path / "ok.rrd"  # idempotent


@pytest.mark.skipif(not RERUN_EXE.is_file(), reason="no rerun CLI in this environment")
def test_rerun_cli_verifies_the_file(run5000, tmp_path):
    path, _ = run5000
    env = dict(os.environ)
    res = subprocess.run(
        [str(RERUN_EXE), "rrd", "verify", str(path)], env=env, capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 0, res.stderr
    broken = tmp_path / "broken.rrd"
    broken.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    res = subprocess.run(
        [str(RERUN_EXE), "rrd", "verify", str(broken)], env=env, capture_output=True, text=True, timeout=60
    )
    assert res.returncode != 0


def test_23000_steps_stay_under_20_mb(tmp_path):
    # a cheap synthetic trace: a slow circle, 23,000 steps
    n = 23_000
    t = np.arange(n) * DT
    trace = {
        "t": t,
        "x": 50 + 30 * np.cos(0.05 * t),
        "y": 50 + 30 * np.sin(0.05 * t),
        "heading": 0.05 * t + math.pi / 2,
        "speed": np.full(n, 1.5),
        "turn_radius": np.full(n, 30.0),
        "speed_limit": np.full(n, 5.0),
        "cross_track_error": 0.01 * np.sin(t),
        "clearance": 15 + np.sin(0.01 * t),
        "wheel_left": np.full(n, 1.4),
        "wheel_right": np.full(n, 1.6),
    }
    path = write_run(tmp_path / "big.rrd", trace)
    size = path.stat().st_size
    assert size < 20e6, f"{size / 1e6:.1f} MB"
    assert read_recording(path).rows["/world/robot"] == n


# --------------------------------------------------------------------------- bad input


def test_log_steps_rejects_bad_batches(tmp_path, trace5000):
    rec = RunRecorder(tmp_path / "bad.rrd")
    part = {k: v[:100] for k, v in trace5000.items()}
    with pytest.raises(RuntimeError, match="log_static"):
        rec.log_steps(part)
    rec.log_static(small_scene(), small_path(), ROBOT_RADIUS, PLANNED_TIME)
    with pytest.raises(ValueError, match="missing keys.*clearance"):
        rec.log_steps({k: v for k, v in part.items() if k != "clearance"})
    with pytest.raises(ValueError, match="'speed' has 99 values"):
        rec.log_steps({**part, "speed": part["speed"][:99]})
    with pytest.raises(ValueError, match="non-decreasing"):
        rec.log_steps({**part, "t": part["t"][::-1].copy()})
    with pytest.raises(ValueError, match="'x' must be finite"):
        rec.log_steps({**part, "x": np.where(np.arange(100) == 3, np.nan, part["x"])})
    rec.log_steps(part)
    with pytest.raises(ValueError, match="before the previous batch"):
        rec.log_steps(part)
    with pytest.raises(ValueError, match="robot_radius"):
        rec.log_static(small_scene(), small_path(), 0.0, PLANNED_TIME)
    with pytest.raises(ValueError, match="planned_time"):
        rec.log_static(small_scene(), small_path(), 1.0, math.inf)
    rec.finish()
    assert read_recording(tmp_path / "bad.rrd").rows["/world/robot"] == 100


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"plan_step": 0.0}, "plan_step"),
        ({"circle_step": math.nan}, "circle_step"),
        ({"trail_stride": 0}, "trail_stride"),
        ({"trail_segment_points": 2.5}, "trail_segment_points"),
        ({"trail_update_points": 10, "trail_segment_points": 5}, "trail_update_points"),
        ({"heading_length": -1.0}, "heading_length"),
        ({"block_seconds": 0.0}, "block_seconds"),
        ({"block_seconds": math.inf}, "block_seconds"),
    ],
)
def test_recording_params_checks(kwargs, message):
    with pytest.raises(ValueError, match=message):
        RecordingParams(**kwargs)


# --------------------------------------------------------------------------- names and replay


def test_default_recording_path():
    now = dt.datetime(2026, 3, 4, 5, 6, 7, tzinfo=dt.UTC)
    p = default_recording_path("logs", "cumcm2012", ["O", "A", "B"], "time", now=now)
    assert p == pathlib.Path("logs/cumcm2012-OAB-time-20260304T050607Z.rrd")
    tz = dt.timezone(dt.timedelta(hours=8))
    p = default_recording_path(
        pathlib.Path("/x/logs"),
        "../../etc/passwd",
        ["a/b", "c d"],
        "len\\gth",
        now=dt.datetime(2026, 3, 4, 13, 6, 7, tzinfo=tz),
    )
    assert p.parent == pathlib.Path("/x/logs")
    assert p.name == ".._.._etc_passwd-a_bc_d-len_gth-20260304T050607Z.rrd"
    assert "/" not in p.name and "\\" not in p.name
    naive = default_recording_path("logs", "s", [], "o", now=dt.datetime(2026, 1, 2, 3, 4, 5))
    assert naive.name == "s-_-o-20260102T030405Z.rrd"


def test_sanitize_name():
    assert sanitize_name("ok_name-1.5") == "ok_name-1.5"
    assert sanitize_name("a/b\\c:d e") == "a_b_c_d_e"
    assert sanitize_name("..") == "__"
    assert sanitize_name("") == "_"
    assert sanitize_name("障碍") == "__"


def test_replay_without_display_says_how(tmp_path, monkeypatch, run5000):
    path, _ = run5000
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ReplayError) as err:
        replay(path)
    msg = str(err.value)
    assert f"rerun {path}" in msg and "--web-viewer" in msg
    assert err.value.exit_code == 2
    with pytest.raises(ReplayError, match="no such recording"):
        replay(tmp_path / "missing.rrd", web=True)


def test_has_vulkan_looks_for_driver_manifests(tmp_path, monkeypatch):
    from arcpath.sim.recording import look as look_module

    monkeypatch.setattr(look_module, "VULKAN_ICD_GLOBS", (str(tmp_path / "icd.d" / "*.json"),))
    assert look_module.has_vulkan() is False
    (tmp_path / "icd.d").mkdir()
    (tmp_path / "icd.d" / "lvp_icd.x86_64.json").write_text("{}")
    assert look_module.has_vulkan() is True


def test_look_refuses_what_it_cannot_show(tmp_path, monkeypatch, run5000):
    from arcpath.sim.recording import look as look_module

    with pytest.raises(ReplayError, match="no such recording"):
        look_module.look(tmp_path / "missing.rrd")
    monkeypatch.setattr(look_module, "has_vulkan", lambda: False)
    with pytest.raises(ReplayError, match="no Vulkan driver"):
        look_module.look(run5000[0], executable=sys.executable)  # refused before anything is started
    monkeypatch.setattr(look_module, "rerun_executable", lambda: None)
    with pytest.raises(ReplayError, match="viewer is not installed"):
        look_module.look(run5000[0])


def test_viewer_command():
    assert viewer_command("a.rrd", executable="/bin/rerun") == ["/bin/rerun", "a.rrd"]
    assert viewer_command("a.rrd", web=True, executable="/bin/rerun") == ["/bin/rerun", "a.rrd", "--web-viewer"]


@pytest.mark.parametrize("n, batch", [(1000, 1000), (1001, 333), (1006, 7), (7, 1000), (1, 1)])
def test_trail_ends_at_the_last_step_whatever_the_batching(tmp_path, n, batch):
    params = RecordingParams(trail_stride=5, trail_update_points=4, trail_segment_points=200)
    trace = synthetic_trace(small_path(), n)
    rec = read_recording(write_run(tmp_path / "r.rrd", trace, batch=batch, params=params))
    trail = sorted(e for e in rec.entities if e.startswith("/world/trail/"))
    assert rec.rows["/world/robot"] == n
    if n == 1:
        assert trail == []  # one point is no polyline
        return
    pts = []
    for ent in trail:
        _t, rows = rec.strips(ent)
        strip = rows[-1][0]
        assert len(strip) <= params.trail_segment_points + 1
        pts.extend(strip if not pts else strip[1:])
    xy = np.column_stack([trace["x"], trace["y"]])
    kept = np.arange(0, n, params.trail_stride)
    expected = xy[kept] if kept[-1] == n - 1 else np.vstack([xy[kept], xy[-1:]])
    np.testing.assert_allclose(np.asarray(pts), expected, atol=1e-4)


def _temporal_chunks(rec, entity: str) -> int:
    return sum(1 for e, static in rec.chunk_order if e == entity and not static)


def test_steps_are_written_in_blocks_of_simulated_time(tmp_path):
    """Batches of 100 steps (1.67 s at 60 Hz) are buffered until a block spans 10 s: the block
    starting at step b ends with the first batch whose last step is 600 steps (10 s) after b, so
    5000 steps make blocks of 700 steps, 7 full ones and the last 100, one chunk per entity each."""
    trace = synthetic_trace(small_path(), 5000)
    rec = read_recording(write_run(tmp_path / "r.rrd", trace, batch=100, params=RecordingParams(block_seconds=10.0)))
    for entity in ("/world/robot", "/metrics/speed", "/metrics/clearance", "/plots/turn_radius_log10"):
        assert _temporal_chunks(rec, entity) == 8, entity
        assert rec.rows[entity] == 5000
    t, speed = rec.scalars("metrics/speed")
    np.testing.assert_allclose(t, trace["t"], rtol=0.0, atol=1e-9)
    np.testing.assert_array_equal(speed, trace["speed"])
    # a block of at least the whole run: one chunk per entity, the same values
    whole = read_recording(write_run(tmp_path / "w.rrd", trace, batch=100, params=RecordingParams(block_seconds=1e6)))
    assert _temporal_chunks(whole, "/metrics/speed") == 1
    np.testing.assert_array_equal(whole.scalars("metrics/speed")[1], trace["speed"])
    np.testing.assert_allclose(whole.strips("world/trail/00000")[1][-1][0], rec.strips("world/trail/00000")[1][-1][0])


def test_abort_writes_the_buffered_steps(tmp_path, trace5000):
    """Steps still buffered (less than a block) when the run is aborted are in the partial file."""
    rec = RunRecorder(tmp_path / "run.rrd", params=RecordingParams(block_seconds=1e6))
    rec.log_static(small_scene(), small_path(), ROBOT_RADIUS, PLANNED_TIME)
    rec.log_steps({k: v[:700] for k, v in trace5000.items()})
    rec.log_steps({k: v[700:1234] for k, v in trace5000.items()})
    back = read_recording(rec.abort("interrupted (Ctrl-C)"))
    assert back.rows["/world/robot"] == 1234 and back.rows["/metrics/speed"] == 1234
    np.testing.assert_array_equal(back.scalars("metrics/speed")[1], trace5000["speed"][:1234])
    _, xy = back.positions("world/robot")
    np.testing.assert_allclose(xy, np.column_stack([trace5000["x"], trace5000["y"]])[:1234], atol=1e-4)
    assert back.texts("events")[-1].t == pytest.approx(trace5000["t"][1233])


def test_a_series_that_comes_and_goes_is_written_where_it_was_given(tmp_path, trace5000):
    """An extra series in some batches only: a change of series ends the block, so each
    batch's values land at its own steps."""
    rec = RunRecorder(tmp_path / "x.rrd", params=RecordingParams(block_seconds=1e6))
    rec.log_static(small_scene(), small_path(), ROBOT_RADIUS, PLANNED_TIME)
    first = {k: v[:300] for k, v in trace5000.items()}
    rec.log_steps({**first, "slip": np.full(300, 0.25)})
    rec.log_steps({k: v[300:600] for k, v in trace5000.items()})
    rec.log_steps({**{k: v[600:900] for k, v in trace5000.items()}, "slip": np.full(300, 0.5)})
    back = read_recording(rec.finish())
    t, slip = back.scalars("metrics/slip")
    np.testing.assert_allclose(t, np.concatenate([trace5000["t"][:300], trace5000["t"][600:900]]), atol=1e-9)
    assert slip.tolist() == [0.25] * 300 + [0.5] * 300
    assert back.rows["/metrics/speed"] == 900
