"""What a fleet run reports, against its own trace; and a single run's ``clean``.

One three-robot run (two crossing, one far off, listed first so that the
closest pair is not the first pair), with the robot that crosses first held
in the crossing. From the per-robot traces (``t``, ``x``, ``y``,
``progress`` at every controller tick) the test recomputes, independently of
the simulation's own bookkeeping:

* the least centre distance over *all* pairs (the run's ``min_separation``
  and its ``separation`` series);
* each robot's least distance to an obstacle (exact: discs ``|p - c| - r``,
  polygons with shapely), against its ``min_clearance``;
* every dependency of the plan (:func:`planner.fleet.dependencies`): no robot
  passes ``enter`` before the robot it waits for has reached ``left``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import arcpath
from arcpath.planner.fleet import FleetParams, FleetRobot, dependencies, plan_fleet
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.sim.fleet import Delay, simulate_fleet
from arcpath.sim.params import SimParams

SEPARATION = 6.0
SCENE = Scene(
    "trace",
    (0.0, 0.0, 300.0, 300.0),
    3.0,
    3.0,
    obstacles=(
        CircleObstacle("disc", (100.0, 156.0), 2.0),  # 4 u beside b's route
        PolygonObstacle("box", ((145.0, 100.0), (152.0, 100.0), (152.0, 106.0), (145.0, 106.0))),  # 3 u beside c's
    ),
)
ROBOTS = [
    FleetRobot("far", ("p", "q"), ((30.0, 270.0), (110.0, 270.0)), 5.0),  # leaves at 5 s
    FleetRobot("b", ("w", "e"), ((60.0, 150.0), (240.0, 150.0))),
    FleetRobot("c", ("s", "n"), ((155.0, 60.0), (155.0, 240.0))),
]
#: How far (u) past a dependency's ``enter`` a held robot's progress may read: it brakes to stop
#: ``stop_margin`` (0.05 u, simulate_fleet's default) short of it; one cell (0.25 u) is a violation.
GATE_TOL = 0.025


@pytest.fixture(scope="module")
def plan():
    return plan_fleet(SCENE, ROBOTS, SEPARATION, params=FleetParams(alternatives=0))


@pytest.fixture(scope="module")
def run(plan):
    crossing = {t.name: float(t.time_at(np.array([92.0]))[0]) for t in plan.trajectories if t.name != "far"}
    first = min(crossing, key=crossing.__getitem__)
    return simulate_fleet(plan, delays=[Delay(first, crossing[first] - 0.5, 8.0)])


def _traces(run):
    return {r.name: r.trace for r in run.robots}


def test_the_run_is_a_three_robot_run_with_the_closest_pair_last(run):
    assert len(run.robots) == 3 and run.robots[0].name == "far"
    assert all(r.reached_goal for r in run.robots) and run.robot_contacts == 0
    tr = _traces(run)
    assert all(np.array_equal(tr["far"]["t"], tr[n]["t"]) for n in ("b", "c"))  # the same ticks


def test_min_separation_is_the_least_over_every_pair(run):
    tr = _traces(run)
    names = [r.name for r in run.robots]
    per_pair = {
        (a, b): np.hypot(tr[a]["x"] - tr[b]["x"], tr[a]["y"] - tr[b]["y"])
        for i, a in enumerate(names)
        for b in names[i + 1 :]
    }
    brute = np.min(np.vstack(list(per_pair.values())), axis=0)  # per tick, over all pairs
    closest = min(per_pair, key=lambda k: per_pair[k].min())
    assert closest == ("b", "c")  # not the first pair: a first-pair-only minimum would be 100 u off
    assert per_pair[("far", "b")].min() > 50.0
    # The run's series is the same minimum at the same ticks, and its least value is at most the
    # ticks' (it watches every physics step) and within what two robots close in one tick.
    series = run.separation["min_distance"]
    assert series.size == brute.size
    assert np.allclose(series, brute, rtol=0.0, atol=1e-9)
    tick = float(np.median(np.diff(tr["b"]["t"])))
    v = max(float(np.max(tr[n]["speed"])) for n in names)
    assert run.min_separation <= brute.min() + 1e-9
    assert run.min_separation >= brute.min() - 2.0 * v * tick
    assert run.min_separation >= SEPARATION  # and the rule kept it, delay and all


def _obstacle_distance(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Exact least distance (u) from each point to the scene's obstacles (0 inside)."""
    out = np.full(x.shape, math.inf)
    for ob in SCENE.obstacles:
        if isinstance(ob, CircleObstacle):
            d = np.maximum(np.hypot(x - ob.center[0], y - ob.center[1]) - ob.radius, 0.0)
        else:
            d = shapely.distance(shapely.Polygon(ob.vertices), shapely.points(np.column_stack([x, y])))
        out = np.minimum(out, d)
    return out


def test_each_robots_min_clearance_is_the_least_along_its_trace(run):
    for r in run.robots:
        d = _obstacle_distance(r.trace["x"], r.trace["y"])
        tick = float(np.median(np.diff(r.trace["t"])))
        v = float(np.max(r.trace["speed"]))
        # at most the ticks' least (the monitor sees every physics step), less by no more than a tick's travel
        assert r.min_clearance <= d.min() + 1e-9, r.name
        assert r.min_clearance >= d.min() - v * tick, r.name
    by = {r.name: r for r in run.robots}
    assert by["b"].min_clearance == pytest.approx(4.0, abs=0.1)  # the disc beside its route
    assert by["c"].min_clearance == pytest.approx(3.0, abs=0.1)  # the box, at the clearance
    assert by["far"].min_clearance > 100.0


def test_a_robot_leaves_at_its_departure_time(plan, run):
    far = next(r for r in run.robots if r.name == "far")
    t, x = far.trace["t"], far.trace["x"]
    assert np.all(np.abs(x[t < 5.0] - 30.0) < 1e-3)  # held at its start until 5 s
    assert x[t >= 6.0][0] > 31.0  # and driving a second later
    solo = next(tr for tr in plan.trajectories if tr.name == "far")
    assert far.time >= solo.arrive - 0.1


def test_each_robots_max_tracking_error_is_the_largest_along_its_trace(plan, run):
    from arcpath.planner.fleet import path_points

    for r, traj in zip(run.robots, plan.trajectories):
        assert r.name == traj.name
        assert len(traj.path.segments) == 1  # a straight route: its distance is exact
        line = shapely.LineString(path_points(traj.path, np.array([0.0, traj.path.length])))
        err = shapely.distance(line, shapely.points(np.column_stack([r.trace["x"], r.trace["y"]])))
        # at least the ticks' largest (the monitor sees every physics step), and not much more
        assert err.max() - 1e-9 <= r.max_tracking_error <= 2.0 * err.max() + 1e-3, (r.name, err.max())
    assert max(r.max_tracking_error for r in run.robots) > 1e-6  # not a vacuous zero


def test_every_dependency_is_honoured_in_the_trace(plan, run):
    tr = _traces(run)
    deps = dependencies(plan)
    assert len(deps) >= 5
    held = 0
    for dep in deps:
        mine, theirs = tr[dep.robot]["progress"], tr[dep.after]["progress"]
        before = theirs < dep.left  # ticks at which the other has not yet got that far
        if before.any():
            over = float(np.max(mine[before] - dep.enter))
            assert over <= GATE_TOL, f"{dep}: {dep.robot} {over:.3f} u past {dep.enter:.2f} u before {dep.after} left"
            held += int(over > -0.2)  # it stood at this gate
    assert held >= 1  # the delay made someone wait at a gate: the check bites


def test_the_dependency_check_fails_on_the_schedule_rule(plan):
    # The same delay without the dependency rule (the plan's clock only): the trace shows a robot
    # entering the crossing before the delayed one has left it.
    crossing = {t.name: float(t.time_at(np.array([92.0]))[0]) for t in plan.trajectories if t.name != "far"}
    first = min(crossing, key=crossing.__getitem__)
    bad = simulate_fleet(plan, rule="schedule", delays=[Delay(first, crossing[first] - 0.5, 8.0)])
    tr = _traces(bad)
    worst = max(
        float(np.max(tr[d.robot]["progress"][tr[d.after]["progress"] < d.left] - d.enter))
        for d in dependencies(plan)
        if (tr[d.after]["progress"] < d.left).any()
    )
    assert worst > 1.0


# --------------------------------------------------------------------------- a single run's clean


def test_a_run_with_only_an_overspeed_is_not_clean():
    scene = Scene("open", (0.0, 0.0, 300.0, 300.0), 3.0, 3.0)
    plan = arcpath.plan(scene, [(20.0, 150.0), (120.0, 150.0)])  # one straight: no turn to roll over on
    ok = arcpath.simulate(plan).sim
    assert ok.clean and ok.overspeeds == 0
    # The commands scaled by 1.05 before the wheels: 5.25 u/s on a 5 u/s straight.
    r = arcpath.simulate(plan, sim=SimParams(speed_scale=1.05)).sim
    assert r.reached_goal and r.collisions == 0 and r.rollovers == 0 and r.clearance_violations == 0
    assert r.overspeeds >= 1
    assert r.clean is False
