"""Driving on a floor that changes (sim/online.py): a walker crosses the path
and the robot stops short and drives on; a pallet dropped ahead is driven
round; blind, the same walker is hit. Scenes without the fields are untouched."""

from __future__ import annotations

import math

import pytest

import arcpath
from arcpath.planner.scene_io import parse_scene
from arcpath.sim.params import SimParams
from arcpath.sim.run import simulate

from .common import run_arcpath, strict_json

FLOOR = """\
bounds = [0, 0, 200, 200]
clearance = 5
min_turn_radius = 5
[points]
A = [20, 100]
B = [180, 100]
"""
SENSOR = "[sensor]\nrange = 40.0\nbeams = 120\nrate = 10.0\n"
# Starts 20 u below the path at 1.2 u/s: on it at 16.7 s, when the robot (5 u/s from x = 20) is there.
WALKER = '[[movers]]\nname = "walker"\nradius = 3.0\npath = [[100, 80], [100, 130]]\nspeed = 1.2\n'
PALLET = '[[obstacles]]\nname = "pallet"\npolygon = [[120, 94], [132, 94], [132, 106], [120, 106]]\nappears = 5.0\n'


def _run(text: str, sim: SimParams = SimParams()):
    scene = parse_scene(text, "online.toml")
    plan = arcpath.plan(scene, ["A", "B"])
    assert plan.length == pytest.approx(160.0)  # the plan knows neither the walker nor the pallet
    return scene, simulate(scene, plan.path, sim=sim)


def test_a_walker_crossing_the_path_stops_the_robot_short_and_it_drives_on():
    _, r = _run(FLOOR + SENSOR + WALKER)
    o = r.online
    assert r.reached_goal and r.clean and r.collisions == 0
    assert o is not None and o.stops >= 1
    # waited for, never planned round (taken for static, it was: surface_distances linking
    # every two hits within the gap filled its arc in; 1 replan and 122 attempts)
    assert o.replans == 0 and o.replan_attempts == 0
    assert o.mover_contacts == 0 and o.contacts_at_rest == 0
    assert o.min_mover_gap > 0.5  # never closer than the side margin
    assert o.scans == pytest.approx(r.time * 10, abs=2)
    stops = r.events_of("stop")
    assert len(stops) == o.stops
    x_stop = stops[0].position[0]
    assert x_stop < 100 - 3 - 2  # short of the walker's side
    tr = r.trace
    held = (tr.t > stops[0].t) & (tr.t < stops[0].t + 0.5)
    assert tr.speed[held].min() < 0.05  # it did stop
    assert tr.speed[tr.t > stops[0].t + 8].max() > 4.0  # and drove on at speed once the walker had passed
    assert r.time > r.drive_time + 1.0 and o.time_held > 1.0  # the wait cost time


def test_blind_the_same_walker_is_hit_while_moving():
    _, r = _run(FLOOR + WALKER)
    assert r.online is not None and r.online.scans == 0 and r.online.stops == 0
    assert r.online.mover_contacts >= 1 and r.online.min_mover_gap < 0
    assert not r.clean


def test_a_pallet_dropped_ahead_is_driven_round():
    # The robot replans round it (sim/online.py; tests/test_replan_sim.py for the
    # seed floor): the goal is reached with no contact, later than the plan.
    _, r = _run(FLOOR + SENSOR + PALLET, SimParams(time_limit=60.0))
    assert r.collisions == 0 and r.reached_goal and r.clean
    assert r.online is not None and r.online.replans >= 1 and len(r.replans) >= 1
    assert r.online.time_lost is not None and r.time > r.drive_time
    assert r.online.time_lost == pytest.approx(r.time - r.drive_time)


def test_a_pallet_that_appears_after_the_robot_has_passed_changes_nothing():
    _, r = _run(FLOOR + SENSOR + PALLET.replace("appears = 5.0", "appears = 60.0"))
    assert r.reached_goal and r.clean and r.online is not None and r.online.stops == 0
    plain = simulate(parse_scene(FLOOR, "plain.toml"), arcpath.plan(parse_scene(FLOOR, "p.toml"), ["A", "B"]).path)
    assert plain.online is None
    assert r.time == pytest.approx(plain.time, abs=1e-9)  # the sensor sees nothing in the way: the same run
    assert math.isinf(r.online.min_mover_gap)


def test_simulate_json_gains_online_figures_only_for_such_scenes(tmp_path):
    keys = {"stops", "mover_contacts", "contacts_at_rest", "min_mover_gap", "scans", "time_held"}
    keys |= {"replans", "replan_attempts", "replan_ms", "blocked", "blocked_by", "time_lost"}  # replanning
    for text, online in ((FLOOR + SENSOR + WALKER, True), (FLOOR, False)):
        path = tmp_path / "scene.toml"
        path.write_text(text, encoding="utf-8")
        code, out, err = run_arcpath(["simulate", "--scene", str(path), "--route", "A", "B", "--json", "--no-rrd"])
        assert code == 0, err
        data = strict_json(out)
        assert ("online" in data) is online
        if online:
            assert set(data["online"]) == keys
            assert data["online"]["mover_contacts"] == 0 and data["online"]["stops"] >= 1
            assert [e["kind"] for e in data["events"]].count("stop") == data["online"]["stops"]
