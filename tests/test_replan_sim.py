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
