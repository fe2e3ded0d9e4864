"""The simulator's monitors and physics at their edges.

* The rollover monitor just above and just below v(rho), at several radii,
  against the closed form of the speed law; a whole run at 1.03 times the
  commanded speed rolls over at the first arc.
* A robot driven into a disc obstacle hits it and stays outside it.
* Every way a run can end unclean gives exit 4 through the CLI with one line:
  the time limit, a stall and a lost robot (besides rollover and blow-ups,
  tested elsewhere).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from arcpath.controllers import PursuitParams
from arcpath.planner.errors import EXIT_RUN_NOT_CLEAN
from arcpath.planner.geometry import Line, Path
from arcpath.planner.scene import CircleObstacle, Scene
from arcpath.planner.speed import SpeedLaw
from arcpath.sim import RobotParams, SimParams, simulate
from arcpath.sim.monitors import RolloverMonitor, StallMonitor
from arcpath.sim.types import END_GOAL, END_ROLLOVER, END_STALLED, END_TIME_LIMIT, END_TRACKING
from arcpath.sim.world import World

from .common import build_path, run_arcpath

LAW = SpeedLaw()
FLOOR = (-1000.0, -1000.0, 1000.0, 1000.0)
EMPTY = Scene("empty", FLOOR, 10.0, 10.0)
SHORT = ["--route", "O", "30,20"]


def v_of_rho(rho: float) -> float:
    """The speed law's closed form, written out: v0 / (1 + exp(a - b rho^2)) (u/s)."""
    return 5.0 / (1.0 + math.exp(10.0 - 0.1 * rho * rho))


# --------------------------------------------------------------------------- rollover monitor


@pytest.mark.parametrize("rho", [8.0, 10.0, 11.0, 12.0])
@pytest.mark.parametrize("excess, flagged", [(2e-6, True), (0.5e-6, False), (-0.01, False), (0.01, True)])
def test_rollover_monitor_flags_speeds_just_above_v_of_rho(rho, excess, flagged):
    """On a turn of radius rho driven at v(rho) + excess: flagged only above
    v(rho) + SPEED_TOL (1e-6 u/s); below v(rho) never."""
    v = v_of_rho(rho) + excess
    speed = np.full(3, v)
    omega = speed / rho  # the turn radius |v / omega| is rho
    found = RolloverMonitor(LAW).check(np.arange(3.0), np.zeros(3), np.zeros(3), speed, omega)
    assert found.speed_limit == pytest.approx(np.full(3, v_of_rho(rho)), rel=1e-12)
    assert found.turn_radius == pytest.approx(np.full(3, rho), rel=1e-12)
    if flagged:
        assert found.first_rollover == 0
        assert [e.kind for e in found.events] == ["rollover"]  # one episode
        assert found.events[0].details["speed"] == pytest.approx(v)
    else:
        assert found.first_rollover is None and found.events == ()


def test_rollover_monitor_judges_the_actual_turn_radius():
    """Driving 2.4 u/s (below v(10) = 2.5) on a radius of 9.6 is a rollover:
    the limit is taken at the body's |v / omega|, not the planned radius."""
    speed = np.array([2.4])
    found = RolloverMonitor(LAW).check(np.zeros(1), np.zeros(1), np.zeros(1), speed, speed / 9.6)
    assert found.speed_limit[0] == pytest.approx(v_of_rho(9.6))
    assert v_of_rho(9.6) < 2.4 < v_of_rho(10.0)
    assert found.first_rollover == 0


def test_a_run_three_percent_too_fast_rolls_over_at_the_first_arc():
    path = build_path((0.0, 0.0), 0.0, [("line", 100.0), ("arc", 10.0, math.pi / 2), ("line", 100.0)])
    r = simulate(EMPTY, path, sim=SimParams(speed_scale=1.03))
    assert r.end_reason == END_ROLLOVER and not r.reached_goal
    ev = r.events_of("rollover")[0]
    assert 99.0 < ev.position[0] < 110.0 and ev.position[1] < 10.0  # on the first arc, (100, 0) to (110, 10)
    # 1.03 x (0.99 x v(10)): over the limit by about 2 %, not grossly.
    assert 1.0 < ev.details["speed"] / ev.details["speed_limit"] < 1.03
    # and at exactly the commanded speed the same run is clean
    assert simulate(EMPTY, path).end_reason == END_GOAL


# --------------------------------------------------------------------------- a disc in the way


def test_a_robot_driven_into_a_disc_hits_it_and_stays_outside():
    disc = CircleObstacle("post", (60.0, 0.0), 5.0)
    scene = Scene("post", FLOOR, 10.0, 10.0, obstacles=(disc,))
    world = World(scene, RobotParams(), (0.0, 0.0, 0.0))
    assert sorted(world.shape_names.values()).count("post") == 1
    r = simulate(scene, Path((Line((0.0, 0.0), (120.0, 0.0)),)))
    assert not r.reached_goal and r.end_reason == END_STALLED
    hits = r.events_of("collision")
    assert hits and hits[0].details["obstacle"] == "post"
    radius = RobotParams().radius
    # The first contact is where the footprint meets the rim, (60 - 5 - radius, 0) ...
    assert hits[0].position[0] == pytest.approx(60.0 - 5.0 - radius, abs=0.05)
    assert (hits[0].details["contact_x"], hits[0].details["contact_y"]) == pytest.approx((55.0, 0.0), abs=0.05)
    # ... and the centre never gets closer to the disc's centre than the two radii.
    gap = np.hypot(r.trace.x - 60.0, r.trace.y) - (5.0 + radius)
    assert gap.min() >= -0.05
    assert r.trace.x.max() < 60.0


# --------------------------------------------------------------------------- exit 4 for every unclean end


def _wheels(monkeypatch, rule) -> None:
    """Wrap :meth:`World.set_wheel_targets` (the drive's only input) with ``rule(world, left, right)``."""
    original = World.set_wheel_targets

    def set_wheel_targets(self, left, right):
        original(self, *rule(self, left, right))

    monkeypatch.setattr(World, "set_wheel_targets", set_wheel_targets)


def _simulate_cli(tmp_path) -> tuple[int, dict, str]:
    rc, out, err = run_arcpath(["simulate", *SHORT, "--json", "--rrd", str(tmp_path / "x.rrd")])
    return rc, json.loads(out), err


def test_the_time_limit_is_exit_4(tmp_path, monkeypatch):
    _wheels(monkeypatch, lambda w, left, right: (0.15 * left, 0.15 * right))  # far too slow
    # Falling behind the plan is a stall first; with the stall check off the time limit is the backstop.
    monkeypatch.setattr(StallMonitor, "update", lambda self, t, s: None)
    rc, out, err = _simulate_cli(tmp_path)
    assert rc == EXIT_RUN_NOT_CLEAN
    assert out["sim"]["end_reason"] == END_TIME_LIMIT
    assert err.count("\n") == 1 and err.startswith("arcpath simulate: run not clean: time limit: ")


def test_a_stall_is_exit_4(tmp_path, monkeypatch):
    _wheels(monkeypatch, lambda w, left, right: (left, right) if w.time < 3.0 else (0.0, 0.0))  # the drive dies
    rc, out, err = _simulate_cli(tmp_path)
    assert rc == EXIT_RUN_NOT_CLEAN
    assert out["sim"]["end_reason"] == END_STALLED
    assert err.count("\n") == 1 and err.startswith("arcpath simulate: run not clean: stalled: ")
    assert "s behind the plan's drive profile (allowed 5 s)" in err


def test_a_lost_robot_is_exit_4(tmp_path, monkeypatch):
    original = World.step

    def step(self, dt):
        original(self, dt)
        if abs(self.time - 2.0) < 0.5 * dt:  # kicked 3 u sideways, once
            x, y, h = self.pose()
            self.body.position = (x - 3.0 * math.sin(h), y + 3.0 * math.cos(h))

    monkeypatch.setattr(World, "step", step)
    rc, out, err = _simulate_cli(tmp_path)
    assert rc == EXIT_RUN_NOT_CLEAN
    assert out["sim"]["end_reason"] == END_TRACKING
    assert err.count("\n") == 1 and err.startswith("arcpath simulate: run not clean: tracking fault: cross-track error")


def test_the_untouched_short_run_is_clean(tmp_path):
    rc, out, err = _simulate_cli(tmp_path)
    assert rc == 0 and out["sim"]["end_reason"] == END_GOAL and err == ""
    assert PursuitParams().goal_tolerance > 0  # the run above ended at the goal, not at a fault


# --------------------------------------------------------------------------- the other monitors at their edges


@pytest.mark.parametrize("short, flagged", [(0.3, True), (0.1, False)])
def test_clearance_monitor_allows_exactly_its_tolerance(short, flagged):
    """The documented bound: a centre closer than clearance - 0.2 u (TRACKING_TOL) is flagged."""
    from arcpath.sim.monitors import ClearanceMonitor

    scene = Scene("post", FLOOR, 10.0, 10.0, obstacles=(CircleObstacle("post", (0.0, 0.0), 5.0),))
    x = np.array([15.0 - short])
    found = ClearanceMonitor(scene, 0.2).check(np.zeros(1), x, np.zeros(1))
    assert found.clearance[0] == pytest.approx(10.0 - short)
    assert [e.kind for e in found.events] == (["clearance"] if flagged else [])


def test_stall_monitor_fires_just_past_its_allowance_behind_the_schedule():
    from arcpath.sim.monitors import StallMonitor

    class Schedule:  # passes s (u) at time s / 2 (s): 2 u/s
        @staticmethod
        def time_at(s: float) -> float:
            return 0.5 * s

    stall = StallMonitor(Schedule(), 5.0)
    assert stall.lag(10.0, 4.0) == pytest.approx(8.0)
    assert stall.update(7.0, 4.0) is None  # 5 s behind: allowed
    assert stall.update(7.01, 4.0) is not None and "behind the plan's drive profile" in stall.update(7.01, 4.0)
    assert stall.update(100.0, 190.0) is None  # on schedule however late the clock


def test_the_goal_needs_the_robot_near_the_end_not_only_its_progress():
    from arcpath.controllers.pursuit import Pose, PurePursuitController

    path = Path((Line((0.0, 0.0), (2.0, 0.0)),))  # within the progress window of the start
    tol = PursuitParams().goal_tolerance
    beside = PurePursuitController(path, LAW).command(Pose(2.0, 3.0 * tol, 0.0), 0.0)
    assert not beside.done and beside.progress == pytest.approx(2.0)
    at = PurePursuitController(path, LAW).command(Pose(2.0, 0.5 * tol, 0.0), 0.0)
    assert at.done and (at.v, at.omega) == (0.0, 0.0)
