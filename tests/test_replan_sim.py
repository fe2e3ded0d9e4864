"""Replanning while driving, end to end (sim/online.py, issue 25): the pallet
dropped on the seed floor's O -> A path is driven round with no contact, on a
replanned path the independent checker passes against the floor with the real
pallet; the corridor shut for good ends with exit 4 and ``blocked``, the robot
stopped short."""

from __future__ import annotations

import math

import numpy as np
import pytest

import arcpath
from arcpath.planner.checker import check_path
from arcpath.planner.scene_io import load_scene
from arcpath.planner.sensed import visit_arc_lengths
from arcpath.scenes import bundled_scene_path
from arcpath.sim.params import SimParams
from arcpath.sim.run import simulate
from arcpath.sim.types import END_BLOCKED

from .common import run_arcpath, strict_json


@pytest.fixture(scope="module")
def pallet_run():
    scene = load_scene(bundled_scene_path("cumcm2012-pallet"))
    plan = arcpath.plan(scene, ["O", "A"])
    return scene, plan, simulate(scene, plan.path)


def test_the_dropped_pallet_is_passed_with_no_contact(pallet_run):
    scene, plan, r = pallet_run
    (pallet,) = scene.appearing
    # the plan knows nothing of it and goes straight through where it falls
    assert not check_path(plan.path, scene.with_changes(obstacles=scene.obstacles + (pallet.obstacle,))).ok
    assert r.reached_goal and r.clean and r.collisions == 0
    o = r.online
    assert o is not None and o.mover_contacts == 0 and o.contacts_at_rest == 0 and not o.blocked
    assert o.replans >= 1 and len(r.replans) == o.replans
    assert all(rp.path is not None and rp.ms > 0 for rp in r.replans)
    assert o.replan_ms["max"] == pytest.approx(max(rp.ms for rp in r.replans))
    # time lost against the undisturbed run (the plan's drive time), and it is what the result says
    assert o.time_lost == pytest.approx(r.time - plan.drive_time) and 0.0 < o.time_lost < 30.0
    # the robot's centre kept the clearance of the real pallet (less the tracking monitor's tolerance)
    tr = r.trace
    pts = np.column_stack([tr.x, tr.y])
    box = np.asarray(pallet.obstacle.vertices)
    dx = np.maximum(np.maximum(box[:, 0].min() - pts[:, 0], pts[:, 0] - box[:, 0].max()), 0.0)
    dy = np.maximum(np.maximum(box[:, 1].min() - pts[:, 1], pts[:, 1] - box[:, 1].max()), 0.0)
    assert np.hypot(dx, dy).min() > scene.clearance - SimParams().clearance_tol


def test_the_replanned_path_passes_the_checker_against_the_floor_with_the_pallet(pallet_run):
    scene, _, r = pallet_run
    (pallet,) = scene.appearing
    floor = scene.with_changes(obstacles=scene.obstacles + (pallet.obstacle,), appearing=(), sensor=None)
    last = r.replans[-1]
    assert last.path is not None
    x, y, heading = last.pose
    report = check_path(last.path, floor, [(x, y), scene.point("A")], start_heading=heading)
    assert report.ok, report.findings
    assert report.min_clearance >= scene.clearance  # the pallet's too: its grown outline held it off
    # each replan left from where the robot then was, at rest (it brakes first)
    for rp in r.replans:
        assert rp.speed == pytest.approx(0.0, abs=0.1)
        i = int(np.searchsorted(r.trace.t, rp.t))
        assert math.dist((r.trace.x[i], r.trace.y[i]), rp.pose[:2]) < 2.0


def test_the_corridor_shut_for_good_ends_blocked_with_exit_4():
    code, out, err = run_arcpath(
        ["simulate", "--scene", "corridor-shut", "--route", "S", "G", "--patience", "2", "--json", "--no-rrd"]
    )
    assert code == 4, err
    data = strict_json(out)
    o = data["online"]
    # retried at each scan whose map changed (the cart's outline grows as more of it is seen)
    assert o["blocked"] is True and o["replans"] == 0 and o["replan_attempts"] >= 1
    assert data["sim"]["end_reason"] == END_BLOCKED and not data["sim"]["reached_goal"]
    assert o["time_lost"] is None
    line = o["blocked_by"]
    assert "\n" not in line and "sensed" in line and "no collision-free path" in line
    assert line in err  # the one-line message says what blocked it
    # stopped short of the cart (x = 148): its footprint, the clearance and then some
    fault = [e for e in data["events"] if e["kind"] == "fault"][-1]
    assert fault["position"][0] < 148.0 - 2.0 - 10.0
    assert data["sim"]["collisions"] == 0


def test_patience_sets_how_long_it_waits():
    scene = load_scene(bundled_scene_path("corridor-shut"))
    plan = arcpath.plan(scene, ["S", "G"])
    times = []
    for patience in (0.5, 1.5):
        r = simulate(scene, plan.path, sim=SimParams(patience=patience))
        assert r.end_reason == END_BLOCKED and r.online is not None and r.online.blocked
        (first,) = [rp for rp in r.replans if rp.path is None]
        assert r.time == pytest.approx(first.t + patience, abs=0.2)
        assert r.trace.speed[-1] < 0.01  # at rest
        times.append(r.time)
    assert times[1] - times[0] == pytest.approx(1.0, abs=0.2)
    code, _, err = run_arcpath(["simulate", "--scene", "corridor-shut", "--route", "S", "G", "--patience", "-1"])
    assert code == 2 and "patience" in err


def test_a_replan_before_a_waypoint_still_visits_it_in_order():
    # O -> W -> A on the pallet floor: the pallet falls on the leg to W. A replan that
    # went from the pose straight to A (the old behaviour) missed W by 1.7 u.
    scene = load_scene(bundled_scene_path("cumcm2012-pallet"))
    w = (245.0, 265.0)
    scene = scene.with_changes(points=scene.points + (("W", w),))
    plan = arcpath.plan(scene, ["O", "W", "A"])
    r = arcpath.simulate(plan).sim  # the API passes the route's inner points to the run
    (pallet,) = scene.appearing
    floor = scene.with_changes(obstacles=scene.obstacles + (pallet.obstacle,), appearing=(), sensor=None)
    assert r.reached_goal and r.clean and r.collisions == 0
    assert r.online is not None and r.online.replans >= 1
    for rp in r.replans:  # each replan leaves before W: it visits W, then A, within WAYPOINT_TOL
        assert rp.path is not None
        x, y, heading = rp.pose
        assert visit_arc_lengths(rp.path, [w, scene.point("A")])[0] is not None
        report = check_path(rp.path, floor, [(x, y), w, scene.point("A")], start_heading=heading)
        assert "waypoint" not in report.kinds(), report.findings
    last = r.replans[-1]
    x, y, heading = last.pose
    report = check_path(last.path, floor, [(x, y), w, scene.point("A")], start_heading=heading)
    assert report.ok, report.findings  # and the path it drove last keeps the clearance of the real pallet
    gap = np.hypot(r.trace.x - w[0], r.trace.y - w[1]).min()
    assert gap < 0.5  # the robot itself passed W


def test_visit_arc_lengths_against_the_checker():
    # where a path visits points, in order, and None for one it passes only before the previous one
    scene = load_scene(bundled_scene_path("cumcm2012-pallet"))
    plan = arcpath.plan(scene, ["O", "A", "B"])
    a = scene.point("A")
    (s_a, s_o) = visit_arc_lengths(plan.path, [a, scene.point("O")])
    assert s_a is not None and math.dist(plan.path.point_at(s_a), a) < 1e-6 and s_o is None
    mid = plan.path.point_at(0.5 * s_a)
    s_mid, s_a2 = visit_arc_lengths(plan.path, [mid, a])
    assert s_mid == pytest.approx(0.5 * s_a, abs=1e-6) and s_a2 == pytest.approx(s_a, abs=1e-6)
