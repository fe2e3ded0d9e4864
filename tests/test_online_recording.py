"""Recording a run on a floor that changes (RunRecorder.log_online): movers with
trails, an obstacle from the time it appears, the sensor's hits every k-th scan,
each replanned path from the moment it was made (the superseded one dimmed, the
one before cleared), and stops, replans and a failed replan in the event log.
Read back from the .rrd file; a scene without movers records as before."""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest

import arcpath
from arcpath.planner.scene import mover_state
from arcpath.planner.scene_io import parse_scene
from arcpath.session import run_task
from arcpath.sim.recording import RecordingParams, RunRecorder, read_recording
from arcpath.sim.recording.style import MOVER, PLAN, PLAN_DIM, REPLAN, SCAN
from arcpath.sim.recording.writer import FLOOR_EVENTS
from arcpath.sim.run import simulate
from arcpath.sim.scanlog import SCAN_LOG_PERIOD, scan_log_every
from arcpath.sim.types import Replan

pytestmark = pytest.mark.usefixtures("private_home")

FLOOR = """\
bounds = [0, 0, 200, 200]
clearance = 5
min_turn_radius = 5
[points]
A = [20, 100]
B = [180, 100]
"""
SENSOR = "[sensor]\nrange = 40.0\nbeams = 120\nrate = 10.0\n"
# On the path at about 16.7 s, when the robot is there: it stops short and drives on.
WALKER = '[[movers]]\nname = "walker"\nradius = 3.0\npath = [[100, 80], [100, 130]]\nspeed = 1.2\nrepeat = "pingpong"\n'
# Beside the path, 20 u above it, from t = 5 s: seen, never in the way.
PALLET = '[[obstacles]]\nname = "pallet"\npolygon = [[60, 115], [72, 115], [72, 127], [60, 127]]\nappears = 5.0\n'
# A static box beside the path, so that every scan hits something.
BOX = '[[obstacles]]\nname = "box"\npolygon = [[40, 70], [160, 70], [160, 74], [40, 74]]\n'


def _rgba(u: int) -> tuple[int, int, int, int]:
    return ((u >> 24) & 255, (u >> 16) & 255, (u >> 8) & 255, u & 255)


def _colors(rec, entity):
    t, _, values = rec.column(entity, "LineStrips3D:colors")
    return t, [_rgba(u) for u in values.to_pylist()]


@pytest.fixture(scope="module")
def online_run(tmp_path_factory):
    """The walker scene recorded through run_task (what ``simulate --rrd`` does)."""
    scene = parse_scene(FLOOR + SENSOR + WALKER + PALLET + BOX, "online.toml")
    out = tmp_path_factory.mktemp("online") / "walker.rrd"
    task = run_task(scene, ["A", "B"], [scene.point("A"), scene.point("B")], rrd_path=out)
    return scene, task, read_recording(out)


def test_the_mover_is_a_disc_where_it_walked_at_10_hz(online_run):
    _, task, rec = online_run
    t, xy = rec.positions("world/movers/walker")
    t_end = task.sim.time
    assert t[0] == 0.0 and t[-1] == pytest.approx(t_end, abs=1e-9)
    assert len(t) == math.ceil(t_end * RecordingParams().mover_rate - 1e-9) + 1
    assert np.diff(t[:-1]) == pytest.approx(0.1, abs=1e-9)
    # the closed form of this walker (independent of mover_state): up from (100, 80) to (100, 130)
    # at 1.2 u/s and back down, over and over
    s = np.mod(1.2 * t, 100.0)
    assert np.allclose(xy[:, 0], 100.0) and np.allclose(xy[:, 1], 80.0 + np.minimum(s, 100.0 - s), atol=1e-6)
    _, _, radii = rec.column("world/movers/walker", "Points3D:radii")
    assert radii.to_pylist() == [3.0]  # its true size, in scene units
    _, _, colors = rec.column("world/movers/walker", "Points3D:colors")
    assert [_rgba(u) for u in colors.to_pylist()] == [MOVER]


def test_the_mover_trail_is_the_tail_of_the_last_10_s(online_run):
    scene, task, rec = online_run
    t, rows = rec.strips("world/movers/walker/trail")
    temporal = ~np.isnan(t)
    t, rows = t[temporal], [r for r, keep in zip(rows, temporal) if keep]
    assert np.diff(t[:-1]) == pytest.approx(0.5, abs=1e-9) and t[-1] == pytest.approx(task.sim.time)
    walker = scene.movers[0]
    for ti, (strip,) in zip(t, rows):
        assert strip[-1] == pytest.approx(mover_state(walker, float(ti))[0], abs=1e-5)  # ends where it is
        assert len(strip) <= 21 and (strip[0][1] >= 80.0 + 1.2 * (ti - 10.0) - 1e-5)  # no older than 10 s
    assert max(len(s[0]) for s in rows) == 21


def test_the_appearing_obstacle_is_absent_before_its_time(online_run):
    _, _, rec = online_run
    t, rows = rec.strips("world/appeared/pallet")
    assert t.tolist() == [5.0]  # one row, at its time: nothing static, nothing before
    (outline,) = rows[0]
    assert outline.min(axis=0) == pytest.approx((60.0, 115.0)) and outline.max(axis=0) == pytest.approx((72.0, 127.0))
    assert not rec.has("world/obstacles/pallet")  # not drawn as a known obstacle
    assert any(r.t == 5.0 and "pallet appeared" in r.text for r in rec.texts(FLOOR_EVENTS))


def test_the_sensor_hits_every_kth_scan(online_run):
    _, task, rec = online_run
    k = scan_log_every(10.0)
    assert k == 5
    t, lengths, values = rec.column("world/scan", "Points3D:positions")
    temporal = ~np.isnan(t)
    assert temporal.sum() == math.ceil(task.sim.online.scans / k) == len(task.sim.scans)
    assert np.diff(t[temporal]) == pytest.approx(SCAN_LOG_PERIOD, abs=0.02)
    pts = values.flatten().to_numpy(zero_copy_only=False).reshape(-1, 3)
    assert lengths[temporal].min() > 0 and pts.shape[0] == sum(len(s.points) for s in task.sim.scans)
    # every hit lies on something: the box's top face (y = 74) seen from the path, the pallet or the walker
    on_box = np.isclose(pts[:, 1], 74.0, atol=1e-4)
    assert on_box.mean() > 0.5
    _, _, colors = rec.column("world/scan", "Points3D:colors")
    assert [_rgba(u) for u in colors.to_pylist()] == [SCAN]


def test_stops_are_events_of_the_run(online_run):
    _, task, rec = online_run
    stops = task.sim.events_of("stop")
    assert task.sim.online.stops == len(stops) >= 1 and task.sim.clean
    logged = [r for r in rec.texts() if r.text.startswith("stop at")]
    assert [r.t for r in logged] == pytest.approx([e.t for e in stops], abs=1e-9)
    assert all(r.level == "WARN" for r in logged)


def test_the_plan_is_logged_at_t0_so_that_it_can_dim(online_run):
    _, task, rec = online_run
    assert "/world/plan" not in rec.static_entities
    t, colors = _colors(rec, "world/plan")
    # drawn at 0 and dimmed at the first new path, if the robot made one (it does once it replans)
    made = [r.t for r in task.sim.replans if r.path is not None]
    assert t.tolist() == pytest.approx([0.0, *made[:1]]) and colors == [PLAN, *[PLAN_DIM] * len(made[:1])]


def _replans(scene, result):
    """Three replans made up along the run: two paths to the goal, then none."""
    goal = scene.point("B")
    out = []
    for t, ms, reason in ((8.0, 12.5, "walker ahead"), (12.0, 30.0, "walker predicted into the path")):
        i = int(np.searchsorted(result.trace.t, t))
        x, y, h = (float(result.trace.x[i]), float(result.trace.y[i]), float(result.trace.heading[i]))
        plan = arcpath.plan(scene, [(x, y), goal], start_heading=h)
        out.append(Replan(t, (x, y, h), float(result.trace.speed[i]), plan.path, ms, reason))
    i = int(np.searchsorted(result.trace.t, 14.0))
    pose = (float(result.trace.x[i]), float(result.trace.y[i]), float(result.trace.heading[i]))
    out.append(Replan(14.0, pose, 0.0, None, 4.0, "no path on what it knows"))
    return tuple(out)


@pytest.fixture(scope="module")
def replanned(tmp_path_factory):
    """The same scene recorded by hand, with replans put in the result (the robot does not replan yet)."""
    scene = parse_scene(FLOOR + SENSOR + WALKER + BOX, "online.toml")
    plan = arcpath.plan(scene, ["A", "B"])
    out = tmp_path_factory.mktemp("replans") / "replans.rrd"
    rec = RunRecorder(out)
    result = simulate(scene, plan.path, recorder=rec)
    result = dataclasses.replace(result, replans=_replans(scene, result))
    rec.log_online(result)
    rec.finish()
    return result, read_recording(out)


def test_each_replanned_path_shows_from_its_time_and_the_superseded_one_dims(replanned):
    result, rec = replanned
    first, second, _ = result.replans
    for k, r in enumerate((first, second)):
        t, rows = rec.strips(f"world/replans/{k:03d}")
        assert t[0] == pytest.approx(r.t)  # nothing before the moment it was made
        (drawn,) = rows[0]
        # (float32 in the file)
        assert drawn[0] == pytest.approx(r.path.start, abs=1e-4) and drawn[-1] == pytest.approx(r.path.end, abs=1e-4)
    assert not rec.has("world/replans/002")  # the failed replan draws no path
    # the plan: drawn at 0, dimmed when the first replan superseded it, cleared at the second
    t, colors = _colors(rec, "world/plan")
    assert t.tolist() == pytest.approx([0.0, first.t]) and colors == [PLAN, PLAN_DIM]
    t_clear, _, _ = rec.column("world/plan", "Clear:is_recursive")
    assert t_clear.tolist() == pytest.approx([second.t])
    t, colors = _colors(rec, "world/replans/000")
    assert t.tolist() == pytest.approx([first.t, second.t]) and colors == [REPLAN, PLAN_DIM]
    t, colors = _colors(rec, "world/replans/001")
    assert t.tolist() == pytest.approx([second.t]) and colors == [REPLAN]


def test_replans_and_a_failed_one_are_in_the_event_log(replanned):
    _, rec = replanned
    rows = [r for r in rec.texts(FLOOR_EVENTS) if r.text.startswith(("replan at", "no path at"))]
    assert [(r.t, r.level) for r in rows] == [(8.0, "INFO"), (12.0, "INFO"), (14.0, "WARN")]
    assert "12.5 ms" in rows[0].text and "walker ahead" in rows[0].text
    assert "no path on what it knows" in rows[2].text


def test_a_scene_without_movers_records_as_before(tmp_path):
    """No online entity, the plan static, and the same rows as a recording made
    without the session's online step (the recorder alone, which logs no outcome);
    the sizes agree to rerun's batching of small rows, which follows the wall clock."""
    scene = parse_scene(FLOOR + BOX, "plain.toml")
    points = [scene.point("A"), scene.point("B")]
    task = run_task(scene, ["A", "B"], points, rrd_path=tmp_path / "plain.rrd")
    assert task.sim.online is None and task.sim.scans == ()
    rec = read_recording(tmp_path / "plain.rrd")
    assert not [e for e in rec.entities if e.startswith(("/world/movers", "/world/scan", "/world/replans"))]
    assert not [e for e in rec.entities if e.startswith("/world/appeared")]
    assert "/world/plan" in rec.static_entities
    alone = RunRecorder(tmp_path / "alone.rrd", recording_name="plain.rrd")
    alone.describe(route=list(zip(task.plan.route, task.plan.points)), objective="length")
    simulate(scene, task.plan.path, recorder=alone)
    alone.finish()
    same = read_recording(tmp_path / "alone.rrd")
    assert same.entities == rec.entities and same.static_entities == rec.static_entities
    differ = {e: (rec.rows.get(e), same.rows.get(e)) for e in rec.entities if rec.rows.get(e) != same.rows.get(e)}
    assert differ == {"/events": (2, 1)}  # the session logs the outcome too
    a, b = os.path.getsize(tmp_path / "plain.rrd"), os.path.getsize(tmp_path / "alone.rrd")
    assert abs(a - b) / b < 0.15


def test_log_online_needs_the_static_scene_first(tmp_path):
    rec = RunRecorder(tmp_path / "x.rrd")
    with pytest.raises(RuntimeError, match="log_static"):
        rec.log_online(None)
    rec.abort("test")


def test_simulate_walkers_records_one_run_with_its_walkers(tmp_path):
    """``simulate --walkers N --seed S --rrd`` (no --runs): one run with N walkers, recorded."""
    from .common import run_arcpath, strict_json

    scene = tmp_path / "floor.toml"
    scene.write_text(FLOOR + BOX)
    out = tmp_path / "w.rrd"
    argv = ["simulate", "--scene", str(scene), "--route", "A", "B", "--walkers", "2", "--seed", "3", "--rrd", str(out)]
    rc, text, _ = run_arcpath([*argv, "--json"])
    fig = strict_json(text)
    assert rc in (0, 4) and fig["online"]["scans"] > 0  # the default sensor, given to the blind scene
    rec = read_recording(out)
    movers = sorted(e for e in rec.entities if e.startswith("/world/movers/") and not e.endswith("/trail"))
    assert movers == ["/world/movers/walker_1", "/world/movers/walker_2"]
    assert rec.has("world/scan") and "/world/plan" not in rec.static_entities
